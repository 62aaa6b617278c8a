"""The MuJoCo engine: a structure on an FPS bearing simulated with MuJoCo's own contact.

- :mod:`.settings`  :class:`MujocoSettings` and the contact parameters (no MuJoCo import)
- :mod:`.dish`      the dish geometries (tangent plane, facets, height field)
- :mod:`.model`     the MJCF model built with MjSpec (:func:`build_spec`), compiled, written
- :mod:`.stepping`  the stepping loops (tangent-plane kernel, rollout)
- :mod:`.observe`   addresses by name, the contact sensor, outputs, peaks, events, energy
- :mod:`.run`       :func:`simulate`, the run loop
- :mod:`.probe`     :class:`BearingProbe`, named access to a model for checks and benchmarks

Importing this package does not import MuJoCo; the names below load their module on first use.
"""

from __future__ import annotations

from .settings import MujocoSettings, capacity, contact_mass, contact_parameters

__all__ = ["MujocoSettings", "BearingProbe", "build_spec", "capacity", "compile_model",
           "contact_mass", "contact_parameters", "measure_creep", "simulate", "write_mjcf"]


def __getattr__(name: str):
    if name in ("build_spec", "compile_model", "write_mjcf"):
        from . import model

        return getattr(model, name)
    if name == "simulate":
        from .run import simulate

        return simulate
    if name in ("BearingProbe", "measure_creep"):
        from . import probe

        return getattr(probe, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

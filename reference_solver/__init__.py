"""Reference solver of the FPS equations of Almazán, de la Llera & Inaudi (1998), eqs. 13-16.

An independent check of the MuJoCo models: numpy, scipy and numba only, nothing of MuJoCo;
of fps-mj it uses only :mod:`fps_mj.core` (the structure, the ground motion and the result
schema).

- :mod:`reference_solver.settings`    numerical settings and model cases (cheap to import)
- :mod:`reference_solver.equations`   equations of motion of cases I-IV and the gap model
- :mod:`reference_solver.integrator`  event-driven Dormand-Prince integration
- :mod:`reference_solver.solver`      :func:`simulate`, the public entry point

Importing this package is cheap: the compiled kernels (numba) load on the first use of
:func:`simulate`.
"""

from __future__ import annotations

from .settings import CASES, ReferenceSettings

__all__ = ["CASES", "ReferenceSettings", "simulate", "simulate_with_states"]

def __getattr__(name: str):
    if name in ("simulate", "simulate_with_states"):
        from . import solver

        return getattr(solver, name)
    raise AttributeError(f"module 'reference_solver' has no attribute {name!r}")

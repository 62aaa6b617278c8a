"""Settings of the MuJoCo engine, and the contact parameters derived from the structure.

Cheap to import (no MuJoCo): the command line and sweeps read these fields to build their
``--mujoco key=value`` options. See :mod:`fps_mj.engines.mujoco.model` for the derivation of
the contact mapping.
"""

from __future__ import annotations

import dataclasses
import math

from fps_mj.core.params import param
from fps_mj.core.structure import ParameterError, Structure

DISHES = ("tangent", "facets", "hfield", "sdf")
SLIDERS = ("sphere", "lentil")
INTEGRATORS = ("Euler", "implicitfast", "implicit", "RK4")
SOLVERS = ("Newton", "CG", "PGS")

#: Distance kept between the contact point and the dish rim [m].
RIM_MARGIN = 0.02


@dataclasses.dataclass(frozen=True)
class MujocoSettings:
    """Numerical and geometric settings of the MuJoCo model. The defaults are the accurate ones.

    Parameters
    ----------
    timestep : float
        Integration step [s].
    dish : {"tangent", "facets", "hfield", "sdf"}
        Dish build: the exact sphere as its tangent plane at the slider, moved before every
        step (sphere slider only); one convex prism per triangular facet; a height field; or
        MuJoCo's SDF bowl plugin (``mujoco.sdf.bowl``).
        See :mod:`fps_mj.engines.mujoco.dish` and ``docs/fidelity.md`` for how each compares.
    slider : {"sphere", "lentil"}
        Point-contact sphere, or articulated lens on a ball joint.
    facet_size : float or None
        Side of the dish facets (grid spacing for the height field; the visual mesh of the
        tangent dish) [m]. None: 0.04 R.
    plan_radius : float or None
        Plan radius of the dish [m]; the displacement capacity is
        ``(plan_radius - 0.02 m) R / (R + slider_radius)``. None: 0.8 R for the tangent dish
        (capacity 0.65 m at R = 1 m, beyond the 0.49 m that the reference solver reaches on
        the built-in Pacoima record), 0.5 R for facets and height field (whose cost grows
        with the area).
    slider_radius : float
        Radius of the sphere slider, or pivot-to-face offset of the lens [m].
    impedance : float
        Constant solimp impedance d [-], 0 < d < 1 (see the module docstring).
    impratio : float
        Ratio of friction to normal constraint impedance [-].
    noslip_iterations : int
        Noslip solver iterations (removes creep of stuck contacts) [-].
    friction_relaxation_steps : float or None
        Tangent dish only: steps over which the friction rows' reference acceleration
        ``-B_f v`` takes out the slip velocity of a stuck contact, ``B_f * timestep =
        1 / steps`` (through an explicit contact pair's ``solreffriction``); 1 is deadbeat.
        None: MuJoCo's default, the friction rows share the normal's ``B = b_s / d`` [-].
    integrator : {"Euler", "implicitfast", "implicit", "RK4"}
        MuJoCo integrator.
    solver : {"Newton", "CG", "PGS"}
        MuJoCo constraint solver.
    solref, solimp : tuple or None
        Contact ``solref`` (2 values) and ``solimp`` (5 values) used as given, instead of the
        ones derived from ``k_v`` and ``e`` (:func:`contact_parameters`); for the fidelity
        study of what other choices do. None: derived.
    iterations : int
        Main constraint-solver iterations [-].
    tolerance : float
        Main constraint-solver tolerance [-].
    stick_speed : float
        Slip-speed threshold below which the phase is ``stick`` [m/s].
    chunk_steps : int
        Steps per rollout call (bounds memory; results do not depend on it) [-].
    sdf_iterations : int
        SDF dish only: gradient-descent iterations of MuJoCo's SDF collision per starting
        point (``opt.sdf_iterations``; MuJoCo's default 10) [-].
    sdf_initpoints : int
        SDF dish only: starting points of the SDF collision, each of which can give one
        contact (``opt.sdf_initpoints``; MuJoCo's default 40; at most 50, MuJoCo's
        contacts per geom pair) [-].
    """

    timestep: float = param(5.0e-4, "s", "integration step")
    dish: str = param("tangent", "", "dish geometry", choices=DISHES)
    slider: str = param("sphere", "", "slider: point-contact sphere or articulated lens",
                        choices=SLIDERS)
    facet_size: float | None = param(None, "m", "facet side / grid spacing (default 0.04 R)")
    plan_radius: float | None = param(None, "m", "dish plan radius (default 0.8 R tangent, "
                                      "0.5 R facets and height field)")
    slider_radius: float = param(0.2, "m", "sphere slider radius (lens: pivot-to-face offset)")
    impedance: float = param(0.01, "-", "constant solimp impedance d")
    impratio: float = param(1.0e4, "-", "friction-to-normal impedance ratio")
    noslip_iterations: int = param(0, "-", "noslip solver iterations")
    friction_relaxation_steps: float | None = param(
        1.0, "-", "tangent dish: steps over which friction takes out a stuck slip velocity "
        "(None: MuJoCo's default)")
    integrator: str = param("Euler", "", "MuJoCo integrator", choices=INTEGRATORS)
    solver: str = param("Newton", "", "MuJoCo constraint solver", choices=SOLVERS)
    solref: tuple | None = param(None, "", "contact solref (2 values) instead of the derived")
    solimp: tuple | None = param(None, "", "contact solimp (5 values) instead of the derived")
    iterations: int = param(50, "-", "constraint-solver iterations")
    tolerance: float = param(1e-10, "-", "constraint-solver tolerance")
    stick_speed: float = param(1.0e-4, "m/s", "slip speed below which the phase is stick")
    chunk_steps: int = param(5000, "-", "steps per stepping call (results do not depend on it)")
    sdf_iterations: int = param(10, "-", "SDF dish: collision iterations per starting point")
    sdf_initpoints: int = param(40, "-", "SDF dish: collision starting points (at most 50)")

    def __post_init__(self) -> None:
        _check_positive_setting("timestep", self.timestep)
        if self.dish not in DISHES:
            raise ParameterError(f"dish must be one of {DISHES}, got {self.dish!r}")
        if self.slider not in SLIDERS:
            raise ParameterError(f"slider must be one of {SLIDERS}, got {self.slider!r}")
        for name in ("facet_size", "plan_radius"):
            if getattr(self, name) is not None:
                _check_positive_setting(name, getattr(self, name))
        _check_positive_setting("slider_radius", self.slider_radius)
        if not 0 < self.impedance < 1:
            raise ParameterError(f"impedance must be in (0, 1), got {self.impedance!r}")
        _check_positive_setting("impratio", self.impratio)
        if self.integrator not in INTEGRATORS:
            raise ParameterError(f"integrator must be one of {INTEGRATORS}, "
                             f"got {self.integrator!r}")
        if self.solver not in SOLVERS:
            raise ParameterError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        for name, size in (("solref", 2), ("solimp", 5)):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, tuple) or len(v) != size
                                  or not all(math.isfinite(x) for x in v)):
                raise ParameterError(f"{name} must be None or a tuple of {size} finite numbers, "
                                 f"got {v!r}")
        _check_positive_setting("stick_speed", self.stick_speed)
        if self.friction_relaxation_steps is not None:
            _check_positive_setting("friction_relaxation_steps", self.friction_relaxation_steps)
        for name in ("noslip_iterations", "iterations", "chunk_steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < (0 if name == "noslip_iterations" else 1):
                raise ParameterError(f"{name} must be a non-negative int, got {v!r}")
        _check_positive_setting("tolerance", self.tolerance)
        for name, top in (("sdf_iterations", 10**6), ("sdf_initpoints", 50)):
            v = getattr(self, name)
            if not isinstance(v, int) or not 1 <= v <= top:
                raise ParameterError(f"{name} must be an int in [1, {top}], got {v!r}",
                                     argument=name, value=v)

    def resolved(self, structure: Structure) -> dict:
        """The settings with the R-dependent defaults filled in, for ``params``."""
        d = dataclasses.asdict(self)
        d["facet_size"] = self.facet_size_for(structure)
        d["plan_radius"] = self.plan_radius_for(structure)
        return d

    def facet_size_for(self, structure: Structure) -> float:
        """Facet side [m]."""
        return self.facet_size if self.facet_size is not None else 0.04 * structure.R

    def plan_radius_for(self, structure: Structure) -> float:
        """Dish plan radius [m]."""
        if self.plan_radius is not None:
            return self.plan_radius
        return (0.8 if self.dish == "tangent" else 0.5) * structure.R


def _check_positive_setting(name: str, value) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")


def contact_mass(structure: Structure) -> float:
    """Effective mass of the slider's normal contact row [kg].

    With translation-only base joints and the superstructure on relative slide joints, the
    base row of the inverse mass matrix is ``1 / m_b`` (the column springs are not inertia);
    for the rigid structure it is ``1 / (m_s + m_b)``.
    """
    return structure.m_total if structure.rigid else structure.m_b


def contact_parameters(structure: Structure, settings: MujocoSettings) -> dict:
    """MuJoCo ``solref``/``solimp`` of the slider-dish contact from ``k_v`` and ``e``.

    Returns
    -------
    dict
        ``solref`` (2,), ``solimp`` (5,), and the physical ``kv`` [N/m], ``cv`` [N s/m],
        ``m_eff`` [kg], ``k_s`` [1/s^2], ``b_s`` [1/s] used (module docstring derivation).
    """
    m = contact_mass(structure)
    d = settings.impedance
    kv, cv = structure.kv_eff, structure.cv
    k_s = (1 - d) * kv / m
    b_s = (1 - d) * cv / m
    # constant impedance: dmin = dmax = d, so width, midpoint and power do not matter
    solref = (-k_s, -b_s) if settings.solref is None else tuple(settings.solref)
    # friction rows (tangent dish): B_f = b_f / d, B_f * timestep = 1 / friction_relaxation_steps
    n_f = settings.friction_relaxation_steps
    b_f = d / (n_f * settings.timestep) if n_f is not None else math.nan
    solimp = (d, d, 1.0e-3, 0.5, 2.0) if settings.solimp is None else tuple(settings.solimp)
    return {"solref": solref, "solimp": solimp, "kv": kv, "cv": cv,
            "m_eff": m, "k_s": k_s, "b_s": b_s, "b_f": b_f, "derived": settings.solref is None
            and settings.solimp is None}



def capacity(structure: Structure, settings: MujocoSettings) -> float:
    """Displacement capacity of the dish [m]: the pivot position at which the contact point
    reaches the plan radius less :data:`RIM_MARGIN` (the contact point lies (R + r_s)/R
    farther out than the pivot)."""
    plan = settings.plan_radius_for(structure)
    return (plan - RIM_MARGIN) * structure.R / (structure.R + settings.slider_radius)

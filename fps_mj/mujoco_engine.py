"""The MuJoCo engine: a structure on an FPS bearing, simulated with MuJoCo's soft contact.

MuJoCo has no force law specific to friction pendulum bearings. The bearing is geometry — a
concave spherical dish and a slider — and MuJoCo's contact (elliptic friction cone, soft
normal constraint) does the rest: sliding, sticking, normal-force variation, uplift and impact.

The dish (:mod:`fps_mj.mujoco_dish`, ``MujocoSettings.dish``):

- ``"tangent"`` (default): the exact sphere, represented at the slider by its tangent plane at
  the surface point nearest the slider. The plane sits on a mocap body that the stepping loop
  moves to that point before every step (every collision); a mocap body has zero velocity,
  so the contact's slip velocity is the slider's velocity relative to the ground, as for a
  fixed dish. One contact, with the sphere's exact normal and the exact distance
  ``R - |q - C0|``: no facet kinks. The loop is compiled (numba) and calls MuJoCo's
  ``mj_step`` through its C API, so it costs about what :func:`mujoco.rollout` does.
- ``"facets"``: one thin convex prism per triangular facet of a tessellated cap, stepped with
  :func:`mujoco.rollout`. Each facet edge is a kink of the pivot path that kicks the stiff,
  lightly damped contact, and a slider near an edge or vertex touches several facets whose
  springs add: N rings (docs/fidelity.md measures it).
- ``"hfield"``: a height field of the cap (the same two effects, on a square grid).

Model (PHYSICS.md §1, the paper's Fig. 2a), z up, ground frame:

- ``base`` body, mass ``m_b``: three slide joints ``base_x, base_y, base_z`` (translation only:
  the base can lift off; it cannot rotate, as in the paper's model). Its origin is the slider's
  pivot; the pivot moves on the sphere of radius ``R`` about ``C0 = (0, 0, R)``.
- ``slider``: a sphere of radius ``r_s`` fixed to the base (the point-contact slider), or a
  convex lens whose face matches the dish, on a ball joint at the pivot (the articulated slider).
  The dish surface radius is ``R + r_s`` (``R + offset`` for the lens), so that the pivot path
  has radius ``R`` exactly.
- ``superstructure`` body, mass ``m_s``, child of the base: slide joints ``column_x, column_y,
  column_z`` with stiffness ``k, k, k_z`` and damping ``c, c, c_z`` (the columns, eq. 13). The
  z spring's reference is shifted so that ``qpos = 0`` is the gravity-loaded static position.
  ``T0 = 0`` (rigid): no superstructure body; the base carries ``m_s + m_b``.
- Ground motion: a uniform inertial field, every body receiving ``-m a_g(t)`` at its centre of
  mass (``xfrc_applied`` written per step by the stepping loop, or fed to
  :func:`mujoco.rollout.rollout`). The dish's surface does not move (the tangent plane's body
  has zero velocity), so the slip velocity is the slider's velocity relative to the ground.

Contact mapping (derived here, measured in ``tests/test_mujoco_engine.py``). For one active
constraint row MuJoCo solves ``a1 = (1 - d) a0 + d a_ref`` with impedance ``d`` and
``a_ref = -B v - K d r`` (r: signed distance, v: its rate). Given ``solref = (-k_s, -b_s)`` and
a constant impedance ``solimp = (d, d, ...)``, MuJoCo uses ``K = k_s / d^2`` and ``B = b_s / d``.
The contact force on a body of effective mass ``m`` (the inverse of the row's diagonal
``J M^-1 J^T``) is then

    f = m (a1 - a0) = -m k_s r - m b_s v - d m a0.

Choosing ``k_s = (1 - d) k_v / m`` and ``b_s = (1 - d) c_v / m`` gives the exact physical gap
element of PHYSICS.md §3 with its mass multiplied by ``1 / (1 - d)``:

    (m / (1 - d)) r'' = m a0 / (1 - d) ... i.e.  m r'' = (1 - d) (m a0 - k_v r - c_v v),

so the static deflection under ``W`` is exactly ``W / k_v`` and the contact frequency and damping
ratio are those of the physical element to ``O(d)`` (``d = 0.01``: 0.5 %). A small ``d`` also
makes simultaneous contacts (facet edges) act as independent springs, and keeps the solve well
conditioned. The friction rows share the regularisation, scaled by ``1 / impratio``; a stuck
slider creeps at about ``F_t / (impratio c_v)`` (measured: 1.64 um/s at 0.5 mu W with the
default impratio 1e4, 1.5 mm/s at impratio 10). Noslip iterations do not change it with the
elliptic cone (measured to 4 digits for 10 and 100 iterations, noslip_tolerance 0, with this
mapping and with MuJoCo's default solref/solimp): the creep is a steady velocity at zero
tangential acceleration, and the noslip pass, which re-solves the friction rows without
regularisation for this step's acceleration, returns the same friction force F_t; with a
pyramidal cone it does cut the creep (7x at impratio 10). A large impratio is what removes it.

Events: stick/slip from the slip speed crossing ``stick_speed``, liftoff/impact from the loss
and return of contact, each located by linear interpolation between the two steps that
bracket it (``_Accumulator._events``).

Outputs follow :class:`fps_mj.results.SimulationResult`; peaks are taken at every step.
A run with any MuJoCo warning, a NaN in the state, or a slider that leaves the dish is FAILED.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import mujoco
import mujoco.rollout
import numpy as np

from . import mujoco_dish
from .results import Phase, SimulationResult, Status, compute_peaks
from .scenario import G, Structure

__all__ = ["MujocoSettings", "build_spec", "contact_parameters", "simulate", "compile_model"]

_DISHES = ("tangent", "facets", "hfield", "sdf")
_SLIDERS = ("sphere", "lentil")
_INTEGRATORS = {"Euler": mujoco.mjtIntegrator.mjINT_EULER,
                "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                "RK4": mujoco.mjtIntegrator.mjINT_RK4}
_SOLVERS = {"Newton": mujoco.mjtSolver.mjSOL_NEWTON, "CG": mujoco.mjtSolver.mjSOL_CG,
            "PGS": mujoco.mjtSolver.mjSOL_PGS}
#: Contact slots reported per step by the contact sensor (more contacts fail the run): a
#: faceted or height-field dish touches several pieces at once, a lens several vertices; a
#: sphere on the tangent plane touches it once.
_CONTACT_SLOTS_MANY = 24
_CONTACT_SLOTS_ONE = 4


def _contact_slots(settings: "MujocoSettings") -> int:
    one = settings.dish == "tangent" and settings.slider == "sphere"
    return _CONTACT_SLOTS_ONE if one else _CONTACT_SLOTS_MANY
#: Distance kept between the contact point and the dish rim [m].
_RIM_MARGIN = 0.02
#: Values per contact slot of the sensor: found, force (3, contact frame), dist, normal, tangent.
_SLOT = 11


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
        See :mod:`fps_mj.mujoco_dish` and ``docs/fidelity.md`` for how each compares.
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

    timestep: float = 5.0e-4
    dish: str = "tangent"
    slider: str = "sphere"
    facet_size: float | None = None
    plan_radius: float | None = None
    slider_radius: float = 0.2
    impedance: float = 0.01
    impratio: float = 1.0e4
    noslip_iterations: int = 0
    friction_relaxation_steps: float | None = 1.0
    integrator: str = "Euler"
    solver: str = "Newton"
    solref: tuple | None = None
    solimp: tuple | None = None
    iterations: int = 50
    tolerance: float = 1e-10
    stick_speed: float = 1.0e-4
    chunk_steps: int = 5000
    sdf_iterations: int = 10
    sdf_initpoints: int = 40

    def __post_init__(self) -> None:
        _check_positive_setting("timestep", self.timestep)
        if self.dish not in _DISHES:
            raise ValueError(f"dish must be one of {_DISHES}, got {self.dish!r}")
        if self.slider not in _SLIDERS:
            raise ValueError(f"slider must be one of {_SLIDERS}, got {self.slider!r}")
        for name in ("facet_size", "plan_radius"):
            if getattr(self, name) is not None:
                _check_positive_setting(name, getattr(self, name))
        _check_positive_setting("slider_radius", self.slider_radius)
        if not 0 < self.impedance < 1:
            raise ValueError(f"impedance must be in (0, 1), got {self.impedance!r}")
        _check_positive_setting("impratio", self.impratio)
        if self.integrator not in _INTEGRATORS:
            raise ValueError(f"integrator must be one of {tuple(_INTEGRATORS)}, "
                             f"got {self.integrator!r}")
        if self.solver not in _SOLVERS:
            raise ValueError(f"solver must be one of {tuple(_SOLVERS)}, got {self.solver!r}")
        for name, size in (("solref", 2), ("solimp", 5)):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, tuple) or len(v) != size
                                  or not all(math.isfinite(x) for x in v)):
                raise ValueError(f"{name} must be None or a tuple of {size} finite numbers, "
                                 f"got {v!r}")
        _check_positive_setting("stick_speed", self.stick_speed)
        if self.friction_relaxation_steps is not None:
            _check_positive_setting("friction_relaxation_steps", self.friction_relaxation_steps)
        for name in ("noslip_iterations", "iterations", "chunk_steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < (0 if name == "noslip_iterations" else 1):
                raise ValueError(f"{name} must be a non-negative int, got {v!r}")
        _check_positive_setting("tolerance", self.tolerance)
        for name, top in (("sdf_iterations", 10**6), ("sdf_initpoints", 50)):
            v = getattr(self, name)
            if not isinstance(v, int) or not 1 <= v <= top:
                raise ValueError(f"{name} must be an int in [1, {top}], got {v!r}")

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
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


# ------------------------------------------------------------------------------------------
# Model
# ------------------------------------------------------------------------------------------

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


def _add_joint(body, name: str, axis, *, stiffness=0.0, damping=0.0, springref=0.0):
    j = body.add_joint()
    j.name = name
    j.type = mujoco.mjtJoint.mjJNT_SLIDE
    j.axis = axis
    j.stiffness = [stiffness, 0.0, 0.0] if hasattr(j.stiffness, "__len__") else stiffness
    j.damping = [damping, 0.0, 0.0] if hasattr(j.damping, "__len__") else damping
    j.springref = springref
    return j


def build_spec(structure: Structure, settings: MujocoSettings | None = None) -> mujoco.MjSpec:
    """The MJCF model of the structure on its bearing, as an editable :class:`mujoco.MjSpec`.

    Names code reads: bodies ``base``, ``superstructure`` (absent when rigid), ``slider``
    (lens only); joints ``base_x/y/z``, ``column_x/y/z``, ``slider_ball``; geom ``slider``;
    dish geoms ``dish_*`` (class ``dish``); sensor ``slider_contact``.
    """
    settings = settings or MujocoSettings()
    R = structure.R
    rs = settings.slider_radius
    Rd = R + rs  # dish surface radius: the pivot path has radius R (paper's R0)
    cp = contact_parameters(structure, settings)

    spec = mujoco.MjSpec()
    spec.modelname = "fps_single_storey"
    opt = spec.option
    opt.timestep = settings.timestep
    opt.gravity = [0.0, 0.0, -G]
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.integrator = _INTEGRATORS[settings.integrator]
    opt.solver = _SOLVERS[settings.solver]
    opt.impratio = settings.impratio
    opt.noslip_iterations = settings.noslip_iterations
    opt.iterations = settings.iterations
    opt.tolerance = settings.tolerance
    # a diverging run must show up as NaN / warnings, never be reset silently
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    # one body chain, one island: island discovery costs ~11 % of a step and changes nothing
    # (Corralitos xyz peaks identical to all digits, measured)
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    spec.stat.extent = 2.0 * R
    spec.stat.center = [0.0, 0.0, 0.5 * R]

    # contact softness and friction live in default classes (Menagerie style)
    classes = {}
    for name, contype, conaffinity, rgba in (("dish", 1, 0, [0.62, 0.64, 0.68, 1.0]),
                                             ("slider", 0, 1, [0.80, 0.45, 0.20, 1.0])):
        cls = classes[name] = spec.add_default(name, spec.default)
        cls.geom.condim = 3
        cls.geom.friction = [structure.mu, 0.0, 0.0]
        cls.geom.solref = list(cp["solref"])
        cls.geom.solimp = list(cp["solimp"])
        cls.geom.contype = contype
        cls.geom.conaffinity = conaffinity
        cls.geom.rgba = rgba
    slider_cls = classes["slider"]
    visual_cls = spec.add_default("visual", spec.default)
    visual_cls.geom.contype = 0
    visual_cls.geom.conaffinity = 0
    visual_cls.geom.group = 1

    facet = settings.facet_size_for(structure)
    plan = settings.plan_radius_for(structure)
    if settings.dish == "tangent":
        mujoco_dish.add_tangent_dish(spec, radius=Rd, zc=R, plan_radius=plan,
                                     facet_size=facet, default_class="dish")
    elif settings.dish == "facets":
        mujoco_dish.add_facet_dish(spec, radius=Rd, zc=R, plan_radius=plan, facet_size=facet,
                                   default_class="dish")
    elif settings.dish == "sdf":
        mujoco_dish.add_sdf_dish(spec, radius=Rd, zc=R, plan_radius=plan, default_class="dish")
        opt.sdf_iterations = settings.sdf_iterations
        opt.sdf_initpoints = settings.sdf_initpoints
    else:
        mujoco_dish.add_hfield_dish(spec, radius=Rd, zc=R, plan_radius=plan, facet_size=facet,
                                    default_class="dish")

    m_slider = 0.0
    base = spec.worldbody.add_body()
    base.name = "base"
    for ax, name in (((1, 0, 0), "base_x"), ((0, 1, 0), "base_y"), ((0, 0, 1), "base_z")):
        _add_joint(base, name, ax)
    m_base = structure.m_total if structure.rigid else structure.m_b
    if settings.slider == "sphere":
        g = base.add_geom(default=slider_cls)
        g.name = "slider"
        g.type = mujoco.mjtGeom.mjGEOM_SPHERE
        g.size = [rs, 0.0, 0.0]
        g.mass = m_base
    else:
        # articulated slider: 10 % of the base mass in the lens, the rest in the base plate
        m_slider = 0.1 * m_base
        plate = base.add_geom(default=visual_cls)
        plate.name = "base_plate"
        plate.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        plate.size = [2.5 * rs, 0.2 * rs, 0.0]
        plate.pos = [0.0, 0.0, 0.2 * rs]
        plate.mass = m_base - m_slider
        mesh = spec.add_mesh()
        mesh.name = "lentil"
        mesh.uservert = mujoco_dish.lentil_vertices(
            face_radius=Rd, offset=rs, plan_radius=1.5 * rs).ravel().tolist()
        sl = base.add_body()
        sl.name = "slider"
        j = sl.add_joint()
        j.name = "slider_ball"
        j.type = mujoco.mjtJoint.mjJNT_BALL
        j.damping = [0.0, 0.0, 0.0] if hasattr(j.damping, "__len__") else 0.0
        g = sl.add_geom(default=slider_cls)
        g.name = "slider"
        g.type = mujoco.mjtGeom.mjGEOM_MESH
        g.meshname = "lentil"
        g.mass = m_slider

    if not structure.rigid:
        sup = base.add_body()
        sup.name = "superstructure"
        sup.pos = [0.0, 0.0, 0.6 * R]
        # z spring reference: qpos = 0 is the static position, the spring carrying m_s g
        for ax, name, k, c, ref in (
            ((1, 0, 0), "column_x", structure.k, structure.c, 0.0),
            ((0, 1, 0), "column_y", structure.k, structure.c, 0.0),
            ((0, 0, 1), "column_z", structure.kz, structure.cz,
             structure.m_s * G / structure.kz),
        ):
            _add_joint(sup, name, ax, stiffness=k, damping=c, springref=ref)
        box = sup.add_geom(default=visual_cls)
        box.name = "superstructure"
        box.type = mujoco.mjtGeom.mjGEOM_BOX
        box.size = [0.3 * R, 0.3 * R, 0.05 * R]
        box.mass = structure.m_s
        box.rgba = [0.3, 0.5, 0.8, 1.0]
        col = base.add_geom(default=visual_cls)
        col.name = "column"
        col.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        col.fromto = [0.0, 0.0, rs, 0.0, 0.0, 0.6 * R]
        col.size = [0.02 * R, 0.0, 0.0]
        col.mass = 0.0
        col.rgba = [0.5, 0.5, 0.5, 0.5]

    if settings.dish == "tangent" and settings.friction_relaxation_steps is not None:
        # one explicit slider-dish pair (the automatic one excluded) so that the friction rows
        # get their own reference: B_f = b_f / d with B_f * timestep = 1 / steps. MuJoCo
        # otherwise gives them the normal's B = b_s / d, whose B * timestep is 6.2 for the
        # paper's structure (m = m_b; 1.04 when rigid, m = m_s + m_b; read from efc_KBIP): an
        # explicit velocity update (1 - B dt) v that overshoots and alternates while stuck,
        # the 1.56 % NRMSE of ub at 0.5 ms in docs/fidelity.md (0.11 % with B_f dt = 1)
        excl = spec.add_exclude()
        excl.bodyname1 = "dish"
        excl.bodyname2 = "base" if settings.slider == "sphere" else "slider"
        pair = spec.add_pair()
        pair.name = "slider_dish"
        pair.geomname1 = "dish"
        pair.geomname2 = "slider"
        pair.condim = 3
        pair.friction = [structure.mu, structure.mu, 0.0, 0.0, 0.0]
        pair.solref = list(cp["solref"])
        pair.solimp = list(cp["solimp"])
        pair.solreffriction = [0.0, -cp["b_f"]]

    s = spec.add_sensor()
    s.name = "slider_contact"
    s.type = mujoco.mjtSensor.mjSENS_CONTACT
    s.objtype = mujoco.mjtObj.mjOBJ_GEOM
    s.objname = "slider"
    # intprm = (data fields, reduction, slots): fields found(1) force(2) dist(8) normal(32)
    # tangent(64); reduction 1 = the slots hold the contacts of smallest distance
    s.intprm = [1 | 2 | 8 | 32 | 64, 1, _contact_slots(settings)]
    return spec


@functools.lru_cache(maxsize=8)
def compile_model(structure: Structure, settings: MujocoSettings) -> mujoco.MjModel:
    """Compiled model for ``structure`` and ``settings`` (cached; treat as read-only)."""
    return build_spec(structure, settings).compile()


# ------------------------------------------------------------------------------------------
# Simulation
# ------------------------------------------------------------------------------------------

class _Indices:
    """Addresses in qpos/qvel/sensordata, looked up by name."""

    def __init__(self, m: mujoco.MjModel, rigid: bool):
        self.base_q = np.array([m.joint(f"base_{a}").qposadr[0] for a in "xyz"])
        self.base_v = np.array([m.joint(f"base_{a}").dofadr[0] for a in "xyz"])
        if rigid:
            self.col_q = self.col_v = None
        else:
            self.col_q = np.array([m.joint(f"column_{a}").qposadr[0] for a in "xyz"])
            self.col_v = np.array([m.joint(f"column_{a}").dofadr[0] for a in "xyz"])
        sens = m.sensor("slider_contact")
        self.sens = slice(int(sens.adr[0]), int(sens.adr[0] + sens.dim[0]))
        self.slider_geom = m.geom("slider").id
        self.dish_geoms = np.array([i for i in range(m.ngeom)
                                    if m.geom(i).name.startswith("dish")
                                    and m.geom_contype[i] + m.geom_conaffinity[i] > 0])
        plane = m.geom(int(self.dish_geoms[0])).type == mujoco.mjtGeom.mjGEOM_PLANE
        dish = m.body("dish").id if plane else -1
        #: mocap index of the tangent-plane dish (-1: a fixed dish)
        self.dish_mocap = int(m.body_mocapid[dish]) if plane else -1
        #: C0 height and surface radius of the tangent-plane dish [m] (numeric "dish_sphere")
        self.dish_zc, self.dish_radius = (
            (float(m.numeric("dish_sphere").data[0]), float(m.numeric("dish_sphere").data[1]))
            if plane else (0.0, 0.0))


def _warning_message(d: mujoco.MjData) -> str | None:
    bad = [(mujoco.mjtWarning(i).name, int(d.warning[i].number), int(d.warning[i].lastinfo))
           for i in range(int(mujoco.mjtWarning.mjNWARNING)) if d.warning[i].number > 0]
    if not bad:
        return None
    return "; ".join(f"MuJoCo warning {n} x{c} (info {info})" for n, c, info in bad)


def _initial_state(m: mujoco.MjModel, d: mujoco.MjData, structure: Structure,
                   idx: _Indices, ub0: float) -> None:
    """Place the base at ``ub_x = ub0`` on the pivot sphere, pressed in by the static deflection.

    The geometric gap to the dish (facets deviate from the sphere by up to h^2/(8R)) is
    measured with :func:`mujoco.mj_geomDistance` and closed along the radius, then the static
    penetration ``W n_z / k_v`` is added, so the run starts in vertical static equilibrium.
    """
    R = structure.R
    s = ub0 / R
    if abs(s) >= 1:
        raise ValueError(f"ub0 must be smaller than R = {R!r}, got {ub0!r}")
    c0 = np.array([0.0, 0.0, R])
    u = np.array([s, 0.0, -math.sqrt(1 - s * s)])  # unit vector C0 -> pivot
    delta = structure.W * math.sqrt(1 - s * s) / structure.kv_eff
    rho = R
    for _ in range(3):
        q = c0 + rho * u
        d.qpos[:] = m.qpos0
        d.qpos[idx.base_q] = q
        _place_dish(m, d, idx)
        gap = _slider_gap(m, d, idx)
        rho += gap
    rho += delta
    d.qpos[idx.base_q] = c0 + rho * u
    d.qvel[:] = 0.0
    _place_dish(m, d, idx)
    mujoco.mj_forward(m, d)


def _place_dish(m: mujoco.MjModel, d: mujoco.MjData, idx: _Indices) -> None:
    """Move the tangent-plane dish (if any) to the slider's nearest surface point."""
    if idx.dish_mocap < 0:
        return
    pos, quat = mujoco_dish.tangent_pose(d.qpos[idx.base_q], radius=idx.dish_radius,
                                         zc=idx.dish_zc)
    d.mocap_pos[idx.dish_mocap] = pos
    d.mocap_quat[idx.dish_mocap] = quat


class _RolloutStepper:
    """Steps a fixed-geometry model with :func:`mujoco.rollout` (native loop)."""

    def __init__(self, m: mujoco.MjModel, d: mujoco.MjData):
        self.m, self.d = m, d
        self.ro = mujoco.rollout.Rollout(nthread=0)
        self.warmstart = d.qacc_warmstart.copy()

    def __enter__(self):
        self.ro.__enter__()
        return self

    def __exit__(self, *exc):
        return self.ro.__exit__(*exc)

    def steps(self, state0: np.ndarray, xfrc: np.ndarray):
        """Steps from ``state0`` under ``xfrc`` (n x nbody x 3) [N]: post-step states and the
        sensor rows of each step (computed at the state before it)."""
        m, n = self.m, xfrc.shape[0]
        ctrl = np.zeros((n, m.nbody, 6))
        ctrl[:, :, :3] = xfrc
        st, sd = self.ro.rollout(m, self.d, state0, ctrl.reshape(1, n, -1),
                                 control_spec=int(mujoco.mjtState.mjSTATE_XFRC_APPLIED),
                                 initial_warmstart=self.warmstart[None, :])
        self.warmstart = self.d.qacc_warmstart.copy()
        return st[0], sd[0]


@functools.lru_cache(maxsize=1)
def _tangent_kernel():
    """The compiled stepping loop of the tangent-plane dish (numba, calling ``mj_step``).

    Before every step it moves the dish's plane to the tangent point of the pivot (the same
    arithmetic as :func:`fps_mj.mujoco_dish.tangent_pose`) and writes the step's inertial
    forces, then calls MuJoCo's own ``mj_step`` through its C API (the library the bindings
    loaded), and records the state and sensors. Per step this costs about what the rollout
    loop does, instead of the ~8 us of a Python-level loop.
    """
    import ctypes
    import glob
    import os

    import numba

    lib_path = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__),
                                             "libmujoco*.so*")))[0]
    step = ctypes.CDLL(lib_path).mj_step
    step.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    step.restype = None

    @numba.njit(nogil=True, cache=True)
    def run(step, mptr, dptr, qpos, qvel, mocap_pos, mocap_quat, xfrc_applied, sensordata, xfrc,
            bq, im, zc, radius, out_q, out_v, out_sd):
        n = xfrc.shape[0]
        for k in range(n):
            wx, wy, wz = qpos[bq[0]], qpos[bq[1]], qpos[bq[2]] - zc
            r = np.sqrt(wx * wx + wy * wy + wz * wz)
            ux, uy, uz = wx / r, wy / r, wz / r
            mocap_pos[im, 0] = radius * ux
            mocap_pos[im, 1] = radius * uy
            mocap_pos[im, 2] = zc + radius * uz
            qw, qx, qy = 1.0 - uz, uy, -ux
            s = np.sqrt(qw * qw + qx * qx + qy * qy)
            mocap_quat[im, 0] = qw / s
            mocap_quat[im, 1] = qx / s
            mocap_quat[im, 2] = qy / s
            mocap_quat[im, 3] = 0.0
            for b in range(xfrc.shape[1]):
                for j in range(3):
                    xfrc_applied[b, j] = xfrc[k, b, j]
            step(mptr, dptr)
            out_q[k, :] = qpos
            out_v[k, :] = qvel
            out_sd[k, :] = sensordata
            if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
                return k + 1
        return n

    return functools.partial(run, step)


class _TangentStepper:
    """Steps the tangent-plane model in ``d`` itself, moving the plane before every step."""

    def __init__(self, m: mujoco.MjModel, d: mujoco.MjData, idx: _Indices):
        if m.nu or m.na or mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS) != (
                1 + m.nq + m.nv):
            raise RuntimeError("the tangent-plane stepper expects a model without actuators")
        self.m, self.d, self.idx = m, d, idx
        self.run = _tangent_kernel()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def steps(self, state0: np.ndarray, xfrc: np.ndarray):
        """As :meth:`_RolloutStepper.steps`; ``state0`` must be ``d``'s current state."""
        m, d, idx = self.m, self.d, self.idx
        n = xfrc.shape[0]
        out_q = np.full((n, m.nq), np.nan)
        out_v = np.full((n, m.nv), np.nan)
        out_sd = np.full((n, m.nsensordata), np.nan)
        t0 = d.time
        done = self.run(m._address, d._address, d.qpos, d.qvel, d.mocap_pos, d.mocap_quat,
                        d.xfrc_applied, d.sensordata, np.ascontiguousarray(xfrc),
                        idx.base_q.astype(np.int64), idx.dish_mocap, idx.dish_zc,
                        idx.dish_radius, out_q, out_v, out_sd)
        t = t0 + m.opt.timestep * np.arange(1, n + 1)
        st = np.column_stack([t, out_q, out_v])
        if done < n:
            st[done:] = np.nan
        return st, out_sd


def _slider_gap(m: mujoco.MjModel, d: mujoco.MjData, idx: _Indices) -> float:
    """Smallest signed distance between the slider and the dish [m].

    Taken from MuJoCo's own collision (the contacts found with a temporary 5 mm margin on
    the slider; a wider one lets a height field's 50-contact cap drop the nearest cells), so
    it is the distance the simulation sees for every dish kind;
    ``mj_geomDistance`` is not used because it misreports height fields (measured:
    +28 mm for a slider 0.1 mm inside a 0.01 m grid).
    """
    g = idx.slider_geom
    margin = float(m.geom_margin[g])
    pairs = [i for i in range(m.npair) if g in (m.pair_geom1[i], m.pair_geom2[i])]
    pair_margin = m.pair_margin[pairs].copy()
    m.geom_margin[g] = 0.005
    m.pair_margin[pairs] = 0.005  # explicit pairs carry their own margin
    try:
        mujoco.mj_forward(m, d)
        dists = [d.contact[i].dist for i in range(d.ncon)
                 if g in (d.contact[i].geom1, d.contact[i].geom2)]
    finally:
        m.geom_margin[g] = margin
        m.pair_margin[pairs] = pair_margin
    if not dists and m.geom_type[idx.dish_geoms[0]] == mujoco.mjtGeom.mjGEOM_SDF:
        # MuJoCo's SDF collision reports penetrating contacts only (it ignores margins); the
        # SDF bowl is the exact sphere, on which _initial_state's first guess lies: gap 0
        return 0.0
    if not dists:
        raise RuntimeError("no dish geometry within 5 mm of the slider")
    return float(min(dists))


def _contact_arrays(sd: np.ndarray):
    """Split (n x slots*11) contact-sensor rows into per-slot force, dist, frame vectors."""
    n = sd.shape[0]
    s = sd.reshape(n, -1, _SLOT)
    fc = s[:, :, 1:4]          # force in contact frame: normal, t1, t2 (geom1 on geom2)
    dist = s[:, :, 4]
    nrm = s[:, :, 5:8]
    t1 = s[:, :, 8:11]
    return fc, dist, nrm, t1


def simulate(structure: Structure, motion, *, ub0: float = 0.0, output_dt: float = 0.005,
             settings: MujocoSettings | None = None) -> SimulationResult:
    """Simulate ``structure`` on its FPS bearing under ``motion`` with MuJoCo.

    Parameters
    ----------
    structure : Structure
    motion : fps_mj.ground_motion.GroundMotion
        Ground acceleration [m/s^2], x, y, z; the run lasts ``motion.duration``.
    ub0 : float
        Initial isolator displacement along x [m]; the system starts at rest, in vertical
        static equilibrium.
    output_dt : float
        Output sample interval [s]; a whole multiple of ``settings.timestep``.
    settings : MujocoSettings, optional

    Returns
    -------
    SimulationResult
        ``status`` FAILED (with the cause in ``message``) on MuJoCo warnings, NaN, a slider
        leaving the dish or more contacts than the sensor reports; the time histories then stop
        at the last good sample.
    """
    settings = settings or MujocoSettings()
    wall0 = time.perf_counter()
    if not (isinstance(output_dt, (int, float)) and math.isfinite(output_dt) and output_dt > 0):
        raise ValueError(f"output_dt must be > 0, got {output_dt!r}")
    dt = settings.timestep
    every = int(round(output_dt / dt))
    if every < 1 or abs(every * dt - output_dt) > 1e-9 * output_dt:
        raise ValueError(f"output_dt ({output_dt!r} s) must be a whole multiple of the "
                         f"timestep ({dt!r} s)")
    if not (isinstance(ub0, (int, float)) and math.isfinite(ub0)):
        raise ValueError(f"ub0 must be a finite number [m], got {ub0!r}")
    plan = settings.plan_radius_for(structure)
    # the contact point lies (R + r_s)/R farther out than the pivot; keep the slider's
    # footprint on the dish
    capacity = (plan - _RIM_MARGIN) * structure.R / (structure.R + settings.slider_radius)
    if abs(ub0) >= capacity:
        raise ValueError(f"ub0 ({ub0!r} m) is beyond the dish capacity {capacity:.3f} m "
                         f"(plan radius {plan!r} m)")

    m = compile_model(structure, settings)
    d = mujoco.MjData(m)
    idx = _Indices(m, structure.rigid)
    _initial_state(m, d, structure, idx, ub0)

    nstep = int(math.floor(motion.duration / dt + 1e-9))
    nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    body_mass = m.body_mass.copy()
    acc = _Accumulator(structure, settings, idx, m)
    state0 = np.empty(nstate)
    mujoco.mj_getState(m, d, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    acc.set_initial(state0, d.sensordata.copy())

    status, message = Status.SUCCESS, "ok"
    k0 = 0
    last = None
    stepper = (_TangentStepper(m, d, idx) if idx.dish_mocap >= 0
               else _RolloutStepper(m, d))
    with stepper:
        while k0 < nstep:
            n = min(settings.chunk_steps, nstep - k0)
            ag = motion.accel_at((k0 + np.arange(n)) * dt)  # acts over step j
            xfrc = -body_mass[None, :, None] * ag[:, None, :]  # -m a_g on every body (n, nbody, 3)
            st, sd = stepper.steps(state0, xfrc)
            # the sensors of step j are computed at the state before it
            pre = np.vstack([state0[None, :], st[:-1]])
            bad_msg = _warning_message(d)
            finite = np.all(np.isfinite(st), axis=1) & np.all(np.isfinite(sd), axis=1)
            n_ok = n if finite.all() else int(np.argmin(finite))
            acc.add_chunk(pre[:n_ok], sd[:n_ok], ag[:n_ok], st[:n_ok], first_index=k0,
                          every=every)
            if bad_msg or n_ok < n:
                status = Status.FAILED
                parts = [bad_msg] if bad_msg else []
                if n_ok < n:
                    parts.append(f"NaN in the state at t = {(k0 + n_ok + 1) * dt:.6g} s")
                message = ("diverged: " + "; ".join(parts)
                           + f" (timestep {dt!r} s; MuJoCo would have reset the state)")
                break
            if acc.ub_h_max > capacity:
                status = Status.FAILED
                message = (f"isolator displacement {acc.ub_h_max:.3f} m exceeds the dish "
                           f"capacity {capacity:.3f} m (plan radius {plan!r} m)")
                break
            if acc.max_found >= _contact_slots(settings):
                status = Status.FAILED
                message = (f"{acc.max_found} simultaneous slider contacts: the contact sensor "
                           f"reports at most {_contact_slots(settings) - 1} reliably")
                break
            state0 = st[-1].copy()
            k0 += n
            last = state0
    if status is Status.SUCCESS and last is not None:
        # the final state, with its contact forces, closes the series
        mujoco.mj_setState(m, d, last, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        _place_dish(m, d, idx)
        mujoco.mj_forward(m, d)
        acc.add_final(last, d.sensordata.copy(), nstep, every)
    wall = time.perf_counter() - wall0
    params = dict(structure.as_dict())
    params.update({"mujoco_" + k: v for k, v in settings.resolved(structure).items()})
    cp = contact_parameters(structure, settings)
    params.update(
        ub0=ub0, output_dt=output_dt, mujoco_version=mujoco.__version__,
        mujoco_solref=list(cp["solref"]), mujoco_solimp=list(cp["solimp"]),
        mujoco_m_eff=cp["m_eff"], mujoco_nfacet=len(idx.dish_geoms), mujoco_nstep=acc.nsteps,
        mujoco_contacts_per_step_mean=acc.contacts_sum / max(acc.nsteps, 1),
        mujoco_contacts_per_step_max=acc.max_found,
        mujoco_stick_speed=settings.stick_speed,
    )
    return acc.result(status=status, message=message, params=params, wall_s=wall)


class _Accumulator:
    """Output samples, per-step peaks and energy terms."""

    def __init__(self, structure: Structure, settings: MujocoSettings, idx: _Indices,
                 m: mujoco.MjModel):
        self.s = structure
        self.settings = settings
        self.idx = idx
        self.dt = settings.timestep
        self.nq = m.nq
        self.c0 = np.array([0.0, 0.0, structure.R])
        self.samples: list[dict] = []
        self.p = dict(ub=0.0, ubx=0.0, V=0.0, f=0.0, Nmax=-math.inf, Nmin=math.inf,
                      uplift=0.0)
        self.work = dict(input=0.0, friction=0.0, viscous=0.0, normal=0.0)
        self.nsteps = 0
        self.contacts_sum = 0
        self.max_found = 0
        self.ub_h_max = 0.0
        self.e0 = None
        self.e_end = None
        self.events: list[dict] = []
        self._prev = None  # the last step of the previous chunk, for events across chunks

    # -- per-step quantities (vectorised over rows of states) ------------------------------
    def quantities(self, st: np.ndarray, sd: np.ndarray) -> dict:
        idx, s = self.idx, self.s
        qpos = st[:, 1:1 + self.nq]
        qvel = st[:, 1 + self.nq:]
        ub = qpos[:, idx.base_q]
        vb = qvel[:, idx.base_v]
        if idx.col_q is None:
            u = np.zeros_like(ub)
            ud = np.zeros_like(ub)
        else:
            u = qpos[:, idx.col_q]
            ud = qvel[:, idx.col_v]
        fc, dist, nrm, t1 = _contact_arrays(sd[:, idx.sens])
        t2 = np.cross(nrm, t1)
        # the sensor's contact-frame force is that of the slider (its geom1) on the dish, the
        # normal pointing from the slider into the dish: the force on the slider is minus it
        N_i = fc[:, :, 0]
        active = N_i != 0
        F_n = -(N_i[..., None] * nrm).sum(axis=1)
        F_t = -(fc[:, :, 1:2] * t1 + fc[:, :, 2:3] * t2).sum(axis=1)
        N = N_i.sum(axis=1)
        F = F_n + F_t
        f = -F[:, :2]  # eq. 3: the force the bearing resists with (on the base: -f)
        if idx.col_q is None:
            # rigid: the superstructure rides on the base; the force it needs is m_s/m of
            # the bearing's net horizontal force (the T0 -> 0 limit of K u + C u_dot)
            V = (s.m_s / s.m_total) * f
        else:
            V = s.k * u[:, :2] + s.c * ud[:, :2]
        # slip speed: the slider's velocity in the tangent plane of the pivot sphere
        n_hat = self.c0 - ub
        n_hat /= np.linalg.norm(n_hat, axis=1, keepdims=True)
        v_t = vb - (vb * n_hat).sum(axis=1, keepdims=True) * n_hat
        speed = np.linalg.norm(v_t, axis=1)
        phase = np.where(N <= 0, int(Phase.FLIGHT),
                         np.where(speed < self.settings.stick_speed, int(Phase.STICK),
                                  int(Phase.SLIP)))
        return dict(t=st[:, 0], ub=ub, vb=vb, u=u, N=N, f=f, F_t=F_t, F_n=F_n, V=V,
                    phase=phase, nfound=active.sum(axis=1), dist=dist, active=active,
                    qvel=qvel, qpos=qpos, speed=speed)

    def mechanical_energy(self, st: np.ndarray, sd: np.ndarray) -> tuple[float, float, float]:
        """Kinetic and potential energy of one state (relative motion) [J].

        Potential: gravity, column strain about the unstretched springs, and the contact
        springs ``k_v delta^2 / 2`` of the active contacts.
        """
        s, idx = self.s, self.idx
        q = self.quantities(st[None, :], sd[None, :])
        qpos, qvel = q["qpos"][0], q["qvel"][0]
        vb = qvel[idx.base_v]
        zb = qpos[idx.base_q[2]]
        if idx.col_q is None:
            ke = 0.5 * s.m_total * vb @ vb
            pe = s.m_total * G * zb
        else:
            u = qpos[idx.col_q]
            vs = vb + qvel[idx.col_v]
            ke = 0.5 * s.m_b * vb @ vb + 0.5 * s.m_s * vs @ vs
            uz0 = s.m_s * G / s.kz  # static compression
            pe = (s.m_b * G * zb + s.m_s * G * (zb + u[2])
                  + 0.5 * s.k * (u[0] ** 2 + u[1] ** 2) + 0.5 * s.kz * (u[2] - uz0) ** 2)
        pen = np.where(q["active"][0], np.maximum(-q["dist"][0], 0.0), 0.0)
        pe_contact = 0.5 * s.kv_eff * float((pen ** 2).sum())
        return float(ke), float(pe), pe_contact

    def set_initial(self, state: np.ndarray, sensordata: np.ndarray) -> None:
        self.e0 = self.mechanical_energy(state, sensordata)

    def add_chunk(self, pre, sd, ag, post, *, first_index: int, every: int) -> None:
        """Steps ``first_index ..``: states before each step, their sensors, the states after."""
        if pre.shape[0] == 0:
            return
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging run's last steps
            self._add_chunk(pre, sd, ag, post, first_index=first_index, every=every)

    def _add_chunk(self, pre, sd, ag, post, *, first_index: int, every: int) -> None:
        q = self.quantities(pre, sd)
        k = np.arange(pre.shape[0]) + first_index
        self._append(q, np.nonzero(k % every == 0)[0])
        self._events(q)
        self._peaks(q)
        self._work(q, ag, post)
        self.nsteps += pre.shape[0]
        self.contacts_sum += int(q["nfound"].sum())
        self.max_found = max(self.max_found, int(q["nfound"].max()))
        self.ub_h_max = self.p["ub"]

    def add_final(self, state, sensordata, nstep: int, every: int) -> None:
        q = self.quantities(state[None, :], sensordata[None, :])
        if nstep % every == 0:
            self._append(q, np.array([0]))
        self._peaks(q)
        self.e_end = self.mechanical_energy(state, sensordata)

    def _append(self, q, sel):
        if sel.size:
            self.samples.append({k: q[k][sel] for k in
                                 ("t", "ub", "vb", "u", "N", "f", "F_t", "F_n", "V", "phase")})

    def _peaks(self, q):
        p = self.p
        p["ub"] = max(p["ub"], float(np.linalg.norm(q["ub"][:, :2], axis=1).max()))
        p["ubx"] = max(p["ubx"], float(np.abs(q["ub"][:, 0]).max()))
        p["V"] = max(p["V"], float(np.linalg.norm(q["V"], axis=1).max()))
        p["f"] = max(p["f"], float(np.linalg.norm(q["f"], axis=1).max()))
        p["Nmax"] = max(p["Nmax"], float(q["N"].max()))
        p["Nmin"] = min(p["Nmin"], float(q["N"].min()))
        p["uplift"] += float((q["N"] <= 0).sum()) * self.dt

    def _work(self, q, ag, post):
        """Work of the inertial field, friction, dashpots and normal forces over the steps [J].

        Forces act over each step; the displacement of a step is ``dt`` times the velocity
        after it (semi-implicit Euler, MuJoCo's ``Euler`` integrator).
        """
        dt, idx, s = self.dt, self.idx, self.s
        v = post[:, 1 + self.nq:]
        vb = v[:, idx.base_v]
        if idx.col_q is None:
            self.work["input"] += float(-(s.m_total * (ag * vb).sum(axis=1)).sum() * dt)
        else:
            ud = v[:, idx.col_v]
            vs = vb + ud
            self.work["input"] += float(-(s.m_b * (ag * vb).sum(axis=1)
                                          + s.m_s * (ag * vs).sum(axis=1)).sum() * dt)
            self.work["viscous"] += float((s.c * (ud[:, :2] ** 2).sum(axis=1)
                                           + s.cz * ud[:, 2] ** 2).sum() * dt)
        self.work["friction"] += float(-(q["F_t"] * vb).sum() * dt)
        self.work["normal"] += float((q["F_n"] * vb).sum() * dt)

    def _events(self, q) -> None:
        """Stick/slip/liftoff/impact events from the phase changes between consecutive steps.

        Each is located by linear interpolation between the two steps that bracket it: stick
        and slip where the slip speed crosses ``stick_speed``; liftoff and impact where the
        pivot's penetration of the pivot sphere, ``|q - C0| - R`` (the contact's signed
        distance on the tangent-plane dish), crosses zero, or, where it does not change sign
        between the two steps (facet sag, or a contact whose force reached zero while still
        touching), where the contact force does. ``ub_x``, ``ub_y`` are interpolated alike.
        """
        pen = np.linalg.norm(q["ub"] - self.c0, axis=1) - self.s.R
        cur = dict(t=q["t"], phase=q["phase"], speed=q["speed"], N=q["N"], pen=pen,
                   ub=q["ub"][:, :2])
        if self._prev is not None:
            cur = {k: np.concatenate([self._prev[k], v]) for k, v in cur.items()}
        self._prev = {k: v[-1:] for k, v in cur.items()}
        ph = cur["phase"]
        for i in np.flatnonzero(ph[1:] != ph[:-1]):
            a, b = int(ph[i]), int(ph[i + 1])
            if b == Phase.FLIGHT:
                kind = "liftoff"
            elif a == Phase.FLIGHT:
                kind = "impact"
            else:
                kind = "slip" if b == Phase.SLIP else "stick"
            if kind in ("slip", "stick"):
                y0, y1 = cur["speed"][i] - self.settings.stick_speed, \
                    cur["speed"][i + 1] - self.settings.stick_speed
            elif cur["pen"][i] * cur["pen"][i + 1] < 0:
                y0, y1 = cur["pen"][i], cur["pen"][i + 1]
            else:
                y0, y1 = cur["N"][i], cur["N"][i + 1]
            w = float(np.clip(y0 / (y0 - y1), 0.0, 1.0)) if y0 != y1 else 1.0
            ub = (1 - w) * cur["ub"][i] + w * cur["ub"][i + 1]
            self.events.append({"t": float((1 - w) * cur["t"][i] + w * cur["t"][i + 1]),
                                "kind": kind, "ub_x": float(ub[0]), "ub_y": float(ub[1])})

    def result(self, *, status, message, params, wall_s) -> SimulationResult:
        cat = {k: np.concatenate([smp[k] for smp in self.samples]) for k in self.samples[0]}
        p = self.p
        peaks = compute_peaks(ub_h_norm_max=p["ub"], ubx_max=p["ubx"], V_max=p["V"],
                              f_max=p["f"], N_max=p["Nmax"], N_min=p["Nmin"],
                              uplift_s=p["uplift"], structure=self.s)
        return SimulationResult(
            t=cat["t"], ub=cat["ub"], vb=cat["vb"], u=cat["u"], N=cat["N"], f=cat["f"],
            f_mu=cat["F_t"], f_pend=-cat["F_n"][:, :2], V=cat["V"], phase=cat["phase"],
            peaks=peaks, energy=self._energy(), status=status, message=message,
            engine="mujoco", case="mujoco", params=params,
            warnings=[] if status is Status.SUCCESS else [message], wall_s=wall_s, events=self.events)

    def _energy(self) -> dict:
        """Energy balance [J] (PHYSICS.md §7): input = kinetic + potential + friction + viscous
        + impact + residual. ``impact`` is the energy the contact's normal damping took: the
        work of the normal forces not stored in the contact spring. The potential is taken
        relative to the initial state."""
        keys = ("input", "kinetic", "potential", "friction", "viscous", "impact", "residual",
                "relative_residual")
        if self.e0 is None or self.e_end is None:
            return {k: float("nan") for k in keys}
        ke, pe, pc = self.e_end
        ke0, pe0, pc0 = self.e0
        w = self.work
        out = {"input": w["input"], "kinetic": ke - ke0, "potential": pe - pe0 + pc - pc0,
               "friction": w["friction"], "viscous": w["viscous"],
               # normal-force work not stored in the contact springs: the contact damping
               "impact": -w["normal"] - (pc - pc0)}
        rest = sum(out[k] for k in ("kinetic", "potential", "friction", "viscous", "impact"))
        out["residual"] = out["input"] - rest
        scale = max(abs(out["input"]), abs(out["friction"]) + abs(out["kinetic"])
                    + abs(out["potential"]), 1e-30)
        out["relative_residual"] = out["residual"] / scale
        return out


def write_mjcf(folder, structure: Structure | None = None,
               settings: MujocoSettings | None = None) -> None:
    """Write the model (``fps_single_storey.xml``) and a ``scene.xml`` into ``folder``.

    The model is ``build_spec(structure, settings).to_xml()``; the scene includes it and adds a
    floor, lights and a camera, Menagerie style. Defaults: the paper's structure, the default
    settings.
    """
    from pathlib import Path

    from .results import atomic_write_text

    structure = structure or Structure()
    spec = build_spec(structure, settings or MujocoSettings())
    folder = Path(folder)
    atomic_write_text(folder / "fps_single_storey.xml", spec.to_xml())
    scene = mujoco.MjSpec()
    scene.modelname = "fps_single_storey scene"
    scene.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    scene.visual.headlight.ambient = [0.3, 0.3, 0.3]
    tex = scene.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                            builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=300, height=300,
                            rgb1=[0.2, 0.3, 0.4], rgb2=[0.1, 0.2, 0.3])
    mat = scene.add_material(name="grid", texrepeat=[5, 5], reflectance=0.2)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    scene.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1])
    scene.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                             pos=[0, 0, -0.25], material="grid", contype=0, conaffinity=0)
    xml = scene.to_xml()
    # the scene includes the model file (an <include> is not an MjSpec element)
    xml = xml.replace("<worldbody>", '<include file="fps_single_storey.xml"/>\n\n  <worldbody>', 1)
    atomic_write_text(folder / "scene.xml", xml)

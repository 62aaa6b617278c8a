"""The run loop of the MuJoCo engine: :func:`simulate`."""

from __future__ import annotations

import copy
import math
import time

import mujoco
import numpy as np

from fps_mj.core.results import SimulationResult, Status, capacity_message
from fps_mj.core.runspec import OUTPUT_DT
from fps_mj.core.structure import ParameterError, Structure

from .model import compile_model, contact_slots
from .observe import Accumulator, ModelIndex
from .settings import MujocoSettings, contact_parameters
from .settings import capacity as dish_capacity
from .stepping import RolloutStepper, TangentStepper, place_dish, warning_message


def place_at_rest(m: mujoco.MjModel, d: mujoco.MjData, structure: Structure,
                   idx: ModelIndex, ub0: float) -> None:
    """Place the base at ``ub_x = ub0`` on the pivot sphere, pressed in by the static deflection.

    The geometric gap to the dish (facets deviate from the sphere by up to h^2/(8R)) is
    measured with :func:`mujoco.mj_geomDistance` and closed along the radius, then the static
    penetration ``W n_z / k_v`` is added, so the run starts in vertical static equilibrium.
    """
    R = structure.R
    s = ub0 / R
    if abs(s) >= 1:
        raise ParameterError(f"ub0 must be smaller than R = {R!r} [m], got {ub0!r}",
                             argument="ub0", value=ub0)
    c0 = np.array([0.0, 0.0, R])
    u = np.array([s, 0.0, -math.sqrt(1 - s * s)])  # unit vector C0 -> pivot
    delta = structure.W * math.sqrt(1 - s * s) / structure.kv_eff
    rho = R
    m_gap = gap_model(m, idx)
    for _ in range(3):
        q = c0 + rho * u
        d.qpos[:] = m.qpos0
        d.qpos[idx.base_q] = q
        place_dish(m, d, idx)
        gap = slider_gap(m_gap, d, idx)
        rho += gap
    rho += delta
    d.qpos[idx.base_q] = c0 + rho * u
    d.qvel[:] = 0.0
    place_dish(m, d, idx)
    mujoco.mj_forward(m, d)


def gap_model(m: mujoco.MjModel, idx: ModelIndex) -> mujoco.MjModel:
    """A copy of ``m`` whose slider (and its explicit pairs) carry a 5 mm margin, so that its
    collision reports the slider-dish distance within 5 mm; ``m`` itself is not changed."""
    g = idx.slider_geom
    mg = copy.copy(m)
    mg.geom_margin[g] = 0.005
    pairs = [i for i in range(m.npair) if g in (m.pair_geom1[i], m.pair_geom2[i])]
    mg.pair_margin[pairs] = 0.005  # explicit pairs carry their own margin
    return mg


def slider_gap(m_gap: mujoco.MjModel, d: mujoco.MjData, idx: ModelIndex) -> float:
    """Smallest signed distance between the slider and the dish [m].

    Taken from MuJoCo's own collision, run on ``m_gap`` (:func:`gap_model`: a 5 mm margin on
    the slider; a wider one lets a height field's 50-contact cap drop the nearest cells), so
    it is the distance the simulation sees for every dish kind;
    ``mj_geomDistance`` is not used because it misreports height fields (measured:
    +28 mm for a slider 0.1 mm inside a 0.01 m grid).
    """
    g = idx.slider_geom
    mujoco.mj_forward(m_gap, d)
    dists = [d.contact[i].dist for i in range(d.ncon)
             if g in (d.contact[i].geom1, d.contact[i].geom2)]
    if not dists:
        raise RuntimeError("no dish geometry within 5 mm of the slider")
    return float(min(dists))


def simulate(structure: Structure, motion, *, ub0: float = 0.0, output_dt: float = OUTPUT_DT,
             settings: MujocoSettings | None = None) -> SimulationResult:
    """Simulate ``structure`` on its FPS bearing under ``motion`` with MuJoCo.

    Parameters
    ----------
    structure : Structure
    motion : fps_mj.core.ground_motion.GroundMotion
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
        ``status`` FAILED (with the cause in ``message``) on MuJoCo warnings, NaN, more
        contacts than the sensor reports, or (rim ``fail``) the isolator reaching its
        displacement capacity ``Structure.capacity`` (the message names the time, located by
        linear interpolation between the two steps that bracket it, and the displacement);
        the time histories then stop at the last good sample.
    """
    settings = settings or MujocoSettings()
    wall0 = time.perf_counter()
    if not (isinstance(output_dt, (int, float)) and math.isfinite(output_dt) and output_dt > 0):
        raise ParameterError(f"output_dt must be > 0, got {output_dt!r}")
    dt = settings.timestep
    every = int(round(output_dt / dt))
    if every < 1 or abs(every * dt - output_dt) > 1e-9 * output_dt:
        raise ParameterError(f"output_dt ({output_dt!r} s) must be a whole multiple of the "
                         f"timestep ({dt!r} s)")
    if not (isinstance(ub0, (int, float)) and math.isfinite(ub0)):
        raise ParameterError(f"ub0 must be a finite number [m], got {ub0!r}")
    plan = settings.plan_radius_for(structure)
    capacity = dish_capacity(structure, settings)
    if abs(ub0) >= capacity:
        raise ParameterError(f"ub0 ({ub0!r} m) is beyond the dish capacity {capacity:.3f} m "
                         f"(plan radius {plan!r} m)")

    m = compile_model(structure, settings)
    if structure.velocity_law:
        # the stepping kernel writes the pair's friction: a private copy of the cached model
        m = copy.copy(m)
    d = mujoco.MjData(m)
    idx = ModelIndex(m, structure.rigid, structure)
    place_at_rest(m, d, structure, idx, ub0)

    nstep = int(math.floor(motion.duration / dt + 1e-9))
    nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    body_mass = m.body_mass.copy()
    acc = Accumulator(structure, settings, idx, m)
    state0 = np.empty(nstate)
    mujoco.mj_getState(m, d, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    acc.set_initial(state0, d.sensordata.copy())

    status, message = Status.SUCCESS, "ok"
    k0 = 0
    last = None
    stepper = (TangentStepper(m, d, idx) if idx.dish_mocap >= 0
               else RolloutStepper(m, d))
    with stepper:
        while k0 < nstep:
            n = min(settings.chunk_steps, nstep - k0)
            ag = motion.accel_at((k0 + np.arange(n)) * dt)  # acts over step j
            xfrc = -body_mass[None, :, None] * ag[:, None, :]  # -m a_g on every body (n, nbody, 3)
            st, sd = stepper.steps(state0, xfrc)
            # the sensors of step j are computed at the state before it
            pre = np.vstack([state0[None, :], st[:-1]])
            bad_msg = warning_message(d)
            finite = np.all(np.isfinite(st), axis=1) & np.all(np.isfinite(sd), axis=1)
            n_fin = n if finite.all() else int(np.argmin(finite))
            n_ok = n_fin
            # rim "fail": the first step whose end state reaches the capacity ends the run
            cap_hit = None
            if structure.rim == "fail":
                rho = np.hypot(st[:n_ok, 1 + idx.base_q[0]], st[:n_ok, 1 + idx.base_q[1]])
                over = np.flatnonzero(rho >= capacity)
                if over.size:
                    j = int(over[0])
                    rho0 = float(np.hypot(*pre[j, 1 + idx.base_q[:2]]))
                    w = (capacity - rho0) / (float(rho[j]) - rho0) if rho[j] > rho0 else 1.0
                    w = min(max(w, 0.0), 1.0)
                    ub_hit = ((1 - w) * pre[j, 1 + idx.base_q[:2]]
                              + w * st[j, 1 + idx.base_q[:2]])
                    cap_hit = ((k0 + j + w) * dt, ub_hit)
                    n_ok = j + 1
            acc.add_chunk(pre[:n_ok], sd[:n_ok], ag[:n_ok], st[:n_ok], first_index=k0,
                          every=every)
            if bad_msg or n_fin < n and cap_hit is None:
                status = Status.FAILED
                parts = [bad_msg] if bad_msg else []
                if n_fin < n:
                    parts.append(f"NaN in the state at t = {(k0 + n_fin + 1) * dt:.6g} s")
                message = ("diverged: " + "; ".join(parts)
                           + f" (timestep {dt!r} s; MuJoCo would have reset the state)")
                break
            if cap_hit is not None:
                status = Status.FAILED
                message = capacity_message(capacity, cap_hit[0], float(np.hypot(*cap_hit[1])))
                acc.events.append({"t": cap_hit[0], "kind": "capacity",
                                   "ub_x": float(cap_hit[1][0]), "ub_y": float(cap_hit[1][1])})
                break
            if acc.ub_h_max > capacity + settings.slider_radius:
                # rim "impact": the slider's centre went past the ring's surface (the
                # ring's contact, a plane, cannot hold it any more)
                status = Status.FAILED
                message = (f"isolator displacement {acc.ub_h_max:.3f} m: the slider passed "
                           f"through the restrainer ring at u_cap = {capacity:.3f} m")
                break
            if acc.max_found >= contact_slots(settings):
                status = Status.FAILED
                message = (f"{acc.max_found} simultaneous slider contacts: the contact sensor "
                           f"reports at most {contact_slots(settings) - 1} reliably")
                break
            state0 = st[-1].copy()
            k0 += n
            last = state0
    if status is Status.SUCCESS and last is not None:
        # the final state, with its contact forces, closes the series
        mujoco.mj_setState(m, d, last, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        place_dish(m, d, idx)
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
    if structure.velocity_law:
        # docs/physics.md §8: when the coefficient is set, for reading a run's files
        params["mujoco_friction_update"] = ("slider_dish pair_friction = mu(v_k, N_k-1) before "
                                            "each mj_step (one-step lag)")
    return acc.result(status=status, message=message, params=params, wall_s=wall)


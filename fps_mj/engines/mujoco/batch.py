"""Several single-storey runs stepped together in one MuJoCo model (sweeps; issue 13).

A sweep over periods or friction runs many structures under one ground motion with the same
engine settings. Each MuJoCo step of the small single-storey model is mostly fixed cost, so
:func:`simulate_many` attaches the runs' models to one :class:`mujoco.MjSpec`, each under its
own name prefix, and steps them together with the several-dish loop
(:func:`~fps_mj.engines.mujoco.stepping.multi_tangent_kernel`):

- each run keeps its own explicit slider-dish pair; the sliders' automatic contacts are
  switched off, so that no slider touches another run's (infinite) tangent plane;
- MuJoCo's constraint islands are switched on, so that each run's contact is solved on its
  own, with its own iterations and line search: the arithmetic of the run alone. The states,
  and so every output, are those of :func:`~fps_mj.engines.mujoco.run.simulate` to the last
  bit over the 12 s of ``tests/test_mujoco_batch.py``; over whole records a run now and then
  parts from its lone self in the last bits (measured: peaks within 2e-11 relative on random
  rows of the 1,008-run sweep of ``benchmarks/bench_sweep.py --thousand``, which reruns them
  with ``fps-mj simulate``; the cause, somewhere in MuJoCo's shared solve, is not found: it is
  not the solver's tolerance scale, which uses ``nv``).

Each run's outputs, events, peaks and energy are taken by its own
:class:`~fps_mj.engines.mujoco.run.Session` (:meth:`~fps_mj.engines.mujoco.run.Session.absorb`)
from its slice of the shared states and sensors. Runs the shared loop does not cover (another
dish or slider, the velocity friction law, the restrainer ring; :func:`batchable`) run one by
one. A MuJoCo warning or a NaN anywhere in the batch reruns its runs one by one, so that each
failure is its own run's, with its own message.
"""

from __future__ import annotations

import dataclasses
import time

import mujoco
import numpy as np

from fps_mj.core.results import SimulationResult
from fps_mj.core.runspec import OUTPUT_DT
from fps_mj.core.structure import Structure

from .model import build_spec, set_options
from .run import Session, simulate
from .settings import MujocoSettings
from .stepping import MultiTangentStepper, warning_message

#: Most runs in one shared model. The cost of a system-step falls from 1 to 2-4 runs and rises
#: again beyond 8 (MuJoCo's dense matrices grow with the square of the degrees of freedom;
#: ``benchmarks/bench_sweep.py --batch-kernel`` measures it).
MAX_BATCH = 4


def batchable(structure, settings: MujocoSettings) -> bool:
    """Whether ``structure`` can share a model with other runs under ``settings``: the
    single-storey structure on the tangent-plane dish with a sphere slider and its explicit
    slider-dish pair, Coulomb friction, no restrainer ring, and a flexible, damped
    superstructure.

    The last condition keeps the shared model's arithmetic the run's own: MuJoCo's Euler step
    treats joint damping implicitly for every degree of freedom as soon as one is damped, so
    a rigid or undamped run (no damped joint of its own) stepped beside damped ones would take
    another path (measured: a rigid run's ub differs by 1.2e-8 m after 10 s of Corralitos,
    and by 7e-16 m beside another rigid run, where damped runs agree to the bit)."""
    return (isinstance(structure, Structure) and settings.dish == "tangent"
            and settings.slider == "sphere" and settings.friction_relaxation_steps is not None
            and not structure.velocity_law and structure.rim != "impact"
            and not structure.rigid and structure.c > 0)


def _models(structures, settings: MujocoSettings):
    """Each run's own model (compiled from :func:`build_spec`, as the engine's, less what only
    a viewer draws) and the shared model of them all; each run's spec is built once and serves
    both."""
    spec = mujoco.MjSpec()
    spec.modelname = "fps_single_storey_batch"
    set_options(spec, settings)
    # one island per run: each run's constraints solved on their own (module docstring)
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    solo = []
    for i, structure in enumerate(structures):
        child = build_spec(structure, settings)
        # no viewer shows these models: the drawn dish (a mesh of ~8,000 vertices) and
        # column go (they carry no mass and collide with nothing; outputs unchanged, tested);
        # measured ~15 % less time per run in a batch of 4 (MuJoCo's per-geom kinematics,
        # the mesh's compile)
        child.delete(child.geom("dish_visual"))
        child.delete(child.mesh("dish_visual"))
        if not structure.rigid:
            child.delete(child.geom("column"))
        solo.append(child.compile())
        # the explicit slider_dish pair is the only contact of each run
        child.geom("slider").conaffinity = 0
        for excl in list(child.excludes):
            child.delete(excl)
        spec.attach(child, frame=spec.worldbody.add_frame(), prefix=f"r{i}_")
    return solo, spec.compile()


class _Slice:
    """Where run ``i``'s own model (``solo``) lies in the shared one (``m``)."""

    def __init__(self, m: mujoco.MjModel, solo: mujoco.MjModel, i: int):
        pre = f"r{i}_"
        q, v = [], []
        for j in range(solo.njnt):
            jb = m.joint(pre + solo.joint(j).name)
            nq = (solo.jnt_qposadr[j + 1] if j + 1 < solo.njnt else solo.nq) - solo.jnt_qposadr[j]
            nv = (solo.jnt_dofadr[j + 1] if j + 1 < solo.njnt else solo.nv) - solo.jnt_dofadr[j]
            q.extend(range(jb.qposadr[0], jb.qposadr[0] + nq))
            v.extend(range(jb.dofadr[0], jb.dofadr[0] + nv))
        self.qpos, self.qvel = np.array(q), np.array(v)
        #: columns of the shared (time, qpos, qvel) rows that make this run's rows
        self.state_cols = np.concatenate([[0], 1 + self.qpos, 1 + m.nq + self.qvel])
        sens = []
        for s in range(solo.nsensor):
            sb = m.sensor(pre + solo.sensor(s).name)
            sens.extend(range(sb.adr[0], sb.adr[0] + sb.dim[0]))
        self.sensors = np.array(sens)
        self.dish_mocap = int(m.body_mocapid[m.body(pre + "dish").id])


def simulate_many(structures, motion, *, ub0: float = 0.0, output_dt: float = OUTPUT_DT,
                  settings: MujocoSettings | None = None) -> list[SimulationResult]:
    """:func:`~fps_mj.engines.mujoco.run.simulate` for each structure under one motion, with
    the batchable runs (:func:`batchable`) stepped together, :data:`MAX_BATCH` at a time.

    Parameters
    ----------
    structures : sequence of Structure
    motion : fps_mj.core.ground_motion.GroundMotion
        Ground acceleration [m/s^2] shared by the runs.
    ub0 : float
        Initial isolator displacement along x [m], of every run.
    output_dt : float
        Output sample interval [s].
    settings : MujocoSettings, optional

    Returns
    -------
    list of SimulationResult
        In the order of ``structures``, each the one :func:`simulate` returns for it (its
        ``wall_s`` the run's share of the batch's time; ``params["mujoco_batch"]`` the number
        of runs stepped together).
    """
    settings = settings or MujocoSettings()
    structures = list(structures)
    results: list[SimulationResult | None] = [None] * len(structures)
    group = [i for i, s in enumerate(structures) if batchable(s, settings)]
    for i, s in enumerate(structures):
        if i not in group:
            results[i] = simulate(s, motion, ub0=ub0, output_dt=output_dt, settings=settings)
    for k in range(0, len(group), MAX_BATCH):
        part = group[k:k + MAX_BATCH]
        done = (_run_batch([structures[i] for i in part], motion, ub0=ub0,
                           output_dt=output_dt, settings=settings) if len(part) > 1 else None)
        if done is None:  # one run, or the batch met a warning or a NaN: one by one
            done = [simulate(structures[i], motion, ub0=ub0, output_dt=output_dt,
                             settings=settings) for i in part]
        for i, r in zip(part, done):
            results[i] = r
    return results


def _run_batch(structures, motion, *, ub0, output_dt, settings) -> list | None:
    """The runs of ``structures`` stepped together; None if MuJoCo warned or a state became
    non-finite anywhere in the batch."""
    wall0 = time.perf_counter()
    solo, m = _models(structures, settings)
    sessions = [Session(s, motion, ub0=ub0, output_dt=output_dt, settings=settings, model=ms)
                for s, ms in zip(structures, solo)]
    d = mujoco.MjData(m)
    slices = [_Slice(m, sess.model, i) for i, sess in enumerate(sessions)]
    for sess, sl in zip(sessions, slices):  # each run placed at rest by its own Session
        d.qpos[sl.qpos] = sess.data.qpos
        d.qvel[sl.qvel] = sess.data.qvel
        d.mocap_pos[sl.dish_mocap] = sess.data.mocap_pos[sess.index.dish_mocap]
        d.mocap_quat[sl.dish_mocap] = sess.data.mocap_quat[sess.index.dish_mocap]
    mujoco.mj_forward(m, d)
    stepper = MultiTangentStepper(
        m, d, np.array([sl.qpos[sess.index.base_q] for sess, sl in zip(sessions, slices)]),
        np.array([sl.dish_mocap for sl in slices]), np.zeros((len(sessions), 2)),
        np.array([sess.index.dish_zc for sess in sessions]),
        np.array([sess.index.dish_radius for sess in sessions]))
    body_mass = m.body_mass.copy()
    lead = sessions[0]
    try:
        while not all(sess.done for sess in sessions):
            ag = lead.next_accel(settings.chunk_steps)
            xfrc = -body_mass[None, :, None] * ag[:, None, :]
            st, sd = stepper.steps(None, xfrc)
            if warning_message(d) is not None or not np.isfinite(st).all():
                return None
            for sess, sl in zip(sessions, slices):
                if not sess.done:
                    sess.absorb(st[:, sl.state_cols], sd[:, sl.sensors], ag, None)
            if lead.done and lead.k < lead.nstep:
                # the lead run failed (capacity): the record goes on for the others
                lead = next((s for s in sessions if not s.done), lead)
    finally:
        for sess in sessions:
            sess.close()
    results = []
    share = (time.perf_counter() - wall0) / len(sessions)
    for sess, sl in zip(sessions, slices):
        # the final sample's forward sees what the run alone would leave: its last step's
        # inertial forces and accelerations (the warm start)
        sess.leave_as_stepped(ag[-1], d.qacc_warmstart[sl.qvel])
        r = sess.result()
        r.params["mujoco_batch"] = len(sessions)
        results.append(dataclasses.replace(r, wall_s=share))
    return results


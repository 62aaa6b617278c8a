"""Wall time of the MuJoCo frame model (three bearings) on Corralitos x+z (40 s of record).

Usage::

    python benchmarks/bench_mujoco_frame.py [--repeat 3] [--structure frame4-fb]
                                            [--stiffness kernel] [--timestep H]

Prints, per structure and stiffness path (``tendons``: the model's fixed tendons;
``kernel``: the same forces applied by the stepping kernel): the start-up (condensation and
tendons, MjSpec build and compile, cold, once), the per-run setup (placing the gravity state),
the solving (stepping plus outputs) as the best of ``--repeat``, steps per second and the
real-time factor. numba's first compilation of the kernel is excluded (a short run first).
Issue 10's target: at least 50x real time (<= 0.8 s for the 40 s record). Public tools only:
MuJoCo, numba, numpy.
"""

from __future__ import annotations

import argparse
import time

from fps_mj.core import ground_motion
from fps_mj.core.frame import BUILTIN_FRAMES, load_frame
from fps_mj.engines.mujoco import frame_model as fmod
from fps_mj.engines.mujoco import frame_run
from fps_mj.engines.mujoco.settings import MujocoSettings


def bench(name: str, stiffness: str, motion, repeat: int, timestep: float | None) -> dict:
    s = load_frame(name)
    fmod.frame_dofs.cache_clear()
    frame_run.compiled_frame.cache_clear()
    t0 = time.perf_counter()
    dofs = fmod.frame_dofs(s)
    settings = (MujocoSettings(timestep=timestep) if timestep else fmod.frame_settings(s))
    frame_run.compiled_frame(s, settings, stiffness == "tendons")
    t_start = time.perf_counter() - t0
    frame_run.simulate_frame(s, ground_motion.free(0.01), settings=settings,
                             stiffness=stiffness)  # numba JIT / cache load, untimed
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = frame_run.simulate_frame(s, motion, settings=settings, stiffness=stiffness)
        wall = time.perf_counter() - t0
        if best is None or wall < best[0]:
            best = (wall, r)
    wall, r = best
    p = r.result.params
    return {"name": name, "stiffness": stiffness, "start": t_start, "wall": wall,
            "setup": p["setup_s"], "solve": p["solve_s"], "nstep": p["mujoco_nstep"],
            "h": settings.timestep, "h_omega": settings.timestep * dofs.omega_max,
            "ok": r.success, "message": r.result.message, "peaks": r.result.peaks}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--structure", choices=BUILTIN_FRAMES, action="append")
    ap.add_argument("--stiffness", choices=frame_run.STIFFNESS, action="append")
    ap.add_argument("--timestep", type=float, default=None,
                    help="time step [s] (default: the model's stable_timestep)")
    a = ap.parse_args()
    motion = ground_motion.load_record("corralitos", components="xz")
    print(f"Corralitos x+z: {motion.duration:g} s of record; best of {a.repeat}")
    for name in a.structure or BUILTIN_FRAMES:
        for stiffness in a.stiffness or frame_run.STIFFNESS:
            b = bench(name, stiffness, motion, a.repeat, a.timestep)
            print(f"[{name}, {stiffness}] {'ok' if b['ok'] else b['message']}; h = "
                  f"{b['h'] * 1e3:g} ms (h omega_max = {b['h_omega']:.2f}), {b['nstep']} steps")
            print(f"  start-up (condense, build, compile; once): {b['start']:.3f} s")
            print(f"  run: {b['wall']:.3f} s wall = setup {b['setup']:.3f} s + solving "
                  f"{b['solve']:.3f} s; {b['nstep'] / b['solve']:,.0f} steps/s, "
                  f"{b['solve'] / b['nstep'] * 1e6:.1f} us/step, "
                  f"{motion.duration / b['wall']:.1f}x real time")
            print(f"  peaks: ub {b['peaks']['ub_max_m']:.4f} m, N_max/W "
                  f"{b['peaks']['N_max_over_W']:.4f}, V/(m_s g) {b['peaks']['V_max_over_msg']:.4f}")


if __name__ == "__main__":
    main()

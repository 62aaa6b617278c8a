"""Wall time of the MuJoCo engine on Corralitos, three components (40 s of record).

Usage::

    python benchmarks/bench_mujoco.py [--repeat 3] [--timestep 5e-4] [--facet-size F]
                                      [--slider-radius R] [--noslip N] [--impratio I]

Prints the model compile time (cold, once), the wall time of ``simulate`` with the compiled
model cached (the best of ``--repeat``), steps per second, real-time factor, contacts per step,
and the settings used. Runs on one thread (MuJoCo rollout with nthread=0).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from fps_mj import ground_motion
from fps_mj.mujoco_engine import MujocoSettings, compile_model, simulate
from fps_mj.scenario import Structure


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--record", default="corralitos")
    p.add_argument("--components", default="xyz")
    p.add_argument("--T0", type=float, default=0.5)
    p.add_argument("--timestep", type=float, default=None)
    p.add_argument("--facet-size", type=float, default=None)
    p.add_argument("--slider-radius", type=float, default=None)
    p.add_argument("--noslip", type=int, default=None)
    p.add_argument("--impratio", type=float, default=None)
    p.add_argument("--dish", default=None)
    args = p.parse_args()

    kw = {k: v for k, v in dict(timestep=args.timestep, facet_size=args.facet_size,
                                slider_radius=args.slider_radius,
                                noslip_iterations=args.noslip, impratio=args.impratio,
                                dish=args.dish).items() if v is not None}
    settings = MujocoSettings(**kw)
    structure = Structure(T0=args.T0)
    motion = ground_motion.load_record(args.record, components=args.components)

    t0 = time.perf_counter()
    compile_model(structure, settings)
    t_compile = time.perf_counter() - t0
    best = None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = simulate(structure, motion, settings=settings)
        wall = time.perf_counter() - t0
        best = wall if best is None else min(best, wall)
    nstep = res.params["mujoco_nstep"]
    print(f"record {args.record} {args.components}: {motion.duration:.2f} s, status "
          f"{res.status.value} ({res.message})")
    print(f"compile (cold, once): {t_compile:.3f} s, facets {res.params['mujoco_nfacet']}")
    print(f"simulate (best of {args.repeat}): {best:.3f} s wall, {nstep} steps, "
          f"{nstep / best:,.0f} steps/s, {motion.duration / best:.1f}x real time")
    print(f"contacts per step: mean {res.params['mujoco_contacts_per_step_mean']:.2f}, "
          f"max {res.params['mujoco_contacts_per_step_max']}")
    print(f"peaks: {res.peaks}")
    print("settings:", dataclasses.asdict(settings) | {
        "facet_size": settings.facet_size_for(structure),
        "plan_radius": settings.plan_radius_for(structure)})


if __name__ == "__main__":
    main()

"""Wall time of the MuJoCo engine on Corralitos, three components (40 s of record).

Usage::

    python benchmarks/bench_mujoco.py [--repeat 3] [--timestep 5e-4] [--dish tangent]
                                      [--facet-size F] [--slider-radius R] [--noslip N]
                                      [--impratio I] [--integrator Euler] [--previous]

Prints the model compile time (cold, once), the wall time of ``simulate`` with the compiled
model cached and the stepping loop compiled (the best of ``--repeat``), steps per second,
real-time factor, contacts per step, and the settings used. Runs on one thread. With
``--previous`` it also times the previous defaults (faceted dish, h = 0.04 R) in the same
session and prints the speed ratio. Issue 3's target: at least 50x real time (<= 0.8 s).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from fps_mj.core import ground_motion
from fps_mj.core.structure import Structure
from fps_mj.engines.mujoco import MujocoSettings, compile_model, simulate


def bench(settings: MujocoSettings, structure: Structure, motion, repeat: int) -> dict:
    """Compile time, best wall time of ``repeat`` runs and the last result."""
    t0 = time.perf_counter()
    compile_model(structure, settings)
    t_compile = time.perf_counter() - t0
    simulate(structure, ground_motion.free(0.01), settings=settings)  # JIT, outside the timing
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate(structure, motion, settings=settings)
        wall = time.perf_counter() - t0
        best = wall if best is None else min(best, wall)
    return {"compile": t_compile, "wall": best, "res": res}


def report(name: str, b: dict, settings: MujocoSettings, structure: Structure, motion,
           repeat: int) -> None:
    res, best = b["res"], b["wall"]
    nstep = res.params["mujoco_nstep"]
    print(f"[{name}] status {res.status.value} ({res.message})")
    print(f"  compile (cold, once): {b['compile']:.3f} s, dish geoms "
          f"{res.params['mujoco_nfacet']}")
    print(f"  simulate (best of {repeat}): {best:.3f} s wall, {nstep} steps, "
          f"{nstep / best:,.0f} steps/s, {motion.duration / best:.1f}x real time")
    print(f"  contacts per step: mean {res.params['mujoco_contacts_per_step_mean']:.2f}, "
          f"max {res.params['mujoco_contacts_per_step_max']}")
    print(f"  peaks: {res.peaks}")
    print("  settings:", dataclasses.asdict(settings) | {
        "facet_size": settings.facet_size_for(structure),
        "plan_radius": settings.plan_radius_for(structure)})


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
    p.add_argument("--integrator", default=None)
    p.add_argument("--previous", action="store_true",
                   help="also time the previous defaults (faceted dish) and print the ratio")
    args = p.parse_args()

    kw = {k: v for k, v in dict(timestep=args.timestep, facet_size=args.facet_size,
                                slider_radius=args.slider_radius,
                                noslip_iterations=args.noslip, impratio=args.impratio,
                                dish=args.dish, integrator=args.integrator).items()
          if v is not None}
    settings = MujocoSettings(**kw)
    structure = Structure(T0=args.T0)
    motion = ground_motion.load_record(args.record, components=args.components)
    print(f"record {args.record} {args.components}: {motion.duration:.2f} s, T0 {args.T0} s")
    b = bench(settings, structure, motion, args.repeat)
    report("settings", b, settings, structure, motion, args.repeat)
    if args.previous:
        prev = MujocoSettings(dish="facets")
        bp = bench(prev, structure, motion, args.repeat)
        report("previous defaults", bp, prev, structure, motion, args.repeat)
        print(f"speed ratio settings / previous: {bp['wall'] / b['wall']:.1f}x "
              f"(steps/s {b['res'].params['mujoco_nstep'] / b['wall']:,.0f} vs "
              f"{bp['res'].params['mujoco_nstep'] / bp['wall']:,.0f})")


if __name__ == "__main__":
    main()

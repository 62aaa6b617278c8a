"""The ``fps-mj`` command line (../shared/INTERFACE.md).

Subcommands: ``simulate``, and those registered by other modules (``compare``, ``validate``,
``view``, ``demo``, ``sweep``). Every subcommand exits 0 on success and non-zero with a one-line
error on stderr that names the argument or file.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

from fps_mj.core.structure import ParameterError, Structure

#: Subcommands implemented in other modules: (module, function that adds the parser,
#: the subcommands it adds).
_PLUGINS = (
    ("fps_mj.studies.compare", "register", ("compare",)),
    ("fps_mj.studies.validate", "register", ("validate",)),
    ("fps_mj.studies.sweep", "register", ("sweep",)),
    ("viz.commands", "register", ("view", "demo")),
)

CASES = ("I", "II", "III", "IV", "physical")


class CLIError(ValueError):
    """Bad command-line input; the message names the argument.

    A ValueError, so that ``main`` reports it in one line even when this module runs as
    ``python -m fps_mj.cli`` (where plugins raise the class of ``fps_mj.cli``, not of
    ``__main__``)."""


def add_scenario_arguments(p: argparse.ArgumentParser, *, engine: bool = True) -> None:
    """The scenario options shared by simulate, compare and view (INTERFACE.md)."""
    if engine:
        p.add_argument("--engine", choices=("mujoco", "reference"), default="reference",
                       help="simulation engine (default: reference)")
    p.add_argument("--case", choices=CASES, default="IV",
                   help="reference model case of Table I, or the physical gap model (default IV)")
    p.add_argument("--record", required=True,
                   help="built-in name (corralitos, elcentro, pacoima, free, pulse) or "
                        "FILE[,FILE,FILE] giving the x, y, z components")
    p.add_argument("--components", default="xyz", help="ground-motion components that act")
    p.add_argument("--scale", type=float, default=1.0, help="record scale factor [-]")
    p.add_argument("--duration", type=float, default=None, help="simulated time [s]")
    p.add_argument("--output-dt", type=float, default=0.005, help="output sample interval [s]")
    p.add_argument("--T0", type=float, default=0.5, help="fixed-base period [s]; 0 = rigid")
    p.add_argument("--xi", type=float, default=0.05, help="structural damping ratio [-]")
    p.add_argument("--beta", type=float, default=7.0, help="vertical/lateral frequency ratio [-]")
    p.add_argument("--alpha", type=float, default=0.2, help="base/superstructure mass ratio [-]")
    p.add_argument("--mu", type=float, default=0.07, help="friction coefficient [-]")
    p.add_argument("--R", type=float, default=1.0, help="dish radius [m]")
    p.add_argument("--e", type=float, default=0.9, help="restitution of the gap model [-]")
    p.add_argument("--kv", type=float, default=None,
                   help="gap-element normal stiffness [N/m] (default W / 0.1 mm)")
    p.add_argument("--ub0", type=float, default=0.0, help="initial isolator displacement x [m]")
    p.add_argument("--pulse-axis", choices=("x", "y", "z"), default="x")
    p.add_argument("--pulse-amp", type=float, default=0.5, help="pulse amplitude [g]")
    p.add_argument("--pulse-period", type=float, default=1.0, help="pulse period [s]")


def structure_from_args(args: argparse.Namespace) -> Structure:
    try:
        return Structure(T0=args.T0, xi=args.xi, beta=args.beta, alpha=args.alpha, mu=args.mu,
                         R=args.R, kv=args.kv, e=args.e)
    except ParameterError as exc:
        raise CLIError(f"--{str(exc)}") from None


def motion_from_args(args: argparse.Namespace):
    from fps_mj.core import ground_motion

    if args.output_dt is not None and not args.output_dt > 0:
        raise CLIError(f"--output-dt must be > 0, got {args.output_dt!r}")
    return ground_motion.load_record(
        args.record, components=args.components, scale=args.scale, duration=args.duration,
        pulse_axis=args.pulse_axis, pulse_amp_g=args.pulse_amp,
        pulse_period=args.pulse_period,
    )


def run_engine(engine: str, case: str, structure: Structure, motion, *, ub0: float,
               output_dt: float):
    """Run one engine on one scenario; returns a :class:`fps_mj.core.results.SimulationResult`."""
    if engine == "reference":
        import reference_solver

        return reference_solver.simulate(structure, motion, case=case, ub0=ub0,
                                         output_dt=output_dt)
    from fps_mj.engines import mujoco as mujoco_engine

    return mujoco_engine.simulate(structure, motion, ub0=ub0, output_dt=output_dt)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from fps_mj.core.results import write_result

    structure = structure_from_args(args)
    motion = motion_from_args(args)
    t0 = time.perf_counter()
    result = run_engine(args.engine, args.case, structure, motion, ub0=args.ub0,
                        output_dt=args.output_dt)
    write_result(result, args.out, record=args.record, components=args.components)
    if args.rrd:
        from viz import recording

        recording.save_single(result, structure, args.rrd)
    if not result.success:
        print(f"fps-mj simulate: {result.message}", file=sys.stderr)
        return 2
    p = result.peaks
    print(f"{result.engine} case {result.case}: ub_max {p['ub_max_m']:.4f} m, "
          f"V_max/(m_s g) {p['V_max_over_msg']:.4f}, N/W in [{p['N_min_over_W']:.3f}, "
          f"{p['N_max_over_W']:.3f}], uplift {p['uplift_s']:.3f} s "
          f"({time.perf_counter() - t0:.2f} s) -> {Path(args.out) / 'summary.json'}")
    return 0


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``fps-mj`` parser. Given the subcommand about to run, only the module that
    implements it is imported (start-up time counts in every run); otherwise all are."""
    parser = argparse.ArgumentParser(prog="fps-mj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("simulate", help="run one engine on one scenario")
    add_scenario_arguments(p)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--rrd", default=None, help="also log the run to this rerun .rrd file")
    p.set_defaults(func=_cmd_simulate)
    known = {"simulate"} | {c for *_, cmds in _PLUGINS for c in cmds}
    for module_name, fn, commands in _PLUGINS:
        if command in known and command not in commands:
            continue
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:
                raise
            continue
        getattr(module, fn)(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv[0] if argv else None)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ParameterError, ValueError, OSError) as exc:
        print(f"fps-mj {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

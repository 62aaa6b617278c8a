"""The ``fps-mj`` command line (the contract is ``docs/interface.md``).

Subcommands: ``simulate``, ``compare``, ``validate``, ``paper``, ``sweep``, ``view``,
``demo``, ``mjviewer``. Every subcommand exits 0 on success; 2 with a one-line error on
stderr, naming the flag or the file, on bad input (an :class:`~fps_mj.core.errors.InputError`
or an unreadable or unwritable file) or a failed run; anything else is a bug, reported with
its traceback (exit 1).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fps_mj.core.errors import InputError

from . import options


class CLIError(InputError):
    """Bad command-line input; the message names the flag."""


def _cmd_simulate(args: argparse.Namespace) -> int:
    from fps_mj import engines
    from fps_mj.core.results import write_result

    run = options.run_from_args(args)
    frame = engines.is_frame(run.structure)
    if frame and "y" in run.motion.components:
        print(f"fps-mj simulate: note: the frame {run.structure.name} is planar (x-z); the "
              f"y component is ignored", file=sys.stderr)
    motion = run.motion.load()
    t0 = time.perf_counter()
    result = engines.simulate(run, motion)
    main_result = engines.main_result(result)
    write_result(result, args.out, record=args.record, components=args.components)
    if args.rrd:
        from viz import files

        files.save_single(result, run.structure, args.rrd)
    if not main_result.success:
        print(f"fps-mj simulate: {main_result.message}", file=sys.stderr)
        return 2
    p = main_result.peaks
    head = (f"{main_result.engine} {run.structure.name if frame else 'case'} "
            f"{main_result.case}")
    extra = (f", column shear/dead load {result.peaks['column_shear_max_over_dead_load']:.3f}"
             if frame else "")
    print(f"{head}: ub_max {p['ub_max_m']:.4f} m, "
          f"V_max/(m_s g) {p['V_max_over_msg']:.4f}, N/W in [{p['N_min_over_W']:.3f}, "
          f"{p['N_max_over_W']:.3f}], uplift {p['uplift_s']:.3f} s{extra} "
          f"({time.perf_counter() - t0:.2f} s) -> {Path(args.out) / 'summary.json'}")
    return 0


def _add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="run one engine on one scenario")
    options.add_run_arguments(p)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--rrd", default=None, help="also log the run to this rerun .rrd file")
    p.set_defaults(func=_cmd_simulate)


def _studies(name: str):
    def add(sub) -> None:
        from . import studies

        getattr(studies, f"add_{name}")(sub)

    return add


def _viz(name: str):
    def add(sub) -> None:
        from . import viz

        getattr(viz, f"add_{name}")(sub)

    return add


#: subcommand -> the function that adds its parser (the parser modules are imported only for
#: the subcommand that runs, and each command imports its study only when it runs)
_SUBCOMMANDS = {
    "simulate": _add_simulate,
    "compare": _studies("compare"),
    "validate": _studies("validate"),
    "paper": _studies("paper"),
    "sweep": _studies("sweep"),
    "view": _viz("view"),
    "demo": _viz("demo"),
    "mjviewer": _viz("mjviewer"),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``fps-mj`` parser. Given the subcommand about to run, only its parser is built
    (start-up time counts in every run); otherwise all are."""
    parser = argparse.ArgumentParser(prog="fps-mj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, add in _SUBCOMMANDS.items():
        if command in _SUBCOMMANDS and command != name:
            continue
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv[0] if argv else None)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"fps-mj {args.command}: error: {options.message_for_cli(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # an unreadable input or unwritable output file
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"fps-mj {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

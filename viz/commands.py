"""The ``fps-mj view`` and ``fps-mj demo`` subcommands (../shared/INTERFACE.md).

Both take rerun's own sink flags (``rerun.script_add_args``: ``--save FILE.rrd``, ``--connect``
[``--url URL``], ``--serve``, ``--stdout``, ``--headless``) plus ``--spawn``. With no sink flag
they spawn a viewer, as rerun's example scripts do. ``--save`` needs no display.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ENGINES = ("reference", "mujoco")


class _CommandError(ValueError):
    """Bad command-line input; the message names the flag. A ValueError, so that
    ``fps_mj.cli.main`` prints it as a one-line error and exits 2 (also under
    ``python -m fps_mj.cli``, where cli.CLIError is a second class)."""


_SINK_FLAGS = ("save", "spawn", "connect", "serve", "stdout")


def register(subparsers) -> None:
    """Add ``view`` and ``demo`` to the ``fps-mj`` subparsers."""
    from fps_mj.cli.main import add_scenario_arguments

    from .demos import DEMOS

    p = subparsers.add_parser(
        "view", help="log the reference solver and MuJoCo on one scenario to rerun",
        description="Run both engines on one scenario and log them to one rerun recording.")
    add_scenario_arguments(p, engine=False)
    p.add_argument("--engines", default="reference,mujoco",
                   help="comma-separated engines to run and log (default: reference,mujoco)")
    _add_sink_arguments(p)
    p.set_defaults(func=_cmd_view)

    d = subparsers.add_parser(
        "demo", help="build a teaching recording: " + ", ".join(DEMOS),
        description="Build a ready rerun recording of one teaching demo.")
    d.add_argument("name", choices=tuple(DEMOS), help="which demo")
    d.add_argument("--engines", default=None,
                   help="comma-separated engines (default: reference, and mujoco when available)")
    _add_sink_arguments(d)
    d.set_defaults(func=_cmd_demo)


def _add_sink_arguments(p: argparse.ArgumentParser) -> None:
    """rerun's script flags (the same names and meanings as ``rerun.script_add_args``, which a
    test checks), plus ``--spawn``. Written out here so that building the ``fps-mj`` parser does
    not import rerun (0.3-0.5 s) for every command."""
    g = p.add_argument_group("rerun sink (rerun's script flags)")
    g.add_argument("--save", type=str, default=None, metavar="FILE.rrd",
                   help="save the recording to this .rrd file (needs no display)")
    g.add_argument("--spawn", action="store_true",
                   help="spawn a rerun viewer and stream to it (the default with no sink flag)")
    g.add_argument("--connect", action="store_true",
                   help="connect to a running rerun viewer (see --url)")
    g.add_argument("--url", type=str, default=None,
                   help="with --connect: the viewer's URL (default: rerun's default)")
    g.add_argument("--serve", action="store_true",
                   help="host a gRPC and web server and open a web viewer connected to it")
    g.add_argument("--stdout", action="store_true",
                   help="write the recording to standard output, to pipe into a viewer")
    g.add_argument("--headless", action="store_true",
                   help="do not spawn a viewer when no other sink flag is given")


def _parse_engines(text: str) -> tuple[str, ...]:
    engines = tuple(e.strip() for e in text.split(",") if e.strip())
    bad = [e for e in engines if e not in ENGINES]
    if not engines or bad or len(set(engines)) != len(engines):
        raise _CommandError(f"--engines must be distinct names among {', '.join(ENGINES)}, "
                       f"got {text!r}")
    if "mujoco" in engines:
        from .demos import mujoco_available

        if not mujoco_available():
            raise _CommandError("--engines: the mujoco engine is not available here "
                           "(fps_mj.engines.mujoco cannot be imported); use --engines reference")
    return engines


def _check_sink(args: argparse.Namespace) -> None:
    given = [f for f in _SINK_FLAGS if getattr(args, f, None) not in (None, False)]
    if len(given) > 1:
        raise _CommandError("give at most one of --save, --spawn, --connect, --serve, --stdout; "
                            "got " + ", ".join(f"--{f}" for f in given))
    if args.save is not None and Path(args.save).suffix != ".rrd":
        raise _CommandError(f"--save must name a .rrd file, got {args.save!r}")
    if args.url is not None and not args.connect:
        raise _CommandError("--url needs --connect")


def _open_sink(args: argparse.Namespace, rec, blueprint) -> None:
    """Attach the sink the flags ask for, as ``rerun.script_setup`` does, to ``rec``."""
    import rerun as rr

    if args.stdout:
        rec.stdout(default_blueprint=blueprint)
    elif args.serve:
        connect_to = rec.serve_grpc(default_blueprint=blueprint)
        rr.serve_web_viewer(open_browser=True, connect_to=connect_to)
    elif args.connect:
        rec.connect_grpc(args.url, default_blueprint=blueprint)
    elif args.save is not None:
        Path(args.save).parent.mkdir(parents=True, exist_ok=True)
        rec.save(args.save, default_blueprint=blueprint)
    elif args.spawn or not args.headless:
        rec.spawn(default_blueprint=blueprint)
    # --headless alone: nothing is shown or written (rerun's convention).


def _open_recording(args, run_names, *, R: float, recording_name: str):
    """A new recording with the sink of the flags attached; _CommandError if the sink fails."""
    from .blueprint import build_blueprint
    from .recording import new_recording

    rec = new_recording(recording_name=recording_name)
    try:
        _open_sink(args, rec, build_blueprint(run_names, R=R))
    except (RuntimeError, OSError) as exc:
        raise _CommandError(f"{_sink_flag(args)}: {_first_line(exc)}") from None
    return rec


def _sink_flag(args) -> str:
    return next((f"--{f}" for f in _SINK_FLAGS if getattr(args, f, None) not in (None, False)),
                "--spawn (the default)")


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _log_and_close(args, rec, runs, structure, *, notes: str) -> None:
    from .recording import log_runs

    try:
        log_runs(rec, runs, structure, notes=notes)
        try:
            rec.flush()
        except RuntimeError as exc:  # e.g. --connect with no viewer listening
            raise _CommandError(f"{_sink_flag(args)}: {_first_line(exc)}") from None
        if args.serve:
            import rerun as rr

            rr.script_teardown(args)  # keeps serving until interrupted
    finally:
        rec.disconnect()


def _report(command: str, runs, args) -> int:
    if args.save is not None:
        print(f"fps-mj {command}: logged {', '.join(n for n, _ in runs)} -> {args.save}")
    failed = [(n, r) for n, r in runs if not r.success]
    for name, result in failed:
        print(f"fps-mj {command}: {name} run failed: {result.message}", file=sys.stderr)
    return 2 if failed else 0


def _cmd_view(args: argparse.Namespace) -> int:
    from fps_mj.cli.main import motion_from_args, run_engine, structure_from_args

    _check_sink(args)
    engines = _parse_engines(args.engines)
    structure = structure_from_args(args)
    motion = motion_from_args(args)
    label = f"record {args.record} ({args.components}), reference case {args.case}"
    rec = _open_recording(args, engines, R=structure.R, recording_name=f"fps-mj view: {label}")
    try:
        runs = [(engine, run_engine(engine, args.case, structure, motion, ub0=args.ub0,
                                    output_dt=args.output_dt))
                for engine in engines]
    except BaseException:
        rec.disconnect()
        raise
    _log_and_close(args, rec, runs, structure, notes=f"# fps-mj view\n\n{label}\n")
    return _report("view", runs, args)


def _cmd_demo(args: argparse.Namespace) -> int:
    from .demos import DEMOS, default_engines, run_demo

    _check_sink(args)
    demo = DEMOS[args.name]
    engines = _parse_engines(args.engines) if args.engines is not None else default_engines()
    rec = _open_recording(args, engines, R=demo.make_structure().R,
                          recording_name=f"fps-mj demo: {demo.title}")
    try:
        runs = run_demo(demo, engines=engines)
    except BaseException:
        rec.disconnect()
        raise
    _log_and_close(args, rec, runs, demo.make_structure(), notes=demo.notes)
    return _report("demo", runs, args)

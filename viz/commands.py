"""What ``fps-mj view`` and ``fps-mj demo`` do (their flags are in :mod:`fps_mj.cli.viz`).

Both take rerun's own sink options (``rerun.script_add_args``: ``save`` FILE.rrd, ``connect``
[``url``], ``serve``, ``stdout``, ``headless``) plus ``spawn``, as attributes of ``sink`` (the
parsed flags). With no sink option they spawn a viewer, as rerun's example scripts do.
``save`` needs no display.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fps_mj import engines as _engines
from fps_mj.core.errors import InputError

ENGINES = tuple(_engines.ENGINES)


class _CommandError(InputError):
    """Bad input to view or demo; the message names the flag."""


_SINK_FLAGS = ("save", "spawn", "connect", "serve", "stdout")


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


def view(args: argparse.Namespace, runs: list) -> int:
    """Run each RunSpec of ``runs`` (one per engine, on one scenario) and log them to one
    recording, to the sink of ``args``."""
    _check_sink(args)
    first = runs[0]
    structure = first.structure
    motion = first.motion.load()
    reference = next((r for r in runs if r.engine == "reference"), None)
    label = f"record {first.motion.name} ({first.motion.components})" + (
        f", reference case {reference.case or 'IV'}" if reference else "")
    rec = _open_recording(args, tuple(r.engine for r in runs), R=structure.R,
                          recording_name=f"fps-mj view: {label}")
    try:
        results = [(r.engine, _engines.simulate(r, motion)) for r in runs]
    except BaseException:
        rec.disconnect()
        raise
    _log_and_close(args, rec, results, structure, notes=f"# fps-mj view\n\n{label}\n")
    return _report("view", results, args)


def demo(args: argparse.Namespace) -> int:
    """Build the recording of demo ``args.name`` and send it to the sink of ``args``."""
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

"""rerun viewer for fps-mj runs: 3-D trajectories, contact forces, N(t), and teaching demos.

- :mod:`viz.recording`: log :class:`fps_mj.results.SimulationResult` objects to a recording.
- :mod:`viz.blueprint`: the viewer layout, built in code.
- :mod:`viz.demos`: the teaching demos.
- :mod:`viz.commands`: the ``fps-mj view`` and ``fps-mj demo`` subcommands.

This package's ``__init__`` imports nothing heavy: ``import viz`` does not import rerun.
"""
from __future__ import annotations

import threading


def _import_rerun() -> None:
    import pyarrow as pa

    import viz.recording  # noqa: F401  (imports rerun)

    pa.array([0.0])  # pyarrow imports pandas on its first conversion: pay for it here


def preload() -> threading.Thread:
    """Start importing rerun on a daemon thread, and return the thread.

    Importing rerun (and pandas, which pyarrow imports on its first conversion) costs about
    0.6 s of wall time on a cold process. A caller that will log after a long solve which
    releases the GIL (MuJoCo's rollout) can call this first, so that the import overlaps the
    solve: ``viz.preload(); result = run_engine(...); viz.recording.save_single(...)``. Nothing
    else changes: ``save_single`` imports what it needs either way.
    """
    thread = threading.Thread(target=_import_rerun, name="viz-preload", daemon=True)
    thread.start()
    return thread

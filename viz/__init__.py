"""rerun viewer for fps-mj runs: 3-D trajectories, contact forces, N(t), and teaching demos.

- :mod:`viz.recording`: log :class:`fps_mj.core.results.SimulationResult` objects to a recording.
- :mod:`viz.blueprint`: the viewer layout, built in code.
- :mod:`viz.frame`: the recording and layout of a building on several bearings (a frame).
- :mod:`viz.demos`: the teaching demos.
- :mod:`viz.commands`: the ``fps-mj view`` and ``fps-mj demo`` subcommands.
- :mod:`viz.background`: ``fps-mj simulate --rrd``'s recording, written by a child process.

``import viz`` and building the ``fps-mj`` parser do not import rerun (about 0.3-0.5 s); only
logging does, and ``simulate --rrd`` does it in its child, while the run goes on.
"""

"""fps-mj: friction pendulum seismic isolators simulated with MuJoCo contacts.

Modules (kept importable without MuJoCo unless named ``mujoco_*``):

- :mod:`fps_mj.core.structure`       physical parameters of the single-storey system (one source of truth)
- :mod:`fps_mj.core.ground_motion`  reading and building three-component ground motions
- :mod:`fps_mj.core.results`        the result schema and its files (timeseries.csv, summary.json)
- :mod:`fps_mj.engines.mujoco`  the MuJoCo model builder and runner
- :mod:`fps_mj.cli`            the ``fps-mj`` command line
"""

__version__ = "0.1.0"

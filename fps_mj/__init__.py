"""fps-mj: friction pendulum seismic isolators simulated with MuJoCo contacts.

Layers, each importing only those below it (``tests/test_layers.py`` checks it):

- :mod:`fps_mj.cli`      the ``fps-mj`` command line (the only argparse code)
- :mod:`fps_mj.studies`  compare, validate, the paper's comparison, sweeps; and :mod:`viz`
- :mod:`fps_mj.engines`  the engine registry, the MuJoCo engine, the reference solver's adapter
  (:mod:`reference_solver` sits here too)
- :mod:`fps_mj.core`     structures, ground motions, run specifications, results, errors
  (numpy only)
"""

__version__ = "0.1.0"

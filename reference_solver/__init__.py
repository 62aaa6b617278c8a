"""Reference solver of the FPS equations of Almazán, de la Llera & Inaudi (1998), eqs. 13-16.

An independent check of the MuJoCo models: numpy, scipy and numba only, nothing of MuJoCo.

- :mod:`reference_solver.equations`   equations of motion of cases I-IV and the gap model
- :mod:`reference_solver.integrator`  event-driven Dormand-Prince integration
- :mod:`reference_solver.solver`      :func:`simulate`, the public entry point
"""

import hashlib as _hashlib
import os as _os
import sys as _sys
from pathlib import Path as _Path


def _configure_numba_cache() -> None:
    """Key numba's on-disk cache by the hash of the compiled sources.

    numba invalidates a cached function when its own file changes, not when a function it
    calls from another file does; the integrator inlines the equations, so without this a
    change to equations.py could run stale machine code.
    """
    if "NUMBA_CACHE_DIR" in _os.environ:
        return
    here = _Path(__file__).parent
    h = _hashlib.sha256()
    for name in ("equations.py", "integrator.py"):
        h.update((here / name).read_bytes())
    _os.environ["NUMBA_CACHE_DIR"] = str(here / "__pycache__" / f"numba-{h.hexdigest()[:16]}")
    if "numba" in _sys.modules:
        from numba.core import config

        config.reload_config()


_configure_numba_cache()

from .solver import CASES, ReferenceSettings, simulate  # noqa: E402

__all__ = ["CASES", "ReferenceSettings", "simulate"]

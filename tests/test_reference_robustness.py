"""Reference solver: a motion it cannot step through ends as a failed run, never an exception.

Issue 9: a record with a 1e30 g sample raised ``ZeroDivisionError`` out of the compiled
integrator (numba's default error model raises on a float division by zero; the division was
1 / S^3 at a trial stage thrown off the dish, where S = 0). The reader now refuses such files
(tests/test_ground_motion.py); these tests bypass it with motions built in Python.
"""

import math

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import reference_solver as rs
from fps_mj.core import ground_motion as gm
from fps_mj.core.results import Status
from fps_mj.core.structure import G, Structure
from reference_solver import equations as eq
from reference_solver import integrator as itg

SPHERICAL = ["III", "IV", "physical"]


def _kernels():
    return [(m.__name__, name, f) for m in (eq, itg) for name, f in vars(m).items()
            if isinstance(f, CPUDispatcher)]


def test_every_kernel_uses_numpy_error_model():
    kernels = _kernels()
    assert len(kernels) >= 10  # evaluate, integrate, _dp_step, ... are all found
    for module, name, f in kernels:
        assert f.targetoptions.get("error_model") == "numpy", f"{module}.{name}"


def test_evaluate_off_the_dish_returns_non_finite_instead_of_raising():
    # A trial stage beyond the rim (|ub_h| > R): S is clamped to 1e-150 and S^3 underflows to
    # 0; the kernel must hand back inf/NaN for the integrator to reject, not raise.
    s = Structure()
    _, st = rs.solver.simulate_with_states(s, gm.free(0.1), case="IV")
    y = st["y"][0].copy()
    y[eq.Y_XB] = 2.0 * s.R
    y[eq.Y_V1] = 1.0  # [m/s] slipping outward
    dy = np.zeros(eq.NY)
    d = np.zeros(eq.ND)
    eq.evaluate(0.0, y, eq.SLIP, st["par"], st["accel"], st["dt"], dy, d)
    assert not (np.all(np.isfinite(dy)) and np.all(np.isfinite(d)))


def _assert_failed_with_message(r):
    assert r.status is Status.FAILED and not r.success
    # issue 11: a run that reaches the displacement capacity (0.65 R) stops there, named
    assert r.message.startswith(("reference solver failed at t = ",
                                 "displacement capacity reached at t = ")), r.message
    assert "\n" not in r.message
    assert all(math.isnan(v) for v in r.peaks.values())  # never a number from a failed run


@pytest.mark.parametrize("case", ["I", "II", *SPHERICAL])
def test_absurd_sample_built_directly_fails_the_run(case):
    # The record: Corralitos with one 1e30 g sample. GroundMotion accepts any finite
    # value (the physical bound is checked where records are read, at the file boundary), so
    # the solver must survive it. Case I ignores z, so the spike is put in x.
    base = gm.load_record("corralitos")
    a = base.accel.copy()
    a[500, 0] = 1e30 * G
    r = rs.simulate(Structure(), gm.GroundMotion(dt=base.dt, accel=a), case=case)
    _assert_failed_with_message(r)
    assert r.t[-1] <= 500 * base.dt  # it stopped at the spike, not after


def _violent_motions():
    """In-bounds (at most 9.5 g, below ground_motion.MAX_RECORD_ACCEL) but violent inputs: a
    9 g, 2 s horizontal pulse and 5 s of 9.5 g random steps on all three axes. Both throw the
    slider off a 1 m dish within the first second."""
    rng = np.random.default_rng(1)
    noise = np.clip(rng.normal(0.0, 4.0 * G, (501, 3)), -9.5 * G, 9.5 * G)
    return {"pulse": gm.pulse("x", 9.0, 2.0),
            "noise": gm.GroundMotion(dt=0.01, accel=noise)}


@pytest.mark.parametrize("name", ["pulse", "noise"])
@pytest.mark.parametrize("case", SPHERICAL)
def test_violent_in_bounds_motion_fails_the_run_off_the_dish(name, case):
    motion = _violent_motions()[name]
    assert np.max(np.abs(motion.accel)) <= gm.MAX_RECORD_ACCEL
    r = rs.simulate(Structure(), motion, case=case)
    _assert_failed_with_message(r)
    # issue 11: the run now stops at the displacement capacity (0.65 R) before the dish edge,
    # unless the slider flies over it (the gap model's flight: its plan coordinates, not its
    # position, leave the dish)
    assert "displacement capacity reached" in r.message or "left the dish" in r.message

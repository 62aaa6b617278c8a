"""Reference solver against closed forms (docs/physics.md §7) and the basic statics of friction."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reference_solver as rs
from fps_mj.core import ground_motion as gm
from fps_mj.core.structure import G, Structure

X0, R, MU = 0.2, 1.0, 0.03  # the free-vibration scenario of issue 2 / docs/physics.md §7
RIGID = Structure(T0=0.0, mu=MU, R=R)


def _first_reversal(result):
    ev = [e for e in result.events if e["kind"] in ("slip", "stick")]
    return ev[0]


def exact_rigid_pendulum_rebound():
    """Rigid pendulum with Coulomb friction, integrated by scipy (independent of the solver):
    m R th'' = -m g sin th - mu N sgn(th'),  N = m g cos th + m R th'^2  (docs/physics.md §7)."""
    def rhs(t, z):
        th, w = z
        N = G * math.cos(th) + R * w * w  # per unit mass
        return [w, (-G * math.sin(th) + MU * N) / R]  # moving towards -x: friction is +

    def stop(t, z):
        return z[1]
    stop.terminal = True
    stop.direction = 1
    th0 = math.asin(X0 / R)
    sol = solve_ivp(rhs, (0, 3), [th0, 0.0], rtol=1e-12, atol=1e-14, events=stop)
    t_stop = sol.t_events[0][0]
    return t_stop, R * math.sin(sol.y_events[0][0][0])


def test_case_I_free_vibration_matches_small_angle_closed_form():
    r = rs.simulate(RIGID, gm.free(duration=3.0), case="I", ub0=X0)
    assert r.success, r.message
    ev = _first_reversal(r)
    # closed form (docs/physics.md §7): half period pi sqrt(R/g), amplitude loss 2 mu R;
    # 0.1 % (issue 2)
    assert ev["t"] == pytest.approx(math.pi * math.sqrt(R / G), rel=1e-3)
    assert -ev["ub_x"] == pytest.approx(X0 - 2 * MU * R, rel=1e-3)
    # the closed form is exact for eq. 2, so the solver meets it to its own tolerance
    assert ev["t"] == pytest.approx(math.pi * math.sqrt(R / G), rel=1e-8)
    assert -ev["ub_x"] == pytest.approx(X0 - 2 * MU * R, rel=1e-7)


@pytest.mark.parametrize("case", ["III", "IV"])
def test_large_deformation_free_vibration_matches_exact_rigid_pendulum(case):
    r = rs.simulate(RIGID, gm.free(duration=3.0), case=case, ub0=X0)
    assert r.success, r.message
    ev = _first_reversal(r)
    # docs/physics.md §7 quotes 0.1397 m to four digits: within 0.2 % (issue 2)
    assert -ev["ub_x"] == pytest.approx(0.1397, rel=2e-3)
    # against the independent scipy integration of the same pendulum, to solver precision
    t_exact, x_exact = exact_rigid_pendulum_rebound()
    assert ev["t"] == pytest.approx(t_exact, rel=1e-7)
    assert ev["ub_x"] == pytest.approx(x_exact, rel=1e-7)


@pytest.mark.parametrize("case", ["I", "IV", "physical"])
def test_free_vibration_comes_to_rest_inside_mu_R(case):
    r = rs.simulate(RIGID, gm.free(duration=12.0), case=case, ub0=X0)
    assert r.success, r.message
    # the last event is the final stick, and from then on nothing moves
    assert r.events[-1]["kind"] == "stick"
    assert r.phase[-1] == 0
    # it stops once |x| <= mu R (docs/physics.md §7); rounding aside, no tolerance is needed
    assert abs(r.ub[-1, 0]) <= MU * R * (1 + 1e-9)
    # the closed form for case I: amplitude 0.2 - 2 mu R k after k half cycles: 0.2, 0.14, 0.08,
    # 0.02 -> three reversals, then stuck at -0.02... (sign alternates)
    if case == "I":
        assert r.ub[-1, 0] == pytest.approx(-(X0 - 6 * MU * R), rel=1e-7)


@pytest.mark.parametrize("case", ["I", "II", "III", "IV", "physical"])
@pytest.mark.parametrize("T0", [0.0, 0.5])
def test_normal_force_equals_weight_at_rest(case, T0):
    s = Structure(T0=T0)
    r = rs.simulate(s, gm.free(duration=1.0), case=case)
    assert r.success, r.message
    # static equilibrium: N = W exactly (up to rounding of the static offsets)
    np.testing.assert_allclose(r.N, s.W, rtol=1e-9)
    assert np.all(r.phase == 0)
    np.testing.assert_allclose(r.ub[:, :2], 0.0, atol=1e-12)
    # the gap element is pre-compressed by W / kv (its static deflection); else no settlement
    settle = -s.W / s.kv_eff if case == "physical" else 0.0
    np.testing.assert_allclose(r.ub[:, 2], settle, rtol=1e-9, atol=1e-15)


def _ramp(rate_g_per_s, duration, dt=0.001, axis=0):
    t = np.arange(0.0, duration + dt / 2, dt)
    a = np.zeros((t.size, 3))
    a[:, axis] = rate_g_per_s * G * t
    return gm.GroundMotion(dt=dt, accel=a)


@pytest.mark.parametrize("case", ["I", "IV", "physical"])
@pytest.mark.parametrize("T0", [0.0, 0.5])
def test_breakaway_under_slow_ramp_at_mu_W(case, T0):
    s = Structure(T0=T0, mu=0.07)
    rate = 0.02  # [g/s]: slow against the structure (T0 = 0.5 s): quasi-static
    r = rs.simulate(s, _ramp(rate, 5.0), case=case)
    assert r.success, r.message
    t_slip = r.events[0]["t"]
    assert r.events[0]["kind"] == "slip"
    demand = s.m_total * rate * G * t_slip
    # issue 2: sliding starts at (m_s + m_b) a = mu W within 1 %
    assert demand == pytest.approx(s.mu * s.W, rel=1e-2)


def test_friction_magnitude_is_mu_N_while_sliding():
    s = Structure()
    r = rs.simulate(s, gm.load_record("corralitos", duration=20.0), case="IV")
    assert r.success, r.message
    slip = r.phase == 1
    assert slip.sum() > 100  # a meaningful amount of sliding
    fmu = np.linalg.norm(r.f_mu[slip], axis=1)
    # by construction of the slip equations: to rounding (solver precision)
    np.testing.assert_allclose(fmu, s.mu * r.N[slip], rtol=1e-12)
    # while stuck the friction stays inside the cone (eq. 11)
    stick = r.phase == 0
    fs = np.linalg.norm(r.f_mu[stick], axis=1)
    assert np.all(fs <= s.mu * r.N[stick] * (1 + 1e-9))


def test_case_I_friction_interaction_is_circular_in_2d():
    s = Structure()
    r = rs.simulate(s, gm.load_record("corralitos", components="xy"), case="I")
    assert r.success, r.message
    slip = r.phase == 1
    f = r.f_mu[slip][:, :2]
    # eq. 2 with N = W: |F_mu| = mu W in every direction while sliding (solver precision)
    np.testing.assert_allclose(np.linalg.norm(f, axis=1), s.mu * s.W, rtol=1e-12)
    # the record drives it in many directions: the test covers more than a line
    ang = np.arctan2(f[:, 1], f[:, 0])
    hist, _ = np.histogram(ang, bins=8, range=(-np.pi, np.pi))
    assert np.count_nonzero(hist) >= 6

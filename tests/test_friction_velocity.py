"""Velocity- (and pressure-) dependent friction, issue 11 part 1 (docs/physics.md §8).

mu(v) = mu_fast - (mu_fast - mu_slow) exp(-a |v|), stick and breakaway at mu_slow, in both
engines. Every tolerance says where it comes from: solver precision (the reference's own
equations, 1e-12), the issue's figures (breakaway 1 %, rebound 0.2 %, validate's 2 % / 3 %),
or a measured engine effect that is named (MuJoCo's one-step lag of the coefficient).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reference_solver as rs
from fps_mj.core import ground_motion as gm
from fps_mj.core.structure import G, ParameterError, Structure
from fps_mj.engines.mujoco.run import simulate as mujoco_simulate
from fps_mj.engines.mujoco.settings import MujocoSettings
from fps_mj.studies.compare import compare_results
from fps_mj.studies.validate import _NO_UPLIFT
from reference_solver import equations as eq

VEL = dict(friction="velocity")


# --- the law itself ---------------------------------------------------------------------------

def test_law_limits_and_validation():
    s = Structure(**VEL)
    assert s.friction_coefficient(0.0) == pytest.approx(s.mu_slow, abs=1e-15)
    assert s.friction_coefficient(10.0) == pytest.approx(s.mu_fast, abs=1e-12)
    # Coulomb is mu_slow = mu_fast, and the default law is Coulomb
    assert Structure(friction="velocity", mu_slow=0.07, mu_fast=0.07).friction_coefficient(
        0.3) == pytest.approx(0.07, abs=1e-15)
    assert Structure().friction == "coulomb"
    with pytest.raises(ParameterError, match="mu_fast") as exc:
        Structure(friction="velocity", mu_slow=0.1, mu_fast=0.05)
    assert exc.value.argument == "mu_fast"
    for kw in (dict(rate=0.0), dict(friction="stribeck"), dict(mu_slow=-0.1),
               dict(contact_area=0.0)):
        with pytest.raises(ParameterError) as exc:
            Structure(**kw)
        assert exc.value.argument == next(iter(kw))


@pytest.mark.parametrize("case", ["I", "IV", "physical"])
@pytest.mark.parametrize("v", [0.0, 0.003, 0.03, 0.3, 3.0])
def test_reference_slip_friction_is_the_law_at_the_imposed_speed(case, v):
    # white box: a slipping state with speed v imposed, the kernel's friction over its N is
    # mu(v, N) to rounding (1e-12: the law is evaluated once, the same expression)
    s = Structure(T0=0.0, friction="velocity", pressure_drop=0.02)
    _, st = rs.simulate_with_states(s, gm.free(0.1), case=case, ub0=0.1)
    y = st["y"][0].copy()
    y[eq.Y_V1] = v
    y[eq.Y_V2] = math.pi  # towards the bottom
    dy, d = np.zeros(eq.NY), np.zeros(eq.ND)
    eq.evaluate(0.0, y, eq.SLIP, st["par"], st["accel"], st["dt"], dy, d)
    fm = math.sqrt(d[eq.D_FMX] ** 2 + d[eq.D_FMY] ** 2 + d[eq.D_FMZ] ** 2)
    speed = math.hypot(d[eq.D_QDX], d[eq.D_QDY]) if case == "I" else math.sqrt(
        d[eq.D_QDX] ** 2 + d[eq.D_QDY] ** 2 + d[eq.D_QDZ] ** 2)
    assert speed == pytest.approx(v, rel=1e-12, abs=1e-15) or case != "I"
    assert fm / d[eq.D_N] == pytest.approx(float(s.friction_coefficient(speed, d[eq.D_N])),
                                           rel=1e-12)


@pytest.mark.parametrize("v", [0.01, 0.03, 0.08])
def test_base_dragged_at_constant_speed_gives_mu_of_v_in_both_engines(v):
    # A constant inertial force m g mu(v) on a nearly flat dish (R = 1000 m, rigid structure)
    # drags the base to a steady speed; over the last second f_mu / N is mu(speed) to the
    # solver's precision: 1e-12 in the reference; MuJoCo sets the pair's friction from the
    # speed at the start of each step, a lag of |dmu/dv| |dv/dt| dt (measured 5e-9 - 4e-8
    # at these speeds), so 1e-6 there
    s = Structure(T0=0.0, R=1000.0, **VEL)
    n = 801
    a = np.zeros((n, 3))
    a[:, 0] = -float(s.friction_coefficient(v)) * G
    motion = gm.GroundMotion(dt=0.01, accel=a)
    for r, tol in ((rs.simulate(s, motion, case="I"), 1e-12),
                   (rs.simulate(s, motion, case="IV"), 1e-12),
                   (mujoco_simulate(s, motion), 1e-6)):
        assert r.success, r.message
        last = slice(-200, None)
        speed = np.linalg.norm(r.vb[last], axis=1)
        assert speed.min() > 0.9 * v  # sliding, near its steady speed
        ratio = np.linalg.norm(r.f_mu[last], axis=1) / r.N[last]
        err = np.abs(ratio - s.friction_coefficient(speed, r.N[last]))
        assert err.max() < tol, (r.engine, err.max())


def test_breakaway_under_a_slow_ramp_is_at_mu_slow_W():
    # a ground acceleration ramp of 0.02 g/s: the base breaks away when m |a_g| = mu_slow W,
    # i.e. at t = mu_slow / 0.02 s; the 1 %. The reference locates the event (to
    # 1e-9 here); MuJoCo labels slip from the slip speed crossing stick_speed, set to 1e-5 m/s
    # (above the 1.6 um/s creep of a stuck contact, model.py) so the label lags the breakaway
    # by the time the speed takes to reach it (measured 0.5 %)
    s = Structure(T0=0.0, **VEL)
    n = 401
    t = np.arange(n) * 0.01
    a = np.zeros((n, 3))
    a[:, 0] = -0.02 * G * t
    motion = gm.GroundMotion(dt=0.01, accel=a)
    t_b = s.mu_slow / 0.02
    ref = rs.simulate(s, motion, case="IV")
    mj = mujoco_simulate(s, motion, settings=MujocoSettings(stick_speed=1e-5))
    for r, tol in ((ref, 1e-9), (mj, 0.01)):
        first = next(e["t"] for e in r.events if e["kind"] == "slip")
        assert 0.02 * first / s.mu_slow == pytest.approx(1.0, abs=tol), r.engine
        assert first >= t_b * (1 - 1e-9)  # never before the static limit


def _scipy_rebounds(s: Structure, ub0: float) -> list[float]:
    """Plan positions R sin(theta) where the rigid pendulum on the sphere stops, by scipy.

    Independent of both engines: the point mass on the sphere of radius R in the x-z plane,
    R theta'' = -g sin(theta) - s_dir mu(R |theta'|) (g cos(theta) + R theta'^2), with
    N / m = g cos(theta) + R theta'^2; each slip ends when theta' = 0; it sticks when
    |tan(theta)| <= mu_slow (the static cone), else slips back.
    """
    R = s.R
    th, t, out = math.asin(ub0 / R), 0.0, []
    for _ in range(20):
        if abs(math.tan(th)) <= s.mu_slow:
            break
        sd = -math.copysign(1.0, th)  # slides towards the bottom

        def rhs(_t, y, sd=sd):
            mu = float(s.friction_coefficient(R * abs(y[1])))
            return [y[1], (-G * math.sin(y[0]) - sd * mu * (G * math.cos(y[0]) + R * y[1] ** 2))
                    / R]

        def stop(tt, y, sd=sd, t0=t):
            return sd * y[1] if tt > t0 + 1e-9 else 1.0

        stop.terminal, stop.direction = True, -1
        sol = solve_ivp(rhs, (t, t + 10), [th, 0.0], events=stop, rtol=1e-12, atol=1e-14,
                        method="DOP853")
        t, th = float(sol.t_events[0][0]), float(sol.y_events[0][0][0])
        out.append(R * math.sin(th))
    return out


def test_free_vibration_rebounds_match_an_independent_scipy_pendulum():
    # the issue: rebound within 0.2 %. Low friction (mu_slow 0.01, mu_fast 0.03) for several
    # rebounds from 0.2 m. Measured: reference 1e-9, MuJoCo 1e-4 (its soft normal contact)
    s = Structure(T0=0.0, friction="velocity", mu_slow=0.01, mu_fast=0.03)
    want = _scipy_rebounds(s, 0.2)
    assert len(want) >= 3
    ref = rs.simulate(s, gm.free(6.0), case="IV", ub0=0.2)
    got_ref = [e["ub_x"] for e in ref.events]
    assert len(got_ref) == len(want)
    np.testing.assert_allclose(got_ref, want, rtol=2e-3)
    mj = mujoco_simulate(s, gm.free(6.0), ub0=0.2, output_dt=0.001)
    x = mj.ub[:, 0]
    i = np.flatnonzero((np.abs(x[1:-1]) >= np.abs(x[:-2])) & (np.abs(x[1:-1]) > np.abs(x[2:])))
    ext = x[i + 1]
    # the last stop is short of the bottom, approached monotonically: not an extremum
    np.testing.assert_allclose(ext[:len(want) - 1], want[:-1], rtol=2e-3)
    assert x[-1] == pytest.approx(want[-1], rel=2e-3)


def test_infinite_rate_is_coulomb_at_mu_fast():
    # a -> inf: the law is mu_fast at any speed > 0. The reference converges to Coulomb at
    # mu_fast as 1/a (measured max |ub_x| difference 1.43e-3 m at a = 100 s/m, 1.43e-5 m at
    # 1e4: the creep at speed ~1/a while mu_slow N < |F_t| < mu_fast N); MuJoCo has the same
    # 1/a term plus its one-step lag, a first slip step at mu_slow (9e-5 m plateau)
    motion = gm.free(6.0)
    ref_c = rs.simulate(Structure(T0=0.0, mu=0.10), motion, case="IV", ub0=0.2)
    mj_c = mujoco_simulate(Structure(T0=0.0, mu=0.10), motion, ub0=0.2)
    diffs = []
    for rate in (1e2, 1e4):
        s = Structure(T0=0.0, friction="velocity", rate=rate)
        r = rs.simulate(s, motion, case="IV", ub0=0.2)
        diffs.append(np.abs(r.ub[:, 0] - ref_c.ub[:, 0]).max())
    assert diffs[1] < 2e-5 and diffs[1] < diffs[0] / 50  # ~1/a
    m = mujoco_simulate(Structure(T0=0.0, friction="velocity", rate=1e4), motion, ub0=0.2)
    assert np.abs(m.ub[:, 0] - mj_c.ub[:, 0]).max() < 2e-4


@pytest.mark.parametrize("pressure_drop", [0.0, 0.02])
def test_mujoco_against_reference_on_corralitos_xyz_with_the_velocity_law(pressure_drop):
    # validate's tolerances (|ub| 2 %, V 3 %, N 3 %, ub NRMSE 5 %), the issue's; with and
    # without the pressure law (MuJoCo's N is the previous step's there)
    s = Structure(**VEL, pressure_drop=pressure_drop)
    motion = gm.load_record("corralitos", components="xyz")
    ref = rs.simulate(s, motion, case="IV")
    mj = mujoco_simulate(s, motion)
    assert ref.success and mj.success
    q = compare_results(mj, ref, s)["quantities"]
    errors = {"ub_peak": q["ub"]["peak_error"], "V_peak": q["V"]["peak_error"],
              "N_max": q["N"]["peak_error"], "ub_nrmse": q["ub"]["nrmse"]}
    for name, tol in _NO_UPLIFT:
        assert abs(errors[name]) <= tol, (name, errors[name])
    # the law changed the response: not the Coulomb (mu = 0.07) run
    coulomb = rs.simulate(Structure(), motion, case="IV")
    assert abs(ref.peaks["V_max_over_msg"] / coulomb.peaks["V_max_over_msg"] - 1) > 0.05


def test_slaved_slip_direction_speed_of_the_velocity_law_is_converged():
    # the velocity law's slaving speed (ReferenceSettings, 1e-4 m/s) against the Coulomb
    # runs' 1e-6: peaks within 1e-7 (measured 2e-9), far below every tolerance here
    from reference_solver import ReferenceSettings

    motion = gm.load_record("corralitos", components="xyz")
    s = Structure(**VEL)
    a = rs.simulate(s, motion, case="IV")
    b = rs.simulate(s, motion, case="IV",
                    settings=ReferenceSettings(velocity_slip_direction_speed=1e-6))
    for k in ("ub_max_m", "V_max_over_msg", "N_max_over_W", "f_max_over_W"):
        assert a.peaks[k] == pytest.approx(b.peaks[k], rel=1e-7), k
    assert a.params["solver_steps"] < b.params["solver_steps"]


def test_energy_balance_holds_with_the_velocity_law():
    # friction dissipation is the integral of mu(v) N v dt: the reference's balance closes to
    # its integration tolerance (as the Coulomb runs, tests/test_reference_consistency.py)
    r = rs.simulate(Structure(friction="velocity", pressure_drop=0.02),
                    gm.load_record("corralitos", components="xyz"), case="IV")
    assert abs(r.energy["relative_residual"]) < 1e-6
    assert r.energy["friction"] > 0


def test_velocity_law_needs_the_tangent_dish_pair():
    with pytest.raises(ParameterError, match="tangent") as exc:
        mujoco_simulate(Structure(**VEL), gm.free(0.1), settings=MujocoSettings(dish="facets"))
    assert exc.value.argument == "friction"


def test_cached_model_is_not_changed_by_a_velocity_run():
    # the kernel writes a private copy's pair friction, never the cached model's
    from fps_mj.engines.mujoco.model import compile_model

    s = Structure(T0=0.0, **VEL)
    m = compile_model(s, MujocoSettings())
    before = m.pair_friction.copy()
    r = mujoco_simulate(s, gm.free(1.0), ub0=0.2)
    assert r.success
    np.testing.assert_array_equal(m.pair_friction, before)


def test_the_law_is_a_simulate_flag_a_sweep_axis_and_in_summary_params(tmp_path):
    import json

    from fps_mj.cli.main import main
    from fps_mj.studies.sweep import PARAM_INFO, expand_runs, run_spec, spec_from_dict

    for name in ("friction", "mu_slow", "mu_fast", "rate", "pressure_drop", "pressure_alpha",
                 "contact_area", "capacity", "rim", "rim_stiffness", "rim_restitution"):
        assert name in PARAM_INFO
    runs = expand_runs(spec_from_dict({"records": ["free"], "T0": [0.5],
                                       "friction": ["coulomb", "velocity"],
                                       "mu_slow": [0.04, 0.05]}))
    assert {(run_spec(r).structure.friction, run_spec(r).structure.mu_slow)
            for r in runs} == {("coulomb", 0.04), ("coulomb", 0.05), ("velocity", 0.04),
                               ("velocity", 0.05)}
    rc = main(["simulate", "--record", "free", "--duration", "1", "--friction", "velocity",
               "--mu-slow", "0.05", "--mu-fast", "0.11", "--rate", "25", "--ub0", "0.1",
               "--out", str(tmp_path)])
    assert rc == 0
    p = json.loads((tmp_path / "summary.json").read_text())["params"]
    assert (p["friction"], p["mu_slow"], p["mu_fast"], p["rate"]) == ("velocity", 0.05, 0.11,
                                                                       25.0)
    assert p["capacity"] == pytest.approx(0.65) and p["rim"] == "fail"

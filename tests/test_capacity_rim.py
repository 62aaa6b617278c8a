"""Displacement capacity and restrainer rim, issue 11 part 2 (docs/physics.md §9).

Both engines take u_cap from the Structure (default 0.65 R). ``rim = "fail"`` stops the run at
u_cap with a message naming the time and displacement; ``rim = "impact"`` puts a stiff,
frictionless radial contact there (a located event in the reference, a contact in MuJoCo) with
its own stiffness and restitution. Tolerances are the issue's (capacity time 1 %, restitution
0.02) or say where they come from.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import reference_solver as rs
from fps_mj.cli.main import main
from fps_mj.core import ground_motion as gm
from fps_mj.core.results import Status, capacity_time
from fps_mj.core.structure import (
    G,
    ParameterError,
    Structure,
    kelvin_voigt_restitution,
    kelvin_voigt_zeta,
)
from fps_mj.engines.mujoco.run import simulate as mujoco_simulate
from fps_mj.engines.mujoco.settings import MujocoSettings, capacity


def test_capacity_is_one_value_for_both_engines():
    s = Structure()
    assert s.capacity_eff == pytest.approx(0.65 * s.R)
    for st in (s, Structure(R=2.0, capacity=0.9)):
        for dish in ("tangent", "facets", "hfield"):
            assert capacity(st, MujocoSettings(dish=dish)) == st.capacity_eff
    with pytest.raises(ParameterError) as exc:
        capacity(Structure(capacity=0.7), MujocoSettings(plan_radius=0.6))
    assert exc.value.argument == "plan_radius"
    with pytest.raises(ParameterError) as exc:
        Structure(capacity=1.2)
    assert exc.value.argument == "capacity"


@pytest.mark.parametrize("T0", [0.0, 0.5])
def test_a_pulse_that_reaches_the_capacity_fails_both_engines_at_the_same_time(T0):
    # a 1 g, 2 s sine pulse drives the base past 0.65 m; the issue: times within 1 %
    # (measured: 3e-5 rigid)
    s = Structure(T0=T0)
    motion = gm.pulse("x", 1.0, 2.0)
    ref = rs.simulate(s, motion, case="IV")
    mj = mujoco_simulate(s, motion)
    times = []
    for r in (ref, mj):
        assert r.status is Status.FAILED
        t = capacity_time(r.message)
        assert t is not None, r.message
        assert "0.6500 m" in r.message  # the displacement, named
        assert [e["kind"] for e in r.events][-1] == "capacity"
        assert abs(math.hypot(r.events[-1]["ub_x"], r.events[-1]["ub_y"]) - 0.65) < 1e-6
        times.append(t)
    assert times[1] == pytest.approx(times[0], rel=0.01)
    # the output stops at the capacity
    assert ref.t[-1] <= times[0] and mj.t[-1] <= times[1] + 1e-12


def test_kelvin_voigt_restitution_closed_form_against_integration():
    # the closed form of a spring-dashpot contact released at zero force, against a direct
    # integration (rtol 1e-10)
    from scipy.integrate import solve_ivp

    w = 100.0  # [rad/s]; the restitution does not depend on it
    for zeta in (0.05, 0.255, 0.5):


        def rhs(_t, y, zeta=zeta):
            return [y[1], -w * w * y[0] - 2 * zeta * w * y[1]]

        def release(_t, y, zeta=zeta):
            return w * w * y[0] + 2 * zeta * w * y[1] if _t > 1e-6 else 1.0

        release.terminal, release.direction = True, -1
        sol = solve_ivp(rhs, (0, 1), [0.0, 1.0], events=release, rtol=1e-12, atol=1e-14)
        e_num = -sol.y_events[0][0][1]
        assert kelvin_voigt_restitution(zeta) == pytest.approx(e_num, rel=1e-8)
    assert kelvin_voigt_restitution(kelvin_voigt_zeta(0.5)) == pytest.approx(0.5, abs=1e-12)


def _rim_shot(capacity: float = 0.05, duration: float = 0.8):
    """A rigid structure on a nearly flat (R = 1000 m), frictionless dish, thrown at the rim:
    0.2 s of 0.1 g of ground acceleration gives the base 0.196 m/s outward, then it coasts."""
    s = Structure(T0=0.0, R=1000.0, mu=0.0, capacity=capacity, rim="impact",
                  rim_restitution=0.5)
    n = int(round(duration / 0.01)) + 1
    a = np.zeros((n, 3))
    a[:20, 0] = -0.1 * G
    return s, gm.GroundMotion(dt=0.01, accel=a)


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_rim_impact_conserves_momentum_and_gives_its_restitution(engine):
    s, motion = _rim_shot()
    if engine == "reference":
        r = rs.simulate(s, motion, case="I", output_dt=1e-5)
    else:
        r = mujoco_simulate(s, motion, output_dt=0.001)
    assert r.success, r.message
    kinds = [e["kind"] for e in r.events]
    assert kinds.count("rim_impact") == 1 and kinds.count("rim_release") == 1
    t_on = next(e["t"] for e in r.events if e["kind"] == "rim_impact")
    t_off = next(e["t"] for e in r.events if e["kind"] == "rim_release")
    before = np.flatnonzero(r.t < t_on - 0.002)[-1]
    after = np.flatnonzero(r.t > t_off + 0.002)[0]
    v0, v1 = r.vb[before, 0], r.vb[after, 0]
    assert v0 > 0.15
    # restitution: the 0.02 (measured 4e-5 reference, 2e-4 MuJoCo)
    assert -v1 / v0 == pytest.approx(s.rim_restitution, abs=0.02)
    # momentum: the impulse of the bearing's force (the ring's, and a pendular force of
    # 5e-5 W) equals the change of momentum; 1e-3 covers the quadrature of the sampled
    # force (trapezoid; the dashpot's force jumps at contact) in the reference, MuJoCo's is
    # its own discrete update (measured 2e-7)
    sl = slice(before, after + 1)
    impulse = np.trapezoid(r.f[sl, 0], r.t[sl])
    assert impulse == pytest.approx(s.m_total * (v0 - v1), rel=1e-3)
    # the peaks include the ring's force and the time on it (~ pi / w_d, 27 ms)
    assert r.peaks["rim_force_max_over_W"] > 1.0
    assert r.peaks["rim_s"] == pytest.approx(t_off - t_on, abs=2 * 5e-4)
    assert r.peaks["ub_max_m"] > s.capacity_eff  # it pressed into the ring


def test_rim_impact_in_both_engines_agrees():
    s, motion = _rim_shot()
    ref = rs.simulate(s, motion, case="IV")
    mj = mujoco_simulate(s, motion)
    assert ref.success and mj.success
    # peak force on the ring within 5 %: the ring's mass, stiffness and damping are the
    # same (mapped to MuJoCo's contact with an O(impedance) = 1 % change of mass), but the
    # dashpot's force jumps to c_r v at contact, which MuJoCo starts at a step boundary:
    # w_r dt = 0.05 at the default 0.5 ms (measured 2 % here, 0.2 % for u_cap = 0.3 m)
    assert mj.peaks["rim_force_max_over_W"] == pytest.approx(
        ref.peaks["rim_force_max_over_W"], rel=0.05)
    assert mj.peaks["rim_s"] == pytest.approx(ref.peaks["rim_s"], abs=2 * 5e-4)  # 2 steps
    # the reference's energy balance holds through the impact, the ring's dashpot and its
    # spring energy cut at release booked as impact loss: measured 6e-6 of the input
    # (Coulomb runs without the ring: 2e-9), so 1e-5
    assert abs(ref.energy["relative_residual"]) < 1e-5


def test_rim_impact_needs_the_sphere_slider_on_the_tangent_dish():
    with pytest.raises(ParameterError) as exc:
        mujoco_simulate(Structure(rim="impact"), gm.free(0.1),
                        settings=MujocoSettings(dish="facets"))
    assert exc.value.argument == "rim"


def test_sweep_beyond_capacity_finishes_marks_the_runs_and_exits_0(tmp_path, capsys):
    # pulses of 0.1 g and 1 g (2 s): the first stays inside u_cap = 0.3 m, the second does
    # not; two periods so that the plots are made
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'records = ["pulse"]\n'
        'T0 = [0.5, 1.0]\n'
        'runs = [{engine = "reference", case = "I"}, {engine = "reference", case = "IV"}]\n'
        'pulse_amp = [0.1, 1.0]\n'
        'pulse_period = 2.0\n'
        'duration = 4\n'
        'capacity = 0.3\n'
    )
    out = tmp_path / "out"
    rc = main(["sweep", str(spec), "--out", str(out), "--workers", "1"])
    assert rc == 0, capsys.readouterr().err
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    status = {(r["pulse_amp"], r["case"], r["T0"]): r["status"] for r in rows}
    assert set(status.values()) == {"success", "capacity"}
    strong = [r for r in rows if float(r["pulse_amp"]) == 1.0]
    assert all(r["status"] == "capacity" for r in strong)
    assert all(capacity_time(r["message"]) > 0 for r in strong)
    assert all(r["ub_max_m"] == "" for r in strong)  # no peaks from a run that stopped
    assert (out / "plots" / "fig8_case_I_vs_IV.png").exists()
    # a rerun keeps them (an outcome, not a failure to retry)
    rc = main(["sweep", str(spec), "--out", str(out), "--workers", "1"])
    assert rc == 0
    assert "0 computed" in capsys.readouterr().out


def test_capacity_runs_are_marked_on_the_plots(tmp_path):
    from fps_mj.studies import sweep_plots

    calls = []
    orig = sweep_plots._mark_capacity

    def spy(ax, rows):
        calls.append(len(rows))
        return orig(ax, rows)

    rows = []
    for T0 in (0.5, 1.0, 1.5):
        for case in ("I", "IV"):
            rows.append(dict(record="r", components="x", T0=T0, engine="reference", case=case,
                             status="success", ub_max_m=0.1 * T0, V_max_over_msg=0.2,
                             N_max_over_W=1.0, N_min_over_W=1.0))
    rows.append(dict(record="r", components="x", T0=2.0, engine="reference", case="IV",
                     status="capacity", ub_max_m=None, V_max_over_msg=None))
    sweep_plots._mark_capacity = spy
    try:
        made = sweep_plots.make_plots(rows, tmp_path)
    finally:
        sweep_plots._mark_capacity = orig
    assert any(p.name == "fig8_case_I_vs_IV.png" for p in made)
    assert calls and max(calls) == 1


@pytest.mark.parametrize("T0", [0.0, 0.5])
def test_rim_blow_high_on_the_dish_lifts_off_alike_in_mujoco_and_the_gap_model(T0):
    # the 1 g, 2 s pulse drives the slider into the ring at 0.65 R, where the horizontal blow
    # unloads the steep dish: both MuJoCo and the reference's gap model fly. validate's
    # uplift tolerances (flight time 10 %), |ub| 2 %; the ring's force peak 5 % (the
    # dashpot's jump at contact, above). Measured: uplift 5.477 / 5.484 s (rigid),
    # 1.236 / 1.236 s (T0 = 0.5 s); ring force 1.2 %, 1.0 %; |ub| < 0.1 %
    s = Structure(T0=T0, rim="impact")
    motion = gm.pulse("x", 1.0, 2.0)
    ref = rs.simulate(s, motion, case="physical")
    mj = mujoco_simulate(s, motion)
    assert ref.success and mj.success, (ref.message, mj.message)
    assert ref.peaks["uplift_s"] > 1.0
    assert mj.peaks["uplift_s"] == pytest.approx(ref.peaks["uplift_s"], rel=0.10)
    assert mj.peaks["ub_max_m"] == pytest.approx(ref.peaks["ub_max_m"], rel=0.02)
    assert mj.peaks["rim_force_max_over_W"] == pytest.approx(
        ref.peaks["rim_force_max_over_W"], rel=0.05)
    assert mj.peaks["rim_s"] == pytest.approx(ref.peaks["rim_s"], rel=0.05)

"""The physical gap model (docs/physics.md §3): no-uplift limit, restitution, flight kinematics."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import reference_solver as rs
from fps_mj.core import ground_motion as gm
from fps_mj.core.structure import G, Structure
from reference_solver import equations as eq

PEAKS = ("ub_max_m", "ubx_max_m", "V_max_over_msg", "f_max_over_W", "N_max_over_W",
         "N_min_over_W")


def test_stiff_gap_without_uplift_matches_case_IV():
    m = gm.load_record("corralitos")
    r4 = rs.simulate(Structure(), m, case="IV")
    errors = []
    for deflection in (1e-4, 1e-5):  # static deflection W / kv [m]: default, then stiffer
        s = Structure(kv=Structure().W / deflection)
        rp = rs.simulate(s, m, case="physical")
        assert r4.success and rp.success
        assert rp.peaks["uplift_s"] == 0.0  # no uplift under Corralitos
        errors.append({k: abs(rp.peaks[k] / r4.peaks[k] - 1) for k in PEAKS})
    # issue 2: with a stiff kv (10 um static deflection) within 1 % on peaks
    for k in PEAKS:
        assert errors[1][k] < 1e-2, (k, errors[1][k])
    # and the gap model tends to case IV as kv grows: every difference shrinks
    for k in PEAKS:
        assert errors[1][k] < errors[0][k] or errors[1][k] < 1e-4, k


def _rigid_contact_flight(A, T):
    """Closed-form flight of a rigid block launched by a vertical full-sine pulse
    a_gz = A g sin(2 pi t / T): liftoff when a_gz = -g, then z'' = -g - a_gz(t) relative to the
    ground from z = z' = 0, until z = 0 again. Returns (t_liftoff, flight time) [s]."""
    w = 2 * math.pi / T
    tl = T / 2 + math.asin(1 / A) / w

    def z(t):
        tt = min(t, T)
        zz = -G * (tt - tl) ** 2 / 2 + A * G / w * (
            (math.sin(w * tt) - math.sin(w * tl)) / w - math.cos(w * tl) * (tt - tl))
        if t > T:
            vT = -G * (T - tl) + A * G / w * (math.cos(w * T) - math.cos(w * tl))
            zz += vT * (t - T) - G * (t - T) ** 2 / 2
        return zz

    ts = np.linspace(tl + 1e-4, tl + 10, 100_000)
    zs = np.array([z(t) for t in ts])
    i = np.argmax(zs < 0)
    return tl, brentq(z, ts[i - 1], ts[i], xtol=1e-14) - tl


@pytest.mark.parametrize("A,T", [(2.0, 1.0), (1.5, 0.5), (3.0, 0.3)])
def test_vertical_pulse_beyond_g_gives_flight_with_free_flight_time(A, T):
    s = Structure(T0=0.0)
    r = rs.simulate(s, gm.pulse("z", A, T, duration=T + 1.5), case="physical", output_dt=0.001)
    assert r.success, r.message
    lift = [e for e in r.events if e["kind"] == "liftoff"]
    imp = [e for e in r.events if e["kind"] == "impact"]
    assert lift and imp
    tl, t_flight = _rigid_contact_flight(A, T)
    # issue 2: the flight time matches free-flight kinematics within 2 %
    assert imp[0]["t"] - lift[0]["t"] == pytest.approx(t_flight, rel=2e-2)
    # N = 0 throughout the flight, and positive on both sides of it
    inside = (r.t > lift[0]["t"]) & (r.t < imp[0]["t"])
    assert inside.sum() > 10
    assert np.all(r.N[inside] == 0.0) and np.all(r.phase[inside] == 2)
    assert r.peaks["uplift_s"] > t_flight
    # the impact drives N far above the weight
    assert r.peaks["N_max_over_W"] > 1.0


@pytest.mark.parametrize("A,T", [(2.0, 1.0), (1.5, 0.5), (3.0, 0.3)])
def test_drop_restitution_equals_e(A, T):
    s = Structure(T0=0.0, e=0.9)  # rigid block: the effective mass of the impact is m_s + m_b
    r = rs.simulate(s, gm.pulse("z", A, T, duration=T + 1.5), case="physical")
    assert r.success, r.message
    ev = [e for e in r.events if e["kind"] in ("impact", "liftoff")]
    # the first impact after the launch, and the liftoff that ends that contact
    k = next(i for i, e in enumerate(ev) if e["kind"] == "impact")
    assert ev[k + 1]["kind"] == "liftoff"
    e_meas = -ev[k + 1]["gap_rate"] / ev[k]["gap_rate"]
    # issue 2: the measured restitution is within 0.01 of e
    assert e_meas == pytest.approx(s.e, abs=0.01)


def _uplift_motions():
    """The uplift pulse of issue 9 (``fps-mj simulate --record pulse --pulse-axis z --pulse-amp
    1.5 --pulse-period 0.5 --T0 0``, which reported N_min_over_W = -2.7e-7), and a harder one:
    3 g vertical with 1 g horizontal over 0.3 s on flexible columns (T0 = 2 s), which lifts off
    and lands again some 27 times, from stick and from slip."""
    z = gm.pulse("z", 3.0, 0.3)
    x = gm.pulse("x", 1.0, 0.3)
    return {
        "cli_pulse": (Structure(T0=0.0), gm.pulse("z", 1.5, 0.5)),
        "harder": (Structure(T0=2.0), gm.GroundMotion(dt=z.dt, accel=z.accel + x.accel)),
    }


@pytest.mark.parametrize("name", ["cli_pulse", "harder"])
def test_gap_force_is_never_negative(name):
    s, motion = _uplift_motions()[name]
    r = rs.simulate(s, motion, case="physical", output_dt=0.001)
    assert r.success, r.message
    kinds = [e["kind"] for e in r.events]
    assert "liftoff" in kinds and "impact" in kinds  # the runs do reach the unilateral limit
    # N = max(0, kv delta + cv delta_dot) (docs/physics.md §3): no tolerance, the element cannot
    # pull. The peak is taken over every step and event, the series on the output grid.
    assert np.all(r.N >= 0.0)
    assert r.peaks["N_min_over_W"] == 0.0  # reached in flight
    assert all(e["N_after"] >= 0.0 for e in r.events)


def test_gap_element_clamps_a_pulling_force_and_keeps_it_as_liftoff_event():
    # White box: a contact state whose spring-dashpot would pull (kv delta + cv delta_dot < 0)
    # transmits N = 0, and the event function (the unclamped force) is negative there.
    s = Structure(T0=0.0)
    motion = gm.free(1.0)
    _, st = rs.solver.simulate_with_states(s, motion, case="physical")
    par = st["par"]
    y = st["y"][0].copy()
    y[eq.Y_DL] = 1e-6  # [m] compression
    y[eq.Y_DLD] = -1.0  # [m/s] opening fast: cv * 1 m/s >> kv * 1e-6 m
    assert par[eq.P_KV] * y[eq.Y_DL] + par[eq.P_CV] * y[eq.Y_DLD] < 0
    dy = np.zeros(eq.NY)
    d = np.zeros(eq.ND)
    eq.evaluate(0.0, y, eq.STICK, par, st["accel"], st["dt"], dy, d)
    assert d[eq.D_N] == 0.0
    assert d[eq.D_EV_B] == pytest.approx(par[eq.P_KV] * y[eq.Y_DL] + par[eq.P_CV] * y[eq.Y_DLD],
                                         rel=1e-12)  # one multiply-add of round-off

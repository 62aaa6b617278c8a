"""The frame reference solver (reference_solver.frame): consistency, closed forms, energy,
convergence and uplift of the paper's four-storey frame on three FPS bearings."""

import math

import numpy as np
import pytest

import reference_solver as rs
from fps_mj.core import frame as fm
from fps_mj.core import ground_motion as gm
from fps_mj.core.results import PEAK_KEYS
from fps_mj.core.structure import G, Structure
from reference_solver.frame import FrameSettings, reduce_frame, simulate_frame

PEAKS_1 = ("ub_max_m", "f_max_over_W", "N_max_over_W", "N_min_over_W")


@pytest.fixture(scope="module")
def corralitos():
    return gm.load_record("corralitos", components="xz")


@pytest.fixture(scope="module")
def pacoima_runs():
    # Pacoima (San Fernando 1971) x+z: the built-in record that lifts the outer bearings
    m = gm.load_record("pacoima", components="xz")
    return m, {name: simulate_frame(fm.load_frame(name), m, model="exact")
               for name in fm.BUILTIN_FRAMES}


@pytest.fixture(scope="module")
def exact_runs(corralitos):
    return {name: simulate_frame(fm.load_frame(name), corralitos, model="exact")
            for name in fm.BUILTIN_FRAMES}


def one_storey(s: Structure, h: float = 3.0) -> fm.FrameStructure:
    """The single-storey system of docs/physics.md §1 as a frame description: one column with
    E A / h = k_z and 12 E I / h^3 = k between two nodes with fixed rotations, masses m_b and m_s
    lumped at them, one bearing; constant modal damping xi gives c on the lateral mode and
    2 xi beta omega0 m_s = beta c = c_z on the vertical one, as in the single-storey model."""
    return fm.FrameStructure(
        "one-storey", (fm.Material("m", 1.0),),
        (fm.Section("col", "m", s.kz * h, s.k * h**3 / 12, 0.0),),
        (fm.Node("B", 0.0, 0.0, mass=s.m_b, fix_rotation=True),
         fm.Node("S", 0.0, h, mass=s.m_s, fix_rotation=True)),
        (fm.Element("C", "B", "S", "col", "column"),),
        (fm.Bearing("1", "B", s.R, s.mu, s.e, s.kv_eff),), xi=s.xi)


def test_one_storey_description_reproduces_the_single_storey_solver(corralitos):
    s = Structure()
    ref = rs.simulate(s, corralitos, case="physical")
    fr = simulate_frame(one_storey(s), corralitos, settings=FrameSettings(rtol=1e-9))
    assert ref.success and fr.success
    # issue 10: peaks to 1e-6 relative (both at tight tolerances: the two integrate the same
    # equations in different coordinates, polar (x_b, delta) against Cartesian (u, v))
    for k in PEAKS_1:
        assert fr.result.peaks[k] == pytest.approx(ref.peaks[k], rel=1e-6), k
    assert fr.result.peaks["uplift_s"] == ref.peaks["uplift_s"] == 0.0
    # V differs by design: the frame's column shear is the elastic member force K_e u_e, the
    # single-storey V = k u + c u' includes the dashpot (1.4 % here)
    assert fr.result.peaks["V_max_over_msg"] == pytest.approx(ref.peaks["V_max_over_msg"],
                                                              rel=0.03)


def test_one_storey_description_reproduces_flight_and_impact():
    # a vertical pulse beyond g: the single-storey physical model flies 1.43 s in 34 events
    s = Structure()
    m = gm.pulse("z", 2.0, 0.5, duration=3.0)
    ref = rs.simulate(s, m, case="physical")
    fr = simulate_frame(one_storey(s), m, settings=FrameSettings(rtol=1e-9))
    assert ref.peaks["uplift_s"] > 1.0
    assert [e["kind"] for e in fr.events] == [e["kind"] for e in ref.events]
    assert fr.result.peaks["uplift_s"] == pytest.approx(ref.peaks["uplift_s"], rel=1e-6)
    for a, b in zip(fr.events, ref.events):
        assert a["t"] == pytest.approx(b["t"], abs=1e-7)
    # the impact peak N is a sharp maximum sampled at the steps of either solver: 1e-4
    # (measured 2e-5 at rtol 1e-9, 3e-4 at 1e-8)
    assert fr.result.peaks["N_max_over_W"] == pytest.approx(ref.peaks["N_max_over_W"], rel=1e-4)
    # N_min = 0 at liftoff: here clamped at 0, the single-storey solver keeps its O(1e-6 W)
    # event-resolution remainder
    assert fr.result.peaks["N_min_over_W"] == 0.0 and abs(ref.peaks["N_min_over_W"]) < 1e-5


def test_approximate_model_of_a_rigid_frame_is_single_storey_case_I(corralitos):
    ref = rs.simulate(Structure(T0=0.0), corralitos, case="I")
    for name in fm.BUILTIN_FRAMES:
        # 1000x stiffer concrete: T0 = 17-22 ms. Exactly rigid is not an option with three
        # bearings: their friction forces would be statically indeterminate while stuck. The
        # measured gap shrinks with the stiffness (ub: 1.3 %, 0.4 %, 0.15 % at 100x, 1000x,
        # 10^4x for frame4-nofb); 1000x is within 0.5 % on ub and f, 1 % on V
        r = simulate_frame(fm.load_frame(name).scaled_stiffness(1e3), corralitos,
                           model="approximate")
        assert r.success
        assert r.result.peaks["ub_max_m"] == pytest.approx(ref.peaks["ub_max_m"], rel=5e-3)
        assert r.result.peaks["f_max_over_W"] == pytest.approx(ref.peaks["f_max_over_W"],
                                                               rel=5e-3)
        assert r.result.peaks["V_max_over_msg"] == pytest.approx(ref.peaks["V_max_over_msg"],
                                                                 rel=1e-2)
        assert r.result.peaks["N_max_over_W"] == r.result.peaks["N_min_over_W"] == 1.0


@pytest.mark.parametrize("model", ["approximate", "exact"])
def test_rigid_frame_swings_with_the_pendulum_half_period(model):
    # docs/physics.md §7: from rest at x0 = 0.2 m > mu R the rigid block slides for pi sqrt(R/g)
    # and stops at -(x0 - 2 mu R) = -0.06 m; issue 10: within 0.2 %, all bearings together
    half = math.pi * math.sqrt(1.0 / G)
    for name in fm.BUILTIN_FRAMES:
        s = fm.load_frame(name).scaled_stiffness(1e3)
        r = simulate_frame(s, gm.free(duration=1.6, dt=0.01), model=model, ub0=0.2)
        assert r.success
        stops = {}
        for e in r.events:
            if e["kind"] in ("stick", "slip") and e["t"] > 0.5:
                stops.setdefault(e["bearing"], e["t"])
        assert set(stops) == {"1", "2", "3"}
        for t in stops.values():
            assert t == pytest.approx(half, rel=2e-3)
        assert max(stops.values()) - min(stops.values()) < 1e-3 * half
        # large-amplitude geometry: the rebound is smaller than 0.06 m by O(x0^3 / R^2)
        assert np.allclose(r.ub_x[-1], -0.06, atol=2e-3)


@pytest.mark.parametrize("name", fm.BUILTIN_FRAMES)
def test_stuck_frame_vibrates_with_its_period_and_modal_damping(name):
    # bearings that cannot slide (mu = 1): after a small pulse the roof vibrates freely in the
    # first mode of the frame on its gap springs (a little longer than T0 on held bearings) with
    # the modal damping xi = 0.05. Period within 0.5 % (measured 0.1 %: zero crossings at 1 ms
    # samples with the higher modes decayed), xi within 5 % (measured < 1 %)
    s = fm.load_frame(name).replace_bearings(mu=1.0)
    r = simulate_frame(s, gm.pulse("x", 0.05, 0.55, duration=8.0), output_dt=0.001)
    assert r.success and np.all(r.phase == 0)
    u = r.floor_u[:, -1] - r.floor_u[0, -1]
    late = r.result.t > 2.5
    t, u = r.result.t[late], u[late]
    crossings = t[1:][np.sign(u[1:]) != np.sign(u[:-1])]
    T = 2 * np.mean(np.diff(crossings))
    red = r.reduced
    K = red.K.copy()
    for i, b in enumerate(s.bearings):
        K[red.bdof[i, 1], red.bdof[i, 1]] += b.kv
    keep = [i for i in range(red.n) if i not in set(red.bdof[:, 0].tolist())]
    w2 = np.linalg.eigvals(np.linalg.solve(red.M[np.ix_(keep, keep)], K[np.ix_(keep, keep)]))
    T1 = 2 * math.pi / math.sqrt(np.sort(w2.real)[0])
    assert T == pytest.approx(T1, rel=5e-3)
    peaks = np.array([abs(u[i]) for i in range(1, len(u) - 1)
                      if abs(u[i]) >= abs(u[i - 1]) and abs(u[i]) > abs(u[i + 1])])
    xi = np.log(peaks[:-1] / peaks[1:]).mean() / math.pi  # log decrement per half cycle
    assert xi == pytest.approx(s.xi, rel=0.05)


def test_energy_balance_over_corralitos(exact_runs, corralitos):
    # issue 10: residual < 0.1 % of the input (measured: < 1e-7), gap dissipation included
    runs = dict(exact_runs)
    runs["approx"] = simulate_frame(fm.load_frame("frame4-nofb"), corralitos,
                                    model="approximate")
    runs["lumped"] = simulate_frame(fm.load_frame("frame4-nofb"), corralitos,
                                    settings=FrameSettings(mass="lumped"))
    for name, r in runs.items():
        assert r.success, name
        e = r.result.energy
        assert abs(e["relative_residual"]) < 1e-3, (name, e)
        assert e["friction"] > 0.5 * e["input"]


def test_energy_balance_with_uplift_and_impacts(pacoima_runs):
    # the same 0.1 % with liftoffs and impacts (the spring energy cut at liftoff and the gap
    # dashpot count as impact dissipation); measured < 1e-8
    _, runs = pacoima_runs
    for name, r in runs.items():
        assert r.success, name
        assert r.result.peaks["uplift_s"] > 0.1
        e = r.result.energy
        assert e["impact"] > 0
        assert abs(e["relative_residual"]) < 1e-3, (name, e)


def test_uplift_under_a_record_is_under_the_outer_columns(pacoima_runs):
    # the paper: "uplift occurs in isolators under columns 1 and 3"
    _, runs = pacoima_runs
    for r in runs.values():
        up = {b["name"]: b["uplift_s"] for b in r.bearings}
        assert up["1"] > 0.1 and up["3"] > 0.1
        assert up["2"] < 0.1 * min(up["1"], up["3"])
        # the impacts raise N above twice the static load (paper: 2-3.7 and 2.2-5.8)
        assert r.peaks["N_max_over_W"] > 2


def test_exact_model_outputs(exact_runs):
    for r in exact_runs.values():
        res = r.result
        assert set(res.peaks) == set(PEAK_KEYS)
        assert r.N.shape == (res.t.size, 3) and r.floor_u.shape == (res.t.size, 4)
        assert r.column_shear.shape == r.column_drift.shape == (res.t.size, 3)
        # drift of the ground columns: (u_floor1 - ub_x) / 2.76 m
        assert np.allclose(r.column_drift[:, 0], (r.floor_u[:, 0] - r.ub_x[:, 0]) / 2.76,
                           atol=1e-9)
        cols = r.columns()
        for k in ("ub_x_1", "ub_z_3", "N_2", "f_1", "phase_3", "u_F4", "a_F1", "Vc_C1-1"):
            assert k in cols, k
        for b in r.bearings:
            assert set(b) >= {"ub_max_m", "N_max_over_W", "N_min_over_W", "uplift_s"}
        # the run starts from the static state: N (kv delta + cv delta' of the solver's own
        # reduced state) equals the frame's static analysis at t = 0, the bearings stuck
        assert np.allclose(r.N[0], r.reduced.static.N, rtol=1e-9)
        assert np.all(r.phase[0] == 0)
        # the shared schema carries bearing 1
        assert np.array_equal(res.N, r.N[:, 0])
        # the paper's trend: overturning and vertical input spread N around W (Corralitos
        # x+z: no uplift, N/W within about 0.3-2.2)
        assert 0.2 < res.peaks["N_min_over_W"] < 1 < res.peaks["N_max_over_W"] < 2.5


def test_reduced_static_state_is_the_static_analysis_whatever_the_cut():
    # the residual vectors make the gravity state exact even with the modes cut at 50 Hz
    for name in fm.BUILTIN_FRAMES:
        s = fm.load_frame(name)
        red = reduce_frame(s, settings=FrameSettings(f_cut=50.0))
        kv = np.array([b.kv for b in s.bearings])
        N = -kv * red.xi0[red.bdof[:, 1]]
        assert np.allclose(N, red.static.N, rtol=1e-9)
        assert N.sum() == pytest.approx(fm.FrameModel(s).total_mass * G, rel=1e-9)


def test_convergence_in_the_tolerance(pacoima_runs):
    # issue 10: tightening the tolerance 10x changes peak N and column shear by < 0.5 %;
    # on a record with uplift and impacts (measured: < 1e-4)
    m, runs = pacoima_runs
    name = "frame4-nofb"
    tight = simulate_frame(fm.load_frame(name), m, settings=FrameSettings(rtol=1e-7))
    base = runs[name]
    for a, b in zip(base.bearings, tight.bearings):
        assert a["N_max_over_W"] == pytest.approx(b["N_max_over_W"], rel=5e-3)
        assert a["uplift_s"] == pytest.approx(b["uplift_s"], rel=5e-3, abs=1e-4)
    assert base.peaks["column_shear_max_N"] == pytest.approx(tight.peaks["column_shear_max_N"],
                                                             rel=5e-3)
    assert base.result.peaks["ub_max_m"] == pytest.approx(tight.result.peaks["ub_max_m"],
                                                          rel=1e-4)


@pytest.mark.slow
def test_convergence_in_the_modal_cut(exact_runs, corralitos):
    # the Craig-Bampton cut at 100 Hz (+ residual vectors) against all modes: < 0.5 % on peak
    # N and column shear (measured 0.07 % and 0.3 %)
    for name in fm.BUILTIN_FRAMES:
        cut = simulate_frame(fm.load_frame(name), corralitos,
                             settings=FrameSettings(f_cut=100.0))
        full = exact_runs[name]
        for a, b in zip(cut.bearings, full.bearings):
            assert a["N_max_over_W"] == pytest.approx(b["N_max_over_W"], rel=5e-3)
        assert cut.peaks["column_shear_max_N"] == pytest.approx(
            full.peaks["column_shear_max_N"], rel=5e-3)


@pytest.mark.parametrize("name", fm.BUILTIN_FRAMES)
def test_vertical_pulse_beyond_g_lifts_every_bearing_and_lands_it(name):
    # a_gz = 2 g sin(2 pi t / 0.5 s): the ground falls away faster than g from t = 0.29 s
    r = simulate_frame(fm.load_frame(name), gm.pulse("z", 2.0, 0.5, duration=3.0))
    assert r.success
    for b in r.bearings:
        kinds = [e["kind"] for e in r.events if e["bearing"] == b["name"]]
        assert "liftoff" in kinds and "impact" in kinds
        assert b["uplift_s"] > 0.3
        assert b["N_max_over_W"] > 2  # the landing
    # the free-flight liftoff instant: a_gz = -g at T/2 + asin(1/2) / omega = 0.2917 s,
    # reached a little earlier by the frame's own vertical vibration
    t_lift = [e["t"] for e in r.events if e["kind"] == "liftoff"][:3]
    assert np.allclose(t_lift, 0.25 + math.asin(0.5) / (2 * math.pi / 0.5), atol=5e-3)
    assert np.all(r.phase[-1] != 2)  # all landed, in contact at the end
    assert abs(r.result.energy["relative_residual"]) < 1e-3  # impacts included


@pytest.mark.parametrize("name", fm.BUILTIN_FRAMES)
def test_overturning_lifts_the_outer_bearings_not_the_inner(name):
    # a_gx = 0.5 g sin(2 pi t / 1 s): overturning lifts bearing 3 first, later bearing 1; the
    # inner bearing 2 stays down (the paper's uplift under columns 1 and 3)
    r = simulate_frame(fm.load_frame(name), gm.pulse("x", 0.5, 1.0, duration=3.0))
    assert r.success
    lifts = [e for e in r.events if e["kind"] == "liftoff"]
    assert lifts[0]["bearing"] in ("1", "3")
    up = {b["name"]: b["uplift_s"] for b in r.bearings}
    assert up["1"] > 0 and up["3"] > 0 and up["2"] == 0.0
    assert r.result.peaks["N_min_over_W"] == 0.0


def test_failure_is_a_failed_result_not_an_exception():
    # a 3 g, 2 s horizontal pulse throws the sliders off their dishes
    r = simulate_frame(fm.load_frame("frame4-nofb"), gm.pulse("x", 3.0, 2.0, duration=4.0))
    assert not r.success
    assert "failed" in r.result.message
    assert all(math.isnan(v) for v in r.result.peaks.values())
    assert math.isnan(r.bearings[0]["N_max_over_W"])


def test_bad_arguments_raise_input_error(corralitos):
    s = fm.load_frame("frame4-fb")
    with pytest.raises(fm.InputError, match="model"):
        simulate_frame(s, corralitos, model="IV")
    with pytest.raises(fm.InputError, match="ub0"):
        simulate_frame(s, corralitos, ub0=2.0)
    with pytest.raises(fm.InputError, match="rtol"):
        FrameSettings(rtol=1.0)


def test_y_input_is_ignored_with_a_warning():
    m = gm.pulse("y", 0.3, 1.0, duration=1.5)
    r = simulate_frame(fm.load_frame("frame4-fb"), m)
    assert r.success and any("y component" in w for w in r.result.warnings)
    assert np.abs(r.ub_x).max() < 1e-12  # nothing moves it in the plane (rounding only)


def test_a_mechanism_is_an_input_error():
    s = one_storey(Structure())
    # a column on a bearing with its base and its top free to rotate: no lateral stiffness
    nodes = (fm.Node("B", 0.0, 0.0, mass=2e4), fm.Node("S", 0.0, 3.0, mass=1e5))
    pinned = fm.FrameStructure(s.name, s.materials, s.sections, nodes, s.elements, s.bearings)
    with pytest.raises(fm.InputError, match="not stable"):
        simulate_frame(pinned, gm.free(duration=1.0))

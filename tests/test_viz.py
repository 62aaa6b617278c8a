"""Tests of viz/: the dish mesh, the recording read back with rerun's own reader, the CLI flags.

The ``.rrd`` files are read back with the installed rerun-sdk's chunk reader
(``rerun.chunk.RrdReader(path).stream()``, rerun-sdk 0.41; pinned in pyproject.toml because the
reader API changes between releases). Scalars are stored by rerun as float64 and compared
exactly; the ``time`` timeline is stored as int64 nanoseconds, compared with ``round(t * 1e9)``;
positions are stored as float32 and compared with the float32 cast of what was logged.
"""

from __future__ import annotations

import argparse
import importlib
import math

import numpy as np
import pytest
from rerun.chunk import RrdReader

from fps_mj.core.results import Phase, SimulationResult, Status
from fps_mj.core.structure import G, Structure
from viz import recording
from viz.recording import (
    DISH_RINGS,
    DISH_SEGMENTS,
    dish_mesh,
    dish_triangle_count,
    dish_vertex_count,
)


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------
def read_rrd(path) -> dict:
    """{(entity_path, static): {column name: pyarrow array concatenated over chunks}}."""
    import pyarrow as pa

    parts: dict = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        key = (chunk.entity_path, chunk.is_static)
        cols = parts.setdefault(key, {})
        for name in batch.schema.names:
            if name.startswith("rerun.controls"):
                continue
            cols.setdefault(name, []).append(batch.column(name))
    return {k: {c: pa.concat_arrays(v) for c, v in cols.items()} for k, cols in parts.items()}


def time_ns(cols) -> np.ndarray:
    return np.asarray(cols[recording.TIMELINE].cast("int64"))


def scalars(data, entity) -> tuple[np.ndarray, np.ndarray]:
    """(time [ns], values) of a Scalars entity, sorted by time."""
    cols = data[(entity, False)]
    t = time_ns(cols)
    v = np.asarray(cols["Scalars:scalars"].flatten())
    assert len(v) == len(t), "one scalar per row"
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def synthetic_result(structure: Structure, *, engine="reference", case="IV", duration=6.0,
                     dt=0.005) -> SimulationResult:
    """A made-up but schema-complete result: an elliptic orbit on the dish, N varying, one
    interval of flight with N = 0 between t = 2 and 2.3 s. Not physics: for the logging code."""
    t = np.arange(0.0, duration + dt / 2, dt)
    w = 2 * np.pi / structure.isolated_period
    R = structure.R
    x = 0.2 * np.exp(-0.1 * t) * np.cos(w * t)
    y = 0.1 * np.exp(-0.1 * t) * np.sin(w * t)
    ub = np.column_stack([x, y, R - np.sqrt(R**2 - x**2 - y**2)])
    vb = np.gradient(ub, dt, axis=0)
    N = structure.W * (1 + 0.3 * np.sin(3.1 * t) + 1e-7 * np.pi)  # non-round values
    phase = np.full(len(t), int(Phase.SLIP))
    phase[np.abs(np.sin(0.7 * t)) < 0.05] = Phase.STICK
    flight = (t > 2.0) & (t < 2.3)
    phase[flight] = Phase.FLIGHT
    N[flight] = 0.0
    f = np.column_stack([N * x / R, N * y / R])
    speed = np.maximum(np.linalg.norm(vb, axis=1, keepdims=True), 1e-12)
    u = np.column_stack([0.01 * np.sin(7 * t), 0.005 * np.cos(7 * t), np.full_like(t, -1e-3)])
    return SimulationResult(
        t=t, ub=ub, vb=vb, u=u, N=N, f=f, f_mu=-structure.mu * N[:, None] * vb / speed,
        f_pend=f, V=u[:, :2] * structure.k, phase=phase, peaks={}, energy={},
        status=Status.SUCCESS, message="", engine=engine, case=case, params={})


RUN_ENTITIES = (
    "world/slider", "world/base", "world/superstructure", "world/column", "world/trail",
    "world/forces/normal", "world/forces/friction",
    "plots/N_over_W", "plots/f_over_W/x", "plots/f_over_W/y", "plots/V_over_msg/x",
    "plots/V_over_msg/y", "plots/ub/x", "plots/ub/y", "plots/phase", "phase",
)


def check_run(data, name: str, result: SimulationResult, structure: Structure) -> None:
    """Entity paths exist; N/W, f/W, ub and phase equal the result's at the logged times."""
    for e in RUN_ENTITIES:
        assert (f"/{name}/{e}", False) in data, f"missing /{name}/{e}"
    t_ns, n_over_w = scalars(data, f"/{name}/plots/N_over_W")
    # Logged times: the result's samples, rounded to rerun's int64 ns.
    np.testing.assert_array_equal(t_ns, np.round(result.t * 1e9).astype(np.int64))
    # rerun stores Scalars as float64: N / W comes back bit for bit ...
    np.testing.assert_array_equal(n_over_w, result.N / structure.W)
    # ... so N itself is recovered to 2 ulp (one division, one multiplication, each rounded).
    np.testing.assert_allclose(n_over_w * structure.W, result.N,
                               rtol=2 * np.finfo(float).eps, atol=0)
    _, fx = scalars(data, f"/{name}/plots/f_over_W/x")
    np.testing.assert_array_equal(fx, result.f[:, 0] / structure.W)
    _, vy = scalars(data, f"/{name}/plots/V_over_msg/y")
    np.testing.assert_array_equal(vy, result.V[:, 1] / (structure.m_s * G))
    _, uby = scalars(data, f"/{name}/plots/ub/y")
    np.testing.assert_array_equal(uby, result.ub[:, 1])
    _, ph = scalars(data, f"/{name}/plots/phase")
    np.testing.assert_array_equal(ph, np.asarray(result.phase, dtype=float))
    # Positions are stored as float32: the slider is the float32 cast of ub.
    cols = data[(f"/{name}/world/slider", False)]
    pos = np.asarray(cols["Points3D:positions"].flatten().flatten()).reshape(-1, 3)
    order = np.argsort(time_ns(cols), kind="stable")
    np.testing.assert_array_equal(pos[order], result.ub.astype(np.float32))


# --------------------------------------------------------------------------------------------
# dish mesh
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("R, a, rings, segments", [(1.0, 0.4, 24, 64), (2.5, 2.0, 3, 5)])
def test_dish_mesh_lies_on_the_sphere(R, a, rings, segments):
    v, tri, nrm = dish_mesh(R, a, rings=rings, segments=segments)
    assert v.shape == (1 + rings * segments, 3) == (dish_vertex_count(rings=rings,
                                                                      segments=segments), 3)
    assert tri.shape == (segments * (2 * rings - 1), 3) == (
        dish_triangle_count(rings=rings, segments=segments), 3)
    # Every vertex on |p - C0| = R, C0 = (0, 0, R) (docs/physics.md §1); 1e-12 m: round-off of
    # sqrt at R <= 2.5 m.
    np.testing.assert_allclose(np.linalg.norm(v - [0, 0, R], axis=1), R, rtol=0, atol=1e-12)
    assert np.hypot(v[:, 0], v[:, 1]).max() == pytest.approx(a, rel=1e-12)  # cos, sin round-off
    assert v[:, 2].min() == 0.0  # lowest point at the origin
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-12)
    # Every triangle is used once, faces up (its normal agrees with the inward normal).
    p0, p1, p2 = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    face = np.cross(p1 - p0, p2 - p0)
    assert np.all(np.einsum("ij,ij->i", face, nrm[tri[:, 0]]) > 0)
    assert len(np.unique(np.sort(tri, axis=1), axis=0)) == len(tri)
    assert set(np.unique(tri)) == set(range(len(v)))


@pytest.mark.parametrize("kwargs", [dict(R=0.0, plan_radius=0.1), dict(R=1.0, plan_radius=1.0),
                                    dict(R=1.0, plan_radius=-0.1)])
def test_dish_mesh_rejects_bad_geometry(kwargs):
    with pytest.raises(recording.VizError, match="R|plan_radius"):
        dish_mesh(**kwargs)


# --------------------------------------------------------------------------------------------
# recordings of synthetic results (the logging code, independent of the engines)
# --------------------------------------------------------------------------------------------
def test_two_runs_round_trip(tmp_path):
    s = Structure()
    ref = synthetic_result(s)
    muj = synthetic_result(s, engine="mujoco", duration=5.0)
    path = tmp_path / "two.rrd"
    recording.save_runs([("reference", ref), ("mujoco", muj)], s, path)

    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    # The file is finished when save_runs returns: its footer (the chunk manifest, which
    # RrdReader.store() needs) is already there.
    assert len(reader.store()) > 0
    assert len(reader.blueprints()) == 1, "the blueprint travels with the file"
    data = read_rrd(path)
    check_run(data, "reference", ref, s)
    check_run(data, "mujoco", muj, s)

    # The dish: static, with the vertex count of the formula.
    dish = data[("/dish", True)]
    pos = np.asarray(dish["Mesh3D:vertex_positions"].flatten().flatten()).reshape(-1, 3)
    assert len(pos) == dish_vertex_count() == 1 + DISH_RINGS * DISH_SEGMENTS
    a = recording.default_plan_radius(s.R, [ref, muj])
    np.testing.assert_array_equal(pos, dish_mesh(s.R, a)[0].astype(np.float32))
    assert ("/dish", False) not in data, "the dish is logged once, static"

    # Flight markers: one liftoff and one impact per run, at N/W of that time.
    for name, res in (("reference", ref), ("mujoco", muj)):
        t_lift, v_lift = scalars(data, f"/{name}/plots/events/liftoff")
        t_imp, _ = scalars(data, f"/{name}/plots/events/impact")
        i_lift = np.flatnonzero(res.phase == Phase.FLIGHT)[0]
        assert t_lift.tolist() == [round(res.t[i_lift] * 1e9)]
        assert v_lift.tolist() == [0.0]
        i_imp = np.flatnonzero(res.phase == Phase.FLIGHT)[-1] + 1
        assert t_imp.tolist() == [round(res.t[i_imp] * 1e9)]


def test_blueprint_in_the_file_points_at_logged_entities(tmp_path):
    """The blueprint store: a 3-D view, the six plots, the phase timeline, and every content
    expression names entities the recording has."""
    s = Structure()
    path = tmp_path / "bp.rrd"
    # 3 s: long enough for the synthetic flight (2-2.3 s), so the event markers exist too.
    recording.save_runs([("reference", synthetic_result(s, duration=3.0)),
                         ("mujoco", synthetic_result(s, engine="mujoco", duration=3.0))], s, path)
    reader = RrdReader(path)
    entities = {e for e, _ in read_rrd(path)}
    classes, queries = [], []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            classes += batch.column("ViewBlueprint:class_identifier").flatten().to_pylist()
        if "ViewContents:query" in batch.schema.names:
            queries += [q for row in batch.column("ViewContents:query").to_pylist() for q in row]
    from viz.blueprint import PLOTS

    assert sorted(classes).count("TimeSeries") == len(PLOTS) == 6
    assert {"3D", "StateTimeline", "TextLog", "TextDocument"} <= set(classes)
    for q in queries:
        if q.startswith("$origin"):
            continue
        if q.endswith("/**"):
            prefix = q[:-3]
            assert any(e == prefix or e.startswith(prefix + "/") for e in entities), q
        else:
            assert q in entities, q
    for run in ("reference", "mujoco"):
        assert f"/{run}/plots/N_over_W" in queries and f"/{run}/world/**" in queries


def test_force_arrows_and_bodies(tmp_path):
    s = Structure()
    res = synthetic_result(s, duration=2.0)
    path = tmp_path / "one.rrd"
    recording.save_single(res, s, path)
    data = read_rrd(path)

    def vecs(entity, comp):
        cols = data[(entity, False)]
        order = np.argsort(time_ns(cols), kind="stable")
        return np.asarray(cols[comp].flatten().flatten(), dtype=float).reshape(-1, 3)[order]

    normal = vecs("/reference/world/forces/normal", "Arrows3D:vectors")
    # |arrow| = NORMAL_ARROW_SCALE N / W; float32 storage: relative 1e-6 (float32 eps 6e-8,
    # times a few operations).
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1),
                               recording.NORMAL_ARROW_SCALE * res.N / s.W, rtol=1e-6, atol=1e-7)
    fric = vecs("/reference/world/forces/friction", "Arrows3D:vectors")
    np.testing.assert_allclose(fric, res.f_mu / s.W * recording.FRICTION_ARROW_SCALE,
                               rtol=1e-6, atol=1e-7)
    top = vecs("/reference/world/superstructure", "Boxes3D:centers")
    np.testing.assert_allclose(top, res.ub + res.u + [0, 0, recording.STOREY_HEIGHT],
                               rtol=0, atol=1e-6)  # float32 of values < 2 m: 1.2e-7 m
    # The column joins the top of the base slab to the bottom of the superstructure slab.
    cols = data[("/reference/world/column", False)]
    order = np.argsort(time_ns(cols), kind="stable")
    seg = np.asarray(cols["LineStrips3D:strips"].flatten().flatten().flatten(),
                     dtype=float).reshape(-1, 2, 3)[order]
    bottom = res.ub + [0, 0, recording.BASE_OFFSET + recording.BASE_HALF_SIZE[2]]
    np.testing.assert_allclose(seg[:, 0], bottom, rtol=0, atol=1e-6)  # float32, as above
    np.testing.assert_allclose(seg[:, 1], top - [0, 0, recording.SUPERSTRUCTURE_HALF_SIZE[2]],
                               rtol=0, atol=1e-6)
    # The trail ends at the slider's position at each update.
    cols = data[("/reference/world/trail", False)]
    t_upd = time_ns(cols)
    last = np.array([np.asarray(s_.values.flatten()).reshape(-1, 3)[-1]
                     for s_ in cols["LineStrips3D:strips"].flatten()])
    idx = np.searchsorted(np.round(res.t * 1e9).astype(np.int64), t_upd)
    np.testing.assert_array_equal(last, res.ub[idx].astype(np.float32))
    # ... and before it holds earlier samples of the path only, in time order, each row a
    # prefix of the next (the trail grows).
    rows = [np.asarray(s_.values.flatten()).reshape(-1, 3)
            for s_ in cols["LineStrips3D:strips"].flatten()]
    ub32 = res.ub.astype(np.float32)
    for k, (row, i) in enumerate(zip(rows, idx)):
        earlier = [int(np.flatnonzero((ub32 == v).all(axis=1))[0]) for v in row[:-1]]
        assert earlier == sorted(earlier) and all(e < i for e in earlier)
        if k:
            np.testing.assert_array_equal(rows[k - 1][:-1], row[:len(rows[k - 1]) - 1])


def test_flight_events_from_phase_and_from_located_events():
    s = Structure()
    res = synthetic_result(s, duration=3.0)
    ev = recording.flight_events(res)
    assert [e["kind"] for e in ev] == ["liftoff", "impact"]
    located = [{"t": 2.0012, "kind": "liftoff"}, {"t": 0.5, "kind": "slip"},
               {"t": 2.2987, "kind": "impact"}]
    import dataclasses

    res2 = dataclasses.replace(res, events=located)
    assert recording.flight_events(res2) == [located[0], located[2]]


def test_empty_and_failed_runs_are_logged(tmp_path):
    s = Structure()
    res = synthetic_result(s, duration=1.0)
    import dataclasses

    empty = dataclasses.replace(
        res, t=res.t[:0], ub=res.ub[:0], vb=res.vb[:0], u=res.u[:0], N=res.N[:0], f=res.f[:0],
        f_mu=res.f_mu[:0], f_pend=res.f_pend[:0], V=res.V[:0], phase=res.phase[:0],
        status=Status.FAILED, message="diverged at t = 0", engine="mujoco")
    path = tmp_path / "f.rrd"
    recording.save_runs([("reference", res), ("mujoco", empty)], s, path)
    data = read_rrd(path)
    text = data[("/mujoco/events", True)]["TextLog:text"].flatten().to_pylist()
    assert "diverged at t = 0" in text[0]
    assert ("/mujoco/plots/N_over_W", False) not in data


def test_bad_arguments_are_named(tmp_path):
    s = Structure()
    res = synthetic_result(s, duration=0.5)
    with pytest.raises(recording.VizError, match="path"):
        recording.save_single(res, s, tmp_path / "x.txt")
    with pytest.raises(recording.VizError, match="name"):
        recording.save_runs([("a/b", res)], s, tmp_path / "x.rrd")
    with pytest.raises(recording.VizError, match="distinct"):
        recording.save_runs([("a", res), ("a", res)], s, tmp_path / "x.rrd")


# --------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------
def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {o for a in parser._actions for o in a.option_strings}


def test_sink_flags_are_rerun_script_flags():
    import rerun as rr

    from fps_mj.cli.main import build_parser

    theirs = argparse.ArgumentParser()
    rr.script_add_args(theirs)
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    for cmd in ("view", "demo"):
        ours = _options(sub.choices[cmd])
        assert _options(theirs) <= ours, f"{cmd} lacks rerun flags"
        assert "--spawn" in ours


def test_parser_does_not_import_rerun():
    import subprocess
    import sys

    code = ("import sys; from fps_mj.cli.main import build_parser; build_parser(); "
            "print('rerun' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_conflicting_sinks_are_refused(tmp_path, capsys):
    from fps_mj.cli.main import main

    rc = main(["demo", "free", "--save", str(tmp_path / "a.rrd"), "--spawn"])
    assert rc == 2
    assert "--save, --spawn" in capsys.readouterr().err
    rc = main(["demo", "free", "--save", str(tmp_path / "a.txt")])
    assert rc == 2
    assert "--save must name a .rrd file" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# real engines
# --------------------------------------------------------------------------------------------
def _has(module: str) -> bool:
    try:
        importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module and not module.startswith(str(exc.name)):
            raise
        return False
    return True


needs_reference = pytest.mark.skipif(not _has("reference_solver"),
                                     reason="reference_solver not importable yet")
needs_mujoco = pytest.mark.skipif(not _has("fps_mj.engines.mujoco"),
                                  reason="fps_mj.engines.mujoco not importable yet")


@needs_reference
def test_simulate_rrd_logs_the_run_written_to_csv(tmp_path):
    """``fps-mj simulate --rrd``: N/W in the recording equals N/W of timeseries.csv, whose
    values are written with repr (exact float64), at the csv's times."""
    from fps_mj.cli.main import main
    from fps_mj.core.results import read_timeseries

    rrd = tmp_path / "run.rrd"
    rc = main(["simulate", "--engine", "reference", "--record", "pulse", "--pulse-amp", "0.3",
               "--duration", "3", "--out", str(tmp_path / "out"), "--rrd", str(rrd)])
    ts = read_timeseries(tmp_path / "out" / "timeseries.csv")
    assert rrd.exists()
    data = read_rrd(rrd)
    s = Structure()
    t_ns, n_over_w = scalars(data, "/reference/plots/N_over_W")
    np.testing.assert_array_equal(t_ns, np.round(ts["t"] * 1e9).astype(np.int64))
    np.testing.assert_array_equal(n_over_w, ts["N"] / s.W)
    for e in RUN_ENTITIES:
        assert (f"/reference/{e}", False) in data
    assert rc == 0, "the reference run of a 0.3 g pulse succeeds"


def _demo_engines() -> list[str]:
    engines = ["reference"] if _has("reference_solver") else []
    if _has("fps_mj.engines.mujoco"):
        engines.append("mujoco")
    return engines


@needs_reference
@pytest.mark.parametrize("engine", _demo_engines())
def test_demos_show_what_the_readme_says(tmp_path, engine):
    """Each demo runs, and its recording shows the behaviour its explanation points at."""
    from fps_mj.cli.main import main
    from viz.demos import DEMOS

    for name, demo in DEMOS.items():
        path = tmp_path / f"{name}.rrd"
        assert main(["demo", name, "--engines", engine, "--save", str(path)]) == 0, name
        data = read_rrd(path)
        for e in RUN_ENTITIES:
            assert (f"/{engine}/{e}", False) in data, (name, e)
        assert "Demo:" in data[("/about", True)]["TextDocument:text"].flatten()[0].as_py()
        s = demo.make_structure()
        _, ph = scalars(data, f"/{engine}/plots/phase")
        _, ubx = scalars(data, f"/{engine}/plots/ub/x")
        _, ubh_y = scalars(data, f"/{engine}/plots/ub/y")
        _, n_over_w = scalars(data, f"/{engine}/plots/N_over_W")
        if name == "free":
            # Slides, then ends within mu R of the centre (docs/physics.md §7: stops once
            # |x| <= mu R).
            assert np.any(ph == Phase.SLIP)
            assert math.hypot(ubx[-1], ubh_y[-1]) <= s.mu * s.R
            if engine == "reference":
                # ... and sticks there for good. Not asserted for MuJoCo: its soft contact
                # creeps after the stop (docs/physics.md §4; about 0.3 mm/s in this demo), which
                # its phase reports as slip; the README says so.
                assert ph[-1] == Phase.STICK
        elif name == "stick-slip":
            # Sticks first, then breaks away, and sticks again at least once.
            assert ph[0] == Phase.STICK
            first_slip = np.flatnonzero(ph == Phase.SLIP)[0]
            assert np.any(ph[first_slip:] == Phase.STICK)
        elif name == "orbit":
            # Two components: the orbit is two-dimensional; 1 cm is far above round-off and
            # far below the Corralitos excursion (about 0.07-0.09 m in x and y).
            assert np.abs(ubx).max() > 0.01 and np.abs(ubh_y).max() > 0.01
        elif name == "uplift":
            assert np.any(ph == Phase.FLIGHT)
            assert (f"/{engine}/plots/events/liftoff", False) in data
            assert (f"/{engine}/plots/events/impact", False) in data
            assert n_over_w.min() == 0.0
            # "many times W" at impact, as the explanation says: at least 3 W.
            assert n_over_w.max() > 3.0


@needs_reference
@needs_mujoco
def test_view_logs_both_engines(tmp_path):
    """``fps-mj view --save``: both trees, each equal to that engine's run of the scenario (both
    engines are deterministic: the same inputs give the same arrays, bit for bit)."""
    from fps_mj import engines
    from fps_mj.cli.main import main
    from fps_mj.core.runspec import MotionSpec, RunSpec

    path = tmp_path / "view.rrd"
    argv = ["view", "--record", "pulse", "--pulse-amp", "0.3", "--duration", "2",
            "--save", str(path)]
    assert main(argv) == 0
    s = Structure()
    motion = MotionSpec(record="pulse", pulse_amp=0.3, duration=2.0)
    data = read_rrd(path)
    for engine in ("reference", "mujoco"):
        result = engines.simulate(RunSpec(structure=s, motion=motion, engine=engine))
        check_run(data, engine, result, s)


def test_save_is_atomic(tmp_path, monkeypatch):
    """A failure while logging leaves neither the target nor a temporary file behind."""
    s = Structure()
    res = synthetic_result(s, duration=0.5)

    def boom(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(recording, "log_run", boom)
    with pytest.raises(RuntimeError, match="interrupted"):
        recording.save_single(res, s, tmp_path / "a.rrd")
    assert list(tmp_path.iterdir()) == []

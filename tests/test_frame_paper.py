"""The frame's paper comparison (fps_mj/studies/frame_paper.py, the paper's Figs. 12-13).

The table's numbers are the peaks of direct simulate_frame runs (same input, same settings, a
deterministic solver: equal to rounding, rtol 1e-12), and the report has one row a record per
variant. A 5 s cut of Corralitos keeps it cheap; nothing here reads files outside the package.
"""

from __future__ import annotations

import numpy as np
import pytest

from fps_mj.core.frame import load_frame
from fps_mj.core.ground_motion import load_record
from fps_mj.studies import frame_paper as fp
from reference_solver.frame import simulate_frame

CUT = 5.0  # [s] of Corralitos: its strong motion starts at about 2.5 s


@pytest.fixture(scope="module")
def res():
    return fp.frame_comparison(["corralitos"], duration=CUT, keep_runs=["corralitos"])


@pytest.mark.parametrize("variant", fp.VARIANTS)
def test_table_equals_direct_runs(res, variant):
    motion = load_record("corralitos", components="xz", duration=CUT)
    frame = load_frame(variant)
    ex = simulate_frame(frame, motion, model="exact", output_dt=fp.OUTPUT_DT)
    ap = simulate_frame(frame, motion, model="approximate", output_dt=fp.OUTPUT_DT)
    (row,) = [r for r in res["rows"] if r["variant"] == variant]
    close = {"rtol": 1e-12, "atol": 0.0}
    np.testing.assert_allclose(row["ub_exact_m"], np.abs(ex.ub_x).max(), rtol=2e-2)
    np.testing.assert_allclose(row["ub_exact_m"], ex.result.peaks["ubx_max_m"], **close)
    np.testing.assert_allclose(row["ub_approx_m"], ap.result.peaks["ubx_max_m"], **close)
    np.testing.assert_allclose(row["V_exact_N"], ex.peaks["base_shear_max_N"], **close)
    np.testing.assert_allclose(row["V_approx_N"], ap.peaks["base_shear_max_N"], **close)
    np.testing.assert_allclose(row["N_max_over_W"],
                               [b["N_max_over_W"] for b in ex.bearings], **close)
    np.testing.assert_allclose(row["uplift_s"], [b["uplift_s"] for b in ex.bearings], **close)
    D = ex.column_dead_load
    np.testing.assert_allclose(row["Vc_exact_over_D"],
                               np.abs(ex.column_shear).max(axis=0) / D, **close)
    np.testing.assert_allclose(row["Vc_ratio"], np.abs(ex.column_shear).max(axis=0)
                               / np.abs(ap.column_shear).max(axis=0), **close)
    np.testing.assert_allclose(row["drift_exact"], np.abs(ex.column_drift).max(axis=0),
                               **close)
    np.testing.assert_allclose(row["drift_ratio"], np.abs(ex.column_drift).max(axis=0)
                               / np.abs(ap.column_drift).max(axis=0), **close)
    # The approximate model has N = W: ratios of exactly 1, no uplift.
    assert all(b["N_max_over_W"] == 1.0 and b["uplift_s"] == 0.0 for b in ap.bearings)


def test_sampled_column_shear_resolves_the_peak(res):
    # Column peaks are read from the 2 ms samples; the solver's internal-step peak of the
    # largest column shear bounds them. Over the full records of docs/frame.md the samples
    # came within 0.16 % of it; 1 % here.
    for row in res["rows"]:
        sampled = max(v * d for v, d in zip(row["Vc_exact_over_D"], row["dead_load_N"]))
        assert sampled <= row["column_shear_solver_max_N"] * (1 + 1e-12)
        assert sampled >= 0.99 * row["column_shear_solver_max_N"]


def test_markdown_has_a_row_per_record_and_variant(res):
    text = fp.format_markdown(res)
    for v in fp.VARIANTS:
        assert f"## {v}:" in text
    rows = [ln for ln in text.splitlines() if ln.startswith("| corralitos |")]
    # two rows a variant (its two tables), one in the records table, one in the drift table
    assert len(rows) == 2 * len(fp.VARIANTS) + 2
    for head, _ in fp.TABLE_HEADS.values():
        assert text.count(head) == len(fp.VARIANTS)
        assert sum(ln.count("|") == head.count("|") for ln in rows) >= len(fp.VARIANTS)
    assert "## Column drift: frame4-nofb over frame4-fb" in text


def test_no_sliding_gives_no_deformation_difference():
    # At rest (the 'free' motion) the approximate model does not slide: the difference is
    # not a number and the report prints a dash, not a division by ~0.
    res = fp.frame_comparison([{"spec": "free", "label": "at rest"}], ["frame4-nofb"],
                              duration=1.0)
    (row,) = res["rows"]
    assert row["ub_approx_m"] < fp.UB_MIN and np.isnan(row["ub_diff"])
    lines = [ln for ln in fp.format_markdown(res).splitlines() if ln.startswith("| at rest |")]
    assert len(lines) == 3  # the two tables and the records table
    assert "| — |" in lines[0] and not any("nan" in ln for ln in lines)


def test_write_report(tmp_path):
    path = fp.write_report(tmp_path, records=["corralitos"], variants=["frame4-fb"],
                           duration=CUT)
    assert path.name == "frame.md" and "| corralitos |" in path.read_text()
    pngs = sorted(p.name for p in (tmp_path / "frame").glob("*.png"))
    assert pngs == ["frame4-fb_corralitos_forces.png", "frame4-fb_corralitos_global.png"]


def test_cli_paper_frame_branch(tmp_path, monkeypatch, capsys):
    from fps_mj.cli import main
    from fps_mj.studies import paper

    calls = {}

    def fake(name):
        def write_report(out, **kw):
            calls[name] = (out, kw)
            return tmp_path / f"{name}.md"
        return write_report

    monkeypatch.setattr(fp, "write_report", fake("frame"))
    monkeypatch.setattr(paper, "write_report", fake("paper"))
    assert main(["paper", "--frame", "--out", str(tmp_path)]) == 0
    assert calls["frame"] == (str(tmp_path), {"records": fp.RECORDS,
                                              "progress": calls["frame"][1]["progress"]})
    assert main(["paper", "--frame", "--records", "corralitos,some/folder"]) == 0
    assert calls["frame"][0] == "docs"
    assert calls["frame"][1]["records"] == ["corralitos", "some/folder"]
    # without --frame the single-storey study keeps its default records
    assert main(["paper", "--out", str(tmp_path)]) == 0
    assert calls["paper"][1]["records"] == list(paper.RECORDS)

"""`fps-mj compare` and `fps-mj validate` on small, fast cases."""

import dataclasses
import json

import numpy as np
import pytest

from fps_mj.cli.main import main
from fps_mj.core.structure import Structure
from fps_mj.studies import compare, validate

pytest.importorskip("mujoco")


def _short_pulse_args(out):
    return ["compare", "--record", "pulse", "--pulse-amp", "0.4", "--pulse-period", "0.6",
            "--duration", "2.0", "--out", str(out)]


def test_compare_writes_json_report_and_both_runs(tmp_path):
    out = tmp_path / "cmp"
    assert main(_short_pulse_args(out)) == 0
    metrics = json.loads((out / "compare.json").read_text())
    assert set(metrics["quantities"]) == set(compare.QUANTITIES)
    for q in metrics["quantities"].values():
        assert {"mujoco_peak", "reference_peak", "peak_error", "nrmse"} <= set(q)
    # peak_error follows docs/interface.md's definition from the two summaries' peaks
    mj = json.loads((out / "mujoco" / "summary.json").read_text())
    ref = json.loads((out / "reference" / "summary.json").read_text())
    W = ref["params"]["W"]
    qn = metrics["quantities"]["N"]
    assert qn["mujoco_peak"] == pytest.approx(mj["peaks"]["N_max_over_W"] * W, rel=1e-12)
    assert qn["reference_peak"] == pytest.approx(ref["peaks"]["N_max_over_W"] * W, rel=1e-12)
    assert qn["peak_error"] == pytest.approx(
        (qn["mujoco_peak"] - qn["reference_peak"]) / qn["reference_peak"], rel=1e-12)
    report = (out / "report.md").read_text()
    for png in ("time_histories.png", "friction_interaction.png", "force_deformation.png",
                "orbit.png"):
        assert (out / png).stat().st_size > 10_000  # a drawn figure, not an empty canvas
        assert f"({png})" in report


def test_compare_metrics_of_identical_and_scaled_runs():
    import reference_solver as rs
    from fps_mj.core import ground_motion as gm

    s = Structure()
    r = rs.simulate(s, gm.pulse("x", 0.4, 0.6, duration=2.0), case="IV")
    same = compare.compare_results(r, r, s)
    for q in same["quantities"].values():
        assert q["peak_error"] == 0.0 and q["nrmse"] == 0.0
    # a run whose displacement is 10 % larger everywhere: peak error 10 %, and NRMSE of
    # 0.1 * RMS(ub) / peak(ub) exactly
    scaled = dataclasses.replace(r, ub=1.1 * r.ub,
                                 peaks={**r.peaks, "ubx_max_m": 1.1 * r.peaks["ubx_max_m"]})
    m = compare.compare_results(scaled, r, s)["quantities"]["ub_x"]
    assert m["peak_error"] == pytest.approx(0.1, rel=1e-12)
    rms = np.sqrt(np.mean(r.ub[:, 0] ** 2))
    assert m["nrmse"] == pytest.approx(0.1 * rms / r.peaks["ubx_max_m"], rel=1e-12)


TINY = (validate.scenario("tiny impulse", Structure(T0=0.0), "IV", record="pulse",
                          duration=1.5, pulse_axis="x", pulse_amp=0.3, pulse_period=0.5),)


def test_validate_prints_table_and_exit_code_follows_checks(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(validate, "SCENARIOS", TINY)
    # an impossible tolerance must fail, and the exit code must say so
    monkeypatch.setattr(validate, "CHECKS", (validate.Check("tiny impulse", "ub_peak", 0.0),))
    assert main(["validate", "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "tiny impulse" in out and "0 passed, 1 failed" in out
    rows = json.loads((tmp_path / "validation.json").read_text())["checks"]
    assert rows[0]["passed"] is False and rows[0]["error"] != 0.0
    # the issue's own tolerance for peak |ub| (2 %) on this gentle impulse passes
    monkeypatch.setattr(validate, "CHECKS", (validate.Check("tiny impulse", "ub_peak", 0.02),))
    assert main(["validate"]) == 0
    assert "1 passed, 0 failed" in capsys.readouterr().out


def test_fixed_suite_has_the_issue_tolerances():
    by_kind = {}
    for c in validate.CHECKS:
        kind = next(s.against for s in validate.SCENARIOS if s.name == c.scenario)
        by_kind.setdefault(kind, {})[c.quantity] = c.tolerance
    # issue 4, point 3, and issue 10 for the frame: never widened
    assert by_kind == {
        "IV": {"ub_peak": 0.02, "V_peak": 0.03, "N_max": 0.03, "ub_nrmse": 0.05},
        "physical": {"uplift_time": 0.10, "impact_N": 0.15},
        "frame": {"ub_peak": 0.02, "V_peak": 0.03, "N_max": 0.05},
        "frame uplift": {"uplift_time": 0.10, "impact_N": 0.15},
    }


def test_paper_case_errors_table():
    import reference_solver as rs
    from fps_mj.core import ground_motion as gm
    from fps_mj.studies import paper

    res = paper.case_errors(["corralitos"], (0.5,))
    # the error is (peak_case - peak_IV) / peak_IV, recomputed here from direct runs
    m = gm.load_record("corralitos")
    s = Structure(T0=0.5)
    r4 = rs.simulate(s, m, case="IV")
    r1 = rs.simulate(s, m, case="I")
    e = (r1.peaks["ub_max_m"] - r4.peaks["ub_max_m"]) / r4.peaks["ub_max_m"]
    assert res["errors"]["I"]["deformation"][0, 0] == pytest.approx(e, rel=1e-12)
    text = paper.format_markdown(res)
    assert "| I | deformation | all T0 |" in text and "Fig. 8" in text


def test_paper_report_header_prints_the_values_used():
    from fps_mj.studies import paper

    s = Structure(beta=5.0, alpha=0.3, mu=0.05, R=2.0)
    res = paper.case_errors(["pulse"], (0.5,), structure=s, components="x")
    text = paper.format_markdown(res, components="x")
    header = text.split("\n")[2]
    for part in ("β = 5", "α = 0.3", "μ = 0.05", "R = 2 m", "ξ = 0.05"):
        assert part in header, header
    assert "β = 7" not in header

"""Behaviour pinned across refactors: both engines, through ``fps-mj simulate``, on three
scenarios must reproduce the stored outputs (``tests/golden/``, made by
``tests/golden/regenerate.py``).

Both engines are deterministic on one machine and one library version, so the tolerance is
1e-9 relative (the issue that introduced this test): peaks and energy terms relative to their
own size, time histories relative to the largest magnitude of each column.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).parent / "golden"
_spec = importlib.util.spec_from_file_location("golden_regenerate", GOLDEN / "regenerate.py")
regen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(regen)

RTOL = 1e-9


def _close(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return abs(a - b) <= RTOL * max(abs(a), abs(b), 1e-300) or a == b


@pytest.mark.parametrize("engine", regen.ENGINES)
@pytest.mark.parametrize("scenario", list(regen.SCENARIOS))
def test_golden_outputs(engine, scenario, tmp_path):
    stored = json.loads((GOLDEN / "summaries.json").read_text())[f"{engine}-{scenario}"]
    summary, ts = regen.run(engine, scenario, tmp_path)
    bad = {k: (summary["peaks"][k], v) for k, v in stored["peaks"].items()
           if not _close(summary["peaks"][k], v)}
    assert not bad, f"peaks changed (now, golden): {bad}"
    energy = summary["energy"]
    scale = max(abs(v) for v in stored["energy"].values() if v is not None)
    bad = {k: (energy[k], v) for k, v in stored["energy"].items()
           if k != "relative_residual" and abs(energy[k] - v) > RTOL * scale}
    assert not bad, f"energy terms changed (now, golden): {bad}"
    assert summary["n_events"] == stored["n_events"]
    with np.load(GOLDEN / f"{engine}-{scenario}.npz") as gold:
        assert sorted(gold.files) == sorted(ts), "timeseries.csv columns changed"
        for name in gold.files:
            g, now = gold[name], ts[name]
            assert g.shape == now.shape, f"{name}: {now.shape} samples, golden {g.shape}"
            if name == "phase":
                assert (g == now).all(), f"phase labels changed at {np.flatnonzero(g != now)[:5]}"
                continue
            tol = RTOL * max(float(np.abs(g).max()), 1e-300)
            err = float(np.abs(now - g).max())
            assert err <= tol, f"{name}: max deviation {err:.3g} > {tol:.3g}"

"""Runs stepped together in one MuJoCo model (fps_mj.engines.mujoco.batch) give each run's own
results: the same arithmetic as the run alone, so the comparison is exact (no tolerance) for
the states, outputs, peaks and events; the energy terms, summed in another order at the end
of a run, to 1e-12 relative."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fps_mj import engines
from fps_mj.core import ground_motion
from fps_mj.core.runspec import RunSpec
from fps_mj.core.structure import Structure
from fps_mj.engines.mujoco import MujocoSettings
from fps_mj.engines.mujoco.batch import MAX_BATCH, batchable, simulate_many
from fps_mj.engines.mujoco.run import simulate


@pytest.fixture(scope="module")
def motion():
    return ground_motion.load_record("corralitos", components="xyz", duration=12.0)


def assert_same(batched, alone):
    assert batched.status == alone.status and batched.message == alone.message
    assert batched.peaks == alone.peaks
    assert batched.events == alone.events
    for name in ("t", "ub", "vb", "u", "N", "f", "f_mu", "f_pend", "V", "phase"):
        np.testing.assert_array_equal(getattr(batched, name), getattr(alone, name), name)
    for k, v in alone.energy.items():
        w = batched.energy[k]
        assert (math.isnan(v) and math.isnan(w)) or w == pytest.approx(v, rel=1e-12), k


def test_runs_stepped_together_equal_runs_alone(motion):
    structures = [Structure(T0=0.3), Structure(T0=0.7, mu=0.05), Structure(T0=1.5, beta=10),
                  Structure(T0=0.5, alpha=0.5, R=1.5), Structure(T0=2.0)]
    assert all(batchable(s, MujocoSettings()) for s in structures)
    together = simulate_many(structures, motion)
    # MAX_BATCH at a time; a last one alone runs alone
    sizes = [min(MAX_BATCH, len(structures) - i) for i in range(0, len(structures), MAX_BATCH)]
    expect = [n if n > 1 else None for n in sizes for _ in range(n)]
    assert [r.params.get("mujoco_batch") for r in together] == expect
    for s, r in zip(structures, together):
        assert_same(r, simulate(s, motion))


def test_capacity_failure_inside_a_batch_is_that_run_only(motion):
    structures = [Structure(T0=0.5, capacity=0.05, rim="fail"), Structure(T0=0.3)]
    first, second = simulate_many(structures, motion)
    assert first.params["mujoco_batch"] == 2
    assert first.status.value == "failed" and "capacity" in first.message
    assert second.success
    assert_same(first, simulate(structures[0], motion))
    assert_same(second, simulate(structures[1], motion))


def test_runs_the_shared_loop_does_not_cover_run_alone(motion):
    # rigid and undamped: MuJoCo's Euler step treats damping of every dof implicitly once one
    # is damped (batch.batchable); the velocity law writes its own pair's friction
    others = [Structure(T0=0.0), Structure(T0=0.5, xi=0.0),
              Structure(T0=0.5, friction="velocity")]
    assert not any(batchable(s, MujocoSettings()) for s in others)
    results = simulate_many([Structure(T0=0.4), *others], motion)
    assert all("mujoco_batch" not in r.params for r in results)
    for s, r in zip([Structure(T0=0.4), *others], results):
        assert_same(r, simulate(s, motion))


def test_registry_runs_many_as_one_by_one(motion):
    runs = [RunSpec(structure=Structure(T0=t), engine=e) for t in (0.4, 0.8) for e in
            ("mujoco", "reference")]
    many = engines.simulate_many(runs, motion)
    for run, r in zip(runs, many):
        alone = engines.simulate(run, motion)
        assert r.peaks == alone.peaks and r.engine == alone.engine


def test_a_diverging_batch_reruns_its_runs_alone(motion):
    # at a 5 ms step both runs diverge (measured: MuJoCo's bad-qpos warnings within 1.5 s);
    # each failure is then the run's own, with its own message (batch docstring)
    settings = MujocoSettings(timestep=5e-3)
    structures = [Structure(T0=0.3), Structure(T0=1.0)]
    for s, r in zip(structures, simulate_many(structures, motion, settings=settings)):
        alone = simulate(s, motion, settings=settings)
        assert r.status.value == "failed" and "diverged" in r.message
        assert "mujoco_batch" not in r.params
        assert r.message == alone.message and r.peaks.keys() == alone.peaks.keys()

"""A batched engine (MJX, Warp) runs one model for all the worlds of a batch: sim.engine.batch_key
must put two runs in one batch only where their compiled models are the same now, not where they
were once (a copy changed in memory after its hash was first read)."""

from __future__ import annotations

import copy
import dataclasses

from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engine


def _prepared():
    return runner.prepare("ev", scenarios.make("road_step", duration=0.01))


def _groups(runs) -> list[int]:
    """The batch sizes run_grouped hands a batched engine."""
    sizes = []

    def run_group(group):
        sizes.append(len(group))
        return [None] * len(group)

    engine.run_grouped(engine.prepare_all(runs), run_group)
    return sorted(sizes)


def test_copies_changed_in_memory_after_hashing_go_in_separate_batches():
    run = _prepared()
    a, b = (dataclasses.replace(run.built, model=copy.copy(run.built.model)) for _ in range(2))
    assert a.model_hash == b.model_hash  # read first, as the run cache's key and provenance do
    b.model.body_mass[b.model.body("body").id] *= 1.5  # then one copy is changed in memory
    runs = [engine.EngineRun(a, run.inputs), engine.EngineRun(b, run.inputs)]
    assert _groups(runs) == [1, 1]
    assert a.model_hash != b.model_hash  # the provenance names the model simulated


def test_identical_models_built_apart_still_share_one_batch():
    one, two = _prepared(), _prepared()
    assert one.built.model is not two.built.model
    assert _groups([one, two, one]) == [3]

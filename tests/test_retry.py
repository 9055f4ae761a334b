"""A run that diverges in a batch fails alone: validate's runs and a sweep's chunk isolate
it the same way (engine.run_isolated), and the runs beside it keep their results."""

import numpy as np
import pytest

from qc_mujoco.sim import engine
from qc_mujoco.pipeline import runner
from qc_mujoco.errors import DivergenceError
from qc_mujoco.analyses.sweep import driver, points, settings
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.validation.config import RunLog, run_batch

# The kinematic road step by Euler: at 1 ms it runs, at 50 ms MuJoCo diverges (the step
# test_engine.py checks raises DivergenceError), and the stiffness check lets both through.
SPEC = parse_spec('scenario = "road_step"\n[grid]\ntimestep = [0.001, 0.05, 0.002]\n'
                  '[fixed]\nintegrator = "Euler"\nduration = 1.0\n')
CONFIGS = points.expand(SPEC)
DIVERGES = [False, True, False]  # by CONFIGS' order


def _prepared(config):
    params, scenario = points.resolve(config)
    return scenario, settings.prepare(config.vehicle, scenario, params, config.engine)


@pytest.fixture(scope="module")
def prepared():
    return [_prepared(c) for c in CONFIGS]


def _alone(run):
    return engine.run_batch([run], nthread=1)[0]


def test_the_diverging_run_fails_alone_and_the_others_are_as_if_run_alone(prepared):
    runs = [p for _, p in prepared]
    with pytest.raises(DivergenceError):
        engine.run_batch(runs)  # the batch as a whole fails ...
    out = engine.run_isolated(runs)  # ... each run apart does not
    assert [isinstance(r, DivergenceError) for r in out] == DIVERGES
    for run, res, bad in zip(runs, out, DIVERGES):
        if not bad:
            for name, values in _alone(run).channels.items():
                np.testing.assert_array_equal(res.channels[name], values)  # deterministic: bit for bit


def test_validate_and_a_sweep_isolate_the_same_run_the_same_way(prepared):
    log = RunLog()
    labels = [c.run_id for c in CONFIGS]
    validated = run_batch([p for _, p in prepared], labels, log)
    records = driver.run_chunk(CONFIGS)  # what a sweep's worker does with one task
    assert [r is None for r in validated] == DIVERGES == [r.status == "failed" for r in records]
    assert log.count == 3 and set(log.warned) == {labels[1]} and log.warned[labels[1]]["diverged"] == 1
    assert records[1].error.startswith("DivergenceError: MuJoCo diverged")
    for (scenario, run), eng, record, config in zip(prepared, validated, records, CONFIGS):
        if eng is not None:
            # The run validate kept, graded, is the sweep's row for it.
            graded = runner.run_prepared(config.vehicle, scenario, run, eng=eng)
            assert record.verdict == graded.verdict
            assert record.metrics["body_disp_nrmse"] == graded.comparison.channels["body_disp"].nrmse


def test_validate_raises_an_error_that_is_not_a_divergence(prepared):
    # Anything but a divergence is a bug: validate raises it (a sweep records it as the run's
    # error, as it does any error of a run).
    with pytest.raises(TypeError, match=r"runs\[0\] must be an EngineRun"):
        run_batch(["not a run", prepared[0][1]], ["a", "b"], RunLog())

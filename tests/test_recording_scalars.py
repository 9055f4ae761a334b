"""The time series of a recording in Rerun's own convention (issue 15, section 5): each
channel's entity holds Rerun's ``Scalars`` archetype in float64, its series named by a
static ``SeriesLines``, so that Rerun's default views, ``rerun rrd`` and the dataframe API
see time series without the shipped blueprint. Read back with rerun.chunk.RrdReader (an
independent reader) and compared with the RunResult's own arrays."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from qc_mujoco import recording
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.grading.compare import CHANNEL_UNITS


@pytest.fixture(scope="module")
def run():
    return runner.run("ev", scenarios.make("pothole", duration=1.0))  # 1 s: the wheel drops into the pothole


@pytest.fixture(scope="module")
def chunks(run, tmp_path_factory):
    path = recording.save(run, tmp_path_factory.mktemp("scalars") / "run.rrd")
    return {(c.entity_path, c.is_static): c.to_record_batch() for c in RrdReader(path).stream().to_chunks()}


def _read(chunks, entity) -> dict[str, np.ndarray]:
    """{series name: (N,) values} of ``entity``: names from its static SeriesLines, values
    from its Scalars column (one value of each series a row)."""
    (names,) = chunks[(f"/{entity}", True)].column("SeriesLines:names").to_pylist()
    rb = chunks[(f"/{entity}", False)]
    column = rb.column("Scalars:scalars")
    assert column.type == pa.list_(pa.float64()), column.type  # float64 as the run computed it, not float32
    assert np.all(np.diff(column.offsets.to_numpy()) == len(names))
    values = column.flatten().to_numpy().reshape(-1, len(names))
    return {name: values[:, k] for k, name in enumerate(names)}


@pytest.mark.parametrize("channel", list(CHANNEL_UNITS))
def test_each_channel_is_scalars_with_engine_reference_error(run, chunks, channel):
    entity = f"plots/{channel}"
    rb = chunks[(f"/{entity}", False)]
    # Rerun's own archetype and component (what its views and tools look for), and nothing else.
    data = [f for f in rb.schema if f.metadata.get(b"rerun:kind") == b"data"]
    assert [(f.name, f.metadata.get(b"rerun:archetype"), f.metadata.get(b"rerun:component_type")) for f in data] == [
        ("Scalars:scalars", b"rerun.archetypes.Scalars", b"rerun.components.Scalar")]
    got = _read(chunks, entity)
    assert sorted(got) == ["engine", "error", "reference"]
    # Bit for bit: the file holds float64, the run's arrays are float64.
    engine, reference = run.engine.channels[channel], run.reference[channel]
    np.testing.assert_array_equal(got["engine"], engine)
    np.testing.assert_array_equal(got["reference"], reference)
    np.testing.assert_array_equal(got["error"], engine - reference)
    assert rb.num_rows == run.t.size  # every sample


def test_road_input_and_tyre_load_are_scalars(run, chunks):
    road = _read(chunks, "plots/road_input")
    np.testing.assert_array_equal(road["road"], run.road)
    np.testing.assert_array_equal(road["tread"], run.engine.tread_disp)
    load = _read(chunks, "plots/tyre_load")
    np.testing.assert_array_equal(load["engine"], run.engine.contact_force)
    np.testing.assert_array_equal(load["reference"], run.params.static_tyre_load + run.reference["tyre_force"])


def test_series_carry_their_names_colours_and_widths(chunks):
    # Without the blueprint (Rerun's default views), the lines are still named and drawn as
    # the shipped layout draws them: the reference wide underneath, the engine over it.
    static = chunks[("/plots/body_disp", True)]
    assert static.column("SeriesLines:names").to_pylist() == [["reference", "engine", "error"]]
    assert static.column("SeriesLines:widths").to_pylist() == [[recording.entities.REFERENCE_WIDTH,
                                                                recording.entities.ENGINE_WIDTH,
                                                                recording.entities.ENGINE_WIDTH]]
    rgba = [recording.entities.REFERENCE_COLOR, recording.entities.ENGINE_COLOR, recording.entities.ERROR_COLOR]
    packed = [int.from_bytes(bytes(c), "big") for c in rgba]  # Rerun's Color: 0xRRGGBBAA
    assert static.column("SeriesLines:colors").to_pylist() == [packed]

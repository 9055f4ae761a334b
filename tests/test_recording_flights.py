"""The exact contact reference's own flights, drawn beside the engine's where the run has
them (``result.reference.flights``): the ``plots/airborne`` steps, their plot, the label."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from rerun.chunk import RrdReader

import qc_mujoco.recording.stream as recording_stream
from qc_mujoco.recording import entities, series
from linear_ref.contact import ContactResponse, Flight
from qc_mujoco import recording
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios

LIFT_OFF = dict(speed=2.0, duration=1.0)  # the tyre leaves the road at the pothole's edges


@pytest.fixture(scope="module")
def run():
    result = runner.run("ev", scenarios.make("pothole", **LIFT_OFF))
    assert result.comparison.contact.lift_off, "the scenario must lift off for these tests to mean anything"
    return result


def _with_flights(result, flights):
    """``result`` with a reference that carries ``flights`` (as the contact reference will)."""
    ref = result.reference
    contact = ContactResponse(t=ref.t, states=ref.states, outputs=ref.outputs, inputs=ref.inputs,
                              in_contact=np.ones(ref.t.size, dtype=bool), flights=tuple(flights))
    return dataclasses.replace(result, reference=contact)


def _chunk(path, entity, *, static=False):
    (chunk,) = [c for c in RrdReader(path).stream().to_chunks()
                if c.entity_path == f"/{entity}" and c.is_static == static]
    return chunk.to_record_batch()


def test_without_flights_nothing_is_added(run):
    # A kinematic run's reference gives no flights; a terrain run where neither tyre leaves
    # the road (the default slow pothole) has nothing to draw either.
    for quiet in (runner.run("ev", scenarios.make("road_step", duration=0.5)),
                  runner.run("ev", scenarios.make("pothole", speed=0.5, duration=1.0))):
        assert series.airborne_steps(quiet) is None
        assert entities.plot_path(entities.AIRBORNE_PLOT) not in series.series_columns(quiet)
    # The lift-off run has the exact reference's own flights, and draws them.
    assert run.reference.flights and series.airborne_steps(run) is not None


def test_reference_flights_drawn_beside_the_engine(run, tmp_path):
    # Two flights at times that fall between samples (3.5 ms and 10.25 ms past a sample),
    # the second still airborne at the end.
    t = run.t
    flights = (Flight(lift_off_s=float(t[200]) + 3.5e-3, landing_s=float(t[300]) + 10.25e-3, max_gap_m=0.01),
               Flight(lift_off_s=float(t[800]) + 1e-4, landing_s=None, max_gap_m=0.02))
    result = _with_flights(run, flights)
    path = recording.save(result, tmp_path / "flights.rrd")

    rb = _chunk(path, entities.plot_path(entities.AIRBORNE_PLOT))
    times = rb.column(entities.TIME).cast("int64").to_numpy() * 1e-9
    # Rerun's Scalars, one value of each series a row, in the order the entity names them.
    (names,) = _chunk(path, entities.plot_path(entities.AIRBORNE_PLOT), static=True).column(
        "SeriesLines:names").to_pylist()
    assert names == ["reference", "engine"]
    values = rb.column(entities.SCALARS).flatten().to_numpy().reshape(-1, len(names))
    ref, eng = values[:, 0], values[:, 1]
    # Rows where either side changes, holding until the next (the plot draws steps): the
    # reference is 1 exactly from each lift-off to its landing, compared with the flights.
    assert np.all(np.diff(times) > 0)
    inside = np.array([any(f.lift_off_s <= x < (f.landing_s or np.inf) for f in flights) for x in times])
    np.testing.assert_array_equal(ref, inside.astype(np.float64))
    for f in flights:  # every lift-off and landing is a row (recorded to whole ns)
        for edge in (f.lift_off_s, f.landing_s):
            assert edge is None or np.isclose(times, edge, rtol=0, atol=1e-9).sum() == 1
    assert ref[-1] == 1.0 and times[-1] == pytest.approx(t[-1])  # still airborne at the end
    # The engine's steps are its graded contact state at each of those instants: its
    # massless-tyre equivalent on the road (RunResult.gap == 0).
    touching = run.gap <= 0.0
    k = np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, t.size - 1)
    np.testing.assert_array_equal(eng, (~touching[k]).astype(np.float64))
    changes = t[np.flatnonzero(touching[1:] != touching[:-1]) + 1]
    assert all(np.isclose(times, c, rtol=0, atol=1e-9).any() for c in changes)

    # The plot is in the blueprint, and the 3D label is shown during the reference's flights.
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    names = [n for c in reader.stream(store=store).to_chunks() for rb in [c.to_record_batch()]
             if "ViewBlueprint:display_name" in rb.schema.names for row in rb.column("ViewBlueprint:display_name").to_pylist()
             for n in row]
    assert names.count(recording_stream.AIRBORNE_TITLE) == 1
    label = _chunk(path, entities.REFERENCE_AIRBORNE)
    shown = [len(v) > 0 for v in label.column("Points3D:labels").to_pylist()]
    label_t = label.column(entities.TIME).cast("int64").to_numpy() * 1e-9
    inside = [any(f.lift_off_s <= x < (f.landing_s or np.inf) for f in flights) for x in label_t]
    assert shown == inside and shown.count(True) == 2

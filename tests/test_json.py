"""The one serialiser (qc_mujoco.fileio.jsonable): a nested typed result against JSON written out by
hand, field metadata and rename tables, and what has no JSON form."""

import dataclasses
import json
import types

import numpy as np
import pytest

from qc_mujoco.fileio.jsonable import fields_json, json_field, to_json


@dataclasses.dataclass(frozen=True)
class Flight:
    lift_off_s: float
    landing_s: float | None


@dataclasses.dataclass(frozen=True)
class Run:
    name: str
    timesteps: np.ndarray
    order: np.float64
    runs: np.int64
    passed: np.bool_
    flights: tuple
    by_vehicle: dict
    internal: str = json_field(omit=True, default="not published")
    nrmse: float = json_field(key="max_nrmse", default=float("nan"))
    worst: Flight = json_field(view=lambda f: f.lift_off_s, default=None)
    JSON_EXTRA = ("steps",)

    @property
    def steps(self) -> int:
        return len(self.timesteps)


RUN = Run(name="pothole", timesteps=np.array([1e-3, 5e-4]), order=np.float64(1.5), runs=np.int64(3),
          passed=np.bool_(True), flights=(Flight(0.25, None), Flight(np.float32(0.5), np.inf)),
          by_vehicle={"ice": np.array([[1, 2], [3, 4]]), 7: (np.nan, -np.inf)}, nrmse=0.125, worst=Flight(0.75, 1.0))

# Written by hand from RUN: fields in order, numpy to numbers and lists, nan and inf to null,
# tuples to lists, keys to strings, the omitted field absent, the renamed and viewed fields
# under their keys, JSON_EXTRA last.
EXPECTED = ('{"name": "pothole", "timesteps": [0.001, 0.0005], "order": 1.5, "runs": 3, "passed": true, '
            '"flights": [{"lift_off_s": 0.25, "landing_s": null}, {"lift_off_s": 0.5, "landing_s": null}], '
            '"by_vehicle": {"ice": [[1, 2], [3, 4]], "7": [null, null]}, "max_nrmse": 0.125, "worst": 0.75, '
            '"steps": 2}')


def test_a_nested_result_serialises_to_the_json_written_by_hand():
    assert json.dumps(to_json(RUN), allow_nan=False) == EXPECTED


def test_the_numbers_keep_their_json_types():
    out = to_json(RUN)
    assert type(out["order"]) is float and type(out["runs"]) is int and out["passed"] is True
    assert type(out["timesteps"][0]) is float and type(out["by_vehicle"]["ice"][0][0]) is int


def test_a_rename_table_publishes_fields_under_other_keys_or_not_at_all():
    got = fields_json(Flight(0.25, None), {"lift_off_s": "lift_off", "landing_s": None})
    assert got == {"lift_off": 0.25}
    # The table applies to that one object; nested ones keep their own names.
    assert fields_json(RUN, {"name": None, "flights": "all_flights"})["all_flights"][0] == {"lift_off_s": 0.25,
                                                                                         "landing_s": None}


def test_any_mapping_and_plain_values_pass_through():
    assert to_json(types.MappingProxyType({1.5: np.float64(2.0)})) == {"1.5": 2.0}
    assert to_json([None, "a", True, 3, np.str_("b")]) == [None, "a", True, 3, "b"]
    assert to_json(Flight) is Flight  # a class is not an instance: left as it is


def test_complex_arrays_have_no_json_form():
    with pytest.raises(TypeError, match="complex arrays have no JSON form"):
        to_json({"h": np.ones(2, dtype=complex)})

"""Every JSON output through the one serialiser: a report's data.json takes typed results
as paper's data.json does, and ``validate --json`` and paper's data.json keep the keys, their
order and the value types they had before the serialisers were merged (a golden skeleton,
tests/json_outputs_skeleton.txt, written by the code before; rewrite it with
``python tests/test_json_outputs.py`` only when a change of those keys is meant and documented)."""

import dataclasses
import difflib
import json
import math
from pathlib import Path

import numpy as np

from qc_mujoco.analyses import paper, validation
from qc_mujoco.analyses.paper.sections import report_data
from qc_mujoco.fileio.jsonable import to_json
from qc_mujoco.fileio.report import Report

GOLDEN = Path(__file__).with_name("json_outputs_skeleton.txt")
JSON_TYPES = {type(None): "null", bool: "bool", int: "int", float: "float", str: "str"}
from tiny_matrix import TINY  # noqa: E402 (tests/tiny_matrix.py)


@dataclasses.dataclass(frozen=True)
class Curve:
    freqs_hz: np.ndarray
    peak_db: float


def test_a_report_writes_typed_results_into_data_json_as_paper_does(tmp_path):
    curve = Curve(np.array([1.0, 2.0]), math.nan)
    with Report(tmp_path / "r", "t") as rep:
        rep.data("curve", curve)
    written = (tmp_path / "r" / "data.json").read_text()
    assert json.loads(written) == {"curve": {"freqs_hz": [1.0, 2.0], "peak_db": None}} == {"curve": to_json(curve)}


def skeleton(value, path: str) -> list[str]:
    """The shape of a JSON value as lines "path type", one per leaf in order, repeats left
    out: objects add ".key" to the path, arrays "[]" (their items share it)."""
    if isinstance(value, dict):
        lines = [line for k, v in value.items() for line in skeleton(v, f"{path}.{k}")] or [f"{path} {{}}"]
    elif isinstance(value, list):
        lines = [line for item in value for line in skeleton(item, path + "[]")] or [f"{path}[] empty"]
    else:
        lines = [f"{path} {JSON_TYPES[type(value)]}"]
    return list(dict.fromkeys(lines))


def outputs() -> list[str]:
    """The skeletons of ``validate --json`` on TINY and of paper's data.json (quick), each
    as the command line writes it (json.dumps with allow_nan=False) and read back."""
    def as_written(data):
        return json.loads(json.dumps(data, allow_nan=False))

    return (skeleton(as_written(validation.to_dict(validation.run_matrix(TINY))), "validate")
            + skeleton(as_written(report_data(paper.analyse(paper.QUICK))), "paper"))


def test_validate_json_and_paper_data_json_keep_their_keys_and_types():
    want = GOLDEN.read_text().splitlines()
    got = outputs()
    changed = list(difflib.unified_diff(want, got, "before", "now", lineterm="", n=1))
    assert got == want, "the keys or value types of the JSON changed:\n" + "\n".join(changed[:40])


if __name__ == "__main__":  # rewrite the golden skeleton from the code as it is
    GOLDEN.write_text("\n".join(outputs()) + "\n")

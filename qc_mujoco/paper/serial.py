"""The paper's results to data.json: the one serialiser, qc_mujoco.jsonable, under the names
the paper's modules import (json_field for their fields, to_json)."""

from qc_mujoco.jsonable import json_field, to_json

__all__ = ["json_field", "to_json"]

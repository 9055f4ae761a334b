"""qc_mujoco.fileio.formatting, the one formatter of report text: what it prints, and that the
reports print numbers only through it."""

import ast
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from qc_mujoco.fileio.formatting import MISSING, fmt, milliseconds, percent, quantity

PACKAGE = Path(__file__).resolve().parents[1] / "qc_mujoco"
# The report writers that the issue found formatting their own numbers (issue 16, item 3),
# and the paper's terminal text, claims and report sections.
REPORTS = ["grading/findings.py", "fileio/summary.py", "recording/stream.py", "analyses/studies/settings_study.py",
           "analyses/validation/grading.py", "analyses/validation/text.py", "analyses/paper/text.py",
           "analyses/paper/claims.py", "analyses/paper/sections.py"]


@pytest.mark.parametrize("args, text", [
    ((0.0727654, "mm", ".2f"), "72.77 mm"),  # metres shown in millimetres
    ((2.5e-5, "um", ".1f"), "25.0 um"),
    ((0.0005, "ms", "g"), "0.5 ms"),  # seconds shown in milliseconds
    ((0.03, "cm", "g"), "3 cm"),
    ((0.02, "%", "g"), "2%"),  # a fraction as a percentage, no space
    ((-8903.2, "N", ".0f"), "-8903 N"),  # a unit not in SCALES is printed as given
    ((4.5, "s", "g"), "4.5 s"),
    ((4.0123, "", ".2f"), "4.01"),
    ((12, "", "d"), "12"),
])
def test_quantity_prints_a_value_kept_in_si_units_in_the_unit_asked_for(args, text):
    assert quantity(*args) == text


@pytest.mark.parametrize("missing", [None, math.nan, math.inf, -math.inf, np.float64("nan")])
def test_every_shape_prints_a_missing_number_as_missing(missing):
    assert fmt(missing) == quantity(missing, "mm") == percent(missing) == milliseconds(missing) == MISSING


def test_percent_and_milliseconds_are_quantities():
    assert percent(0.001234, "+.3g") == "+0.123%" == f"{100 * 0.001234:+.3g}%"
    assert milliseconds(-2e-5, "+.2f") == "-0.02 ms"
    assert percent(0.02) == "2%" and milliseconds(0.0005) == "0.50 ms"  # the defaults


def _own_formats(path: Path) -> list[str]:
    """The f-string fields of ``path`` that format a number themselves ("{x:.3f}", "{x:g}"):
    a format spec with a precision or a numeric presentation type."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FormattedValue) and node.format_spec is not None:
            spec = "".join(v.value for v in node.format_spec.values if isinstance(v, ast.Constant))
            if "." in spec or spec[-1:] in tuple("bcdeEfFgGnoxX%"):
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}: {{{ast.unparse(node.value)}:{spec}}}")
    return found


def test_the_reports_format_numbers_only_through_qc_mujoco_numbers():
    found = [f for name in REPORTS for f in _own_formats(PACKAGE / name)]
    assert not found, "numbers formatted outside qc_mujoco.fileio.formatting:\n" + "\n".join(found)

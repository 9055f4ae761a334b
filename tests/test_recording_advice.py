"""The recording holds nothing that depends on when the run was made: the settings advice,
whose rungs carry their measured wall-clock costs, stays out of the report panel."""

import dataclasses

import qc_mujoco as qc
from qc_mujoco.recording.stream import report_markdown


def test_the_panel_leaves_the_measured_advice_out():
    result = qc.run("ev", "pothole", speed=5.0, duration=1.0, advice=True)
    assert result.settings_advice is not None and result.settings_advice.rungs  # the ladder was run
    panel = report_markdown(result)
    assert panel == report_markdown(dataclasses.replace(result, settings_advice=None))
    assert "per simulated second" not in panel and "settings_advice" not in panel

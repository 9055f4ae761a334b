"""A recording's report panel (markdown): ``qc-mujoco run``'s report, then tables from
summary.to_dict, without wall-clock figures (identical runs, identical files)."""

from __future__ import annotations

import dataclasses

from qc_mujoco.fileio import summary
from qc_mujoco.fileio.formatting import fmt
from qc_mujoco.recording.entities import SCENE_RATE_HZ

__all__ = ["WALL_CLOCK_KEYS", "report_markdown"]

# Keys of summary.to_dict holding wall-clock figures (the settings advice: its rungs' measured costs).
WALL_CLOCK_KEYS = ("timing", "engine_wall_time_s", "settings_advice")


def _fmt(value) -> str:
    """A table cell: yes / no, a number by fmt (MISSING for None and nan), else the text."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None or isinstance(value, (int, float)):
        return fmt(value, "d" if isinstance(value, int) else ".6g")
    return str(value)


def _table(header: list[str], rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]]


def report_markdown(result) -> str:
    """The panel; the settings advice (measured costs) is left out: it is in --json and the terminal."""
    if getattr(result, "settings_advice", None) is not None:
        result = dataclasses.replace(result, settings_advice=None)
    d = {k: v for k, v in summary.to_dict(result).items() if k not in WALL_CLOCK_KEYS}
    s = result.scenario
    units = result.params.units()
    lines = [
        f"# {d['vehicle']} · {d['scenario']} · verdict **{d['verdict']}**",
        "",
        f"{result.t.size} samples over {_fmt(d['duration_s'])} s. Plots: every sample; 3D scene: "
        f"{_fmt(SCENE_RATE_HZ)} Hz and every landing and lift-off.",
        "",
        "```text",
        summary.format_run(result),
        "```",
        "",
        "## Scenario",
        *_table(["option", "value"], [("name", f"{s.name} ({s.kind})"), ("duration", f"{_fmt(d['duration_s'])} s"),
                                      *d["scenario_options"].items()]
                + ([("terrain", f"{s.profile.name} ({s.representation})")] if s.profile is not None else [])),
        "",
        "## Parameters",
        *_table(["parameter", "value", "unit"], [(k, v, units.get(k, "")) for k, v in d["params"].items()]),
    ]
    budget = {n: dict(share.__dict__) for n, share in result.comparison.budget.items()}  # {cause: NRMSE}
    if budget:
        causes = list(dict.fromkeys(c for parts in budget.values() for c in parts))
        lines += ["", "## Error budget (NRMSE % by cause)",
                  *_table(["displacement", *causes],
                          [(name, *(100 * parts.get(c, float("nan")) for c in causes)) for name, parts in budget.items()])]
    if d.get("mujoco_warnings"):
        lines += ["", "## MuJoCo warnings", *[f"- {k}: {v}" for k, v in sorted(d["mujoco_warnings"].items())]]
    lines += ["", "## Provenance", "| | |", "|---|---|", *[f"| {k} | `{_fmt(v)}` |" for k, v in d["provenance"].items()]]
    return "\n".join(lines) + "\n"

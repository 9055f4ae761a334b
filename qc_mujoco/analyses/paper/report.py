"""The report folder of ``qc-mujoco paper`` (report.md, PNGs, data.json), written whole or not at all."""

from __future__ import annotations

import os

from qc_mujoco.fileio.jsonable import to_json
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper import sections, sections_roads
from qc_mujoco.analyses.paper.analysis import PaperAnalysis
from qc_mujoco.analyses.paper.claims import MASS_ORDER, thinned
from qc_mujoco.fileio.report import Report
from qc_mujoco.pipeline.cache import open_cache

DATA_STEP_S = 0.005  # step-response series in data.json every 5 ms (the runs are at 1 ms)
TITLE = "The paper's ICE-vs-EV analysis, reproduced and checked"
SECTIONS = (sections.introduction, sections.summary, sections.constants, sections.steps, sections.claims,
            sections.bode, sections_roads.conclusion, sections_roads.roads, sections_roads.sweep)


def report_data(a: PaperAnalysis, *, plain: bool = True) -> dict:
    """data.json: key -> plain JSON value (``plain``), else the analysis' objects it holds."""
    steps = {i: {v: thinned(a.steps[(i, v)], DATA_STEP_S) for v in VEHICLES} for i in ("road", *MASS_ORDER)}
    data = {"constants": a.constants, **{f"step_road_{mass}": steps["road"] for mass in MASS_ORDER},
            **{f"step_force_{target}": steps[target] for target in MASS_ORDER}, "claims": a.claims,
            "bode": {"bode": a.bode, "mujoco_sines": a.sines}, "bode_checks": a.bode_checks_all,
            "conclusion": a.conclusion, "iso_roads": a.roads, "mass_sweep": a.sweep, "config": a.config,
            "wall_s": a.wall_s}
    return to_json(data) if plain else data


def write_report(a: PaperAnalysis, out_dir: str | os.PathLike, *, cache=False) -> str:
    """Write the report folder (``cache``: its figures', analyses.figures); the path of report.md."""
    with Report(out_dir, TITLE, cache=open_cache(cache)) as rep:
        for write in SECTIONS:
            write(rep, a)
        for key, value in report_data(a, plain=False).items():  # through to_json once, in rep.data
            rep.data(key, value)
    return os.path.join(os.fspath(out_dir), "report.md")

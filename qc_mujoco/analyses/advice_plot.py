"""The speed-accuracy front of an advice.Ladder as a PNG (matplotlib, no pyplot): every rung run,
cost [s/s] against worst NRMSE, a marker per integrator, the front and the tolerance."""

from __future__ import annotations

import math
import os
from pathlib import Path

from matplotlib.figure import Figure

from qc_mujoco.fileio import files
from qc_mujoco.fileio.formatting import percent, quantity

MARKERS = {"RK4": "o", "Euler": "s", "implicitfast": "^", "implicit": "v", "discrete": "D"}


def save(ladder, path: str | os.PathLike) -> Path:
    """Draw ``ladder``'s rungs run and its front into the PNG ``path`` (atomically); returns it."""
    path = Path(path)
    files.check_file_target(path, what="the settings plot")
    run = [r for r in ladder.rungs if not math.isnan(r.cost) and r.nrmse > 0]
    fig = Figure(figsize=(7, 4.5))
    ax = fig.subplots()
    for integrator in dict.fromkeys(r.integrator for r in run):
        mine = [r for r in run if r.integrator == integrator]
        ax.scatter([r.cost for r in mine], [r.nrmse for r in mine], marker=MARKERS.get(integrator, "o"),
                   label=integrator, facecolors=["C2" if r.passed else "C3" for r in mine], edgecolors="k")
        for r in mine:
            ax.annotate(quantity(r.timestep, "ms", "g"), (r.cost, r.nrmse), fontsize=7, xytext=(4, 3),
                        textcoords="offset points")
    front = [r for r in ladder.front if r.nrmse > 0]
    ax.plot([r.cost for r in front], [r.nrmse for r in front], "k--", lw=0.8, label="front")
    ax.axhline(ladder.tolerance, color="C3", lw=0.8, label=f"tolerance {percent(ladder.tolerance, 'g')}")
    ax.set(xscale="log", yscale="log", xlabel="cost: MuJoCo seconds per simulated second (measured)",
           ylabel="worst displacement NRMSE", title=f"{ladder.vehicle.upper()} {ladder.scenario}: settings "
                                                     f"(green: pass, red: fail)")
    ax.legend(fontsize=8)
    with files.atomic_path(path, what="the settings plot") as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
    return path

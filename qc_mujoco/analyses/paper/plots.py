"""Figures of ``qc-mujoco paper``: the analysis' typed results in, a matplotlib Figure out (object API: no
backend chosen). ICE and EV in VEHICLE_COLORS, MuJoCo solid, the exact reference dashed over it."""

from __future__ import annotations

import math

import matplotlib.ticker
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from linear_ref import PRESETS
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.bode import MAGNITUDE_LIMIT_DB, PAPER_BANDS_HZ, PHASE_CROSSOVER_DEG, band_text
from qc_mujoco.analyses.paper.claims import MASS_NAMES, MASS_ORDER, PRIMARY_BAND
from qc_mujoco.analyses.paper.conclusion import NOT_UNCOMFORTABLE_BELOW
from qc_mujoco.fileio.formatting import percent
from qc_mujoco.analyses.paper.roads import METRICS
from qc_mujoco.fileio.report import ENGINE_STYLE, REFERENCE_STYLE, VEHICLE_COLORS, VEHICLE_LABELS

STEP_WINDOW_S = 2.5  # every response has settled within 1% by ~1.6 s
BAND_COLORS = {"comfortable": "#2ca02c", "harsh": "#ff7f0e", "abdominal injuries": "#d62728",
               "spinal injuries": "#9467bd", "head and neck": "#7f7f7f"}
PAPER_STYLE = {"color": "0.35", "linestyle": "-.", "linewidth": 1.2}
REFERENCE_LEGEND = {"contact": "exact contact reference", "linear": "exact linear reference"}
# Wide enough that its colour shows on both sides of the dashed reference drawn over it
# (they agree to ~1e-9 on the kinematic runs).
ENGINE = dict(ENGINE_STYLE, linewidth=2.6)
WORDS = {"vel": "velocity", "disp": "displacement"}


def _subplots(nrows: int, ncols: int, *, figsize, **kwargs):
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def _legend_handles(with_paper: bool = False) -> list:
    handles = [Line2D([], [], color=VEHICLE_COLORS[v], **ENGINE, label=f"{VEHICLE_LABELS[v]}, MuJoCo")
               for v in VEHICLES]
    handles.append(Line2D([], [], **REFERENCE_STYLE, label="exact linear reference"))
    if with_paper:
        handles += [Line2D([], [], color="k", linestyle=":", linewidth=1.2,
                           label=f"testbed {percent(PRIMARY_BAND)} settling time"),
                    Line2D([], [], **PAPER_STYLE, label="paper's settling time")]
    return handles


def _finish(fig, handles, *, ncol: int, bottom: float, title: str | None, below: float = -0.01) -> Figure:
    if title:
        fig.suptitle(title)
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=9, bbox_to_anchor=(0.5, below))
    fig.tight_layout(rect=(0, bottom, 1, 1))
    return fig


def _label_axes(ax, row: int, ylabel: str, title: str, **title_kw) -> None:
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if row == 0:
        ax.set_title(title, **title_kw)
    else:
        ax.set_xlabel("time [s]")


def road_step_figure(runs, mass: str, claims) -> Figure:
    """Figures 5-10 for one mass, per metre of road step, ICE beside EV, settling times marked."""
    by_output = {c.claim.output: c for c in claims}
    fig, axes = _subplots(2, 2, figsize=(11, 7), sharex=True, sharey="row")
    for col, vehicle in enumerate(VEHICLES):
        run = runs[("road", vehicle)]
        keep = run.t <= STEP_WINDOW_S
        for row, (kind, unit) in enumerate((("vel", "m/s"), ("disp", "m"))):
            name, ax = f"{mass}_{kind}", axes[row, col]
            t, color = run.t[keep], VEHICLE_COLORS[vehicle]
            ax.plot(t, run.engine[name][keep] / run.amplitude, color=color, **ENGINE)
            ax.plot(t, run.reference[name][keep] / run.amplitude, **REFERENCE_STYLE)
            ax.axhline(run.finals[name] / run.amplitude, color="0.7", linewidth=0.8, zorder=0)
            claim = by_output.get(name)
            if claim is not None:
                testbed, stated = (getattr(r, f"{vehicle}_s") for r in (claim.primary, claim.claim))
                ax.axvline(testbed, color=color, linestyle=":", linewidth=1.4)
                ax.axvline(stated, **PAPER_STYLE)
                ax.text(0.98, 0.95, f"{percent(PRIMARY_BAND)} settling {testbed:.2f} s\npaper {stated:g} s",
                        transform=ax.transAxes, ha="right", va="top", fontsize=9,
                        bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
            _label_axes(ax, row, f"{MASS_NAMES[mass]} {WORDS[kind]}\n[{unit} per m of step]",
                        VEHICLE_LABELS[vehicle], color=color)
    return _finish(fig, _legend_handles(with_paper=True), ncol=5, bottom=0.05,
                   title=f"Unit road step: {MASS_NAMES[mass]}, ICE beside EV (the paper's "
                         f"{next((c.claim.figures for c in claims if c.claim.mass == mass), '')})")


def force_step_figure(runs, target: str) -> Figure:
    """Every mass after a step force on ``target``, ICE and EV on the same axes, references drawn last."""
    fig, axes = _subplots(2, 3, figsize=(13, 7), sharex=True)
    force = runs[(target, "ice")].amplitude
    for col, mass in enumerate(MASS_ORDER):
        for row, (kind, unit) in enumerate((("vel", "mm/s"), ("disp", "mm"))):
            name, ax = f"{mass}_{kind}", axes[row, col]
            for source in ("engine", "reference"):
                for vehicle in VEHICLES:
                    run = runs[(target, vehicle)]
                    keep, color = run.t <= STEP_WINDOW_S, VEHICLE_COLORS[vehicle]
                    style = dict(ENGINE, color=color) if source == "engine" else REFERENCE_STYLE
                    ax.plot(run.t[keep], 1e3 * getattr(run, source)[name][keep], **style)
            _label_axes(ax, row, f"{WORDS[kind]} [{unit}]", MASS_NAMES[mass])
    direction = "downward" if force < 0 else "upward"
    return _finish(fig, _legend_handles(), ncol=3, bottom=0.05, title=f"Step force of {abs(force):g} N "
                   f"({direction}) on the {MASS_NAMES[target]}: response of each mass")


def bode_figure(bode_data, sines, checks) -> Figure:
    """Figure 11: ``checks.output`` per road displacement, bands shaded, MuJoCo's sine runs as markers."""
    output = checks.output
    fig, (ax_m, ax_p) = _subplots(2, 1, figsize=(11, 8), sharex=True)
    fmax = float(bode_data["ice"].freqs_hz[-1])
    for ax in (ax_m, ax_p):
        for name, lo, hi in PAPER_BANDS_HZ:
            ax.axvspan(lo, min(hi, fmax), color=BAND_COLORS[name], alpha=0.12, lw=0)
        ax.grid(alpha=0.3, which="both")
    # Inset: the comfort band and the body resonance on a linear scale (ICE and EV within 1 dB).
    inset = ax_m.inset_axes([0.34, 0.1, 0.3, 0.5])
    for name, lo, hi in PAPER_BANDS_HZ[:2]:
        inset.axvspan(lo, hi, color=BAND_COLORS[name], alpha=0.12, lw=0)
    for vehicle in VEHICLES:
        d, color, s = bode_data[vehicle], VEHICLE_COLORS[vehicle], sines[vehicle]
        line, zoom = d.line(output), (d.freqs_hz >= 0.8) & (d.freqs_hz <= 3.0)
        ax_m.semilogx(d.freqs_hz, line.magnitude_db, color=color, linewidth=1.6)
        ax_p.semilogx(d.freqs_hz, line.phase_deg, color=color, linewidth=1.6)
        ax_m.semilogx(s.freqs_hz, 20 * np.log10(np.abs(s.engine)), "o", mfc="none", color=color, ms=7)
        # The fit's phases lie in (-180, 180]: shifted onto the unwrapped curve.
        phase = np.degrees(np.angle(s.engine))
        phase += 360.0 * np.round((np.interp(s.freqs_hz, d.freqs_hz, line.phase_deg) - phase) / 360.0)
        ax_p.semilogx(s.freqs_hz, phase, "o", mfc="none", color=color, ms=7)
        inset.plot(d.freqs_hz[zoom], line.magnitude_db[zoom], color=color, linewidth=1.6)
    inset.set_xlim(0.8, 3.0)
    inset.set_xlabel("frequency [Hz]", fontsize=8)
    inset.set_ylabel("magnitude [dB]", fontsize=8)
    inset.tick_params(labelsize=8)
    inset.grid(alpha=0.3)
    peaks = "\n".join(f"{VEHICLE_LABELS[n]}: peak {checks.vehicles[n].peak_db:.2f} dB at "
                      f"{checks.vehicles[n].peak_hz:.2f} Hz" for n in VEHICLES)
    ax_m.text(0.02, 0.05, peaks, transform=ax_m.transAxes, fontsize=9, va="bottom",
              bbox={"facecolor": "white", "alpha": 0.85, "lw": 0})
    ax_m.axhline(MAGNITUDE_LIMIT_DB, color="k", linestyle=":", linewidth=1.0)
    ax_m.text(0.11, MAGNITUDE_LIMIT_DB + 0.8, f"{MAGNITUDE_LIMIT_DB:g} dB (paper's limit)", fontsize=9)
    ax_p.axhline(PHASE_CROSSOVER_DEG, color="k", linestyle=":", linewidth=1.0)
    ax_p.text(0.11, PHASE_CROSSOVER_DEG + 8.0, f"{PHASE_CROSSOVER_DEG:g} deg", fontsize=9)
    lowest = min(float(np.min(bode_data[n].line(output).magnitude_db)) for n in VEHICLES)
    ax_m.set(ylabel="magnitude [dB re 1 m/m]", ylim=(10.0 * math.floor(lowest / 10.0), 15))
    ax_p.set(ylabel="phase [deg]", xlabel="frequency [Hz]", xlim=(0.1, fmax))
    ax_p.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda x, _: f"{x:g}"))
    handles = [Line2D([], [], color=VEHICLE_COLORS[v], linewidth=1.6,
                      label=f"{VEHICLE_LABELS[v]}, exact linear") for v in VEHICLES]
    handles += [Line2D([], [], marker="o", mfc="none", color=VEHICLE_COLORS[v], linestyle="none",
                       label=f"{VEHICLE_LABELS[v]}, MuJoCo sine run") for v in VEHICLES]
    handles += [Patch(color=BAND_COLORS[n], alpha=0.3, label=f"{n} ({band_text(lo, hi)})")
                for n, lo, hi in PAPER_BANDS_HZ]
    return _finish(fig, handles, ncol=3, bottom=0.11, title="Bode plot (the paper's Figure 11): seat "
                   "displacement per road displacement, with the paper's ride-comfort bands")


def claims_figure(claims) -> Figure:
    """Settling times per claim: the paper's, the testbed's 2% and the closest criterion's."""
    fig, ax = _subplots(1, 1, figsize=(11, 6))
    n = len(claims)
    for i, c in enumerate(claims):
        for vehicle in VEHICLES:
            y, color = n - 1 - i + {"ice": 0.17, "ev": -0.17}[vehicle], VEHICLE_COLORS[vehicle]
            stated, primary, closest = (getattr(r, f"{vehicle}_s") for r in (c.claim, c.primary, c.closest))
            ax.plot([primary, stated], [y, y], color=color, linewidth=0.8, alpha=0.6)
            ax.plot(stated, y, "s", color=color, ms=9)
            ax.plot(primary, y, "o", mfc="white", color=color, ms=8, mew=1.6)
            ax.plot(closest, y, "^", mfc="none", color=color, ms=8, mew=1.2)
    right = max(max(c.claim.ev_s, c.closest.ev_s, c.primary.ev_s) for c in claims) * 1.1
    ax.set(yticks=range(n), yticklabels=[c.claim.response for c in reversed(claims)],
           xlabel="settling time [s]", xlim=(0, right))
    ax.grid(alpha=0.3, axis="x")
    handles = [Line2D([], [], marker="s", color="k", linestyle="none", label="paper"),
               Line2D([], [], marker="o", mfc="white", color="k", linestyle="none",
                      label=f"testbed, {percent(PRIMARY_BAND)} band"),
               Line2D([], [], marker="^", mfc="none", color="k", linestyle="none",
                      label="testbed, closest searched criterion")]
    handles += [Patch(color=VEHICLE_COLORS[v], label=VEHICLE_LABELS[v]) for v in VEHICLES]
    ax.set_title("The paper's settling-time claims against the testbed (road step; exact linear reference)")
    return _finish(fig, handles, ncol=5, bottom=0.06, title=None)


def _graded_handles(cases, **reference_marker) -> list:
    models = sorted({c.reference_model for c in cases})
    label = " / ".join(REFERENCE_LEGEND.get(m, m) for m in models) or REFERENCE_LEGEND["linear"]
    return [Line2D([], [], color="k", marker="o", **ENGINE_STYLE, label="MuJoCo (heightfield)"),
            Line2D([], [], **reference_marker, **dict(REFERENCE_STYLE, color="k"), label=label)]


def roads_figure(roads) -> Figure:
    """Comfort, road holding and working space against speed, one column per road class."""
    classes = sorted({c.road_class for c in roads})
    fig, axes = _subplots(len(METRICS), len(classes), figsize=(3.4 * len(classes) + 1.5, 13),
                          sharex=True, squeeze=False)
    for col, cls in enumerate(classes):
        for vehicle in VEHICLES:
            cases = sorted((c for c in roads if c.road_class == cls and c.vehicle == vehicle),
                           key=lambda c: c.speed)
            speeds, color = [c.speed for c in cases], VEHICLE_COLORS[vehicle]
            for row, (key, scale, _, _) in enumerate(METRICS):
                axes[row, col].plot(speeds, [scale * getattr(c.engine, key) for c in cases], marker="o",
                                    color=color, **ENGINE_STYLE)
                axes[row, col].plot(speeds, [scale * getattr(c.reference, key) for c in cases], marker="s",
                                    mfc="none", **dict(REFERENCE_STYLE, color=color))
        axes[0, col].set_title(f"ISO 8608 class {cls}")
        axes[0, col].axhline(NOT_UNCOMFORTABLE_BELOW, color="0.5", linestyle=":", linewidth=1.0)
        axes[-1, col].set_xlabel("speed [m/s]")
        for ax in axes[:, col]:  # y from 0, with headroom for markers at the top
            ax.grid(alpha=0.3)
            top = ax.get_ylim()[1]
            ax.set_ylim(0.0, 1.08 * top if top > 0 else 1.0)
    for row, (*_, label) in enumerate(METRICS):
        axes[row, 0].set_ylabel(label)
    handles = [Patch(color=VEHICLE_COLORS[v], label=VEHICLE_LABELS[v]) for v in VEHICLES]
    handles += [*_graded_handles(roads, marker="s", mfc="none"),
                Line2D([], [], color="0.5", linestyle=":", linewidth=1.0,
                       label=f"a_w {NOT_UNCOMFORTABLE_BELOW:g} m/s^2: ISO 2631-1 'not uncomfortable' below")]
    return _finish(fig, handles, ncol=5, bottom=0.03, below=-0.005, title="Seeded ISO 8608 roads: ride "
                   "comfort (ISO 2631-1), road holding and suspension working space")


def sweep_figure(sweep) -> Figure:
    """The metrics against the unsprung mass, and the comfort / road-holding trade-off."""
    fig, axes = _subplots(2, 3, figsize=(14, 8.5))
    flat, vehicles = axes.ravel(), list(sweep.reference_line)
    for vehicle in vehicles:
        color, line, own = VEHICLE_COLORS[vehicle], sweep.reference_line[vehicle], PRESETS[vehicle].m_wheel
        cases = sorted((c for c in sweep.cases if c.vehicle == vehicle), key=lambda c: c.m_wheel)
        for ax, (key, scale, _, label) in zip(flat, METRICS):
            ax.plot(line.m_wheel, scale * getattr(line, key), **dict(REFERENCE_STYLE, color=color))
            ax.plot([c.m_wheel for c in cases], [scale * getattr(c.engine, key) for c in cases], marker="o",
                    color=color, **ENGINE_STYLE)
            ax.plot(own, scale * np.interp(own, line.m_wheel, getattr(line, key)), "*", color=color, ms=14,
                    mec="k", zorder=5)
            ax.set(ylabel=label, xlabel="unsprung mass m_wheel [kg]")
        ax = flat[-1]
        ax.plot(100 * line.dtl_ratio, line.a_w, **dict(REFERENCE_STYLE, color=color))
        ax.plot([100 * c.engine.dtl_ratio for c in cases], [c.engine.a_w for c in cases], marker="o",
                color=color, **ENGINE_STYLE)
        for m, x, y in zip(line.m_wheel, line.dtl_ratio, line.a_w):
            if float(m) % 20 == 0:
                ax.annotate(f"{m:g} kg", (100 * x, y), xytext=(4, -10), textcoords="offset points",
                            fontsize=8, color=color)
    ax = flat[-1]
    ax.set(xlabel="RMS dynamic tyre load / static load [%]  (road holding, lower is better)",
           ylabel="a_w [m/s^2]  (comfort, lower is better)")
    ax.set_title("trade-off, parametrised by m_wheel", fontsize=10)
    for ax in flat:
        ax.grid(alpha=0.3)
    handles = [Patch(color=VEHICLE_COLORS[v],
                     label=f"{VEHICLE_LABELS[v]} body (m_body {PRESETS[v].m_body:g} kg)")
               for v in vehicles]
    handles += [*_graded_handles(sweep.cases),
                Line2D([], [], marker="*", color="w", mfc="0.5", mec="k", ms=14, linestyle="none",
                       label="the car's own m_wheel (Table 2)")]
    return _finish(fig, handles, ncol=5, bottom=0.05, below=-0.005,
                   title=f"Unsprung-mass sweep on ISO 8608 class {sweep.road_class} at {sweep.speed:g} m/s")

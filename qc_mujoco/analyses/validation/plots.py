"""Figures of ``qc-mujoco validate``, drawn from the typed results on matplotlib's Figure
directly (no pyplot, no backend, nothing global). Vehicles keep the report's colours
wherever compared on one axis; integrators get the colours below, vehicles a row each."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import ListedColormap, LogNorm
from matplotlib.figure import Figure as MplFigure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter, NullLocator

from qc_mujoco.fileio.report import ENGINE_STYLE, REFERENCE_STYLE, VEHICLE_COLORS, VEHICLE_LABELS
from qc_mujoco.analyses.validation.agreement import AgreementMap
from qc_mujoco.analyses.validation.config import INTEGRATORS, Config
from qc_mujoco.analyses.validation.convergence import ROUNDOFF_FLOOR, ContactConvergence, Convergence
from qc_mujoco.analyses.validation.linear import BODE_OUTPUTS, FrequencyCheck, ModeTable

INTEGRATOR_STYLES = {  # colour, marker, line style; implicit and implicitfast coincide here
    "Euler": ("#2ca02c", "o", "-"), "implicit": ("#9467bd", "s", "-"), "implicitfast": ("#e377c2", "D", ":"),
    "RK4": ("#ff7f0e", "^", "-"), "discrete": ("#17becf", "v", "-")}
BODE_LABELS = {"seat_disp": "seat displacement", "body_disp": "body displacement",
               "wheel_disp": "wheel displacement", "seat_acc": "seat acceleration"}
LIFT_CATEGORIES = (  # (label, colour) for code 0..3 = engine lift-off * 1 + reference * 2
    ("tyre stays on the road in both", "#e6e6e6"), ("engine lifts off, exact reference does not", "#ff9f40"),
    ("exact reference lifts off, engine does not", "#9b7fd1"), ("both: lift-off", "#8c1c13"))


def _subplots(rows: int, cols: int, *, figsize, **kw):
    fig = MplFigure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False, **kw)


def _log_ticks(ax, values, **labels) -> None:
    """Label a log x axis at ``values`` only, as plain numbers; ``labels``: ax.set's, then a major grid."""
    ax.xaxis.set_major_locator(FixedLocator(list(values)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    if labels:
        ax.set(**labels)
        ax.grid(True, which="major", alpha=0.3)


def _title(ax, vehicle: str, text: str) -> None:
    ax.set_title(f"{VEHICLE_LABELS[vehicle]}: {text}", color=VEHICLE_COLORS[vehicle], fontsize=10)


def convergence_figure(conv: Convergence, config: Config) -> MplFigure:
    """Error against timestep, log-log: a panel per vehicle (rows) and scenario (columns)."""
    rows, cols = len(config.vehicles), len(config.convergence_scenarios)
    fig, axes = _subplots(rows, cols, figsize=(6.0 * cols, 4.2 * rows))
    dt_ms = conv.timesteps * 1e3
    for r, vehicle in enumerate(config.vehicles):
        for c, scenario in enumerate(config.convergence_scenarios):
            ax = axes[r][c]
            for integ in INTEGRATORS:
                colour, marker, style = INTEGRATOR_STYLES[integ]
                err, fit = next((c.errors, c.fit) for c in conv.cases
                                if (c.integrator, c.vehicle, c.scenario) == (integ, vehicle, scenario))
                ax.loglog(dt_ms, err, linestyle=style, color=colour, linewidth=1.3,
                          label=f"{integ}: order {fit.order:.2f}")
                ax.loglog(dt_ms[fit.used], err[fit.used], marker, color=colour, markersize=6)
                ax.loglog(dt_ms[~fit.used], err[~fit.used], marker, color=colour, markersize=6, markerfacecolor="none")
            ax.axhline(ROUNDOFF_FLOOR, color="0.4", linestyle="--", linewidth=0.9)
            ax.text(dt_ms.min(), ROUNDOFF_FLOOR * 1.6, "fit threshold (round-off)", fontsize=8, color="0.3")
            _log_ticks(ax, dt_ms, xlabel="timestep [ms]", ylabel="max |error| / peak displacement [-]")
            _title(ax, vehicle, f"kinematic {scenario}")
            ax.legend(fontsize=8, loc="lower right", title="filled: fitted, hollow: left out", title_fontsize=7)
    fig.suptitle("Integrator convergence against the exact (zero-order-hold) reference", fontsize=12)
    return fig


def mode_error_figure(modes: ModeTable, config: Config, what: str) -> MplFigure:
    """|relative error| of ``what`` ('frequency' or 'damping') against timestep; a row per
    vehicle, a column per mode; up-triangles where MuJoCo's value is higher, down where lower."""
    labels = modes.rows[0].labels
    rows, cols = len(config.vehicles), len(labels)
    fig, axes = _subplots(rows, cols, figsize=(4.8 * cols, 3.9 * rows))
    for r, vehicle in enumerate(config.vehicles):
        ref = modes.reference[vehicle]
        for m, label in enumerate(labels):
            ax = axes[r][m]
            for integ in INTEGRATORS:
                got = sorted((x for x in modes.rows if x.vehicle == vehicle and x.integrator == integ),
                             key=lambda x: x.timestep)
                if not got:
                    continue
                dt_ms = np.array([x.timestep for x in got]) * 1e3
                err = np.array([(x.freq_rel_error if what == "frequency" else x.damping_rel_error)[m] for x in got])
                mag = np.where(np.abs(err) > 0, np.abs(err) * 100, np.nan)
                colour, _, style = INTEGRATOR_STYLES[integ]
                graded = integ not in modes.excluded
                name = integ if graded else f"{integ} ({got[0].method}, not graded)"
                ax.loglog(dt_ms, mag, linestyle=style if graded else "--", color=colour, linewidth=1.2, label=name)
                ax.scatter(dt_ms[err > 0], mag[err > 0], marker="^", color=colour, s=22, zorder=3)
                ax.scatter(dt_ms[err < 0], mag[err < 0], marker="v", color=colour, s=22, zorder=3,
                           facecolors="none")
            if what == "frequency":
                ax.axhline(100 * config.mode_tolerance, color="k", linestyle="--", linewidth=0.9)
                ax.text(2e-2, 100 * config.mode_tolerance * 1.3, f"{100 * config.mode_tolerance:g}% bound",
                        fontsize=8)
            value = (f"{ref.freqs_hz[m]:.2f} Hz" if what == "frequency" else f"zeta {ref.damping_ratios[m]:.3f}")
            _title(ax, vehicle, f"{label} mode ({value})")
            _log_ticks(ax, sorted({x.timestep * 1e3 for x in modes.rows}), xlabel="timestep [ms]",
                       ylabel=f"|{what} error| [%]")
    handles, names = axes[0][0].get_legend_handles_labels()
    handles += [Line2D([], [], marker="^", color="0.3", linestyle="none"),
                Line2D([], [], marker="v", color="0.3", markerfacecolor="none", linestyle="none")]
    names += ["MuJoCo higher than reference", "MuJoCo lower than reference"]
    fig.legend(handles, names, loc="outside lower center", ncol=4, fontsize=8)
    fig.suptitle(f"Mode {what} of MuJoCo's one-step linearisation against linear_ref.modes", fontsize=12)
    return fig


def bode_figure(freq: FrequencyCheck, tolerance_db: float) -> MplFigure:
    """Columns: the outputs. Rows: magnitude, its error (where coherent), phase, coherence."""
    names = list(BODE_OUTPUTS)
    fig, axes = _subplots(4, len(names), figsize=(4.4 * len(names), 11.5), sharex=True,
                          gridspec_kw={"height_ratios": [3, 1.5, 2, 1.2]})
    f = freq.freqs_hz
    for c, (name, unit) in enumerate(BODE_OUTPUTS.items()):
        for k, vehicle in enumerate(freq.vehicles):
            tr = freq.transfer(vehicle, name)
            colour = VEHICLE_COLORS[vehicle]
            under = 2.8 - 1.5 * k  # the cars' error and coherence coincide: the first drawn wider, below
            est, ref = tr.estimate, tr.reference
            axes[0][c].semilogx(f, 20 * np.log10(np.abs(est)), color=colour, **ENGINE_STYLE,
                                label=f"{VEHICLE_LABELS[vehicle]}: engine (Welch)")
            axes[0][c].semilogx(f, 20 * np.log10(np.abs(ref)), **REFERENCE_STYLE,
                                label="analytic (linear_ref)" if k == 0 else None)
            axes[1][c].semilogx(f, tr.error_db, color=colour, linewidth=under, label=VEHICLE_LABELS[vehicle])
            axes[2][c].semilogx(f, np.degrees(np.unwrap(np.angle(est))), color=colour, **ENGINE_STYLE)
            axes[2][c].semilogx(f, np.degrees(np.unwrap(np.angle(ref))), **REFERENCE_STYLE)
            axes[3][c].semilogx(f, tr.coherence, color=colour, linewidth=under)
        axes[0][c].set_title(BODE_LABELS[name], fontsize=10)
        axes[0][c].set_ylabel(f"|H| [dB re 1 {unit}]")
        axes[1][c].set_ylabel("engine - analytic [dB]")
        axes[1][c].axhline(0.0, color="k", linewidth=0.6)
        axes[1][c].semilogx(f, freq.hold_db, color="k", linestyle=":", linewidth=1.4,
                            label="zero-order hold of the road, sinc(f dt)")
        worst = max(freq.transfer(v, name).max_error_db for v in freq.vehicles)
        axes[1][c].text(0.02, 0.06, f"max |error| {worst:.3g} dB (tolerance {tolerance_db:g} dB)",
                        transform=axes[1][c].transAxes, fontsize=7.5)
        axes[2][c].set_ylabel("phase [deg]")
        axes[3][c].axhline(freq.coherence_min, color="k", linestyle="--", linewidth=0.9)
        lowest = min(float(np.min(freq.transfer(v, name).coherence)) for v in freq.vehicles)
        axes[3][c].set(ylabel="coherence [-]", ylim=(min(0.9, lowest - 0.01), 1.01), xlabel="frequency [Hz]")
        for ax in axes[:, c]:
            _log_ticks(ax, [v for v in (0.5, 1, 2, 5, 10, 20) if freq.band_hz[0] <= v <= freq.band_hz[1]],
                       xlim=freq.band_hz)
    axes[0][0].legend(fontsize=8, loc="lower left")
    axes[1][0].legend(fontsize=7, loc="center left")
    axes[3][0].text(0.02, 0.1, f"threshold {freq.coherence_min:g}", transform=axes[3][0].transAxes, fontsize=8)
    fig.suptitle(f"Frequency response from road displacement: engine ({freq.integrator}, {freq.timestep * 1e3:g} ms, "
                 f"multisine of {freq.lines} lines) against the analytic Bode plot", fontsize=12)
    return fig


def _cell_boundary(ax, mask: np.ndarray, **style) -> None:
    """Draw the edges between cells of mask (rows x cols, image coordinates) that differ."""
    for i, j in np.argwhere(mask[:, 1:] != mask[:, :-1]):
        ax.plot([j + 0.5, j + 0.5], [i - 0.5, i + 0.5], **style)
    for i, j in np.argwhere(mask[1:] != mask[:-1]):
        ax.plot([j - 0.5, j + 0.5], [i + 0.5, i + 0.5], **style)


def _map_axes(ax, amap: AgreementMap) -> None:
    ax.set_xticks(range(amap.speeds_m_s.size), [f"{s:g}" for s in amap.speeds_m_s])
    ax.set_yticks(range(amap.depths_m.size), [f"{100 * d:g}" for d in amap.depths_m])
    ax.set(xlabel="speed [m/s]", ylabel="pothole depth [cm]")


ENGINE_BOUNDARY = {"color": "k", "linewidth": 2.6, "solid_capstyle": "butt"}
REFERENCE_BOUNDARY = {"color": "#ffffff", "linewidth": 1.6, "linestyle": (0, (3, 2))}
FAIL_FRAME = {"edgecolor": "#d62728", "linewidth": 2.0, "fill": False}
MAP_ROWS = (("nrmse", "MuJoCo"), ("linear_model_nrmse", "linear model"))  # AgreementMap field, whose error


def agreement_nrmse_figure(amap: AgreementMap) -> MplFigure:
    """NRMSE heatmaps against the exact contact reference: per car a row of MuJoCo's and a
    row of the linear model's (one colour scale), a column per length, with both lift-off
    boundaries; failing cells framed in red."""
    rows, cols = 2 * len(amap.vehicles), amap.lengths_m.size
    fig, axes = _subplots(rows, cols, figsize=(0.62 * amap.speeds_m_s.size * cols + 2.5,
                                               0.5 * amap.depths_m.size * rows + 2.6))
    pcts = {field: 100 * getattr(amap, field) for field, _ in MAP_ROWS}
    finite = np.concatenate([p[np.isfinite(p) & (p > 0)] for p in pcts.values()])
    norm = LogNorm(vmin=max(float(finite.min()), 1e-3) if finite.size else 1e-3,
                   vmax=max(float(finite.max()), 1e-2) if finite.size else 1e-2)
    image = None
    for v, vehicle in enumerate(amap.vehicles):
        for k, (field, whose) in enumerate(MAP_ROWS):
            r = 2 * v + k
            for c, length in enumerate(amap.lengths_m):
                ax = axes[r][c]
                values = pcts[field][v, c]
                # The linear model is exact (0) while its tyre stays on the road: drawn at the
                # scale's foot, a log scale has no 0.
                image = ax.imshow(np.clip(values, norm.vmin, None), origin="lower", cmap="viridis", norm=norm,
                                  aspect="auto")
                for (i, j), x in np.ndenumerate(values):
                    text = ("div." if not np.isfinite(x) else "0" if x == 0 else
                            f"{x:.2g}" if x >= 0.01 else "<.01")
                    light = np.isfinite(x) and norm(max(x, norm.vmin)) > 0.6
                    ax.text(j, i, text, ha="center", va="center", fontsize=7, color="k" if light else "w")
                    if field == "nrmse" and amap.verdict[v, c, i, j] != "pass":
                        ax.add_patch(Rectangle((j - 0.45, i - 0.45), 0.9, 0.9, **FAIL_FRAME))
                _cell_boundary(ax, amap.lift_off[v, c], **ENGINE_BOUNDARY)
                _cell_boundary(ax, amap.reference_lift_off[v, c], **REFERENCE_BOUNDARY)
                _map_axes(ax, amap)
                ax.set_title(f"{vehicle.upper()} {whose}: pothole {100 * length:g} cm long",
                             color=VEHICLE_COLORS[vehicle], fontsize=9)
    bar = fig.colorbar(image, ax=axes, label="largest displacement NRMSE against the exact reference [%]",
                       shrink=0.9)
    bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    handles = [Line2D([], [], **ENGINE_BOUNDARY), Line2D([], [], **{**REFERENCE_BOUNDARY, "color": "0.45"}),
               Patch(facecolor="none", **{k: FAIL_FRAME[k] for k in ("edgecolor", "linewidth")})]
    fig.legend(handles, ["engine: tyre lifts off beyond this line (faster / deeper side)",
                         "exact reference: tyre lifts off beyond this line", "MuJoCo fails (NRMSE or flights)"],
               loc="outside lower center", ncol=2, fontsize=8)
    lo, hi = amap.timestep_range
    fig.suptitle(f"MuJoCo ({amap.integrator} at {lo * 1e3:g}-{hi * 1e3:g} ms, the defaults) and the linear model\nagainst "
                 f"the exact contact reference over the pothole (NRMSE in %, tolerance {100 * amap.tolerance:g}%)",
                 fontsize=11)
    return fig


def agreement_lift_off_figure(amap: AgreementMap) -> MplFigure:
    """Where the engine's tyre leaves the road and where the exact reference's does: a
    category per cell; the numbers are the linear model's smallest tyre force [kN]
    (negative: that tyre would pull on the road)."""
    rows, cols = len(amap.vehicles), amap.lengths_m.size
    fig, axes = _subplots(rows, cols, figsize=(0.62 * amap.speeds_m_s.size * cols + 1.5,
                                               0.5 * amap.depths_m.size * rows + 2.4))
    cmap = ListedColormap([colour for _, colour in LIFT_CATEGORIES])
    code = amap.lift_off.astype(int) + 2 * amap.reference_lift_off.astype(int)
    for r, vehicle in enumerate(amap.vehicles):
        for c, length in enumerate(amap.lengths_m):
            ax = axes[r][c]
            ax.imshow(code[r, c], origin="lower", cmap=cmap, vmin=-0.5, vmax=3.5, aspect="auto")
            dark = code[r, c] == 3
            for (i, j), value in np.ndenumerate(amap.reference_min_tyre_force_n[r, c] / 1e3):
                text = f"{value:.2f}" if abs(value) < 0.1 else f"{value:.1f}" if np.isfinite(value) else "-"
                ax.text(j, i, text, ha="center", va="center", fontsize=7, color="w" if dark[i, j] else "k")
            _map_axes(ax, amap)
            _title(ax, vehicle, f"pothole {100 * length:g} cm long")
    fig.legend([Patch(color=colour) for _, colour in LIFT_CATEGORIES], [label for label, _ in LIFT_CATEGORIES],
               loc="outside lower center", ncol=2, fontsize=8)
    fig.suptitle("Lift-off: engine (massless-tyre gap above the road) against the exact contact reference;\n"
                 "numbers: the linear model's smallest tyre force [kN]", fontsize=11)
    return fig


LEVEL_STYLE = {"color": "0.35", "linestyle": ":", "linewidth": 1.0}


def contact_convergence_figure(contact: ContactConvergence) -> MplFigure:
    """NRMSE against the exact contact reference over timestep, log-log: a panel per case,
    a line per car, the levels as dotted lines."""
    names = list(dict.fromkeys(s.case.name for s in contact.series))
    fig, axes = _subplots(1, len(names), figsize=(5.2 * len(names), 4.4))
    for c, name in enumerate(names):
        ax = axes[0][c]
        mine = [s for s in contact.series if s.case.name == name]
        for s in mine:
            dt_ms = s.timesteps * 1e3
            ax.loglog(dt_ms, 100 * s.nrmse, "o-", color=VEHICLE_COLORS[s.vehicle], linewidth=1.4,
                      label=f"{VEHICLE_LABELS[s.vehicle]}: order {s.fit.order:.2f}")
        for level in contact.levels:
            ax.axhline(100 * level, **LEVEL_STYLE)
            ax.text(min(s.timesteps.min() for s in mine) * 1e3, 100 * level * 1.08, f"{100 * level:g}%",
                    fontsize=7, color="0.3")
        _log_ticks(ax, sorted({dt * 1e3 for s in mine for dt in s.timesteps}), xlabel="timestep [ms]",
                   ylabel="largest displacement NRMSE [%]")
        ax.set_title(mine[0].case.label, fontsize=9)
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"MuJoCo ({contact.series[0].integrator}) over terrain against the exact contact reference "
                 "(unilateral tyre, same enveloped road)", fontsize=11)
    return fig

"""Writes a :class:`~qc_mujoco.runner.RunResult` to Rerun: a ``.rrd`` file or a live viewer.

:func:`log_run` builds the whole content, so :func:`save` and :func:`spawn` record the
same thing:

- a 3D scene (z up, metres, the layout of models/quarter_car.xml): the terrain (the
  scenario's profile extruded across y) or, for kinematic runs, the moving road plate;
  the carriage, seat, body, wheel hub and tyre as solids moving in time; the seat,
  suspension and tyre springs as zig-zag strips whose ends follow the bodies; the road's
  force on the tyre as an arrow from the contact point while they touch, and a red tyre
  with an "AIRBORNE" label while they do not;
- time series: engine and reference on one plot per channel, and engine - reference on
  another, with the road input and the tyre load, on the ``sim_time`` (duration) and
  ``step`` (sequence) timelines;
- a markdown report: verdict, findings, scenario, parameters, metrics, contact,
  provenance;
- the default blueprint that lays all of it out.

Trajectories go in as columns (``send_columns``), never one ``log`` call per step. Nothing
in the file depends on when or where it was written: the recording id is a hash of the
run's configuration and results, nothing carries a log_time, and the report holds no
wall-clock numbers, so two identical runs give recordings that ``rerun rrd compare``
finds equal.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import ComponentSourceKind, VisualizerComponentMapping

from qc_mujoco.compare import CHANNEL_UNITS
from qc_mujoco.errors import QcError
from qc_mujoco import model
from qc_mujoco.model import CARRIAGE_START, TERRAIN_WIDTH

APPLICATION_ID = "qc-mujoco"
DEFAULT_OUT_DIR = "out/recordings"

# Timelines: simulated time (a duration) and the integration step (a sequence).
TIME = "sim_time"
STEP = "step"

# --- Entity paths -------------------------------------------------------------------------
WORLD = "world"  # the 3D space, z up, metres
TERRAIN = "world/terrain"  # the profile extruded across y (terrain runs)
TERRAIN_EDGE = "world/terrain/edge"  # the profile drawn along the terrain's front face
ROAD = "world/road"  # the road plate moving up and down (kinematic runs)
CAR = "world/car"  # frame moving along x with the tread centre (the carriage)
CARRIAGE = "world/car/carriage"  # the carriage's rail
SEAT = "world/car/seat"
BODY = "world/car/body"
HUB = "world/car/hub"  # the wheel body (unsprung mass): hub and axle
TYRE = "world/car/tyre"  # centred on the tread (on the road plate when kinematic)
AIRBORNE = "world/car/tyre/airborne"  # label shown while the tyre is off the road
SPRINGS = {  # each a unit zig-zag, moved to its lower end and stretched to its upper one
    "seat": "world/car/springs/seat",
    "suspension": "world/car/springs/suspension",
    "tyre": "world/car/springs/tyre",
}
CONTACT = "world/car/contact"  # the road's force on the tyre, from the contact point
REPORT = "report"
# Every time series is a field of one nested struct column, SERIES_ARCHETYPE:SERIES_COMPONENT
# on the entity SERIES: {engine: {<channel>: ...}, reference: {<channel>: ...},
# error: {<channel>: ...}, input: {road, tread[, reference_load, contact_force]}}, each
# field float64 on every sample (see series_columns). The plots pick their fields with
# component mappings. One entity and one list shares a single set of row ids, time
# columns and list offsets (~16 bytes per row each entity, ~4 per list column) among all
# 40 series: a 10 s run at 1 kHz is ~3.5 MB of series instead of ~10 MB.
SERIES = "series"
SERIES_ARCHETYPE, SERIES_COMPONENT = "QuarterCar", "series"
ENGINE, REFERENCE, ERROR, INPUT = "engine", "reference", "error", "input"

# --- Colours (RGBA) and line widths -----------------------------------------------------
ENGINE_COLOR = (31, 119, 180, 255)  # MuJoCo, on every plot
REFERENCE_COLOR = (255, 127, 14, 255)  # the linear reference, on every plot
ERROR_COLOR = (214, 39, 40, 255)
REFERENCE_WIDTH, ENGINE_WIDTH = 3.0, 1.5  # the reference wide underneath, the engine on top
ROAD_COLOR = (110, 110, 116, 255)
ROAD_EDGE_COLOR = (230, 230, 230, 255)
SEAT_COLOR = (51, 115, 204, 255)  # the MJCF materials
BODY_COLOR = (204, 77, 64, 255)
TYRE_COLOR = (38, 38, 38, 255)
TYRE_AIRBORNE_COLOR = (230, 30, 30, 255)
HUB_COLOR = (179, 179, 184, 255)
CARRIAGE_COLOR = (140, 140, 140, 255)
SPRING_COLORS = {"seat": (77, 179, 255, 255), "suspension": (255, 204, 51, 255), "tyre": (77, 255, 102, 255)}
FORCE_COLOR = (255, 140, 0, 255)
AIRBORNE_COLOR = (230, 30, 30, 255)

# --- Geometry of the drawing [m]: read from the MJCF (qc_mujoco.model.layout), except ----
# what is drawn only, not in the model: an axle sticking out of the tyre on the viewer's
# side (-y), out to the line where the MJCF's spring sites are, so that the tyre does not
# hide the springs, and the force arrow between the tyre and the springs.
AXLE_HALF_LENGTH, AXLE_RADIUS = 0.3, 0.025
CONTACT_Y = -0.2
SPRING_COILS, SPRING_WIDTH = 6, 0.04  # zig-zags, their half width
SPRING_LINE_POINTS = 2.0  # line width in UI points: unaffected by the spring's stretch
FORCE_SCALE = 1e-4  # m per N: the static load of ~3 kN is a 0.3 m arrow
FORCE_ARROW_RADIUS = 0.012
AIRBORNE_LABEL = "AIRBORNE"
AIRBORNE_AT = (0.5, -0.3, 0.0)  # label position from the tyre centre: beside the tyre
CAMERA_OFFSET, CAMERA_TARGET_Z = (0.9, -2.6, 1.0), 0.5  # eye from the tread centre; look-at height
TERRAIN_DEPTH = 0.3  # drawn below the profile's lowest point
ROAD_PLATE_HALF = (1.0, TERRAIN_WIDTH / 2, 0.05)

# The 3D scene is sampled down to this rate, plus every sample where the tyre lands or
# leaves: a viewer draws a frame per screen refresh, and each moving part costs ~30 bytes
# per row, so at 1 kHz the scene alone would be ~3 MB for 10 s. The plots keep every sample.
SCENE_RATE_HZ = 200.0


# --- Public API -----------------------------------------------------------------------------
def default_path(result, out_dir: str | os.PathLike = DEFAULT_OUT_DIR, *, now: float | None = None) -> Path:
    """``out_dir/<vehicle>_<scenario>_<YYYYmmdd-HHMMSS>.rrd``, local time ``now`` (default: now)."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    return Path(out_dir) / f"{result.vehicle}_{result.scenario.name}_{stamp}.rrd"


def save(result, path: str | os.PathLike) -> Path:
    """Write the run to the ``.rrd`` file ``path`` (parent folders created); return the path.

    The file is written under a hidden temporary name in the same folder and moved into
    place (os.replace) once complete: a failed or interrupted write leaves nothing at
    ``path``, and an existing file there is replaced only on success. Raises QcError when
    the folder cannot be written.
    """
    path = check_path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.part")
    rec = _stream(result)
    try:
        try:
            rec.save(tmp, default_blueprint=blueprint(result))  # Rerun reports I/O failures as RuntimeError
        except (OSError, RuntimeError) as exc:
            raise QcError(f"cannot write recording {str(path)!r}: {getattr(exc, 'strerror', None) or exc}") from None
        log_run(rec, result)
        rec.flush()
        rec.disconnect()  # closes the file after its footer
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise QcError(f"cannot write recording {str(path)!r}: {exc.strerror or exc}") from None
    except BaseException:
        try:
            rec.disconnect()
        finally:
            tmp.unlink(missing_ok=True)
        raise
    return path


def check_path(path: str | os.PathLike) -> Path:
    """Make sure a recording can be written at ``path`` (creating its folder), before any
    work is done; returns it as a Path. Raises QcError naming the problem."""
    path = Path(path)
    if path.is_dir():
        raise QcError(f"cannot write recording {str(path)!r}: it is a folder; give a file name ending in .rrd")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, prefix=f".{path.name}.", suffix=".probe"):
            pass  # os.access says yes to root even where nothing can be written (/proc)
    except FileExistsError:
        raise QcError(f"cannot write recording {str(path)!r}: {str(path.parent)!r} is a file, not a folder") from None
    except OSError as exc:
        raise QcError(f"cannot write recording {str(path)!r}: {exc.strerror or exc}") from None
    return path


def check_viewer() -> None:
    """Raise QcError, before any work, where no viewer can start (no display)."""
    reason = no_display_reason()
    if reason:
        raise QcError(f"cannot start a viewer: {reason}; save the run with --rrd PATH and open it with "
                      f"`rerun PATH` on a machine with a display")


def spawn(result, *, port: int = 9876) -> None:
    """Stream the run to a Rerun viewer on ``port``, starting one (the ``rerun`` of the
    rerun-sdk wheel) unless one is running. Raises QcError where no viewer can start."""
    check_viewer()
    rec = _stream(result)
    # The wheel's own viewer: rr.spawn would search PATH for `rerun`, which misses it
    # when the virtual environment is not activated.
    rr.spawn(port=port, executable_path=viewer_executable(), recording=rec)
    try:
        log_run(rec, result)
        # The blueprint after the data: a view created before the car exists would start
        # its camera (which follows the body) from the wrong place.
        rec.send_blueprint(blueprint(result), make_active=True, make_default=True)
        rec.flush()
    finally:
        rec.disconnect()


def viewer_executable() -> str | None:
    """The viewer binary shipped in the rerun-sdk wheel (package rerun_cli), or None (then
    ``rerun`` is looked up in PATH)."""
    try:
        import rerun_cli
    except ImportError:
        return None
    base = Path(rerun_cli.__file__).parent
    names = ["Rerun.app/Contents/MacOS/Rerun", "rerun"] if sys.platform == "darwin" else ["rerun.exe", "rerun"]
    return next((str(base / name) for name in names if (base / name).is_file()), None)


def no_display_reason(environ=None, platform: str | None = None) -> str | None:
    """Why no viewer window can open here, or None: on Linux a viewer needs DISPLAY (X11)
    or WAYLAND_DISPLAY; other systems are taken to have a desktop."""
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith("linux") and not (environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    return None


def recording_id(result) -> str:
    """A UUID from a hash of the run's configuration, provenance and every recorded series:
    the same run gives the same id (recordings of it compare equal), a different result
    a different one (a viewer keeps them apart)."""
    config = {
        "vehicle": result.vehicle, "integrator": result.integrator, "timestep": result.timestep,
        "scenario": [result.scenario.name, result.scenario.kind, result.scenario.duration, result.scenario.options,
                     result.scenario.representation],
        "params": result.params.to_dict(), "provenance": result.provenance,
    }
    digest = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode())
    for key, values in series_columns(result).items():
        digest.update(key.encode())
        digest.update(np.ascontiguousarray(values).tobytes())
    return str(uuid.UUID(bytes=digest.digest()[:16], version=4))


def blueprint(result) -> rrb.Blueprint:
    """The layout: the 3D scene above the report on the left; on the right two tabs, the
    engine-vs-reference plots (one per channel, the road input and the tyre load) and the
    error plots (one per channel), each a grid."""
    names = _channels(result)

    def pair(title, ref, ref_label, eng, eng_label):
        return _series_view(title, [(ref, ref_label, REFERENCE_COLOR, REFERENCE_WIDTH),
                                    (eng, eng_label, ENGINE_COLOR, ENGINE_WIDTH)])

    plots = [pair(f"{n} [{CHANNEL_UNITS[n]}]", f"{REFERENCE}.{n}", "reference", f"{ENGINE}.{n}", "engine")
             for n in names]
    plots.append(pair("road input, tread [m]", f"{INPUT}.road", "road input (reference)",
                      f"{INPUT}.tread", "tread (engine)"))
    if not result.scenario.kinematic:
        plots.append(pair("tyre load [N]", f"{INPUT}.reference_load", "static + tyre force (reference)",
                          f"{INPUT}.contact_force", "contact force (engine)"))
    errors = [_series_view(f"error {n} [{CHANNEL_UNITS[n]}]", [(f"{ERROR}.{n}", "engine - reference", ERROR_COLOR,
                                                                ENGINE_WIDTH)])
              for n in names]
    # From the front right, a little above the body, looking at the car where it starts;
    # the camera then follows the body (the carriage frame has no extent to follow).
    x0 = float(result.engine.carriage_x[0])
    scene = rrb.Spatial3DView(
        origin=WORLD, name="quarter car", line_grid=rrb.LineGrid3D(visible=False),
        eye_controls=rrb.EyeControls3D(position=(x0 + CAMERA_OFFSET[0], CAMERA_OFFSET[1], CAMERA_OFFSET[2]),
                                       look_target=(x0, 0.0, CAMERA_TARGET_Z), eye_up=(0.0, 0.0, 1.0),
                                       tracking_entity=f"/{BODY}"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scene, rrb.TextDocumentView(origin=REPORT, name="report"), row_shares=[3, 2]),
            rrb.Tabs(rrb.Grid(*plots, grid_columns=3, name="engine vs reference"),
                     rrb.Grid(*errors, grid_columns=3, name="error (engine - reference)"),
                     active_tab=0),
            column_shares=[2, 3],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIME),
    )


def log_run(rec: rr.RecordingStream, result) -> None:
    """Log the whole run to ``rec``: properties, the report, the 3D scene, the series."""
    rec.send_recording_name(f"{result.vehicle} {result.scenario.name}")
    rec.send_property("run", rr.AnyValues(vehicle=result.vehicle, scenario=result.scenario.name,
                                          integrator=result.integrator, timestep=result.timestep,
                                          verdict=result.comparison.verdict))
    rec.log(REPORT, rr.TextDocument(report_markdown(result), media_type=rr.MediaType.MARKDOWN),
            static=True, strict=True)
    t = np.asarray(result.t, dtype=np.float64)
    _log_scene(rec, result, t)
    _log_series(rec, result, _indexes(t, np.arange(t.size)))


def series_columns(result) -> dict[str, np.ndarray]:
    """Every recorded series by its field path ("engine.seat_disp", "reference.seat_disp",
    "error.seat_disp", ..., "input.road", "input.tread", and for terrain runs
    "input.reference_load" and "input.contact_force" [N]), each (N,) float64."""
    eng, ref = result.engine.channels, result.reference
    out = {}
    for name in _channels(result):
        e, r = np.asarray(eng[name], dtype=np.float64), np.asarray(ref[name], dtype=np.float64)
        out[f"{ENGINE}.{name}"], out[f"{REFERENCE}.{name}"], out[f"{ERROR}.{name}"] = e, r, e - r
    out[f"{INPUT}.road"] = np.asarray(result.road, dtype=np.float64)
    out[f"{INPUT}.tread"] = np.asarray(result.engine.tread_disp, dtype=np.float64)
    if not result.scenario.kinematic:
        # The road's load on the tyre: the reference's static + dynamic tyre force (it goes
        # negative where a linear tyre would pull) against the engine's contact force.
        out[f"{INPUT}.reference_load"] = result.params.static_tyre_load + np.asarray(ref["tyre_force"], np.float64)
        out[f"{INPUT}.contact_force"] = np.asarray(result.engine.contact_force, dtype=np.float64)
    return out


def scene_rows(result) -> np.ndarray:
    """Sample indices the 3D scene is recorded at (sorted): every sample thinned to
    SCENE_RATE_HZ, each sample where the tyre lands or leaves the road, the last one."""
    n = result.t.size
    stride = max(1, int(round(1.0 / (SCENE_RATE_HZ * result.timestep))))
    touching = np.asarray(result.engine.in_contact, dtype=bool)
    change = np.flatnonzero(touching[1:] != touching[:-1]) + 1
    return np.unique(np.concatenate([np.arange(0, n, stride), change, [n - 1]]))


# --- Internals ------------------------------------------------------------------------------
def _stream(result) -> rr.RecordingStream:
    # send_properties=False: the default properties carry the wall-clock start time.
    return rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(result), send_properties=False)


def _channels(result) -> list[str]:
    return [n for n in CHANNEL_UNITS if n in result.engine.channels and n in result.reference]


def _indexes(t: np.ndarray, steps: np.ndarray) -> list[rr.TimeColumn]:
    # Whole nanoseconds, rounded: Rerun's own float conversion truncates (3 ms -> 2999999 ns).
    ns = np.round(t * 1e9).astype(np.int64).astype("timedelta64[ns]")
    return [rr.TimeColumn(TIME, duration=ns), rr.TimeColumn(STEP, sequence=np.asarray(steps, dtype=np.int64))]


def _send(rec, path, indexes, *columns) -> None:
    rec.send_columns(path, indexes=indexes, columns=[c for group in columns for c in group], strict=True)


def _static(rec, path, *archetypes) -> None:
    rec.log(path, *archetypes, static=True, strict=True)


def _vec3(x, y, z, n) -> np.ndarray:
    """(n, 3) float32 from scalars or (n,) arrays."""
    out = np.empty((n, 3), dtype=np.float32)
    out[:, 0], out[:, 1], out[:, 2] = x, y, z
    return out


def _series_view(title: str, lines) -> rrb.TimeSeriesView:
    """A plot of SERIES fields; ``lines``: (field path, legend name, colour, width) each."""
    visualizers = [
        rr.SeriesLines(names=label, colors=color, widths=width).visualizer(mappings=[VisualizerComponentMapping(
            target="Scalars:scalars", source_kind=ComponentSourceKind.SourceComponent,
            source_component=f"{SERIES_ARCHETYPE}:{SERIES_COMPONENT}", selector=f".{field}")])
        for field, label, color, width in lines
    ]
    return rrb.TimeSeriesView(origin="/", contents=[f"/{SERIES}"], name=title, overrides={SERIES: visualizers},
                              plot_legend=rrb.PlotLegend(corner="RightBottom", visible=True))


def _log_series(rec, result, indexes) -> None:
    """All series in one column of nested structs (see SERIES)."""
    groups: dict[str, dict[str, np.ndarray]] = {}
    for key, values in series_columns(result).items():
        kind, name = key.split(".", 1)
        groups.setdefault(kind, {})[name] = values
    struct = pa.StructArray.from_arrays(
        [pa.StructArray.from_arrays([pa.array(v, type=pa.float64()) for v in fields.values()], names=list(fields))
         for fields in groups.values()],
        names=list(groups))
    rec.send_columns(SERIES, indexes=indexes, strict=True, columns=rr.DynamicArchetype.columns(
        archetype=SERIES_ARCHETYPE, components={SERIES_COMPONENT: struct}))


def _log_scene(rec, result, t) -> None:
    eng, radius = result.engine, result.params.wheel_radius
    lay = model.layout(result.vehicle, result.params)
    rows = scene_rows(result)
    n = rows.size
    idx = _indexes(t[rows], rows)

    def at(values):
        return np.asarray(values, dtype=np.float64)[rows]

    _static(rec, WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP)
    if result.scenario.profile is not None:
        _log_terrain(rec, result.scenario.profile)
    else:
        _static(rec, ROAD, rr.Boxes3D(half_sizes=[ROAD_PLATE_HALF], centers=[(0.0, 0.0, -ROAD_PLATE_HALF[2])],
                                      colors=[ROAD_COLOR], fill_mode="solid"))
        _send(rec, ROAD, idx, rr.Transform3D.columns(translation=_vec3(CARRIAGE_START, 0.0, at(result.road), n)))

    # The carriage frame, moving along x (static when it does not move).
    carriage_x = at(eng.carriage_x)
    if np.ptp(carriage_x) == 0.0:
        _static(rec, CAR, rr.Transform3D(translation=(float(carriage_x[0]), 0.0, 0.0)))
    else:
        _send(rec, CAR, idx, rr.Transform3D.columns(translation=_vec3(carriage_x, 0.0, 0.0, n)))
    _static(rec, CARRIAGE, rr.Boxes3D(half_sizes=[lay.carriage_half], centers=[lay.carriage_centre],
                                      colors=[CARRIAGE_COLOR], fill_mode="solid"))

    # The masses: static shapes in frames moving up and down.
    seat_z = lay.seat_z + at(eng.channels["seat_disp"])
    body_z = lay.body_z + at(eng.channels["body_disp"])
    hub_z = radius + at(eng.channels["wheel_disp"])
    tyre_z = radius + at(eng.tread_disp)
    along_y = rr.RotationAxisAngle(axis=(1.0, 0.0, 0.0), degrees=90.0)  # cylinders lie along y
    _static(rec, SEAT, rr.Boxes3D(half_sizes=[lay.seat_half], colors=[SEAT_COLOR], fill_mode="solid"))
    _static(rec, BODY, rr.Boxes3D(half_sizes=[lay.body_half], colors=[BODY_COLOR], fill_mode="solid"))
    _static(rec, HUB, rr.Cylinders3D(lengths=[2 * lay.hub_half_width, 2 * AXLE_HALF_LENGTH],
                                     radii=[lay.hub_radius, AXLE_RADIUS],
                                     rotation_axis_angles=[along_y, along_y], colors=[HUB_COLOR, HUB_COLOR],
                                     fill_mode="solid"))
    _static(rec, TYRE, rr.Cylinders3D(lengths=[2 * lay.tyre_half_width], radii=[radius], rotation_axis_angles=[along_y],
                                      fill_mode="solid"))
    for path, z in ((SEAT, seat_z), (BODY, body_z), (HUB, hub_z), (TYRE, tyre_z)):
        _send(rec, path, idx, rr.Transform3D.columns(translation=_vec3(0.0, 0.0, z, n)))

    # Springs between the MJCF's spring sites: (x, y, lower end z, upper end z).
    springs = {
        "seat": (0.0, lay.spring_y, lay.body_top - lay.body_z + body_z, lay.seat_bottom - lay.seat_z + seat_z),
        "suspension": (0.0, lay.spring_y, hub_z, lay.body_bottom - lay.body_z + body_z),
        "tyre": (0.0, lay.spring_y, tyre_z - radius, hub_z),
    }
    strip = _zigzag(SPRING_COILS, SPRING_WIDTH)
    for name, (x, y, lo, hi) in springs.items():
        _static(rec, SPRINGS[name], rr.LineStrips3D([strip], colors=[SPRING_COLORS[name]],
                                                    radii=[rr.components.Radius.ui_points(SPRING_LINE_POINTS)]))
        _send(rec, SPRINGS[name], idx, rr.Transform3D.columns(translation=_vec3(x, y, lo, n),
                                                              scale=_vec3(1.0, 1.0, hi - lo, n)))

    # The road's force on the tyre from the contact point, while they touch.
    contact, force, touching = _contact(result, rows, tyre_z)
    origins = contact[touching].astype(np.float32)
    vectors = np.zeros_like(origins)
    vectors[:, 2] = force[touching] * FORCE_SCALE
    _static(rec, CONTACT, rr.Arrows3D.from_fields(colors=[FORCE_COLOR], radii=[FORCE_ARROW_RADIUS]))
    _send(rec, CONTACT, idx, rr.Arrows3D.columns(origins=origins, vectors=vectors).partition(touching.astype(np.int64)))

    # The tyre's colour and the airborne label change only where the tyre lands or leaves.
    change = np.flatnonzero(np.concatenate([[True], touching[1:] != touching[:-1]]))
    change_idx = _indexes(t[rows[change]], rows[change])
    colors = np.where(touching[change, None], np.uint8(TYRE_COLOR), np.uint8(TYRE_AIRBORNE_COLOR)).astype(np.uint8)
    _send(rec, TYRE, change_idx, rr.Cylinders3D.columns(colors=colors))
    air = ~touching[change]
    m = int(air.sum())
    _static(rec, AIRBORNE, rr.Points3D.from_fields(colors=[AIRBORNE_COLOR], radii=[0.02], show_labels=True))
    _send(rec, AIRBORNE, change_idx, rr.Points3D.columns(positions=np.tile(np.float32(AIRBORNE_AT), (m, 1)),
                                                         labels=[AIRBORNE_LABEL] * m).partition(air.astype(np.int64)))


def _contact(result, rows, tyre_z):
    """At the samples ``rows`` (n,), tyre centres at heights ``tyre_z`` (n,): the contact
    point in the carriage frame, drawn at y = CONTACT_Y (n, 3), the road's upward force on
    the tyre (n,) [N], and whether they touch (n,) bool.

    Terrain runs: the point of the profile nearest the tread centre (exact for a sphere on
    a polyline: at a sharp edge, the corner) and the engine's contact force. Kinematic
    runs: the road under the wheel and the tyre spring's static plus dynamic force.
    """
    eng, p = result.engine, result.params
    n = rows.size
    contact = np.zeros((n, 3))
    contact[:, 1] = CONTACT_Y
    if result.scenario.profile is None:
        contact[:, 2] = np.asarray(result.road, dtype=np.float64)[rows]
        force = p.static_tyre_load + np.asarray(eng.channels["tyre_force"], dtype=np.float64)[rows]
        return contact, force, np.ones(n, dtype=bool)
    touching = np.asarray(eng.in_contact, dtype=bool)[rows]
    cx = np.asarray(eng.carriage_x, dtype=np.float64)[rows]
    px, pz = _nearest_on_profile(result.scenario.profile, cx[touching], tyre_z[touching], p.wheel_radius)
    contact[touching, 0], contact[touching, 2] = px - cx[touching], pz  # only drawn where touching
    return contact, np.asarray(eng.contact_force, dtype=np.float64)[rows], touching


def _nearest_on_profile(profile, qx: np.ndarray, qz: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """The points (x, z) of the profile's polyline nearest the points (qx, qz), each (n,),
    among the segments within ``reach`` of qx along x (a tyre of radius R touches the road
    within R of its centre: reach R keeps the work small on long, finely sampled roads)."""
    x, z = profile.x, profile.z
    last_seg = x.size - 2
    first = np.clip(np.searchsorted(x, qx - reach, side="left") - 1, 0, last_seg)
    last = np.clip(np.searchsorted(x, qx + reach, side="right") - 1, 0, last_seg)
    width = int((last - first).max()) + 1 if qx.size else 1
    out_x, out_z = np.empty_like(qx), np.empty_like(qz)
    block = max(1, 1_000_000 // width)  # bounds the (block x width) work arrays to ~8 MB each
    for a in range(0, qx.size, block):
        seg = np.minimum(first[a:a + block, None] + np.arange(width), last_seg)
        x0, z0 = x[seg], z[seg]
        dx, dz = x[seg + 1] - x0, z[seg + 1] - z0
        bx, bz = qx[a:a + block, None], qz[a:a + block, None]
        s = np.clip(((bx - x0) * dx + (bz - z0) * dz) / np.maximum(dx * dx + dz * dz, 1e-300), 0.0, 1.0)
        cx, cz = x0 + s * dx, z0 + s * dz
        j = np.argmin((cx - bx) ** 2 + (cz - bz) ** 2, axis=1)
        rows = np.arange(j.size)
        out_x[a:a + block], out_z[a:a + block] = cx[rows, j], cz[rows, j]
    return out_x, out_z


def _zigzag(coils: int, width: float) -> np.ndarray:
    """A spring's centre line from (0, 0, 0) to (0, 0, 1) (k, 3): straight ends, ``coils``
    zig-zags of half width ``width`` across x."""
    k = 2 * coils
    z = np.concatenate([[0.0, 0.1], 0.1 + 0.8 * (np.arange(k) + 0.5) / k, [0.9, 1.0]])
    x = np.concatenate([[0.0, 0.0], width * np.where(np.arange(k) % 2, -1.0, 1.0), [0.0, 0.0]])
    return np.stack([x, np.zeros_like(x), z], axis=1).astype(np.float32)


def _log_terrain(rec, profile) -> None:
    """The profile extruded across y as a solid (top surface, front and back faces), and
    the profile itself drawn along the front edge."""
    x, z = profile.x, profile.z
    w = TERRAIN_WIDTH / 2
    bottom = float(z.min()) - TERRAIN_DEPTH
    verts, normals, tris = [], [], []

    def quad(corners, normal):
        base = len(verts)
        verts.extend(corners)
        normals.extend([normal] * 4)
        tris.extend([(base, base + 1, base + 2), (base, base + 2, base + 3)])

    for x0, z0, x1, z1 in zip(x[:-1], z[:-1], x[1:], z[1:]):
        length = float(np.hypot(x1 - x0, z1 - z0))
        if length == 0.0:
            continue
        quad([(x0, -w, z0), (x1, -w, z1), (x1, w, z1), (x0, w, z0)], (-(z1 - z0) / length, 0.0, (x1 - x0) / length))
        if x1 > x0:  # not a vertical wall: front and back faces down to the bottom
            quad([(x0, -w, bottom), (x1, -w, bottom), (x1, -w, z1), (x0, -w, z0)], (0.0, -1.0, 0.0))
            quad([(x1, w, bottom), (x0, w, bottom), (x0, w, z0), (x1, w, z1)], (0.0, 1.0, 0.0))
    _static(rec, TERRAIN, rr.Mesh3D(vertex_positions=np.array(verts, dtype=np.float32),
                                    vertex_normals=np.array(normals, dtype=np.float32),
                                    triangle_indices=np.array(tris, dtype=np.uint32), albedo_factor=ROAD_COLOR))
    edge = np.stack([x, np.full_like(x, -w - 1e-3), z], axis=1).astype(np.float32)
    _static(rec, TERRAIN_EDGE, rr.LineStrips3D([edge], colors=[ROAD_EDGE_COLOR],
                                               radii=[rr.components.Radius.ui_points(1.5)]))


# --- The report -----------------------------------------------------------------------------
def _fmt(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return "nan" if np.isnan(value) else f"{float(value):.6g}"
    return "–" if value is None else str(value)


def report_markdown(result) -> str:
    """The report panel (markdown): verdict, findings, scenario, parameters, metrics,
    contact, provenance. Nothing in it depends on when the run was made."""
    cmp_, s, p = result.comparison, result.scenario, result.params
    units = p.units()
    lines = [
        f"# {result.vehicle} · {s.name} · verdict **{cmp_.verdict}**",
        "",
        f"Integrator **{result.integrator}**, timestep **{_fmt(result.timestep)} s**, {result.t.size} samples over "
        f"{_fmt(s.duration)} s. Tolerance: NRMSE of every displacement ≤ {_fmt(100 * cmp_.tolerance)} %; "
        f"worst displacement: `{cmp_.worst_displacement}`. Plots: every sample; 3D scene: {_fmt(SCENE_RATE_HZ)} Hz "
        f"and every landing and lift-off.",
        "",
        "## Findings",
        *[f"- {f}" for f in cmp_.findings],
        "",
        "## Scenario",
        "| option | value |",
        "|---|---|",
        f"| name | {s.name} ({s.kind}) |",
        f"| duration | {_fmt(s.duration)} s |",
        *[f"| {k} | {_fmt(v)} |" for k, v in s.options.items()],
    ]
    if s.profile is not None:
        lines.append(f"| terrain | {s.profile.name} ({s.representation}) |")
    lines += ["", "## Parameters", "| parameter | value | unit |", "|---|---|---|"]
    lines += [f"| {k} | {_fmt(v)} | {units.get(k, '')} |" for k, v in p.to_dict().items()]
    lines += ["", "## Metrics (engine − reference)",
              "| channel | unit | max abs error | RMS error | NRMSE % | peak engine | peak reference | Δt peak [s] |",
              "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {name} | {m.unit} | {_fmt(m.max_abs_error)} | {_fmt(m.rms_error)} | {_fmt(100 * m.nrmse)} | "
              f"{_fmt(m.peak_engine)} | {_fmt(m.peak_reference)} | {_fmt(m.peak_time_difference)} |"
              for name, m in cmp_.channels.items()]
    budget = getattr(cmp_, "budget", None) or {}
    if budget:
        causes = list(dict.fromkeys(c for parts in budget.values() for c in parts))
        lines += ["", "## Error budget (NRMSE % by cause)", "| displacement | " + " | ".join(causes) + " |",
                  "|---|" + "---|" * len(causes)]
        lines += [f"| {name} | " + " | ".join(_fmt(100 * parts.get(c, float("nan"))) for c in causes) + " |"
                  for name, parts in budget.items()]
    lines += ["", "## Contact", "| | |", "|---|---|"]
    lines += [f"| {k.replace('_', ' ')} | {_fmt(v)} |" for k, v in cmp_.contact.to_dict().items()]
    lines.append(f"| linear model valid | {_fmt(cmp_.linear_valid)} |")
    if result.engine.warnings:
        lines += ["", "## MuJoCo warnings", *[f"- {k}: {v}" for k, v in sorted(result.engine.warnings.items())]]
    lines += ["", "## Provenance", "| | |", "|---|---|"]
    lines += [f"| {k} | `{_fmt(v)}` |" for k, v in result.provenance.items()]
    return "\n".join(lines) + "\n"

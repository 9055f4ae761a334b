"""Every constant of a recording: application id, timelines, entity paths, colours, widths and
drawing sizes (the modules beside this one use them, tests and users select by them)."""

from __future__ import annotations

from qc_mujoco.sim.records import TERRAIN_WIDTH

APPLICATION_ID = "qc-mujoco"

TIME, STEP = "sim_time", "step"  # timelines: simulated time (a duration), the integration step (a sequence)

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
REFERENCE_AIRBORNE = "world/car/tyre/reference_airborne"  # label during the exact reference's flights
# Each spring a unit zig-zag, moved to its lower end and stretched to its upper one.
SPRINGS = {name: f"world/car/springs/{name}" for name in ("seat", "suspension", "tyre")}
CONTACT = "world/car/contact"  # the road's force on the tyre, from the contact point
REPORT = "report"

# Time series: one entity per channel, PLOTS/<channel>, one named series per instance (series.py).
PLOTS = "plots"
ROAD_INPUT = "road_input"  # PLOTS/road_input: the road given to the reference, the engine's tread
TYRE_LOAD = "tyre_load"  # PLOTS/tyre_load: the reference's tyre load, the engine's contact force
AIRBORNE_PLOT = "airborne"  # PLOTS/airborne: reference, engine; 1 while airborne, 0 on the road
SCALARS = "Scalars:scalars"  # the component (column) that holds every series' values
ENGINE, REFERENCE, ERROR = "engine", "reference", "error"  # the series of a channel
ROAD_FIELD, TREAD_FIELD = "road", "tread"  # the series of PLOTS/road_input
# The series of each entity in instance order: the reference first, so that the engine is drawn over it.
CHANNEL_SERIES = (REFERENCE, ENGINE, ERROR)
ROAD_INPUT_SERIES = (ROAD_FIELD, TREAD_FIELD)
TYRE_LOAD_SERIES = AIRBORNE_SERIES = (REFERENCE, ENGINE)


def plot_path(channel: str) -> str:
    return f"{PLOTS}/{channel}"


# --- Colours (RGBA) and line widths -----------------------------------------------------
ENGINE_COLOR = (31, 119, 180, 255)  # MuJoCo, on every plot
REFERENCE_COLOR = (255, 127, 14, 255)  # the linear reference, on every plot
ERROR_COLOR = (214, 39, 40, 255)
REFERENCE_WIDTH, ENGINE_WIDTH = 3.0, 1.5  # the reference wide underneath, the engine on top
ROAD_COLOR, ROAD_EDGE_COLOR = (110, 110, 116, 255), (230, 230, 230, 255)
SEAT_COLOR, BODY_COLOR = (51, 115, 204, 255), (204, 77, 64, 255)  # the MJCF materials
TYRE_COLOR, TYRE_AIRBORNE_COLOR = (38, 38, 38, 255), (230, 30, 30, 255)
HUB_COLOR, CARRIAGE_COLOR = (179, 179, 184, 255), (140, 140, 140, 255)
SPRING_COLORS = {"seat": (77, 179, 255, 255), "suspension": (255, 204, 51, 255), "tyre": (77, 255, 102, 255)}
FORCE_COLOR, AIRBORNE_COLOR = (255, 140, 0, 255), (230, 30, 30, 255)
REFERENCE_AIRBORNE_COLOR = REFERENCE_COLOR
# Each series' line (colour, width), logged with its entity so that any view draws it so.
SERIES_STYLE = {
    REFERENCE: (REFERENCE_COLOR, REFERENCE_WIDTH), ROAD_FIELD: (REFERENCE_COLOR, REFERENCE_WIDTH),
    ENGINE: (ENGINE_COLOR, ENGINE_WIDTH), TREAD_FIELD: (ENGINE_COLOR, ENGINE_WIDTH),
    ERROR: (ERROR_COLOR, ENGINE_WIDTH),
}

# --- Geometry [m] drawn only (the rest is sim.model.layout's): an axle out of the tyre on the
# viewer's side (-y) to the springs' line, so the tyre does not hide them, and the arrow.
AXLE_HALF_LENGTH, AXLE_RADIUS, CONTACT_Y = 0.3, 0.025, -0.2
SPRING_COILS, SPRING_WIDTH = 6, 0.04  # zig-zags, their half width
SPRING_LINE_POINTS = 2.0  # line width in UI points: unaffected by the spring's stretch
FORCE_SCALE, FORCE_ARROW_RADIUS = 1e-4, 0.012  # m per N: the static load of ~3 kN is a 0.3 m arrow
AIRBORNE_LABEL, AIRBORNE_AT = "AIRBORNE", (0.5, -0.3, 0.0)  # position from the tyre centre: beside it
REFERENCE_AIRBORNE_LABEL, REFERENCE_AIRBORNE_AT = "REFERENCE AIRBORNE", (0.5, -0.3, -0.12)  # below it
CAMERA_OFFSET, CAMERA_TARGET_Z = (0.9, -2.6, 1.0), 0.5  # eye from the tread centre; look-at height
TERRAIN_DEPTH = 0.3  # drawn below the profile's lowest point
ROAD_PLATE_HALF = (1.0, TERRAIN_WIDTH / 2, 0.05)

# The 3D scene's rate (plus every landing and lift-off): above a screen's 60 Hz; ~30 bytes a row
# per moving part (measured for 10 s: 1.0 MB at 200 Hz, 0.5 at 100 Hz). The plots keep every sample.
SCENE_RATE_HZ = 100.0

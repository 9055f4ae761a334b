"""The 3D scene of a recording (z up, metres, the MJCF's layout): terrain or the road plate; the
car, its springs as zig-zags, the road's force as an arrow, "AIRBORNE" (a red tyre) and "REFERENCE
AIRBORNE" labels during flights. Shapes are static; their motion columns at :func:`scene_rows`.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from qc_mujoco.sim.records import CARRIAGE_START, TERRAIN_WIDTH, Layout
from qc_mujoco.recording.entities import (
    AIRBORNE, AIRBORNE_AT, AIRBORNE_COLOR, AIRBORNE_LABEL, AXLE_HALF_LENGTH, AXLE_RADIUS, BODY, BODY_COLOR, CAR,
    CARRIAGE, CARRIAGE_COLOR, CONTACT, CONTACT_Y, FORCE_ARROW_RADIUS, FORCE_COLOR, FORCE_SCALE, HUB, HUB_COLOR,
    REFERENCE_AIRBORNE, REFERENCE_AIRBORNE_AT, REFERENCE_AIRBORNE_COLOR, REFERENCE_AIRBORNE_LABEL, ROAD, ROAD_COLOR,
    ROAD_EDGE_COLOR, ROAD_PLATE_HALF, SCENE_RATE_HZ, SEAT, SEAT_COLOR, SPRING_COILS, SPRING_COLORS, SPRING_LINE_POINTS,
    SPRING_WIDTH, SPRINGS, TERRAIN, TERRAIN_DEPTH, TERRAIN_EDGE, TYRE, TYRE_AIRBORNE_COLOR, TYRE_COLOR, WORLD)
from qc_mujoco.recording.series import changes, indexes, on_road, reference_airborne, reference_flights

__all__ = ["layout_of", "log_scene", "nearest_on_profile", "scene_rows", "zigzag"]


def scene_rows(result) -> np.ndarray:
    """Sample indices at SCENE_RATE_HZ, where the contact or the flight state changes, and the last."""
    n = result.t.size
    stride = max(1, int(round(1.0 / (SCENE_RATE_HZ * result.timestep))))
    switches = [changes(np.asarray(result.engine.in_contact, dtype=bool)), changes(on_road(result))]
    return np.unique(np.concatenate([np.arange(0, n, stride), *switches, [n - 1]]))


def _send(rec, path, idx, *columns) -> None:
    rec.send_columns(path, indexes=idx, columns=[c for group in columns for c in group], strict=True)


def _static(rec, path, *archetypes) -> None:
    rec.log(path, *archetypes, static=True, strict=True)


def _vec3(x, y, z, n) -> np.ndarray:
    out = np.empty((n, 3), dtype=np.float32)
    out[:, 0], out[:, 1], out[:, 2] = x, y, z
    return out


def layout_of(result) -> Layout:
    """The car's parts at rest in ``result``'s model (compiled: MuJoCo is imported here, not above,
    so that a writer given the layout imports none)."""
    from qc_mujoco.sim import model

    return model.layout(result.vehicle, result.params)


def log_scene(rec, result, lay: Layout | None = None) -> None:
    """The scene of ``result``; ``lay``: its :func:`layout_of` (None: computed here)."""
    t = np.asarray(result.t, dtype=np.float64)
    eng, radius = result.engine, result.params.wheel_radius
    lay = layout_of(result) if lay is None else lay
    rows = scene_rows(result)
    n = rows.size
    idx = indexes(t[rows], rows)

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
    strip = zigzag(SPRING_COILS, SPRING_WIDTH)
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
    # The tyre's colour and the airborne labels change only where a flight begins or ends.
    graded = on_road(result)[rows]
    change = changes(graded, first=True)
    colors = np.where(graded[change, None], np.uint8(TYRE_COLOR), np.uint8(TYRE_AIRBORNE_COLOR)).astype(np.uint8)
    _send(rec, TYRE, indexes(t[rows[change]], rows[change]), rr.Cylinders3D.columns(colors=colors))
    _log_label(rec, AIRBORNE, AIRBORNE_COLOR, AIRBORNE_AT, AIRBORNE_LABEL, t, rows, ~graded)
    flights = reference_flights(result)
    if flights is not None:
        air = reference_airborne(flights, t[rows])
        _log_label(rec, REFERENCE_AIRBORNE, REFERENCE_AIRBORNE_COLOR, REFERENCE_AIRBORNE_AT,
                   REFERENCE_AIRBORNE_LABEL, t, rows, air)


def _log_label(rec, path, color, at, label, t, rows, air) -> None:
    """``label`` at ``at`` from the tyre centre while ``air`` (at the scene's samples ``rows``)."""
    change = changes(air, first=True)
    m = int(air[change].sum())
    _static(rec, path, rr.Points3D.from_fields(colors=[color], radii=[0.02], show_labels=True))
    _send(rec, path, indexes(t[rows[change]], rows[change]),
          rr.Points3D.columns(positions=np.tile(np.float32(at), (m, 1)),
                              labels=[label] * m).partition(air[change].astype(np.int64)))


def _contact(result, rows, tyre_z):
    """Contact point (n, 3) in the carriage frame, the road's upward force [N] (n,), whether touching."""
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
    px, pz = nearest_on_profile(result.scenario.profile, cx[touching], tyre_z[touching], p.wheel_radius)
    contact[touching, 0], contact[touching, 2] = px - cx[touching], pz  # only drawn where touching
    return contact, np.asarray(eng.contact_force, dtype=np.float64)[rows], touching


def nearest_on_profile(profile, qx: np.ndarray, qz: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """The points (x, z) of the polyline nearest (qx, qz) (n,), of segments within ``reach`` [m]."""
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


def zigzag(coils: int, width: float) -> np.ndarray:
    """A spring's centre line (k, 3) from (0, 0, 0) to (0, 0, 1), ``coils`` zig-zags ``width`` wide."""
    k = 2 * coils
    z = np.concatenate([[0.0, 0.1], 0.1 + 0.8 * (np.arange(k) + 0.5) / k, [0.9, 1.0]])
    x = np.concatenate([[0.0, 0.0], width * np.where(np.arange(k) % 2, -1.0, 1.0), [0.0, 0.0]])
    return np.stack([x, np.zeros_like(x), z], axis=1).astype(np.float32)


def _log_terrain(rec, profile) -> None:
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

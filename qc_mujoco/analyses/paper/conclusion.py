"""The paper's conclusion, "the ride in the EV was slightly harsher than in the ICE; but it was
still within the recommended comfortable range", checked three ways with numbers: the seat's Bode
peak, ISO 2631-1 a_w on the ISO roads, and where the resonances lie among the paper's bands."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.bode import SLIGHT_DB, BodeChecks, paper_band
from qc_mujoco.analyses.paper.constants import DerivedConstants
from qc_mujoco.analyses.paper.roads import RoadCase
from qc_mujoco.fileio.jsonable import json_field
from qc_mujoco.standards import iso2631

SLIGHT_RATIO = 10.0 ** (SLIGHT_DB / 20.0)  # "slightly" harsher as an a_w ratio: at most 1 dB
NOT_UNCOMFORTABLE_BELOW = iso2631.COMFORT_BANDS[0][1]  # [m/s^2]: Annex C's first band


class RoadKey(NamedTuple):
    """One road of the grid, speed [m/s] (a list in JSON)."""

    road_class: str
    speed: float


class EvReaction(NamedTuple):
    """The EV on one road: a_w [m/s^2] (MuJoCo) and its Annex C reaction phrases."""

    road: RoadKey
    a_w: float
    reaction: tuple


@dataclass(frozen=True)
class AwRatios:
    """EV a_w / ICE a_w [-] per road with both cars, sorted: reference, MuJoCo, linear (nan: none)."""

    reference: np.ndarray
    engine: np.ndarray
    linear: np.ndarray = json_field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True)
class Conclusion:
    """Bode: the seat's peaks [dB, Hz], harsher when 0 < EV - ICE <= SLIGHT_DB. ISO 2631-1: harsher
    when all a_w ratios lie in (1, SLIGHT_RATIO], from MuJoCo, the reference, and the reference on
    the linear_roads (the linear model valid for both cars); passing_roads: both cars' runs pass.
    comfortable_iso2631: the EV's a_w below NOT_UNCOMFORTABLE_BELOW on every road."""

    bode_peak_db: dict
    bode_peak_hz: dict
    bode_peak_diff_db: float
    harsher_bode: bool
    a_w_ratio_ev_over_ice: AwRatios
    harsher_iso2631: bool
    linear_roads: tuple
    a_w_ratio_ev_over_ice_reference_linear: np.ndarray
    harsher_iso2631_reference_linear: bool
    body_mode_hz: dict
    paper_band_of_peak: dict
    paper_band_of_body_mode: dict
    comfortable_paper_bands: bool
    ev_reactions: tuple
    ev_roads_not_uncomfortable: tuple
    comfortable_iso2631: bool
    harsher_iso2631_reference: bool = False
    passing_roads: tuple = ()


def slightly_harsher(ratios) -> bool:
    """Every ratio [-] in (1, SLIGHT_RATIO]; False for none."""
    r = np.asarray(ratios, dtype=float)
    return bool(r.size and np.all((r > 1.0) & (r <= SLIGHT_RATIO)))


def road_pairs(roads: Sequence[RoadCase]) -> list[tuple[RoadKey, dict]]:
    """(RoadKey, vehicle -> RoadCase) for each road that has every car, sorted by road."""
    pairs: dict = {}
    for case in roads:
        pairs.setdefault(RoadKey(case.road_class, case.speed), {})[case.vehicle] = case
    return [(key, both) for key, both in sorted(pairs.items()) if set(both) == set(VEHICLES)]


def conclusion_checks(checks: BodeChecks, constants: DerivedConstants,
                      roads: Sequence[RoadCase]) -> Conclusion:
    v, ratios = checks.vehicles, {"reference": [], "engine": [], "linear": []}
    peak_diff = v["ev"].peak_db - v["ice"].peak_db
    linear_roads, ref_linear, ev_reactions, passing = [], [], [], []
    for key, both in road_pairs(roads):
        for source in ratios:
            ev, ice = getattr(both["ev"], source), getattr(both["ice"], source)
            ratios[source].append(math.nan if ev is None or ice is None else ev.a_w / ice.a_w)
        if all(both[n].verdict == "pass" for n in VEHICLES):
            passing.append(key)
        if all(both[n].linear_valid for n in VEHICLES):
            linear_roads.append(key)
            ref_linear.append(ratios["reference"][-1])
        ev_reactions.append(EvReaction(key, both["ev"].engine.a_w, both["ev"].engine.reaction))
    body_mode = {n: next(m for m in constants.modes[n] if m.label == "body").freq_hz for n in VEHICLES}
    comfortable_roads = tuple(r.road for r in ev_reactions if r.a_w < NOT_UNCOMFORTABLE_BELOW)
    return Conclusion(
        bode_peak_db={n: v[n].peak_db for n in VEHICLES}, bode_peak_hz={n: v[n].peak_hz for n in VEHICLES},
        bode_peak_diff_db=peak_diff, harsher_bode=bool(0.0 < peak_diff <= SLIGHT_DB),
        a_w_ratio_ev_over_ice=AwRatios(**{k: np.array(r) for k, r in ratios.items()}),
        harsher_iso2631=slightly_harsher(ratios["engine"]),
        linear_roads=tuple(linear_roads), a_w_ratio_ev_over_ice_reference_linear=np.array(ref_linear),
        harsher_iso2631_reference_linear=slightly_harsher(ref_linear), body_mode_hz=body_mode,
        paper_band_of_peak={n: paper_band(v[n].peak_hz) for n in VEHICLES},
        paper_band_of_body_mode={n: paper_band(body_mode[n]) for n in VEHICLES},
        comfortable_paper_bands=all(paper_band(v[n].peak_hz) == "comfortable" for n in VEHICLES),
        ev_reactions=tuple(ev_reactions), ev_roads_not_uncomfortable=comfortable_roads,
        comfortable_iso2631=bool(ev_reactions) and len(comfortable_roads) == len(ev_reactions),
        harsher_iso2631_reference=slightly_harsher(ratios["reference"]), passing_roads=tuple(passing),
    )

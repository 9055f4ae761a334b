"""QuarterCarParams validation, the Table 2 presets and the paper's derived constants."""

import dataclasses
import math

import pytest

from linear_ref import (
    EV, FIELD_UNITS, GRAVITY, ICE, PRESETS, ParameterError, QuarterCarParams, UnknownNameError,
    coil_spring_rate, paper_eq4_damping, sprung_damping_from_table,
)

# Table 2 of the paper, typed in again here so that a typo in params.py cannot hide.
TABLE2 = {
    "ice": dict(m_seat=90, m_body=110, m_wheel=40, c_susp=2969, c_seat=8372, k_tyre=125_000,
                k_susp=44_070, k_seat=176_280),
    "ev": dict(m_seat=90, m_body=130, m_wheel=80, c_susp=2969, c_seat=8372, k_tyre=125_000,
               k_susp=44_071, k_seat=176_280),
}
POSITIVE = ("m_seat", "m_body", "m_wheel", "k_seat", "k_susp", "k_tyre", "wheel_radius")
DAMPINGS = ("c_seat", "c_susp", "c_tyre")


@pytest.mark.parametrize("name", ["ice", "ev"])
def test_presets_match_table2(name):
    params = PRESETS[name]
    for field, value in TABLE2[name].items():
        assert getattr(params, field) == value, field
    assert params.c_tyre == 0.0  # the paper has no tyre damping


def test_wheel_radius_assumptions():
    # Not in the paper: 155/70 R14 (ICE) and a 17-inch wheel (EV), loaded radii.
    assert (ICE.wheel_radius, EV.wheel_radius) == (0.29, 0.31)


def test_coil_spring_formula_reproduces_table2():
    # Eqs 1-3 with the paper's d = 14 mm, r = 60 mm, n = 5, G = 79.3 GPa.
    rate = coil_spring_rate(0.014, 0.060, 5, 79.3e9)
    assert rate == pytest.approx(79.3e9 * 0.014**4 / (64 * 5 * 0.060**3), rel=1e-12)  # closed form
    assert rate == pytest.approx(44_070, rel=1e-3)  # the brief's 0.1%: the paper rounds to 44,070


@pytest.mark.parametrize("arg", ["wire_diameter", "coil_radius", "n_coils", "shear_modulus"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_coil_spring_rejects_bad_input(arg, bad):
    kwargs = dict(wire_diameter=0.014, coil_radius=0.060, n_coils=5, shear_modulus=79.3e9)
    kwargs[arg] = bad
    with pytest.raises(ParameterError, match=f"{arg} must be a finite number > 0, got"):
        coil_spring_rate(**kwargs)


def test_eq4_misprint_documented_values():
    # The printed eq 4 gives ~1557 N s/m (paper-notes); Table 2's 2969 is sqrt(Ks (Ms + Mds)).
    assert paper_eq4_damping(44_070, 110) == pytest.approx(1557, abs=1)  # 1556.9 rounded
    assert sprung_damping_from_table(44_070, 110, 90) == pytest.approx(ICE.c_susp, abs=0.5)  # 2968.8


def test_derived_quantities_closed_form():
    assert ICE.total_mass == 240.0
    assert ICE.static_tyre_load == pytest.approx(240.0 * 9.81, rel=1e-15)
    assert GRAVITY == 9.81
    defl = ICE.static_deflections
    assert defl["seat"] == pytest.approx(90 * 9.81 / 176_280, rel=1e-15)
    assert defl["susp"] == pytest.approx(200 * 9.81 / 44_070, rel=1e-15)
    assert defl["tyre"] == pytest.approx(240 * 9.81 / 125_000, rel=1e-15)


def test_fields_units_dict_and_floats():
    names = QuarterCarParams.field_names()
    assert names == ("m_seat", "m_body", "m_wheel", "k_seat", "k_susp", "k_tyre",
                     "c_seat", "c_susp", "c_tyre", "wheel_radius",
                     "bump_clearance", "rebound_clearance", "k_stop")
    assert tuple(FIELD_UNITS) == names
    assert FIELD_UNITS["c_susp"] == "N s/m"
    params = QuarterCarParams(90, 110, 40, 176280, 44070, 125000, 8372, 2969)  # ints in
    assert all(type(value) is float for value in params.to_dict().values())
    assert params == ICE
    assert list(ICE.to_dict()) == list(names)


def test_frozen_and_replace():
    with pytest.raises(dataclasses.FrozenInstanceError):
        ICE.m_body = 1.0
    heavier = ICE.replace(m_wheel=80.0)
    assert heavier.m_wheel == 80.0 and ICE.m_wheel == 40.0
    with pytest.raises(ParameterError, match="m_wheel must be a finite number > 0 kg, got -3.0"):
        ICE.replace(m_wheel=-3.0)


def test_replace_unknown_field_lists_valid_names():
    with pytest.raises(ParameterError, match=r"unknown parameter 'm_sprung'; available: m_seat, m_body, .*"
                                              r"wheel_radius") as info:
        ICE.replace(m_sprung=1.0)
    assert isinstance(info.value, UnknownNameError)


def test_exact_error_message():
    with pytest.raises(ParameterError) as info:
        ICE.replace(m_wheel=-3.0)
    assert str(info.value) == "m_wheel must be a finite number > 0 kg, got -3.0"


@pytest.mark.parametrize("field", POSITIVE + DAMPINGS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -1.0, "90", None, True],
                         ids=["nan", "inf", "-inf", "negative", "string", "none", "bool"])
def test_bad_values_raise(field, bad):
    allowed = ">= 0" if field in DAMPINGS else "> 0"
    unit = FIELD_UNITS[field]
    with pytest.raises(ParameterError, match=f"^{field} must be a finite number {allowed} {unit}, got "):
        ICE.replace(**{field: bad})


@pytest.mark.parametrize("field", POSITIVE)
def test_zero_rejected_where_positive_required(field):
    with pytest.raises(ParameterError, match=f"{field} must be a finite number > 0 .*, got 0.0"):
        ICE.replace(**{field: 0.0})


@pytest.mark.parametrize("field", DAMPINGS)
def test_zero_damping_allowed(field):
    assert getattr(ICE.replace(**{field: 0}), field) == 0.0


def test_parameter_error_is_value_error():
    assert issubclass(ParameterError, ValueError)


def test_stops_default_off_and_checked():
    assert not ICE.has_stops and not EV.has_stops  # the paper has no stops
    assert ICE.bump_clearance == math.inf and ICE.k_stop == 0.0
    with_stop = ICE.replace(bump_clearance=0.05, k_stop=2e5)
    assert with_stop.has_stops and with_stop.rebound_clearance == math.inf
    with pytest.raises(ParameterError, match=r"needs k_stop > 0"):
        ICE.replace(rebound_clearance=0.08)
    with pytest.raises(ParameterError, match=r"bump_clearance must be a number > 0 m \(inf: no stop\), got -0.01"):
        ICE.replace(bump_clearance=-0.01, k_stop=1e5)
    with pytest.raises(ParameterError, match=r"rebound_clearance .* got nan"):
        ICE.replace(rebound_clearance=math.nan, k_stop=1e5)
    with pytest.raises(ParameterError, match=r"k_stop must be a finite number >= 0 N/m, got inf"):
        ICE.replace(k_stop=math.inf)

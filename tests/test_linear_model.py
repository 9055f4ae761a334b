"""State-space models, frequency responses and modes against independent references."""

import numpy as np
import pytest
import scipy.linalg

from linear_ref import (
    EV, ICE, INPUT_NAMES, OUTPUT_NAMES, PAPER_OUTPUT_NAMES, ParameterError, STATE_NAMES,
    UnknownNameError, final_values, frequency_response, modes, modes_from_eigenvalues, paper_state_space,
    state_space, transfer_matrix,
)

# Tyre damping is zero in the paper; a nonzero value exercises the road-velocity path.
DAMPED_TYRE = ICE.replace(c_tyre=150.0)  # [N s/m] a typical radial-tyre order of magnitude
CASES = {"ice": ICE, "ev": EV, "ice_tyre_damping": DAMPED_TYRE}
FREQS = np.geomspace(0.01, 200.0, 400)  # [Hz] far below the body mode to far above wheel hop


def _matrices(p):
    """M, C, K of the equations of motion in paper-notes.md, typed out independently."""
    m = np.diag([p.m_seat, p.m_body, p.m_wheel])
    c = np.array([[p.c_seat, -p.c_seat, 0], [-p.c_seat, p.c_seat + p.c_susp, -p.c_susp],
                  [0, -p.c_susp, p.c_susp + p.c_tyre]])
    k = np.array([[p.k_seat, -p.k_seat, 0], [-p.k_seat, p.k_seat + p.k_susp, -p.k_susp],
                  [0, -p.k_susp, p.k_susp + p.k_tyre]])
    return m, c, k


def _dynamic_stiffness_response(p, freqs, forcing):
    """Displacement phasors Z (F x 3) of (-w^2 M + j w C + K) Z = forcing(w) (F x 3)."""
    m, c, k = _matrices(p)
    w = 2 * np.pi * freqs
    return np.array([np.linalg.solve(-wi**2 * m + 1j * wi * c + k, f) for wi, f in zip(w, forcing)])


@pytest.mark.parametrize("name", CASES)
def test_road_frequency_response_vs_dynamic_stiffness(name):
    p = CASES[name]
    w = 2 * np.pi * FREQS
    road_force = np.zeros((FREQS.size, 3), complex)
    road_force[:, 2] = p.k_tyre + 1j * w * p.c_tyre  # tyre spring and damper, per m of road
    z = _dynamic_stiffness_response(p, FREQS, road_force)
    expected = {
        "seat_disp": z[:, 0], "body_disp": z[:, 1], "wheel_disp": z[:, 2],
        "seat_vel": 1j * w * z[:, 0], "wheel_acc": -w**2 * z[:, 2],
        "seat_defl": z[:, 0] - z[:, 1], "susp_defl": z[:, 1] - z[:, 2], "tyre_defl": z[:, 2] - 1,
        "tyre_force": (p.k_tyre + 1j * w * p.c_tyre) * (1 - z[:, 2]),
    }
    fr = frequency_response(p, FREQS)
    for output, values in expected.items():
        # Two well-conditioned 3x3 / 6x6 solves: agreement to ~1e-12 relative to the output's
        # largest gain; 1e-9 leaves room for the condition number of K - w^2 M near resonance.
        np.testing.assert_allclose(fr[output], values, rtol=0, atol=1e-9 * np.abs(values).max(),
                                   err_msg=output)


@pytest.mark.parametrize("mass", range(3), ids=["seat", "body", "wheel"])
def test_force_frequency_response_vs_dynamic_stiffness(mass):
    forcing = np.zeros((FREQS.size, 3), complex)
    forcing[:, mass] = 1.0  # 1 N on that mass
    z = _dynamic_stiffness_response(DAMPED_TYRE, FREQS, forcing)
    fr = frequency_response(DAMPED_TYRE, FREQS, input=f"{('seat', 'body', 'wheel')[mass]}_force")
    for i, output in enumerate(("seat_disp", "body_disp", "wheel_disp")):
        np.testing.assert_allclose(fr[output], z[:, i], rtol=0, atol=1e-9 * np.abs(z[:, i]).max())  # as above


@pytest.mark.parametrize("name", CASES)
def test_unit_dc_gain_from_road(name):
    fr = frequency_response(CASES[name], [0.0])
    # At 0 Hz every mass follows the road exactly: A^-1 B is exact to rounding (~1e-15).
    for output in ("seat_disp", "body_disp", "wheel_disp"):
        assert fr[output][0] == pytest.approx(1.0, abs=1e-12)
    for output in ("seat_vel", "body_acc", "seat_defl", "susp_defl", "tyre_defl"):
        assert abs(fr[output][0]) < 1e-12
    assert abs(fr["tyre_force"][0]) < 1e-12 * CASES[name].k_tyre


def _static_compression(p, mass):
    """Displacements per newton of a static force on ``mass``: springs in series below it."""
    tyre, susp, seat = 1 / p.k_tyre, 1 / p.k_susp, 1 / p.k_seat
    return {0: (seat + susp + tyre, susp + tyre, tyre),
            1: (susp + tyre, susp + tyre, tyre),
            2: (tyre, tyre, tyre)}[mass]


@pytest.mark.parametrize("mass", range(3), ids=["seat", "body", "wheel"])
def test_static_deflection_from_force_dc_gain(mass):
    fr = frequency_response(ICE, [0.0], input=f"{('seat', 'body', 'wheel')[mass]}_force")
    for output, expected in zip(("seat_disp", "body_disp", "wheel_disp"), _static_compression(ICE, mass)):
        assert fr[output][0].real == pytest.approx(expected, rel=1e-12)  # rounding only


def test_gravity_dc_matches_static_deflections():
    # Weights m g on every mass, downward, through the forces: the displacements are minus the
    # static spring compressions summed from the road up (params.static_deflections).
    weights = {0: -ICE.m_seat * 9.81, 1: -ICE.m_body * 9.81, 2: -ICE.m_wheel * 9.81}
    disp = np.zeros(3)
    for mass, force in weights.items():
        fr = frequency_response(ICE, [0.0], input=f"{('seat', 'body', 'wheel')[mass]}_force")
        disp += force * np.array([fr[n][0].real for n in ("seat_disp", "body_disp", "wheel_disp")])
    d = ICE.static_deflections
    expected = -np.array([d["seat"] + d["susp"] + d["tyre"], d["susp"] + d["tyre"], d["tyre"]])
    np.testing.assert_allclose(disp, expected, rtol=1e-12)  # rounding only


@pytest.mark.parametrize("name", CASES)
def test_paper_state_space_has_same_transfer_functions(name):
    p = CASES[name]
    ours, paper = state_space(p), paper_state_space(p)
    s = 2j * np.pi * FREQS
    h, hp = transfer_matrix(ours, s), transfer_matrix(paper, s)
    rows = [OUTPUT_NAMES.index(n) for n in PAPER_OUTPUT_NAMES]
    road = h[:, rows, 0] + s[:, None] * h[:, rows, 1]  # physical road: road_vel = s road_disp
    paper_road = s[:, None] * hp[:, :, 0]  # the paper's input is the road velocity
    # Different algebra for the same system: 1e-10 relative per frequency. Plus an atol of
    # 1e-12 of each output's largest gain: at 0.01 Hz an acceleration (~w^2 = 4e-3 per m) is
    # the difference of O(k/m ~ 1e3) terms and keeps only ~1e-16 * 1e3 / 4e-3 ~ 1e-10 of
    # relative accuracy in either form (seen: 1.7e-10).
    scale = np.abs(road).max(axis=0)
    excess = np.abs(paper_road - road) / (1e-10 * np.abs(road) + 1e-12 * scale)
    worst = PAPER_OUTPUT_NAMES[np.unravel_index(excess.argmax(), excess.shape)[1]]
    assert excess.max() <= 1, f"worst output {worst}"
    for j, force in enumerate(("seat_force", "body_force", "wheel_force"), start=1):
        col = INPUT_NAMES.index(force)
        np.testing.assert_allclose(hp[:, :, j], h[:, rows, col], rtol=1e-10,
                                   atol=1e-14 * np.abs(h[:, rows, col]).max(), err_msg=force)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(paper.A)),
                               np.sort_complex(np.linalg.eigvals(ours.A)), rtol=1e-10)


def test_state_space_shapes_and_names():
    ss = state_space(ICE)
    assert (ss.A.shape, ss.B.shape, ss.C.shape, ss.D.shape) == ((6, 6), (6, 5), (13, 6), (13, 5))
    assert ss.state_names == STATE_NAMES and ss.output_names[:6] == STATE_NAMES
    assert ss.index("tyre_force") == 12 and ss.index("wheel_force") == 4 and ss.index("seat_vel") == 3
    with pytest.raises(ValueError, match="read-only"):
        ss.A[0, 0] = 1.0


def test_index_errors():
    ss = state_space(ICE)
    with pytest.raises(KeyError, match="unknown state or input or output 'sprung'; available: seat_disp"):
        ss.index("sprung")
    paper = paper_state_space(ICE)
    assert paper.index("body_vel", kind="state") == 2 and paper.index("body_vel", kind="output") == 1
    with pytest.raises(ParameterError, match="'body_vel' is a state and a output at different indices"):
        paper.index("body_vel")
    with pytest.raises(UnknownNameError, match="unknown name kind 'inputs'"):
        ss.index("road_vel", kind="inputs")


def test_frequency_response_interface():
    fr = frequency_response(ICE, [1.0, 1.5])
    assert fr.H.shape == (2, 13) and fr.input == "road_disp"
    np.testing.assert_allclose(fr.magnitude_db("body_disp"), 20 * np.log10(np.abs(fr["body_disp"])))
    np.testing.assert_allclose(fr.phase_deg("body_disp"), np.degrees(np.angle(fr["body_disp"])))
    with pytest.raises(UnknownNameError, match="unknown input 'road'; available: road_disp, road_vel"):
        frequency_response(ICE, [1.0], input="road")
    with pytest.raises(ParameterError, match="freqs_hz must be"):
        frequency_response(ICE, [-1.0])
    with pytest.raises(KeyError, match="unknown output 'seat'"):
        fr["seat"]


def test_phase_is_unwrapped():
    # Road -> wheel acceleration: the phase falls steadily past -180 deg (3 modes, 6 poles).
    fr = frequency_response(ICE, np.linspace(0.1, 100, 4000))
    assert np.all(np.abs(np.diff(fr.phase_deg("seat_disp"))) < 10)  # no 360 deg jumps on this grid
    assert fr.phase_deg("seat_disp")[-1] < -180


def _eigenvalues_from_modes(m):
    """Rebuild the 6 eigenvalues from (omega_n, zeta) of each mode."""
    out = []
    for f, z in zip(m.freqs_hz, m.damping_ratios):
        w = 2 * np.pi * f
        root = np.sqrt(complex(z**2 - 1))  # j sqrt(1 - z^2) when underdamped
        out += [-z * w + w * root, -z * w - w * root]
    return np.sort_complex(np.array(out))


@pytest.mark.parametrize("name", CASES)
def test_modes_reproduce_eigenvalues(name):
    p = CASES[name]
    m = modes(p)
    eig = np.sort_complex(np.linalg.eigvals(state_space(p).A))
    # omega_n and zeta are exact functions of the eigenvalues; rounding only.
    np.testing.assert_allclose(_eigenvalues_from_modes(m), eig, rtol=1e-10)
    np.testing.assert_allclose(np.sort_complex(m.eigenvalues), eig, rtol=1e-12)
    assert np.all(np.diff(m.freqs_hz) > 0)
    np.testing.assert_allclose(m.damped_freqs_hz, np.where(m.damping_ratios < 1,
                               m.freqs_hz * np.sqrt(np.abs(1 - m.damping_ratios**2)), 0), rtol=1e-10)


def test_table2_modes_labels_and_overdamped_seat():
    for p in (ICE, EV):
        m = modes(p)
        # Body bounce lowest, then wheel hop; the stiff, heavily damped seat cushion is
        # overdamped (a real eigenvalue pair), which the pairing rule must handle.
        assert m.labels == ("body", "wheel", "seat")
        assert m.damping_ratios[2] > 1 and m.damped_freqs_hz[2] == 0
        assert np.max(np.abs(m.shapes), axis=1) == pytest.approx(1.0)


def test_undamped_modes_vs_generalised_eigenproblem():
    p = ICE.replace(c_seat=0, c_susp=0, c_tyre=0)
    m_, _, k = _matrices(p)
    omega2, vectors = scipy.linalg.eigh(k, m_)
    m = modes(p)
    np.testing.assert_allclose(m.freqs_hz, np.sqrt(omega2) / (2 * np.pi), rtol=1e-10)  # rounding
    np.testing.assert_allclose(m.damping_ratios, 0, atol=1e-10)
    for i in range(3):  # same shapes, up to scale (undamped shapes are real)
        ref = vectors[:, i] / vectors[np.argmax(np.abs(vectors[:, i])), i]
        np.testing.assert_allclose(m.shapes[i], ref, atol=1e-9)


def test_single_mass_limit():
    # Seat and suspension springs 1e8 x stiffer than the tyre lock the three masses together:
    # one mass M on the tyre, omega = sqrt(kt / M), zeta = ct / (2 sqrt(kt M)). The locked
    # springs perturb it by ~kt/k = 1e-8 relative, so rtol 1e-6.
    stiff = 1e8 * ICE.k_tyre
    p = ICE.replace(k_seat=stiff, k_susp=stiff, c_tyre=500.0)
    m = modes(p)
    total = p.total_mass
    assert m.freqs_hz[0] == pytest.approx(np.sqrt(p.k_tyre / total) / (2 * np.pi), rel=1e-6)
    assert m.damping_ratios[0] == pytest.approx(500.0 / (2 * np.sqrt(p.k_tyre * total)), rel=1e-6)


def test_modes_from_eigenvalues_pairs_overdamped_roots():
    # A 1-DOF system with omega_n = 10 rad/s, zeta = 2: roots -omega (zeta -+ sqrt(zeta^2 - 1)).
    w, z = 10.0, 2.0
    roots = [-w * (z - np.sqrt(z**2 - 1)), -w * (z + np.sqrt(z**2 - 1))]
    under = [-1 + 5j, -1 - 5j]
    m = modes_from_eigenvalues(roots + under)
    assert m.labels == ("mode1", "mode2")
    np.testing.assert_allclose(m.freqs_hz * 2 * np.pi, [np.sqrt(26), 10.0], rtol=1e-14)
    np.testing.assert_allclose(m.damping_ratios, [1 / np.sqrt(26), 2.0], rtol=1e-14)
    assert np.isnan(m.shapes).all()


def test_modes_from_eigenvalues_rejects_unpairable():
    with pytest.raises(ParameterError, match="odd number"):
        modes_from_eigenvalues([-1.0, -2.0, -3.0, -1 + 1j, -1 - 1j])
    with pytest.raises(ParameterError, match="conjugate pairs"):
        modes_from_eigenvalues([-1 + 1j, -1 + 2j])
    with pytest.raises(ParameterError, match="spring_rates must be"):
        modes_from_eigenvalues([-1 + 1j, -1 - 1j], spring_rates=(1.0, 2.0))


def test_final_values_are_the_dc_gains_with_exact_zeros():
    road = final_values(ICE, amplitude=0.1)  # a 0.1 m road step: every mass rises 0.1 m, then rests
    assert road["body_disp"] == pytest.approx(0.1, rel=1e-12) and road["susp_defl"] == 0.0
    assert road["seat_vel"] == 0.0 and road["body_acc"] == 0.0  # exact zeros, not ~1e-14 of rounding
    # A static force on the body sinks it through the suspension and the tyre, in series.
    force = final_values(DAMPED_TYRE, input="body_force", amplitude=-1000.0)
    assert force["body_disp"] == pytest.approx(-1000.0 * (1 / ICE.k_susp + 1 / ICE.k_tyre), rel=1e-9)
    assert force["wheel_disp"] == pytest.approx(-1000.0 / ICE.k_tyre, rel=1e-9) and force["wheel_vel"] == 0.0
    with pytest.raises(UnknownNameError, match="unknown input 'road'"):
        final_values(ICE, input="road")

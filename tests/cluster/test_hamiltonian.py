"""Tests of the Hamiltonian, costate equations, switching logic and terminal functions
([MMG14], Eqs. 18-37, Appendix A)."""

import math

import heyoka as hy
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relorb.cluster.hamiltonian import (
    ConstraintSet,
    ModuleParams,
    costate_rhs,
    eccentricity,
    gravity_jacobian,
    hamiltonian_control_part,
    inclination,
    module_controls,
    module_hamiltonian,
    relative_target,
    rotation_z,
    semi_major_axis,
    smoothed_throttle,
    steering_angles,
    steering_angles_paper,
    switching_functions,
    terminal_metrics,
    terminal_phi,
)
from relorb.constants import G0, J2, MU_EARTH, OMEGA_EARTH, R_EARTH
from relorb.dynamics.forces import j2_acceleration
from relorb.orbit.elements import state_elements_to_cartesian

P = ModuleParams(
    T=0.015,
    C=0.015,
    D=0.030,
    c=70 * G0,
    kd=1.137e-13 * 2.2 * 0.11 * 1e3,
    mu=MU_EARTH,
    re=R_EARTH,
    j2=J2,
    omega=OMEGA_EARTH,
    qs=300.0,
    qg=100.0,
)
Y = np.array([3.47e6, 3.76e6, 4.73e6, -6.556e3, 2.357e3, 2.969e3, 6.0])
LAM = np.array([1.3e-3, -8.0e-4, 9.9e-3, -4.7, 2.9, 5.2, 30.0])


@pytest.fixture(scope="module")
def symbolic():
    ys = hy.make_vars(*[f"y{i}" for i in range(7)])
    ls = hy.make_vars(*[f"l{i}" for i in range(7)])
    sg, gm, ux, uy, uz = hy.make_vars("sg", "gm", "ux", "uy", "uz")
    H = module_hamiltonian(ys, ls, sg, gm, (ux, uy, uz), P)
    analytic = costate_rhs(ys, ls, sg, (ux, uy, uz), P)
    auto = [-hy.diff(H, v) for v in ys]
    cf = hy.cfunc(list(analytic) + auto, list(ys) + list(ls) + [sg, gm, ux, uy, uz])
    return cf


def test_gravity_jacobian_vs_central_differences():
    h = 1.0
    G = np.array(gravity_jacobian(*Y[:3], MU_EARTH, R_EARTH, J2))
    fd = np.array(
        [
            (np.array(j2_acceleration(*(Y[:3] + h * e))) - np.array(j2_acceleration(*(Y[:3] - h * e))))
            / (2 * h)
            for e in np.eye(3)
        ]
    ).T
    assert np.max(np.abs(G - fd)) < 1e-8 * np.max(np.abs(G))
    np.testing.assert_allclose(G, G.T, rtol=1e-12)


@pytest.mark.parametrize("sigma,gamma", [(1.0, 0.0), (0.37, 0.6), (0.0, 1.0)])
def test_costate_equations_match_heyoka_diff_of_hamiltonian(symbolic, sigma, gamma):
    """Eq. 25: the analytic costate right-hand side equals -dH/dy (heyoka.diff of Eq. 24)."""
    u = -LAM[3:6] / np.linalg.norm(LAM[3:6])
    out = symbolic(np.concatenate([Y, LAM, [sigma, gamma], u]))
    analytic, auto = out[:7], out[7:]
    np.testing.assert_allclose(analytic, auto, rtol=1e-12, atol=1e-14 * np.max(np.abs(auto)))


def test_costate_equations_match_finite_differences_of_hamiltonian():
    """Independent check of Eq. 25 with central differences of the numpy Hamiltonian."""
    sigma, gamma = 0.8, 0.2
    u = tuple(-LAM[3:6] / np.linalg.norm(LAM[3:6]))
    analytic = np.array(costate_rhs(Y, LAM, sigma, u, P))
    steps = [10.0] * 3 + [1e-2] * 3 + [1e-5]
    fd = []
    for i, h in enumerate(steps):
        e = np.zeros(7)
        e[i] = h
        fd.append(
            -(
                module_hamiltonian(Y + e, LAM, sigma, gamma, u, P)
                - module_hamiltonian(Y - e, LAM, sigma, gamma, u, P)
            )
            / (2 * h)
        )
    np.testing.assert_allclose(analytic, fd, rtol=1e-5, atol=1e-9 * np.max(np.abs(fd)))


@settings(max_examples=60, deadline=None)
@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10))
def test_closed_form_steering_equals_paper_construction(lx, ly, lz):
    """Eqs. 27-29: the arctan candidates with the Eq. 29 selection give -lambda_v/|lambda_v|."""
    if math.hypot(lx, ly) < 1e-6:
        return
    a1, d1 = steering_angles_paper([lx, ly, lz])
    a2, d2 = steering_angles(np.array([lx, ly, lz]))
    u1 = np.array([math.cos(a1) * math.cos(d1), math.sin(a1) * math.cos(d1), math.sin(d1)])
    u2 = np.array([math.cos(a2) * math.cos(d2), math.sin(a2) * math.cos(d2), math.sin(d2)])
    lv = np.array([lx, ly, lz])
    np.testing.assert_allclose(u1, -lv / np.linalg.norm(lv), atol=1e-12)
    np.testing.assert_allclose(u2, u1, atol=1e-12)
    assert -math.pi / 2 <= a2 < 3 * math.pi / 2 and -math.pi / 2 <= d2 <= math.pi / 2


def test_steering_right_ascension_stays_in_its_half_open_interval():
    """Regression (hypothesis): lambda_v = (2.2e-16, 1, 0) gave alpha = -pi/2 - 2.2e-16 + 2 pi, which
    rounds to 3 pi/2 itself, outside [-pi/2, 3 pi/2)."""
    a, d = steering_angles(np.array([2.220446049250313e-16, 1.0, 0.0]))
    assert -math.pi / 2 <= a < 3 * math.pi / 2 and d == 0.0


def test_singular_steering_cases_of_appendix_a():
    a, d = steering_angles(np.array([0.0, 0.0, 2.0]))
    assert math.isnan(a) and d == pytest.approx(-math.pi / 2)
    a, d = steering_angles(np.array([0.0, 0.0, -2.0]))
    assert math.isnan(a) and d == pytest.approx(math.pi / 2)
    a, d = steering_angles(np.zeros(3))
    assert math.isnan(a) and math.isnan(d)
    assert steering_angles_paper([0.0, 0.0, 3.0])[1] == pytest.approx(-math.pi / 2)


@pytest.mark.parametrize("lam_m", [0.0, 300.0, 700.0, 2000.0])
@pytest.mark.parametrize("scale", [0.3, 1.0, 3.0])
def test_switching_logic_minimises_the_hamiltonian(lam_m, scale):
    """Eqs. 30-33: the on-off controls with optimal steering minimise Eq. 26 over a grid of
    (sigma, gamma, alpha, delta) (Appendix A)."""
    lv = scale * np.array([3.0, -4.0, 2.0])
    m = 6.0
    s_sigma, s_gamma = switching_functions(np.linalg.norm(lv), lam_m, m, P)
    sig = 1.0 if s_sigma < 0 else 0.0
    gam = 1.0 if s_gamma < 0 else 0.0
    a_opt, d_opt = steering_angles(lv)
    h_opt = hamiltonian_control_part(sig, gam, a_opt, d_opt, lv, lam_m, m, P)
    grid = np.meshgrid(
        np.linspace(0, 1, 5),
        np.linspace(0, 1, 5),
        np.linspace(-math.pi / 2, 3 * math.pi / 2, 41),
        np.linspace(-math.pi / 2, math.pi / 2, 21),
        indexing="ij",
    )
    h = hamiltonian_control_part(*grid, lv, lam_m, m, P)
    assert h_opt <= np.min(h) + 1e-15
    # and the value is sigma S_sigma + gamma S_gamma
    assert h_opt == pytest.approx(min(s_sigma, 0.0) + min(s_gamma, 0.0), abs=1e-15)


def test_smoothing_tends_to_onoff():
    s = np.array([-1e-2, -1e-4, 1e-4, 1e-2])
    for q in (1e2, 1e4, 1e6):
        v = smoothed_throttle(s, q)
        assert np.all((v > 0) & (v < 1))
    v = smoothed_throttle(s, 1e9)
    np.testing.assert_allclose(v, [1, 1, 0, 0], atol=1e-4)
    assert smoothed_throttle(0.0, 5.0) == pytest.approx(0.5)


def test_module_controls_use_normalised_switching():
    sig, gam, u, ss, sg = module_controls(Y, LAM, P, smooth=False)
    assert sig in (0.0, 1.0) and gam in (0.0, 1.0)
    np.testing.assert_allclose(np.linalg.norm(u), 1.0)


def test_terminal_elements_match_orbit_module():
    """Eq. 18a-c against the orbit layer; Eq. 34's |r|^2 variant of 18b is wrong (typo)."""
    el = np.array([6982e3, 0.0035, math.radians(51.5334), 0.01, 0.17, 0.87])
    s = state_elements_to_cartesian(el)
    r, v = s[:3], s[3:]
    assert semi_major_axis(r, v, MU_EARTH) == pytest.approx(el[0], rel=1e-12)
    assert eccentricity(r, v, MU_EARTH) == pytest.approx(el[1], rel=1e-8)
    assert inclination(r, v) == pytest.approx(el[2], rel=1e-12)
    rn = np.linalg.norm(r)
    h2 = np.sum(np.cross(r, v) ** 2)
    e_eq34 = math.sqrt(1 + h2 / (MU_EARTH**2 * rn**2) * (np.dot(v, v) * rn - 2 * MU_EARTH))
    assert abs(e_eq34 - el[1]) > 0.9  # the printed Eq. 34 gives ~1, not 0.0035


def test_relative_target_is_eq5_to_second_order():
    """Eq. 19 approximates Eq. 5 (module 1 propagated by Delta t, RAAN rotated): position to third
    order (jerk dt^3 / 6 ~ 1.5e-6 m), velocity to second order (jerk dt^2 / 2, jerk ~ mu |v| / r^3)."""
    el = np.array([6978e3, 0.003, math.radians(51.5), 0.2, 0.3, 1.1])
    s = state_elements_to_cartesian(el)
    dt, dO = 0.1, math.radians(-0.05)
    rt, vt = relative_target(s[:3], s[3:], dt, math.cos(dO), math.sin(dO), MU_EARTH)
    n = math.sqrt(MU_EARTH / el[0] ** 3)
    el2 = el.copy()
    el2[5] += n * dt
    el2[3] += dO
    s2 = state_elements_to_cartesian(el2)
    r = np.linalg.norm(s[:3])
    jerk = MU_EARTH * np.linalg.norm(s[3:]) / r**3
    assert np.linalg.norm(np.array(rt) - s2[:3]) < jerk * dt**3 / 6 * 1.5
    dv = np.linalg.norm(np.array(vt) - s2[3:])
    assert 0.8 * jerk * dt**2 / 2 < dv < 1.2 * jerk * dt**2 / 2
    # the RAAN shift of Eq. 19 is rotation_z(dOmega): the state of (Omega + dOmega, M + n dt) is the state of
    # (Omega, M + n dt) rotated about z (exact for Keplerian elements; 1e-6 m is float round-off on 7e6 m)
    el_dt = el.copy()
    el_dt[5] += n * dt
    s_dt = state_elements_to_cartesian(el_dt)
    np.testing.assert_allclose(rotation_z(dO) @ s_dt[:3], s2[:3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(rotation_z(dO) @ s_dt[3:], s2[3:], rtol=0, atol=1e-9)


def test_transversality_gradient_of_phi_against_finite_differences():
    """Eq. 35: dPhi/dy from heyoka.diff of Eq. 34 equals central differences of the numpy Phi."""
    n = 3
    rng = np.random.default_rng(3)
    els = [np.array([6978e3 + 1e3 * k, 0.003, math.radians(51.5), 0.01 * k, 0.2, 0.9]) for k in range(n)]
    Yf = [np.concatenate([state_elements_to_cartesian(e), [5.94]]) for e in els]
    nu_elem = rng.normal(size=3)
    nu_k = [rng.normal(size=7) for _ in range(n - 1)]
    targets = {"a": 6978e3, "e": 0.003, "i": math.radians(51.5)}
    dt = [0.1, 0.05]
    dO = [math.radians(-0.05), math.radians(-0.025)]
    cs = ConstraintSet()
    co, so = [math.cos(v) for v in dO], [math.sin(v) for v in dO]
    yv = [list(hy.make_vars(*[f"y{k}_{i}" for i in range(7)])) for k in range(n)]
    phi = terminal_phi(yv, list(nu_elem), nu_k, targets, dt, co, so, MU_EARTH, cs)
    grads = [hy.diff(phi, v) for v in yv[0]]
    cf = hy.cfunc(grads, [v for row in yv for v in row])
    g = cf(np.concatenate(Yf))
    steps = [1.0] * 3 + [1e-3] * 3 + [1e-4]
    for i, h in enumerate(steps):
        yp = [y.copy() for y in Yf]
        ym = [y.copy() for y in Yf]
        yp[0][i] += h
        ym[0][i] -= h
        fd = (
            terminal_phi(yp, nu_elem, nu_k, targets, dt, co, so, MU_EARTH, cs)
            - terminal_phi(ym, nu_elem, nu_k, targets, dt, co, so, MU_EARTH, cs)
        ) / (2 * h)
        assert fd == pytest.approx(g[i], rel=1e-5, abs=1e-9)
    # the mass row: dPhi/dm_1 = -sum nu_7k
    assert g[6] == pytest.approx(-sum(v[6] for v in nu_k), rel=1e-12)


def test_terminal_metrics_zero_on_exact_targets():
    el = np.array([6978e3, 0.003, math.radians(51.5), 0.2, 0.3, 1.1])
    s1 = state_elements_to_cartesian(el)
    dt, dO = [0.1], [math.radians(-0.05)]
    rt, vt = relative_target(s1[:3], s1[3:], dt[0], math.cos(dO[0]), math.sin(dO[0]), MU_EARTH)
    states = np.array([np.concatenate([s1, [5.9]]), np.concatenate([rt, vt, [5.9]])])
    dr, dv, dm = terminal_metrics(states, dt, dO, MU_EARTH)
    assert dr[0] < 1e-6 and dv[0] < 1e-9 and dm[0] == 0.0
    states[1, 0] += 3.0
    assert terminal_metrics(states, dt, dO, MU_EARTH)[0][0] == pytest.approx(3.0)

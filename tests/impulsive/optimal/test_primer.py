"""Tests of impulsive.optimal.primer / response: impulse response, primer maxima, dual bound, Appendix A
conditions."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relorb.constants import MU_EARTH
from relorb.errors import InvalidInputError
from relorb.impulsive import Reconfiguration
from relorb.impulsive.optimal.optimize import optimize_reconfiguration
from relorb.impulsive.optimal.primer import (
    CERT_RTOL,
    check_primer_conditions,
    dual_bound,
    primer_maxima,
    primer_vector,
)
from relorb.impulsive.optimal.response import ImpulseResponse, gamma_from_dynamics
from relorb.impulsive.optimal.socp import solve_fixed_epochs

MU = MU_EARTH
ECC = np.array([30788e3, 0.72, np.radians(39), np.radians(357), np.radians(88), 0.0])
LEO = np.array([6578e3, 0.0, np.radians(8), 0.0, 0.0, 0.0])


def _period(c):
    return 2 * np.pi / np.sqrt(MU / c[0] ** 3)


@pytest.mark.parametrize(
    "chief,model,kind",
    [
        (LEO, "j2-near-circular", "quasi-nonsingular"),
        (ECC, "kepler-eccentric", "eccentric"),
        (ECC, "j2", "quasi-nonsingular"),
    ],
)
def test_gamma_of_each_model_matches_the_two_body_dynamics(chief, model, kind):
    r = ImpulseResponse(chief, 3 * _period(chief), model)
    t = np.linspace(0, r.window_s, 11)
    G = r.gamma(t)
    G_fd = gamma_from_dynamics(r.chief_at(t), kind)
    assert np.max(np.abs(G - G_fd)) <= 1e-7 * np.max(np.abs(G))


def test_impulse_response_at_window_end_is_gamma():
    r = ImpulseResponse(ECC, 2 * _period(ECC), "kepler-eccentric")
    assert np.allclose(r.matrix([r.window_s]), r.gamma([r.window_s]), rtol=0, atol=1e-18)
    # Kepler model: the along-track drift of a tangential burn grows linearly with time-to-go
    B = r.matrix([0.0, r.window_s / 2])
    G = r.gamma([0.0, r.window_s / 2])
    n = np.sqrt(MU / ECC[0] ** 3)
    assert B[0, 1, 1] - G[0, 1, 1] == pytest.approx(-1.5 * n * r.window_s * G[0, 0, 1], rel=1e-12)


def test_model_names_and_inputs():
    assert ImpulseResponse(LEO, 1000.0, "kepler-eccentric").layer.gamma == "eccentric"
    assert ImpulseResponse(LEO, 1000.0).model == "j2-near-circular"
    with pytest.raises(InvalidInputError, match="unknown control model"):
        ImpulseResponse(LEO, 1000.0, "cw")
    with pytest.raises(InvalidInputError):
        ImpulseResponse(LEO, 0.0)
    with pytest.raises(InvalidInputError):
        primer_vector(ImpulseResponse(LEO, 100.0), np.ones(4), [0.0])


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 1000))
def test_primer_maxima_not_below_a_dense_scan(seed):
    rng = np.random.default_rng(seed)
    r = ImpulseResponse(ECC, 2 * _period(ECC), "kepler-eccentric")
    lam = rng.normal(size=6) * 1e3
    mx = primer_maxima(r, lam, per_orbit=180)
    dense = np.linspace(0, r.window_s, 40001)
    pd = np.linalg.norm(primer_vector(r, lam, dense), axis=1)
    assert mx.max_norm >= np.max(pd) * (1 - 1e-12)
    assert mx.max_norm <= np.max(pd) * (1 + 1e-4)
    # max_norm is the certified UPPER estimate, within CERT_RTOL of the best sample, which sits at t_max_s
    # (seed 775: 1.4e-12 above |p(t_max_s)|, so an equality to 1e-12 was flaky)
    p_at = float(np.linalg.norm(primer_vector(r, lam, [mx.t_max_s])))
    assert p_at <= mx.max_norm * (1 + 1e-15)
    assert mx.max_norm <= p_at * (1 + CERT_RTOL) * (1 + 1e-15)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 1000))
def test_dual_bound_of_any_multiplier_is_below_the_optimum(seed):
    rc = Reconfiguration.from_scenario("chernick2018-test6")
    opt = optimize_reconfiguration(rc, grid=300)
    r = ImpulseResponse(rc.chief, rc.window_s, "kepler-eccentric")
    rng = np.random.default_rng(seed)
    lam = opt.dual + rng.normal(size=6) * np.abs(opt.dual).max() * 0.3
    bound, mx, _ = dual_bound(r, lam, rc.droe)
    assert bound <= opt.cost_mps * (1 + 1e-9)


def test_conditions_fail_at_a_non_optimal_fixed_time_plan():
    """Burns at arbitrary fixed epochs: their own multiplier has |p| > 1 elsewhere (Appendix A, cond. 2)."""
    rc = Reconfiguration.from_scenario("chernick2018-test6")
    r = ImpulseResponse(rc.chief, rc.window_s, "kepler-eccentric")
    t = np.linspace(0.1, 0.9, 7) * rc.window_s
    s = solve_fixed_epochs(r.matrix(t), rc.droe)
    lam = s.dual
    keep = np.linalg.norm(s.dv, axis=1) > 1e-6 * s.cost
    chk = check_primer_conditions(r, lam, t[keep], s.dv[keep])
    assert not chk.success
    assert chk.max_norm > 1.01
    # and at the optimum they hold
    opt = optimize_reconfiguration(rc, rows="all")
    tb = np.array([m.t_s for m in opt.plan.maneuvers])
    dv = np.array([m.dv_rtn_mps for m in opt.plan.maneuvers])
    ok = check_primer_conditions(r, opt.dual, tb, dv)
    assert ok.success, ok.message
    interior = (tb > 1.0) & (tb < rc.window_s - 1.0)
    assert np.all(np.abs(ok.slope_at_burns[interior]) < 1e-3)


def test_eq21_de_term_is_not_a_bound_but_weak_duality_along_dde_is():
    """Weak duality with a multiplier along d(de) only gives a valid bound n a ||d(de)|| / max|p|; for
    Test 5 (e = 0.72) it is below the optimum while Eq. 21's d(de) term (dividing by 2 eta) is above."""
    from relorb.impulsive.optimal.optimize import optimize_reconfiguration

    rc = Reconfiguration.from_scenario("chernick2018-test5")
    r = ImpulseResponse(rc.chief, rc.window_s, "kepler-eccentric")
    lam = np.zeros(6)
    lam[2:4] = rc.droe[2:4] / np.linalg.norm(rc.droe[2:4])
    bound, pmax, _ = dual_bound(r, lam, rc.droe)
    opt = optimize_reconfiguration(rc)
    eta = np.sqrt(1 - rc.chief[1] ** 2)
    na = np.sqrt(MU / rc.a_m)
    eq21_de = na * np.linalg.norm(rc.droe[2:4]) / (2 * eta)
    assert bound <= opt.cost_mps * (1 + 1e-9)
    assert eq21_de > opt.cost_mps
    # the largest effect of a unit impulse on d(de) along its direction (units eta / (n a)) exceeds the
    # 2 of Table 1 / Eq. 21: that is why Eq. 21 over-estimates
    assert na * pmax / eta > 2.05

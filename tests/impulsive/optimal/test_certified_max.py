"""Tests of the certified maximum of |p| (optimal.primer.PrimerGrid), the anomaly-uniform scan
(ImpulseResponse.angle_grid / matrix_at_angle), the Newton polish (optimal.polish) and the batched
smallest-support search (optimal.cleanup._min_support)."""

import sys
from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import nnls

from relorb.constants import MU_EARTH
from relorb.impulsive.certify import true_lower_bound
from relorb.impulsive.layers import ROW_SETS, layer_of
from relorb.impulsive.optimal.cleanup import _min_support
from relorb.impulsive.optimal.optimize import optimize
from relorb.impulsive.optimal.polish import kkt_polish
from relorb.impulsive.optimal.primer import PrimerGrid, primer_vector
from relorb.impulsive.optimal.response import ImpulseResponse

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_auto import _random_reconfiguration  # noqa: E402  (the seeded generator of the auto tests)

ECC = np.array([30788e3, 0.72, np.radians(39), np.radians(357), np.radians(88), 0.3])
LEO = np.array([6878e3, 0.001, np.radians(51), 0.4, 1.0, 2.0])


def _period(c):
    return 2 * np.pi / np.sqrt(MU_EARTH / c[0] ** 3)


def _dense_max(resp, lam, n=200_001):
    t = np.linspace(0.0, resp.window_s, n)
    return float(np.max(np.linalg.norm(primer_vector(resp, lam, t), axis=1)))


@pytest.mark.parametrize(
    "chief,model", [(LEO, "j2-near-circular"), (ECC, "kepler-eccentric"), (ECC, "j2"), (LEO, "j2")]
)
def test_angle_grid_and_matrix_at_angle_match_matrix(chief, model):
    resp = ImpulseResponse(chief, 2.5 * _period(chief), model)
    t, a, h = resp.angle_grid(90)
    assert t[0] == 0.0 and t[-1] == resp.window_s and np.all(np.diff(t) > 0)
    assert np.allclose(np.diff(a), h, rtol=1e-9, atol=0.0)  # uniform in the anomaly
    B, t2 = resp.matrix_at_angle(a)
    B0 = resp.matrix(t2)
    assert np.max(np.abs(B - B0)) <= 1e-9 * np.max(np.abs(B0))


@pytest.mark.parametrize(
    "chief,model",
    [(LEO, "j2-near-circular"), (ECC, "kepler-eccentric"), (ECC, "j2"), (LEO, "kepler-near-circular")],
)
def test_certified_max_is_above_every_sample_and_tight(chief, model):
    """The branch-and-bound maximum is >= the grid's and a 200k-point sampling's maximum of |p| (a true
    upper estimate), and within 1e-9 of the largest sample it found (tight)."""
    rng = np.random.default_rng(3)
    resp = ImpulseResponse(chief, 3.3 * _period(chief), model)
    G = PrimerGrid(resp)
    for _ in range(4):
        lam = rng.normal(size=6)
        g = G.norms(lam)
        upper, best, t_best = G.certified_max(lam, g)
        dense = _dense_max(resp, lam)
        assert upper >= g.max()
        assert upper >= dense
        assert best <= upper <= best * (1.0 + 1e-9)
        p_best = np.linalg.norm(primer_vector(resp, lam, [t_best])[0])
        assert p_best == pytest.approx(best, rel=1e-12)  # best is a real sample, at t_best


def test_certified_max_of_a_flat_primer_stays_an_upper_estimate():
    """A multiplier on d(da) alone with the Kepler STM: p(t) = (2 / (n a)) e_T, |p| the same at every
    epoch. No interval can be pruned; the estimate stays above every sample and within 1e-6 of them."""
    resp = ImpulseResponse(LEO, 2 * _period(LEO), "kepler-near-circular")
    G = PrimerGrid(resp)
    lam = np.array([1.0, 0, 0, 0, 0, 0])
    g = G.norms(lam)
    upper, best, _ = G.certified_max(lam, g)
    assert upper >= max(g.max(), _dense_max(resp, lam, 100_001))
    assert upper <= best * (1.0 + 1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_bounds_are_below_the_optimum_on_random_reconfigurations(seed):
    """On the auto tests' random reconfigurations: the optimum's dual bound (certified max|p|) and the
    cheap true bound are <= the optimum's cost, and the dual bound is <= the weak-duality value with a
    dense-sampled max|p| (its denominator is an upper estimate)."""
    rng = np.random.default_rng(100 + seed)
    for eccentric in (False, True):
        r = _random_reconfiguration(rng, eccentric)
        layer = layer_of(r.model)
        opt = optimize(r.chief, r.droe, r.window_s, model=layer, rows=r.control, grid=200)
        assert opt.success
        assert opt.dual_bound_mps <= opt.cost_mps * (1.0 + 1e-12)
        resp = ImpulseResponse(r.chief, r.window_s, layer)
        dense = _dense_max(resp, opt.dual, 200_001)
        assert opt.dual_bound_mps <= float(opt.dual @ r.droe) / dense * (1.0 + 1e-12)
        tb = true_lower_bound(r.chief, r.droe, r.window_s, layer, ROW_SETS[r.control])
        assert tb.bound_mps <= opt.cost_mps * (1.0 + 1e-12)
        assert _dense_max(resp, tb.dual, 200_001) <= 1.0 + 1e-12  # its dual is scaled by an upper estimate


def test_newton_polish_recovers_the_optimum_from_a_perturbed_start():
    r = _random_reconfiguration(np.random.default_rng(5), True)
    layer = layer_of(r.model)
    rows = list(ROW_SETS[r.control])
    opt = optimize(r.chief, r.droe, r.window_s, model=layer, rows=r.control, grid=200)
    resp = ImpulseResponse(r.chief, r.window_s, layer)
    t = np.array([m.t_s for m in opt.plan.maneuvers])
    c = np.array([np.linalg.norm(m.dv_rtn_mps) for m in opt.plan.maneuvers])
    inner = (t > 0) & (t < r.window_s)
    t0 = np.where(inner, t + 2e-3 * _period(r.chief), t)
    lam, tau, cc, ok = kkt_polish(resp, rows, r.droe[rows], 1.01 * opt.dual[rows], t0, 0.9 * c)
    assert ok
    assert np.sum(cc) == pytest.approx(opt.cost_mps, rel=1e-9)
    assert np.max(np.abs(np.sort(tau) - np.sort(t))) <= 1e-6 * _period(r.chief)
    p = primer_vector(resp, _full(lam, rows), tau)
    assert np.allclose(np.linalg.norm(p, axis=1), 1.0, atol=1e-10)


def _full(lam, rows):
    out = np.zeros(6)
    out[rows] = lam
    return out


def test_batched_min_support_matches_brute_force_nnls():
    rng = np.random.default_rng(11)
    A = rng.normal(size=(4, 7))
    c_true = np.zeros(7)
    c_true[[1, 4, 5]] = rng.uniform(0.5, 2.0, 3)
    b = A @ c_true
    got = list(_min_support(A, b))
    assert got, "no support found"
    k = len(got[0])
    brute = []
    for sub in combinations(range(7), k):
        c, res = nnls(A[:, sub], b)
        if res <= 1e-9 * np.linalg.norm(b) and np.all(c > 0):
            brute.append(sub)
    assert [g for g in got if len(g) == k] == brute
    assert (1, 4, 5) in brute or k < 3

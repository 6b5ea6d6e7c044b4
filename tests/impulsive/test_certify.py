"""impulsive.certify.analytic_lower_bound: Eq. 22's multipliers with max|p| in closed form (near-circular
layers). Each maximum must be an upper estimate of the true one (else the bound would not be true), and
the da, dlambda, de ones as tight as the branch and bound of the scan."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relorb.constants import MU_EARTH
from relorb.impulsive import Reconfiguration, plan_reconfiguration
from relorb.impulsive.certify import BOUND_PER_ORBIT, analytic_lower_bound, true_lower_bound
from relorb.impulsive.closed_form.planner import plan_reconfiguration as closed_form
from relorb.impulsive.layers import ROW_SETS
from relorb.impulsive.optimal.optimize import optimize_reconfiguration
from relorb.impulsive.optimal.primer import PrimerGrid
from relorb.impulsive.optimal.response import ImpulseResponse

IDX = {"da": [0], "dlambda": [1], "de": [2, 3], "di": [4, 5]}


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    layer=st.sampled_from(["j2-near-circular", "kepler-near-circular"]),
    orbits=st.floats(1.0, 30.0),
)
def test_closed_form_maxima_are_upper_estimates(seed, layer, orbits):
    rng = np.random.default_rng(seed)
    a = rng.uniform(6700e3, 7600e3)
    chief = np.array([a, rng.choice([0.0, rng.uniform(0, 0.005)]), rng.uniform(0.3, 1.7), 1.0, 2.0, 3.0])
    chief[3:] = rng.uniform(0, 2 * np.pi, 3)
    window = orbits * 2 * np.pi / np.sqrt(MU_EARTH / a**3)
    droe = rng.uniform(-1, 1, 6) * 300.0 / a
    tb = analytic_lower_bound(chief, droe, window, layer, ROW_SETS["all"])
    assert tb is not None and set(tb.candidates) == set(IDX)
    resp = ImpulseResponse(chief, window, layer)
    grid = PrimerGrid(resp, BOUND_PER_ORBIT)
    t = np.linspace(0.0, window, 20001)
    B = resp.matrix(t)
    for name, idx in IDX.items():
        lam = np.zeros(6)
        lam[idx] = droe[idx] / np.linalg.norm(droe[idx])
        closed = float(lam @ droe) / tb.candidates[name]  # the closed-form max|p| the bound used
        dense = float(np.max(np.linalg.norm(np.einsum("kij,i->kj", B, lam), axis=1)))
        assert dense <= closed * (1 + 1e-12), name  # an upper estimate: the bound is true
        if name != "di":  # exact for da and de (a window of an orbit or more); dlambda above the exact
            # maximum by Phi_14^2 / (8 (1 + Phi_10^2)) relative at most, (kappa F S / 1.5 n)^2 / 8 <= 1.5e-6
            certified = grid.certified_max(lam)[0]  # the scan's branch-and-bound upper estimate
            assert closed <= certified * (1 + (2e-6 if name == "dlambda" else 1e-9)), name
    # the returned multiplier is the best candidate's, scaled to max|p| = 1 (never above it)
    assert tb.bound_mps == max(tb.candidates.values())
    assert np.max(np.linalg.norm(np.einsum("kij,i->kj", B, tb.dual), axis=1)) <= 1 + 1e-12


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), orbits=st.floats(0.3, 6.0))
def test_eccentric_cross_track_maxima_are_upper_estimates_and_tight(seed, orbits):
    """The Keplerian eccentric layer, cross-track rows: max_nu |cos(theta - phi)| / (1 + e cos nu) in closed
    form (its stationary points), over every direction phi. An upper estimate of a 40001-point scan for any
    window; within 1e-7 of it once the window holds an orbit (measured worst 3e-8 on 200 cases)."""
    rng = np.random.default_rng(seed)
    e, a = rng.uniform(0.01, 0.8), rng.uniform(7e6, 3e7)
    chief = np.array([a, e, rng.uniform(0.2, 1.5), *rng.uniform(0, 2 * np.pi, 3)])
    window = orbits * 2 * np.pi / np.sqrt(MU_EARTH / a**3)
    droe = rng.uniform(-1, 1, 6) * 200.0 / a
    tb = analytic_lower_bound(chief, droe, window, "kepler-eccentric", (4, 5))
    assert tb is not None and tb.which in ("di", "di-best")
    assert tb.candidates["di-best"] >= tb.candidates["di"] and tb.bound_mps == tb.candidates["di-best"]
    resp = ImpulseResponse(chief, window, "kepler-eccentric")
    t = np.linspace(0.0, window, 40001)
    dense = np.max(np.linalg.norm(np.einsum("kij,i->kj", resp.matrix(t), tb.dual), axis=1))
    assert dense <= 1.0 + 1e-12
    if orbits >= 1.0:
        assert dense >= 1.0 - 1e-7


def test_eccentric_cross_track_bound_meets_the_optimum():
    """Test 7 (e = 0.72, one cross-track burn): the best direction's bound is the optimum's cost to 1e-9."""
    r = Reconfiguration.from_scenario("chernick2018-test7")
    tb = analytic_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS[r.control])
    opt = optimize_reconfiguration(r)
    assert opt.cost_mps * (1 - 1e-9) <= tb.bound_mps <= opt.cost_mps * (1 + 1e-9)


def test_only_the_layers_and_rows_it_knows():
    r = Reconfiguration.from_scenario("chernick2018-test5")  # kepler-eccentric, in-plane / all
    assert analytic_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS["all"]) is None
    assert analytic_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS["in-plane"]) is None
    assert analytic_lower_bound(r.chief, r.droe, r.window_s, "j2", ROW_SETS["out-of-plane"]) is None


@pytest.mark.parametrize(
    "name", ["chernick2018-test1", "chernick2018-test2", "chernick2018-test4", "chernick2018-test7"]
)
def test_auto_certifies_the_paper_tests_without_the_scan(name, monkeypatch):
    """Tests 1, 2 (in-plane), 4 and 7 (out-of-plane; 7 eccentric): the closed form certified by the
    closed-form maxima, the same plan as before, a bound within 0.2 % of the scan's (not computed now)."""
    import relorb.impulsive.auto as auto_mod

    r = Reconfiguration.from_scenario(name)
    cf = closed_form(r)
    scan = true_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS[r.control], plan=cf)

    def no_scan(*args, **kwargs):
        raise AssertionError("the primer scan was built")

    monkeypatch.setattr(auto_mod, "PrimerGrid", no_scan)
    p = plan_reconfiguration(r, scheme="auto")
    assert p.info["scheme_used"] == "closed-form" and p.total_dv_mps == cf.total_dv_mps
    assert "closed form" in p.info["bound_source"] and p.info["gap_pct"] <= 1.0
    assert scan.bound_mps * (1 - 2e-3) <= p.lower_bound_mps <= p.total_dv_mps

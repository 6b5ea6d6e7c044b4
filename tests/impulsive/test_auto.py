"""Plan schemes (impulsive/auto.py), the true lower bound (impulsive/certify.py) and the range checks
(impulsive/range_checks.py): issue 13 item 1 and issue 9's range checks.

The judge of ``auto`` is the certified convex optimum of the same problem (same layer, Eq. 15 target,
controlled rows, burns in any RTN direction): ``auto`` must never cost more than 1 % above it (its
``max_gap``) and never less than it (the optimum is the minimum, up to its own certified gap ``tol`` =
1e-7 relative, optimal/optimize.py).
"""

from pathlib import Path

import numpy as np
import pytest

from relorb.errors import InvalidInputError, RelorbError
from relorb.impulsive import plan_reconfiguration, plan_scenario
from relorb.impulsive.certify import true_lower_bound
from relorb.impulsive.closed_form.planner import plan_reconfiguration as closed_form
from relorb.impulsive.layers import ROW_SETS
from relorb.impulsive.optimal.optimize import optimize_reconfiguration
from relorb.impulsive.optimal.response import ImpulseResponse
from relorb.impulsive.problem import Reconfiguration
from relorb.impulsive.range_checks import STRICT_M, near_circular_error_m

SCENARIOS = [f"chernick2018-test{n}" for n in range(1, 8)]
#: The optimum is certified to this relative gap (optimize's default tol 1e-7, finish_result accepts 10x).
OPT_TOL = 1e-6


def _check_auto_against_optimum(reconf):
    auto = plan_reconfiguration(reconf, scheme="auto")
    opt = optimize_reconfiguration(reconf)  # rows = reconf.control
    assert opt.success, opt.message
    assert auto.success, auto.message
    info = auto.info
    assert info["scheme_used"] in ("closed-form", "optimal")
    # never more than max_gap = 1 % above the optimum, never below it
    assert auto.total_dv_mps <= opt.cost_mps * 1.01
    assert auto.total_dv_mps >= opt.cost_mps * (1 - OPT_TOL)
    # the bound it reports is true: never above the optimum
    assert auto.lower_bound_mps <= opt.cost_mps * (1 + OPT_TOL)
    assert info["gap_pct"] <= 1.0 + 1e-9
    return auto, opt


@pytest.mark.parametrize("name", SCENARIOS)
def test_auto_is_within_one_percent_of_the_optimum_on_every_bundled_scenario(name):
    r = Reconfiguration.from_scenario(name)
    auto, opt = _check_auto_against_optimum(r)
    for control in ("all",):
        _check_auto_against_optimum(r.with_(control=control))


def test_auto_keeps_the_certified_closed_form_and_replaces_the_others():
    p1 = plan_scenario("chernick2018-test1", scheme="auto")
    assert p1.info["scheme_used"] == "closed-form" and p1.scheme.startswith("tangential-triplet-j2")
    assert p1.lower_bound_mps == pytest.approx(p1.total_dv_mps, rel=1e-7)  # Eq. 22 met: a true bound here
    p6 = plan_scenario("chernick2018-test6", scheme="auto")  # the triplet is 25 % above the optimum
    assert p6.info["scheme_used"] == "optimal"
    assert (
        p6.total_dv_mps < 0.81 * closed_form(Reconfiguration.from_scenario("chernick2018-test6")).total_dv_mps
    )
    assert "above the optimum's dual bound" in p6.info["reason"]
    doc = p6.to_json()
    for key in ("scheme_used", "lower_bound_mps", "paper_bound_mps", "gap_pct", "reason"):
        assert key in doc


def test_the_paper_scheme_is_the_closed_form_unchanged():
    r = Reconfiguration.from_scenario("chernick2018-test5")
    a = plan_reconfiguration(r)  # default scheme: closed-form
    b = closed_form(r)
    assert a.info["scheme_used"] == "closed-form"
    assert [m.t_s for m in a.maneuvers] == [m.t_s for m in b.maneuvers]
    assert a.total_dv_mps == b.total_dv_mps
    # Eq. 21 is above the triplet (no bound); the true bound is below it
    assert a.paper_bound_mps > a.total_dv_mps > a.lower_bound_mps


def _random_reconfiguration(rng, eccentric):
    if eccentric:
        e = rng.uniform(0.05, 0.7)
        a_km = rng.uniform(6900.0, 7000.0) / (1 - e) if e < 0.3 else rng.uniform(20000.0, 35000.0)
        model = "kepler-eccentric"
    else:
        e = rng.choice([0.0, rng.uniform(0.0, 0.005)])
        a_km = rng.uniform(6700.0, 7500.0)
        model = "j2-near-circular"
    chief = [
        a_km * 1e3,
        e,
        np.radians(rng.uniform(20.0, 100.0)),
        rng.uniform(0, 2 * np.pi),
        rng.uniform(0, 2 * np.pi),
        rng.uniform(0, 2 * np.pi),
    ]
    roe0 = rng.uniform(-150.0, 150.0, 6)
    roef = rng.uniform(-150.0, 150.0, 6)
    roe0[1] = rng.uniform(-2000.0, 2000.0)
    roef[1] = rng.uniform(-2000.0, 2000.0)
    control = rng.choice(["all", "in-plane", "out-of-plane"])
    return Reconfiguration.from_metres(chief, roe0, roef, rng.uniform(3.0, 8.0), model=model, control=control)


@pytest.mark.parametrize("eccentric", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_auto_on_random_reconfigurations(seed, eccentric):
    """Seeded random reconfigurations, near-circular J2 (e = 0 or <= 0.005) and eccentric (0.05..0.7)."""
    rng = np.random.default_rng(1000 * seed + eccentric)
    used = set()
    for _ in range(2):
        r = _random_reconfiguration(rng, eccentric)
        auto, _ = _check_auto_against_optimum(r)
        used.add(auto.info["scheme_used"])
    assert used


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3, 13))
def test_auto_on_more_random_reconfigurations(seed):
    rng = np.random.default_rng(seed)
    for eccentric in (False, True):
        for _ in range(3):
            _check_auto_against_optimum(_random_reconfiguration(rng, eccentric))


def test_true_bound_maximum_of_p_agrees_with_dense_sampling():
    """The bound's max|p| (grid + refinement, certify.py) is never below a 20x denser plain sampling."""
    for name in ("chernick2018-test2", "chernick2018-test5", "chernick2018-test4"):
        r = Reconfiguration.from_scenario(name).with_(control="all")
        tb = true_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS["all"])
        resp = ImpulseResponse(r.chief, r.window_s, r.model)
        t = np.linspace(0.0, r.window_s, 40000)
        dense = np.max(np.linalg.norm(np.einsum("kij,i->kj", resp.matrix(t), tb.dual), axis=1))
        assert dense <= 1.0 + 1e-9  # tb.dual is scaled so that its continuous max |p| is 1
        assert dense >= 1.0 - 1e-3  # and the refinement found the maximum, not a looser one


def test_a_single_cross_track_burn_is_certified_by_the_stationary_primer():
    """Test 7 (eccentric, out-of-plane): the closed form's one cross-track burn is optimal, but the
    primer-of-plan equations leave the multiplier undetermined (one equation for the two di rows) and their
    minimum-norm solution bounded it 2.4 % low, so auto computed the optimum (~20 ms). With |p| stationary at
    the burn added the bound meets the plan, and the bound is still true (never above the optimum)."""
    r = Reconfiguration.from_scenario("chernick2018-test7")
    cf = closed_form(r)
    assert len(cf.maneuvers) == 1
    tb = true_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS[r.control], plan=cf)
    assert tb.which == "primer-of-plan-stationary"
    opt = optimize_reconfiguration(r)
    assert opt.success
    assert tb.bound_mps <= opt.cost_mps * (1 + OPT_TOL)
    assert tb.bound_mps >= cf.total_dv_mps * (1 - 1e-9)
    auto = plan_reconfiguration(r, scheme="auto")
    assert auto.info["scheme_used"] == "closed-form" and auto.total_dv_mps == cf.total_dv_mps


def test_schemes_and_max_gap_are_checked():
    r = Reconfiguration.from_scenario("chernick2018-test1")
    with pytest.raises(InvalidInputError, match="unknown scheme"):
        plan_reconfiguration(r, scheme="best")
    with pytest.raises(InvalidInputError, match="max_gap"):
        plan_reconfiguration(r, scheme="auto", max_gap=5.0)
    # max_gap = 0 still accepts a closed form that meets the bound (gap 0 by round-off)
    assert plan_reconfiguration(r, scheme="auto", max_gap=0.0).info["scheme_used"] == "closed-form"


def test_range_checks_warn_and_strict_refuses():
    r = Reconfiguration.from_scenario("chernick2018-test1")
    big = r.roe0.copy()
    big[2] = 6000e3 / r.a_m  # a*dex = 6000 km (issue 9)
    rb = r.with_(roe0=big)
    p = plan_reconfiguration(rb)
    assert any("linear model out of range" in n for n in p.notes)
    with pytest.raises(RelorbError, match="--strict"):
        plan_reconfiguration(rb, strict=True)
    # near-circular plans at 0 < e <= 0.01: the a*dlambda error estimate has the size of the flown errors
    # (issue 9: 7.6 m at e = 0.005 and 15.5 m at e = 0.01, within 10 %)
    for e, flown in ((0.005, 7.6), (0.01, 15.5)):
        c = r.chief.copy()
        c[1] = e
        re = r.with_(chief=c)
        est = near_circular_error_m(re, closed_form(re).total_dv_mps)
        assert est == pytest.approx(flown, rel=0.1)
        assert est > STRICT_M
        assert any("near-circular model at e" in n for n in plan_reconfiguration(re).notes)
        with pytest.raises(RelorbError, match="--strict"):
            plan_reconfiguration(re, strict=True)
    assert not any(
        "out of range" in n or "near-circular model at" in n for n in plan_reconfiguration(r).notes
    )


@pytest.mark.parametrize("name,saving_mm_s", [("chernick2018-test1", 0.083), ("chernick2018-test2", 0.267)])
def test_combined_vector_burns_save_where_the_parts_share_epochs(name, saving_mm_s):
    """control = "all": the cross-track change moved onto two triplet epochs, vector burns (issue 13 item 2).
    Savings measured: 0.083 mm/s of 75.08 (Test 1), 0.267 mm/s of 117.61 (Test 2)."""
    from relorb.impulsive.auto import combined_plan

    r = Reconfiguration.from_scenario(name).with_(control="all")
    sep = closed_form(r)
    comb = combined_plan(r, sep)
    assert comb is not None and comb.success, comb.message if comb else None
    assert len(comb.maneuvers) == 3 and sum(1 for m in comb.maneuvers if m.dv_rtn_mps[2] != 0) == 2
    assert 1e3 * (sep.total_dv_mps - comb.total_dv_mps) == pytest.approx(saving_mm_s, abs=0.002)
    assert any("combined burns" in n and "saving" in n for n in comb.notes)
    # the plan reaches all six ROE through the layer (its own residual, recomputed from the burns)
    assert np.max(np.abs(comb.reached_m - comb.droe_m)) <= comb.tolerance_m
    auto = plan_reconfiguration(r, scheme="auto")
    assert auto.total_dv_mps == pytest.approx(comb.total_dv_mps, rel=1e-12)
    opt = optimize_reconfiguration(r)
    assert opt.cost_mps <= comb.total_dv_mps <= 1.01 * opt.cost_mps


def test_cli_plan_schemes_and_strict(capsys, tmp_path):
    import json

    from relorb.cli import main

    assert main(["plan", "chernick2018-test6", "--json"]) == 0  # default scheme: auto
    doc = json.loads(capsys.readouterr().out)
    assert doc["scheme_used"] == "optimal" and doc["lower_bound_mps"] <= doc["total_dv_mps"]
    assert doc["paper_bound_mps"] > 0 and doc["gap_pct"] < 1.0 and doc["reason"]
    assert main(["plan", "chernick2018-test6", "--scheme", "closed-form", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["scheme_used"] == "closed-form" and doc["gap_pct"] > 20.0  # 19.34 vs a bound of ~15.5
    assert main(["plan", "chernick2018-test1", "--max-gap", "150", "--json"]) == 2
    assert "--max-gap" in capsys.readouterr().err
    far = tmp_path / "far.toml"
    text = (
        Path(__file__)
        .resolve()
        .parents[2]
        .joinpath("src/relorb/scenarios/chernick2018-test1.toml")
        .read_text()
    )
    far.write_text(
        text.replace("roe0_m = [30, -11000, 0, -50, 0, 0]", "roe0_m = [30, -11000, 6000e3, -50, 0, 0]")
    )
    assert main(["plan", str(far), "--strict", "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("relorb: error: ") and "--strict" in err and err.count("\n") == 1
    assert main(["optimize", "chernick2018-test1", "--axes", "t", "--grid", "200", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["controlled"] == [0, 1, 2, 3] and doc["axes"] == "T"
    assert doc["total_dv_mps"] == pytest.approx(0.0747877, rel=1e-6)  # in-plane: the closed form's optimum


def test_bound_skips_its_certificate_only_when_it_cannot_reach_what_is_asked():
    """certify.true_lower_bound(needed=...): when no candidate's grid bound (an upper estimate of its
    true bound) reaches ``needed``, no bound is claimed (NaN, success False); otherwise the same bound."""
    for name in ("chernick2018-test6", "chernick2018-test1"):
        r = Reconfiguration.from_scenario(name)
        rows = ROW_SETS[r.control]
        cf = closed_form(r)
        full = true_lower_bound(r.chief, r.droe, r.window_s, r.model, rows, plan=cf)
        assert full.success
        args = (r.chief, r.droe, r.window_s, r.model, rows)
        # no bound reaches 1.01 x a plan's cost (the grid max of |p| is within 1e-3 of the true one)
        above = true_lower_bound(*args, plan=cf, needed=1.01 * cf.total_dv_mps)
        assert not above.success and np.isnan(above.bound_mps) and above.candidates == {}
        assert "no certified bound" in above.message
        below = true_lower_bound(*args, plan=cf, needed=0.5 * full.bound_mps)
        assert below.success and below.bound_mps == full.bound_mps and below.which == full.which


def test_auto_returns_the_closed_form_with_a_true_bound_when_the_optimum_fails(monkeypatch):
    """Test 6's closed form is not certified (the bound is skipped); if the optimum then fails, the closed
    form is returned with the certified bound computed after all, never a NaN."""
    import relorb.impulsive.auto as auto_mod
    from relorb.errors import ConvergenceError

    def failing(*args, **kwargs):
        raise ConvergenceError("forced failure (test)")

    monkeypatch.setattr(auto_mod, "_optimum", failing)
    r = Reconfiguration.from_scenario("chernick2018-test6")
    p = plan_reconfiguration(r, scheme="auto")
    tb = true_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS[r.control], plan=closed_form(r))
    assert p.info["scheme_used"] == "closed-form" and "forced failure" in p.info["reason"]
    assert p.lower_bound_mps == pytest.approx(tb.bound_mps, rel=1e-12)
    assert p.info["gap_pct"] == pytest.approx(100 * (p.total_dv_mps - tb.bound_mps) / tb.bound_mps, rel=1e-9)
    assert p.info["gap_pct"] > 1.0


def test_the_optimums_dual_bound_certifies_a_closed_form_the_cheap_bound_cannot():
    """Issue 13 item 1: the closed form is returned when it is within max_gap of a true lower bound, the
    cheap one of impulsive.certify or, failing that, the dual bound of the convex problem. On this seeded
    random case (eccentric, in-plane: 6 of 150 cases of the generator behaved so) the cheap bound is more
    than 1 % below the closed form, the optimum only 0.087 % below it: auto returned the optimum with a
    reason that said "> 1 %" before; now the closed form, that bound and a note naming the optimum."""
    rng = np.random.default_rng(11)
    for j in range(12):
        r = _random_reconfiguration(rng, eccentric=bool(j % 2))
    cf = closed_form(r)
    cheap = true_lower_bound(r.chief, r.droe, r.window_s, r.model, ROW_SETS[r.control], plan=cf)
    assert cheap.success and cf.total_dv_mps > 1.01 * cheap.bound_mps  # the cheap bound cannot certify it
    opt = optimize_reconfiguration(r)
    assert opt.success and opt.cost_mps < cf.total_dv_mps <= 1.01 * opt.dual_bound_mps
    auto = plan_reconfiguration(r, scheme="auto")
    info = auto.info
    assert info["scheme_used"] == "closed-form" and auto.total_dv_mps == cf.total_dv_mps
    assert auto.lower_bound_mps == pytest.approx(opt.dual_bound_mps, rel=1e-6)
    assert 0.0 < info["gap_pct"] <= 1.0 and "optimum's dual bound" in info["bound_source"]
    assert "within" in info["reason"] and "> 1 %" not in info["reason"]
    assert any(n.startswith("the certified optimum costs") for n in auto.notes)
    _check_auto_against_optimum(r)

"""Tests of establish_scenario: JSON contract, cache/resume, Theorem 1, equal masses."""

import json

import numpy as np
import pytest

from relorb.cluster.establish import establish_scenario

KEYS = {
    "scenario",
    "success",  # TPBVP converged and (when the polish ran) the flown on-off law meets its targets
    "tpbvp_success",
    "converged",
    "q_final",
    "iterations",
    "solve_s",
    "boundary_residual",
    "propellant_kg",
    "final_mass_kg",
    "metrics",
    "thrust_arcs_s",
    "disposal_arcs_s",
    "a_final_m",
    # issue 11: the flown on-off law (null below q = 1e4, where the polish does not run)
    "onoff_residual_m",
    "onoff_residual_mps",
    "onoff_mass_spread_kg",
    "onoff_propellant_kg",
    "onoff_success",
    "onoff_message",
    "degenerate",
    "singular_modules",
    "command_profile",
}


@pytest.fixture(scope="module")
def result(quick_scenario, cache_env):
    return establish_scenario(quick_scenario, verbose=False)


def test_json_contract(result):
    j = result.to_json()
    assert set(j) == KEYS
    assert set(j["metrics"]) == {"dr_m", "dv_mps", "dm_kg"}
    n = 3
    assert len(j["propellant_kg"]) == n and len(j["final_mass_kg"]) == n and len(j["a_final_m"]) == n
    assert all(len(j["metrics"][k]) == n - 1 for k in j["metrics"])
    assert len(j["thrust_arcs_s"]) == n and len(j["disposal_arcs_s"]) == n
    for arcs in j["thrust_arcs_s"]:
        for t_on, t_off in arcs:
            assert 0.0 <= t_on < t_off <= 5800.0
    json.dumps(j)
    assert j["converged"] and j["q_final"] == pytest.approx(10.0)
    assert (
        j["onoff_residual_m"] is None and j["degenerate"] is None and j["onoff_message"].startswith("not run")
    )


def test_equal_masses_theorem1_and_mass_balance(result):
    j = result.to_json()
    m = np.array(j["final_mass_kg"])
    assert np.ptp(m) <= 1e-6
    # mass balance against an independent quadrature of Eq. 13's flow, (sigma C + gamma D) / (Isp g0),
    # along the sampled controls (2901 points of a smooth q = 10 profile: measured agreement 2e-7)
    tr, model = result.trajectory, result.solution.problem.model
    _, c_k, d_k = model.levels
    flow = (
        np.trapezoid(tr.sigma, tr.t, axis=1) * c_k + np.trapezoid(tr.gamma, tr.t, axis=1) * d_k
    ) / model.exhaust_velocity
    np.testing.assert_allclose(np.array(j["propellant_kg"]), flow, rtol=1e-5)
    a = j["a_final_m"]
    assert result.theorem1 and all(a[k] > a[0] for k in (1, 2))
    assert max(j["metrics"]["dr_m"]) < 1e-3 and max(j["metrics"]["dm_kg"]) < 1e-6
    assert abs(a[0] - 6978e3) < 1e-3


def test_cache_returns_the_same_solution(result, quick_scenario, cache_env):
    files = list(cache_env.glob("establish-*.json"))
    assert len(files) == 1
    again = establish_scenario(quick_scenario, verbose=False)
    assert again.from_cache and again.solution.message == "converged (cached)"
    np.testing.assert_allclose(again.solution.z, result.solution.z, rtol=0, atol=0)
    # the continuation table travels with the cache (the report always shows it)
    assert [s.q for s in again.solution.steps] == [s.q for s in result.solution.steps] != []
    assert again.to_json()["propellant_kg"] == pytest.approx(result.to_json()["propellant_kg"], rel=1e-12)


def test_corrupt_cache_is_ignored(result, quick_scenario, cache_env):
    f = next(cache_env.glob("establish-*.json"))
    good = f.read_text()
    data = json.loads(good)
    data["z"] = [0.0] * len(data["z"])
    f.write_text(json.dumps(data))
    try:
        again = establish_scenario(quick_scenario, verbose=False, use_cache=True)
        assert not again.from_cache and again.converged
    finally:
        f.write_text(good)


@pytest.mark.slow
def test_bundled_scenario_reaches_onoff_profile(tmp_path, monkeypatch):
    """The Done-when of issue 5: the bundled Table 2 case converges to an on-off profile with
    equal final masses and the terminal constraints met, also when the exact on-off law is flown."""
    monkeypatch.setenv("RELORB_CACHE_DIR", str(tmp_path))
    r = establish_scenario("mazal2014-establishment", verbose=False)
    j = r.to_json()
    assert j["converged"] and j["q_final"] >= 1e6 * (1 - 1e-12)
    assert np.ptp(j["final_mass_kg"]) <= 1e-6
    # eps = 0 (the paper's cost): DSM2 is singular (gamma interior), the other two on-off
    assert r.onoff_fraction[0] > 0.99 and r.onoff_fraction[2] > 0.99 and r.degenerate
    assert r.theorem1
    assert max(j["metrics"]["dr_m"]) < 1e-3 and max(j["metrics"]["dv_mps"]) < 1e-6
    # The optimum reproduced: 57.88530 g per module (measured, q = 1e6, tol 1e-10, eps = 0). Tolerance
    # 1e-6 kg: the propellant of a module is defined only as well as Eq. 20's equal final masses hold (the
    # bound asserted above); 78x smaller than the 0.078 g that the old weight eps = 0.5 cost. The paper
    # says "approximately 60 grams" (Sec. VI.A, no exact value printed): -3.5 %.
    assert np.mean(j["propellant_kg"]) == pytest.approx(0.05788530, abs=1e-6)
    assert np.mean(j["propellant_kg"]) == pytest.approx(0.060, rel=0.05)
    # the flown on-off law (issue 11) meets its targets; DSM2 disposes in one arc from t_i
    assert j["onoff_success"] and j["onoff_mass_spread_kg"] <= 1e-6
    assert abs(r.onoff.element_miss["a_m"]) < 1e-2
    # some module disposes mass (Fig. 6a: gamma is needed to equalise the masses)
    assert [len(m["disposal_arcs"]) for m in j["command_profile"]] == [0, 1, 0]


@pytest.mark.slow
def test_closed_loop_case_without_eq18(tmp_path, monkeypatch):
    monkeypatch.setenv("RELORB_CACHE_DIR", str(tmp_path))
    r = establish_scenario("mazal2014-closed-loop", verbose=False)
    j = r.to_json()
    assert j["converged"] and np.ptp(j["final_mass_kg"]) <= 1e-6
    assert max(j["metrics"]["dr_m"]) < 1e-3
    assert r.theorem1


def test_interrupted_continuation_resumes_from_checkpoint(quick_scenario, tmp_path, monkeypatch):
    """A checkpoint at an intermediate q (as left by a killed run) is resumed, not restarted."""
    from relorb.cluster import establish as est_mod
    from relorb.cluster.continuation import solve_continuation
    from relorb.cluster.scenario import parse_cluster_scenario
    from relorb.output import write_atomic

    monkeypatch.setenv("RELORB_CACHE_DIR", str(tmp_path))
    scn = parse_cluster_scenario(quick_scenario)
    seen = []
    solve_continuation(
        scn.problem, [1.0, 10**0.5], verbose=False, on_step=lambda q, z, it: seen.append((q, z))
    )
    q_mid, z_mid = seen[-1]
    path = est_mod.checkpoint_path(scn)
    write_atomic(
        path,
        json.dumps(
            {
                "v": est_mod.CACHE_VERSION,
                "key": est_mod._problem_key(scn),
                "q": q_mid,
                "z": list(map(float, z_mid)),
                "iterations": 7,
                "solve_s": 1.0,
            }
        ),
    )
    r = establish_scenario(quick_scenario, verbose=False)
    assert not r.from_cache and r.converged
    assert r.solution.steps[0].q == pytest.approx(q_mid) and r.solution.steps[-1].q == pytest.approx(10.0)
    assert r.solution.iterations >= 7
    assert json.loads(path.read_text())["q"] == pytest.approx(10.0)


# ---- the cache is data, not trust (issue 9, security)


def test_cache_file_name_is_a_hash_of_the_problem_only(quick_scenario, cache_env, tmp_path):
    """A scenario name with path parts, an absolute path, 250 characters or a NUL byte never reaches the
    file system: the checkpoint is establish-<sha256>.json inside the cache root, whatever the name."""
    from relorb.cluster import establish as est_mod
    from relorb.cluster.scenario import parse_cluster_scenario

    text = quick_scenario.read_text()
    base = est_mod.checkpoint_path(parse_cluster_scenario(quick_scenario))
    for j, name in enumerate(("../../../x", "/tmp/evil", "n" * 250, "a\\u0000b")):
        f = tmp_path / f"s{j}.toml"
        f.write_text(text.replace('name = "quick-establishment"', f'name = "{name}"'))
        scn = parse_cluster_scenario(f)
        path = est_mod.checkpoint_path(scn)
        assert path == base  # the same problem: the same file
        assert (
            path.parent == cache_env and path.name.startswith("establish-") and len(path.name) == 10 + 64 + 5
        )


def _tampered(cache_env, change):
    f = next(cache_env.glob("establish-*.json"))
    good = f.read_text()
    data = json.loads(good)
    change(data)
    f.write_text(json.dumps(data))
    return f, good


@pytest.mark.parametrize(
    "change",
    [
        lambda d: d.update(z=d["z"][:-1]),  # wrong shape
        lambda d: d.update(z=[float("nan")] * len(d["z"])),  # not finite (json writes NaN)
        lambda d: d.update(z=[True] * len(d["z"])),  # not numbers
        lambda d: d.update(q=1e300),  # q outside the continuation
        lambda d: d.update(key="0" * 64),  # another problem's file
        lambda d: d.update(z=[x * (1 + 1e-6) for x in d["z"]]),  # plausible, but does not solve the problem
    ],
    ids=["shape", "nan", "bool", "q", "key", "residual"],
)
def test_a_tampered_checkpoint_is_not_trusted(result, quick_scenario, cache_env, change):
    from relorb.cluster import establish as est_mod
    from relorb.cluster.scenario import parse_cluster_scenario

    f, good = _tampered(cache_env, change)
    try:
        found, why = est_mod.load_checkpoint(parse_cluster_scenario(quick_scenario), f)
        assert found is None and why != "verified", why
    finally:
        f.write_text(good)
    found, why = est_mod.load_checkpoint(parse_cluster_scenario(quick_scenario), f)
    assert found is not None and why == "verified"  # the untouched file passes the same checks


def test_an_unwritable_cache_keeps_the_converged_solve(result, quick_scenario, tmp_path, monkeypatch, capsys):
    """A cache root that cannot be created (here a regular file: as a read-only directory, writing fails;
    root ignores chmod) costs the checkpoints, not the result."""
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("x")
    monkeypatch.setenv("RELORB_CACHE_DIR", str(blocker / "cluster"))
    from relorb.cluster.establish import establish
    from relorb.cluster.scenario import parse_cluster_scenario

    scn = parse_cluster_scenario(quick_scenario)
    r = establish(scn, verbose=False)
    assert r.converged and not r.from_cache
    np.testing.assert_allclose(r.solution.z, result.solution.z, rtol=1e-8, atol=1e-12)
    assert "cannot write the cache" in capsys.readouterr().err


def test_disposal_weight_selects_early_disposal(result):
    """w_g(t) = 1 - eps (1 - t/t_f), eps = 0.5, makes disposal cheaper early: every module's disposal
    centroid int t gamma dt / int gamma dt lies before t_f / 2. Measured on this q = 10 case: 2431-2619 s
    with eps = 0.5, and 2893.9-2895.7 s (t_f / 2 within 0.25 %) with eps = 0; the threshold 0.95 t_f / 2 =
    2755 s sits between them. A reversed weight (1 - eps t/t_f) moves disposal late and fails this."""
    tr, t_f = result.trajectory, result.solution.problem.t_f
    assert result.solution.problem.disposal_preference == 0.5
    for k in range(tr.gamma.shape[0]):
        total = np.trapezoid(tr.gamma[k], tr.t)
        assert total > 0, "every module of Table 2 disposes some mass at q = 10"
        centroid = np.trapezoid(tr.t * tr.gamma[k], tr.t) / total
        assert centroid < 0.95 * t_f / 2, (k, centroid)

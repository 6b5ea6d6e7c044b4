"""Closed-loop guidance under errors ([MMG14] Sec. VI.B): flight, re-planning, Eq. 67 metrics.

Fast tests use the Table 2 establishment stopped at q = 10 (``quick_scenario``, ~1 s to solve) and
the design model as truth (``DesignTruth``), whose flight integrator compiles in a few seconds;
the slow ones fly mazal2014-closed-loop in the EGM2008 + NRLMSISE-00 truth model.
"""

import math

import numpy as np
import pytest

from relorb.cluster.closed_loop import (
    ClosedLoopOptions,
    DesignTruth,
    GeopotentialMsisTruth,
    eq67_metrics,
    fly_segment,
    plan_from_solution,
    replan,
    replan_newton,
    replan_problem,
    replan_q_ladder,
    replan_q_retry_ladder,
    replan_reachability,
    replan_residual,
    run_closed_loop,
    sample_inputs,
    space_weather,
)
from relorb.cluster.establish import establish, replay_onoff
from relorb.cluster.newton import newton_solve
from relorb.cluster.scenario import parse_cluster_scenario
from relorb.cluster.shooting import propagate_modules, shooting_residual
from relorb.constants import MU_EARTH
from relorb.errors import InvalidInputError


@pytest.fixture(scope="module")
def quick(quick_scenario, cache_env):
    scn = parse_cluster_scenario(quick_scenario)
    est = establish(scn, verbose=False)
    m = scn.problem.model
    return est, DesignTruth(rho=m.rho, cd=m.cd, area=m.area)


def _zero_inputs(problem, options):
    taus = options.replan_times(problem.t_f)
    return {
        "eps_T_N": [0.0] * problem.n_modules,
        "replan_times_s": taus,
        "noise": np.zeros((len(taus), problem.n_modules, 7)).tolist(),
    }


# ------------------------------------------------------------------------------------------------
# Eq. 67 on a hand-made final state
# ------------------------------------------------------------------------------------------------


def test_eq67_metrics_on_a_hand_made_final_state(quick):
    """Module k sits at its Eq. 19 target (written out here with numpy, Delta t_1k and
    R(Delta Omega_1k)) plus known offsets: the metrics are the offsets' norms, the largest over k."""
    problem = quick[0].solution.problem
    dt = (0.1, 0.05)
    dO = (math.radians(-0.05), math.radians(-0.025))
    p = problem.__class__(
        model=problem.model, initial_states=problem.initial_states, t_f=problem.t_f, dt_1k=dt, dOmega_1k=dO
    )
    r1 = np.array([6.9e6, 1.2e5, -3.0e5])
    v1 = np.array([-150.0, 5800.0, 4600.0])
    g = MU_EARTH * r1 / np.linalg.norm(r1) ** 3

    def rot(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    offsets_r = [np.array([3.0, 4.0, 0.0]), np.array([0.0, 0.0, 12.0])]  # |.| = 5 m, 12 m
    offsets_v = [np.array([0.0, 0.2, 0.0]), np.array([0.06, 0.0, 0.08])]  # 0.2, 0.1 m/s
    masses = [7.9, 7.903, 7.8995]  # |dm| 3e-3, 5e-4 kg
    states = [np.concatenate([r1, v1, [masses[0]]])]
    for k in range(2):
        rt = rot(dO[k]) @ (r1 + v1 * dt[k] - 0.5 * g * dt[k] ** 2)
        vt = rot(dO[k]) @ (v1 - g * dt[k])
        states.append(np.concatenate([rt + offsets_r[k], vt + offsets_v[k], [masses[k + 1]]]))
    m = eq67_metrics(np.array(states), p)
    assert m["dr_m"] == pytest.approx([5.0, 12.0], abs=1e-7)  # 1e-7 m: round-off of 7e6 m coordinates
    assert m["dv_mps"] == pytest.approx([0.2, 0.1], abs=1e-10)
    assert m["dm_kg"] == pytest.approx([3e-3, 5e-4], abs=1e-12)
    assert (m["delta_r_m"], m["delta_v_mps"], m["delta_m_kg"]) == (
        max(m["dr_m"]),
        max(m["dv_mps"]),
        max(m["dm_kg"]),
    )
    # the printed Delta t_1l (the other module's shift) would miss module 3 by |v1| (0.1 - 0.05) s ~ 370 m
    wrong = rot(dO[1]) @ (r1 + v1 * dt[0] - 0.5 * g * dt[1] ** 2)
    assert np.linalg.norm(states[2][:3] - wrong) > 300.0


def test_eq67_metrics_rejects_bad_shapes(quick):
    with pytest.raises(InvalidInputError, match="final_states"):
        eq67_metrics(np.zeros((2, 7)), quick[0].solution.problem)


# ------------------------------------------------------------------------------------------------
# the flight
# ------------------------------------------------------------------------------------------------


def test_flight_in_the_design_model_reproduces_the_plan(quick):
    """No errors, truth = design model: the smoothed law flown is the TPBVP solution (its terminal
    state to < 1 mm), and the on-off law flown with events agrees with the independent scipy
    replay of :func:`replay_onoff` (< 1 cm: two integrators, event location ~1e-9 s)."""
    est, truth = quick
    sol = est.solution
    p = sol.problem
    n = p.n_modules
    yf, _, _ = propagate_modules(p, sol.z[: 7 * n].reshape(n, 7), sol.q, with_stm=False)
    y_plan = p.scaling.state_to_si(yf)
    plan = plan_from_solution(sol, 0.0, "nominal")
    seg = fly_segment(p, truth, plan, p.initial_states, 0.0, p.t_f, np.ones(n), law="smooth")
    assert np.max(np.abs(seg.truth[:, :3] - y_plan[:, :3])) < 1e-3
    assert np.max(np.abs(seg.truth[:, 6] - y_plan[:, 6])) < 1e-9
    # the plan part of the integrator is the design model too
    assert np.max(np.abs(seg.plan_states[:, :3] - y_plan[:, :3])) < 1e-3
    onoff = fly_segment(p, truth, plan, p.initial_states, 0.0, p.t_f, np.ones(n), law="onoff")
    rep = replay_onoff(est)
    assert np.max(np.abs(onoff.truth[:, :3] - rep.final_states[:, :3])) < 1e-2
    assert np.max(np.abs(onoff.truth[:, 6] - rep.final_states[:, 6])) < 1e-8
    # and it switched where the replay switched
    for k in range(n):
        assert [round(t, 3) for t, _ in onoff.switches[k]] == [round(t, 3) for t in rep.switches[k]]


def test_thrust_error_scales_thrust_and_mass_flow(quick):
    """Eq. 66 with f = (T_n + eps)/T_n on every level: a module flown with f burns f times the
    propellant of the nominal flight (mass flow of the thrust actually produced)."""
    est, truth = quick
    sol = est.solution
    p = sol.problem
    n = p.n_modules
    plan = plan_from_solution(sol, 0.0, "nominal")
    f = np.array([1.1, 1.0, 0.9])
    a = fly_segment(p, truth, plan, p.initial_states, 0.0, p.t_f, np.ones(n))
    b = fly_segment(p, truth, plan, p.initial_states, 0.0, p.t_f, f)
    used_a = p.initial_states[:, 6] - a.truth[:, 6]
    used_b = p.initial_states[:, 6] - b.truth[:, 6]
    assert used_b == pytest.approx(f * used_a, rel=1e-12)
    assert np.max(np.abs(b.truth[1] - a.truth[1])) == 0.0  # f = 1: the same flight, bit for bit
    assert np.linalg.norm(b.truth[0, :3] - a.truth[0, :3]) > 100.0


# ------------------------------------------------------------------------------------------------
# re-planning, failures, determinism
# ------------------------------------------------------------------------------------------------


def test_failed_replan_keeps_the_previous_plan_and_is_recorded(quick):
    """An impossible tolerance makes every re-plan fail: each is recorded with Newton's message,
    and the flight is the open loop's (the previous plan is kept) to integration round-off."""
    est, truth = quick
    p = est.solution.problem
    o = ClosedLoopOptions(
        replan_s=p.t_f / 2,
        replan_q=0.0,
        replan_tol=1e-30,
        replan_direct_iter=1,
        replan_max_iter=1,
        replan_step=1.0,
        replan_min_step=1.0,
    )
    inputs = _zero_inputs(p, o)
    inputs["eps_T_N"] = [0.001, -0.002, 0.0]
    closed = run_closed_loop(est.solution, inputs, "closed", o, truth=truth)
    opened = run_closed_loop(est.solution, inputs, "open", o, truth=truth)
    rec = closed.record()
    assert rec["replans"] == 1 and rec["replans_failed"] == 1
    (fail,) = rec["replan_failures"]
    assert fail["tau_s"] == p.t_f / 2 and not fail["converged"]
    assert "max iterations" in fail["message"] and "homotopy" in fail["message"]
    assert np.max(np.abs(closed.final_states[:, :3] - opened.final_states[:, :3])) < 1e-4
    assert opened.record()["replans"] == 0


def test_run_is_deterministic_from_its_inputs(quick):
    """Same inputs -> the same record (bit for bit); sample_inputs is a pure function of the generator."""
    est, truth = quick
    p = est.solution.problem
    o = ClosedLoopOptions(replan_s=p.t_f / 2, replan_q=0.0)  # re-plans at the nominal q (10: fast)
    a = sample_inputs(np.random.default_rng(7), p, o)
    b = sample_inputs(np.random.default_rng(7), p, o)
    assert a == b
    assert len(a["noise"]) == 1 and len(a["eps_T_N"]) == p.n_modules
    r1 = run_closed_loop(est.solution, a, "closed", o, truth=truth).record()
    r2 = run_closed_loop(est.solution, b, "closed", o, truth=truth).record()
    timings = ("run_s", "cpu_s", "replan_failures")  # replan_failures holds each re-plan's solve_s
    keep = [k for k in r1 if not k.startswith("replan_s") and k not in timings]
    assert {k: r1[k] for k in keep} == {k: r2[k] for k in keep}
    assert r1["replans"] == 1


def test_closed_loop_corrects_a_thrust_error_in_the_design_model(quick):
    """Truth = design model, no noise, one module 5 % hot: one re-plan halfway cuts the Eq. 67
    position miss (the remaining error is the thrust flown after the re-plan)."""
    est, truth = quick
    p = est.solution.problem
    o = ClosedLoopOptions(replan_s=p.t_f / 2, replan_q=0.0)
    inputs = _zero_inputs(p, o)
    inputs["eps_T_N"] = [0.05 * p.model.thrust_n, 0.0, 0.0]
    closed = run_closed_loop(est.solution, inputs, "closed", o, truth=truth)
    opened = run_closed_loop(est.solution, inputs, "open", o, truth=truth)
    assert closed.replans_failed == 0, closed.replans
    assert closed.metrics["delta_r_m"] < 0.5 * opened.metrics["delta_r_m"]


def test_options_and_inputs_are_validated(quick):
    est, truth = quick
    p = est.solution.problem
    with pytest.raises(InvalidInputError, match="replan_s"):
        ClosedLoopOptions(replan_s=0.0)
    with pytest.raises(InvalidInputError, match="unknown closed-loop option"):
        ClosedLoopOptions.from_dict({"replan_every": 60})
    assert ClosedLoopOptions(replan_s=1160.0).replan_times(5800.0) == [1160.0, 2320.0, 3480.0, 4640.0]
    o = ClosedLoopOptions(replan_s=p.t_f / 2)
    inputs = _zero_inputs(p, ClosedLoopOptions(replan_s=p.t_f / 3))
    with pytest.raises(InvalidInputError, match="same replan_s"):
        run_closed_loop(est.solution, inputs, "closed", o, truth=truth)
    with pytest.raises(InvalidInputError, match="mode"):
        run_closed_loop(est.solution, inputs, "half-open", o, truth=truth)
    bad = dict(_zero_inputs(p, o), eps_T_N=[-1.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="T_n \\+ eps"):
        run_closed_loop(est.solution, bad, "open", o, truth=truth)


def test_replan_problem_keeps_the_disposal_weight_in_absolute_time(quick):
    """w_g(t) = 1 - eps (1 - t / t_f) of the nominal problem equals the re-posed problem's weight
    at t - tau: eps' = eps (t_f - tau) / t_f."""
    p = quick[0].solution.problem
    tau = 0.3 * p.t_f
    q = replan_problem(p, p.initial_states, tau)
    assert q.t_f == pytest.approx(p.t_f - tau)
    for t in (tau, 0.5 * p.t_f, p.t_f):
        w_nom = 1 - p.disposal_preference * (1 - t / p.t_f)
        w_re = 1 - q.disposal_preference * (1 - (t - tau) / q.t_f)
        assert w_re == pytest.approx(w_nom, abs=1e-15)


def _perturbed_replan(sol, tau_frac=0.4, dr_m=200.0):
    """The nominal plan flown (design model) to tau, then its state moved by dr_m along x of each
    module: (tau, plan states, plan costates, measured states)."""
    p = sol.problem
    n = p.n_modules
    tau = tau_frac * p.t_f
    m = p.model
    seg = fly_segment(
        p, DesignTruth(rho=m.rho, cd=m.cd, area=m.area), plan_from_solution(sol, 0.0, "nominal"),
        p.initial_states, 0.0, tau, np.ones(n),
    )
    y_hat = seg.plan_states.copy()
    y_hat[:, 0] += dr_m
    return tau, seg.plan_states, seg.plan_costates, y_hat


def test_replan_residual_at_its_tolerance_matches_the_solver_core(quick):
    """The re-plans' shooting at Taylor tolerance 1e-10 gives the solver core's residual (1e-14)
    to below the re-plan's Newton tolerance (1e-9 canonical, 7 mm: the Eq. 41 noise is 5 m), and
    its Jacobian to 1e-6 relative; int_tol None is the solver core itself."""
    sol = quick[0].solution
    tau, yp, lp, y_hat = _perturbed_replan(sol)
    pr = replan_problem(sol.problem, y_hat, tau)
    z = np.concatenate([pr.scaling.costate_to_nd(lp).ravel(), sol.nu_elem])
    f_ref, j_ref = shooting_residual(pr, z, sol.q)
    f, j = replan_residual(pr, z, sol.q, int_tol=1e-10)
    assert np.max(np.abs(f - f_ref)) < 1e-9
    assert np.max(np.abs(j - j_ref)) < 1e-6 * np.max(np.abs(j_ref))
    f_plain, none = replan_residual(pr, z, sol.q, with_jac=False, int_tol=1e-10)
    assert none is None and np.max(np.abs(f_plain - f_ref)) < 1e-9
    f_core, _ = replan_residual(pr, z, sol.q, int_tol=None)
    assert np.array_equal(f_core, f_ref)


def test_replan_newton_converges_like_the_solver_core_with_fewer_jacobians(quick):
    """From the plan's costates after a 200 m displacement: replan_newton reaches the solution of
    newton_solve (same tolerance); with chord steps it integrates fewer Jacobians than iterations + 1,
    without them one per accepted iterate; the counts are reported."""
    sol = quick[0].solution
    tau, yp, lp, y_hat = _perturbed_replan(sol)
    pr = replan_problem(sol.problem, y_hat, tau)
    z0 = np.concatenate([pr.scaling.costate_to_nd(lp).ravel(), sol.nu_elem])
    ref = newton_solve(pr, z0, sol.q, tol=1e-10, max_iter=25, levenberg_marquardt=False)
    assert ref.converged
    for chord in (0.0, 0.5):
        counts = {}
        r = replan_newton(pr, z0, sol.q, 1e-10, 25, chord=chord, counts=counts)
        assert r.converged and r.residual <= 1e-10, r
        assert np.max(np.abs(r.z - ref.z)) < 1e-6 * max(1.0, np.max(np.abs(ref.z)))
        assert counts["residuals"] >= r.iterations
        if chord == 0.0:
            assert counts["jacobians"] == r.iterations + 1
        else:
            assert counts["jacobians"] <= r.iterations + 1
    # a budget too small is reported, not raised
    short = replan_newton(pr, z0, sol.q, 1e-30, 1)
    assert not short.converged and short.message == "max iterations"


def test_replan_q_ladder_and_its_path(quick):
    """The ladder is [replan_q_start, q] only below q; a re-plan at q = 30 from the q = 10 plan goes
    through q = 10 and says so; the solution meets the tolerance at q = 30."""
    assert replan_q_ladder(1e3, ClosedLoopOptions()) == [100.0, 1e3]
    assert replan_q_ladder(10.0, ClosedLoopOptions()) == [10.0]
    assert replan_q_ladder(1e3, ClosedLoopOptions(replan_q_start=0.0)) == [1e3]
    sol = quick[0].solution
    tau, yp, lp, y_hat = _perturbed_replan(sol)
    o = ClosedLoopOptions(replan_q_start=10.0)
    new, rec = replan(sol.problem, y_hat, tau, yp, lp, 30.0, sol.nu_elem, o)
    assert rec.converged and new is not None, rec
    assert rec.message.startswith("direct (q 10 -> 30)")
    assert rec.residual <= o.replan_tol and new.q == 30.0
    assert rec.jacobians >= 2 and rec.residuals >= 1
    f, _ = shooting_residual(new.problem, new.z, 30.0, with_jac=False)
    assert np.max(np.abs(f)) < 2 * o.replan_tol  # also at the solver core's tolerance
    with pytest.raises(InvalidInputError, match="replan_chord"):
        ClosedLoopOptions(replan_chord=1.0)


def test_replan_q_retry_ladder():
    """The second ladder climbs by 10 from replan_q_retry to q; none when it would not start lower."""
    assert replan_q_retry_ladder(1e3, ClosedLoopOptions()) == [10.0, 100.0, 1e3]
    assert replan_q_retry_ladder(1e3, ClosedLoopOptions(replan_q_retry=30.0)) == [30.0, 300.0, 1e3]
    assert replan_q_retry_ladder(1e3, ClosedLoopOptions(replan_q_retry=0.0)) == []
    assert replan_q_retry_ladder(1e3, ClosedLoopOptions(replan_q_retry=100.0)) == []
    assert replan_q_retry_ladder(10.0, ClosedLoopOptions()) == []  # q = 10: the first ladder is [10]
    with pytest.raises(InvalidInputError, match="replan_q_retry"):
        ClosedLoopOptions(replan_q_retry=-1.0)


def _plan_at(sol, tau):
    p = sol.problem
    m = p.model
    seg = fly_segment(
        p, DesignTruth(rho=m.rho, cd=m.cd, area=m.area), plan_from_solution(sol, 0.0, "nominal"),
        p.initial_states, 0.0, tau, np.ones(p.n_modules),
    )
    return seg.plan_states, seg.plan_costates


def test_reachability_of_the_plan_itself_and_of_a_displaced_module(quick):
    """From the plan's own state the plan reaches Eqs. 19-20, so the check must call it reachable
    at every horizon (no false alarm); its coasting miss agrees with an independent scipy coast of
    Eq. 15. 30 m off with 40 s to go needs ~0.065 m/s^2 RMS: out of reach, the re-plan is skipped
    with the message, and Newton without the check does not converge either."""
    from scipy.integrate import solve_ivp

    from relorb.cluster.hamiltonian import relative_target
    from relorb.cluster.model import design_rhs

    sol = quick[0].solution
    nom = sol.problem
    for left in (40.0, 100.0, 400.0):
        tau = nom.t_f - left
        yp, lp = _plan_at(sol, tau)
        rch = replan_reachability(replan_problem(nom, yp, tau), sol.q)
        assert rch.reachable, rch
        assert rch.horizon_s == pytest.approx(left)
        assert all(a < b for a, b in zip(rch.dv_need, rch.dv_avail))
    # coasting miss against scipy (left = 400 s)
    yf = [
        solve_ivp(
            lambda t, y: design_rhs(y, 0.0, 0.0, 0.0, 0.0, nom.model), (0, 400.0), yp[k],
            method="DOP853", rtol=1e-12, atol=1e-9,
        ).y[:, -1]
        for k in range(nom.n_modules)
    ]
    rt, _ = relative_target(
        yf[0][:3], yf[0][3:6], nom.dt_1k[0], math.cos(nom.dOmega_1k[0]), math.sin(nom.dOmega_1k[0]),
        nom.model.mu,
    )
    assert rch.miss_r[0] == pytest.approx(np.linalg.norm(np.array(rt) - yf[1][:3]), abs=1e-3)
    # module 2 moved by 30 m with 40 s to go
    tau = nom.t_f - 40.0
    yp, lp = _plan_at(sol, tau)
    y_hat = yp.copy()
    y_hat[1, 0] += 30.0
    rch = replan_reachability(replan_problem(nom, y_hat, tau), sol.q)
    assert not rch.reachable and rch.dv_need[0] > rch.dv_avail[0]
    assert rch.message.startswith("target unreachable in the remaining 40 s: module 2")
    new, rec = replan(nom, y_hat, tau, yp, lp, sol.q, sol.nu_elem, ClosedLoopOptions())
    assert new is None and not rec.converged and rec.iterations == 0 and rec.jacobians == 0
    assert rec.message.startswith("skipped: target unreachable") and rec.residual > 1e-6
    o = ClosedLoopOptions(replan_reach_check=False, replan_direct_iter=10, replan_max_iter=4)
    new2, rec2 = replan(nom, y_hat, tau, yp, lp, sol.q, sol.nu_elem, o)
    assert new2 is None and not rec2.converged and rec2.iterations > 0, rec2


def test_space_weather_and_truth_epoch():
    f107, f107a, ap = space_weather(
        __import__("datetime").datetime(2024, 3, 1, tzinfo=__import__("datetime").timezone.utc)
    )
    assert 60 < f107 < 400 and 60 < f107a < 400 and 0 <= ap < 400
    with pytest.raises(InvalidInputError, match="space-weather"):
        GeopotentialMsisTruth(epoch="1900-01-01T00:00:00")
    with pytest.raises(InvalidInputError, match="ISO"):
        GeopotentialMsisTruth(epoch="March 2024")


# ------------------------------------------------------------------------------------------------
# slow: the Sec. VI.B scenario in the EGM2008 + NRLMSISE-00 truth model
# ------------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_truth_model_density_against_pymsis():
    """heyoka's thermoNET NRLMSISE-00 against pymsis (the reference implementation) at a point of
    the maneuver: within 15 % (the thermoNET's published fit error is a few %)."""
    pymsis = pytest.importorskip("pymsis")
    import heyoka as hy

    tr = GeopotentialMsisTruth()
    r = [hy.expression(6.6e6), hy.expression(1.5e6), hy.expression(2.0e6)]
    rho = hy.cfunc([tr.density_expr(r, hy.expression(0.0))], [])([])[0]
    theta = tr.theta0
    xe = math.cos(theta) * 6.6e6 + math.sin(theta) * 1.5e6
    ye = math.cos(theta) * 1.5e6 - math.sin(theta) * 6.6e6
    geo = hy.cfunc(hy.model.cart2geo([hy.expression(xe), hy.expression(ye), hy.expression(2.0e6)]), [])([])
    f107, f107a, ap = space_weather(tr._epoch)
    out = pymsis.calculate(
        np.datetime64("2024-03-01T00:00"),
        math.degrees(geo[2]),
        math.degrees(geo[1]),
        geo[0] / 1e3,
        f107s=[f107],
        f107as=[f107a],
        aps=[[ap] * 7],
        version=0,
    )
    ref = float(np.squeeze(out)[pymsis.Variable.MASS_DENSITY])
    assert rho == pytest.approx(ref, rel=0.15)


@pytest.mark.slow
def test_closed_loop_beats_open_loop_in_the_truth_model(cache_env):
    """[MMG14] Fig. 8 in small: two runs of mazal2014-closed-loop (1160 s re-plans, Eq. 41 noise,
    Eq. 66 thrust errors) in EGM2008 10x10 + NRLMSISE-00: the closed loop has the smaller Eq. 67
    position and velocity misses in each run."""
    scn = parse_cluster_scenario("mazal2014-closed-loop")
    sol = establish(scn, verbose=False).solution
    o = ClosedLoopOptions()
    for seed in (1, 2):
        inputs = sample_inputs(np.random.default_rng(seed), sol.problem, o)
        opened = run_closed_loop(sol, inputs, "open", o)
        closed = run_closed_loop(sol, inputs, "closed", o)
        assert closed.record()["replans"] == 4
        assert closed.metrics["delta_r_m"] < opened.metrics["delta_r_m"], (
            seed,
            closed.to_json(),
            opened.metrics,
        )
        assert closed.metrics["delta_v_mps"] < opened.metrics["delta_v_mps"]


def test_fig8_histograms_from_a_campaign_table(tmp_path):
    """Fig. 8 from record dicts: successful records of each mode, the failed one left out."""
    from relorb.report.closed_loop import fig8_figure

    rows = [
        {"mode": "open", "success": True, "delta_r_m": 900.0, "delta_v_mps": 1.0, "delta_m_kg": 5e-3},
        {"mode": "closed", "success": True, "delta_r_m": 40.0, "delta_v_mps": 0.05, "delta_m_kg": 1e-4},
        {"mode": "closed", "success": False, "delta_r_m": 1e9, "delta_v_mps": 1e9, "delta_m_kg": 1e9},
    ]
    drawn = fig8_figure(rows, tmp_path / "fig8.png")
    assert (tmp_path / "fig8.png").stat().st_size > 1000
    assert drawn["delta_r_m"] == {"open": [900.0], "closed": [40.0]}


@pytest.mark.slow
def test_reproduce_topic_runs_a_campaign_and_draws_fig8(tmp_path, cache_env):
    """The ``closed-loop`` topic of ``relorb reproduce`` on one run (the real topic runs 22)."""
    from relorb.report.closed_loop import FIG8, section

    sec = section(tmp_path, n_runs=1)
    assert sec.summary["runs"] == 1 and sec.summary["replans"] == 4
    assert (tmp_path / FIG8).exists() and FIG8 in sec.markdown
    assert (
        sec.summary["metrics"]["delta_r_m"]["closed"]["max"]
        < sec.summary["metrics"]["delta_r_m"]["open"]["max"]
    )


def test_campaign_kind_is_registered_and_takes_the_closed_loop_scenario():
    from relorb.campaign.kinds import get_kind, kind_for_scenario, report_for
    from relorb.scenarios import load_scenario

    kind = get_kind("cluster-closed-loop")
    assert kind.modes == ("open", "closed")
    for col in ("delta_r_m", "delta_v_mps", "delta_m_kg", "replans", "replans_failed"):
        assert col in kind.columns
    assert kind.accepts(load_scenario("mazal2014-closed-loop"))
    assert not kind.accepts(load_scenario("mazal2014-establishment"))
    assert kind_for_scenario(load_scenario("mazal2014-closed-loop")) is kind
    assert report_for("cluster-closed-loop") is not None

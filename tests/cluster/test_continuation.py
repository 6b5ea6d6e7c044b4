"""Tests of the smoothing continuation ([MMG14] Eqs. 36-37) and the warm re-solve."""

import numpy as np
import pytest

from relorb.cluster.continuation import default_schedule, resolve, solve_continuation
from relorb.cluster.first_guess import linearised_guess
from relorb.cluster.trajectory import sample_solution
from relorb.errors import ConvergenceError

TOL = 1e-10


def test_no_convergence_is_an_error(problem):
    z0 = linearised_guess(problem, 1.0)
    with pytest.raises(ConvergenceError):
        solve_continuation(problem, [1.0, 10.0], z0=z0 * 0.0 + 1e3, max_iter=2, verbose=False)


def test_continuation_converges_at_every_q(low_q):
    assert low_q.converged
    qs = [s.q for s in low_q.steps if s.converged]
    assert qs[-1] == pytest.approx(100.0)
    assert all(s.residual <= TOL for s in low_q.steps if s.converged)
    assert np.all(np.diff(qs) > 0)


def test_warm_resolve_from_perturbed_state(low_q, problem):
    y = np.array(problem.initial_states)
    y[:, :3] += np.array([30.0, -20.0, 10.0])
    y[:, 3:6] += 0.01
    p2 = problem.with_initial_states(y)
    sol = resolve(low_q, p2, tol=TOL)
    assert sol.converged and sol.iterations <= 6


@pytest.mark.slow
def test_full_continuation_reaches_onoff(problem):
    sol = solve_continuation(problem, default_schedule(1.0, 1e4, 2), tol=TOL, verbose=False)
    assert sol.q == pytest.approx(1e4) and sol.converged
    tr = sample_solution(sol)
    crisp = [np.mean((tr.sigma[k] < 1e-2) | (tr.sigma[k] > 1 - 1e-2)) for k in range(problem.n_modules)]
    # at the paper's cost (disposal_preference = 0) the module that must dispose of surplus propellant
    # is singular ([MMG14] Eq. 17 degenerate, docs/cluster.md): its sigma stays interior; the others are
    # on-off. The flown law of the singular module comes from the switching-time polish (test_onoff.py)
    assert sum(c > 0.95 for c in crisp) == problem.n_modules - 1, crisp
    assert min(crisp) < 0.5, crisp
    m_f = tr.states[:, -1, 6]
    assert np.ptp(m_f) <= 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["I", "V"])
def test_other_thruster_modes_converge(problem, mode):
    """Table 1: Mode I (T = sqrt2 T_n for C = 2 T_n) and Mode V (no disposal) solve too; Mode I
    pays about sqrt(2) more propellant than Modes IV/V for the same maneuver."""
    from dataclasses import replace

    p = replace(problem, model=problem.model.with_(mode=mode))
    sol = solve_continuation(p, [1.0, 10**0.5, 10.0, 10**1.5, 100.0], tol=TOL, verbose=False)
    tr = sample_solution(sol, 5801)
    prop = tr.states[:, 0, 6] - tr.states[:, -1, 6]
    assert np.ptp(prop) <= 1e-6
    if mode == "V":  # D = 0: all the propellant goes through engine E1, int sigma C dt / (Isp g0)
        t_k, c_k, d_k = p.model.levels
        scale = c_k / p.model.exhaust_velocity
        thrust_only = np.trapezoid(tr.sigma, tr.t, axis=1) * scale
        # tolerance: the trapezoid's own error, estimated by Richardson from the same samples at twice the
        # step (error(h) ~ (T_h - T_2h) / 3, so 1x the difference is a 3x margin), plus the 1e-9 kg floor of
        # the heyoka mass integration (tol 1e-14 on ~6 kg, with the Eq. 20 equal-mass residual of 1e-9)
        coarse = np.trapezoid(tr.sigma[:, ::2], tr.t[::2], axis=1) * scale
        bound = np.abs(thrust_only - coarse) + 1e-9
        assert np.all(np.abs(thrust_only - prop) <= bound), (thrust_only - prop, bound)
    ref = solve_continuation(problem, [1.0, 10**0.5, 10.0, 10**1.5, 100.0], tol=TOL, verbose=False)
    tr_ref = sample_solution(ref, 101)
    prop_ref = tr_ref.states[0, 0, 6] - tr_ref.states[0, -1, 6]
    if mode == "I":
        assert 1.2 < prop[0] / prop_ref < 1.5


def _flown_mass(problem, sol):
    from relorb.cluster.shooting import propagate_modules

    n = problem.n_modules
    Yf, _, _ = propagate_modules(problem, sol.z[: 7 * n].reshape(n, 7), sol.q, with_stm=False)
    return problem.scaling.state_to_si(Yf)[:, 6]


def test_adaptive_continuation_reaches_the_fixed_schedule_solution(low_q, problem):
    """Adaptive steps in log q (secant predictor, Broyden) against the fixed 2-per-decade schedule with
    exact Newton, to q = 100 on Table 2: the same final q, fewer steps, and the same solution to the
    solver tolerance (the root distance allowed by |F| <= 1e-10, and the final masses to 1e-9 kg)."""
    from relorb.cluster.shooting import shooting_residual

    sched = [1.0, 10**0.5, 10.0, 10**1.5, 100.0]
    fixed = solve_continuation(problem, sched, tol=TOL, verbose=False, jacobian="exact")
    ad = solve_continuation(problem, sched, tol=TOL, verbose=False, adaptive=True)
    assert fixed.converged and ad.converged and ad.boundary_residual <= TOL
    assert ad.q == pytest.approx(100.0)
    assert len(ad.steps) < len(fixed.steps)
    assert all(a.q < b.q for a, b in zip(ad.steps, ad.steps[1:]) if a.converged and b.converged)
    _, J = shooting_residual(problem, fixed.z, 100.0)
    bound = np.linalg.norm(np.linalg.inv(J), ord=np.inf) * 2 * TOL
    assert np.max(np.abs(ad.z - fixed.z)) <= bound
    assert np.max(np.abs(_flown_mass(problem, ad) - _flown_mass(problem, fixed))) <= 1e-9
    # the Broyden continuation of the shared fixture (fixed schedule) is the same solution too
    assert np.max(np.abs(low_q.z - fixed.z)) <= bound


def test_adaptive_continuation_failure_is_reported(problem):
    z0 = linearised_guess(problem, 1.0)
    with pytest.raises(ConvergenceError):
        solve_continuation(problem, [1.0, 10.0], z0=z0 * 0.0 + 1e3, max_iter=2, verbose=False, adaptive=True)


@pytest.mark.slow
def test_adaptive_continuation_reaches_the_eps0_optimum_on_table2(problem):
    """To q = 1e6 and through the on-off polish: the adaptive Broyden continuation and the previous method
    (exact Newton, 2 steps per decade) give the same flown propellant, the eps = 0 optimum of Table 2
    (57.8852 g per module, docs/cluster.md), to 1e-9 kg, and the flown law meets issue 11's targets."""
    from relorb.cluster.onoff import polish_onoff

    n = problem.n_modules
    sched = default_schedule(1.0, 1e6, 2)
    out = []
    for kw in ({"jacobian": "exact"}, {"adaptive": True}):
        sol = solve_continuation(problem, sched, tol=TOL, verbose=False, **kw)
        assert sol.converged and sol.q == pytest.approx(1e6)
        pol = polish_onoff(problem, sol.z[: 7 * n].reshape(n, 7), q=sol.q, singular=(1,))
        assert pol.success
        out.append((sol, problem.initial_states[:, 6] - pol.final_states[:, 6]))
    (fixed, prop_f), (ad, prop_a) = out
    assert len(ad.steps) < len(fixed.steps)
    assert np.max(np.abs(prop_a - prop_f)) <= 1e-9
    assert np.mean(prop_a) == pytest.approx(0.0578852, abs=2e-7)

"""Tests of the single shooting of [MMG14] Sec. IV.B: the variational Jacobian, the terminal
constraints, transversality, and the compiled module equations against scipy."""

import math

import numpy as np
import pytest

from relorb.cluster.first_guess import linearised_guess
from relorb.cluster.hamiltonian import eccentricity, inclination, semi_major_axis, terminal_phi
from relorb.cluster.problem import module_params_canonical, params_from_pars
from relorb.cluster.shooting import propagate_modules, shooting_residual


def test_variational_jacobian_matches_central_differences(problem):
    z = linearised_guess(problem, 1.0)
    F, J = shooting_residual(problem, z, 10.0)
    rng = np.random.default_rng(0)
    for _ in range(2):
        d = rng.normal(size=z.size)
        d /= np.linalg.norm(d)
        h = 1e-5  # smaller steps hit the adaptive-step noise of the integration (~1e-12 / h)
        Fp, _ = shooting_residual(problem, z + h * d, 10.0, with_jac=False)
        Fm, _ = shooting_residual(problem, z - h * d, 10.0, with_jac=False)
        fd = (Fp - Fm) / (2 * h)
        assert np.max(np.abs(J @ d - fd)) < 1e-6 * max(1.0, np.max(np.abs(fd)))


def test_terminal_constraints_and_equal_masses(low_q, problem):
    n = problem.n_modules
    sc = problem.scaling
    Yf, Lf, _ = propagate_modules(problem, low_q.z[: 7 * n].reshape(n, 7), low_q.q, with_stm=False)
    s = sc.state_to_si(Yf)
    mu = problem.model.mu
    assert abs(semi_major_axis(s[0, :3], s[0, 3:6], mu) - problem.a_D) < 1e-3  # m
    assert abs(eccentricity(s[0, :3], s[0, 3:6], mu) - problem.e_D) < 1e-9
    assert abs(inclination(s[0, :3], s[0, 3:6]) - problem.i_D) < 1e-9
    assert np.max(np.abs(s[:, 6] - s[0, 6])) <= 1e-6  # kg
    from relorb.cluster.hamiltonian import terminal_metrics

    dr, dv, dm = terminal_metrics(s, problem.dt_1k, problem.dOmega_1k, mu)
    assert max(dr) < 1e-3 and max(dv) < 1e-6 and max(dm) < 1e-6
    # Theorem 1: a_k(t_f) > a_1(t_f)
    a = [semi_major_axis(s[k, :3], s[k, 3:6], mu) for k in range(n)]
    assert all(a[k] > a[0] for k in range(1, n))


def test_transversality_holds_at_the_solution(low_q, problem):
    """Eq. 35: lambda_1(t_f) = dPhi/dy_1 with nu_k = lambda_k(t_f), checked by central differences
    of the numpy Phi (independent of the heyoka residual function)."""
    n = problem.n_modules
    Yf, Lf, _ = propagate_modules(problem, low_q.z[: 7 * n].reshape(n, 7), low_q.q, with_stm=False)
    sc = problem.scaling
    targets = {"a": problem.a_D / sc.length, "e": problem.e_D, "i": problem.i_D}
    dt = [v / sc.time for v in problem.dt_1k]
    co = [math.cos(v) for v in problem.dOmega_1k]
    so = [math.sin(v) for v in problem.dOmega_1k]
    nu = list(low_q.nu_elem)
    nu_k = [Lf[k] for k in range(1, n)]
    for i in range(7):
        h = 1e-7
        yp, ym = Yf.copy(), Yf.copy()
        yp[0, i] += h
        ym[0, i] -= h
        g = (
            terminal_phi(yp, nu, nu_k, targets, dt, co, so, 1.0, problem.constraints)
            - terminal_phi(ym, nu, nu_k, targets, dt, co, so, 1.0, problem.constraints)
        ) / (2 * h)
        assert Lf[0, i] == pytest.approx(g, rel=1e-5, abs=1e-7)


def test_heyoka_integration_matches_scipy(low_q, problem):
    """The compiled module system (Eqs. 15, 25, 36-37) against scipy DOP853 on the numpy version of
    the same equations: an independent check of the integrator and of the expression build."""
    from scipy.integrate import solve_ivp

    from relorb.cluster.hamiltonian import module_system

    n = problem.n_modules
    sc = problem.scaling
    pars = module_params_canonical(problem, low_q.q)
    y0 = sc.state_to_nd(problem.initial_states)
    lam0 = low_q.z[: 7 * n].reshape(n, 7)
    Yf, Lf, _ = propagate_modules(problem, lam0, low_q.q, with_stm=False)
    k = 1

    def rhs(t, x):
        return np.array(module_system(x[:7], x[7:], params_from_pars(pars, t), smooth=True))

    r = solve_ivp(
        rhs,
        (0.0, problem.t_f / sc.time),
        np.concatenate([y0[k], lam0[k]]),
        method="DOP853",
        rtol=1e-12,
        atol=1e-13,
    )
    np.testing.assert_allclose(r.y[:7, -1], Yf[k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.y[7:, -1], Lf[k], rtol=1e-7, atol=1e-8)


def test_loose_jacobian_keeps_the_accurate_residual(low_q, problem):
    """``jac_tol``: the residual is the plain integration's at INTEGRATOR_TOL (bit for bit) and the
    Jacobian from the variational equations at 1e-8 agrees with the 1e-14 one to ~1e-6 relative."""
    F0, J0 = shooting_residual(problem, low_q.z, low_q.q)
    Fp, _ = shooting_residual(problem, low_q.z, low_q.q, with_jac=False)
    F1, J1 = shooting_residual(problem, low_q.z, low_q.q, jac_tol=1e-8)
    assert np.array_equal(F1, Fp)
    assert np.max(np.abs(F1 - F0)) < 1e-11
    assert np.max(np.abs(J1 - J0)) <= 1e-6 * np.max(np.abs(J0))


@pytest.mark.parametrize("with_stm", [False, True])
def test_step_budget_stops_an_integration_and_reports_it(low_q, problem, monkeypatch, with_stm):
    """An integration that needs more than MAX_STEPS Taylor steps is stopped and reported (a line search
    then rejects the point) instead of running on: Table 2 at q = 100 needs more than 10 steps."""
    import relorb.cluster.shooting as sh
    from relorb.errors import ConvergenceError

    n = problem.n_modules
    lam0 = low_q.z[: 7 * n].reshape(n, 7)
    sh.propagate_modules(problem, lam0, low_q.q, with_stm=with_stm)  # within the default budget
    monkeypatch.setattr(sh, "MAX_STEPS", 10)
    with pytest.raises(ConvergenceError, match="step budget 10"):
        sh.propagate_modules(problem, lam0, low_q.q, with_stm=with_stm)

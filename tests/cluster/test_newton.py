"""Tests of the damped Newton solve from the linearised first guess."""

import numpy as np

from relorb.cluster.first_guess import linearised_guess
from relorb.cluster.newton import newton_solve

TOL = 1e-10


def test_newton_from_linearised_guess_converges_quadratically(problem):
    z0 = linearised_guess(problem, 1.0)
    r = newton_solve(problem, z0, 1.0, tol=TOL)
    assert r.converged and r.residual <= TOL
    h = np.array(r.history)
    assert np.all(np.diff(h) < 0), h  # residual decreasing at every iteration
    assert r.iterations <= 8
    # quadratic tail: the last decrease is much larger than the first
    assert h[-1] / h[-2] < 1e-2


def test_broyden_reaches_the_exact_newton_solution_with_fewer_jacobians(problem):
    """Quasi-Newton (one variational Jacobian at tol 1e-8, then Broyden updates and residual-only
    integrations at 1e-14) converges to the root of exact Newton: the same canonical residual tolerance,
    and unknowns within what that tolerance allows (the Newton step of the converged residual)."""
    z0 = linearised_guess(problem, 1.0)
    ex = newton_solve(problem, z0, 1.0, tol=TOL)
    br = newton_solve(problem, z0, 1.0, tol=TOL, jacobian="broyden")
    assert ex.converged and br.converged and br.residual <= TOL
    assert br.jacobians < ex.jacobians
    # the distance between the two roots is bounded by ||J^-1|| (|F_ex| + |F_br|)
    from relorb.cluster.shooting import shooting_residual

    _, J = shooting_residual(problem, ex.z, 1.0)
    bound = np.linalg.norm(np.linalg.inv(J), ord=np.inf) * 2 * TOL
    assert np.max(np.abs(br.z - ex.z)) <= bound, (np.max(np.abs(br.z - ex.z)), bound)


def test_unknown_jacobian_mode_is_an_input_error(problem):
    import pytest

    from relorb.errors import InvalidInputError

    with pytest.raises(InvalidInputError):
        newton_solve(problem, linearised_guess(problem, 1.0), 1.0, jacobian="secant")

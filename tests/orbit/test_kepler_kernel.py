"""orbit.kepler.true_from_mean_kernel: the unchecked one-eccentricity Kepler solve of the optimum's hot
loops returns the same bits as the checked true_from_mean and keeps its convergence check."""

import numpy as np
import pytest

from relorb.errors import ConvergenceError
from relorb.orbit.kepler import mean_from_true, true_from_mean, true_from_mean_kernel


@pytest.mark.parametrize("e", [0.0, 0.05, 0.25, 0.72, 0.85, 0.99])
def test_kernel_equals_the_checked_solve(e):
    M = np.random.default_rng(3).uniform(-60.0, 60.0, 500)
    nu = true_from_mean_kernel(M, e)
    assert np.array_equal(nu, true_from_mean(M, e))
    assert np.allclose(mean_from_true(nu, e), M, atol=1e-10)


def test_kernel_reports_a_failed_solve():
    with pytest.raises(ConvergenceError):
        true_from_mean_kernel(np.array([2.0, 3.0]), 0.99, max_iter=1)

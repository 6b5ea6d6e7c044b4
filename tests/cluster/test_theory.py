"""Numerical checks of Theorem 1 ([MMG14], Eqs. 43-63) and its corrections."""

import math

import numpy as np
import pytest

from relorb.cluster.theory import (
    THEOREM1_E_MAX,
    THEOREM1_E_MAX_PAPER,
    beta,
    theorem1_da,
    xi_corrected,
    xi_paper,
)
from relorb.orbit.elements import state_elements_to_cartesian
from relorb.orbit.kepler import mean_from_true


def _state(e, f, a=8000e3):
    return state_elements_to_cartesian([a, e, 0.9, 0.1, 0.2, float(mean_from_true(f, e))])


@pytest.mark.parametrize("e", [0.001, 0.0035, 0.05, 0.3])
@pytest.mark.parametrize("f_deg", [0.0, 50.1, 120.0, 200.0, 300.0])
def test_corrected_eq51_matches_exact_da(e, f_deg):
    s = _state(e, math.radians(f_deg))
    exact, paper, corr = theorem1_da(s[:3], s[3:], 0.5)
    assert exact > 0  # Theorem 1 for e < 0.1 .. 0.3
    assert corr == pytest.approx(exact, rel=5e-3)  # corrected Eq. 51, O(dt^3) remainder


def test_printed_eq51_fails_between_the_two_bounds():
    """Between 1/sqrt(3) and 0.68125 the printed Eq. 51 predicts da > 0, the dynamics give da < 0."""
    e = 0.6
    assert THEOREM1_E_MAX < e < THEOREM1_E_MAX_PAPER
    s = _state(e, math.acos(-e))  # cos f = -e maximises the flight-path angle
    exact, paper, corr = theorem1_da(s[:3], s[3:], 1.0)
    assert exact < 0 < paper
    assert corr == pytest.approx(exact, rel=1e-2)


def test_theorem_holds_below_corrected_bound_at_all_anomalies():
    e = THEOREM1_E_MAX - 0.01
    for f in np.linspace(0, 2 * math.pi, 73):
        s = _state(e, f)
        assert theorem1_da(s[:3], s[3:], 0.2)[0] > 0


def test_eq59_typo_and_eq63():
    e = np.linspace(0.01, 0.9, 30)[:, None]
    c = np.linspace(-1, 1, 41)[None, :]
    lhs = beta(e, c) * (1 + 2 * e * c + e * e)
    np.testing.assert_allclose(xi_corrected(e, c), lhs, atol=1e-13)
    assert np.max(np.abs(xi_paper(e, c) - lhs)) > 1e-2
    # Eq. 63 is the maximum of the corrected xi over cos f (unconstrained)
    ee = 0.5
    cstar = -(3 * ee + ee**3) / (6 * ee**2)
    assert xi_corrected(ee, cstar) == pytest.approx(-0.25 + ee**2 / 2 + ee**4 / 12)

"""The exchange steps of the convex optimum (impulsive/optimal/optimize.py) keep the maxima of |p| the
earlier steps added: with a degenerate multiplier (one burn at an exact epoch, several duals of the same
cost) steps that kept only the current burns and the new maxima cycled between two epoch sets without
closing the gap, and ``auto`` fell back to a closed form 2.9 % above its bound (max_gap 1 %)."""

import sys
from pathlib import Path

import numpy as np

from relorb.impulsive import plan_reconfiguration
from relorb.impulsive.optimal.optimize import optimize_reconfiguration

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_auto import _random_reconfiguration  # noqa: E402  (the seeded generator of the auto tests)


def test_auto_certifies_a_degenerate_optimum_within_max_gap():
    rng = np.random.default_rng(5132)  # the test generator's eccentric out-of-plane case that cycled
    _random_reconfiguration(rng, False)
    r = _random_reconfiguration(rng, True)
    auto = plan_reconfiguration(r, scheme="auto")
    opt = optimize_reconfiguration(r)
    assert opt.success, opt.message
    assert auto.success and auto.info["gap_pct"] <= 1.0
    assert auto.total_dv_mps <= opt.cost_mps * 1.01
    assert auto.lower_bound_mps <= opt.cost_mps * (1 + 1e-6)

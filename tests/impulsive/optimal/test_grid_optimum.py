"""The initial grid SOCP by constraint generation (optimal.optimize._grid_optimum): the optimum over ALL
the grid's epochs, as one solve on the whole grid gives it."""

import numpy as np
import pytest

from relorb.impulsive.layers import ROW_SETS, layer_of
from relorb.impulsive.optimal.optimize import _grid_optimum
from relorb.impulsive.optimal.response import ImpulseResponse
from relorb.impulsive.optimal.socp import solve_fixed_epochs
from relorb.impulsive.problem import Reconfiguration


def _grid(name, control=None, k=211):
    r = Reconfiguration.from_scenario(name) if isinstance(name, str) else name
    if control is not None:
        r = r.with_(control=control)
    resp = ImpulseResponse(r.chief, r.window_s, layer_of(r.model, False))
    rows = list(ROW_SETS[r.control])
    alpha, t_of = resp.angle_coordinate()
    t = np.clip(t_of(np.linspace(float(alpha(0.0)[()]), float(alpha(r.window_s)[()]), k)), 0.0, r.window_s)
    return resp.matrix(t)[:, rows], np.asarray(r.droe)[rows]


@pytest.mark.parametrize(
    "name,control",
    [
        ("chernick2018-test5", None),
        ("chernick2018-test5", "all"),
        ("chernick2018-test6", "all"),
        ("chernick2018-test7", "all"),
        ("chernick2018-test1", None),
    ],
)
def test_constraint_generation_gives_the_whole_grid_optimum(name, control):
    B, b = _grid(name, control)
    full = solve_fixed_epochs(B, b, formulation="dual", tol=1e-9)
    sol, on, solves = _grid_optimum(B, b, 1e-9)
    assert solves >= 1 and on.sum() < B.shape[0]  # solved on a subset
    # the same problem's optimum: each solve's cost is within the other's duality gap (the whole grid's
    # solve of Test 7 "all" ends AlmostSolved 9e-8 from its own dual cost; the subset's is 2e-10)
    assert max(sol.dual_cost, full.dual_cost) <= min(sol.cost, full.cost) * (1 + 1e-9)
    gap = max(full.cost - full.dual_cost, sol.cost - sol.dual_cost)
    assert abs(sol.cost - full.cost) <= gap + 1e-9 * full.cost
    # its multiplier is dual feasible on every epoch of the grid (not only the subset's)
    g = np.linalg.norm(np.einsum("kij,i->kj", B, sol.dual), axis=1)
    assert g.max() <= 1.0 + 1e-9
    # and its plan, on the subset, reaches the target
    assert np.max(np.abs(np.einsum("kij,kj->i", B[on], sol.dv) - b)) <= 1e-8 * np.max(np.abs(b))


def test_a_subset_that_cannot_reach_the_target_falls_back_to_the_whole_grid():
    B, b = _grid("chernick2018-test5", "all")
    B = B.copy()
    B[::8, 5, :] = 0.0  # row 5 cannot be changed at the starting subset's epochs (every 8th, the last)
    B[-1, 5, :] = 0.0
    sol, on, _ = _grid_optimum(B, b, 1e-9)
    full = solve_fixed_epochs(B, b, formulation="dual", tol=1e-9)
    assert sol.cost == pytest.approx(full.cost, rel=1e-8)


def test_accept_stops_at_a_near_optimum_of_the_grid():
    """``accept`` (the optimum's first iterate, GRID_ACCEPT): the constraint generation stops once |p| <=
    1 + accept on the grid, and that plan costs at most 1 + accept times the grid's optimum (weak duality).
    On this seeded random case (near-circular, all rows) the violations shrink 4e-3, 1.2e-3, 1.8e-4, 9.5e-5
    over the four rounds and the exact path then solves the whole grid: 5 SOCPs instead of 3."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from test_auto import _random_reconfiguration

    rng = np.random.default_rng(99)
    for j in range(21):
        r = _random_reconfiguration(rng, bool(j % 2))
    B, b = _grid(r, k=213)
    exact, _, n_exact = _grid_optimum(B, b, 1e-9)
    near, on, n_near = _grid_optimum(B, b, 1e-9, accept=2e-4)
    assert n_near < n_exact and on.sum() < B.shape[0]
    g = np.linalg.norm(np.einsum("kij,i->kj", B, near.dual), axis=1)
    assert 1.0 + 1e-9 < g.max() <= 1.0 + 2e-4  # not the grid's optimum, but within accept of it
    assert exact.cost <= near.cost <= (1.0 + 2e-4) * exact.cost * (1 + 1e-9)
    assert near.dual_cost / g.max() <= exact.cost * (1 + 1e-9)  # the scaled multiplier is a true bound
    assert np.max(np.abs(np.einsum("kij,kj->i", B[on], near.dv) - b)) <= 1e-8 * np.max(np.abs(b))

"""Fuel-optimal impulsive reconfiguration as a second-order cone program (SOCP), with its certificate.

[CD18] (Chernick & D'Amico) benchmarks its closed forms against an iterative primer-vector
scheme (Sec. VIII, Appendix A). The fixed-time problem is convex once the candidate epochs are
fixed: [CD18] Eqs. 18-19 become

    minimise   sum_k |dv_k|
    subject to sum_k B(t_k) dv_k = b,      B(t) = Phi(t_f, t) Gamma(t)          (Eq. 19)

over a grid of epochs in the control window. With the epigraph variables ``s_k >= |dv_k|`` this
is an SOCP, solved here through clarabel's own API. Its Lagrange multiplier ``lambda`` of the
dynamics constraint is the (discrete) primer-vector costate: with our sign convention

    p(t) = B(t)^T lambda,     |p(t_k)| <= 1 on the grid,   dv_k = |dv_k| p(t_k) at the burns,

and weak duality gives a *certified* lower bound for the continuous-time problem (any epochs
in the window): for any lambda, ``sum |dv_k| >= lambda^T b / max_t |p(t)|`` (Prussing's primer
conditions, [CD18] App. A, are the equality case). The grid optimum is then refined to
continuous time by an exchange method: the epochs are moved to the local maxima of |p| and the
SOCP re-solved on them until ``max_t |p| <= 1 + tol`` with ``|p| = 1`` at the burns.

(In clarabel's sign convention the equality multiplier is ``z = -dual``, i.e. ``p = -B^T z``.)

| quantity      | unit                                               |
|---------------|----------------------------------------------------|
| t_s           | s from the start of the control window             |
| dv_rtn_mps    | m/s, RTN of the chief (radial, along-track, cross) |
| droe          | - (dimensionless ROE; ``droe_m`` = a * droe in m)   |
| B(t)          | 1 / (m/s) (ROE per unit impulse)                    |
| dual          | m/s (so that p = B^T dual is dimensionless)         |
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import nnls

from ...constants import MU_EARTH
from ...errors import ConvergenceError, InvalidInputError, UnreachableTargetError
from ...relative import roe_jacobian_wrt_kind
from ..bounds import combined_lower_bound, outofplane_lower_bound, paper_lower_bound
from ..layers import check_layer, check_rows
from ..problem import Reconfiguration, chief_at
from .cleanup import clean_plan, dedupe_epochs, flat_fraction
from .iterative import primer_iterative
from .polish import kkt_polish
from .primer import PrimerGrid, grid_local_maxima, primer_maxima
from .response import ImpulseResponse
from .result import OptimalResult, certified_bound, finish_result
from .socp import solve_fixed_epochs

__all__ = [
    "MAX_GRID",
    "OptimalResult",
    "optimize",
    "optimize_reconfiguration",
    "optimize_scenario",
    "reconfiguration_target",
]

#: Largest candidate-epoch grid accepted (memory grows as grid x 6 x 3).
MAX_GRID = 20000
#: Zoom rounds of the exchange steps' scan of |p| (``primer.primer_maxima``; 17 points a round shrink a
#: bracket of two grid steps 8x, then a parabola): the scan only proposes epochs (the Newton polish and
#: the SOCP place the burns) and tells when to certify; the certificate is the branch and bound. 2 rounds
#: were ~3 % faster than 4 per ``auto`` fallback, with the same plans (16 cases, side by side).
EXCHANGE_ZOOM_ROUNDS = 2
#: Newton polishes tried per optimisation (each once the exchange iterate is within ``polish_gap``).
MAX_POLISH_TRIES = 4


def _paper_bound(chief, droe, window_s, model, idx):
    """The paper's bound for the rows ``idx`` (impulsive.bounds): Eq. 21/22 in-plane, the Keplerian
    cross-track bound out of plane, combined by Minkowski when both are asked; NaN if unavailable."""
    c = np.asarray(chief, dtype=float)
    a, e = float(c[0]), float(c[1])
    n = float(np.sqrt(MU_EARTH / a**3))
    dM = n * window_s  # as impulsive.closed_form.planner does
    if check_layer(model).near_circular:
        e = 0.0  # Eq. 22
    d = np.array(droe, dtype=float)
    d[[i for i in range(6) if i not in idx]] = 0.0
    lb_in = float(paper_lower_bound(d, a, e, dM)) if any(i < 4 for i in idx) else 0.0
    lb_out = float(outofplane_lower_bound(d, a, e)) if any(i >= 4 for i in idx) else 0.0
    return float(combined_lower_bound(lb_in, lb_out))


def _same_response(pgrid, response, per_orbit):
    r = pgrid.response
    return (
        pgrid.per_orbit == per_orbit
        and r.model == response.model
        and r.axes == response.axes
        and r.window_s == response.window_s
        and np.array_equal(r.chief, response.chief)
    )


def _polished(response, idx, b, droe, sol, epochs, mx, pgrid, *, tol, burn_threshold, merge_fraction):
    """The exchange iterate ``(epochs, sol)`` polished by Newton on its burn clusters (:mod:`.polish`),
    certified: returns ``(t, dv, lam, maxima, n_clusters)`` when the plan reaches the target (residual
    <= 1e-10 of the largest target component) and the dual bound of the polished multiplier, with the
    certified max|p|, is within ``tol`` of its cost; None otherwise (the exchange goes on)."""
    rows = list(idx)
    w = np.linalg.norm(sol.dv, axis=1)
    sup = w > 1e-9 * max(sol.cost, 1e-300)
    t_s, w_s = epochs[sup], w[sup]
    if t_s.size == 0:
        return None
    # one cluster per maximum of |p|: the burns within 1/20 orbit of a local maximum of the current |p|
    # go to it (the interior-point solution spreads a burn over neighbouring epochs on both sides of
    # the maximum); the others are chained by ``merge_fraction`` of an orbit
    dt = merge_fraction * response.period_s
    peaks = mx.t_s[mx.norm >= 0.9]
    key = np.full(t_s.size, -1)
    if peaks.size:
        j = np.argmin(np.abs(t_s[:, None] - peaks[None, :]), axis=1)
        near = np.abs(peaks[j] - t_s) <= 0.05 * response.period_s
        key = np.where(near, j, -1)
    chain = np.concatenate([[0], np.cumsum(np.diff(t_s) >= dt)]) + (peaks.size + 1)
    key = np.where(key >= 0, key, chain)
    _, grp = np.unique(key, return_inverse=True)
    wc = np.bincount(grp, weights=w_s)
    tm = np.bincount(grp, weights=w_s * t_s) / wc
    gk = np.bincount(grp, weights=key.astype(float)) / np.bincount(grp)  # the group's key
    if peaks.size:  # a cluster of a maximum sits at the maximum
        tm = np.where(gk < peaks.size, peaks[np.clip(gk, 0, peaks.size - 1).astype(int)], tm)
    keep = wc > burn_threshold * sol.cost
    tm, wc = tm[keep], wc[keep]
    order = np.argsort(tm)
    tm, wc = tm[order], wc[order]
    n_cl = tm.size
    if n_cl == 0:
        return None

    # the starts polished: all the clusters (when they can be a basis, n <= m), then a basic subset of
    # them (nonnegative least squares: at most m burns). Every nonnegative combination of burns along p
    # at maxima with |p| = 1 costs the same, so when the optimum is not unique (e.g. |p| = 1 once per
    # orbit) or a cluster is superfluous, a basic one is an optimum as good as any
    def starts():
        if n_cl <= len(rows):
            yield tm, wc
        # the basic start is computed only when the first is not certified (or there is none)
        basic = _basic_start(response, rows, b, sol.dual, tm)
        if basic is not None and (n_cl > len(rows) or basic[0].size < n_cl):
            yield basic

    bmax = float(np.max(np.abs(b)))
    for t_start, c_start in starts():
        lam, tau, c, ok = kkt_polish(response, rows, b, sol.dual, t_start, c_start)
        if not ok:
            continue
        lam6 = np.zeros(6)
        lam6[rows] = lam
        order = np.argsort(tau)
        tau, c = tau[order], c[order]
        B_tau = response.matrix(tau)  # p and the residual from one evaluation of B
        dv = c[:, None] * np.einsum("kij,i->kj", B_tau, lam6)
        res = float(np.max(np.abs(np.einsum("kij,kj->i", B_tau[:, rows], dv) - b)))
        if res > 1e-10 * bmax:
            continue
        cost = float(np.sum(np.linalg.norm(dv, axis=1)))
        # the grid's |p| is below the continuous maximum: above 1 / (1 - tol) there, the certificate
        # (lam^T b / max|p| with lam^T b = cost at the Newton point) cannot close; rejected before it
        g = pgrid.norms(lam6)
        if float(np.max(g)) * max(cost - tol * cost, 0.0) > float(lam6 @ droe):
            continue
        # the certificate only (branch and bound); the local maxima are not zoomed (no exchange step follows)
        m6 = primer_maxima(response, lam6, grid=pgrid, certify=True, min_fraction=2.0, grid_norms=g)
        bound = certified_bound(lam6, droe, m6)
        if cost - bound <= tol * cost:
            return tau, dv, lam6, m6, n_cl
    return None


def _basic_start(response, rows, b, lam_rows, t):
    """(t, c) of a basic nonnegative combination of unit burns along p at the epochs ``t`` reaching ``b``
    (nonnegative least squares: at most m burns), or None."""
    lam6 = np.zeros(6)
    lam6[rows] = lam_rows
    B_t = response.matrix(t)  # p and the columns from one evaluation of B
    pk = np.einsum("kij,i->kj", B_t, lam6)
    nk = np.linalg.norm(pk, axis=1)
    if not np.all(nk > 0):
        return None
    A = np.einsum("kij,kj->ik", B_t[:, rows], pk / nk[:, None])
    sc = np.max(np.abs(A), axis=1)
    sc = np.where(sc > 0, sc, 1.0)
    cn, _ = nnls(A / sc[:, None], b / sc)
    on = cn > 1e-9 * max(float(np.max(cn)), 1e-300)
    return (t[on], cn[on]) if np.any(on) else None


#: Every CUT_STEP-th epoch of the initial grid (and the warm-start epochs) start the constraint generation
#: of its SOCP (:func:`_grid_optimum`). Measured with ``benchmarks/bench_auto.py --against`` (the ``auto``
#: fallbacks, same plans): 4 -> 0.85-1.03x, 8 -> 0.79-0.90x, 12 -> 0.80-0.92x of solving the whole grid.
CUT_STEP = 8
#: Constraint-generation rounds at most; then the whole grid is solved at once.
CUT_ROUNDS = 4
#: The optimum's first iterate: the constraint generation stops once |p| <= 1 + GRID_ACCEPT on the whole
#: grid (its plan then costs at most 1 + GRID_ACCEPT times the grid's optimum), below the polish threshold
#: (``polish_gap`` 1e-3), as the exchange steps and the Newton polish refine it to continuous time anyway.
#: Measured (``benchmarks/bench_auto.py``, 2026-12-22): a random case whose violations shrank 4e-3, 1.2e-3,
#: 1.8e-4, 9.5e-5 over the four rounds solved the whole 213-epoch grid after them (5 SOCPs); with this it
#: stops after the third.
GRID_ACCEPT = 2e-4


def _grid_optimum(B, b, tol, warm=None, accept=None):
    """The optimum of the fixed-epoch SOCP on ALL the epochs of ``B`` (K, m, d), by constraint generation
    on its dual (max b^T lam s.t. |B_k^T lam| <= 1): solved on every :data:`CUT_STEP`-th epoch and the
    ``warm`` ones (a mask), then the epochs where |p| = |B_k^T lam| > 1 + tol (the local maxima of |p|
    among them, with their neighbours) are added and it is solved again, until |p| <= 1 + tol on every
    epoch of the grid. Then the subset's optimum is the grid's (to ``tol``): its multiplier is dual
    feasible on the whole grid and its plan is a plan on the grid, at the same cost. clarabel's cost grows
    with the number of cones (~2 us per cone and iteration), so two or three solves on ~40-70 epochs
    cost less than one on ~210.

    ``accept`` (relative, > tol): stop as soon as |p| <= 1 + accept on the whole grid. The subset's plan
    then costs at most ``1 + accept`` times the grid's optimum (its multiplier divided by the largest
    |p| is dual feasible on the grid: weak duality), a near-optimum, not the grid's optimum.

    Returns ``(solution, mask of the epochs solved on, number of SOCP solves)``. After :data:`CUT_ROUNDS`
    rounds, or when a subset's solve fails (a subset may miss directions the grid has: only the whole grid
    may declare the target unreachable), the whole grid is solved (its errors are raised)."""
    stop = tol if accept is None else max(float(accept), tol)
    K = B.shape[0]
    on = np.zeros(K, dtype=bool)
    on[::CUT_STEP] = True
    on[-1] = True
    if warm is not None:
        on |= warm
    solves = 0
    for _ in range(CUT_ROUNDS):
        if np.all(on):
            break
        solves += 1
        try:
            sol = solve_fixed_epochs(B[on], b, formulation="dual", tol=tol)
        except (ConvergenceError, UnreachableTargetError):
            break
        g = np.linalg.norm(np.einsum("kij,i->kj", B, sol.dual), axis=1)
        viol = (g > 1.0 + tol) & ~on
        if not np.any(viol) or float(np.max(g)) <= 1.0 + stop:
            return sol, on, solves
        v = np.flatnonzero(viol & grid_local_maxima(g))
        if v.size == 0:
            v = np.flatnonzero(viol)
        on[np.clip(np.concatenate([v - 1, v, v + 1]), 0, K - 1)] = True
    on[:] = True
    return solve_fixed_epochs(B, b, formulation="dual", tol=tol), on, solves + 1


def optimize(
    chief,
    droe,
    window_s,
    *,
    model="j2-near-circular",
    rows="all",
    grid=600,
    method="convex",
    refine=True,
    tol=1e-7,
    max_iter=25,
    scenario=None,
    paper_bound_mps=None,
    per_orbit=360,
    burn_threshold=1e-6,
    merge_fraction=2e-3,
    axes="rtn",
    droe_j2=None,
    exchange_margin=0.25,
    polish=True,
    polish_gap=1e-3,
    primer_grid=None,
    first_tol=1e-9,
    initial_epochs=None,
    grid_accept=GRID_ACCEPT,
):
    """Fuel-optimal impulsive plan reaching ``droe`` within ``window_s`` ([CD18] Eqs. 18-19).

    Parameters
    ----------
    chief : (6,) mean chief elements at the window start ``[a_m, e, i, raan, argp, M]`` (SI, rad).
    droe : (6,) target change of ROE after pre-compensation (Eq. 15), dimensionless, in the model's
        ROE set (Eq. 4 for near-circular/j2, Eq. 11 for eccentric).
    window_s : control window length, s.
    model : a layer of ``impulsive.layers.LAYERS`` ("j2-near-circular" Eq. 8/10, "kepler-eccentric"
        Eq. 12/13, "j2" Eq. 5 + Eq. 7, "kepler-near-circular" Eq. 12/10).
    rows : "all", "in-plane" ([0..3]), "out-of-plane" ([4, 5]) or indices: the ROE to reach.
    grid : number of candidate epochs of the initial SOCP (uniform in the burn anomaly, ends included),
        solved by constraint generation (:func:`_grid_optimum`: its optimum over all of them).
    method : "convex" (grid SOCP + exchange refinement) or "primer-iterative" (Appendix A scheme).
    refine : move the burns to the local maxima of |p| and re-solve until the certificate closes.
    tol : relative optimality gap (cost vs dual bound) and primer-condition tolerance.
    burn_threshold : burns below this fraction of the total are dropped.
    droe_j2 : target with the full J2 pre-compensation (model's ROE set), only for ``coupling_m``.
    axes : impulse axes allowed ("rtn" default, "rt", "t", "n", ... or indices 0..2): e.g. "t" gives
        the tangential-only optimum, the authority of the paper's triplets.
    merge_fraction : burns closer than this fraction of the orbital period are merged into one.
    exchange_margin : an exchange step adds the local maxima of |p| above ``1 - exchange_margin``.
    polish : once the exchange iterate is within ``polish_gap`` (relative) of its dual bound, Newton on
        the continuous-time optimality conditions of its burn clusters (:mod:`.polish`); kept only if
        certified (residual and dual bound within ``tol``), else the exchange goes on.
    initial_epochs : epochs (s) added to the initial grid (e.g. a closed-form plan's burns and the maxima
        of a multiplier's |p|: a coarse ``grid`` then suffices).
    first_tol : clarabel tolerance of the initial grid SOCP (the exchange steps and the polish refine it).
    grid_accept : the initial grid SOCP's constraint generation stops once |p| <= 1 + grid_accept on the
        grid (:func:`_grid_optimum`; None: the grid's exact optimum).
    primer_grid : a :class:`~.primer.PrimerGrid` of the same chief, window, model and axes with
        ``per_orbit`` points per orbit to reuse (e.g. the one of ``impulsive.certify.true_lower_bound``).

    Returns an :class:`OptimalResult` (success True). Raises :class:`ConvergenceError` with the
    partial result if the certificate does not close, :class:`UnreachableTargetError` if the
    rows cannot be reached. With ``refine=False`` the grid optimum is returned as it is, its
    ``success`` telling whether it is already certified for continuous time.

    The plan is clean: neighbouring grid burns are merged onto the maxima of |p|; when many epochs
    are equally good (flat |p| or several equal maxima) a plan with few burns is chosen and
    ``unique`` is False with a note saying so.

    | quantity | unit |
    |----------|------|
    | droe     | - (a * droe in m in the plan) |
    | window_s | s |
    | costs, bounds | m/s |
    """
    t_wall = time.perf_counter()
    response = ImpulseResponse(chief, window_s, model, axes)
    idx = check_rows(rows)
    droe = np.asarray(droe, dtype=float)
    if droe.shape != (6,) or not np.all(np.isfinite(droe)):
        raise InvalidInputError(f"droe must be 6 finite ROE [da, dlambda, dex, dey, dix, diy], got {droe!r}")
    grid = int(grid)
    if not 2 <= grid <= MAX_GRID:
        raise InvalidInputError(
            f"grid must have between 2 and {MAX_GRID} epochs, got {grid} "
            "(the refinement to continuous time makes very fine grids unnecessary)"
        )
    if paper_bound_mps is None:
        paper_bound_mps = _paper_bound(response.chief, droe, window_s, response.model, idx)
    if method == "primer-iterative":
        return primer_iterative(
            response,
            droe,
            idx,
            tol=tol,
            scenario=scenario,
            paper_bound_mps=paper_bound_mps,
            per_orbit=per_orbit,
            grid=grid,
            droe_j2=droe_j2,
        )
    if method != "convex":
        raise InvalidInputError(f"unknown method {method!r}; use 'convex' or 'primer-iterative'")

    b = droe[list(idx)]

    def full_dual(lam):
        out = np.zeros(6)
        out[list(idx)] = lam
        return out

    pgrid = primer_grid
    if pgrid is None or not _same_response(pgrid, response, per_orbit):
        pgrid = PrimerGrid(response, per_orbit)  # B(t) on the primer scan, computed once for every step
    else:
        response = pgrid.response  # the same response: its validated chief and J2 coupling built once
    # the initial epochs: uniform in the burn anomaly (mean anomaly for the near-circular layers, true
    # anomaly for the others, so an eccentric orbit's perigee passes are sampled as densely as the rest)
    alpha, t_of = response.angle_coordinate()
    a_end = float(alpha(response.window_s)[()])
    a0 = float(alpha(0.0)[()])
    epochs = np.clip(t_of(np.linspace(a0, a_end, grid)), 0.0, response.window_s)
    epochs[0], epochs[-1] = 0.0, response.window_s
    if initial_epochs is not None:
        extra = np.asarray(initial_epochs, dtype=float)
        extra = extra[np.isfinite(extra) & (extra >= 0.0) & (extra <= response.window_s)]
        epochs = np.concatenate([epochs, extra])
    epochs = dedupe_epochs(epochs, 1e-9 * response.period_s)
    warm = None if initial_epochs is None else np.isin(epochs, extra)
    B_grid = response.matrix(epochs)[:, list(idx)]
    try:
        try:
            # the 6-variable dual form is ~1.5x faster on large grids; the primal form is the fallback.
            # The grid's optimum by constraint generation: the epochs it was solved on go on
            sol, on, solves = _grid_optimum(B_grid, b, first_tol, warm, accept=grid_accept)
            epochs = epochs[on]
        except ConvergenceError:
            sol, solves = solve_fixed_epochs(B_grid, b, formulation="primal"), 1
    except UnreachableTargetError as exc:
        raise UnreachableTargetError(
            f"{exc} (row numbers count the controlled ROE {list(idx)}; impulse axes "
            f"{''.join('RTN'[j] for j in response.axes)}, model {response.model})"
        ) from None
    grid_cost = sol.cost
    dt_merge = 1e-7 * response.period_s
    history = []
    converged = False
    mx = None
    polished = None
    tries = 0
    it = 0
    added = np.zeros(0)  # epochs the exchange steps added (local maxima of |p|)
    for it in range(max_iter + 1):
        lam = full_dual(sol.dual)
        # exchange steps scan |p| with the refined local maxima only (a lower estimate of max|p|);
        # the certificate (the branch-and-bound upper estimate) is computed once that closes the gap
        mx = primer_maxima(
            response, lam, grid=pgrid, certify=False, min_fraction=0.7, rounds=EXCHANGE_ZOOM_ROUNDS
        )
        bound = certified_bound(lam, droe, mx)
        if sol.cost == 0.0 or (sol.cost - bound) <= tol * sol.cost:
            mx = primer_maxima(response, lam, grid=pgrid, certify=True, min_fraction=0.7, rounds=4)
            bound = certified_bound(lam, droe, mx)
        history.append((sol.cost, bound, mx.max_norm, int(epochs.size)))
        if sol.cost == 0.0 or (sol.cost - bound) <= tol * sol.cost:
            converged = True
            break
        if polish and refine and tries < MAX_POLISH_TRIES and (sol.cost - bound) <= polish_gap * sol.cost:
            tries += 1
            polished = _polished(
                response,
                idx,
                b,
                droe,
                sol,
                epochs,
                mx,
                pgrid,
                tol=tol,
                burn_threshold=burn_threshold,
                merge_fraction=merge_fraction,
            )
            if polished is not None:
                break
        if not refine or it == max_iter:
            break
        # exchange step: epochs at the local maxima of |p| that may be active, plus current burns
        # (monotone exchange: the current burn epochs are kept, so the cost never increases; the
        # new epochs are the local maxima of the current |p| that may become active)
        # The maxima added by the earlier steps are kept too: with a degenerate multiplier (several duals
        # of the same cost, e.g. one burn at an exact epoch) a step that dropped them could bring back a
        # multiplier it had cut off, and the steps cycled between two epoch sets without closing the gap.
        burns = np.linalg.norm(sol.dv, axis=1) > burn_threshold * sol.cost
        added = np.concatenate([added, mx.t_s[mx.norm >= 1.0 - exchange_margin]])
        cand = dedupe_epochs(np.concatenate([epochs[burns], added]), dt_merge)
        new_sol = solve_fixed_epochs(response.matrix(cand)[:, list(idx)], b)
        solves += 1
        epochs, sol = cand, new_sol
    if polished is not None:
        t_b, dv_b, lam, mx, n_ipm = polished
        converged = True
        history.append(
            (
                float(np.sum(np.linalg.norm(dv_b, axis=1))),
                certified_bound(lam, droe, mx),
                mx.max_norm,
                int(t_b.size),
            )
        )
    else:
        if not mx.certified:
            mx = primer_maxima(
                response, full_dual(sol.dual), grid=pgrid, certify=True, min_fraction=0.7, rounds=4
            )
        lam = full_dual(sol.dual)
        bound = certified_bound(lam, droe, mx)
        t_b, dv_b, n_ipm, solves_c = clean_plan(
            response,
            idx,
            b,
            lam,
            bound,
            epochs,
            sol,
            tol=tol,
            burn_threshold=burn_threshold,
            merge_fraction=merge_fraction,
            peaks=mx.t_s[mx.norm >= 1.0 - 1e-3],
        )
        solves += solves_c
    flat_frac, flat_run = flat_fraction(mx, 1e-7)
    flat = flat_run >= 5
    unique = (not flat) and n_ipm <= t_b.size
    notes = []
    if not unique:
        where = (
            f"a stretch of {100 * flat_frac:.1f} % of the window"
            if flat
            else f"{n_ipm} separate epochs where {t_b.size} suffice"
        )
        notes.append(
            f"optimum not unique: |p| = 1 on {where}; this is one sparse optimal plan "
            "(any nonnegative combination of burns along p at those epochs reaching the target "
            "costs the same)"
        )
    return finish_result(
        response,
        droe,
        idx,
        lam,
        mx,
        t_b,
        dv_b,
        method="convex",
        converged=converged,
        unique=unique,
        notes=notes,
        grid_cost=grid_cost,
        iterations=it,
        solves=solves,
        t_wall=t_wall,
        history=history,
        status=sol.status,
        grid=grid,
        scenario=scenario,
        paper_bound_mps=paper_bound_mps,
        tol=tol,
        per_orbit=per_orbit,
        raise_on_failure=refine,
        droe_j2=droe_j2,
        primer_grid=pgrid,
    )


# ----------------------------------------------------------------------------------------------
# reconfigurations and scenarios
# ----------------------------------------------------------------------------------------------


def reconfiguration_target(reconf, model=None):
    """(model, droe) the optimum is computed for: the reconfiguration's own model and Eq. 15 target,
    or, for ``model="j2"``, the full J2 pre-compensation carried to the Eq. 4 ROE set."""
    own = reconf.model
    m = own if model is None else check_layer(model).name
    if m == own:
        return m, np.asarray(reconf.droe, dtype=float)
    if m == "j2":
        d = np.asarray(reconf.droe_j2, dtype=float)
        if reconf.kind != "quasi-nonsingular":
            cf = chief_at(reconf.chief, reconf.window_s, "j2-near-circular")
            d = roe_jacobian_wrt_kind(cf, reconf.kind, "quasi-nonsingular") @ d
        return m, d
    if check_layer(m).near_circular and reconf.kind == "quasi-nonsingular":
        return m, np.asarray(reconf.droe, dtype=float)
    raise InvalidInputError(
        f"model {model!r} does not fit a {reconf.model!r} reconfiguration (its ROE set is {reconf.kind}); "
        f"use {own!r} or 'j2'"
    )


def optimize_reconfiguration(reconf, *, grid=600, method="convex", rows=None, model=None, **kw):
    """:func:`optimize` for an ``impulsive.problem.Reconfiguration`` (chief, Eq. 15 target, window).

    ``model=None`` uses the reconfiguration's own control model (Eq. 8/10 for ``j2-near-circular``,
    Eq. 12/13 for ``kepler-eccentric``); ``model="j2"`` the full Eq. 5 STM with the Eq. 4 control
    matrix at any e. ``rows`` as in :func:`optimize`; None (default) takes the reconfiguration's
    ``control`` (the ROE its closed-form plan controls, so the two are the same problem: for the in-plane
    Test 1 the optimum is the closed form's 74.788 mm/s, not the all-rows 74.824 mm/s). The scenario's
    ``burn_k`` chooses the closed form's triplet; the optimum chooses its own epochs (that is what makes
    it the optimum), so it does not constrain it. Returns an :class:`OptimalResult`.
    """
    if rows is None:
        rows = reconf.control
    m, droe = reconfiguration_target(reconf, model)
    if m == "j2":
        d_j2 = droe
    else:
        d_j2 = np.asarray(reconf.droe_j2, dtype=float)
    kw.setdefault("droe_j2", d_j2)
    return optimize(
        reconf.chief,
        droe,
        reconf.window_s,
        model=m,
        rows=rows,
        grid=grid,
        method=method,
        scenario=reconf.name,
        **kw,
    )


def optimize_scenario(name_or_path, grid=600, method="convex", rows=None, model=None, **kw):
    """``relorb optimize SCENARIO [--rows R] [--axes A]``: the optimum of a bundled scenario name or a
    TOML path.

    Default: the ROE of the scenario's ``reconfiguration.control`` reach the Eq. 15 target through the
    scenario's control model, with burns in any RTN direction (``axes``, see :func:`optimize`).
    ``to_json()`` of the result has the keys of ``relorb plan --json`` (scenario, model, droe_m,
    maneuvers[{t_s, u_rad, dv_rtn_mps}], total_dv_mps, paper_bound_mps, residual_m, ...) plus
    ``dual_bound_mps`` and ``primer_max`` (and method, optimality_gap, unique, dual_mps, ...).
    """
    reconf = Reconfiguration.from_scenario(name_or_path)
    return optimize_reconfiguration(reconf, grid=grid, method=method, rows=rows, model=model, **kw)

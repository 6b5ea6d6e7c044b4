"""Clean-up of an interior-point optimum into few certified burns ([CD18] Sec. VIII, App. A).

The interior-point solution of the SOCP (:mod:`.socp`) spreads burns over neighbouring epochs
around a maximum of |p| and, when the optimum is not unique, over all equally good epochs. Every
optimal plan burns along ``p(t_k)`` where ``|p| = 1`` (complementary slackness), so the clusters are
merged, moved onto the maxima of |p|, reduced to the smallest support (NNLS) and to an LP vertex,
each candidate kept only if the dual bound still certifies it.
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np
from scipy.optimize import linprog, nnls

from ...errors import ConvergenceError, UnreachableTargetError
from .primer import primer_vector
from .socp import solve_fixed_epochs


def dedupe_epochs(t, dt):
    """Sorted unique epochs, merging those closer than dt."""
    t = np.sort(np.asarray(t, dtype=float))
    if t.size == 0:
        return t
    keep = np.concatenate([[True], np.diff(t) > dt])
    return t[keep]


def _live_rows(A, b):
    """Drop rows of (A, b) that the columns do not touch (round-off level) and b does not ask for."""
    scale = np.max(np.abs(A), axis=1)
    live = scale > 1e-9 * np.max(scale)
    return A[live], b[live]


def _vertex(A, b):
    """A basic solution (dual simplex) of ``A c = b, c >= 0``: indices of its nonzero c (<= m), or None.

    Every optimal plan burns along p(t_k) at epochs where |p| = 1 (complementary slackness with any
    optimal dual), so with A's columns the effects of unit burns along p the LP describes the optimal
    face on these epochs; a vertex of it has at most m burns.
    """
    A, b = _live_rows(A, b)
    scale = np.max(np.abs(A), axis=1)
    As, bs = A / scale[:, None], b / scale
    bn = float(np.max(np.abs(bs)))
    res = linprog(np.ones(A.shape[1]), A_eq=As / bn, b_eq=bs / bn, bounds=(0, None), method="highs-ds")
    if res.status != 0:
        return None
    return np.flatnonzero(res.x > 1e-12 * np.sum(res.x))


def cluster_epochs(t, w, dt):
    """Group sorted epochs closer than dt; |dv|-weighted epoch of each group."""
    grp = np.concatenate([[0], np.cumsum(np.diff(t) >= dt)]) if t.size else np.zeros(0, dtype=int)
    return np.array([np.sum(t[grp == g] * w[grp == g]) / np.sum(w[grp == g]) for g in np.unique(grp)])


def _min_support(A, b, max_combos=5000):
    """Smallest subsets of columns of A (m, s) with b = A c, c > 0, smallest size first.

    Yields index tuples (at most ``max_combos`` subsets tried per size). All subsets of one size are
    solved at once (batched least squares through the pseudo-inverse): a subset of independent columns
    reaches b with c > 0 exactly when its least-squares solution is positive with a zero residual, which
    is then also its nonnegative least-squares solution (the caller re-checks every candidate plan).
    """
    A, b = _live_rows(A, b)
    m, s = A.shape
    scale = np.max(np.abs(A), axis=1)
    As, bs = A / scale[:, None], b / scale
    bn = np.linalg.norm(bs)
    for k in range(1, min(m, s) + 1):
        if comb(s, k) > max_combos:
            return
        subs = np.array(list(combinations(range(s), k)), dtype=np.intp)  # (C, k)
        Ak = np.moveaxis(As[:, subs], 0, 1)  # (C, m, k)
        c = np.einsum("ckm,m->ck", np.linalg.pinv(Ak), bs)
        r = np.linalg.norm(np.einsum("cmk,ck->cm", Ak, c) - bs, axis=1)
        ok = (r <= 1e-6 * bn) & np.all(c > 0, axis=1)
        for j in np.flatnonzero(ok):
            yield tuple(int(i) for i in subs[j])


def clean_plan(response, idx, b, lam, bound, epochs, sol, *, tol, burn_threshold, merge_fraction, peaks=None):
    """Few burns certified optimal: merged clusters -> smallest support along p -> LP vertex.

    The interior-point solution spreads burns over neighbouring epochs around a maximum of |p|
    (clusters) and, when the optimum is not unique, over all equally good epochs. Every optimal plan
    burns along ``p(t_k)`` where ``|p| = 1``, so candidate plans are: the clusters moved to the nearest
    maximum of |p| or to their |dv|-weighted epoch (re-solved as an SOCP), the clusters merged as they
    are (one burn, the summed dv), and from the best of these the smallest subsets reaching the target
    along the same directions (NNLS) and a vertex of that LP (<= m burns). A candidate is kept if it
    reaches the target through the model to ``1e-8`` (relative) and ``lam``'s dual bound certifies it
    (cost - bound <= tol cost); the fewest burns win. Returns (t, dv, n_clusters, solves).
    """
    rows = list(idx)
    w = np.linalg.norm(sol.dv, axis=1)
    sup = w > 1e-9 * max(sol.cost, 1e-300)
    t_s, dv_s, w_s = epochs[sup], sol.dv[sup], w[sup]
    if t_s.size == 0:
        return t_s, dv_s, 0, 0
    dt = merge_fraction * response.period_s
    grp = np.concatenate([[0], np.cumsum(np.diff(t_s) >= dt)])
    groups = [grp == g for g in np.unique(grp)]
    wc = np.array([np.sum(w_s[g]) for g in groups])
    big = wc > burn_threshold * sol.cost
    groups = [g for g, k in zip(groups, big) if k]
    n_cl = len(groups)
    t_mean = np.array([np.sum(t_s[g] * w_s[g]) / np.sum(w_s[g]) for g in groups])
    dv_sum = np.array([np.sum(dv_s[g], axis=0) for g in groups])
    t_snap = t_mean.copy()
    if peaks is not None and peaks.size and n_cl:
        j = np.argmin(np.abs(t_mean[:, None] - peaks[None, :]), axis=1)
        near = np.abs(peaks[j] - t_mean) <= dt
        t_snap = np.where(near, peaks[j], t_mean)
    bmax = float(np.max(np.abs(b)))
    solves = 0
    best = None

    def accept(tt, dvv):
        nonlocal best
        keep = np.linalg.norm(dvv, axis=1) > burn_threshold * max(
            float(np.sum(np.linalg.norm(dvv, axis=1))), 1e-300
        )
        tt, dvv = tt[keep], dvv[keep]
        if tt.size == 0:
            return False
        res = np.max(np.abs(np.einsum("kij,kj->i", response.matrix(tt)[:, rows], dvv) - b))
        cost = float(np.sum(np.linalg.norm(dvv, axis=1)))
        # a plan that is not exactly feasible could undercut the certified bound: refuse it
        if res > 1e-8 * bmax or cost - bound > tol * cost or cost < bound * (1.0 - 1e-9):
            return False
        if best is None or tt.size < best[0].size:
            order = np.argsort(tt)
            best = (tt[order], dvv[order])
        return True

    def solve_on(tt):
        nonlocal solves
        tt = np.sort(np.asarray(tt, dtype=float))
        try:
            s2 = solve_fixed_epochs(response.matrix(tt)[:, rows], b)
        except (UnreachableTargetError, ConvergenceError):
            return False
        solves += 1
        return accept(tt, s2.dv)

    if n_cl:
        solve_on(t_snap) or solve_on(t_mean) or accept(t_mean, dv_sum)
    if best is None and n_cl > 1:
        # complementary slackness: an optimal plan burns only where |p| = 1; a cluster whose epoch has
        # |p| < 1 (e.g. a burn of 1e-6 of the total left by the interior-point method off a maximum)
        # cannot be part of it, so re-solve without such clusters
        on_max = np.abs(np.linalg.norm(primer_vector(response, lam, t_snap), axis=1) - 1.0) <= 1e-6
        if 0 < np.count_nonzero(on_max) < n_cl:
            solve_on(t_snap[on_max])
    if best is None:
        keep = w > burn_threshold * sol.cost
        best = (epochs[keep], sol.dv[keep])
    if best[0].size > 1:
        # columns along the burns of the plan: b = sum_k |dv_k| A_k, and every nonnegative c with
        # A c = b costs sum c = dual^T b (all these epochs have |p| = 1)
        tt, dvv = best
        nrm = np.linalg.norm(dvv, axis=1)
        dh = dvv / nrm[:, None]
        A = np.einsum("kij,kj->ik", response.matrix(tt)[:, rows], dh)
        tried = 0
        for sub in _min_support(A, b):
            if len(sub) >= tt.size:
                break
            tried += 1
            sub = list(sub)
            c, _ = nnls(A[:, sub], b)
            if accept(tt[sub], c[:, None] * dh[sub]) or solve_on(tt[sub]) or tried >= 20:
                break
        if best[0].size > len(rows):
            v = _vertex(A, b)
            if v is not None and v.size:
                solve_on(tt[v])
    return best[0], best[1], n_cl, solves


def flat_fraction(mx, tol):
    """Longest run of fine-grid epochs with |p| >= 1 - tol, as a fraction of the window."""
    on = mx.grid_norm >= mx.max_norm - tol
    if not np.any(on):
        return 0.0, 0
    # longest run of consecutive True
    d = np.diff(np.concatenate([[0], on.astype(int), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    run = int(np.max(ends - starts))
    return run / mx.grid_t_s.size, run

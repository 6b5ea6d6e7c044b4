"""The paper's iterative primer-vector scheme ([CD18] App. A, after Roscoe et al.).

Kept so the convex method (:mod:`.optimize`) can be compared with it on the same problems.
As in Appendix A:

0. the discrete problem is solved for a large number of impulses (a coarse uniform grid); the
   epochs of its burns, merged per maximum of |p|, are the initial impulse times;
then, repeatedly, the fixed-time problem (Eqs. 18-19) is solved at the current times and its
primer history ``p(t) = B(t)^T lambda`` drives the corrections

1. if ``d|p|/dt != 0`` at an (interior) impulse, move it slightly towards increasing |p|,
2. if ``|p| > 1`` away from every impulse, add an impulse at the maximum of |p|,
3. if an impulse has ``|p| < 1`` (its magnitude went to zero), remove it,

until |p| <= 1 everywhere with |p| = 1 and d|p|/dt = 0 at the impulses. Step 1 is a gradient
step ``dt = gain * d|p|/dt * T_orb^2`` clipped to ``max_step`` of an orbit, with the gain
halved whenever the cost goes up (the scheme's "slightly"). The magnitudes come from a last
fixed-time solve. Slow and step-size dependent by construction: that is what Sec. VIII of the
paper reports ("high computational effort and poor convergence").

| quantity | unit |
|----------|------|
| times    | s from the window start |
| costs    | m/s |
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import UnreachableTargetError
from .cleanup import cluster_epochs
from .primer import PrimerGrid, primer_maxima, primer_vector
from .response import ImpulseResponse
from .result import finish_result
from .socp import solve_fixed_epochs


def _norm_p(response, lam, t):
    return np.linalg.norm(primer_vector(response, lam, t), axis=1)


def primer_iterative(
    response: ImpulseResponse,
    droe,
    idx,
    *,
    tol=1e-7,
    scenario=None,
    paper_bound_mps=float("nan"),
    per_orbit=360,
    grid=600,
    initial_per_orbit=4,
    max_iter=300,
    max_step=0.02,
    slope_tol=1e-5,
    raise_on_failure=True,
    droe_j2=None,
):
    """Appendix A's add / move / remove iteration (see the module docstring). Returns an ``OptimalResult``.

    ``initial_per_orbit`` sets the coarse grid of step 0, ``max_step`` the largest move of an impulse
    (fraction of an orbit), ``slope_tol`` the stationarity test ``|d|p|/dt| T_orb <= slope_tol``.
    Raises :class:`ConvergenceError` with the partial result if the conditions are not met after
    ``max_iter`` iterations.
    """
    t_wall = time.perf_counter()
    droe = np.asarray(droe, dtype=float)
    rows = list(idx)
    b = droe[rows]
    T = response.period_s
    W = response.window_s

    def full(lam_rows):
        out = np.zeros(6)
        out[rows] = lam_rows
        return out

    pgrid = PrimerGrid(response, per_orbit)
    # step 0: coarse discrete problem, its burns merged per maximum -> initial impulse times
    k0 = max(8, int(np.ceil(initial_per_orbit * W / T)) + 1)
    t0 = np.linspace(0.0, W, k0)
    sol = solve_fixed_epochs(response.matrix(t0)[:, rows], b)
    grid_cost = sol.cost
    w = np.linalg.norm(sol.dv, axis=1)
    on = w > 1e-6 * sol.cost
    times = cluster_epochs(t0[on], w[on], 1.01 * (t0[1] - t0[0]))
    solves = 1
    history = []
    gain = 0.5
    prev_cost = np.inf
    converged = False
    it = 0
    mx = None
    for it in range(max_iter):  # noqa: B007 - the iteration count is reported after the loop
        try:
            sol = solve_fixed_epochs(response.matrix(times)[:, rows], b)
        except UnreachableTargetError:
            # too few impulses for the target: add back the coarse epochs
            times = np.union1d(times, t0)
            sol = solve_fixed_epochs(response.matrix(times)[:, rows], b)
        solves += 1
        lam = full(sol.dual)
        if sol.cost > prev_cost * (1.0 + 1e-12):
            gain *= 0.5
        prev_cost = sol.cost
        mx = primer_maxima(response, lam, grid=pgrid)
        bound = max(0.0, float(lam @ droe)) / mx.max_norm
        history.append((sol.cost, bound, mx.max_norm, int(times.size)))
        w = np.linalg.norm(sol.dv, axis=1)
        # rule 3: remove the impulses that carry (almost) nothing or sit where |p| < 1
        pk = _norm_p(response, lam, times)
        live = (w > 1e-5 * sol.cost) & (pk > 1.0 - 1e-4)
        if not np.any(live):
            live = w >= np.max(w)
        times, w = times[live], w[live]
        # slopes of |p| at the impulses (central differences, one-sided at the window ends)
        h = 1e-5 * T
        tp = np.minimum(times + h, W)
        tm = np.maximum(times - h, 0.0)
        slope = (_norm_p(response, lam, tp) - _norm_p(response, lam, tm)) / (tp - tm)
        interior = (times > h) & (times < W - h)
        # at the window ends only an outward slope is admissible
        moving = interior & (np.abs(slope) * T > slope_tol)
        # rule 2: |p| > 1 away from the impulses
        far = np.array([np.min(np.abs(times - t)) > max_step * T if times.size else True for t in mx.t_s])
        add = mx.t_s[(mx.norm > 1.0 + tol) & far]
        # stop when the conditions hold: no impulse to move or add, or (within tol) the certificate
        # closes, max|p| <= 1 + tol with |p| = 1 at the impulses, which implies d|p|/dt ~ 0 there
        certified = (sol.cost - bound) <= tol * sol.cost and np.all(np.abs(pk[live] - 1.0) <= 10 * tol)
        if mx.max_norm <= 1.0 + 10 * tol and ((not np.any(moving) and add.size == 0) or certified):
            converged = True
            break
        # rule 1: move the impulses slightly towards increasing |p|
        step = np.clip(gain * slope * T * T, -max_step * T, max_step * T)
        times = np.where(moving, np.clip(times + step, 0.0, W), times)
        if add.size:
            times = np.concatenate([times, add[np.argsort(mx.norm[(mx.norm > 1.0 + tol) & far])[::-1][:1]]])
        times = np.unique(np.round(times, 9))

    # the magnitudes from a last fixed-time solve at the final times (Appendix A)
    final = solve_fixed_epochs(response.matrix(times)[:, rows], b)
    solves += 1
    lam = full(final.dual)
    mx = primer_maxima(response, lam, grid=pgrid)
    keep = np.linalg.norm(final.dv, axis=1) > 1e-6 * max(final.cost, 1e-300)
    notes = [f"primer-iterative (Appendix A): {it + 1} iterations, {solves} fixed-time solves"]
    if not converged:
        notes.append(
            "the add/move/remove iteration did not meet the primer conditions; plan is the last iterate"
        )
    return finish_result(
        response,
        droe,
        idx,
        lam,
        mx,
        times[keep],
        final.dv[keep],
        method="primer-iterative",
        converged=converged,
        unique=True,
        notes=notes,
        grid_cost=grid_cost,
        iterations=it + 1,
        solves=solves,
        t_wall=t_wall,
        history=history,
        status=final.status,
        grid=k0,
        scenario=scenario,
        paper_bound_mps=paper_bound_mps,
        tol=max(tol, 1e-6),
        per_orbit=per_orbit,
        raise_on_failure=raise_on_failure,
        droe_j2=droe_j2,
        primer_grid=pgrid,
    )

"""The primer vector of the linear impulsive problem ([CD18] App. A) and its checks.

For the control problem of [CD18] Eqs. 18-19 the final ROE are reached through
``sum_k B(t_k) dv_k = b`` with the impulse response

    B(t) = Phi(t_f, t) Gamma(t)                        (Eq. 3/7: STM x control input matrix)

For a multiplier ``dual`` of the dynamics rows the primer vector is ``p(t) = B(t)^T dual``
(sign chosen so that ``dv_k = |dv_k| p(t_k)``). Lawden's necessary and (for this linear
problem) sufficient conditions, as listed in [CD18] App. A after Prussing:

1. ``|p(t)| <= 1`` on the whole window,
2. ``|p(t_k)| = 1`` at every burn (hence ``d|p|/dt = 0`` at interior burns),
3. ``dv_k / |dv_k| = p(t_k)``.

Weak duality turns any ``dual`` into a certified lower bound ``dual^T b / max_t |p(t)|`` for the
continuous-time problem (:func:`dual_bound`).

| quantity | unit |
|----------|------|
| t_s      | s from the start of the window |
| chief    | ``[a_m, e, i, raan, argp, M]`` (SI, rad) at t = 0 |
| B(t)     | 1/(m/s) |
| dual     | m/s |
| p        | - |
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InvalidInputError
from ...result import fields_json
from .response import ImpulseResponse


def primer_vector(response: ImpulseResponse, dual, t_s):
    """p(t) = B(t)^T dual, (K, 3) dimensionless (``dual`` (6,) in m/s; zeros on free rows)."""
    lam = np.asarray(dual, dtype=float)
    if lam.shape != (6,):
        raise InvalidInputError(f"dual must have 6 entries (zeros on uncontrolled rows), got {lam.shape}")
    return np.einsum("kij,i->kj", response.matrix(t_s), lam)


def fine_grid(response: ImpulseResponse, per_orbit=360):
    """Epochs (s) over the window with ``per_orbit`` points per chief orbit (>= 64 in all), uniform in the
    layer's anomaly (``ImpulseResponse.angle_grid``: uniform in time for the mean-angle layers)."""
    return response.angle_grid(per_orbit)[0]


#: Bound assumed on the fourth derivative of |p|^2 along the burn angle alpha (rad):
#: |d^4 |p|^2 / d alpha^4| <= SMOOTHNESS max|p|^2. |p|^2 is a trigonometric polynomial of degree <= 2 in the
#: latitude for the near-circular control matrices (Gamma holds sin u, cos u), so Bernstein's inequality
#: gives 2^4 = 16; the STM's slow terms (linear in t) and the eccentric control matrix (rational in cos nu)
#: are covered by the factor 2, and by the grid's own fourth differences when they are larger
#: (:meth:`PrimerGrid.smoothness`).
SMOOTHNESS = 32.0
#: Rounds of the certified maximisation (:meth:`PrimerGrid.certified_max`) and the fewest splits of a
#: live interval per round.
CERT_ROUNDS = 8
CERT_SPLIT = 8
#: Points per round the splits aim at when few intervals are live (one evaluation of B per round).
CERT_POINTS = 256
#: Relative accuracy the certified maximum stops at (its upper estimate is within this of a sample):
#: far below the optimum's gap tolerance (1e-7).
CERT_RTOL = 1e-11
#: Most sub-intervals followed per round (|p| flat to round-off over a long stretch); beyond, the
#: upper estimate of the current round is returned (still an upper estimate, less tight).
CERT_MAX_INTERVALS = 50000


def _rise(f2, w, k4):
    """Upper estimates of how far f2 = |p|^2 rises above its larger end value on each interval of the
    sampled sequences ``f2`` (n, S + 1), S >= 3, with spacings ``w`` (n,), for a fourth derivative bounded
    by ``k4`` (n,). Returns (n, S).

    On an interval of width w, f2 exceeds its linear interpolation by at most w^2 / 8 max |f2''|. A
    stencil of four neighbouring samples covering the interval gives the second difference
    f2''(xi) w^2 and the third difference f2'''(eta) w^3 (xi, eta in its span of 3 w); hence on the
    interval max |f2'''| <= |d3| / w^3 + 3 w k4 and max |f2''| <= |d2| / w^2 + 3 w max |f2'''|, i.e.
    the rise is at most |d2| / 8 + 3 |d3| / 8 + 9 k4 w^4 / 8 (small where |p| is flat)."""
    S = f2.shape[1] - 1
    s0 = np.clip(np.arange(S) - 1, 0, S - 3)  # stencil s0 .. s0 + 3 covers interval j = [j, j + 1]
    f0, f1, fb, f3 = f2[:, s0], f2[:, s0 + 1], f2[:, s0 + 2], f2[:, s0 + 3]
    d2 = np.maximum(np.abs(f0 - 2.0 * f1 + fb), np.abs(f1 - 2.0 * fb + f3))
    d3 = np.abs(f3 - 3.0 * fb + 3.0 * f1 - f0)
    return d2 / 8.0 + 3.0 * d3 / 8.0 + 9.0 * k4[:, None] * w[:, None] ** 4 / 8.0


class PrimerGrid:
    """The fine scan of |p(t)| = |B(t)^T lam| of one response, its matrices computed once.

    ``t_s`` (K,) epochs uniform in the layer's anomaly alpha (``ImpulseResponse.angle_grid``, step
    ``step_rad``), ``B`` (K, 6, 3) = B(t_s). Every multiplier of an optimisation (exchange steps, the
    certificate, the primer history) is scanned on the same matrices: ``norms(lam)`` is one product.

    :meth:`certified_max` returns an UPPER estimate of the continuous maximum of |p|: on an interval of
    width w, f = |p|^2 exceeds its linear interpolation by at most ``w^2 / 8 max|f''|``, and ``max|f''|``
    is bounded by the sampled second and third differences plus a ``w^2 k4`` term (:func:`_rise`,
    ``k4`` from :data:`SMOOTHNESS`); intervals whose estimate exceeds the best sample are split (branch
    and bound) until the estimate is within :data:`CERT_RTOL` of a sample. Units: t in s, alpha in rad,
    B in 1/(m/s), lam in m/s.
    """

    def __init__(self, response: ImpulseResponse, per_orbit=360):
        self.response = response
        self.per_orbit = per_orbit
        self.t_s, self.alpha, self.step_rad = response.angle_grid(per_orbit)
        self.B = response.matrix_at_angle(self.alpha)[0]
        self._Bt = np.ascontiguousarray(np.moveaxis(self.B, 1, 0).reshape(6, -1))  # (6, K * 3)

    def _combine(self, lams):
        """sum_i lams[:, i] B[:, i, :] on the grid, (m, K * 3): six multiply-adds of whole rows (no BLAS
        call: a threaded BLAS on a shared machine made this product 20x slower than the arithmetic)."""
        lams = np.asarray(lams, dtype=float)
        out = lams[:, 0, None] * self._Bt[0]
        for i in range(1, 6):
            if np.any(lams[:, i]):
                out += lams[:, i, None] * self._Bt[i]
        return out

    def primer(self, lam):
        """p on the grid, (K, 3)."""
        return self._combine(np.asarray(lam, dtype=float)[None, :])[0].reshape(-1, 3)

    def norms_of(self, lams):
        """|p| on the grid of several multipliers ``lams`` (m, 6): (m, K)."""
        P = self._combine(lams).reshape(len(lams), -1, 3)
        return np.sqrt(np.einsum("mkj,mkj->mk", P, P))

    def norms(self, lam):
        """|p| on the grid, (K,)."""
        return self.norms_of(np.asarray(lam, dtype=float)[None, :])[0]

    def _f_alpha(self, lam, a):
        B, t = self.response.matrix_at_angle(a)
        return np.linalg.norm(np.einsum("kij,i->kj", B, lam), axis=1), t

    def smoothness(self, g):
        """k4 / max|p|^2 (1/rad^4) used for the grid values ``g`` = |p| (see :data:`SMOOTHNESS`)."""
        f2 = g * g
        if f2.size < 5 or not np.max(f2) > 0.0:
            return SMOOTHNESS
        d4 = np.abs(f2[4:] - 4.0 * f2[3:-1] + 6.0 * f2[2:-2] - 4.0 * f2[1:-3] + f2[:-4])
        return max(SMOOTHNESS, 2.0 * float(np.max(d4)) / self.step_rad**4 / float(np.max(f2)))

    def certified_max(self, lam, g=None, sample=None):
        """(upper, best, t_best): ``upper`` >= max_t |p(t)| over the window (continuous, see the class
        docstring), ``best`` the largest |p| sampled (<= the true maximum) at ``t_best`` (s).
        ``g``: |p| on the grid if known; ``sample``: a (t_s, |p(t_s)|) already evaluated (e.g. a zoomed
        local maximum), which only prunes the search sooner.

        Branch and bound on the intervals of the grid: the supremum of |p|^2 on an interval is at most
        its larger end value plus :func:`_rise`; intervals whose estimate exceeds the best sample are
        split and re-estimated until the largest estimate is within :data:`CERT_RTOL` of the best sample.
        """
        lam = np.asarray(lam, dtype=float)
        g = self.norms(lam) if g is None else g
        j = int(np.argmax(g))
        best, t_best = float(g[j]), float(self.t_s[j])
        if sample is not None and sample[1] > best:
            t_best, best = float(sample[0]), float(sample[1])
        if best == 0.0 or g.size < 3:
            return (float(np.max(g)) if g.size < 3 else 0.0), best, t_best
        k4rel = self.smoothness(g)
        f2 = (g * g)[None, :]
        w0 = np.array([self.step_rad])
        # max|p|^2 =: U2 enters k4 = k4rel U2: U2 <= max f2 + max rise(k4rel U2) solved for U2 (rise is
        # affine in U2), then every estimate below uses the current U2
        r0 = _rise(f2, w0, np.array([0.0]))[0]
        r1 = _rise(f2, w0, np.array([k4rel]))[0] - r0
        m = float(np.max(f2))
        c = float(np.max(r1))
        U2 = (m + float(np.max(r0))) / (1.0 - c) if c < 0.5 else np.inf
        if not np.isfinite(U2):
            raise InvalidInputError(
                f"the primer grid is too coarse for a certified maximum ({self.per_orbit} points per orbit)"
            )
        lo, hi = self.alpha[:-1], self.alpha[1:]
        flo, fhi = g[:-1], g[1:]
        up = np.sqrt(np.maximum(flo, fhi) ** 2 + r0 + r1 * U2)
        for _ in range(CERT_ROUNDS):
            live = up > best * (1.0 + CERT_RTOL)
            n_live = int(np.count_nonzero(live))
            if n_live == 0 or n_live * CERT_SPLIT > CERT_MAX_INTERVALS:
                break
            U2 = min(U2, float(np.max(up)) ** 2)
            # few live intervals: split them finer (fewer rounds, i.e. fewer calls of B)
            split = int(np.clip(CERT_POINTS // n_live, CERT_SPLIT, 1024))
            s = np.arange(1, split) / split
            lo, hi, flo, fhi = lo[live], hi[live], flo[live], fhi[live]
            a = lo[:, None] + (hi - lo)[:, None] * s[None, :]  # (n, split - 1) interior points
            fa, ta = self._f_alpha(lam, a.ravel())
            fa = fa.reshape(a.shape)
            jb = int(np.argmax(fa))
            if fa.flat[jb] > best:
                best, t_best = float(fa.flat[jb]), float(ta[jb])
            ends = np.concatenate([lo[:, None], a, hi[:, None]], axis=1)
            fends = np.concatenate([flo[:, None], fa, fhi[:, None]], axis=1)
            w = (hi - lo) / split
            rise = _rise(fends**2, w, np.full(w.shape, k4rel * U2)).ravel()
            lo, hi = ends[:, :-1].ravel(), ends[:, 1:].ravel()
            flo, fhi = fends[:, :-1].ravel(), fends[:, 1:].ravel()
            up = np.sqrt(np.maximum(flo, fhi) ** 2 + rise)
        return max(best, float(np.max(up))), best, t_best


def _zoom_max(f, lo, hi, points=17, rounds=6):
    """Vectorised maximisation of f on the brackets [lo_i, hi_i] by zooming local grids.

    Each round samples ``points`` epochs per bracket (one batched call of f) and shrinks the
    bracket to the two neighbours of the best sample; a final parabola through the best three
    samples gives the maximum. Bracket ends are candidates (maxima on the window boundary).
    Returns (t, f(t)).
    """
    lo = np.asarray(lo, dtype=float).copy()
    hi = np.asarray(hi, dtype=float).copy()
    a0, b0 = lo.copy(), hi.copy()
    s = np.linspace(0.0, 1.0, points)
    best_t = best_f = None
    for _ in range(rounds):
        T = lo[:, None] + (hi - lo)[:, None] * s[None, :]  # (N, points)
        F = f(T.ravel()).reshape(T.shape)
        j = np.argmax(F, axis=1)
        r = np.arange(T.shape[0])
        best_t, best_f = T[r, j], F[r, j]
        jl = np.maximum(j - 1, 0)
        jh = np.minimum(j + 1, points - 1)
        lo, hi = T[r, jl], T[r, jh]
        Fl, Fh = F[r, jl], F[r, jh]
    # parabolic step through (lo, Fl), (best, best_f), (hi, Fh) where the three are distinct
    h = 0.5 * (hi - lo)
    den = Fl - 2.0 * best_f + Fh
    inner = (jl != j) & (jh != j) & (den < 0.0)
    shift = np.where(inner, 0.5 * h * (Fl - Fh) / np.where(inner, den, 1.0), 0.0)
    tp = np.clip(best_t + shift, a0, b0)
    fp = f(tp)
    better = fp > best_f
    return np.where(better, tp, best_t), np.where(better, fp, best_f)


@dataclass(frozen=True)
class PrimerMaxima:
    """Local maxima of |p(t)| over the window, refined to continuous time.

    | field        | meaning                                         | unit |
    |--------------|-------------------------------------------------|------|
    | t_s          | epochs of the local maxima, increasing           | s    |
    | norm         | |p| there                                         | -    |
    | max_norm     | global max of |p| over the window: with ``certified`` an UPPER estimate (branch and bound, :meth:`PrimerGrid.certified_max`), else the largest refined sample | -    |
    | t_max_s      | where it is reached                              | s    |
    | grid_t_s     | the fine grid scanned                            | s    |
    | grid_norm    | |p| on that grid                                 | -    |
    | certified    | ``max_norm`` is an upper estimate of the continuous maximum | - |
    """  # noqa: E501

    t_s: np.ndarray
    norm: np.ndarray
    max_norm: float
    t_max_s: float
    grid_t_s: np.ndarray
    grid_norm: np.ndarray
    certified: bool = True


def grid_local_maxima(g):
    """Mask of the local maxima of samples ``g`` (K >= 2) on a grid: interior points not below either
    neighbour, and an end point not below its one neighbour."""
    ismax = np.zeros(g.size, dtype=bool)
    ismax[1:-1] = (g[1:-1] >= g[:-2]) & (g[1:-1] >= g[2:])
    ismax[0] = g[0] >= g[1]
    ismax[-1] = g[-1] >= g[-2]
    return ismax


def primer_maxima(
    response: ImpulseResponse,
    dual,
    *,
    per_orbit=360,
    max_refine=400,
    grid: PrimerGrid | None = None,
    certify=True,
    min_fraction=0.0,
    rounds=6,
    grid_norms=None,
) -> PrimerMaxima:
    """All local maxima of |p(t)| = |B(t)^T dual| on [0, t_f], refined to continuous time.

    A fine grid uniform in the burn anomaly (``per_orbit`` points per orbit; ``grid`` a
    :class:`PrimerGrid` of the response to reuse its matrices) brackets every local maximum (including
    the window ends); each bracket is then maximised in continuous time (``rounds`` zooms). If more
    than ``max_refine`` grid maxima exist (|p| flat to round-off), the largest ones are refined; grid
    maxima below ``min_fraction`` of the largest are reported with their grid values, not refined.
    With ``certify`` the global maximum ``max_norm`` is the certified upper estimate of
    :meth:`PrimerGrid.certified_max` (>= every |p| in the window), so a weak-duality bound divided by it
    is a true bound. ``grid_norms``: ``grid.norms(dual)`` if the caller has it already.
    """
    lam = np.asarray(dual, dtype=float)
    if grid is None:
        grid = PrimerGrid(response, per_orbit)

    def f(a):
        return grid._f_alpha(lam, a)[0]

    tg, ag = grid.t_s, grid.alpha
    g = grid.norms(lam) if grid_norms is None else np.asarray(grid_norms, dtype=float)
    idx = np.flatnonzero(grid_local_maxima(g))
    if idx.size > max_refine:
        idx = np.sort(idx[np.argsort(g[idx])[::-1][:max_refine]])
    ref = g[idx] >= min_fraction * float(np.max(g[idx]))
    t_ref, f_ref = tg[idx].copy(), g[idx].copy()
    if np.any(ref):
        # zoomed in the grid's anomaly (``ImpulseResponse.matrix_at_angle``: t(alpha) is closed form, so
        # an eccentric chief's B needs no Kepler iteration), then carried to t
        ir = idx[ref]
        lo = ag[np.maximum(ir - 1, 0)]
        hi = ag[np.minimum(ir + 1, ag.size - 1)]
        az, fz = _zoom_max(f, lo, hi, rounds=rounds)
        tz = np.clip(grid.response.angle_coordinate()[1](az), 0.0, grid.response.window_s)
        # a refined point never does worse than its grid point
        better = fz >= g[ir]
        t_ref[ref] = np.where(better, tz, tg[ir])
        f_ref[ref] = np.where(better, fz, g[ir])
    order = np.argsort(t_ref)
    t_ref, f_ref = t_ref[order], f_ref[order]
    j = int(np.argmax(f_ref))
    max_norm, t_max = float(f_ref[j]), float(t_ref[j])
    if certify:
        upper, best, t_best = grid.certified_max(lam, g, sample=(t_max, max_norm))
        if best > max_norm:
            t_max = t_best
        max_norm = max(upper, max_norm)
    return PrimerMaxima(
        t_s=t_ref,
        norm=f_ref,
        max_norm=max_norm,
        t_max_s=t_max,
        grid_t_s=tg,
        grid_norm=g,
        certified=bool(certify),
    )


def dual_bound(response: ImpulseResponse, dual, droe, *, per_orbit=360):
    """Certified lower bound (m/s) on sum |dv| for reaching ``droe`` anywhere in the window.

    Weak duality: for every feasible plan, ``dual^T droe = sum_k p(t_k)^T dv_k <= max|p| sum|dv_k|``,
    so ``sum|dv| >= dual^T droe / max_t |p(t)|`` (max over the continuous window, from
    :func:`primer_maxima`). ``dual`` (6,) has zeros on the uncontrolled rows. Returns
    ``(bound_mps, max_norm, t_max_s)``. Units: ``droe`` dimensionless, ``dual`` m/s.
    """
    lam = np.asarray(dual, dtype=float)
    mx = primer_maxima(response, lam, per_orbit=per_orbit)
    value = float(lam @ np.asarray(droe, dtype=float))
    return max(0.0, value) / max(mx.max_norm, 1e-300), mx.max_norm, mx.t_max_s


@dataclass(frozen=True)
class PrimerCheck:
    """The Appendix A conditions of [CD18] evaluated at a plan.

    | field             | meaning                                                   | unit |
    |-------------------|-----------------------------------------------------------|------|
    | max_norm          | max_t |p(t)| over the window (continuous)                  | -    |
    | t_max_s           | where                                                     | s    |
    | norm_at_burns     | |p(t_k)| at each burn                                      | -    |
    | misalignment_rad  | angle between dv_k and p(t_k) at each burn                 | rad  |
    | slope_at_burns    | d|p|/dt at each burn times the orbital period (0 inside)   | -    |
    | success           | conditions hold within ``tol``                             | -    |
    | message           | what holds / what fails                                   | -    |
    """

    max_norm: float
    t_max_s: float
    norm_at_burns: np.ndarray
    misalignment_rad: np.ndarray
    slope_at_burns: np.ndarray
    success: bool
    message: str

    def to_json(self) -> dict:
        """The fields as JSON types (arrays as lists)."""
        return fields_json(self)


def burn_probe_epochs(response: ImpulseResponse, t_burns):
    """The epochs :func:`check_primer_conditions` evaluates p at: the burns ``t_burns`` (N,) s, then
    the burns +h and -h (h = 1e-4 of the period, clipped to the window), (3N,) s."""
    tb = np.atleast_1d(np.asarray(t_burns, dtype=float))
    h = 1e-4 * response.period_s
    w = response.window_s
    return np.concatenate([tb, np.clip(tb + h, 0.0, w), np.clip(tb - h, 0.0, w)])


def check_primer_conditions(
    response: ImpulseResponse, dual, t_burns, dv_burns, *, tol=1e-5, per_orbit=360, maxima=None, probe_B=None
) -> PrimerCheck:
    """Check Lawden/Prussing's conditions ([CD18] App. A) for burns and a multiplier.

    ``t_burns`` (N,) s, ``dv_burns`` (N, 3) m/s, ``dual`` (6,) m/s. Holds when
    ``max|p| <= 1 + tol``, ``| |p(t_k)| - 1 | <= tol`` and the burns point along ``p``
    (angle <= sqrt(tol) rad); the slope condition is implied at interior burns (reported).
    ``maxima``: the :func:`primer_maxima` of ``dual`` if already computed; ``probe_B``: B (3N, 6, 3) at
    :func:`burn_probe_epochs` of the burns if the caller has it (``result.finish_result`` shares it with
    the plan's assembly).
    """
    lam = np.asarray(dual, dtype=float)
    tb = np.atleast_1d(np.asarray(t_burns, dtype=float))
    dv = np.asarray(dv_burns, dtype=float).reshape(-1, 3)
    mx = primer_maxima(response, lam, per_orbit=per_orbit) if maxima is None else maxima
    if tb.size:
        t_all = burn_probe_epochs(response, tb)
        n = tb.size
        tp, tm = t_all[n : 2 * n], t_all[2 * n :]
        # p at the burns and at +-h around them: one evaluation of B
        if probe_B is None:
            p_all = primer_vector(response, lam, t_all)
        else:
            p_all = np.einsum("kij,i->kj", probe_B, lam)
        p = p_all[:n]
        pn = np.linalg.norm(p, axis=1)
        cosang = np.einsum("kj,kj->k", p, dv) / np.maximum(pn * np.linalg.norm(dv, axis=1), 1e-300)
        mis = np.arccos(np.clip(cosang, -1.0, 1.0))
        slope = (
            (np.linalg.norm(p_all[n : 2 * n], axis=1) - np.linalg.norm(p_all[2 * n :], axis=1))
            / np.maximum(tp - tm, 1e-300)
            * response.period_s
        )
    else:
        pn = mis = slope = np.zeros(0)
    problems = []
    if mx.max_norm > 1.0 + tol:
        problems.append(f"max|p| = {mx.max_norm:.8f} > 1 at t = {mx.t_max_s:.1f} s")
    if pn.size and np.max(np.abs(pn - 1.0)) > tol:
        problems.append(f"|p| at the burns is {np.round(pn, 8).tolist()}, not 1")
    if mis.size and np.max(mis) > np.sqrt(tol):
        problems.append(f"burns deviate from p by up to {np.degrees(np.max(mis)):.4f} deg")
    ok = not problems
    msg = (
        "primer conditions hold: |p| <= 1 everywhere, |p| = 1 and dv || p at the burns"
        if ok
        else "; ".join(problems)
    )
    return PrimerCheck(
        max_norm=mx.max_norm,
        t_max_s=mx.t_max_s,
        norm_at_burns=pn,
        misalignment_rad=mis,
        slope_at_burns=slope,
        success=ok,
        message=msg,
    )

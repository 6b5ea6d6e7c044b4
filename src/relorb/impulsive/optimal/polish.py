"""Newton polish of the continuous-time optimum on its burn epochs ([CD18] Eqs. 18-19, App. A).

Once the exchange steps of :mod:`.optimize` have found which maxima of the primer vector are active,
the continuous-time optimum with ``n`` burns at epochs ``tau_k`` with magnitudes ``c_k`` and the
multiplier ``lam`` solves the square system (Lawden / Prussing conditions, [CD18] App. A)

    sum_k c_k B(tau_k) p_k = b          (m rows: the target, burns along the primer)
    |p_k|^2 = 1                          (n rows: |p| = 1 at the burns)
    p_k . dp_k/dt = 0                    (one row per interior burn: |p| stationary there)

with ``p_k = B(tau_k)^T lam`` (``B = Phi(t_f, t) Gamma(t)``, 1/(m/s); lam in m/s). Newton's method on
it converges quadratically from the exchange's iterate, where the exchange alone converges only
linearly (the excess of max|p| over 1 shrinks ~4x per SOCP solve). ``dB/dt`` and ``d^2B/dt^2`` are
central differences (step :data:`DT_FRACTION` of the orbit's 1/n). Nothing here is trusted: the caller
certifies the result by the weak-duality bound with the certified max|p| and by the plan's residual.

| quantity | unit |
|----------|------|
| tau      | s from the window start |
| c        | m/s (burn magnitudes) |
| lam      | m/s |
"""

from __future__ import annotations

import numpy as np

#: Step of the central differences of B(t), as a fraction of 1/n (s).
DT_FRACTION = 1e-4
#: Newton iterations at most; the residual tolerance (relative, per block) that ends them. The
#: stationarity rows are met to STATIONARITY_TOL only: their central difference carries a round-off of
#: ~eps / DT_FRACTION = 2e-12, and an epoch off the maximum by d changes |p| there by O(d^2) only.
MAX_NEWTON = 10
NEWTON_TOL = 1e-12
STATIONARITY_TOL = 1e-9
#: Newton gives up once its scaled residual exceeds this multiple of the starting one (the start is outside
#: the basin; the caller tries its other start or goes on with the exchange). Measured on 40 random ``auto``
#: cases (2026-12-22): converging runs grew at most 2.3x before falling; the one failure went 0.17 -> 2e3
#: and wandered for all 10 iterations (~5 ms) before being dropped.
DIVERGENCE_FACTOR = 1e3


def _newton(response, rows, b, lam, tau, c, *, max_iter=MAX_NEWTON):
    """Newton on the optimality conditions above, from ``lam`` (m,), ``tau`` (n,) s, ``c`` (n,) m/s.

    Burns at the window ends stay there (no stationarity row). Returns ``(lam, tau, c, converged)``,
    ``converged`` when the residual of every block is below :data:`NEWTON_TOL` (relative); not converged
    at once when the scaled residual grows past :data:`DIVERGENCE_FACTOR` times the starting one."""
    rows = list(rows)
    W = float(response.window_s)
    inv_n = response.period_s / (2.0 * np.pi)
    h = DT_FRACTION * inv_n
    lam = np.asarray(lam, dtype=float).copy()
    tau = np.asarray(tau, dtype=float).copy()
    c = np.asarray(c, dtype=float).copy()
    n, m = tau.size, lam.size
    if n == 0 or not np.any(lam):
        return lam, tau, c, False
    fixed = (tau <= h) | (tau >= W - h)
    tau = np.where(tau <= h, 0.0, np.where(tau >= W - h, W, tau))
    free = np.flatnonzero(~fixed)
    nf = free.size
    bn = float(np.linalg.norm(b))
    lam_s, c_s = float(np.linalg.norm(lam)), max(float(np.sum(c)), 1e-300)
    res0 = None  # the scaled residual at the start (DIVERGENCE_FACTOR)
    for _ in range(max_iter + 1):
        tt = np.concatenate([tau, tau[free] + h, tau[free] - h])
        Ball = response.matrix(np.clip(tt, 0.0, W))[:, rows]  # (n + 2 nf, m, 3)
        B0 = Ball[:n]
        Bp, Bm = Ball[n : n + nf], Ball[n + nf :]
        p = np.einsum("kij,i->kj", B0, lam)
        F1 = np.einsum("kij,kj->i", B0, c[:, None] * p) - b
        F2 = np.einsum("kj,kj->k", p, p) - 1.0
        if nf:
            B1 = (Bp - Bm) / (2.0 * h)
            B2 = (Bp - 2.0 * B0[free] + Bm) / (h * h)
            p1 = np.einsum("kij,i->kj", B1, lam)
            p2 = np.einsum("kij,i->kj", B2, lam)
            F3 = np.einsum("kj,kj->k", p[free], p1)
        else:
            p1 = p2 = np.zeros((0, 3))
            F3 = np.zeros(0)
        done = (
            np.linalg.norm(F1) <= NEWTON_TOL * bn
            and np.max(np.abs(F2)) <= NEWTON_TOL
            and (nf == 0 or np.max(np.abs(F3)) * inv_n <= STATIONARITY_TOL)
        )
        if done:
            return lam, tau, c, True
        # Jacobian (rows F1, F2, F3; columns lam, c, tau_free), scaled to order one
        J = np.zeros((m + n + nf, m + n + nf))
        Bp_k = np.einsum("kij,kj->ki", B0, p)  # B_k p_k (n, m)
        J[:m, :m] = np.einsum("k,kij,klj->il", c, B0, B0)
        J[:m, m : m + n] = Bp_k.T
        J[m : m + n, :m] = 2.0 * Bp_k
        if nf:
            dBp = np.einsum("kij,kj->ki", B1, p[free]) + np.einsum("kij,kj->ki", B0[free], p1)  # (nf, m)
            J[:m, m + n :] = (c[free][:, None] * dBp).T
            J[m + free, m + n + np.arange(nf)] = 2.0 * F3
            J[m + n :, :m] = dBp
            J[m + n + np.arange(nf), m + n + np.arange(nf)] = np.einsum("kj,kj->k", p1, p1) + np.einsum(
                "kj,kj->k", p[free], p2
            )
        F = np.concatenate([F1, F2, F3])
        col = np.concatenate([np.full(m, lam_s), np.full(n, c_s), np.full(nf, inv_n)])
        row = np.concatenate([np.full(m, 1.0 / max(bn, 1e-300)), np.ones(n), np.full(nf, inv_n)])
        res = float(np.linalg.norm(row * F))
        if res0 is None:
            res0 = res
        elif not res <= DIVERGENCE_FACTOR * res0:  # diverging (or NaN): outside Newton's basin
            return lam, tau, c, False
        Js = row[:, None] * J * col[None, :]
        try:
            dx = np.linalg.lstsq(Js, -row * F, rcond=None)[0] * col
        except np.linalg.LinAlgError:
            return lam, tau, c, False
        if not np.all(np.isfinite(dx)):
            return lam, tau, c, False
        # a step never moves a burn by more than 1/20 of an orbit (outside Newton's basin otherwise)
        dt = dx[m + n :]
        lim = 0.05 * response.period_s
        scale = min(1.0, lim / max(float(np.max(np.abs(dt))) if nf else 0.0, 1e-300))
        lam = lam + scale * dx[:m]
        c = c + scale * dx[m : m + n]
        if nf:
            tau[free] = np.clip(tau[free] + scale * dt, 0.0, W)
    return lam, tau, c, False


def kkt_polish(response, rows, b, lam, tau, c, *, max_iter=MAX_NEWTON, max_drops=3):
    """Newton on the optimality conditions (module docstring) from ``lam`` (m,) m/s, ``tau`` (n,) s and
    ``c`` (n,) m/s, with an active-set step: a solution with a burn of negative magnitude (a stationary
    point that is not the optimum: that burn would push against p) drops it and Newton restarts from
    there, at most ``max_drops`` times. Returns ``(lam, tau, c, ok)``: ``ok`` when Newton converged with
    every ``c > 0`` and every epoch in the window (the caller still certifies it)."""
    lam = np.asarray(lam, dtype=float)
    tau = np.asarray(tau, dtype=float)
    c = np.asarray(c, dtype=float)
    for _ in range(max_drops + 1):
        lam, tau, c, conv = _newton(response, rows, b, lam, tau, c, max_iter=max_iter)
        if not conv:
            return lam, tau, c, False
        if np.all(c > 0.0):
            return lam, tau, c, bool(np.all((tau >= 0.0) & (tau <= response.window_s)))
        if tau.size <= 1:
            return lam, tau, c, False
        keep = np.arange(tau.size) != int(np.argmin(c))
        tau, c = tau[keep], np.maximum(c[keep], 0.0)
    return lam, tau, c, False

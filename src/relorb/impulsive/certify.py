"""A true lower bound on the delta-v of any plan, cheap enough to certify every closed-form plan.

Weak duality of the linear impulsive problem ([CD18] Eqs. 18-19, App. A): for ANY multiplier
``lam`` (6,) with zeros on the uncontrolled rows, every plan (burns at any epochs, in any RTN
direction) reaching ``droe`` on the controlled rows through the layer's model costs at least

    dv_LB(lam) = lam^T droe / max_{t in [0, t_f]} |B(t)^T lam|,      B(t) = Phi(t_f, t) Gamma(t).

The convex optimum (``impulsive.optimal``) finds the best ``lam`` by SOCPs and a Newton polish. Here a few
candidate multipliers are tried instead, each giving a true bound whatever its quality:

| candidate | multiplier direction | what it reproduces |
|---|---|---|
| ``da`` | ``e_0 sign(d(da))`` | the ``|d(da)|/2`` term of Eq. 22 |
| ``dlambda`` | ``e_1 sign(d(dlambda))`` | the ``|d(dlambda)|/max(2, 3 dM)`` term of Eq. 22 |
| ``de`` | ``(0, 0, d(de)) / ||d(de)||`` | the ``||d(de)||/2`` term of Eq. 22 / 21 |
| ``di`` | ``(0, 0, 0, 0, d(di)) / ||d(di)||`` | the single-burn cross-track bound |
| ``primer-of-plan`` | least squares ``B(t_k)^T lam = dv_k / |dv_k|`` at the plan's burns | the plan itself when it is optimal |
| ``primer-of-plan-stationary`` | the same with ``d|p|/dt = 0`` at interior burns, when the first leaves ``lam`` undetermined | an optimal plan of few burns (e.g. one cross-track burn) |
| ``in+out`` | the best in-plane and out-of-plane ones, each scaled to max|p| = 1, weighted by their bounds | ``sqrt(LB_in^2 + LB_out^2)`` (Minkowski) |

The maximum of ``|p(t)|`` is taken over the continuous window: an UPPER estimate of it by branch and
bound on a grid uniform in the burn anomaly (:data:`BOUND_PER_ORBIT` points per orbit,
``optimal.primer.PrimerGrid.certified_max``, the same as the convex optimum's certificate; all
candidates share the grid's matrices), so the bound is as certified as the optimum's own. Where the
maximum has a closed form (the near-circular layers' ``da``, ``dlambda``, ``de``, ``di`` and every
cross-track multiplier of the Keplerian eccentric layer), :func:`analytic_lower_bound` gives the bound
without the grid. Unlike Eq. 21 / 22 as printed,
these bounds hold for every e and for plans with radial, tangential and cross-track components,
because the maximum is computed through the model, not read from Table 1.

| quantity | unit |
|----------|------|
| droe     | - (dimensionless ROE) |
| lam      | - (scale-free direction; the bound is invariant to its scale) |
| bounds   | m/s |
"""  # noqa: E501 (Markdown tables)

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import MU_EARTH
from ..relative.roe import check_chief
from ..relative.stm import stm_elements_kernel
from .layers import check_layer
from .optimal.primer import PrimerGrid
from .optimal.response import ImpulseResponse

#: Grid points per orbit of the primer scan (uniform in the layer's burn anomaly: mean anomaly for the
#: near-circular layers, true anomaly for the others, ``optimal.response.ImpulseResponse.angle_grid``): one
#: sample per 2 deg. ``auto`` scans the certified optimum on the same grid, so B(t) is computed once for
#: both; the branch and bound of the certified max|p| makes the grid's density a matter of speed only.
BOUND_PER_ORBIT = 180


#: Half-step [s] of the central difference of B(t) in the ``primer-of-plan-stationary`` candidate (a
#: candidate only: any multiplier gives a true bound, so this step sets its quality, not the bound's rigour).
STATIONARY_DT_S = 1.0


def _stationary_primer(B_of, t, dv, nrm, inner, rows, A, rhs, chief):
    """The ``primer-of-plan`` equations ``B(t_k)^T lam = u_k`` leave ``lam`` undetermined (rank below the
    number of controlled rows, e.g. one cross-track burn: one equation for the two di rows); the optimum's
    primer also has ``|p|`` stationary at its interior burns, ``u_k . d/dt (B(t_k)^T lam) = 0`` ([CD18]
    App. A: |p| has a maximum of 1 there), so these rows (scaled by 1 / n to the units of p) are added and
    the system solved again. Returns the multiplier (6,) or None."""
    tk, uk = t[inner], dv[inner] / nrm[inner, None]
    dB = (B_of(tk + STATIONARY_DT_S) - B_of(tk - STATIONARY_DT_S))[:, list(rows), :] / (2.0 * STATIONARY_DT_S)
    n = float(np.sqrt(MU_EARTH / float(chief[0]) ** 3))
    S = np.einsum("kjc,kc->kj", dB, uk) / n  # (k, r): u_k . dp/dt (t_k) / n
    sol = np.linalg.lstsq(np.vstack([A, S]), np.concatenate([rhs, np.zeros(len(tk))]), rcond=None)[0]
    if not (np.all(np.isfinite(sol)) and np.any(sol)):
        return None
    lam = np.zeros(6)
    lam[list(rows)] = sol
    return lam


@dataclass(frozen=True)
class TrueBound:
    """A certified lower bound (weak duality) and the multiplier that gave it.

    | field       | meaning                                             | unit |
    |-------------|-----------------------------------------------------|------|
    | bound_mps   | the best candidate's bound (0: zero target; NaN: ``needed`` out of reach) | m/s |
    | which       | name of the candidate that gave it                  | -    |
    | dual        | its multiplier, scaled so that max_t |p(t)| = 1     | m/s  |
    | candidates  | {name: bound_mps} of the candidates refined (no other could beat it) | m/s |
    """

    bound_mps: float
    which: str
    dual: np.ndarray
    candidates: dict

    @property
    def success(self) -> bool:
        return bool(np.isfinite(self.bound_mps) and self.bound_mps >= 0.0)

    @property
    def message(self) -> str:
        if not self.success:
            return f"no certified bound (no candidate reaches the bound asked for; best {self.which!r})"
        return f"true lower bound {self.bound_mps:.6g} m/s (weak duality, multiplier {self.which!r})"

    def to_json(self) -> dict:
        return {
            "bound_mps": float(self.bound_mps),
            "which": self.which,
            "dual": [float(x) for x in self.dual],
            "candidates": {k: float(v) for k, v in self.candidates.items()},
        }


def analytic_lower_bound(chief, droe, window_s, layer, rows) -> TrueBound | None:
    """The ``da``, ``dlambda``, ``de`` and ``di`` candidates of the module table with max_t |p(t)| in closed form,
    for the near-circular layers (Gamma of Eq. 10, the STM of Eq. 8 or Eq. 12): Eq. 22's terms as true
    bounds, without a scan of B(t). With ``mu = Phi(t_f, t)^T lam`` and Eq. 10,

        n a p = (-2 mu_1 + mu_2 sin u - mu_3 cos u,  2 mu_0 + 2 mu_2 cos u + 2 mu_3 sin u,  mu_4 cos u + mu_5 sin u)

    | candidate | lam | mu | (n a max_t |p|)^2, an upper estimate |
    |---|---|---|---|
    | ``da`` | e_0 | e_0 (the da row of Phi is the identity's) | 4 (exact) |
    | ``dlambda`` | e_1 | mu_0 = Phi_10(tau), mu_1 = 1, mu_4 = Phi_14(tau) | 4 + 4 Phi_10(t_f)^2 + Phi_14(t_f)^2 (both linear in tau = t_f - t: largest at t = 0; above the exact value by Phi_14^2 / (8 (1 + Phi_10^2)) relative at most: (kappa F S / (1.5 n))^2 / 8 <= 1.5e-6 in LEO) |
    | ``de`` | (0, 0, e_hat) | (mu_2, mu_3) = R(omega_dot tau)^T e_hat, unit: n a p = (sin(u - phi), 2 cos(u - phi), 0) | 4 (exact once the window holds half an orbit) |
    | ``di`` | (0, 0, 0, 0, i_hat) | mu_0 = Phi_50(tau) lam_5, mu_4 = lam_4 + Phi_54(tau) lam_5, mu_5 = lam_5 | 4 mu_0(t_f)^2 + max(lam_4^2, mu_4(t_f)^2) + lam_5^2 (Cauchy-Schwarz on the cross-track part; mu_0, mu_4 linear in tau) |

    Each maximum is an upper estimate, so each ``lam^T droe / max|p|`` is a true lower bound on every plan
    (weak duality). For the Keplerian eccentric layer (Eq. 13 with Eq. 12) with only the cross-track rows
    controlled, every multiplier has its maximum in closed form (:func:`_eccentric_cross_track_bound`) and
    the best direction is taken. Returns the best as a :class:`TrueBound` (``candidates`` all of them), or
    None for the other layers and row sets or when no candidate's rows are controlled with a nonzero
    target. Units: m/s.
    """  # noqa: E501 (Markdown table)
    spec = check_layer(layer)
    if spec.gamma == "eccentric" and spec.stm == "kepler" and set(rows) == {4, 5}:
        return _eccentric_cross_track_bound(check_chief(chief, spec.kind), np.asarray(droe, dtype=float))
    if spec.gamma != "near-circular" or spec.stm not in ("j2-near-circular", "kepler"):
        return None
    c = check_chief(chief, spec.kind)
    a = float(c[0])
    na = float(np.sqrt(MU_EARTH / a**3)) * a
    phi = stm_elements_kernel(a, float(c[1]), float(c[2]), float(c[4]), float(window_s), spec.stm)
    mask = np.zeros(6)
    mask[list(rows)] = 1.0
    b = np.asarray(droe, dtype=float) * mask

    def n_a_p_max(name, lam):  # the table's upper estimate of n a max_t |p| for the unit multiplier lam
        if name == "dlambda":
            return float(np.sqrt(4.0 + 4.0 * phi[1, 0] ** 2 + phi[1, 4] ** 2))
        if name == "di":
            l4, l5 = float(lam[4]), float(lam[5])
            mu0, mu4 = phi[5, 0] * l5, l4 + phi[5, 4] * l5
            return float(np.sqrt(4.0 * mu0**2 + max(l4**2, mu4**2) + l5**2))
        return 2.0  # da, de

    found, best = {}, None
    for name, idx in (("da", [0]), ("dlambda", [1]), ("de", [2, 3]), ("di", [4, 5])):
        if all(i in rows for i in idx) and np.any(b[idx]):
            lam = np.zeros(6)
            lam[idx] = b[idx] / np.linalg.norm(b[idx])
            mx = n_a_p_max(name, lam) / na  # max |p| for the unit multiplier (p = B^T lam, B in 1/(m/s))
            found[name] = float(lam @ b) / mx
            if best is None or found[name] > found[best[0]]:
                best = (name, lam / mx)
    if best is None:
        return None
    return TrueBound(found[best[0]], best[0], best[1], found)


#: Directions of the cross-track multiplier scanned by :func:`_eccentric_cross_track_bound` (each gives a
#: true bound; a parabola through the best three refines the best).
CROSS_TRACK_DIRECTIONS = 720


def _eccentric_cross_track_bound(c, droe):
    """The cross-track rows of the Keplerian eccentric layer: for ``lam = (0, 0, 0, 0, cos phi, sin phi)``
    the STM of Eq. 12 leaves lam unchanged and Eq. 13 gives ``p = (0, 0, eta cos(theta - phi) / (n a f))``,
    ``theta = omega + nu``, ``f = 1 + e cos nu``. With ``psi = omega - phi``, ``h(nu) = cos(psi + nu) / (1 + e
    cos nu)`` is stationary where ``sin(psi + nu) = -e sin psi`` (its derivative's numerator is
    ``-sin(psi + nu) - e sin psi``), so ``max_nu |h|`` is the larger |h| at ``psi + nu = -asin(e sin psi)``
    and ``pi + asin(e sin psi)``: an upper estimate of max_t |p| over any window (exact once the window
    holds the maximising nu, e.g. an orbit). Every direction gives a true bound ``lam^T droe / max|p|``;
    the best of :data:`CROSS_TRACK_DIRECTIONS`, refined by a parabola, is returned as ``"di-best"`` beside
    the ``"di"`` direction of the module table. ``c`` a validated chief, ``droe`` (6,). Units: m/s."""
    a, e, w = float(c[0]), float(c[1]), float(c[4])
    eta = float(np.sqrt(1.0 - e * e))
    na = float(np.sqrt(MU_EARTH / a**3)) * a
    b4, b5 = float(droe[4]), float(droe[5])
    if b4 == 0.0 and b5 == 0.0:
        return None

    def bounds(phi):
        psi = w - phi
        x = np.arcsin(e * np.sin(psi))
        h = np.maximum(
            np.abs(np.cos(-x)) / (1.0 + e * np.cos(-x - psi)),
            np.abs(np.cos(np.pi + x)) / (1.0 + e * np.cos(np.pi + x - psi)),
        )
        return (np.cos(phi) * b4 + np.sin(phi) * b5) / (eta * h / na), eta * h / na

    phi_di = float(np.arctan2(b5, b4))
    step = 2.0 * np.pi / CROSS_TRACK_DIRECTIONS
    grid = phi_di + step * np.arange(-CROSS_TRACK_DIRECTIONS // 2, CROSS_TRACK_DIRECTIONS // 2)
    val, _ = bounds(grid)
    j = int(np.argmax(val))
    fl, f0, fh = val[j - 1], val[j], val[(j + 1) % val.size]
    den = fl - 2.0 * f0 + fh
    phis = [phi_di, grid[j]] + ([grid[j] + 0.5 * step * (fl - fh) / den] if den < 0.0 else [])
    vals, mxs = bounds(np.array(phis))
    k = int(np.argmax(vals))
    lam = np.zeros(6)
    lam[4], lam[5] = np.cos(phis[k]), np.sin(phis[k])
    return TrueBound(
        float(vals[k]),
        "di" if k == 0 else "di-best",
        lam / mxs[k],
        {"di": float(vals[0]), "di-best": float(vals[k])},
    )


def true_lower_bound(
    chief, droe, window_s, layer, rows, plan=None, primer_grid=None, needed=None
) -> TrueBound | None:
    """A true lower bound (m/s) on every plan reaching ``droe`` on ``rows`` within ``window_s`` through
    the control ``layer`` (see the module docstring). ``plan``: a :class:`~relorb.impulsive.plan.ManeuverPlan`
    whose burns suggest the ``primer-of-plan`` multiplier (optional). ``chief`` must be valid for the
    layer's ROE set (as every Reconfiguration's is). ``primer_grid``: an
    :class:`~relorb.impulsive.optimal.primer.PrimerGrid` of the same chief, window and layer to reuse
    (built here otherwise). ``needed`` (m/s): when no candidate can reach it (every candidate's bound
    with the GRID maximum of |p|, an upper estimate of its true bound, is below ``needed``), the result
    is returned at once, without the certified maximum, and is NOT a bound: ``bound_mps`` NaN,
    ``success`` False, ``dual`` the most promising multiplier scaled to grid max |p| = 1 (e.g. ``auto``:
    the closed form cannot be certified and the optimum is computed, warm-started from that primer)."""
    spec = check_layer(layer)
    c = check_chief(chief, spec.kind)
    window_s = float(window_s)
    if primer_grid is None:
        primer_grid = PrimerGrid(ImpulseResponse(c, window_s, spec.name), BOUND_PER_ORBIT)
    B_of = primer_grid.response.matrix
    d = np.asarray(droe, dtype=float)
    rows = tuple(rows)
    mask = np.zeros(6)
    mask[list(rows)] = 1.0
    b = d * mask
    names, lams = [], []
    for name, idx in (("da", [0]), ("dlambda", [1]), ("de", [2, 3]), ("di", [4, 5])):
        if all(i in rows for i in idx) and np.any(b[idx]):
            lam = np.zeros(6)
            lam[idx] = b[idx] / np.linalg.norm(b[idx])
            names.append(name)
            lams.append(lam)
    if plan is not None and plan.maneuvers:
        t = np.array([m.t_s for m in plan.maneuvers])
        dv = np.array([m.dv_rtn_mps for m in plan.maneuvers])
        nrm = np.linalg.norm(dv, axis=1)
        keep = nrm > 0
        if keep.any():
            B = B_of(t[keep])[:, list(rows), :]  # (k, r, 3)
            A = np.transpose(B, (0, 2, 1)).reshape(-1, len(rows))  # rows: p_j(t_k) = B_kj^T lam
            rhs = (dv[keep] / nrm[keep, None]).reshape(-1)
            sol, _, rank, _ = np.linalg.lstsq(A, rhs, rcond=None)
            if np.all(np.isfinite(sol)) and np.any(sol):
                lam = np.zeros(6)
                lam[list(rows)] = sol
                names.append("primer-of-plan")
                lams.append(lam)
            inner = keep & (t > STATIONARY_DT_S) & (t < window_s - STATIONARY_DT_S)
            if rank < len(rows) and inner.any():
                lam = _stationary_primer(B_of, t, dv, nrm, inner, rows, A, rhs, c)
                if lam is not None:
                    names.append("primer-of-plan-stationary")
                    lams.append(lam)
    if not lams:
        return TrueBound(0.0, "none", np.zeros(6), {})
    L = np.array(lams)
    if "di" in names and any(n in names for n in ("da", "dlambda", "de")):
        g0 = primer_grid.norms_of(L).max(axis=1)
        opt0 = np.where(g0 > 0, (L @ b) / np.where(g0 > 0, g0, 1.0), 0.0)
        j_in = max((j for j, n in enumerate(names) if n in ("da", "dlambda", "de")), key=lambda j: opt0[j])
        j_out = names.index("di")
        # the Minkowski combination: each part scaled to grid max|p| = 1, weighted by its bound
        lam = opt0[j_in] * L[j_in] / g0[j_in] + opt0[j_out] * L[j_out] / g0[j_out]
        names.append("in+out")
        L = np.vstack([L, lam])
    values = L @ b
    G = primer_grid.norms_of(L)  # (m, K) grid |p|
    gmax = G.max(axis=1)
    optimistic = np.where((values > 0) & (gmax > 0), values / np.where(gmax > 0, gmax, 1.0), 0.0)
    if needed is not None and float(np.max(optimistic)) < needed:
        j = int(np.argmax(optimistic))
        return TrueBound(float("nan"), names[j], L[j] / gmax[j] if gmax[j] > 0 else L[j], {})
    found, best_j, best, done = {}, None, 0.0, []
    for j in np.argsort(optimistic)[::-1]:  # the grid maximum is <= the true one: an optimistic bound
        if optimistic[j] <= best:
            break
        # a multiplier parallel to one refined already gives the same bound (e.g. a primer-of-plan equal
        # to the de multiplier): not refined again
        u = L[j] / np.linalg.norm(L[j])
        if any(abs(float(u @ L[i])) / np.linalg.norm(L[i]) > 1.0 - 1e-12 for i in done):
            continue
        done.append(j)
        # an UPPER estimate of the continuous max of |p| (branch and bound, PrimerGrid.certified_max)
        mx = primer_grid.certified_max(L[j], G[j])[0]
        found[names[j]] = float(values[j] / mx)
        if found[names[j]] > best:
            best, best_j = found[names[j]], (j, mx)
    if best_j is None:
        return TrueBound(0.0, "none", np.zeros(6), found)
    j, mx = best_j
    # p = B^T lam with B in 1/(m/s) is dimensionless once lam is scaled to max|p| = 1: lam is then in m/s
    return TrueBound(float(best), names[j], L[j] / mx, found)

"""Out-of-plane control by one cross-track burn ([CD18] Secs. V.A and VI.A).

| layer                  | paper                | location                                        | size |
|------------------------|----------------------|-------------------------------------------------|------|
| j2-near-circular       | Eqs. 24-26, Table 2  | Eq. 26 iterated from Eq. 23 (Table 2)            | Eq. 25 |
| kepler-near-circular | Eq. 23 (J2-naive) | u_N = atan(d(diy)/d(dix)) + k pi | n a |  | d(di) |  |  |
| kepler-eccentric | Eqs. 35-36 | theta_N = atan(d(diy)/d(dix)) + k pi | Eq. 36 (corrected) |

The size is then the least-squares solution of the two di rows of Eq. 19 at that location
(``B(t) = Phi(t_f, t) Gamma(t)``, ``relative.stm`` / ``relative.control_input_matrix``), which is exact
because the location makes the burn's effect collinear with the target; the residual proves it.

Corrected typo in Eq. 36 ([CD18]): ``|dv_N| = n a (1 + e cos theta_N) / eta ||d(di)||`` must read
``(1 + e cos nu_N)`` (nu_N = theta_N - omega), as Eq. 35 it is derived from says. Test 7 has
omega = 0, where the two coincide; with omega != 0 the printed form misses the linear model
(``tests/impulsive/test_outofplane.py::test_eq36_uses_true_anomaly``).

Eq. 26 is solved as printed (fixed point ``tan(u+) = d(diy)/d(dix) - b (u_f - u-)``, ``b = 2 kappa T / (n +
kappa (eta P + Q))``, Table 2) until the step is below 1e-14 rad; it converges linearly with
rate ~b (1.4e-3 for Test 4), i.e. in ~6 iterations to 1e-14 rad. "Only one iteration is
sufficient" (Sec. V.A) holds at the centimetre level only: measured for Test 4, one iteration
leaves 8e-5 rad and 3.1 cm of a*diy, two 1e-7 rad and 4e-5 m, three 1.5e-10 rad and 6e-8 m. Among the k pi
branches inside the window the cheapest
is returned unless ``k`` is given; under J2 that is the earliest (the diy drift ``2 kappa T tau dix``
then helps most), which is the paper's 0.0670 rad for Test 4.

With the eccentric control matrix of Eq. 13 a cross-track burn also changes the relative
eccentricity vector (third column, ``e_y / tan i`` and ``-e_x / tan i`` terms): one burn is then
exact for di only, and disturbs de (measured 2.1 m of a*dey for Test 7); with the Eq. 14 set
(``relative`` control model ``"eccentric-polar"``) it would not. The plan's ``reached_m`` shows it.

| quantity | unit |
|----------|------|
| chief | mean elements at the window start (SI, rad) |
| droe | - (dimensionless) |
| t_s | s from the window start |
| u_rad | mean (near-circular) / true (eccentric) argument of latitude, [0, 2 pi) |
| dv | m/s RTN |
"""

from __future__ import annotations

import numpy as np

from ...errors import ConvergenceError, UnreachableTargetError
from ...orbit.elements import mean_motion
from ...orbit.kepler import mean_from_true_kernel, true_from_mean_kernel, wrap_2pi
from ...orbit.secular import kappa_j2
from ...relative.roe import check_chief
from ...relative.stm import u_rate_kernel
from ..bounds import outofplane_lower_bound
from ..layers import LAYERS, check_layer
from ..plan import RESIDUAL_TOL_M, Maneuver, ManeuverPlan, SchemeInfo
from ..problem import burn_factors_kernel, coupling_effects_kernel
from .inplane import check_droe, check_window

OUTOFPLANE = (4, 5)

_SCHEME = {
    "j2-near-circular": "cross-track-j2 (Eqs. 25-26)",
    "kepler-near-circular": "cross-track-kepler (Eq. 23)",
    "kepler-eccentric": "cross-track-eccentric (Eq. 36)",
}


def eq26_drift_coefficient(chief):
    """``b = 2 kappa T / (n + kappa (eta P + Q))`` of Eq. 24 / 26 (per rad of u), kappa at e = 0 as in
    Eq. 8."""
    c = check_chief(chief)
    return _eq26_b(c, u_rate_kernel(c[0], c[1], c[2]))


def _eq26_b(chief, udot):
    """``b`` of Eq. 24 / 26 for a validated chief and its du/dt ``udot`` (Eq. 9)."""
    return float(2.0 * kappa_j2(chief[0], 0.0) * np.sin(chief[2]) ** 2 / udot)


def solve_eq26(di_target, u_start, u_f, b, tol=1e-14, max_iter=50):
    """Fixed-point iteration of Eq. 26 ([CD18] Table 2) from ``u_start`` on its k pi branch.

    Iterates on the offset ``v = u - j pi`` from the branch (|v| <= pi/2, so the 1e-14 rad step
    test is not defeated by the rounding of a large unwrapped u). Returns the converged u_N (rad,
    same branch) and the number of iterations; ConvergenceError if the step stays above ``tol``
    after ``max_iter`` iterations. With ``d(dix) = 0`` the solution is ``cos u_N = 0`` exactly.
    ``u_start`` may be an array (every opportunity of a window at once, each iterated until its own step
    is below ``tol``: the same operations as one at a time); the results are then arrays too.
    """
    dix, diy = float(di_target[0]), float(di_target[1])
    scalar = np.ndim(u_start) == 0
    u0 = np.atleast_1d(np.asarray(u_start, dtype=float))
    j = np.round(u0 / np.pi)  # (half to even, as Python's round)
    v = u0 - j * np.pi
    its = np.zeros(u0.shape, dtype=int)

    def out(u):
        return (float(u[0]), int(its[0])) if scalar else (u, its)

    if dix == 0.0:
        return out(j * np.pi + np.copysign(0.5 * np.pi, np.where(v != 0, v, 1.0)))
    live = np.ones(u0.shape, dtype=bool)
    step = np.full(u0.shape, np.inf)
    for it in range(1, max_iter + 1):
        jl, vl = j[live], v[live]
        base = np.arctan2(diy - b * (u_f - jl * np.pi - vl) * dix, dix)  # tan(base) = diy/dix - b (u_f - u)
        new = base + np.pi * np.round((vl - base) / np.pi)  # stay on the branch
        step[live] = np.abs(new - vl)
        v[live] = new
        its[live] = it
        live &= ~(step < tol)
        if not live.any():
            return out(j * np.pi + v)
    raise ConvergenceError(
        f"Eq. 26 fixed point did not converge in {max_iter} iterations (last step "
        f"{float(np.max(step)):.2e} rad)",
        result=out(j * np.pi + v)[0],
    )


def opportunities(chief, di_target, window_s, layer):
    """Cross-track burn locations inside the window: ``(t_s, angle_rad, iterations)`` in time order."""
    spec = check_layer(layer)
    return opportunities_kernel(check_chief(chief, spec.kind), di_target, window_s, layer)


def opportunities_kernel(chief, di_target, window_s, layer):
    """:func:`opportunities` for a validated chief.

    Kernel: inputs not checked (the caller validates them).
    """
    dix, diy = float(di_target[0]), float(di_target[1])
    ideal = float(np.arctan2(diy, dix))  # Eq. 23 / 36 location
    if layer == "kepler-eccentric":
        a, e, w, M0 = chief[0], chief[1], chief[4], chief[5]
        n = float(mean_motion(a))
        th0 = w + float(true_from_mean_kernel(M0, e))
        thf = w + float(true_from_mean_kernel(M0 + n * window_s, e))
        j = np.arange(np.ceil((th0 - ideal) / np.pi - 1e-12), np.floor((thf - ideal) / np.pi + 1e-12) + 1)
        th = ideal + j * np.pi
        t = (mean_from_true_kernel(th - w, e) - M0) / n
        keep = (t >= -1e-9) & (t <= window_s * (1 + 1e-12))
        return np.clip(t[keep], 0.0, window_s), th[keep], np.zeros(int(keep.sum()), int)
    udot = float(u_rate_kernel(chief[0], chief[1], chief[2]))
    u0 = float(chief[4] + chief[5])
    uf = u0 + udot * window_s
    j = np.arange(np.ceil((u0 - ideal) / np.pi) - 1, np.floor((uf - ideal) / np.pi) + 2)
    u = ideal + j * np.pi
    its = np.zeros(u.size, int)
    if layer == "j2-near-circular":
        u, its = solve_eq26(di_target, u, uf, _eq26_b(chief, udot))
    t = (u - u0) / udot
    keep = (t >= -1e-9) & (t <= window_s * (1 + 1e-12))
    return np.clip(t[keep], 0.0, window_s), u[keep], its[keep]


def plan_outofplane(
    chief, droe, window_s, layer="j2-near-circular", k=None, *, droe_j2=None, scenario=None, coupling=True
) -> ManeuverPlan:
    """One cross-track burn reaching ``droe[4:6]`` through the layer's model (Eqs. 23, 25-26, 36).

    ``k`` selects the k-th cross-track opportunity in the window (0 = first); None takes the
    cheapest (ties: earliest). Returns a :class:`ManeuverPlan` with ``controlled = (4, 5)``.
    Raises UnreachableTargetError if the window holds no opportunity or the residual exceeds
    ``RESIDUAL_TOL_M``. A zero target gives a plan without burns.
    """
    spec = check_layer(layer)
    return plan_outofplane_kernel(
        check_chief(chief, spec.kind),
        check_droe(droe),
        check_window(window_s),
        layer,
        k,
        droe_j2=droe_j2,
        scenario=scenario,
        coupling=coupling,
    )


def plan_outofplane_kernel(chief, droe, window_s, layer, k, *, droe_j2, scenario, coupling, rates_j2=None):
    """:func:`plan_outofplane` for validated ``chief``, ``droe`` and ``window_s`` (``rates_j2`` as in
    ``inplane.plan_inplane_kernel``).

    Kernel: inputs not checked (the caller validates them).
    """
    spec = LAYERS[layer]
    a = float(chief[0])
    di = droe[4:6]
    e = float(chief[1]) if layer == "kepler-eccentric" else 0.0
    lb = float(outofplane_lower_bound(droe, a, e))
    target_c = droe if droe_j2 is None else np.asarray(droe_j2, dtype=float)
    if not np.any(di != 0):
        return ManeuverPlan(
            model=layer,
            scheme=_SCHEME[layer],
            droe_m=a * droe,
            maneuvers=(),
            paper_bound_mps=0.0,
            residual_m=0.0,
            controlled=OUTOFPLANE,
            reached_m=np.zeros(6),
            coupling_m=-a * target_c if coupling else None,
            notes=("d(di) = 0: no cross-track burn needed",),
            scenario=scenario,
            details=(SchemeInfo(layer=layer, naive=layer == "kepler-near-circular"),),
        )
    t_opp, ang, its = opportunities_kernel(chief, di, window_s, layer)
    if t_opp.size == 0:
        raise UnreachableTargetError(
            f"no cross-track burn opportunity inside the window of {window_s:.1f} s; "
            "lengthen the window (one opportunity every half orbit)"
        )
    phi, gam = burn_factors_kernel(chief, t_opp, window_s, spec, spec.stm, rates_j2)
    B = (phi @ gam)[:, :, 2]  # (K, 6) cross-track column
    Bi = B[:, 4:6]
    dv = (Bi @ di) / np.sum(Bi * Bi, axis=-1)
    res = np.max(np.abs(Bi * dv[:, None] - di), axis=-1) * a
    ok = res <= RESIDUAL_TOL_M
    if k is not None:
        k = int(k)
        if not 0 <= k < t_opp.size:
            raise UnreachableTargetError(
                f"k = {k} is not a cross-track opportunity of the window (k = 0..{t_opp.size - 1})"
            )
        if not ok[k]:
            raise UnreachableTargetError(f"the cross-track burn at k = {k} leaves {res[k]:.3g} m of a*di")
        j = k
    else:
        if not np.any(ok):
            raise UnreachableTargetError(
                f"no cross-track location reaches a*d(di) = {np.round(a * di, 6).tolist()} m "
                f"within {RESIDUAL_TOL_M} m (best {np.min(res):.3g} m)"
            )
        cost = np.where(ok, np.abs(dv), np.inf)
        j = int(np.flatnonzero(cost <= np.min(cost) * (1 + 1e-12))[0])
    x = float(dv[j])
    reached = B[j] * x
    notes = []
    if layer == "kepler-eccentric":
        dde = a * np.max(np.abs(reached[2:4]))
        if dde > RESIDUAL_TOL_M:
            notes.append(
                f"the cross-track burn also changes a*de by {dde:.3g} m (third column of Eq. 13); "
                "one burn is exact for di only (it would not disturb de with the Eq. 14 set)"
            )
    bound_eq = "n a (1 - e)/eta ||d(di)||, Keplerian"
    if abs(x) < lb * (1 - 1e-9):
        notes.append(
            f"|dv_N| {abs(x):.6g} m/s is below the Keplerian bound {lb:.6g} m/s ({bound_eq}): "
            "the J2 drift of diy helps"
        )
    else:
        notes.append(f"|dv_N| {abs(x):.6g} m/s vs bound {lb:.6g} m/s ({bound_eq})")
    coupling_m = None
    if coupling:
        C = coupling_effects_kernel(
            chief, t_opp[j : j + 1], window_s, spec, rates_j2, factors=(phi[j : j + 1], gam[j : j + 1])
        )[0, :, 2]
        coupling_m = a * (C * x - target_c)
    info = SchemeInfo(
        layer=layer,
        naive=layer == "kepler-near-circular",
        k_out_of_plane=j,
        eq26_iterations=int(its[j]),
        opportunities_out_of_plane=int(t_opp.size),
    )
    man = Maneuver(float(t_opp[j]), float(wrap_2pi(ang[j])), np.array([0.0, 0.0, x]))
    return ManeuverPlan(
        model=layer,
        scheme=_SCHEME[layer],
        droe_m=a * droe,
        maneuvers=(man,),
        paper_bound_mps=lb,
        residual_m=float(res[j]),
        controlled=OUTOFPLANE,
        reached_m=a * reached,
        coupling_m=coupling_m,
        notes=tuple(notes),
        scenario=scenario,
        details=(info,),
    )

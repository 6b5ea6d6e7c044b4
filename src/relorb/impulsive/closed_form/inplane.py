"""In-plane control by a triplet of tangential burns ([CD18] Secs. V.B and VI.B).

One function, :func:`plan_inplane`, serves the three closed-form control layers of
``impulsive.layers.LAYERS``:

| layer | paper | burn locations |
|---|---|---|
| j2-near-circular | Eqs. 27-34, Tables 3-4 (J2 in the control) | Eq. 31: u_i = (U + k pi - c u_f)/(1 - c) |
| kepler-near-circular | Gaias & D'Amico 2015: Tables 5, 7, 9 "previous solution" (J2 = 0) | Eq. 31, c = 0 |
| kepler-eccentric | Eqs. 37-42 | Eq. 41 (iterated), started from Eq. 42 |

Eq. 41 is solved as the paper says, by iterating from Eq. 42: Newton's method on its angle form
(``_eq41_newton``; measured at most 5 steps to 1e-13 rad for e <= 0.78, so the paper's "at most six
iterations" holds there), with grid bracketing and bisection as the fallback when Newton has not
converged (it cycles for some directions from e ~ 0.89); the plan's :class:`~relorb.impulsive.plan.SchemeInfo`
records the solver
(``eq41_solver``) and the Newton steps of its three burns (``eq41_iterations``), a note the fallback.

The scheme is the linear solve it is. The locations make every burn's change of the relative
eccentricity vector, *as seen at the end of the window through the model*, collinear with the
target change ``d(de)``; then the four in-plane rows of Eq. 19 at three tangential burns,

    [B_1 B_2 B_3] [dv_T1, dv_T2, dv_T3]^T = droe[0:4],   B_i = (Phi(t_f, t_i) Gamma(t_i))[0:4, T],

have rank 3 and are solved exactly (``relative.stm`` and ``relative.control_input_matrix``; the
matrix is not transcribed from Tables 3-4). The sign logic of Tables 3-4 (which burn is "first",
g = +-1) is what this solve does implicitly: when every ``sign(dv_i) * (+-1)^k_i`` agrees, every
burn pushes ``de`` forward along the target and the total equals ``n a ||d(de)|| / 2``, the
``||d(de)||`` term of the bound.

Measured typo in Eq. 27 ([CD18]): the dlambda row ``-q dv_T1 - p dv_T2 - l dv_T3 = n a d(dlambda)``
lacks a factor 3. A tangential burn changes da by ``2 dv / (n a)`` (Eq. 10), which drifts dlambda
at ``-1.5 n da`` (Eq. 8 / 12), i.e. ``-3 (u_f - u_i) dv / (n a)``; Eq. 12's ``-3/2 dM`` and Eq. 37's
second row (``eta n a d(dlambda_e) / 3``) have it. With the factor (which the linear solve has by
construction), Test 1 with k = 0, 1, 6 gives 0.00931, -0.04627, 0.01920 m/s, 0.07479 total, as
Table 6 (0.0092, -0.0463, 0.0194; 0.0748); without it the solve gives a different triplet
(``tests/impulsive/test_inplane.py::test_eq27_needs_factor_3``).

Measured in Tables 3-4 (``test_inplane.py::test_tables_3_4_...``): (i) Table 3's g must also be
multiplied by ``(-1)^k`` of the burn whose ``sign(cos U_i)`` stands alone in Table 4; as printed,
Test 1's own k = 0, 1, 6 (lone burn at k = 1) gives -0.0533, 0.0285, 0.0070 m/s (0.0888 total)
instead of Table 6. (ii) With that fixed, the tables reach da, dex, dey exactly through the J2 STM
but leave 13.3 m of a*dlambda for Test 1: Eqs. 28 / 34 carry the Keplerian dlambda drift only,
not the ``-7/2 kappa E P tau da`` of Eq. 5 (the same omission as the paper's pre-compensation).
The linear solve here has neither problem.

Measured typo in Eq. 39 ([CD18]): the first term of ``h_ij`` must read
``2 d(dlambda_e) eta^2 tan(i) (f_i g_j - f_j g_i)`` -- Cramer's rule on the first three rows of
Eq. 37 (whose denominator is the printed ``K_ijk``, with its ``tan i``) puts ``tan i`` on every term of
the numerator. As printed, Eq. 38 gives -10.17, 12.87, 2.48 mm/s for Test 5 (k = 0, 1, 6) instead
of the -8.67, 12.87, 0.98 mm/s that reach the target (``test_inplane.py::test_eq38_needs_tan_i...``).
Eq. 37 itself (the rows of Eq. 13 with Eq. 12) is correct, including its factor 3.

Without ``burn_k`` the k_i minimising the total among the burn opportunities inside the window
are chosen (exhaustive over the triplets). Every plan states its total against the paper's
bound (``bounds.paper_lower_bound``) and whether the target is inside the dominance conditions
of Sec. V.B / Eq. 64. Those conditions are not sufficient for optimality: the triplet can cost
well above the bound inside them (the convex optimum of ``impulsive/convex.py`` quantifies it).
Nor is leaving them fatal (measured on the Test 3 sweep, ``tests/impulsive/test_planner.py``):
with k fixed at 0, 1, 6 the total leaves the Eq. 22 bound near a*d(da) = -50 m (Fig. 9 of the
paper shows it constant to -128 m), while with the k chosen by the search the triplet meets
Eq. 22 over the whole sweep to -300 m, i.e. it stays optimal for dominant d(da) too.

| quantity   | unit                                                      |
|------------|-----------------------------------------------------------|
| chief      | mean elements at the window start (SI, rad)               |
| droe       | - (target change, Eq. 15), ``droe_m = a droe``             |
| window_s   | s                                                         |
| t_s        | s from the window start                                   |
| u_rad      | mean (near-circular) / true (eccentric) arg. of latitude, wrapped to [0, 2 pi) |
| dv         | m/s, RTN                                                  |
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np

from ...constants import J2, MU_EARTH, R_EARTH
from ...errors import ConvergenceError, InvalidInputError, UnreachableTargetError
from ...orbit.elements import mean_motion
from ...orbit.kepler import mean_from_true_kernel, true_from_mean_kernel, wrap_2pi
from ...orbit.secular import kappa_j2
from ...relative.control import gamma_kernel
from ...relative.roe import check_chief
from ...relative.stm import stm_kernel, u_rate_kernel
from ..bounds import dominance, paper_lower_bound
from ..layers import LAYERS, check_layer
from ..plan import RESIDUAL_TOL_M, Maneuver, ManeuverPlan, SchemeInfo
from ..problem import burn_factors_kernel, coupling_effects_kernel

#: Above this many burn opportunities the exhaustive triplet search is thinned (see ``_search_pool``).
MAX_SEARCH_CANDIDATES = 60
INPLANE = (0, 1, 2, 3)

_SCHEME = {
    "j2-near-circular": "tangential-triplet-j2 (Eqs. 27-34, Tables 3-4)",
    "kepler-near-circular": "tangential-triplet-kepler (previous solution, J2 = 0 in control)",
    "kepler-eccentric": "tangential-triplet-eccentric (Eqs. 37-42)",
}


def check_droe(droe):
    """Validate a target change of ROE: 6 finite dimensionless numbers (InvalidInputError)."""
    d = np.asarray(droe, dtype=float)
    if d.shape != (6,) or not np.all(np.isfinite(d)):
        raise InvalidInputError(
            f"droe must be 6 finite dimensionless ROE [da, dlambda, dex, dey, dix, diy], got {droe}"
        )
    return d


def check_window(window_s):
    """Validate a control window: a positive finite number of seconds (InvalidInputError)."""
    w = float(window_s)
    if not np.isfinite(w) or w <= 0.0:
        raise InvalidInputError(f"window_s must be a positive number of seconds, got {window_s}")
    return w


# ----------------------------------------------------------------------------------------------
# burn opportunities
def eccentricity_phase_rate(chief, layer):
    """``c`` of Eq. 28: rotation of de per unit of mean argument of latitude (0 for Keplerian layers)."""
    if layer != "j2-near-circular":
        return 0.0
    c = check_chief(chief)
    return _phase_rate(c, u_rate_kernel(c[0], c[1], c[2]))


def _phase_rate(chief, udot):
    """``c`` of Eq. 28 of the J2 layer for a validated chief and its du/dt ``udot`` (Eq. 9)."""
    return float(kappa_j2(chief[0], 0.0) * (5.0 * np.cos(chief[2]) ** 2 - 1.0) / udot)


def _u_rate_and_phase(a, e, i, layer):
    """``du/dt`` (Eq. 9, ``relative.stm.u_rate_kernel``) and ``c`` of Eq. 28 (:func:`_phase_rate`; 0 for the
    Keplerian layer) of one validated chief from Python floats: the same expressions with ``math``."""
    ci2 = math.cos(i) ** 2
    k = _KAPPA_NUM / (a**3.5 * (1.0 - e**2) ** 2)  # kappa of Eq. 6 (orbit.secular.kappa_j2)
    udot = math.sqrt(MU_EARTH / a**3) + k * (math.sqrt(1.0 - e * e) * (3.0 * ci2 - 1.0) + (5.0 * ci2 - 1.0))
    c = _KAPPA_NUM / a**3.5 * (5.0 * ci2 - 1.0) / udot if layer == "j2-near-circular" else 0.0
    return udot, c


_KAPPA_NUM = 0.75 * J2 * R_EARTH**2 * math.sqrt(MU_EARTH)  # kappa_j2 times a^(7/2) eta^4


def near_circular_opportunities(chief, de_target, window_s, layer):
    """Tangential-burn locations of Eq. 31 inside the window: ``(t_s, u_rad)`` unwrapped, in time order.

    ``u_j = (U + j pi - c u_f) / (1 - c)`` with ``U = atan2(d(de_y), d(de_x))`` (Eq. 32; 0 if d(de) = 0),
    ``c`` of Eq. 28, ``u`` and ``u_f`` absolute mean arguments of latitude of the (J2) chief.
    """
    return near_circular_opportunities_kernel(
        check_chief(chief), np.asarray(de_target, dtype=float), window_s, layer
    )


def near_circular_opportunities_kernel(chief, de_target, window_s, layer):
    """:func:`near_circular_opportunities` for a validated chief (one chief: Python-float arithmetic).

    Kernel: inputs not checked (the caller validates them).
    """
    udot, c = _u_rate_and_phase(float(chief[0]), float(chief[1]), float(chief[2]), layer)
    u0 = float(chief[4] + chief[5])
    uf = u0 + udot * window_s
    dex, dey = float(de_target[0]), float(de_target[1])
    U = math.atan2(dey, dex) if (dex != 0.0 or dey != 0.0) else 0.0
    j0 = math.ceil(((1.0 - c) * u0 + c * uf - U) / np.pi - 1e-12)
    j1 = math.floor(((1.0 - c) * uf + c * uf - U) / np.pi + 1e-12)
    u = (U + np.arange(j0, j1 + 1) * np.pi - c * uf) / (1.0 - c)
    t = (u - u0) / udot
    keep = (t >= -1e-9) & (t <= window_s * (1 + 1e-12))
    return t[keep].clip(0.0, window_s), u[keep]


def _eq41_residual(theta, e, w, wx, wy, exy=None):
    """Cross product of Eq. 40's left-hand direction with the target (Eq. 41 times its denominators).

    ``exy``: the chief's ``(e cos w, e sin w)`` if already computed.
    """
    ex, ey = (e * np.cos(w), e * np.sin(w)) if exy is None else exy
    f2 = 2.0 + e * np.cos(theta - w)
    gx = f2 * np.cos(theta) + ex
    gy = f2 * np.sin(theta) + ey
    return gx * wy - gy * wx


#: Newton on Eq. 41 stops when the angle residual is at most this (rad); see ``_eq41_newton``.
EQ41_TOL_RAD = 1e-13
#: Newton steps allowed before the bracketing fallback takes over (measured need: <= 5 up to e = 0.78).
EQ41_MAX_ITER = 12


def _eq41_angle_offset(nu, e):
    """``delta(nu)``: angle of Eq. 40's left-hand direction ``g`` minus the burn's theta (rad), and its
    nu-derivative.

    In the frame of the burn's radial unit vector, ``g = (2 + ex cos th + ey sin th)(cos th, sin th) + (ex,
    ey)``
    has components ``(2 (1 + e cos nu), -e sin nu)`` with ``nu = th - omega``, so
    ``angle(g) = th + delta(nu)``, ``delta = -atan(h)``, ``h = e sin nu / (2 (1 + e cos nu))`` (|delta| <
    pi/2).
    ``d(angle g)/d th = 1 + delta' >= 1 - e / (2 (1 + e)) >= 3/4``: the direction turns monotonically, once
    per
    revolution, which is why Eq. 41 has exactly two roots per orbit.
    """
    ce, se = e * np.cos(nu), e * np.sin(nu)
    h = se / (2.0 * (1.0 + ce))
    dh = e * (np.cos(nu) + e) / (2.0 * (1.0 + ce) ** 2)
    return -np.arctan(h), -dh / (1.0 + h * h)


def _eq41_newton(V, k, e, w, tol=EQ41_TOL_RAD, max_iter=EQ41_MAX_ITER):
    """Roots of Eq. 41 by Newton's method from Eq. 42: ``theta_k = U + k pi + x`` with ``x + delta(theta_k -
    w) = 0``.

    ``V = U - w``: the target's direction measured from the chief's apse line (so that a target along it
    gives nu = k pi exactly, not up to the rounding of ``atan2``).

    Eq. 41 (the collinearity of Eq. 40's left side with the target) written as an angle equation:
    ``angle(g(theta)) = U + k pi`` (``U = atan2`` of the target, Eq. 42 is ``x = 0``, exact at e = 0 and for a
    target along the apse line, where Eq. 41 reduces to nu = k pi). Newton on the offset ``x`` (absolute
    precision, whatever the revolution). Returns ``(theta (K,), iterations (K,) int, converged bool)``;
    ``iterations[j]`` counts the Newton steps until ``|x + delta| <= tol``; the returned root also has the
    correction computed with that last test (no extra evaluation; it matters for a target within rounding
    of the apse line, where ``x`` is 1e-17 and ``theta - w`` must not round across 0).
    """
    phi = V + np.asarray(k, dtype=float) * np.pi  # Eq. 42 guess of nu
    x = np.zeros_like(phi)
    its = np.zeros(phi.shape, dtype=int)
    for _ in range(max_iter + 1):
        d, dd = _eq41_angle_offset(phi + x, e)
        G = x + d
        step = G / (1.0 + dd)
        todo = np.abs(G) > tol
        if not todo.any():  # the last, sub-tolerance step is free: take it
            return w + (phi + (x - step)), its, True  # (the small terms first)
        x = np.where(todo, x - step, x)
        its += todo
    return w + (phi + x), its, False


#: Both solvers look for roots this far (rad) outside the window; the time test of
#: ``eccentric_opportunities_kernel`` then decides, the same way for both, whether a root at an edge is in.
_EDGE_PAD_RAD = 1e-9


def _eq41_bracketing(th0, thf, e, w, wx, wy, samples_per_orbit=64, iters=60):
    """Roots of Eq. 41 in ``[th0, thf]`` bracketed on a grid of ``samples_per_orbit`` per revolution and
    bisected to machine precision (the fallback of the Newton iteration)."""
    m = max(8, int(np.ceil((thf - th0) / (2 * np.pi) * samples_per_orbit)))
    grid = np.linspace(th0 - _EDGE_PAD_RAD, thf + _EDGE_PAD_RAD, m + 1)
    F = _eq41_residual(grid, e, w, wx, wy)
    roots = list(grid[F == 0.0])
    idx = np.nonzero(F[:-1] * F[1:] < 0)[0]
    lo, hi = grid[idx], grid[idx + 1]
    sign_lo = np.sign(F[idx])  # the residual keeps this sign at lo: lo moves only where it has it
    exy = (e * np.cos(w), e * np.sin(w))
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        left = np.sign(_eq41_residual(mid, e, w, wx, wy, exy)) == sign_lo
        lo = np.where(left, mid, lo)
        hi = np.where(left, hi, mid)
    theta = np.sort(np.concatenate([np.array(roots), 0.5 * (lo + hi)]))
    if theta.size and np.max(np.abs(_eq41_residual(theta, e, w, wx, wy))) > 1e-9 * np.hypot(wx, wy) * 4:
        raise ConvergenceError("Eq. 41 root bisection did not converge", result=theta)
    return theta


def eccentric_opportunities(chief, de_target, window_s, samples_per_orbit=64, iters=60, solver="newton"):
    """Tangential-burn locations of Eq. 41 inside the window: ``(t_s, theta_rad)`` unwrapped, in time order.

    Eq. 41 says the de change of a tangential burn at true argument of latitude theta (Eq. 13, third
    and fourth rows) is collinear with the target. Its left side turns monotonically once per revolution
    (``_eq41_angle_offset``), so it has exactly two roots per orbit, one per k of Eq. 42.

    ``solver="newton"`` (default) iterates as the paper says: Newton's method on Eq. 41 (angle form)
    started from Eq. 42, ``theta_k = atan2(d(de_y), d(de_x)) + k pi``. Measured from that start, to
    ``EQ41_TOL_RAD`` over all target directions (``tests/impulsive/test_inplane.py::test_eq41_iteration_*``):
    0 steps at e = 0, at most 3 for e <= 0.3, 4 for e <= 0.6, 5 for e <= 0.78 (the paper's "at most six
    iterations" holds), 6 up to e = 0.85; from e = 0.86 it takes 7 and more, and from e ~ 0.89 Newton
    cycles for some directions (near apogee). If it has not converged in ``EQ41_MAX_ITER`` steps the
    roots are bracketed instead (``solver="bracketing"``: a grid of ``samples_per_orbit`` per revolution,
    ``iters`` bisections); both give the same roots to 1e-12 rad.
    ``de_target`` is the in-plane de target with the cross-track terms of Eq. 40 already removed.
    """
    t, theta, _ = eccentric_opportunities_kernel(chief, de_target, window_s, samples_per_orbit, iters, solver)
    return t, theta


def eccentric_opportunities_kernel(
    chief, de_target, window_s, samples_per_orbit=64, iters=60, solver="newton"
):
    """:func:`eccentric_opportunities` with the solver's record: ``(t_s, theta_rad, info)``, ``info`` =
    ``{"solver": "newton" | "bracketing", "iterations": (K,) Newton steps per opportunity or None,
    "fallback": True if Newton was tried and did not converge}``.

    Kernel: inputs not checked (the caller validates them).
    """
    if solver not in ("newton", "bracketing"):
        raise InvalidInputError(f"solver must be 'newton' or 'bracketing', got {solver!r}")
    a, e, w, M0 = chief[0], float(chief[1]), float(chief[4]), chief[5]
    n = float(mean_motion(a))
    if not np.any(de_target != 0):
        de_target = np.array([np.cos(w), np.sin(w)])  # any direction: take the apse line
    wx, wy = float(de_target[0]), float(de_target[1])
    Mf = M0 + n * window_s
    th0 = w + float(true_from_mean_kernel(M0, e))
    thf = w + float(true_from_mean_kernel(Mf, e))
    info = {"solver": solver, "iterations": None, "fallback": False}
    theta = None
    if solver == "newton":
        cw, sw = math.cos(w), math.sin(w)
        V = math.atan2(wy * cw - wx * sw, wx * cw + wy * sw)  # target direction from the apse line
        a0 = th0 + float(_eq41_angle_offset(th0 - w, e)[0]) - w  # angle of g at the window's ends, from w
        af = thf + float(_eq41_angle_offset(thf - w, e)[0]) - w
        k = np.arange(
            math.ceil((a0 - _EDGE_PAD_RAD - V) / np.pi), math.floor((af + _EDGE_PAD_RAD - V) / np.pi) + 1
        )
        theta, its, ok = _eq41_newton(V, k, e, w)
        if ok:
            info["iterations"] = its
        else:
            info.update(solver="bracketing", fallback=True)
            theta = None
    if theta is None:
        theta = _eq41_bracketing(th0, thf, e, w, wx, wy, samples_per_orbit, iters)
    M = mean_from_true_kernel(theta - w, e)
    t = (M - M0) / n
    keep = (t >= -1e-9) & (t <= window_s * (1 + 1e-12))
    if info["iterations"] is not None:
        info["iterations"] = info["iterations"][keep]
    return np.clip(t[keep], 0.0, window_s), theta[keep], info


def opportunities(chief, de_target, window_s, layer):
    """Burn opportunities ``(t_s, angle_rad)`` of the layer (Eq. 31 or Eq. 41), k = 0, 1, ... in time
    order."""
    spec = check_layer(layer)
    return opportunities_kernel(check_chief(chief, spec.kind), de_target, window_s, layer)


def opportunities_kernel(chief, de_target, window_s, layer):
    """:func:`opportunities` for a validated chief.

    Kernel: inputs not checked (the caller validates them).
    """
    if layer == "kepler-eccentric":
        return eccentric_opportunities(chief, de_target, window_s)
    return near_circular_opportunities_kernel(chief, de_target, window_s, layer)


# ----------------------------------------------------------------------------------------------
# the solve
def solve_triplets(B4, target4, combos):
    """Solve the rank-3 in-plane system of Eq. 19 for many triplets at once.

    ``B4`` (K, 4): the tangential column of ``Phi Gamma`` (rows da, dlambda, dex, dey) at K burn
    opportunities; ``target4`` (4,); ``combos`` (C, 3) indices. The de rows are projected on the
    target direction (collinear by construction of the opportunities), the 3x3 systems solved by
    Cramer's rule. Returns ``dv`` (C, 3) (NaN where singular) and the residual (C,) = max over the
    four rows of |B x - target| (dimensionless).
    """
    de = target4[2:4]
    nde = np.hypot(*de)
    uhat = de / nde if nde > 0 else np.array([1.0, 0.0])
    rows = np.empty((B4.shape[0], 3))  # (K, 3)
    rows[:, :2] = B4[:, :2]
    rows[:, 2] = B4[:, 2:4] @ uhat
    A = np.swapaxes(rows[combos], -1, -2)  # (C, 3 eq, 3 burns)
    rhs = np.array([[target4[0]], [target4[1]], [nde]])
    det = np.linalg.det(A)
    scale = np.sqrt((A * A).sum(axis=-2)).prod(axis=-1)  # product of the column norms
    ok = np.abs(det) > 1e-12 * scale
    if ok.all():
        dv = np.linalg.solve(A, rhs)[..., 0]
    else:
        dv = np.full(combos.shape, np.nan)
        if ok.any():
            dv[ok] = np.linalg.solve(A[ok], rhs)[..., 0]
    reached = np.einsum("cjr,cj->cr", B4[combos], np.nan_to_num(dv))
    res = np.abs(reached - target4).max(axis=-1)
    res[~ok] = np.inf
    return dv, res


def _solve_one_triplet(B4, target4):
    """:func:`solve_triplets` for one triplet (a given ``burn_k``): the same system and singularity test,
    solved by Cramer's rule in Python floats. ``B4`` (3 burns, 4), ``target4`` (4,). Returns ``dv`` (3,)
    and the residual (dimensionless; ``inf`` and NaN ``dv`` if the system is singular)."""
    t0, t1, dex, dey = target4.tolist()
    nde = math.hypot(dex, dey)
    ux, uy = (dex / nde, dey / nde) if nde > 0 else (1.0, 0.0)
    c0, c1, c2 = [(b0, b1, b2 * ux + b3 * uy) for b0, b1, b2, b3 in B4.tolist()]  # one column per burn
    det = _det3(c0, c1, c2)
    if not abs(det) > 1e-12 * (math.hypot(*c0) * math.hypot(*c1) * math.hypot(*c2)):
        return np.full(3, np.nan), math.inf
    rhs = (t0, t1, nde)
    x = np.array([_det3(rhs, c1, c2), _det3(c0, rhs, c2), _det3(c0, c1, rhs)]) / det
    return x, float(np.abs(x @ B4 - target4).max())


def _det3(c0, c1, c2):
    """Determinant of the 3x3 matrix with columns ``c0, c1, c2`` (tuples of floats)."""
    return (
        c0[0] * (c1[1] * c2[2] - c1[2] * c2[1])
        - c1[0] * (c0[1] * c2[2] - c0[2] * c2[1])
        + c2[0] * (c0[1] * c1[2] - c0[2] * c1[1])
    )


def _search_pool(K):
    """Indices searched when K opportunities exist: all if K <= MAX_SEARCH_CANDIDATES, else thinned."""
    if K <= MAX_SEARCH_CANDIDATES:
        return np.arange(K), False
    third = MAX_SEARCH_CANDIDATES // 3
    mid = np.linspace(third, K - third - 1, third).round().astype(int)
    return np.unique(np.concatenate([np.arange(third), mid, np.arange(K - third, K)])), True


def plan_inplane(
    chief,
    droe,
    window_s,
    layer="j2-near-circular",
    burn_k=None,
    *,
    droe_j2=None,
    scenario=None,
    coupling=True,
) -> ManeuverPlan:
    """Tangential triplet reaching ``droe[0:4]`` through the layer's model (Eqs. 27-34 / 37-42).

    Parameters
    ----------
    chief : (6,) mean chief elements at the window start (SI, rad).
    droe : (6,) target change of ROE (dimensionless, Eq. 15); only the in-plane part is controlled.
    window_s : float, control window (s).
    layer : ``"j2-near-circular"``, ``"kepler-near-circular"`` (J2-naive) or ``"kepler-eccentric"``.
    burn_k : three distinct burn-opportunity indices (the k_i of Eqs. 31 / 42, 0 = first
        opportunity at or after the window start), or None to minimise the total over the window.
    droe_j2 : target for the coupling (default ``droe``): ``roe_f - Phi_J2 roe_0`` in the layer's set.
    coupling : compute ``coupling_m`` through the full J2 STM (False saves time).

    Returns a :class:`ManeuverPlan` with ``controlled = (0, 1, 2, 3)``. Raises
    UnreachableTargetError if the window holds fewer than three opportunities, a requested k is
    not inside the window, or no triplet reaches the target within ``RESIDUAL_TOL_M``.
    """
    spec = check_layer(layer)
    return plan_inplane_kernel(
        check_chief(chief, spec.kind),
        check_droe(droe),
        check_window(window_s),
        layer,
        burn_k,
        droe_j2=droe_j2,
        scenario=scenario,
        coupling=coupling,
    )


def plan_inplane_kernel(chief, droe, window_s, layer, burn_k, *, droe_j2, scenario, coupling, rates_j2=None):
    """:func:`plan_inplane` for validated ``chief``, ``droe`` and ``window_s`` (``rates_j2``: the chief's
    secular J2 rates if already computed, ``problem.chief_rates_kernel``).

    Kernel: inputs not checked (the caller validates them).
    """
    spec = LAYERS[layer]
    a = float(chief[0])
    if not droe[:4].any():
        return ManeuverPlan(
            model=layer,
            scheme=_SCHEME[layer],
            droe_m=a * droe,
            maneuvers=(),
            paper_bound_mps=0.0,
            residual_m=0.0,
            controlled=INPLANE,
            reached_m=np.zeros(6),
            coupling_m=(-a * (droe if droe_j2 is None else np.asarray(droe_j2, float)) if coupling else None),
            notes=("in-plane target is zero: no burn",),
            scenario=scenario,
            details=(SchemeInfo(layer=layer, naive=layer == "kepler-near-circular", burn_k=None),),
        )
    eq41 = None
    if layer == "kepler-eccentric":
        t_opp, ang_opp, eq41 = eccentric_opportunities_kernel(chief, droe[2:4], window_s)
    else:
        t_opp, ang_opp = near_circular_opportunities_kernel(chief, droe[2:4], window_s, layer)
    K = t_opp.size
    if K < 3:
        raise UnreachableTargetError(
            f"the window of {window_s:.1f} s holds only {K} tangential-burn opportunities (Eq. 31 / 41); "
            "the triplet needs three: lengthen the window"
        )
    notes = []
    if burn_k is not None:
        k = tuple(sorted(int(x) for x in burn_k))
        if len(set(k)) != 3 or k[0] < 0:
            raise InvalidInputError(f"burn_k must be three distinct non-negative integers, got {burn_k}")
        if k[-1] >= K:
            raise UnreachableTargetError(
                f"burn_k = {list(k)} asks for opportunity {k[-1]}, but the window holds only k = 0..{K - 1}; "
                "choose smaller k_i or lengthen the window"
            )
        idx = np.array(k)  # B only where the burns are
        phi, gam = burn_factors_kernel(chief, t_opp[idx], window_s, spec, spec.stm, rates_j2)
        Bk = (phi @ gam)[:, :, 1]  # (3, 6) tangential column
        x, res = _solve_one_triplet(Bk[:, :4], droe[:4])
        if not res * a <= RESIDUAL_TOL_M:
            raise UnreachableTargetError(
                f"no tangential triplet at the burn opportunities {list(k)} reaches the in-plane target "
                f"a*droe = {np.round(a * droe[:4], 6).tolist()} m within {RESIDUAL_TOL_M} m "
                f"(best residual {a * res:.3g} m); choose other burn_k"
            )
    else:
        pool, thinned = _search_pool(K)
        combos = np.array(list(itertools.combinations(pool, 3)))
        if thinned:
            notes.append(f"{K} burn opportunities: the triplet search was thinned to {pool.size} of them")
        phi, gam = burn_factors_kernel(chief, t_opp, window_s, spec, spec.stm, rates_j2)
        B = (phi @ gam)[:, :, 1]  # (K, 6) tangential column
        dv, res = solve_triplets(B[:, :4], droe[:4], combos)
        total = np.where(
            np.isfinite(res) & (res * a <= RESIDUAL_TOL_M), np.nansum(np.abs(dv), axis=-1), np.inf
        )
        if not np.isfinite(total).any():
            raise UnreachableTargetError(
                f"no tangential triplet at the burn opportunities searched "
                f"reaches the in-plane target a*droe = {np.round(a * droe[:4], 6).tolist()} m within "
                f"{RESIDUAL_TOL_M} m (best residual {a * np.min(res):.3g} m); choose other burn_k"
            )
        best = np.flatnonzero(total <= np.min(total) * (1 + 1e-9))[0]  # ties: earliest triplet
        idx, x = combos[best], dv[best]  # opportunity indices
        Bk, phi, gam = B[idx], phi[idx], gam[idx]
    reached = x @ Bk
    residual = float(a * np.abs(reached[:4] - droe[:4]).max())
    coupling_m = None
    if coupling:  # through the full J2 STM, with the matrices built above
        C = coupling_effects_kernel(chief, t_opp[idx], window_s, spec, rates_j2, factors=(phi, gam))[:, :, 1]
        target = droe if droe_j2 is None else np.asarray(droe_j2, dtype=float)
        coupling_m = a * (x @ C - target)
    e = float(chief[1]) if layer == "kepler-eccentric" else 0.0
    dM = math.sqrt(MU_EARTH / a**3) * window_s  # n tau (mean_motion of a validated a)
    lb = float(paper_lower_bound(droe, a, e, dM))
    dom = dominance(droe, e, dM)
    xl = x.tolist()
    total_dv = sum(abs(v) for v in xl)
    eqs = "Eq. 64" if layer == "kepler-eccentric" else "Sec. V.B"
    if not dom["inside"]:
        notes.append(
            f"outside the optimality domain of the triplet ({eqs}): eta^2/(1+e)|d(da)|/||d(de)|| = "
            f"{dom['da_ratio']:.3g}, 2 eta^2/(3(1+e) dM)|d(dlambda)|/||d(de)|| = {dom['dlambda_ratio']:.3g} "
            "(both must be <= 1)"
        )
    notes.append(_bound_note(total_dv, lb, "Eq. 21" if e > 0 else "Eq. 22"))
    if eq41 is not None and eq41["fallback"]:
        notes.append(
            f"Eq. 41: Newton from Eq. 42 did not converge in {EQ41_MAX_ITER} steps at e = {e:.4g}; "
            "the burn locations were bracketed on a grid and bisected instead (same roots)"
        )
    if not droe[2:4].any():
        notes.append("d(de) = 0: the burn locations are arbitrary (the apse / x direction was used)")
    maneuvers = tuple(
        Maneuver(tj, uj, np.array([0.0, xj, 0.0]))
        for tj, uj, xj in zip(t_opp[idx].tolist(), wrap_2pi(ang_opp[idx]).tolist(), xl)
    )
    k_used = idx.tolist()
    info = SchemeInfo(
        layer=layer,
        naive=layer == "kepler-near-circular",
        burn_k=k_used,
        opportunities=int(K),
        window_s=window_s,
        paper_bound_ratio=total_dv / lb if lb > 0 else None,
        dominance=dom,
        angle="true argument of latitude" if spec.angle == "true" else "mean argument of latitude",
    )
    if eq41 is not None:
        iters = None if eq41["iterations"] is None else [int(eq41["iterations"][j]) for j in idx]
        info = replace(info, eq41_solver=eq41["solver"], eq41_iterations=iters)
    return ManeuverPlan(
        model=layer,
        scheme=_SCHEME[layer],
        droe_m=a * droe,
        maneuvers=maneuvers,
        paper_bound_mps=lb,
        residual_m=residual,
        controlled=INPLANE,
        reached_m=a * reached,
        coupling_m=coupling_m,
        notes=tuple(notes),
        scenario=scenario,
        details=(info,),
    )


def _bound_note(total, lb, eq):
    if lb <= 0:
        return f"total {total:.6g} m/s; the paper's bound ({eq}) is 0"
    r = total / lb
    if abs(r - 1) <= 1e-9:
        return f"total {total:.6g} m/s meets the paper's lower bound {lb:.6g} m/s ({eq})"
    if r < 1:
        return (
            f"total {total:.6g} m/s is {100 * (1 - r):.2f} % BELOW the paper's bound {lb:.6g} m/s ({eq}): "
            "the bound does not hold here (see bounds.py)"
        )
    return f"total {total:.6g} m/s is {100 * (r - 1):.2f} % above the paper's lower bound {lb:.6g} m/s ({eq})"


def triplet_dv(chief, droe, window_s, burn_k, layer="j2-near-circular"):
    """Lean single-problem path of :func:`plan_inplane` for the near-circular layers (no plan object).

    Same maths (the Eq. 31 opportunities, ``B = Phi Gamma`` at the given ``burn_k`` from the
    relative-layer kernels, the rank-3 solve) without the search, the notes, the bound and the
    coupling; the inputs are validated once here. Returns ``(t_s (3,), u_rad (3,) unwrapped,
    dv_t_mps (3,), residual_m)``; the residual is through the model (UnreachableTargetError if
    ``burn_k`` is not inside the window or the residual exceeds ``RESIDUAL_TOL_M``).
    """
    spec = check_layer(layer)
    if not spec.near_circular:
        raise InvalidInputError(f"triplet_dv plans the near-circular layers only, got {layer!r}")
    model = spec.stm
    c = check_chief(chief)
    droe = check_droe(droe)
    window_s = check_window(window_s)
    t_opp, u_opp = near_circular_opportunities_kernel(c, droe[2:4], window_s, layer)
    k = [int(j) for j in burn_k]
    if len(k) != 3 or len(set(k)) != 3 or min(k) < 0:
        raise InvalidInputError(f"burn_k must be three distinct non-negative integers, got {burn_k}")
    if max(k) >= t_opp.size:
        raise UnreachableTargetError(f"burn_k = {k} is not inside the window")
    t, u = t_opp[k], u_opp[k]
    # a, e, i are constant along the secular J2 flow and u is the burn's mean argument of latitude
    # (Eq. 31), so Phi and Gamma need no propagated chief here (burn_effects propagates it: the same
    # matrices up to the rounding of u)
    B = (stm_kernel(c, window_s - t, model) @ gamma_kernel(c[0], None, c[2], None, u, circular=True))[
        :, :4, 1
    ]  # (3, 4)
    dex, dey = float(droe[2]), float(droe[3])
    nde = np.hypot(dex, dey)
    uhat = np.array([dex, dey]) / nde if nde > 0 else np.array([1.0, 0.0])
    A = np.empty((3, 3))  # rows: da, dlambda, de along uhat
    A[:2] = B[:, :2].T
    A[2] = B[:, 2:4] @ uhat
    x = np.linalg.solve(A, np.array([droe[0], droe[1], nde]))
    res = float(c[0] * np.abs(x @ B - droe[:4]).max())
    if not res <= RESIDUAL_TOL_M:
        raise UnreachableTargetError(f"the triplet at burn_k = {k} leaves {res:.3g} m")
    return t, u, x, res

"""Pontryagin's principle for the cooperative on-off maneuver ([MMG14], Eqs. 18-37, Appendix A).

Everything here is plain arithmetic on its arguments, so the same function evaluates numpy
arrays (tests, plots, reports) and builds heyoka expressions (the Taylor integrator of
:mod:`relorb.cluster.shooting`). The only non-arithmetic operations (``atan``, ``acos``) go through
:func:`_atan` / :func:`_acos`, which dispatch on the argument type.

Per module the state is ``y = [x, y, z, vx, vy, vz, m]`` and the costate
``lam = [lrx, lry, lrz, lvx, lvy, lvz, lm]``. The control parameters are carried in a
:class:`ModuleParams` (numbers or heyoka ``par[...]``):

| field | meaning                                   | unit (SI)          |
|-------|-------------------------------------------|--------------------|
| T     | thrust of engine E1, T_k (Table 1)        | N                  |
| C     | propellant flow x Isp g0 of E1, C_k       | N                  |
| D     | disposal flow x Isp g0 of E2, D_k         | N                  |
| c     | exhaust velocity Isp g0                   | m/s                |
| kd    | rho Cd S                                  | kg/m               |
| mu    | gravity parameter                         | m^3/s^2            |
| re    | Earth radius                              | m                  |
| j2    | J2                                        | -                  |
| omega | atmosphere rotation rate (0 = Eq. 15b)    | rad/s              |
| qs    | smoothing factor applied to S_sigma       | 1/N                |
| qg    | smoothing factor applied to S_gamma       | 1/N                |
| wg    | weight of the disposal cost (1 = Eq. 17)  | -                  |

Costates: lambda_r [N s/m], lambda_v [kg], lambda_m [m/s] (the cost, Eq. 17, is in N s).

Notes on the equations (checked numerically in ``tests/cluster/test_hamiltonian.py``):

* Eq. 25 is implemented with analytic Jacobians of Eq. 15b (point mass, J2, drag) at fixed
  control; the test compares them with ``heyoka.diff`` of the Hamiltonian Eq. 24 and with central
  differences.
* Eqs. 27-29 and Appendix A: the minimiser of Eq. 29 over the sphere is the unit vector
  ``-lambda_v / |lambda_v|`` and the minimum is ``-|lambda_v|``. The arctan construction of Eqs. 27-28
  with the candidate selection gives the same direction (tested); we use the closed form, which
  has no branch at lambda_vx = 0. Singular cases (Appendix A): lambda_vx = lambda_vy = 0 gives
  delta = -sgn(lambda_vz) pi/2 with alpha undefined (NaN); lambda_v = 0 leaves both undefined.
* Eq. 30 at the optimal steering is therefore ``S_sigma = C - T |lambda_v| / m - lambda_m C / (Isp g0)``.
* Eq. 34: the eccentricity term is written with |r|^2 in the denominator; the correct expression
  (Eq. 18b, and e^2 = 1 + 2 E h^2 / mu^2 with E = v^2/2 - mu/r) has |r|. With |r|^2 the value at
  the Table 2 state is sqrt(1 - ~1e-7 * ...) ~ 1, not 0.0035 (see the test). We use |r|.
* Eq. 34 writes ``+ v_1 Delta t_1k`` while Eqs. 19 and 67 write ``Delta t_1l``: the index is k
  (Eq. 5 shifts module k by Delta t_1k). We use Delta t_1k everywhere.
* Eq. 67's velocity metric writes R(Delta Omega_1l); it is R(Delta Omega_1k), as in Eq. 19.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

PI = math.pi


def _is_expr(x):
    return type(x).__module__.startswith("heyoka")


def _atan(x):
    if _is_expr(x):
        import heyoka as hy

        return hy.atan(x)
    return np.arctan(x)


def _acos(x):
    if _is_expr(x):
        import heyoka as hy

        return hy.acos(x)
    return np.arccos(x)


@dataclass(frozen=True)
class ModuleParams:
    """Parameters entering one module's Hamiltonian (see the module table). Numbers or heyoka
    expressions; in canonical units inside the solver."""

    T: Any
    C: Any
    D: Any
    c: Any
    kd: Any
    mu: Any
    re: Any
    j2: Any
    omega: Any = 0.0
    qs: Any = 1.0
    qg: Any = 1.0
    wg: Any = 1.0


# --------------------------------------------------------------------------------------------
# Jacobians of Eq. 15b (analytic)
# --------------------------------------------------------------------------------------------


def gravity_jacobian(x, y, z, mu, re, j2):
    """d(a_kepler + a_J2)/dr as a 3x3 nested tuple (Eq. 15b). Symmetric (gradient of a potential).

    Point mass: -mu (I / r^3 - 3 r r^T / r^5). J2 with K = -3/2 J2 mu re^2, g_i = c_i - 5 z^2/r^2,
    c = (1, 1, 3): K r^-5 [delta_ij g_i - 5 x_i x_j g_i / r^2 - 10 x_i z delta_jz / r^2
    + 10 x_i x_j z^2 / r^4].
    """
    X = (x, y, z)
    r2 = x * x + y * y + z * z
    ir2 = 1.0 / r2
    ir3 = r2**-1.5
    ir5 = r2**-2.5
    K = -1.5 * j2 * mu * re * re * ir5
    f = 5.0 * z * z * ir2
    g = (1.0 - f, 1.0 - f, 3.0 - f)
    rows = []
    for i in range(3):
        row = []
        for j in range(3):
            pm = 3.0 * mu * X[i] * X[j] * ir5
            jj = -5.0 * X[i] * X[j] * g[i] * ir2 + 10.0 * X[i] * X[j] * z * z * ir2 * ir2
            if j == 2:
                jj = jj - 10.0 * X[i] * z * ir2
            if i == j:
                pm = pm - mu * ir3
                jj = jj + g[i]
            row.append(pm + K * jj)
        rows.append(tuple(row))
    return tuple(rows)


def _matT_vec(M, v):
    return tuple(M[0][j] * v[0] + M[1][j] * v[1] + M[2][j] * v[2] for j in range(3))


def optimal_direction(lvx, lvy, lvz):
    """Unit thrust direction minimising Eq. 29: ``-lambda_v / |lambda_v|`` and ``|lambda_v|``."""
    n = (lvx * lvx + lvy * lvy + lvz * lvz) ** 0.5
    return (-lvx / n, -lvy / n, -lvz / n), n


def switching_functions(lv_norm, lm, m, p: ModuleParams):
    """Eqs. 30 and 32 at the optimal steering (Eq. 29 = -|lambda_v|):

    ``S_sigma = C - T |lambda_v| / m - lambda_m C / c``,  ``S_gamma = w_g D - lambda_m D / c``  [N].

    ``w_g = p.wg`` weights the disposal term of the cost (Eq. 17 has w_g = 1; see
    :mod:`relorb.cluster.problem` for the disposal-preference selection that uses w_g(t) < 1)."""
    s_sigma = p.C - p.T * lv_norm / m - lm * p.C / p.c
    s_gamma = p.wg * p.D - lm * p.D / p.c
    return s_sigma, s_gamma


def smoothed_throttle(S, q):
    """Eqs. 36-37: ``1 - (atan(q S) + pi/2) / pi``; tends to Eq. 31 / 33 as q -> infinity."""
    return -(_atan(q * S) + PI / 2.0) / PI + 1.0


def onoff_throttle(S):
    """Eqs. 31 / 33: 1 where S < 0, else 0 (numpy)."""
    return np.where(np.asarray(S) < 0.0, 1.0, 0.0)


def module_controls(y, lam, p: ModuleParams, smooth=True):
    """Optimal controls of one module from its state and costate.

    Returns ``(sigma, gamma, (ux, uy, uz), S_sigma, S_gamma)``; with ``smooth`` the throttles are
    Eqs. 36-37 with factors ``p.qs``, ``p.qg``, otherwise the on-off laws Eqs. 31, 33."""
    u, n = optimal_direction(lam[3], lam[4], lam[5])
    s_sigma, s_gamma = switching_functions(n, lam[6], y[6], p)
    if smooth:
        sigma = smoothed_throttle(s_sigma, p.qs)
        gamma = smoothed_throttle(s_gamma, p.qg)
    else:
        sigma = onoff_throttle(s_sigma)
        gamma = onoff_throttle(s_gamma)
    return sigma, gamma, u, s_sigma, s_gamma


def _drag(y, p):
    wx = y[3] + p.omega * y[1]
    wy = y[4] - p.omega * y[0]
    wz = y[5]
    w = (wx * wx + wy * wy + wz * wz) ** 0.5
    k = -0.5 * p.kd / y[6]
    return (wx, wy, wz), w, k


def state_rhs(y, sigma, gamma, u, p: ModuleParams):
    """Eq. 15 of one module with throttle sigma, disposal gamma and unit direction u."""
    from .model import design_acceleration

    tx, ty, tz = (sigma * p.T * u[0], sigma * p.T * u[1], sigma * p.T * u[2])
    ax, ay, az = design_acceleration(
        y[0],
        y[1],
        y[2],
        y[3],
        y[4],
        y[5],
        y[6],
        tx,
        ty,
        tz,
        mu=p.mu,
        re=p.re,
        j2=p.j2,
        rho_cd_area=p.kd,
        omega=p.omega,
    )
    mdot = -(sigma * p.C + gamma * p.D) / p.c
    return (y[3], y[4], y[5], ax, ay, az, mdot)


def costate_rhs(y, lam, sigma, u, p: ModuleParams):
    """Eq. 25 with analytic Jacobians of Eq. 15b, control (sigma, u) held fixed:

    * ``lambda_r' = -(dg/dr + da_D/dr)^T lambda_v``
    * ``lambda_v' = -lambda_r - (da_D/dv)^T lambda_v``,  ``da_D/dw = -(kd / 2m)(|w| I + w w^T / |w|)``
    * ``lambda_m' = lambda_v . (a_D + T / m) / m``   (a_D: drag acceleration, T: thrust vector)
    """
    lv = (lam[3], lam[4], lam[5])
    G = gravity_jacobian(y[0], y[1], y[2], p.mu, p.re, p.j2)
    gt = _matT_vec(G, lv)
    (wx, wy, wz), w, k = _drag(y, p)
    wl = wx * lv[0] + wy * lv[1] + wz * lv[2]
    # p_vec = (da_D/dw) lambda_v  (symmetric matrix)
    pv = (k * (w * lv[0] + wx * wl / w), k * (w * lv[1] + wy * wl / w), k * (w * lv[2] + wz * wl / w))
    # (dw/dr)^T p_vec, with w = (vx + omega y, vy - omega x, vz)
    pr = (-p.omega * pv[1], p.omega * pv[0], 0.0)
    ldot_r = (-(gt[0] + pr[0]), -(gt[1] + pr[1]), -(gt[2] + pr[2]))
    ldot_v = (-lam[0] - pv[0], -lam[1] - pv[1], -lam[2] - pv[2])
    ad = (k * w * wx, k * w * wy, k * w * wz)
    m = y[6]
    tm = (sigma * p.T * u[0] / m, sigma * p.T * u[1] / m, sigma * p.T * u[2] / m)
    ldot_m = (lv[0] * (ad[0] + tm[0]) + lv[1] * (ad[1] + tm[1]) + lv[2] * (ad[2] + tm[2])) / m
    return ldot_r + ldot_v + (ldot_m,)


def module_hamiltonian(y, lam, sigma, gamma, u, p: ModuleParams):
    """Eq. 24: ``H_k = sigma C + w_g gamma D + lambda_r . v + lambda_v . v' - lambda_m (sigma C + gamma D)/c``
    (w_g = 1 in Eq. 24)."""
    f = state_rhs(y, sigma, gamma, u, p)
    h = sigma * p.C + p.wg * gamma * p.D
    for i in range(6):
        h = h + lam[i] * f[i]
    return h + lam[6] * f[6]


def module_system(y, lam, p: ModuleParams, smooth=True):
    """State and costate derivatives (14 entries) of one module under the optimal (smoothed)
    control: Eqs. 15, 25, 27-33 (or 36-37)."""
    sigma, gamma, u, _, _ = module_controls(y, lam, p, smooth)
    return state_rhs(y, sigma, gamma, u, p) + costate_rhs(y, lam, sigma, u, p)


# --------------------------------------------------------------------------------------------
# Steering angles (Eqs. 27-29, Appendix A) in numpy
# --------------------------------------------------------------------------------------------


def steering_angles(lam_v):
    """Optimal right ascension alpha in [-pi/2, 3pi/2) and declination delta in [-pi/2, pi/2]
    of the thrust (Eqs. 27-28 with the selection of Eq. 29; Appendix A).

    ``lam_v`` has shape (..., 3). Singular cases: lambda_vx = lambda_vy = 0 -> alpha = NaN,
    delta = -sgn(lambda_vz) pi/2; lambda_v = 0 -> both NaN."""
    lv = np.asarray(lam_v, dtype=float)
    d = -lv
    rho_xy = np.hypot(d[..., 0], d[..., 1])
    norm = np.linalg.norm(d, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        alpha = np.arctan2(d[..., 1], d[..., 0])
        alpha = np.where(alpha < -PI / 2.0, alpha + 2.0 * PI, alpha)
        # just below -pi/2 the shift rounds up to 3 pi/2 itself: keep the half-open interval
        alpha = np.where(alpha >= 1.5 * PI, alpha - 2.0 * PI, alpha)
        delta = np.arctan2(d[..., 2], rho_xy)
    alpha = np.where(rho_xy == 0.0, np.nan, alpha)
    delta = np.where(norm == 0.0, np.nan, delta)
    return alpha, delta


def steering_angles_paper(lam_v):
    """The literal construction of Eqs. 27-29 for one lambda_v (3,): the two candidates of
    Eqs. 27-28 with arctan, then the one with the smaller Eq. 29. Returns (alpha, delta).
    Kept to test that it agrees with :func:`steering_angles`."""
    lx, ly, lz = (float(v) for v in lam_v)
    if lx == 0.0 and ly == 0.0:
        if lz == 0.0:
            return math.nan, math.nan
        return math.nan, -math.copysign(PI / 2.0, lz)
    a1 = math.atan(ly / lx) if lx != 0.0 else math.copysign(PI / 2.0, ly)
    den = lx * math.cos(a1) + ly * math.sin(a1)
    d1 = math.atan(lz / den)
    cands = [(a1, d1), (a1 + PI, -d1)]

    def htilde(a, d):  # Eq. 29
        return lx * math.cos(a) * math.cos(d) + ly * math.sin(a) * math.cos(d) + lz * math.sin(d)

    return min(cands, key=lambda ad: htilde(*ad))


def hamiltonian_control_part(sigma, gamma, alpha, delta, lam_v, lam_m, m, p: ModuleParams):
    """Eq. 26: the part of H_k that depends on the controls (numpy, broadcasting)."""
    lv = np.asarray(lam_v, dtype=float)
    ht = (
        lv[..., 0] * np.cos(alpha) * np.cos(delta)
        + lv[..., 1] * np.sin(alpha) * np.cos(delta)
        + lv[..., 2] * np.sin(delta)
    )
    return sigma * (p.C + p.T / m * ht - lam_m * p.C / p.c) + gamma * (p.wg * p.D - lam_m * p.D / p.c)


# --------------------------------------------------------------------------------------------
# Terminal constraints (Eqs. 18-20, 22) and the function Phi (Eq. 34, corrected)
# --------------------------------------------------------------------------------------------


def semi_major_axis(r, v, mu):
    """Eq. 18a: ``a = -mu |r| / (|v|^2 |r| - 2 mu)``."""
    rn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) ** 0.5
    v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    return -mu * rn / (v2 * rn - 2.0 * mu)


def _h_vec(r, v):
    return (r[1] * v[2] - r[2] * v[1], r[2] * v[0] - r[0] * v[2], r[0] * v[1] - r[1] * v[0])


def eccentricity(r, v, mu):
    """Eq. 18b: ``e = sqrt(1 + |r x v|^2 (|v|^2 |r| - 2 mu) / (mu^2 |r|))`` (|r|, not |r|^2 as Eq. 34)."""
    rn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) ** 0.5
    v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    h = _h_vec(r, v)
    h2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2]
    return (1.0 + h2 * (v2 * rn - 2.0 * mu) / (mu * mu * rn)) ** 0.5


def inclination(r, v):
    """Eq. 18c: ``i = acos((x vy - y vx) / |r x v|)``."""
    h = _h_vec(r, v)
    hn = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]) ** 0.5
    return _acos(h[2] / hn)


def relative_target(r1, v1, dt, cos_dO, sin_dO, mu, j2=0.0, re=1.0):
    """Eq. 19 (with Delta t_1k, see the module notes) and Eq. 22: the target position and velocity
    of module k from module 1's terminal state, ``R(dOmega)[r1 + v1 dt + g(r1) dt^2 / 2]`` and
    ``R(dOmega)[v1 + g(r1) dt]`` with the paper's ``g = -mu r1/|r1|^3`` (``j2 = 0``, Eq. 19 as printed),
    or with ``j2 != 0`` the J2-consistent shift (``relative_model = "j2"``): ``g`` the point-mass + J2
    acceleration of Eq. 15b at r1 (radius ``re``). The paper's shift leaves J2 out of the velocity
    target by ``a_J2 dt`` (1.2 mm/s at Delta t = 0.1 s), which mean-element theory turns into a
    secular along-track drift (docs/corrections.md). Returns (r_target, v_target) as 3-tuples."""
    ir3 = (r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2]) ** -1.5
    g = [-mu * r1[i] * ir3 for i in range(3)]
    if not (isinstance(j2, (int, float)) and j2 == 0.0):
        from ..dynamics.forces import j2_perturbation

        gj = j2_perturbation(r1[0], r1[1], r1[2], mu, re, j2)
        g = [g[i] + gj[i] for i in range(3)]
    pr = [r1[i] + v1[i] * dt + 0.5 * g[i] * dt * dt for i in range(3)]
    pv = [v1[i] + g[i] * dt for i in range(3)]

    def rot(w):
        return (cos_dO * w[0] - sin_dO * w[1], sin_dO * w[0] + cos_dO * w[1], w[2])

    return rot(pr), rot(pv)


def rotation_z(angle):
    """Eq. 22: rotation about the z axis by ``angle`` [rad] (numpy 3x3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def terminal_metrics(states_f, dt_1k, dOmega_1k, mu, j2=0.0, re=1.0):
    """Eq. 67 (indices corrected to k): ``(dr_m, dv_mps, dm_kg)`` lists for k = 2..N from the
    terminal states ``states_f`` (N, 7) in SI [m, m/s, kg]; ``j2``, ``re`` [m]: the J2-consistent target
    of :func:`relative_target` (0: Eq. 19 as printed)."""
    s = np.asarray(states_f, dtype=float)
    r1, v1 = s[0, :3], s[0, 3:6]
    dr, dv, dm = [], [], []
    for k in range(1, s.shape[0]):
        rt, vt = relative_target(
            r1, v1, dt_1k[k - 1], math.cos(dOmega_1k[k - 1]), math.sin(dOmega_1k[k - 1]), mu, j2, re
        )
        dr.append(float(np.linalg.norm(s[k, :3] - np.array(rt))))
        dv.append(float(np.linalg.norm(s[k, 3:6] - np.array(vt))))
        dm.append(float(abs(s[k, 6] - s[0, 6])))
    return dr, dv, dm


@dataclass(frozen=True)
class ConstraintSet:
    """Which terminal constraint groups are active (each switchable, Section VI.B drops Eq. 18).

    | field     | equation | meaning                                  |
    |-----------|----------|------------------------------------------|
    | track_a   | 18a      | a_1(t_f) = a_D                           |
    | track_e   | 18b      | e_1(t_f) = e_D                           |
    | track_i   | 18c      | i_1(t_f) = i_D                           |
    | relative  | 19       | r_k, v_k from module 1 (k = 2..N)        |
    | masses    | 20       | m_k(t_f) = m_1(t_f)                      |
    """

    track_a: bool = True
    track_e: bool = True
    track_i: bool = True
    relative: bool = True
    masses: bool = True

    @property
    def elements(self):
        return tuple(n for n, on in (("a", self.track_a), ("e", self.track_e), ("i", self.track_i)) if on)


def terminal_phi(Y, nu_elem, nu_k, targets, dt_1k, cos_dO, sin_dO, mu, cs: ConstraintSet, j2=0.0, re=1.0):
    """Eq. 34 (eccentricity with |r| as in Eq. 18b, Delta t_1k): the scalar Phi.

    ``Y``: list of N terminal states (7 each); ``nu_elem``: multipliers of the active element
    constraints (order a, e, i); ``nu_k``: list (k = 2..N) of 7 multipliers
    [nu_1k..nu_7k]; ``targets``: dict with a_D, e_D, i_D; ``dt_1k``, ``cos_dO``, ``sin_dO``: per k = 2..N.
    """
    r1, v1 = Y[0][0:3], Y[0][3:6]
    phi = 0.0
    funcs = {
        "a": lambda: semi_major_axis(r1, v1, mu) - targets["a"],
        "e": lambda: eccentricity(r1, v1, mu) - targets["e"],
        "i": lambda: inclination(r1, v1) - targets["i"],
    }
    for nu, name in zip(nu_elem, cs.elements):
        phi = phi + nu * funcs[name]()
    for k in range(1, len(Y)):
        nk = nu_k[k - 1]
        if cs.relative:
            rt, vt = relative_target(r1, v1, dt_1k[k - 1], cos_dO[k - 1], sin_dO[k - 1], mu, j2, re)
            for i in range(3):
                phi = phi + nk[i] * (Y[k][i] - rt[i]) + nk[3 + i] * (Y[k][3 + i] - vt[i])
        if cs.masses:
            phi = phi + nk[6] * (Y[k][6] - Y[0][6])
    return phi

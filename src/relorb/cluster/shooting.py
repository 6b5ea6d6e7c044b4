"""Single shooting for the TPBVP of [MMG14] Sec. IV.B: the compiled module integrators, the
boundary residual and its Jacobian.

* **Unknowns**: the initial costates of the N modules (7N) and the multipliers of the active
  element constraints of Eq. 18 (nu_a, nu_e, nu_i). The multipliers nu_1k..nu_7k of Eqs. 19-20
  are eliminated: Eq. 35 gives lambda_k(t_f) = [nu_1k..nu_7k] for k >= 2, so they are the terminal
  costates of modules 2..N.
* **Equations** (7N + n_elem): Eq. 19 (6 per k >= 2, or lambda_r,k = lambda_v,k = 0 when off), Eq. 20
  (or lambda_m,k = 0 when off), the active Eq. 18 rows and the transversality of module 1 (Eq. 35
  applied to Eq. 34, 7 rows). Residual and its Jacobian are heyoka compiled functions
  (symbolic differentiation of Eq. 34, corrected as documented in :mod:`.hamiltonian`).
* **Sensitivities**: the modules are uncoupled in the dynamics (Eqs. 15 and 25 of module k
  involve only module k), so one compiled 14-state integrator with its first-order variational
  equations w.r.t. the 7 initial costates (compact mode) serves every module and every scenario
  (all physical constants are runtime parameters); the modules run side by side in heyoka's
  batch mode (SIMD lanes, ~2.5x faster than in turn). Jacobians from the variational equations
  are exact to integration accuracy; finite differences stalled at q = 1e3 (issue 5), and
  ``scipy.integrate.solve_bvp`` recovered the costates only to ~3e-4, so it is not used here.
* **Cost** (Table 2, q = 1e6, measured): a residual with its variational Jacobian 0.32 CPU s, the
  residual alone 0.019 s; the quasi-Newton of :mod:`.newton` therefore takes its Jacobians from the
  variational equations at JACOBIAN_TOL (1e-8, ~3x cheaper) and every residual from the plain 14-state
  integration at INTEGRATOR_TOL (``shooting_residual(..., jac_tol=...)``).

heyoka is imported inside the builders: compiling is what costs, and ``import relorb.cluster``
stays cheap.
"""

from __future__ import annotations

import math
import time as _time

import numpy as np

from ..errors import ConvergenceError
from ..output import progress
from .hamiltonian import (
    ConstraintSet,
    eccentricity,
    inclination,
    module_system,
    relative_target,
    semi_major_axis,
    terminal_phi,
)
from .problem import N_PAR, ClusterProblem, module_params_canonical, params_from_pars

_CACHE: dict = {}


def _module_sys():
    import heyoka as hy

    ys = hy.make_vars(*[f"y{i}" for i in range(7)])
    ls = hy.make_vars(*[f"l{i}" for i in range(7)])
    p = params_from_pars([hy.par[i] for i in range(N_PAR)], hy.time)
    rhs = module_system(ys, ls, p, smooth=True)
    return list(zip(list(ys) + list(ls), rhs)), ys, ls


INTEGRATOR_TOL = 1e-14


def module_integrator(variational=True, tol=INTEGRATOR_TOL):
    """The compiled heyoka integrator of one module (14 states: Eq. 15 + Eq. 25 with Eqs. 36-37),
    with first-order variational equations w.r.t. the 7 initial costates when ``variational``.
    Compiled once per process (compact mode) and cached. ``tol`` = 1e-14 (Taylor order 18) halves
    the cost at q = 1e6 against the default 2.2e-16 (order 20) and moves the canonical residual by
    ~1e-13 (1e-6 m), three orders below the Newton tolerance."""
    key = ("module", variational, tol)
    if key not in _CACHE:
        import heyoka as hy

        t0 = _time.perf_counter()
        sys, ys, ls = _module_sys()
        kw = {"compact_mode": True, "pars": np.zeros(N_PAR)}
        if tol is not None:
            kw["tol"] = tol
        init = np.concatenate([[1.0, 0, 0, 0, 1.0, 0, 1.0], np.ones(7)])
        if variational:
            vsys = hy.var_ode_sys(sys, list(ls), order=1)
            ta = hy.taylor_adaptive(vsys, init, **kw)
        else:
            ta = hy.taylor_adaptive(sys, init, **kw)
        _CACHE[key] = (ta, ta.state.copy())
        progress(
            f"cluster: compiled module integrator (variational={variational}, tol {tol:g}) "
            f"in {_time.perf_counter() - t0:.1f} s"
        )
    return _CACHE[key]


BATCH = 4  # SIMD lanes of the batch integrator (AVX2 holds 4 doubles)


def module_integrator_batch(batch=BATCH, tol=INTEGRATOR_TOL):
    """The variational module integrator of :func:`module_integrator` in heyoka's batch mode:
    ``batch`` modules (same equations, own initial conditions and parameters) are integrated in
    one SIMD pass, about twice as fast as one after the other for N = 3. Cached per process."""
    key = ("module-batch", batch, tol)
    if key not in _CACHE:
        import heyoka as hy

        t0 = _time.perf_counter()
        sys, ys, ls = _module_sys()
        vsys = hy.var_ode_sys(sys, list(ls), order=1)
        _, init1 = module_integrator(variational=True)  # the state layout (the same at any tol)
        st0 = np.repeat(init1[:, None], batch, axis=1)
        tb = hy.taylor_adaptive_batch(vsys, st0, compact_mode=True, tol=tol, pars=np.zeros((N_PAR, batch)))
        _CACHE[key] = (tb, st0.copy())
        progress(
            f"cluster: compiled batch module integrator ({batch} lanes, tol {tol:g}) in "
            f"{_time.perf_counter() - t0:.1f} s"
        )
    return _CACHE[key]


# ---------------------------------------------------------------------------------------------
# residual function (heyoka cfunc) and its Jacobian
# ---------------------------------------------------------------------------------------------


def _residual_exprs(n, cs: ConstraintSet, transversality=True):
    """Symbolic residual F(Y_f, Lambda_f, nu_elem) and its variables / parameters.

    Parameters: par[0..2] = a_D, e_D, i_D (canonical); then per k = 2..N: dt, cos dO, sin dO; then
    J2 of the Eq. 19 shift (0 for ``relative_model = "paper"``) and the Earth radius (canonical).
    """
    import heyoka as hy

    Y = [list(hy.make_vars(*[f"y{k}_{i}" for i in range(7)])) for k in range(n)]
    L = [list(hy.make_vars(*[f"l{k}_{i}" for i in range(7)])) for k in range(n)]
    nu = list(hy.make_vars(*[f"nu_{e}" for e in cs.elements])) if cs.elements else []
    targets = {"a": hy.par[0], "e": hy.par[1], "i": hy.par[2]}
    dt = [hy.par[3 + 3 * (k - 1)] for k in range(1, n)]
    co = [hy.par[4 + 3 * (k - 1)] for k in range(1, n)]
    so = [hy.par[5 + 3 * (k - 1)] for k in range(1, n)]
    j2s, res = hy.par[3 + 3 * (n - 1)], hy.par[4 + 3 * (n - 1)]
    mu = 1.0
    r1, v1 = Y[0][0:3], Y[0][3:6]
    F = []
    for k in range(1, n):
        if cs.relative:
            rt, vt = relative_target(r1, v1, dt[k - 1], co[k - 1], so[k - 1], mu, j2s, res)
            F += [Y[k][i] - rt[i] for i in range(3)] + [Y[k][3 + i] - vt[i] for i in range(3)]
        elif transversality:
            F += [L[k][i] for i in range(6)]
        if cs.masses:
            F.append(Y[k][6] - Y[0][6])
        elif transversality:
            F.append(L[k][6])
    el = {
        "a": lambda: semi_major_axis(r1, v1, mu) - targets["a"],
        "e": lambda: eccentricity(r1, v1, mu) - targets["e"],
        "i": lambda: inclination(r1, v1) - targets["i"],
    }
    F += [el[name]() for name in cs.elements]
    if transversality:
        nu_k = [L[k] for k in range(1, n)]
        phi = terminal_phi(Y, nu, nu_k, targets, dt, co, so, mu, cs, j2s, res)
        for i in range(7):
            F.append(L[0][i] - hy.diff(phi, Y[0][i]))
    variables = [v for k in range(n) for v in Y[k]] + [v for k in range(n) for v in L[k]] + nu
    return F, variables


def residual_functions(n, cs: ConstraintSet, transversality=True):
    """Compiled (F, dF/dvars) for N modules and constraint set ``cs`` (cached)."""
    key = ("res", n, cs, transversality)
    if key not in _CACHE:
        import heyoka as hy

        F, variables = _residual_exprs(n, cs, transversality)
        dt = hy.diff_tensors(F, diff_args=variables, diff_order=1)
        jac = dt.jacobian
        flat = [jac[i, j] for i in range(jac.shape[0]) for j in range(jac.shape[1])]
        cf = hy.cfunc(F + flat, variables, compact_mode=True)
        _CACHE[key] = (cf, len(F), len(variables))
    return _CACHE[key]


def _res_pars(problem: ClusterProblem):
    sc = problem.scaling
    p = [problem.a_D / sc.length, problem.e_D, problem.i_D]
    for dt, dO in zip(problem.dt_1k, problem.dOmega_1k):
        p += [dt / sc.time, math.cos(dO), math.sin(dO)]
    p += [problem.relative_j2, problem.model.re / sc.length]
    return np.array(p)


def eval_residual(problem, Yf, Lf, nu, transversality=True):
    """Boundary residual F and its Jacobian dF/d[Yf, Lf, nu] at the end states ``Yf`` (N, 7) and
    costates ``Lf`` (N, 7) (canonical), multipliers ``nu`` of the active Eq. 18 rows."""
    n = problem.n_modules
    cf, nf, nv = residual_functions(n, problem.constraints, transversality)
    inp = np.concatenate([Yf.ravel(), Lf.ravel(), np.asarray(nu, dtype=float)])
    out = cf(inp, pars=_res_pars(problem))
    return out[:nf], out[nf:].reshape(nf, nv)


# ---------------------------------------------------------------------------------------------
# shooting
# ---------------------------------------------------------------------------------------------


#: Step budget of one module's integration t_i -> t_f: the converged Table 2 solutions take 35-280 Taylor
#: steps (q = 1 .. 1e6, measured); a trial point of a line search with wild costates can make the smoothed
#: switching oscillate and the steps tiny (once measured: one evaluation of minutes). Beyond the budget the
#: integration stops and the point is rejected (ConvergenceError), as a failed integration is.
MAX_STEPS = 20000


class _StepBudget:
    """heyoka step callback: stop the integration after ``MAX_STEPS`` steps."""

    __slots__ = ("n",)

    def __init__(self):
        self.n = 0

    def __call__(self, _ta):
        self.n += 1
        return self.n < MAX_STEPS


def propagate_modules(problem: ClusterProblem, lam0_nd, q, with_stm=True, tol=INTEGRATOR_TOL):
    """Integrate every module from t_i to t_f (canonical units). Returns (Yf, Lf, STM) with STM of
    shape (N, 14, 7) = d[y, lambda](t_f) / d lambda(t_i) (batch variational integrator), or None
    without ``with_stm`` (plain integrator, one module after the other); both of Taylor tolerance
    ``tol`` (each tolerance is compiled once per process). Raises ConvergenceError when a module's
    integration fails or exceeds the step budget."""
    sc = problem.scaling
    pars = module_params_canonical(problem, q)
    y0 = sc.state_to_nd(problem.initial_states)
    tf = problem.t_f / sc.time
    n = problem.n_modules
    Yf = np.empty((n, 7))
    Lf = np.empty((n, 7))
    if with_stm:
        stm = np.empty((n, 14, 7))
        tb, init_b = module_integrator_batch(tol=tol)
        nb = init_b.shape[1]
        for k0 in range(0, n, nb):
            ks = list(range(k0, min(n, k0 + nb)))
            st = init_b.copy()
            for lane in range(nb):
                k = ks[min(lane, len(ks) - 1)]  # idle lanes repeat the last module
                st[:7, lane] = y0[k]
                st[7:14, lane] = lam0_nd[k]
            tb.set_time(np.zeros(nb))
            tb.state[:] = st
            tb.pars[:] = pars[:, None]
            tb.propagate_until(np.full(nb, tf), callback=_StepBudget())
            for lane, k in enumerate(ks):
                oc = tb.propagate_res[lane][0]
                if not np.all(np.isfinite(tb.state[:, lane])) or str(oc) != "taylor_outcome.time_limit":
                    raise ConvergenceError(
                        f"integration of module {k + 1} failed ({oc}; step budget {MAX_STEPS})"
                    )
                Yf[k] = tb.state[:7, lane]
                Lf[k] = tb.state[7:14, lane]
                stm[k] = tb.state[14:, lane].reshape(14, 7)
        return Yf, Lf, stm
    ta, init = module_integrator(variational=False, tol=tol)
    for k in range(n):
        st = init.copy()
        st[:7] = y0[k]
        st[7:14] = lam0_nd[k]
        ta.state[:] = st
        ta.time = 0.0
        ta.pars[:] = pars
        oc = ta.propagate_until(tf, callback=_StepBudget())[0]
        if str(oc) != "taylor_outcome.time_limit" or not np.all(np.isfinite(ta.state)):
            raise ConvergenceError(
                f"integration of module {k + 1} failed ({oc}; step budget {MAX_STEPS}) at "
                f"t = {ta.time * sc.time:.1f} s"
            )
        Yf[k] = ta.state[:7]
        Lf[k] = ta.state[7:14]
    return Yf, Lf, None


#: Tolerance of the variational integration when only the Jacobian is taken from it
#: (``shooting_residual(..., jac_tol=...)``): at q = 1e6 the STM of tolerance 1e-8 is ~3x cheaper than
#: at 1e-14 and differs from it by ~1e-8 relative (measured on Table 2), which changes a Newton step by
#: far less than the step's own error, while the residual keeps the accuracy of INTEGRATOR_TOL.
JACOBIAN_TOL = 1e-8


def shooting_residual(problem, z, q, with_jac=True, jac_tol=None, tol=INTEGRATOR_TOL):
    """Residual F(z) and (optionally) Jacobian dF/dz of the shooting problem; ``z`` = [lambda0 (7N),
    nu_elem] in canonical units; integrated at Taylor tolerance ``tol``.

    With ``jac_tol`` the residual comes from the plain integrator (``tol``) and the Jacobian from
    the variational integrator of tolerance ``jac_tol`` (cheaper; the Jacobian of a quasi-Newton step
    need not be exact, the residual must be); without it both come from one variational integration at
    ``tol``."""
    n = problem.n_modules
    lam0 = z[: 7 * n].reshape(n, 7)
    nu = z[7 * n :]
    if with_jac and jac_tol is not None:
        Yf, Lf, _ = propagate_modules(problem, lam0, q, with_stm=False, tol=tol)
        _, _, stm = propagate_modules(problem, lam0, q, with_stm=True, tol=jac_tol)
    else:
        Yf, Lf, stm = propagate_modules(problem, lam0, q, with_stm=with_jac, tol=tol)
    F, dF = eval_residual(problem, Yf, Lf, nu)
    if not with_jac:
        return F, None
    J = np.zeros((F.size, z.size))
    for k in range(n):
        dY = dF[:, 7 * k : 7 * k + 7]
        dL = dF[:, 7 * n + 7 * k : 7 * n + 7 * k + 7]
        J[:, 7 * k : 7 * k + 7] = dY @ stm[k, :7] + dL @ stm[k, 7:]
    J[:, 7 * n :] = dF[:, 14 * n :]
    return F, J

"""Damped Newton (Armijo backtracking) on the shooting residual of :mod:`.shooting`, with a
Levenberg-Marquardt fallback (scipy, same variational Jacobian) when the line search fails, and its
quasi-Newton variant (``jacobian="broyden"``: Broyden's rank-one updates between variational Jacobians,
residual-only integrations for the steps; measured 3-5x less CPU per solve at q = 1e6, see
docs/cluster.md "Speed").

Convergence: max-norm of the canonical residual <= ``tol`` (default 1e-10: about 0.7 mm in
position, 1e-6 m/s in velocity, 6e-10 kg in mass).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from ..errors import ConvergenceError, InvalidInputError
from ..output import progress
from .shooting import JACOBIAN_TOL, shooting_residual
from .shooting import shooting_residual as _shooting_residual


@dataclass(frozen=True)
class NewtonResult:
    """Outcome of :func:`newton_solve`: unknowns ``z``, max-norm ``residual``, ``history`` of it."""

    z: np.ndarray
    residual: float
    iterations: int
    converged: bool
    message: str
    history: tuple = ()
    #: exact (variational) Jacobian evaluations; with ``jacobian="exact"`` one per iterate
    jacobians: int = -1
    #: the last Jacobian (exact or Broyden) at ``z``, for a warm start of a nearby solve (or None)
    jacobian: np.ndarray | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.jacobians < 0:  # exact Newton: one Jacobian per iterate, plus the first
            object.__setattr__(self, "jacobians", self.iterations + 1)

    @property
    def success(self) -> bool:
        """The max-norm residual met the Newton tolerance."""
        return bool(self.converged)

    def to_json(self) -> dict:
        return {
            "success": self.success,
            "message": self.message,
            "residual": float(self.residual),
            "iterations": int(self.iterations),
            "jacobians": int(self.jacobians),
            "history": [float(h) for h in self.history],
        }


def _lm_polish(problem, z, q, tol, max_iter, it0, hist):
    """Fallback when the Newton line search fails: Levenberg-Marquardt (scipy ``least_squares``,
    method 'lm') with the same variational Jacobian, then Newton again from its result."""
    cache = {}

    def fun(x):
        F, J = shooting_residual(problem, x, q)
        cache["J"] = (x.copy(), J)
        return F

    def jac(x):
        xc, J = cache.get("J", (None, None))
        if xc is None or not np.array_equal(xc, x):
            return shooting_residual(problem, x, q)[1]
        return J

    try:
        r = least_squares(fun, z, jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=max_iter)
    except ConvergenceError as exc:
        return NewtonResult(z, hist[-1], it0, False, f"Levenberg-Marquardt failed: {exc}", tuple(hist), 0)
    res = float(np.max(np.abs(r.fun)))
    hist = list(hist) + [res]
    if res <= tol:
        return NewtonResult(
            r.x, res, it0 + int(r.nfev), True, "converged (Levenberg-Marquardt)", tuple(hist), int(r.nfev)
        )
    nr = newton_solve(problem, r.x, q, tol=tol, max_iter=max_iter, levenberg_marquardt=False)
    return NewtonResult(
        nr.z,
        nr.residual,
        it0 + int(r.nfev) + nr.iterations,
        nr.converged,
        nr.message + " (after Levenberg-Marquardt)",
        tuple(hist) + nr.history,
        int(r.nfev) + nr.jacobians,
        nr.jacobian,
    )


def newton_step(J, F):
    """The Newton direction ``dz = -J^-1 F`` (least squares when ``J`` is singular)."""
    try:
        return np.linalg.solve(J, -F)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(J, -F, rcond=None)[0]


def backtrack(evaluate, z, dz, f0, alpha_min=1.0 / 1024):
    """Armijo backtracking on ``||F||_2^2`` along ``dz`` from ``z`` (``f0 = ||F(z)||_2^2``): alpha = 1, 1/2,
    ... down to ``alpha_min``; the first trial with ``||F||^2 <= (1 - 1e-4 alpha) f0`` (or any decrease once
    alpha < 1) is accepted. ``evaluate(z)`` returns ``(F, extra)`` and may raise ConvergenceError (a
    trial that cannot be integrated counts as no decrease). Returns ``(alpha, z_t, F_t, extra)`` of the
    accepted trial, or None when the search fails."""
    alpha = 1.0
    while alpha >= alpha_min:
        zt = z + alpha * dz
        try:
            Ft, extra = evaluate(zt)
            ft = float(Ft @ Ft)
        except ConvergenceError:
            ft = math.inf
        if ft <= (1.0 - 1e-4 * alpha) * f0 or (ft < f0 and alpha < 1.0):
            return alpha, zt, Ft, extra
        alpha *= 0.5
    return None


def _line_search_failed(problem, z, q, tol, max_iter, it, hist, n_jac, levenberg_marquardt):
    """How a Newton of :func:`newton_solve` ends when its line search fails with the exact Jacobian:
    Levenberg-Marquardt from ``z`` (``levenberg_marquardt``), else a failed result that says so."""
    if not levenberg_marquardt:
        msg = "line search failed (no decrease of ||F||)"
        return NewtonResult(z, hist[-1], it, False, msg, tuple(hist), n_jac)
    r = _lm_polish(problem, z, q, tol, max_iter, it, hist)
    return replace(r, jacobians=r.jacobians + n_jac)


def newton_solve(
    problem,
    z0,
    q,
    tol=1e-10,
    max_iter=40,
    verbose=False,
    levenberg_marquardt=True,
    jacobian="exact",
    jac0=None,
    contraction=0.5,
    jac_tol=JACOBIAN_TOL,
):
    """Damped Newton on the shooting residual with backtracking on ||F||_2 (Armijo); if the line
    search fails, Levenberg-Marquardt with the same Jacobian (``levenberg_marquardt``).

    ``jacobian``:

    * ``"exact"``: the variational Jacobian of :func:`~relorb.cluster.shooting.shooting_residual` at
      every iterate (quadratic convergence; each evaluation integrates the 98 variational equations);
    * ``"broyden"``: quasi-Newton. One exact Jacobian (or ``jac0``, e.g. the previous continuation
      step's), then Broyden's rank-one update ``J += (dF - J s) s^T / (s^T s)`` after every step, with
      residual-only evaluations (14 states per module, no variational equations: ~15x cheaper at
      q = 1e6, measured). The exact Jacobian is re-evaluated when a step contracts ||F||_2 by less than
      ``contraction`` or its line search fails; a line search that fails with the exact Jacobian
      ends the solve as in ``"exact"`` mode. Convergence is tested on the same residual
      (max-norm <= ``tol``), so the result is as accurate; ``iterations`` counts every step,
      ``jacobians`` the exact Jacobian evaluations. The "exact" Jacobians of this mode come from the
      variational equations integrated at tolerance ``jac_tol`` (default
      :data:`~relorb.cluster.shooting.JACOBIAN_TOL`, None: INTEGRATOR_TOL), every residual from the
      plain integrator at INTEGRATOR_TOL.

    ``max_iter`` bounds the steps (Broyden steps included)."""
    if jacobian == "exact":  # (jac0 is not used)
        return _newton_exact(problem, z0, q, tol, max_iter, verbose, levenberg_marquardt)
    if jacobian != "broyden":
        raise InvalidInputError(f"jacobian must be 'exact' or 'broyden', got {jacobian!r}")
    return _newton_broyden(
        problem, z0, q, tol, max_iter, verbose, levenberg_marquardt, jac0, contraction, jac_tol
    )


def _newton_broyden(problem, z0, q, tol, max_iter, verbose, levenberg_marquardt, jac0, contraction, jac_tol):
    """Quasi-Newton of :func:`newton_solve` (``jacobian="broyden"``)."""
    z = np.array(z0, dtype=float)

    def shooting_residual(problem, z, q, with_jac=True):
        return _shooting_residual(problem, z, q, with_jac=with_jac, jac_tol=jac_tol)

    n_jac = 0
    try:
        if jac0 is None:
            F, J = shooting_residual(problem, z, q)
            n_jac += 1
            exact = True
        else:
            F, _ = shooting_residual(problem, z, q, with_jac=False)
            J = np.array(jac0, dtype=float)
            exact = False
    except ConvergenceError as exc:
        return NewtonResult(z, math.inf, 0, False, str(exc), jacobians=n_jac)
    hist = [float(np.max(np.abs(F)))]
    it = 0
    while it < max_iter:
        if hist[-1] <= tol:
            return NewtonResult(z, hist[-1], it, True, "converged", tuple(hist), n_jac, J)
        dz = newton_step(J, F)
        f0 = float(F @ F)
        alpha_min = 1.0 / 1024 if exact else 1.0 / 8  # a Broyden step that needs more damping: re-evaluate J
        found = backtrack(lambda zz: shooting_residual(problem, zz, q, with_jac=False), z, dz, f0, alpha_min)
        if found is None:
            if not exact:  # the Broyden matrix misleads: the exact Jacobian at z, and the step again
                try:
                    F, J = shooting_residual(problem, z, q)
                except ConvergenceError as exc:
                    return NewtonResult(z, hist[-1], it, False, str(exc), tuple(hist), n_jac)
                n_jac += 1
                exact = True
                continue
            return _line_search_failed(problem, z, q, tol, max_iter, it, hist, n_jac, levenberg_marquardt)
        alpha, zt, Ft, _ = found
        it += 1
        s = zt - z
        good = math.sqrt(float(Ft @ Ft)) <= contraction * math.sqrt(f0)
        z, F_old, F = zt, F, Ft
        hist.append(float(np.max(np.abs(F))))
        if verbose:
            progress(
                f"  newton it {it}: |F|max = {hist[-1]:.3e} (step {alpha:g}, "
                f"{'exact' if exact else 'Broyden'} Jacobian)"
            )
        if hist[-1] <= tol:
            continue
        if good:
            J = J + np.outer(F - F_old - J @ s, s) / float(s @ s)
            exact = False
        else:
            try:
                F, J = shooting_residual(problem, z, q)
            except ConvergenceError as exc:
                return NewtonResult(z, hist[-1], it, False, str(exc), tuple(hist), n_jac)
            n_jac += 1
            exact = True
    ok = hist[-1] <= tol
    return NewtonResult(
        z, hist[-1], it, ok, "converged" if ok else "max iterations", tuple(hist), n_jac, J if ok else None
    )


def _newton_exact(problem, z0, q, tol=1e-10, max_iter=40, verbose=False, levenberg_marquardt=True):
    """Damped Newton with the exact variational Jacobian at every iterate (``jacobian="exact"``)."""
    z = np.array(z0, dtype=float)
    n_jac = 1
    try:
        F, J = shooting_residual(problem, z, q)
    except ConvergenceError as exc:
        return NewtonResult(z, math.inf, 0, False, str(exc), jacobians=n_jac)
    hist = [float(np.max(np.abs(F)))]
    for it in range(1, max_iter + 1):
        if hist[-1] <= tol:
            return NewtonResult(z, hist[-1], it - 1, True, "converged", tuple(hist), n_jac, J)
        dz = newton_step(J, F)
        f0 = float(F @ F)
        trials = [0]

        def evaluate(zz, trials=trials):
            trials[0] += 1
            return shooting_residual(problem, zz, q)

        found = backtrack(evaluate, z, dz, f0)
        n_jac += trials[0]
        if found is None:
            return _line_search_failed(problem, z, q, tol, max_iter, it, hist, n_jac, levenberg_marquardt)
        alpha, z, F, J = found
        hist.append(float(np.max(np.abs(F))))
        if verbose:
            progress(f"  newton it {it}: |F|max = {hist[-1]:.3e} (step {alpha:g})")
    ok = hist[-1] <= tol
    return NewtonResult(
        z,
        hist[-1],
        max_iter,
        ok,
        "converged" if ok else "max iterations",
        tuple(hist),
        n_jac,
        J if ok else None,
    )

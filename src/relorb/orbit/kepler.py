"""Anomalies and the argument of latitude (Vallado, Ch. 2).

| quantity            | symbol | unit |
|---------------------|--------|------|
| mean anomaly        | M      | rad  |
| eccentric anomaly   | E      | rad  |
| true anomaly        | nu (f) | rad  |
| eccentricity        | e      | -    |

All functions take scalars or numpy arrays (broadcast) and return floats or arrays.
"""

import numpy as np

from ..errors import ConvergenceError, InvalidInputError, InvalidOrbitError

_TWO_PI = 2.0 * np.pi


def _as_float(x, what):
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(
            f"{what} must be a number or an array of numbers, got {type(x).__name__}"
        ) from None


def _check_e(e):
    e = _as_float(e, "eccentricity")
    if not np.all(np.isfinite(e)):
        raise InvalidOrbitError("eccentricity is NaN or infinite; give a finite value 0 <= e < 1")
    if np.any(e < 0.0) or np.any(e >= 1.0):
        raise InvalidOrbitError(
            f"eccentricity {e} is outside [0, 1): relorb handles elliptic orbits only "
            "(hyperbolic and parabolic orbits are not supported)"
        )
    return e


def wrap_2pi(angle):
    """Angle wrapped to [0, 2 pi)."""
    return np.mod(angle, _TWO_PI)


def wrap_pi(angle):
    """Angle wrapped to [-pi, pi)."""
    return np.mod(np.asarray(angle) + np.pi, _TWO_PI) - np.pi


def eccentric_from_mean(M, e, tol=1e-15, max_iter=50):
    """Solve Kepler's equation M = E - e sin E for E (rad).

    Newton iteration started from E0 = M + e sin M for e < 0.8 and from +-pi for e >= 0.8; robust up to
    e = 0.99 (converges in < 10 steps). Convergence is checked: the result satisfies Kepler's equation to
    ``tol`` plus the round-off of evaluating it (8 ulp of 1 + |M|), else :class:`ConvergenceError`
    (``max_iter = 0`` never returns the starting guess as an answer).
    """
    e = _check_e(e)
    M = _as_float(M, "mean anomaly")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 0:
        raise InvalidInputError(f"max_iter must be a non-negative integer, got {max_iter!r}")
    if not np.all(np.isfinite(M)):
        raise InvalidOrbitError("mean anomaly is NaN or infinite")
    Mw = wrap_pi(M)
    E = np.where(e < 0.8, Mw + e * np.sin(Mw), np.pi * np.sign(Mw) + (Mw == 0))
    E = np.where(Mw == 0, 0.0, E)
    for _ in range(max_iter):
        f = E - e * np.sin(E) - Mw
        fp = 1.0 - e * np.cos(E)
        dE = f / fp
        E = E - dE
        if np.all(np.abs(dE) < tol):
            break
    resid = np.abs(E - e * np.sin(E) - Mw)
    bound = tol + 8.0 * np.finfo(float).eps * (1.0 + np.abs(Mw))
    if not np.all(resid <= bound):
        worst = float(np.max(resid))
        raise ConvergenceError(
            f"Kepler's equation not solved in {max_iter} Newton iterations: residual "
            f"|E - e sin E - M| = {worst:.3e} rad > {float(np.max(bound)):.1e}; raise max_iter"
        )
    return E + (M - Mw)


def mean_from_eccentric(E, e):
    """Kepler's equation, M = E - e sin E (rad)."""
    e = _check_e(e)
    return E - e * np.sin(E)


def true_from_eccentric(E, e):
    """True anomaly from eccentric anomaly (rad), continuous in E (same revolution)."""
    e = _check_e(e)
    E = np.asarray(E, dtype=float)
    beta = np.sqrt((1.0 + e) / (1.0 - e))
    nu = 2.0 * np.arctan(beta * np.tan(0.5 * wrap_pi(E)))
    return nu + (E - wrap_pi(E))


def eccentric_from_true(nu, e):
    """Eccentric anomaly from true anomaly (rad), continuous in nu (same revolution)."""
    return _eccentric_from_true_kernel(nu, _check_e(e))


def _eccentric_from_true_kernel(nu, e):
    """:func:`eccentric_from_true` for ONE eccentricity ``e`` (a float in [0, 1)).

    Kernel: inputs not checked (the caller validates them)."""
    nu = np.asarray(nu, dtype=float)
    beta = np.sqrt((1.0 - e) / (1.0 + e))
    E = 2.0 * np.arctan(beta * np.tan(0.5 * wrap_pi(nu)))
    return E + (nu - wrap_pi(nu))


def true_from_mean(M, e):
    """True anomaly (rad) from mean anomaly (rad), through Kepler's equation."""
    return true_from_eccentric(eccentric_from_mean(M, e), e)


def mean_from_true(nu, e):
    """Mean anomaly (rad) from true anomaly (rad)."""
    return mean_from_eccentric(eccentric_from_true(nu, e), e)


def mean_argument_of_latitude(argp, M):
    """Mean argument of latitude u = omega + M (rad), as in [CD18] Eq. 4."""
    return np.asarray(argp) + np.asarray(M)


def true_argument_of_latitude(argp, M, e):
    """True argument of latitude theta = omega + nu (rad), as in [CD18] Eq. 13."""
    return np.asarray(argp) + true_from_mean(M, e)


def true_from_mean_kernel(M, e, tol=1e-15, max_iter=50):
    """:func:`true_from_mean` for ONE eccentricity ``e`` (a float in [0, 1), validated by the caller) and an
    array of mean anomalies ``M`` (rad, finite): the same Newton iteration of Kepler's equation
    M = E - e sin E and the same convergence check (:class:`ConvergenceError`), without the per-call
    input checks (the hot loops of ``impulsive.optimal`` call it with a few epochs at a time).

    Kernel: inputs not checked (the caller validates them)."""
    e = float(e)
    M = np.asarray(M, dtype=float)
    Mw = np.mod(M + np.pi, _TWO_PI) - np.pi
    if e < 0.8:
        E = Mw + e * np.sin(Mw)
    else:
        E = np.where(Mw == 0, 0.0, np.pi * np.sign(Mw) + (Mw == 0))
    for _ in range(max_iter):
        dE = (E - e * np.sin(E) - Mw) / (1.0 - e * np.cos(E))
        E = E - dE
        if not np.abs(dE).max(initial=0.0) >= tol:
            break
    resid = np.abs(E - e * np.sin(E) - Mw)
    bound = tol + 8.0 * np.finfo(float).eps * (1.0 + np.abs(Mw))
    if not np.all(resid <= bound):
        raise ConvergenceError(
            f"Kepler's equation not solved in {max_iter} Newton iterations: residual "
            f"|E - e sin E - M| = {float(np.max(resid)):.3e} rad; raise max_iter"
        )
    E = E + (M - Mw)  # as eccentric_from_mean, then true_from_eccentric (same operations, same bits)
    Ew = np.mod(E + np.pi, _TWO_PI) - np.pi
    beta = np.sqrt((1.0 + e) / (1.0 - e))
    return 2.0 * np.arctan(beta * np.tan(0.5 * Ew)) + (E - Ew)


def mean_from_true_kernel(nu, e):
    """:func:`mean_from_true` for ONE eccentricity ``e`` (a float in [0, 1), validated by the caller):
    the same operations (``eccentric_from_true`` then Kepler's equation), without the per-call checks of e.

    Kernel: inputs not checked (the caller validates them)."""
    e = float(e)
    E = _eccentric_from_true_kernel(nu, e)
    return E - e * np.sin(E)

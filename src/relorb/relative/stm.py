"""State transition matrices of the mean ROE ([CD18] Eqs. 5, 8, 12) and the time <->
argument-of-latitude interval of Eq. 9.

| model                            | ROE set (see ``roe.py``)        | equation                         |
|----------------------------------|----------------------------------|----------------------------------|
| ``"j2"``                         | quasi-nonsingular (Eq. 4)        | Eq. 5, J2, arbitrary e           |
| ``"j2-near-circular"`` | quasi-nonsingular (Eq. 4) | Eq. 5 evaluated at e = 0 (corrected Eq. 8) |
| ``"j2-near-circular-as-printed"`` | quasi-nonsingular (Eq. 4) | Eq. 8 as printed (wrong, for the report) |
| ``"kepler"``                     | any (Eq. 4, Eq. 11, Eq. 14)      | Eq. 12, J2 = 0                    |

Units:

| quantity | unit |
|----------|------|
| chief elements ``[a, e, i, raan, argp, M]`` | m, -, rad, rad, rad, rad |
| ``tau_s`` | s |
| ``delta_u`` | rad |
| STM | dimensionless (ROE are dimensionless) |

Correction of Eq. 8 ([CD18]). Eq. 8 is said to be Eq. 5 at e = 0 but its dlambda row differs:
Eq. 8 prints ``Phi[1,0] = -(7 kappa P + 3 n)/2 tau`` and ``Phi[1,4] = -4 kappa S tau``, whereas
Eq. 5 at e = 0 (eta = 1, E = 2, F = 7) gives ``-(7 kappa P + 3/2 n) tau`` and ``-7 kappa S tau``.
The secular J2 rate of the relative mean longitude is
``dlambda/dt = n + kappa (eta P + Q) - 2 kappa cos^2 i = n + kappa E P``; its partials give
``a d/da = -(7/2 kappa E P + 3/2 n)`` and ``d/di = -kappa F S`` (the ``+kappa S`` from the
``dOmega cos i_c`` term turns ``-(3 eta + 5)`` into ``-F``), i.e. Eq. 5. Measured: the Jacobian of the
exact secular J2 flow (central finite differences of ``orbit.secular.propagate_mean_j2`` through
``roe_from_elements``, steps 1e-4 and 2e-4 Richardson-extrapolated) matches Eq. 5 at e = 0 to
<= 1.1e-11 relative per row (<= 1e-10 with plain central differences, step 1e-6), over
i = 8 .. 160 deg and tau = 10 min .. 30 days, while with the printed Eq. 8 the dlambda row is off by
1.3e-3 .. 3.2e-3 relative, and Phi[1,4] printed is 4/7 of the true value (e.g. i = 57 deg, 1 day:
flow -0.42028, Eq. 5 -0.42028, Eq. 8 printed -0.24016). For the chief of Test 1 (a = 6578 km,
i = 8 deg, 5 orbits) the printed Phi[1,0] misplaces a*dlambda by 4.9 m for a*da = 30 m
(``tests/relative/test_stm.py``). ``"j2-near-circular"`` is therefore Eq. 5 with e = 0.

Eq. 5 itself is correct as printed: it is the exact Jacobian (at zero separation) of the secular J2
flow of the mean elements; measured row-relative error <= 1.7e-11 for e = 0 .. 0.7,
i = 8 .. 160 deg, tau up to 30 days (the residual is finite-difference round-off; it was up to
1.25e-9 with plain central differences of step 1e-6). Eq. 12 is exact
for J2 = 0 in the same sense, for all three ROE sets, and equals Eq. 5 with J2 = 0. Eq. 9 is exact
for the secular flow (u = argp + M advances at n + kappa (eta P + Q)).

Implementation: one kernel, ``_stm_entries`` (the entries that differ from the identity, for Python
floats or broadcast arrays alike), assembled by ``stm_elements_kernel`` / ``stm_kernel``; :func:`stm`
validates its inputs once and calls it, the impulsive planners call the unchecked kernel on inputs
they have validated. For e = 0 (the near-circular models, and ``"j2"`` with a circular chief) the
e-proportional terms of Eq. 5 are exactly zero and are not computed. Known rounding asymmetry (not
in this module): ``orbit.secular.kappa_j2`` squares ``1 - e^2`` with ``**`` on a numpy scalar (libm
``pow``) for one chief but with a product for an array, so for e > 0 a single-chief ``"j2"`` STM may
differ from the same row of a stacked call by an ulp of kappa (~1e-16 relative).
"""

import numpy as np

from ..constants import J2, MU_EARTH
from ..errors import InvalidInputError
from ..orbit.elements import check_broadcast, check_j2
from ..orbit.secular import kappa_j2
from .roe import check_chief

MODELS = ("j2", "j2-near-circular", "j2-near-circular-as-printed", "kepler")


#: :func:`_j2_terms` of scalar chiefs already evaluated (the impulsive layer's B(t) asks for one chief's
#: terms at every evaluation); cleared beyond :data:`_J2_TERMS_MAX` entries.
_J2_TERMS_CACHE: dict = {}
_J2_TERMS_MAX = 256


def _j2_terms(a, e, i, j2):
    """n, kappa, eta and the Eq. 6 shorthands P, Q, S, T, E, F, G of a chief.

    ``a, e, i`` are Python floats or broadcast arrays: the same expressions (numpy ufuncs, which round
    a float exactly as an array element, and products instead of ``**``) serve :func:`stm`'s scalar
    and vectorised paths bit for bit. Returns a tuple ``(n, kappa, eta, P, Q, S, T, E, F, G)``. The
    terms of scalar ``a, e, i, j2`` are computed once (immutable numpy scalars, kept by value).
    """
    if np.ndim(a) == 0 and np.ndim(e) == 0 and np.ndim(i) == 0 and np.ndim(j2) == 0:
        key = (float(a), float(e), float(i), float(j2))
        hit = _J2_TERMS_CACHE.get(key)
        if hit is None:
            hit = _j2_terms_of(a, e, i, j2)
            if len(_J2_TERMS_CACHE) >= _J2_TERMS_MAX:
                _J2_TERMS_CACHE.clear()
            _J2_TERMS_CACHE[key] = hit
        return hit
    return _j2_terms_of(a, e, i, j2)


def _j2_terms_of(a, e, i, j2):
    eta = np.sqrt(1.0 - e * e)
    ci, si = np.cos(i), np.sin(i)
    ci2 = ci * ci
    return (
        np.sqrt(MU_EARTH / np.power(a, 3)),
        kappa_j2(a, e, j2=j2),
        eta,
        3.0 * ci2 - 1.0,
        5.0 * ci2 - 1.0,
        np.sin(2.0 * i),
        si * si,
        1.0 + eta,
        4.0 + 3.0 * eta,
        1.0 / (eta * eta),
    )


def _stm_entries(a, e, i, w, tau, model, j2):
    """The entries of Eq. 5 / 8 / 12 that differ from the identity: a list of ``((row, col), value)``.

    The one kernel of :func:`stm`: the arguments are Python floats or arrays that broadcast together
    (a single chief with a single tau costs scalar arithmetic only). ``model`` is checked by the
    caller. For the e = 0 models (and for ``"j2"`` with a circular chief) the terms of Eq. 5
    proportional to e_x, e_y are exactly zero and are not computed (Eq. 5 at e = 0 is the corrected
    Eq. 8: rows 1, 2-3 and 5 keep their kappa S / rotation terms only).
    """
    if model == "kepler":
        n = np.sqrt(MU_EARTH / np.power(a, 3))
        return [((1, 0), -1.5 * n * tau)]  # Eq. 12: -3/2 dM, dM = n tau
    if model != "j2":
        e = 0.0 * e  # Eq. 5 at e = 0 (and Eq. 8)
    n, k, eta, P, Q, S, T, E, F, G = _j2_terms(a, e, i, j2)
    kt = k * tau
    wdot_tau = k * Q * tau
    cw, sw = np.cos(wdot_tau), np.sin(wdot_tau)
    if model == "j2-near-circular-as-printed":
        # [CD18] Eq. 8 exactly as printed (dlambda row wrong; see module docstring).
        out = [
            ((1, 0), -(7.0 * k * P + 3.0 * n) / 2.0 * tau),
            ((1, 4), -4.0 * kt * S),
            ((2, 2), cw),
            ((2, 3), -sw),
            ((3, 2), sw),
            ((3, 3), cw),
        ]
    elif model == "j2-near-circular" or not np.any(e):
        # [CD18] Eq. 5 at e = 0: e_x0 = e_y0 = e_xf = e_yf = 0
        out = [
            ((1, 0), -(3.5 * k * E * P + 1.5 * n) * tau),
            ((1, 4), -kt * F * S),
            ((2, 2), cw),
            ((2, 3), -sw),
            ((3, 2), sw),
            ((3, 3), cw),
        ]
    else:
        # [CD18] Eq. 5
        ex0, ey0 = e * np.cos(w), e * np.sin(w)
        exf, eyf = e * np.cos(w + wdot_tau), e * np.sin(w + wdot_tau)
        out = [
            ((1, 0), -(3.5 * k * E * P + 1.5 * n) * tau),
            ((1, 2), kt * ex0 * F * G * P),
            ((1, 3), kt * ey0 * F * G * P),
            ((1, 4), -kt * F * S),
            ((2, 0), 3.5 * kt * eyf * Q),
            ((2, 2), cw - 4.0 * kt * ex0 * eyf * G * Q),
            ((2, 3), -sw - 4.0 * kt * ey0 * eyf * G * Q),
            ((2, 4), 5.0 * kt * eyf * S),
            ((3, 0), -3.5 * kt * exf * Q),
            ((3, 2), sw + 4.0 * kt * ex0 * exf * G * Q),
            ((3, 3), cw + 4.0 * kt * ey0 * exf * G * Q),
            ((3, 4), -5.0 * kt * exf * S),
            ((5, 2), -4.0 * kt * ex0 * G * S),
            ((5, 3), -4.0 * kt * ey0 * G * S),
        ]
    out += [((5, 0), 3.5 * kt * S), ((5, 4), 2.0 * kt * T)]
    return out


def stm_kernel(c, tau, model, j2=J2):
    """:func:`stm` without the input checks: ``c`` (..., 6) float array, ``tau`` float or float array.

    Kernel: inputs not checked (the caller validates them).
    """
    return stm_elements_kernel(c[..., 0], c[..., 1], c[..., 2], c[..., 4], tau, model, j2)


def stm_elements_kernel(a, e, i, w, tau, model, j2=J2):
    """:func:`stm` of the elements ``a, e, i, argp`` (floats or arrays that broadcast with ``tau``),
    unchecked.

    Kernel: inputs not checked (the caller validates them).
    """
    phi = np.empty(np.broadcast(a, e, i, w, tau).shape + (6, 6))
    phi[...] = _EYE6
    for (r, col), v in _stm_entries(a, e, i, w, tau, model, j2):
        phi[..., r, col] = v
    return phi


_EYE6 = np.eye(6)


def stm_apply_kernel(a, e, i, w, tau, model, G, j2=J2):
    """``Phi @ G`` for :func:`stm_elements_kernel`'s ``Phi`` (..., 6, 6) and ``G`` (..., 6, k), without
    forming ``Phi``: Phi is the identity but for the few entries of Eq. 5 / 8 / 12 (``_stm_entries``), so
    only its rows with such entries combine rows of G (e.g. Eq. 12: row 1 gets ``-3/2 dM`` times row 0).
    The same products and sums as the matrix product (in another order: equal to round-off). ``G`` is
    overwritten with the result and returned.

    Kernel: inputs not checked (the caller validates them).
    """
    rows: dict = {}
    for (r, col), v in _stm_entries(a, e, i, w, tau, model, j2):
        rows.setdefault(r, {})[col] = np.asarray(v)[..., None]
    new = {}
    for r, cols in rows.items():
        acc = cols[r] * G[..., r, :] if r in cols else G[..., r, :]
        for col, v in cols.items():
            if col != r:
                acc = acc + v * G[..., col, :]
        new[r] = acc
    for r, acc in new.items():
        G[..., r, :] = acc
    return G


def check_stm_model(model):
    """Validate an STM model name (:data:`MODELS`) and return it."""
    if model not in MODELS:
        raise InvalidInputError(f"unknown STM model {model!r}; choose one of {', '.join(MODELS)}")
    return model


def stm(chief, tau_s, model="j2", *, j2=J2):
    """ROE state transition matrix Phi(t0 + tau, t0) of [CD18].

    Parameters
    ----------
    chief : array-like (..., 6)
        Mean chief elements at t0 ``[a_m, e, i, raan, argp, M]`` (SI, rad).
    tau_s : float or array-like (k,)
        Propagation interval(s) in seconds (negative allowed).
    model : {"j2", "j2-near-circular", "j2-near-circular-as-printed", "kepler"}
        ``"j2"``: Eq. 5 (J2, any e; e_x0, e_y0 from argp at t0, e_xf, e_yf rotated by the secular
        argp drift ``omega_dot tau = kappa Q tau``). ``"j2-near-circular"``: Eq. 5 evaluated at
        e = 0 (this is the corrected Eq. 8; see the module docstring). ``"j2-near-circular-as-printed"``:
        Eq. 8 as printed, for comparison only. ``"kepler"``: Eq. 12 with ``dM = n tau`` (the same
        matrix serves the Eq. 4, Eq. 11 and Eq. 14 sets when J2 = 0).
    j2 : float
        J2 coefficient (default ``constants.J2``); the Keplerian model ignores it.

    Returns
    -------
    ndarray of shape ``broadcast(chief.shape[:-1], tau.shape) + (6, 6)``, dimensionless.

    The inputs are validated here; callers that have validated them use ``stm_kernel``.
    """
    check_stm_model(model)
    c = check_chief(chief)
    tau = _finite(tau_s, "tau_s (s)")
    _bcast(c, tau, "tau_s")
    return stm_kernel(c, tau, model, check_j2(j2))


def u_rate_kernel(a, e, i, j2=J2):
    """du/dt = n + kappa (eta P + Q), unchecked; floats or arrays (the kernel of Eq. 9).

    Kernel: inputs not checked (the caller validates them).
    """
    n, k, eta, P, Q = _j2_terms(a, e, i, j2)[:5]
    return n + k * (eta * P + Q)


def mean_argument_of_latitude_rate(chief, *, j2=J2):
    """du/dt = n + kappa (eta P + Q) of the mean chief under secular J2 (rad/s), the Eq. 9 denominator."""
    c = check_chief(chief)
    return u_rate_kernel(c[..., 0], c[..., 1], c[..., 2], check_j2(j2))


def tau_from_delta_u(chief, delta_u, *, j2=J2):
    """[CD18] Eq. 9: tau = delta_u / (n + kappa (eta P + Q)).

    ``delta_u`` in rad (unwrapped, any sign), returns seconds. Exact for the secular J2 mean flow.
    """
    du = _finite(delta_u, "delta_u (rad)")
    rate = mean_argument_of_latitude_rate(chief, j2=j2)
    _bcast(np.empty(np.shape(rate) + (6,)), du, "delta_u")
    return du / rate


def delta_u_from_tau(chief, tau_s, *, j2=J2):
    """Inverse of Eq. 9: delta_u = (n + kappa (eta P + Q)) tau (rad), ``tau_s`` in seconds."""
    tau = _finite(tau_s, "tau_s (s)")
    rate = mean_argument_of_latitude_rate(chief, j2=j2)
    _bcast(np.empty(np.shape(rate) + (6,)), tau, "tau_s")
    return tau * rate


def _bcast(c, x, what):
    """InvalidInputError if a chief stack (..., 6) and ``x`` do not broadcast."""
    check_broadcast(("chief[..., 0]", np.shape(c)[:-1]), (what, np.shape(x)), what="relative.stm")


def _finite(x, what):
    """``x`` as a finite float array, else InvalidInputError naming ``what``."""
    from ..orbit.elements import as_float_array

    arr = as_float_array(x, what)
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be finite, got {arr}")
    return arr

"""The impulse response of the linear impulsive problem: B(t) = Phi(t_f, t) Gamma(t) ([CD18]
Eqs. 3, 7, 19) of one chief, window and control layer, and the judge of its control matrices.

Models (``ImpulseResponse.model``): the layers of :mod:`relorb.impulsive.layers` (STM, control
matrix, ROE set, chief flow, burn angle). Eq. 5 is written for the quasi-nonsingular ``dlambda`` of
Eq. 4 and Eq. 13 for ``dlambda_e`` of Eq. 11: the ``j2`` layer therefore pairs Eq. 5 with the
control matrix of the Eq. 4 set at arbitrary e, never with Eq. 13. :func:`gamma_from_dynamics`
rebuilds any of these control matrices from the two-body dynamics alone (an impulse added to the
Cartesian state, finite differences of the exact ROE) and is used by the tests as the judge.

The chief moves along its mean orbit, with the layer's chief flow: secular J2 (``orbit.secular``)
or Kepler (``kepler-eccentric``).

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

from ...constants import MU_EARTH
from ...errors import InvalidInputError
from ...orbit.elements import check_elements, state_cartesian_to_elements, state_elements_to_cartesian
from ...orbit.frames import rtn_matrix
from ...orbit.kepler import mean_from_true_kernel, true_from_mean_kernel
from ...relative import control_input_matrix, roe_from_elements, stm
from ...relative.roe import check_chief, qns_jacobian_kernel
from ..layers import Layer, check_layer
from ..problem import burn_effects_kernel, chief_rates_kernel

#: impulse axes by name (RTN order)
AXES = {"rtn": (0, 1, 2), "rt": (0, 1), "t": (1,), "n": (2,), "tn": (1, 2), "r": (0,)}


def check_axes(axes):
    """Tuple of allowed impulse axes from a name of :data:`AXES` or indices 0..2."""
    if isinstance(axes, str):
        if axes not in AXES:
            raise InvalidInputError(f"unknown impulse axes {axes!r}; choose one of {', '.join(AXES)}")
        return AXES[axes]
    ax = tuple(sorted(int(a) for a in axes))
    if not ax or len(set(ax)) != len(ax) or any(a < 0 or a > 2 for a in ax):
        raise InvalidInputError(f"impulse axes must be distinct indices of R, T, N (0..2), got {axes!r}")
    return ax


def _gamma(chiefs, which):
    return control_input_matrix(chiefs, model=which)


@dataclass(frozen=True)
class ImpulseResponse:
    """B(t) = Phi(t_f, t) Gamma(t) of one chief, window and model ([CD18] Eq. 19).

    | field    | meaning                                              | unit |
    |----------|------------------------------------------------------|------|
    | chief    | mean chief elements at the window start (6,)          | SI, rad |
    | window_s | length of the control window (t_f)                    | s    |
    | model    | a layer name of :data:`relorb.impulsive.layers.LAYERS` | -    |
    | axes     | impulse axes allowed (0 R, 1 T, 2 N); the others' columns of B are zero | - |
    """

    chief: np.ndarray
    window_s: float
    model: str = "j2-near-circular"
    axes: tuple = (0, 1, 2)

    def __post_init__(self):
        c = check_elements(self.chief, what="chief")
        if c.shape != (6,):
            raise InvalidInputError(f"chief must be one element vector (6,), got shape {c.shape}")
        w = float(self.window_s)
        if not np.isfinite(w) or w <= 0.0:
            raise InvalidInputError(f"window_s must be a positive number of seconds, got {self.window_s!r}")
        object.__setattr__(self, "chief", c)
        object.__setattr__(self, "window_s", w)
        object.__setattr__(self, "model", check_layer(self.model).name)
        object.__setattr__(self, "axes", check_axes(self.axes))

    @property
    def layer(self) -> Layer:
        """The model's :class:`~relorb.impulsive.layers.Layer`."""
        return check_layer(self.model)

    @property
    def stm_model(self):
        return self.layer.stm

    @property
    def kind(self):
        """ROE set (``relative.roe`` kind) the model's ROE belong to."""
        return self.layer.kind

    @property
    def n(self):
        return float(np.sqrt(MU_EARTH / self.chief[0] ** 3))

    @property
    def period_s(self):
        return 2.0 * np.pi / self.n

    def _t(self, t_s):
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise InvalidInputError("epochs t_s must be a finite 1-D array of seconds")
        return t

    def chief_at(self, t_s):
        """Mean chief elements (K, 6) at the epochs (secular J2 or Kepler flow): ``c + rates t`` with the
        chief validated and its rates computed once (the numbers of ``orbit.secular.propagate_mean_j2``)."""
        t = self._t(t_s)
        c, rates = self._kernel_chief()
        return c + rates * t[:, None]

    def angle(self, t_s):
        """Burn angle (rad, unwrapped): mean u = omega + M (near-circular) or true theta = omega + nu."""
        c = self.chief_at(t_s)
        if self.layer.angle == "mean":
            return c[:, 4] + c[:, 5]
        M = c[:, 5]
        nu = true_from_mean_kernel(M, float(self.chief[1]))
        return c[:, 4] + nu

    def gamma(self, t_s):
        """Control input matrices Gamma(t) (K, 6, 3), 1/(m/s)."""
        return _gamma(self.chief_at(t_s), self.layer.gamma)

    def _kernel_chief(self):
        """(chief validated for the layer's ROE set, its flow rates), computed once: the chief is
        checked as ``relative.control_input_matrix`` checks it (InvalidOrbitError for an equatorial
        chief, raised at the first :meth:`matrix` call as before)."""
        cached = self.__dict__.get("_kc")
        if cached is None:
            c = check_chief(self.chief, self.kind)
            cached = (c, chief_rates_kernel(c, self.layer.flow))
            object.__setattr__(self, "_kc", cached)
        return cached

    def full_j2(self):
        """The ``"j2"`` response (Eq. 5 + the Eq. 4 control matrix at any e) of the same chief and window,
        built once: the plans' J2 coupling is measured through it (``result.build_plan``)."""
        full = self.__dict__.get("_full_j2")
        if full is None:
            full = self if self.model == "j2" else ImpulseResponse(self.chief, self.window_s, "j2")
            object.__setattr__(self, "_full_j2", full)
        return full

    def qns_to_kind_final(self):
        """The Jacobian (6, 6) carrying quasi-nonsingular ROE (Eq. 4) to this model's ROE set at the chief
        of the window's end (secular J2 flow, as :meth:`full_j2` moves it), computed once."""
        jac = self.__dict__.get("_qns_to_kind")
        if jac is None:
            # relative.roe_jacobian_wrt_kind(cf, "quasi-nonsingular", kind) = inv(J_kind) @ J_qns with J_qns
            # the identity, from the validated chief (no checks again)
            c, rates = self.full_j2()._kernel_chief()
            jac = np.linalg.inv(qns_jacobian_kernel(c + rates * self.window_s, self.kind))
            object.__setattr__(self, "_qns_to_kind", jac)
        return jac.copy()

    def matrix(self, t_s):
        """B(t) = Phi(t_f, t) Gamma(t), (K, 6, 3) in 1/(m/s); t in [0, window_s].

        Evaluated by ``problem.burn_effects_kernel`` (the chief at ``c + rates t``, the layer's STM and
        control matrix, no per-call input checks: the chief is validated once), the same numbers as
        ``stm(chief_at(t), t_f - t) @ control_input_matrix(chief_at(t))``."""
        t = self._t(t_s)
        c, rates = self._kernel_chief()
        layer = self.layer
        B = burn_effects_kernel(c, t, self.window_s, layer, layer.stm, rates)
        if self.axes != (0, 1, 2):
            B[..., [j for j in range(3) if j not in self.axes]] = 0.0
        return B

    def angle_coordinate(self):
        """(alpha(t), t(alpha)) of the primer scans: the anomaly the layer's control matrix is written in
        (mean anomaly M for the ``"mean"``-angle layers, true anomaly nu, unwrapped, for the ``"true"``
        ones) as a function of t (s) and its inverse. Both flows move M linearly (``M0 + Mdot t``) with
        a constant e, so ``t(nu) = (M(E(nu)) - M0) / Mdot`` is closed form (Kepler's equation
        M = E - e sin E, no iteration). Returns two vectorised callables; alpha in rad."""
        c, rates = self._kernel_chief()
        M0, Mdot, e = float(c[5]), float(rates[5]), float(c[1])
        if self.layer.angle == "mean" or e == 0.0:
            return (lambda t: M0 + Mdot * np.asarray(t, dtype=float)), (
                lambda a: (np.asarray(a, dtype=float) - M0) / Mdot
            )

        def alpha(t):
            return true_from_mean_kernel(M0 + Mdot * np.asarray(t, dtype=float), e)

        def t_of(a):  # (e validated with the chief: the kernel, without per-call checks)
            return (mean_from_true_kernel(a, e) - M0) / Mdot

        return alpha, t_of

    def matrix_at_angle(self, alpha):
        """(B, t): B(t) (K, 6, 3) in 1/(m/s) at the epochs t = t(alpha) (s) of the anomalies ``alpha`` (rad,
        :meth:`angle_coordinate`). Same numbers as ``matrix(t)`` up to round-off, without solving
        Kepler's equation: the true anomaly the control matrix needs is ``alpha`` itself."""
        a = np.atleast_1d(np.asarray(alpha, dtype=float))
        _, t_of = self.angle_coordinate()
        t = np.clip(t_of(a), 0.0, self.window_s)
        c, rates = self._kernel_chief()
        layer = self.layer
        if layer.angle == "mean" or float(c[1]) == 0.0:
            return self.matrix(t), t
        # alpha is the chief's true anomaly at t (t = t(alpha) inverts Kepler's equation): no Kepler solve
        B = burn_effects_kernel(c, t, self.window_s, layer, layer.stm, rates, nu=a)
        if self.axes != (0, 1, 2):
            B[..., [j for j in range(3) if j not in self.axes]] = 0.0
        return B, t

    def angle_grid(self, per_orbit=360):
        """Epochs (s) uniform in the layer's anomaly (:meth:`angle_coordinate`), ``per_orbit`` points per
        revolution (>= 64 in all), the window ends included; returns ``(t_s, alpha_rad, step_rad)``.
        For an eccentric chief a uniform time grid sweeps (1 + e)^2 / eta^3 times more true anomaly per
        step at perigee (8.8 at e = 0.72) than on average; this grid sweeps the same angle everywhere."""
        alpha, t_of = self.angle_coordinate()
        a0, a1 = float(alpha(0.0)[()]), float(alpha(self.window_s)[()])
        k = max(64, int(np.ceil(per_orbit * (a1 - a0) / (2.0 * np.pi))) + 1)
        a = np.linspace(a0, a1, k)
        t = np.clip(t_of(a), 0.0, self.window_s)
        t[0], t[-1] = 0.0, self.window_s
        return t, a, (a1 - a0) / (k - 1)

    def stm_full(self):
        """Phi(t_f, 0) of the model (6, 6)."""
        return stm(self.chief, self.window_s, model=self.stm_model)


def gamma_from_dynamics(chief, kind="quasi-nonsingular", rel_step=3e-6):
    """Control input matrix (..., 6, 3) of [CD18] Eq. 7 from the two-body dynamics alone.

    An impulse ``dv`` (RTN of the chief) is added to the chief's Cartesian velocity, the new
    osculating elements are converted back and the exact ROE (``relative.roe_from_elements``,
    set ``kind``) of the kicked orbit with respect to the chief are differenced (central, step
    ``rel_step`` times the orbital speed). This is d roe / d alpha * G(alpha) of Eq. 7 without
    writing either factor, i.e. the judge for Eqs. 10 and 13. Units 1/(m/s).
    """
    c = check_elements(chief, what="chief")
    x = state_elements_to_cartesian(c)
    R = rtn_matrix(x)  # rows R, T, N in ECI
    h = rel_step * np.linalg.norm(x[..., 3:], axis=-1)  # (...,)
    cols = []
    for j in range(3):
        dv_eci = R[..., j, :] * h[..., None]
        xp = x.copy()
        xm = x.copy()
        xp[..., 3:] += dv_eci
        xm[..., 3:] -= dv_eci
        rp = roe_from_elements(c, state_cartesian_to_elements(xp), kind)
        rm = roe_from_elements(c, state_cartesian_to_elements(xm), kind)
        cols.append((rp - rm) / (2.0 * h[..., None]))
    return np.stack(cols, axis=-1)

"""A formation reconfiguration and its pre-compensation (Sec. III, [CD18] Eq. 15).

A :class:`Reconfiguration` is what the control layer is given: the chief's mean elements at the
start of the window, the initial and target ROE, the window and the dynamics model of the
control layer. Its :attr:`Reconfiguration.droe` is the pre-compensated change of Eq. 15,

    droe = roe_f - Phi(t_f, t_0) roe_0,

with the J2 STM (Eq. 5) for the near-circular J2 model and the Keplerian STM (Eq. 12) for the
unperturbed eccentric model.

| quantity      | unit                                                       |
|---------------|------------------------------------------------------------|
| chief         | ``[a_m, e, i_rad, raan_rad, argp_rad, M_rad]`` mean, SI    |
| roe0, roef    | - (dimensionless ROE ``[da, dlambda, dex, dey, dix, diy]``)|
| window_s      | s                                                          |
| ``*_m``       | metres: chief ``a`` times the ROE                          |

The ROE set is the one the model works in: quasi-nonsingular (Eq. 4) for the near-circular
models, "eccentric" (Eq. 4 with the modified mean longitude of Eq. 11) for the eccentric model.

Window. Scenario files give the window in orbits (the paper's ``Delta u = N orbits``). For the
near-circular J2 model this is N revolutions of the mean argument of latitude, converted to
seconds with Eq. 9 (``tau = 2 pi N / (n + kappa (eta P + Q))``); for the Keplerian eccentric
model N revolutions of the mean anomaly (``tau = 2 pi N / n``). Measured paper discrepancy: the
paper's pre-compensated dlambda of Tests 1-3 (1907.4 m, 16263.3 m, 1884 m) is what a Keplerian
drift ``-1.5 n tau da`` gives with the Eq. 9 tau (1907.4 m for Test 1), not the J2 STM of
Eq. 5 it says it uses (1917.2 m for Test 1: the extra ``-7/2 kappa E P tau da`` term);
``tests/test_against_paper.py`` records both. The paper's Tests 3 and 5 also end their window at
an absolute argument of latitude of 2 pi N (see :meth:`Reconfiguration.window_until_latitude`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..constants import MU_EARTH, R_EARTH
from ..errors import InvalidInputError, InvalidOrbitError, ScenarioError
from ..orbit.elements import check_elements, mean_motion
from ..orbit.kepler import mean_from_true, true_from_mean_kernel
from ..orbit.secular import secular_rates_j2, secular_rates_j2_kernel
from ..relative import mean_argument_of_latitude_rate, roe_jacobian_wrt_kind, stm, tau_from_delta_u
from ..relative.control import gamma_elements_kernel
from ..relative.roe import check_chief, qns_jacobian_kernel
from ..relative.stm import check_stm_model, stm_apply_kernel, stm_elements_kernel, stm_kernel
from ..scenarios import ScenarioFile, load_scenario
from .layers import LAYERS, ROW_SETS, SCENARIO_MODELS, Layer, check_layer

#: Largest chief eccentricity a near-circular model (Eqs. 8-10) accepts. Eq. 10 is Eq. 13 at e = 0 and
#: its error is O(e): measured 3e-3 relative at e = 1e-3 and 0.3 at e = 0.1 against impulse finite
#: differences (tests/relative/test_control.py); a Test 1 chief at e = 0.5 flown with a near-circular plan
#: missed a*dlambda by 863 m.
NEAR_CIRCULAR_MAX_E = 0.01

#: Scenario key of a window that ends when the chief's argument of latitude reaches 2 pi N (absolute,
#: from u = 0; mean u for the near-circular model, true for the eccentric one): ``N`` orbits.
WINDOW_UNTIL_U_KEY = "reconfiguration.window_until_u_orbits"

#: Longest control window accepted (orbits); longer reconfigurations go through the guidance layer.
MAX_WINDOW_ORBITS = 1000


def check_near_circular(chief, model_or_layer):
    """Refuse a near-circular model (or layer) for a chief with e > :data:`NEAR_CIRCULAR_MAX_E`."""
    if (
        check_layer(model_or_layer).near_circular
        and float(np.max(np.asarray(chief)[..., 1])) > NEAR_CIRCULAR_MAX_E
    ):
        raise InvalidOrbitError(
            f"the {model_or_layer} model assumes a near-circular chief (e <= {NEAR_CIRCULAR_MAX_E}), got "
            f'e = {float(np.max(np.asarray(chief)[..., 1])):.4g}; use model = "kepler-eccentric"'
        )


def chief_at(chief, t_s, layer):
    """Mean chief elements at ``t_s`` seconds after ``chief`` under the layer's chief flow.

    ``chief`` (6,) and ``t_s`` of any shape -> (..., 6). Secular J2 (``orbit.secular``) for the
    near-circular layers, Keplerian (``M += n t``) for the eccentric one. Angles are not wrapped.
    """
    spec = check_layer(layer)
    return chief_at_kernel(check_elements(chief, what="chief"), np.asarray(t_s, dtype=float), spec.flow)


def chief_rates_kernel(c, flow):
    """Rates (..., 6) of the mean elements along the chief flow ``"j2"`` or ``"kepler"``; ``c`` validated.

    One chief (6,) is computed with Python floats (``orbit.secular.secular_rates_j2_kernel``).

    Kernel: inputs not checked (the caller validates them).
    """
    if c.shape != (6,):
        if flow == "j2":
            return secular_rates_j2(c)
        rates = np.zeros(c.shape)
        rates[..., 5] = mean_motion(c[..., 0])
        return rates
    if flow == "j2":
        return secular_rates_j2_kernel(float(c[0]), float(c[1]), float(c[2]))
    rates = np.zeros(6)
    rates[5] = math.sqrt(MU_EARTH / float(c[0]) ** 3)
    return rates


def chief_at_kernel(c, t, flow, rates=None):
    """:func:`chief_at` without the input checks: ``c + rates t`` (the flow of
    ``orbit.secular.propagate_mean_j2``).

    Kernel: inputs not checked (the caller validates them).
    """
    return c + (chief_rates_kernel(c, flow) if rates is None else rates) * t[..., None]


def _effects(c, t, window_s, gamma_model, stm_model, rates, nu=None):
    """``Phi(t_f, t) Gamma(t)`` (k, 6, 3) at the chief ``c + rates t`` (validated (6,) chief, t (k,)).

    The STMs (Eqs. 5, 8, 12) are the identity but for a few entries: their product is applied as row
    operations on Gamma (``relative.stm.stm_apply_kernel``), without the (k, 6, 6) matrices (B in every hot
    loop of the impulsive layer). ``nu``: the burns' true anomalies if the caller has them (see
    :func:`_gamma_of_burns`)."""
    ck = c + rates * t[:, None]
    G = _gamma_of_burns(c, ck, gamma_model, nu)
    if gamma_model == "quasi-nonsingular":
        return stm_apply_kernel(ck[:, 0], ck[:, 1], ck[:, 2], ck[:, 4], window_s - t, stm_model, G)
    # a, e, i have zero rates in both chief flows (ck[:, :3] equals c[:3] bit for bit): scalars
    return stm_apply_kernel(c[0], c[1], c[2], ck[:, 4], window_s - t, stm_model, G)


def _effect_factors(c, t, window_s, gamma_model, stm_model, rates):
    """The two factors of :func:`_effects`: ``Phi(t_f, t)`` (k, 6, 6) and ``Gamma(t)`` (k, 6, 3)."""
    ck = c + rates * t[:, None]
    G = _gamma_of_burns(c, ck, gamma_model)
    if gamma_model == "quasi-nonsingular":
        return stm_kernel(ck, window_s - t, stm_model), G
    return stm_elements_kernel(c[0], c[1], c[2], ck[:, 4], window_s - t, stm_model), G


def burn_effects(chief, t_s, window_s, layer, stm_model=None):
    """Effect on the final ROE of a unit impulse at each epoch: ``B(t) = Phi(t_f, t) Gamma(t)``.

    [CD18] Eq. 3 / 19, built from ``relative.stm`` and ``relative.control_input_matrix`` of the
    chief at the burn (:func:`chief_at`). ``t_s`` (k,) s from the window start; returns (k, 6, 3)
    in 1/(m/s) (dimensionless ROE per m/s, RTN columns). ``stm_model`` overrides the layer's STM
    (e.g. ``"j2"`` for the coupling of :func:`coupling_effects`). The chief is validated once here;
    the relative-layer kernels are called unchecked.
    """
    spec = check_layer(layer)
    model = check_stm_model(stm_model or spec.stm)
    return burn_effects_kernel(check_chief(chief, spec.kind), t_s, window_s, spec, model)


def burn_effects_kernel(c, t_s, window_s, spec, stm_model, rates_j2=None, nu=None):
    """:func:`burn_effects` for a validated chief, a layer description and a checked STM model.

    ``rates_j2``: the chief's ``chief_rates_kernel(c, "j2")`` if already computed (used for a J2 flow).
    ``nu``: the true anomalies (rad) of the chief at ``t_s`` if the caller has them (Eq. 13's layers).

    Kernel: inputs not checked (the caller validates them).
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    rates = rates_j2 if rates_j2 is not None and spec.flow == "j2" else chief_rates_kernel(c, spec.flow)
    return _effects(c, t, window_s, spec.gamma, stm_model, rates, nu)


def burn_factors_kernel(c, t_s, window_s, spec, stm_model, rates_j2=None):
    """The factors ``(Phi, Gamma)`` of :func:`burn_effects_kernel` (their product is ``B``).

    Kernel: inputs not checked (the caller validates them).
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    rates = rates_j2 if rates_j2 is not None and spec.flow == "j2" else chief_rates_kernel(c, spec.flow)
    return _effect_factors(c, t, window_s, spec.gamma, stm_model, rates)


def j2_stm_in_kind(chief, tau_s, kind, chief_f=None):
    """The J2 STM of Eq. 5 carried to the ROE set ``kind`` (``J_f^-1 Phi J_0``, ``relative.roe``)."""
    if kind == "quasi-nonsingular":
        return stm(chief, tau_s, "j2")
    phi = stm(chief, tau_s, "j2")
    cf = chief if chief_f is None else chief_f
    j0 = roe_jacobian_wrt_kind(chief, kind, "quasi-nonsingular")
    jf = roe_jacobian_wrt_kind(cf, kind, "quasi-nonsingular")
    return np.linalg.solve(jf, phi @ j0)


def coupling_effects(chief, t_s, window_s, layer):
    """``B(t)`` of the burns through the full J2 STM (Eq. 5) in the layer's ROE set: (k, 6, 3).

    This is what the plan's "coupling" is measured with: the in-plane/out-of-plane coupling that
    Eq. 8 / 12 neglect, and for the eccentric layer all of J2. The chief moves with secular J2 here
    (the real chief), whatever the layer assumes.
    """
    spec = check_layer(layer)
    return coupling_effects_kernel(check_chief(chief, spec.kind), t_s, window_s, spec)


def coupling_effects_kernel(chief, t_s, window_s, spec, rates_j2=None, factors=None):
    """:func:`coupling_effects` for a validated chief and a layer description (``rates_j2`` as in
    :func:`burn_effects_kernel`).

    ``factors``: ``(Phi, Gamma)`` of the layer's own model at the same burns (``burn_factors_kernel``), if
    already built. For the near-circular layers the coupling's chief (secular J2) and Gamma (Eq. 10) are
    the layer's, so Gamma is reused (Eq. 5 is applied to it as row operations, as :func:`_effects` does:
    the coupling built afresh, bit for bit).

    Kernel: inputs not checked (the caller validates them).
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    rates = chief_rates_kernel(chief, "j2") if rates_j2 is None else rates_j2
    if spec.kind == "quasi-nonsingular":
        if factors is None:
            return _effects(chief, t, window_s, spec.gamma, "j2", rates)
        # Gamma reused; Eq. 5 applied to it as _effects does (row operations, relative.stm.stm_apply_kernel),
        # so the coupling is the one built afresh bit for bit
        ck = chief + rates * t[:, None]
        G = np.array(factors[1], dtype=float)  # a copy: stm_apply_kernel overwrites it
        return stm_apply_kernel(chief[0], chief[1], chief[2], ck[:, 4], window_s - t, "j2", G)
    # the real (J2) chief, whatever the layer; Phi_J2 carried to the layer's set as j2_stm_in_kind
    #  does (J_f^-1 Phi J_0 with J = qns_jacobian_kernel, the Jacobian of the set w.r.t. Eq. 4), for all burns
    # at once
    ck = chief + rates * t[:, None]
    cf = chief + rates * window_s
    phi = stm_elements_kernel(chief[0], chief[1], chief[2], ck[:, 4], window_s - t, "j2")
    phi = np.linalg.solve(qns_jacobian_kernel(cf, spec.kind), phi @ qns_jacobian_kernel(ck, spec.kind))
    return phi @ _gamma_of_burns(chief, ck, spec.gamma)


def _gamma_of_burns(c, ck, gamma_model, nu=None):
    """The control matrix Gamma (k, 6, 3) of ``gamma_model`` for the chiefs ``ck`` (k, 6) of ONE validated
    chief ``c`` (6,) along its flow (a, e, i constant, taken from ``c`` as scalars): Eq. 10 at u = argp + M,
    or Eq. 13 at the true anomaly (Kepler's equation by the one-e kernel; ``nu``, the burns' true
    anomalies, if the caller has them: the primer scans work in nu and skip the solve) and, for
    ``"quasi-nonsingular"``, carried to the Eq. 4 set by the Jacobian kernel of Eq. 11 (the public
    ``relative.control.control_input_matrix_kernel`` inverts the identity Jacobian of Eq. 4 and checks the
    chief again): the same numbers."""
    w = ck[:, 4]
    if gamma_model == "near-circular":
        return gamma_elements_kernel(c[0], c[1], c[2], w, w + ck[:, 5], gamma_model)
    if nu is None:
        nu = true_from_mean_kernel(ck[:, 5], c[1])
    G = gamma_elements_kernel(c[0], c[1], c[2], w, w + nu, gamma_model)
    if gamma_model == "quasi-nonsingular":
        G = qns_jacobian_kernel(ck, "eccentric") @ G
    return G


@dataclass(frozen=True, eq=False)
class Reconfiguration:
    """A reconfiguration of the control layer ([CD18] Sec. III).

    | field      | meaning                                                         | unit |
    |------------|-----------------------------------------------------------------|------|
    | chief      | mean chief elements at the window start ``[a, e, i, raan, argp, M]`` | m, rad |
    | roe0, roef | initial and target mean ROE (dimensionless)                     | -    |
    | window_s   | length of the control window                                    | s    |
    | model      | ``"j2-near-circular"`` or ``"kepler-eccentric"``                | -    |
    | burn_k | the k_i of Eqs. 31 / 42 (burn opportunities counted from 0 at the window start), or None | - |
    | control    | ``"all"``, ``"in-plane"`` or ``"out-of-plane"``                 | -    |
    | name       | scenario name (None when built in code)                         | -    |
    """

    chief: np.ndarray
    roe0: np.ndarray
    roef: np.ndarray
    window_s: float
    model: str = "j2-near-circular"
    burn_k: tuple[int, ...] | None = None
    control: str = "all"
    name: str | None = None

    def __post_init__(self):
        if self.model not in SCENARIO_MODELS:
            raise InvalidInputError(
                f"unknown model {self.model!r}; choose one of {', '.join(SCENARIO_MODELS)}"
            )
        chief = check_chief(
            np.asarray(self.chief, dtype=float), LAYERS[self.model].kind
        )  # equatorial -> InvalidOrbitError
        if chief.shape != (6,):
            raise InvalidInputError(f"chief must be one element vector of 6 entries, got shape {chief.shape}")
        check_near_circular(chief, self.model)
        object.__setattr__(self, "chief", chief)
        for key in ("roe0", "roef"):
            v = np.asarray(getattr(self, key), dtype=float)
            if v.shape != (6,) or not np.all(np.isfinite(v)):
                raise InvalidInputError(
                    f"{key} must be 6 finite dimensionless ROE [da, dlambda, dex, dey, dix, diy], got {v}"
                )
            object.__setattr__(self, key, v)
        w = float(self.window_s)
        if not np.isfinite(w) or w <= 0.0:
            raise InvalidInputError(f"window_s must be a positive number of seconds, got {self.window_s}")
        orbits = w * float(np.sqrt(MU_EARTH / chief[0] ** 3)) / (2.0 * np.pi)
        if orbits > MAX_WINDOW_ORBITS:
            raise InvalidInputError(
                f"a control window of {orbits:.3g} orbits is longer than {MAX_WINDOW_ORBITS} orbits: the "
                "control layer is for short windows; split a long reconfiguration with the guidance layer "
                "(impulsive.closed_form.guidance, Eqs. 16-17)"
            )
        object.__setattr__(self, "window_s", w)
        if self.burn_k is not None:
            k = tuple(int(x) for x in self.burn_k)
            if len(k) != 3 or len(set(k)) != 3 or min(k) < 0:
                raise InvalidInputError(
                    f"burn_k must be three distinct non-negative integers, got {self.burn_k}"
                )
            object.__setattr__(self, "burn_k", tuple(sorted(k)))
        if self.control not in ROW_SETS:
            raise InvalidInputError(f"control must be one of {', '.join(ROW_SETS)}, got {self.control!r}")

    # ---------------------------------------------------------------- derived quantities
    @property
    def a_m(self) -> float:
        return float(self.chief[0])

    @property
    def layer(self) -> Layer:
        """The model's :class:`~relorb.impulsive.layers.Layer` record."""
        return LAYERS[self.model]

    @property
    def kind(self) -> str:
        """ROE set of the model (``relative.roe.KINDS``)."""
        return self.layer.kind

    @property
    def precompensation_stm(self) -> np.ndarray:
        """Phi(t_f, t_0) of Eq. 15: J2 (Eq. 5) for the near-circular model, Keplerian (Eq. 12) otherwise."""
        # (chief and window were validated at construction)
        return stm_kernel(self.chief, self.window_s, self.layer.precompensation_stm)

    def _memo(self, name, compute):
        """``compute()`` once per state of the (frozen) fields it depends on: the value is kept with the
        bytes of chief, roe0, roef and window_s it was computed from (an array changed in place is seen)
        and a copy returned, so the planners may ask for the targets as often as they like."""
        key = (self.chief.tobytes(), self.roe0.tobytes(), self.roef.tobytes(), self.window_s, self.model)
        memo = self.__dict__.setdefault("_memo_cache", {})
        hit = memo.get(name)
        if hit is None or hit[0] != key:
            hit = (key, np.asarray(compute(), dtype=float))
            memo[name] = hit
        return hit[1].copy()

    @property
    def droe(self) -> np.ndarray:
        """Pre-compensated change of Eq. 15: ``roe_f - Phi(t_f, t_0) roe_0`` (dimensionless)."""
        return self._memo("droe", lambda: self.roef - self.precompensation_stm @ self.roe0)

    @property
    def droe_m(self) -> np.ndarray:
        return self.a_m * self.droe

    @property
    def droe_j2(self) -> np.ndarray:
        """``roe_f - Phi_J2(t_f, t_0) roe_0`` with the full J2 STM in the model's ROE set (for the
        coupling)."""
        return self._memo("droe_j2", self._droe_j2)

    def _droe_j2(self):
        if (
            self.kind == "quasi-nonsingular"
        ):  # Phi_J2 in its own set (the chief was validated at construction)
            return self.roef - stm_kernel(self.chief, self.window_s, "j2") @ self.roe0
        cf = chief_at(self.chief, self.window_s, "j2-near-circular")
        return self.roef - j2_stm_in_kind(self.chief, self.window_s, self.kind, cf) @ self.roe0

    def _targets(self):
        """``(droe, droe_j2)`` at once: for the near-circular J2 model both are ``roe_f - Phi_J2 roe_0`` in
        the same set, so the STM is built once (the two properties build it each)."""
        if self.layer.precompensation_stm == "j2" and self.kind == "quasi-nonsingular":
            d = self.droe
            return d, d
        return self.droe, self.droe_j2

    @property
    def controlled(self) -> tuple[int, ...]:
        return ROW_SETS[self.control]

    def with_(self, **changes) -> Reconfiguration:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    # ---------------------------------------------------------------- construction
    @staticmethod
    def window_from_orbits(chief, orbits, model) -> float:
        """Seconds of a window of ``orbits`` revolutions: Eq. 9 for the J2 model, ``2 pi N / n`` otherwise."""
        if check_layer(model).precompensation_stm == "j2":
            return float(tau_from_delta_u(np.asarray(chief, dtype=float), 2.0 * np.pi * orbits))
        return float(2.0 * np.pi * orbits / mean_motion(float(np.asarray(chief)[0])))

    @staticmethod
    def window_until_latitude(chief, orbits, model) -> float:
        """Seconds until the chief's argument of latitude reaches ``2 pi orbits`` (absolute, from u = 0).

        The convention the paper's numbers follow (measured): Test 3 (u_0 = 30 deg) and Test 5
        (omega = 88 deg) pre-compensate over a window that *ends* at u = 2 pi N (mean argument of
        latitude for the J2 model, true for the eccentric one), i.e. lasts N orbits minus u_0:
        that reproduces Eq. 57 (1884 m, 40.4 m, 119.8 m) and Eq. 63 (4435.4 m), which a window of
        N full orbits does not (1917.2 m; 4458.4 m). Tests 1, 2, 4, 6, 7 start at u = 0, where the
        two agree. Scenario files say it with ``window_until_u_orbits = N`` (``window_orbits`` stays a
        duration).
        """
        c = check_elements(chief, what="chief")
        if check_layer(model).angle == "mean":
            return float((2.0 * np.pi * orbits - (c[4] + c[5])) / mean_argument_of_latitude_rate(c))
        Mf = mean_from_true(2.0 * np.pi * orbits - c[4], c[1])
        return float((Mf - c[5]) / mean_motion(c[0]))

    @classmethod
    def from_metres(cls, chief, roe0_m, roef_m, window_orbits, model="j2-near-circular", **kw):
        """Build from ``a * ROE`` in metres and a window in orbits (the scenario-file form)."""
        chief = check_elements(chief, what="chief")
        a = float(chief[0])
        window_s = cls.window_from_orbits(chief, window_orbits, model)
        return cls(
            chief,
            np.asarray(roe0_m, dtype=float) / a,
            np.asarray(roef_m, dtype=float) / a,
            window_s,
            model,
            **kw,
        )

    @classmethod
    def from_scenario(cls, scenario) -> Reconfiguration:
        """Build from a :class:`~relorb.scenarios.ScenarioFile` (or a bundled name / path).

        Keys (see ``scenarios/chernick2018-test1.toml``): ``[chief] a_km, e, i_deg, raan_deg, argp_deg,
        M_deg``; ``[reconfiguration] roe0_m, roef_m (6 each, a*ROE in m), window_orbits (> 0), window_s
        or window_until_u_orbits (the window ends at u = 2 pi N, :meth:`window_until_latitude`), model,
        burn_k (optional, 3 integers), control (optional)``. Raises ScenarioError
        naming the file and key, InvalidOrbitError for an equatorial or unbound chief.
        """
        sf = scenario if isinstance(scenario, ScenarioFile) else load_scenario(scenario)
        src = sf.source
        deg = np.pi / 180.0
        chief = np.array(
            [
                sf.require("chief.a_km") * 1e3,
                sf.require("chief.e"),
                sf.require("chief.i_deg") * deg,
                sf.require("chief.raan_deg") * deg,
                sf.require("chief.argp_deg") * deg,
                sf.require("chief.M_deg") * deg,
            ]
        )
        try:
            chief = check_elements(chief, what=f"{src}: [chief]", min_perigee_m=R_EARTH)
        except InvalidOrbitError as exc:
            raise InvalidOrbitError(f"{exc}. Fix the [chief] table of {src}.") from None
        model = sf.get("reconfiguration.model", str, "j2-near-circular")
        if model not in SCENARIO_MODELS:
            raise ScenarioError(
                f"{src}: key 'reconfiguration.model' must be one of {', '.join(SCENARIO_MODELS)}, "
                f"got {model!r}"
            )
        roe0_m = sf.vector("reconfiguration.roe0_m", 6)
        roef_m = sf.vector("reconfiguration.roef_m", 6)
        orbits = sf.get("reconfiguration.window_orbits", float)
        seconds = sf.get("reconfiguration.window_s", float)
        # issue 13: a window that ends at an absolute argument of latitude u = 2 pi N ([CD18] Tests 3, 5)
        until_u = sf.get(WINDOW_UNTIL_U_KEY, float)
        given = [
            k
            for k, v in (
                ("window_orbits", orbits),
                ("window_s", seconds),
                (WINDOW_UNTIL_U_KEY.split(".")[1], until_u),
            )
            if v is not None
        ]
        if len(given) != 1:
            raise ScenarioError(
                f"{src}: give exactly one of 'reconfiguration.window_orbits', 'reconfiguration.window_s' and "
                f"'{WINDOW_UNTIL_U_KEY}'" + (f" (got {', '.join(given)})" if given else "")
            )
        if (orbits if orbits is not None else seconds if seconds is not None else until_u) <= 0.0:
            raise ScenarioError(
                f"{src}: the window must be positive, got {given[0]} = "
                f"{orbits if orbits is not None else seconds if seconds is not None else until_u}"
            )
        burn_k = sf.get("reconfiguration.burn_k", list)
        if burn_k is not None:
            if (
                len(burn_k) != 3
                or any(isinstance(k, bool) or not isinstance(k, int) for k in burn_k)
                or len(set(burn_k)) != 3
                or min(burn_k) < 0
            ):
                raise ScenarioError(
                    f"{src}: key 'reconfiguration.burn_k' must be three distinct "
                    f"non-negative integers (the k_i of Eq. 31 / 42), got {burn_k!r}"
                )
            burn_k = tuple(burn_k)
        control = sf.get("reconfiguration.control", str, "all")
        if control not in ROW_SETS:
            raise ScenarioError(
                f"{src}: key 'reconfiguration.control' must be one of {', '.join(ROW_SETS)}, got {control!r}"
            )
        kind = LAYERS[model].kind
        try:
            check_chief(chief, kind, what=f"{src}: [chief]")
        except InvalidOrbitError as exc:
            raise InvalidOrbitError(f"{exc} (scenario {src})") from None
        a = float(chief[0])
        if until_u is not None:
            window_s = cls.window_until_latitude(chief, until_u, model)
            if not window_s > 0.0:
                raise ScenarioError(
                    f"{src}: key '{WINDOW_UNTIL_U_KEY}' = {until_u:g}: the chief is already past u = 2 pi x "
                    f"{until_u:g} at the window start; give a larger number of orbits"
                )
        else:
            window_s = seconds if seconds is not None else cls.window_from_orbits(chief, orbits, model)
        return cls(chief, roe0_m / a, roef_m / a, window_s, model, burn_k, control, sf.name)


def sweep_reconfigurations(scenario):
    """The reconfigurations of a scenario's ``[sweep]`` table (Tests 3 and 6 of [CD18]).

    ``[sweep] key = "reconfiguration.roef_m[0]"`` and ``values_m = [...]``: one
    :class:`Reconfiguration` per value, with ``roef_m[index]`` replaced by it. Returns a list of
    ``(value_m, Reconfiguration)``; ScenarioError if the table is missing or malformed.
    """
    sf = scenario if isinstance(scenario, ScenarioFile) else load_scenario(scenario)
    key = sf.require("sweep.key", str)
    values = sf.vector("sweep.values_m")
    prefix = "reconfiguration.roef_m["
    if not (key.startswith(prefix) and key.endswith("]") and key[len(prefix) : -1].isdigit()):
        raise ScenarioError(
            f"{sf.source}: 'sweep.key' must look like 'reconfiguration.roef_m[0]', got {key!r}"
        )
    idx = int(key[len(prefix) : -1])
    if idx > 5:
        raise ScenarioError(f"{sf.source}: 'sweep.key' index must be 0..5, got {idx}")
    base = Reconfiguration.from_scenario(sf)
    out = []
    for v in values:
        roef = base.roef.copy()
        roef[idx] = v / base.a_m
        out.append((float(v), base.with_(roef=roef)))
    return out

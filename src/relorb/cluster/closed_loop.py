"""Closed-loop cluster guidance under errors ([MMG14] Section IV.C and VI.B; Eqs. 39-42, 66, 67).

The guidance law of the TPBVP (the cluster solver (:mod:`relorb.cluster.continuation`,
:mod:`relorb.cluster.newton`)) is a function of time, ``u(t; Y(t_i), t_f)`` (Eq. 38). Flown open loop in
a richer *truth* model with thrust errors it misses the terminal constraints (Eqs. 19, 20). The closed
loop re-solves the TPBVP every ``replan_s`` on the design model from a *measured* state ``Y_hat(tau) =
Y(tau) + v`` over the remaining horizon ``[tau, t_f]`` (Eqs. 39-42) and flies the on-off controls of the
latest plan.

What is flown (one module at a time, one compiled heyoka integrator of 21 states):

* the **truth** state ``[r, v, m]`` of the module, under the :class:`TruthModel` (default
  :class:`GeopotentialMsisTruth`: EGM2008 10 x 10 + NRLMSISE-00 drag in a co-rotating
  atmosphere), with the thrust actually produced (Eq. 66, below);
* the **plan**: the design-model state and costates (Eqs. 15, 25) of the latest TPBVP solution,
  started at the re-plan time from the measured state and the solution's costates. Its on-off
  laws (Eqs. 31, 33, exact: heyoka terminal events at every sign change of ``S_sigma``,
  ``S_gamma``) and its steering ``-lambda_v / |lambda_v|`` (Eqs. 27-29) are the commands: a
  function of time, as the paper's Eq. 38, independent of the truth state.

Thrust errors (Eq. 66): ``T_k(t) = sigma_k(t) (T_n + eps_Tk)``: each thruster of module k produces
``T_n + eps_Tk`` while it fires (``eps_Tk ~ N(0, 0.010 N)``, constant over the maneuver). We read
Eq. 66's ``T_n sigma_k + eps_Tk`` as an error of the magnitude of a *firing* thruster (an off
thruster produces nothing). Every level of Table 1 (``T_k, C_k, D_k``) scales by
``f_k = (T_n + eps_Tk) / T_n``, so the mass flow is the one of the thrust actually produced at the
same Isp (Eq. 13 with the actual levels); the disposal pair (Mode IV) still cancels its force.

Re-planning (Eq. 42): at ``tau_j = j * replan_s`` (j >= 1, ``tau_j < t_f - min_horizon_s``) the
problem is re-posed from ``Y_hat(tau_j)`` with ``t_f - tau_j`` (the disposal weight of the cost,
``w_g(t) = 1 - eps (1 - t / t_f)``, is kept in absolute time: the re-posed problem gets
``eps' = eps (t_f - tau) / t_f``, which is the same function of absolute time) and solved at
``replan_q`` from the plan's costates propagated to ``tau_j`` (warm start) by :func:`replan`: first a
reachability check (:func:`replan_reachability`: coasting miss of Eq. 19 against the least-energy
double-integrator bound with the design thrust; an unreachable target is not given to Newton), then a
q ladder (``replan_q_start`` then ``replan_q``) of :func:`replan_newton` steps (line search on plain
residuals, chord steps, Taylor tolerance ``REPLAN_INT_TOL``), a second ladder from ``replan_q_retry``
(10 -> 100 -> q) if it fails, a homotopy in the initial state if that fails too. A re-plan that does
not converge or is skipped (the message is recorded) keeps the previous plan. Open
loop: the nominal plan is flown from t_i to t_f with the same thrust errors; measurements are not
used.

Metrics (Eq. 67, indices as Eq. 19: ``Delta t_1k``, ``R(Delta Omega_1k)``; see docs/corrections.md):
``delta_r_m = max_k |r_k(t_f) - r_k^target|``, ``delta_v_mps``, ``delta_m_kg = max_k |m_k - m_1|``.

Units: SI at the interface (m, m/s, kg, s, N); canonical units of the nominal problem inside the
integrator (:class:`~relorb.cluster.model.Scaling`).

| symbol          | meaning                                   | unit  |
|-----------------|-------------------------------------------|-------|
| replan_s        | re-planning interval                      | s     |
| eps_T_N         | thrust error of each module (Eq. 66)      | N     |
| sigma_r/v/m     | measurement noise (Eq. 41)                | m, m/s, kg |
| delta_r/v/m     | Eq. 67, largest over k = 2..N             | m, m/s, kg |
"""

from __future__ import annotations

import datetime as _dt
import math
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

# --- every import from the cluster solver sits here (tpbvp is being split on another branch) ---
from ..constants import MU_EARTH, OMEGA_EARTH, R_EARTH
from ..dynamics.forces import constant_density_drag, geopotential_acceleration
from ..errors import ConvergenceError, InvalidInputError
from ..output import progress
from .continuation import TPBVPSolution
from .hamiltonian import (
    costate_rhs,
    optimal_direction,
    relative_target,
    semi_major_axis,
    smoothed_throttle,
    state_rhs,
    switching_functions,
    terminal_metrics,
)
from .newton import NewtonResult, backtrack, newton_step
from .problem import N_PAR, ClusterProblem, module_params_canonical, params_from_pars
from .shooting import INTEGRATOR_TOL, propagate_modules, shooting_residual

# -------------------------------------------------------------------------------------------------
# truth models (pluggable)
# -------------------------------------------------------------------------------------------------


class TruthModel:
    """Interface of a truth model: the non-thrust acceleration of one module as heyoka
    expressions. Subclasses are frozen dataclasses (hashable: ``cache_key`` selects the compiled
    integrator) and implement :meth:`acceleration` and :meth:`to_json`.

    ``acceleration(r, v, m, t)`` gets SI expressions (position [m], velocity [m/s] in the ECI
    frame of the scenario, mass [kg], time since the maneuver start [s]) and returns the
    acceleration [m/s^2] (gravity + drag + anything else but thrust)."""

    name = "truth"

    @property
    def cache_key(self):
        return (type(self).__name__, self)

    def acceleration(self, r, v, m, t):  # pragma: no cover - interface
        raise NotImplementedError

    def to_json(self) -> dict:  # pragma: no cover - interface
        raise NotImplementedError


def earth_rotation_angle(epoch_utc: _dt.datetime) -> float:
    """Earth rotation angle [rad] at a UTC epoch, IERS 2010 Eq. 5.15 with UT1 = UTC (|dUT1| < 0.9 s,
    < 6.6e-5 rad: irrelevant for a geopotential of degree 10)."""
    jd = epoch_utc.timestamp() / 86400.0 + 2440587.5
    frac = 0.7790572732640 + 1.00273781191135448 * (jd - 2451545.0)
    return 2.0 * math.pi * (frac % 1.0)


def space_weather(epoch_utc: _dt.datetime):
    """NRLMSISE-00 indices at the epoch from heyoka's ``sw_data`` (CelesTrak table):
    ``(f107 of the day before, f107a (81-day centred), Ap daily average)`` [sfu, sfu, -].
    Raises :class:`InvalidInputError` if the epoch is outside the table."""
    import heyoka as hy

    tab = hy.sw_data().table
    mjd = float(math.floor(epoch_utc.timestamp() / 86400.0 + 40587.0))
    i = int(np.searchsorted(tab["mjd"], mjd))
    if i < 1 or i >= len(tab) or tab["mjd"][i] != mjd or tab["mjd"][i - 1] != mjd - 1:
        raise InvalidInputError(
            f"epoch {epoch_utc.isoformat()} is outside heyoka's space-weather table "
            f"(MJD {tab['mjd'][0]:.0f}..{tab['mjd'][-1]:.0f}); choose an epoch inside it"
        )
    row, prev = tab[i], tab[i - 1]
    return float(prev["f107"]), float(row["f107a_center81"]), float(row["Ap_avg"])


def _parse_epoch(epoch: str) -> _dt.datetime:
    try:
        e = _dt.datetime.fromisoformat(epoch)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"truth epoch must be an ISO date-time like '2024-03-01T00:00:00', got {epoch!r}"
        ) from None
    return e.replace(tzinfo=_dt.UTC) if e.tzinfo is None else e


@dataclass(frozen=True)
class GeopotentialMsisTruth(TruthModel):
    """[MMG14] Sec. VI.B truth model: EGM2008 geopotential to (degree, order) and drag with the
    NRLMSISE-00 density (heyoka's thermoNET ``nrlmsise00_tn``, a neural fit of NRLMSISE-00) in an
    atmosphere co-rotating with the Earth.

    Frame: the simplified Earth-fixed frame of :mod:`relorb.dynamics.forces` (rotation about the
    ECI z axis by ``theta = ERA(epoch) + OMEGA_EARTH t``; no precession, nutation, polar motion);
    a full GCRF/ITRF truth plugs in as another :class:`TruthModel`. Geodetic coordinates of the
    density from ``heyoka.model.cart2geo`` (WGS84). Space weather held at the epoch's daily
    values (:func:`space_weather`; the maneuver lasts 1.6 h); day of year ``doy(epoch) + t / 86400``.

    | field       | meaning                                   | unit   |
    |-------------|-------------------------------------------|--------|
    | degree, order | geopotential truncation (10 x 10)       | -      |
    | cd, area    | drag coefficient and cross-section         | -, m^2 |
    | epoch       | UTC epoch of t = 0 (inside the sw table)   | ISO    |
    | corotating  | drag relative to the rotating atmosphere   | -      |
    """

    cd: float = 2.2
    area: float = 0.11
    degree: int = 10
    order: int = 10
    epoch: str = "2024-03-01T00:00:00"
    corotating: bool = True
    name = "egm2008-nrlmsise00"

    def __post_init__(self):
        if not (0 <= self.order <= self.degree and self.degree >= 2):
            raise InvalidInputError(
                f"geopotential needs 0 <= order <= degree, degree >= 2; got {self.degree} x {self.order}"
            )
        if not (self.cd >= 0 and self.area >= 0):
            raise InvalidInputError(f"cd and area must be >= 0, got {self.cd}, {self.area}")
        space_weather(_parse_epoch(self.epoch))  # validates the epoch

    @property
    def _epoch(self):
        return _parse_epoch(self.epoch)

    @property
    def theta0(self):
        return earth_rotation_angle(self._epoch)

    @property
    def day_of_year(self):
        e = self._epoch
        start = _dt.datetime(e.year, 1, 1, tzinfo=_dt.UTC)
        return (e - start).total_seconds() / 86400.0

    def density_expr(self, r, t):
        """NRLMSISE-00 density [kg/m^3] at ECI position r [m] (expressions) and time t [s]."""
        import heyoka as hy

        th = self.theta0 + OMEGA_EARTH * t
        c, s = hy.cos(th), hy.sin(th)
        xe, ye = c * r[0] + s * r[1], c * r[1] - s * r[0]
        h, lat, lon = hy.model.cart2geo([xe, ye, r[2]])
        f107, f107a, ap = space_weather(self._epoch)
        return hy.model.nrlmsise00_tn(
            [h / 1000.0, lat, lon],
            hy.expression(f107),
            hy.expression(f107a),
            hy.expression(ap),
            self.day_of_year + t / 86400.0,
        )

    def acceleration(self, r, v, m, t):
        g = geopotential_acceleration(
            r[0], r[1], r[2], t, (self.degree, self.order), MU_EARTH, R_EARTH, self.theta0
        )
        rho = self.density_expr(r, t)
        d = constant_density_drag(
            r[0],
            r[1],
            r[2],
            v[0],
            v[1],
            v[2],
            rho,
            self.cd,
            self.area,
            m,
            OMEGA_EARTH if self.corotating else 0.0,
        )
        return tuple(g[i] + d[i] for i in range(3))

    def to_json(self):
        f107, f107a, ap = space_weather(self._epoch)
        return {
            "name": self.name,
            "geopotential": f"EGM2008 {self.degree}x{self.order}",
            "density": "NRLMSISE-00 (heyoka thermoNET)",
            "epoch_utc": self.epoch,
            "f107": f107,
            "f107a": f107a,
            "ap": ap,
            "cd": self.cd,
            "area_m2": self.area,
            "corotating": self.corotating,
        }


@dataclass(frozen=True)
class DesignTruth(TruthModel):
    """The design model itself as truth (J2 + constant-density drag, Eq. 15b): with no errors the
    open loop flies the nominal plan exactly (used by the tests)."""

    rho: float = 1.137e-13
    cd: float = 2.2
    area: float = 0.11
    name = "design"

    def acceleration(self, r, v, m, t):
        from ..dynamics.forces import j2_acceleration

        g = j2_acceleration(r[0], r[1], r[2], MU_EARTH, R_EARTH)
        d = constant_density_drag(r[0], r[1], r[2], v[0], v[1], v[2], self.rho, self.cd, self.area, m, 0.0)
        return tuple(g[i] + d[i] for i in range(3))

    def to_json(self):
        return {"name": self.name, "rho": self.rho, "cd": self.cd, "area_m2": self.area}


# -------------------------------------------------------------------------------------------------
# the flight integrator: truth (7) + plan state (7) + plan costates (7), on-off by events
# -------------------------------------------------------------------------------------------------

P_SIG, P_GAM, P_F, P_L, P_T, P_M, P_SMOOTH = (N_PAR + i for i in range(7))
N_FLY_PAR = N_PAR + 7
FLY_TOL = 1e-13  # Taylor tolerance of the flight: the plan part agrees with the TPBVP to ~1e-12
REPLAN_INT_TOL = 1e-10
"""Taylor tolerance of the re-plans' shooting (``ClosedLoopOptions.replan_int_tol``). The TPBVP solver
integrates at 1e-14 (``shooting.INTEGRATOR_TOL``); a re-plan solves from a state measured to 5 m
(Eq. 41). At 1e-10 the canonical residual moves by 2e-11 (mazal2014-closed-loop, q = 1e3) to 6e-10
(Table 2 at q = 10, plain integration), i.e. < 4 mm, below the re-plan's Newton tolerance (1e-9,
7 mm) and 1000 times below the noise, for 1.7x (variational) to 2.5x (plain) less work
(tests/cluster/test_closed_loop.py, benchmarks/bench_closed_loop.py)."""
_FLY_CACHE: dict = {}


def flight_integrator(truth: TruthModel, tol=FLY_TOL):
    """Compiled (once per process and truth model) scalar heyoka integrator of one module in flight.

    Variables (canonical units of the nominal problem): truth ``y`` (7), plan ``yp`` (7), plan
    costates ``lp`` (7). Parameters: the 13 of :func:`~relorb.cluster.problem.module_params_canonical`,
    then ``sigma`` and ``gamma`` flags (0/1, set between events), ``f`` = (T_n + eps_T)/T_n, and the
    units L [m], T [s], M [kg]. Terminal events (index): 0 ``S_sigma`` falls through 0 (thrust on),
    1 rises (off), 2 ``S_gamma`` falls (disposal on), 3 rises (off) (Eqs. 31, 33 on the plan)."""
    key = (truth.cache_key, tol)
    if key in _FLY_CACHE:
        return _FLY_CACHE[key]
    import heyoka as hy

    t0 = _time.perf_counter()
    y = list(hy.make_vars(*[f"y{i}" for i in range(7)]))
    yp = list(hy.make_vars(*[f"p{i}" for i in range(7)]))
    lp = list(hy.make_vars(*[f"l{i}" for i in range(7)]))
    par = hy.par
    mp = params_from_pars([par[i] for i in range(N_PAR)], hy.time)
    fk = par[P_F]
    L, Tu, M = par[P_L], par[P_T], par[P_M]
    u, lvn = optimal_direction(lp[3], lp[4], lp[5])
    s_sig, s_gam = switching_functions(lvn, lp[6], yp[6], mp)
    # P_SMOOTH = 1: Eqs. 36-37 at the plan's q; 0: the on-off flags (Eqs. 31, 33) set at the events
    sm = par[P_SMOOTH]
    sig = sm * smoothed_throttle(s_sig, mp.qs) + (1.0 - sm) * par[P_SIG]
    gam = sm * smoothed_throttle(s_gam, mp.qg) + (1.0 - sm) * par[P_GAM]
    # plan: Eq. 15 and Eq. 25 under the on-off law of the plan
    f_plan = state_rhs(yp, sig, gam, u, mp) + costate_rhs(yp, lp, sig, u, mp)
    # truth: truth model in SI + the thrust actually produced (Eq. 66)
    vu = L / Tu
    a_si = truth.acceleration(
        [y[0] * L, y[1] * L, y[2] * L], [y[3] * vu, y[4] * vu, y[5] * vu], y[6] * M, hy.time * Tu
    )
    au = L / (Tu * Tu)
    thr = sig * mp.T * fk / y[6]
    f_truth = [y[3], y[4], y[5]] + [a_si[i] / au + thr * u[i] for i in range(3)]
    f_truth.append(-(sig * mp.C + gam * mp.D) * fk / mp.c)
    sys = list(zip(y + yp + lp, f_truth + list(f_plan)))
    ev = [
        hy.t_event(s_sig, direction=hy.event_direction.negative),
        hy.t_event(s_sig, direction=hy.event_direction.positive),
        hy.t_event(s_gam, direction=hy.event_direction.negative),
        hy.t_event(s_gam, direction=hy.event_direction.positive),
    ]
    init = np.concatenate([[1.0, 0, 0, 0, 1.0, 0, 1.0]] * 2 + [[0, 0, 0, 1.0, 0, 0, 0]])
    ta = hy.taylor_adaptive(sys, init, compact_mode=True, tol=tol, pars=np.zeros(N_FLY_PAR), t_events=ev)
    sfun = hy.cfunc([s_sig, s_gam], lp + yp, compact_mode=True)
    _FLY_CACHE[key] = (ta, sfun)
    progress(f"closed-loop: compiled flight integrator ({truth.name}) in {_time.perf_counter() - t0:.1f} s")
    return _FLY_CACHE[key]


@dataclass(frozen=True)
class Plan:
    """A plan to fly: design state and costates of every module at ``t0_s`` (SI), from a TPBVP
    solution. ``source``: "nominal" or "replan@<tau>"."""

    t0_s: float
    states: np.ndarray  # (N, 7) SI: [r, v, m] the plan starts from (measured or nominal)
    costates: np.ndarray  # (N, 7) SI costates at t0_s
    q: float
    source: str


def plan_from_solution(sol: TPBVPSolution, t0_s: float, source: str) -> Plan:
    n = sol.problem.n_modules
    lam_si = sol.problem.scaling.costate_to_si(sol.z[: 7 * n].reshape(n, 7))
    return Plan(t0_s, np.array(sol.problem.initial_states), lam_si, sol.q, source)


@dataclass(frozen=True)
class SegmentResult:
    truth: np.ndarray  # (N, 7) SI truth states at the segment end
    plan_states: np.ndarray  # (N, 7) SI plan design states at the end
    plan_costates: np.ndarray  # (N, 7) SI
    switches: tuple  # per module: ((t_s, event), ...)


MAX_STEP_S = 20.0  # largest Taylor step of the flight: heyoka missed an S_sigma root in a 160 s step


def fly_segment(
    nominal: ClusterProblem,
    truth: TruthModel,
    plan: Plan,
    truth_states,
    t_start,
    t_end,
    f_k,
    law="smooth",
    max_events=10000,
    max_step_s=MAX_STEP_S,
) -> SegmentResult:
    """Fly every module from ``t_start`` to ``t_end`` [s] in the truth model under the plan's on-off
    commands. ``truth_states`` (N, 7) SI at ``t_start``; the plan's state/costates must be at
    ``t_start`` too (``plan.t0_s == t_start``, or propagated there by a previous segment)."""
    import heyoka as hy

    ta, sfun = flight_integrator(truth)
    sc = nominal.scaling
    pars = np.zeros(N_FLY_PAR)
    pars[:N_PAR] = module_params_canonical(nominal, plan.q)
    pars[P_L], pars[P_T], pars[P_M] = sc.length, sc.time, sc.mass
    if law not in ("smooth", "onoff"):
        raise InvalidInputError(f"flight law must be 'smooth' or 'onoff', got {law!r}")
    pars[P_SMOOTH] = 1.0 if law == "smooth" else 0.0
    y_nd = sc.state_to_nd(truth_states)
    yp_nd = sc.state_to_nd(plan.states)
    lp_nd = sc.costate_to_nd(plan.costates)
    t0, t1 = t_start / sc.time, t_end / sc.time
    max_step = max_step_s / sc.time
    n = nominal.n_modules
    out_y, out_p, out_l, sw = np.empty((n, 7)), np.empty((n, 7)), np.empty((n, 7)), []
    has_gamma = pars[4] > 0
    for k in range(n):
        ta.time = t0
        ta.state[:] = np.concatenate([y_nd[k], yp_nd[k], lp_nd[k]])
        s_s, s_g = sfun(np.concatenate([lp_nd[k], yp_nd[k]]), pars=pars[:N_PAR], time=t0)
        pars[P_SIG] = 1.0 if s_s < 0 else 0.0
        pars[P_GAM] = 1.0 if (s_g < 0 and has_gamma) else 0.0
        pars[P_F] = f_k[k]
        ta.pars[:] = pars
        events = []
        while True:
            oc = ta.propagate_until(t1, max_delta_t=max_step)[0]
            if oc == hy.taylor_outcome.time_limit:
                break
            code = -int(oc.value) - 1  # terminal event i stops with outcome -(i + 1)
            if 0 <= code <= 3:
                if len(events) >= max_events:
                    raise ConvergenceError(
                        f"module {k + 1}: more than {max_events} on-off switches in "
                        f"[{t_start:.0f}, {t_end:.0f}] s (chattering plan)"
                    )
                if code == 0:
                    ta.pars[P_SIG] = 1.0
                elif code == 1:
                    ta.pars[P_SIG] = 0.0
                elif code == 2 and has_gamma:
                    ta.pars[P_GAM] = 1.0
                elif code == 3:
                    ta.pars[P_GAM] = 0.0
                events.append((float(ta.time * sc.time), code))
                continue
            raise ConvergenceError(f"flight of module {k + 1} failed at t = {ta.time * sc.time:.1f} s ({oc})")
        if not np.all(np.isfinite(ta.state)):
            raise ConvergenceError(f"flight of module {k + 1}: non-finite state at t = {t_end:.1f} s")
        # proof that no switch was missed: the flags agree with the plan's switching functions
        s_s, s_g = sfun(np.concatenate([ta.state[14:21], ta.state[7:14]]), pars=pars[:N_PAR], time=t1)
        sig_ok = law == "smooth" or (ta.pars[P_SIG] == 1.0) == (s_s < 0) or abs(s_s) < 1e-9 * abs(pars[3])
        gam_ok = (
            law == "smooth"
            or not has_gamma
            or (ta.pars[P_GAM] == 1.0) == (s_g < 0)
            or abs(s_g) < 1e-9 * abs(pars[4])
        )
        if not (sig_ok and gam_ok):
            raise ConvergenceError(
                f"flight of module {k + 1}: an on-off switch was missed before t = {t_end:.1f} s "
                f"(S_sigma = {s_s:.3e}, S_gamma = {s_g:.3e}); lower max_step_s"
            )
        out_y[k], out_p[k], out_l[k] = ta.state[:7], ta.state[7:14], ta.state[14:21]
        sw.append(tuple(events))
    return SegmentResult(sc.state_to_si(out_y), sc.state_to_si(out_p), sc.costate_to_si(out_l), tuple(sw))


# -------------------------------------------------------------------------------------------------
# metrics (Eq. 67)
# -------------------------------------------------------------------------------------------------


def eq67_metrics(final_states, problem: ClusterProblem) -> dict:
    """Eq. 67 (Delta t_1k, R(Delta Omega_1k), see docs/corrections.md) for k = 2..N from the final
    states (N, 7) SI, and the largest over k: ``{"delta_r_m", "delta_v_mps", "delta_m_kg",
    "dr_m": [...], "dv_mps": [...], "dm_kg": [...]}`` [m, m/s, kg]."""
    s = np.asarray(final_states, dtype=float)
    if s.shape != (problem.n_modules, 7) or not np.all(np.isfinite(s)):
        raise InvalidInputError(
            f"final_states must be a finite ({problem.n_modules}, 7) array, got shape {s.shape}"
        )
    dr, dv, dm = terminal_metrics(s, problem.dt_1k, problem.dOmega_1k, problem.model.mu)
    return {
        "delta_r_m": max(dr),
        "delta_v_mps": max(dv),
        "delta_m_kg": max(dm),
        "dr_m": dr,
        "dv_mps": dv,
        "dm_kg": dm,
    }


# -------------------------------------------------------------------------------------------------
# random inputs, options, the run
# -------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ClosedLoopOptions:
    """Options of a closed-loop run.

    | field            | meaning                                                   | unit |
    |------------------|-----------------------------------------------------------|------|
    | replan_s         | re-planning interval (seed: 1160)                         | s    |
    | min_horizon_s    | no re-plan when less than this remains                    | s    |
    | replan_tol       | Newton tolerance of a re-plan (max-norm, canonical; 1e-9 ~ 7 mm, 7.5e-6 m/s, 8e-9 kg, far below the Eq. 41 noise) | - |
    | replan_direct_iter | Newton iterations of the direct re-plan (0: homotopy only) | -   |
    | replan_max_iter  | Newton iterations of each homotopy step                   | -    |
    | replan_q         | smoothing q of the re-plans and their flight (0: the nominal solution's q) | - |
    | replan_q_start   | first rung of the q ladder of a re-plan (used when below replan_q; 0: none) | - |
    | replan_q_retry   | first rung of a second ladder (x10 per rung up to replan_q) tried when the first fails (0: none) | - |
    | replan_reach_check | skip Newton when the Eq. 19-20 targets are out of reach in the horizon (:func:`replan_reachability`) | - |
    | replan_ladder_tol | Newton tolerance at replan_q_start (canonical)            | -    |
    | replan_chord     | keep the Jacobian after a full step that cut the residual below this factor (0: never) | - |
    | replan_int_tol   | Taylor tolerance of the re-plans' shooting (0: the solver core's 1e-14) | - |
    | replan_step, replan_min_step | first and smallest homotopy step in s         | -    |
    | sigma_r_m, sigma_v_mps, sigma_m_kg | Eq. 41 noise                            | m, m/s, kg |
    | thrust_error_sigma_N | std of eps_Tk (Eq. 66)                                 | N    |
    """  # noqa: E501  wide table in the docstring

    replan_s: float = 1160.0
    min_horizon_s: float = 0.0
    replan_tol: float = 1e-9
    replan_max_iter: int = 8
    replan_direct_iter: int = 25
    replan_q: float = 1e3
    replan_q_start: float = 100.0
    replan_q_retry: float = 10.0
    replan_reach_check: bool = True
    replan_ladder_tol: float = 1e-6
    replan_chord: float = 0.2
    replan_int_tol: float = REPLAN_INT_TOL
    replan_step: float = 0.25
    flight_law: str = "smooth"
    replan_min_step: float = 1.0 / 16
    sigma_r_m: float = 5.0
    sigma_v_mps: float = 0.02
    sigma_m_kg: float = 5e-5
    thrust_error_sigma_N: float = 0.010

    def __post_init__(self):
        if not (self.replan_s > 0 and math.isfinite(self.replan_s)):
            raise InvalidInputError(f"replan_s must be a positive number of seconds, got {self.replan_s}")
        if (
            self.min_horizon_s < 0
            or self.replan_tol <= 0
            or int(self.replan_max_iter) < 1
            or int(self.replan_direct_iter) < 0
            or self.replan_q < 0
            or self.replan_q_start < 0
            or self.replan_q_retry < 0
            or self.replan_ladder_tol <= 0
            or not 0 <= self.replan_chord < 1
            or self.replan_int_tol < 0
            or not 0 < self.replan_min_step <= self.replan_step <= 1
        ):
            raise InvalidInputError(
                "closed-loop options: min_horizon_s >= 0, replan_tol > 0, replan_max_iter >= 1, "
                "replan_direct_iter >= 0, replan_q >= 0, replan_q_start >= 0, replan_q_retry >= 0, "
                "replan_ladder_tol > 0, "
                "0 <= replan_chord < 1, replan_int_tol >= 0, 0 < replan_min_step <= replan_step <= 1 "
                "required"
            )
        for nm in ("sigma_r_m", "sigma_v_mps", "sigma_m_kg", "thrust_error_sigma_N"):
            if not getattr(self, nm) >= 0:
                raise InvalidInputError(f"{nm} must be >= 0, got {getattr(self, nm)}")

    @classmethod
    def from_dict(cls, d: dict | None):
        d = dict(d or {})
        known = {f for f in cls.__dataclass_fields__}
        bad = set(d) - known
        if bad:
            raise InvalidInputError(f"unknown closed-loop option(s) {sorted(bad)}; known: {sorted(known)}")
        return cls(**d)

    def replan_times(self, t_f):
        """tau_j = j replan_s, j >= 1, with tau_j < t_f - min_horizon_s (and < t_f)."""
        out = []
        j = 1
        while j * self.replan_s < t_f - max(self.min_horizon_s, 1e-9 * t_f):
            out.append(j * self.replan_s)
            j += 1
        return out


def sample_inputs(rng: np.random.Generator, problem: ClusterProblem, options: ClosedLoopOptions) -> dict:
    """The random inputs of one run (JSON-able): ``eps_T_N`` (N,) ~ N(0, thrust_error_sigma_N)
    (Eq. 66) and ``noise`` (n_replans, N, 7) ~ N(0, R) of Eq. 41, one draw per re-plan time
    (``replan_times``), shared by the open and closed loops."""
    n = problem.n_modules
    taus = options.replan_times(problem.t_f)
    eps = rng.normal(0.0, options.thrust_error_sigma_N, size=n)
    sig = np.array([options.sigma_r_m] * 3 + [options.sigma_v_mps] * 3 + [options.sigma_m_kg])
    noise = rng.normal(0.0, 1.0, size=(len(taus), n, 7)) * sig
    return {"eps_T_N": eps.tolist(), "replan_times_s": list(map(float, taus)), "noise": noise.tolist()}


@dataclass(frozen=True)
class ReplanRecord:
    tau_s: float
    converged: bool
    iterations: int
    residual: float
    solve_s: float
    message: str
    jacobians: int = 0  # variational integrations (residual + Jacobian)
    residuals: int = 0  # plain integrations (residual only: line searches)

    def to_json(self):
        return {
            "tau_s": self.tau_s,
            "converged": self.converged,
            "iterations": self.iterations,
            "residual": self.residual,
            "solve_s": self.solve_s,
            "message": self.message,
            "jacobians": self.jacobians,
            "residuals": self.residuals,
        }


@dataclass(frozen=True)
class ClosedLoopResult:
    """One run in one mode. ``success``: the flight reached t_f (failed re-plans do not make a run
    fail: they are recorded in ``replans``)."""

    mode: str
    final_states: np.ndarray
    metrics: dict
    replans: tuple
    switches: tuple
    run_s: float
    success: bool = True
    message: str = "flown to t_f"
    truth: dict = field(default_factory=dict)
    cpu_s: float = 0.0  # process CPU time of the run (time.process_time), beside the wall time run_s

    @property
    def replans_failed(self):
        return sum(1 for r in self.replans if not r.converged)

    def record(self) -> dict:
        """Flat record for the campaign store (scalars + JSON-able lists)."""
        rp = [r for r in self.replans]
        return {
            "delta_r_m": float(self.metrics["delta_r_m"]),
            "delta_v_mps": float(self.metrics["delta_v_mps"]),
            "delta_m_kg": float(self.metrics["delta_m_kg"]),
            "dr_m": [float(v) for v in self.metrics["dr_m"]],
            "dv_mps": [float(v) for v in self.metrics["dv_mps"]],
            "dm_kg": [float(v) for v in self.metrics["dm_kg"]],
            "replans": len(rp),
            "replans_failed": self.replans_failed,
            "replan_failures": [r.to_json() for r in rp if not r.converged],
            "replan_iterations": sum(r.iterations for r in rp),
            "replan_s_total": float(sum(r.solve_s for r in rp)),
            "replan_s_max": float(max((r.solve_s for r in rp), default=0.0)),
            "run_s": float(self.run_s),
            "cpu_s": float(self.cpu_s),
            "replan_jacobians": sum(r.jacobians for r in rp),
            "replan_residuals": sum(r.residuals for r in rp),
            "switches": sum(len(s) for s in self.switches),
            "final_mass_kg": [float(v) for v in self.final_states[:, 6]],
            "success": bool(self.success),
            "message": self.message,
        }

    def to_json(self):
        d = self.record()
        d["mode"] = self.mode
        d["replan_log"] = [r.to_json() for r in self.replans]
        d["truth"] = self.truth
        return d


def replan_problem(nominal: ClusterProblem, measured_states, tau_s) -> ClusterProblem:
    """Eq. 39/42: the nominal problem re-posed from the measured states at ``tau_s`` over
    ``[tau, t_f]``, with the disposal weight kept in absolute time (eps' = eps (t_f - tau) / t_f)."""
    horizon = nominal.t_f - tau_s
    if not horizon > 0:
        raise InvalidInputError(f"re-plan time {tau_s} s is not before t_f = {nominal.t_f} s")
    p = nominal.with_initial_states(measured_states, t_f=horizon)
    return replace(p, disposal_preference=nominal.disposal_preference * horizon / nominal.t_f)


def _z_si(problem, z):
    n = problem.n_modules
    return np.concatenate([problem.scaling.costate_to_si(z[: 7 * n].reshape(n, 7)).ravel(), z[7 * n :]])


def _z_nd(problem, z_si):
    n = problem.n_modules
    return np.concatenate([problem.scaling.costate_to_nd(z_si[: 7 * n].reshape(n, 7)).ravel(), z_si[7 * n :]])


def replan_residual(problem: ClusterProblem, z, q, with_jac=True, int_tol=REPLAN_INT_TOL):
    """Shooting residual F(z) and (``with_jac``) its Jacobian dF/dz, as
    :func:`~relorb.cluster.shooting.shooting_residual` (``z`` = [lambda0 (7N), nu_elem], canonical) but
    integrated at ``int_tol`` (``None`` or 0: the solver core's 1e-14)."""
    tol = int_tol or INTEGRATOR_TOL  # None or 0: the solver core's tolerance
    return shooting_residual(problem, z, q, with_jac=with_jac, tol=tol)


def replan_newton(
    problem: ClusterProblem,
    z0,
    q,
    tol,
    max_iter,
    int_tol=REPLAN_INT_TOL,
    chord=0.2,
    counts=None,
):
    """Damped Newton for a re-plan (max-norm of the canonical residual <= ``tol``), cheaper per
    iteration than :func:`~relorb.cluster.newton.newton_solve` for the same iterates:

    * the Armijo line search (backtracking on ||F||_2, alpha >= 1/1024) evaluates the residual only
      (plain integration, ~10x cheaper than the variational one); the Jacobian is computed at the
      accepted point;
    * chord steps: after a full step that cut the max-norm residual below ``chord`` times the previous
      one, the Jacobian is kept for the next step (``chord`` = 0: always a fresh Jacobian); a line search
      that fails with a kept Jacobian is retried with a fresh one before Newton gives up.

    ``counts`` (dict) accumulates ``jacobians`` and ``residuals`` (integrations of each kind).
    Returns a :class:`~relorb.cluster.newton.NewtonResult`; never raises for non-convergence."""
    counts = {} if counts is None else counts
    counts.setdefault("jacobians", 0)
    counts.setdefault("residuals", 0)

    def ev(zz, jac):
        counts["jacobians" if jac else "residuals"] += 1
        return replan_residual(problem, zz, q, jac, int_tol)

    z = np.array(z0, dtype=float)
    try:
        F, J = ev(z, True)
    except ConvergenceError as exc:
        return NewtonResult(z, math.inf, 0, False, str(exc))
    hist = [float(np.max(np.abs(F)))]
    fresh, it = True, 0
    while True:
        if hist[-1] <= tol:
            return NewtonResult(z, hist[-1], it, True, "converged", tuple(hist))
        if it >= max_iter:
            return NewtonResult(z, hist[-1], it, False, "max iterations", tuple(hist))
        found = backtrack(lambda zz: ev(zz, False), z, newton_step(J, F), float(F @ F))
        if found is None:
            if not fresh:  # the kept (chord) Jacobian misled the step: refresh it and retry
                F, J = ev(z, True)
                fresh = True
                continue
            msg = "line search failed (no decrease of ||F||)"
            return NewtonResult(z, hist[-1], it, False, msg, tuple(hist))
        alpha, z, Ft, _ = found
        it += 1
        rt = float(np.max(np.abs(Ft)))
        if chord > 0 and alpha == 1.0 and rt <= chord * hist[-1]:
            F, fresh = Ft, False
        else:
            try:
                F, J = ev(z, True)
            except ConvergenceError as exc:  # the plain integration passed, the variational did not
                return NewtonResult(z, rt, it, False, str(exc), tuple(hist))
            fresh = True
        hist.append(float(np.max(np.abs(F))))


def replan_q_ladder(q, options) -> list:
    """The smoothing values a re-plan solves at, in turn: ``[replan_q_start, q]`` when
    0 < replan_q_start < q, else ``[q]``."""
    q0 = options.replan_q_start
    return [q0, q] if 0 < q0 < q else [q]


def replan_q_retry_ladder(q, options) -> list:
    """The second ladder of a re-plan, tried from the plan's costates when the first fails:
    ``replan_q_retry``, ten times that, ... (each below ``q``), then ``q``; ``[]`` when
    ``replan_q_retry`` is 0 or not below ``replan_q_start`` (it would repeat the first ladder)."""
    q0 = options.replan_q_retry
    first = replan_q_ladder(q, options)
    if not (0 < q0 < first[0]):
        return []
    out = []
    while q0 < q:
        out.append(q0)
        q0 *= 10.0
    return out + [q]


#: Model margin of :func:`replan_reachability`, relative, on top of ``(n T)^2``: the double integrator
#: leaves out the gravity gradient (|G| <= 2 n^2, which changes the thrust's effect on the terminal
#: state by at most (n T)^2 / 3 in position and (n T)^2 in velocity) and the mass lost while thrusting
#: (bounded separately: the acceleration uses the lightest mass the module can reach).
REACH_MARGIN = 0.02


@dataclass(frozen=True)
class Reachability:
    """Result of :func:`replan_reachability` (SI). ``reachable`` is False only when a necessary
    condition fails: then no control within the thrust bound meets Eqs. 19-20 at t_f.

    | field       | meaning                                                        | unit |
    |-------------|----------------------------------------------------------------|------|
    | horizon_s   | t_f - tau                                                      | s    |
    | dv_need     | per k = 2..N, lower bound of the relative delta-v (E_min / A_rel) | m/s |
    | dv_avail    | per k, A_rel * horizon (modules 1 and k at full thrust)         | m/s  |
    | miss_r, miss_v | per k, the Eq. 19 miss of a coasting flight                  | m, m/s |
    | dm_need, dm_avail | spread of the masses now, largest the disposal can close  | kg   |
    | message     | "" or why the target is out of reach                            | -    |
    """

    reachable: bool
    horizon_s: float
    dv_need: tuple
    dv_avail: tuple
    miss_r: tuple
    miss_v: tuple
    dm_need: float
    dm_avail: float
    message: str = ""


def replan_reachability(problem: ClusterProblem, q: float, int_tol=REPLAN_INT_TOL) -> Reachability:
    """Necessary conditions for the terminal constraints of a re-posed problem (Eq. 19 relative
    states, Eq. 20 masses) to be reachable from its initial (measured) states within its horizon T
    with the design thrust (Table 1: T_k, C_k, D_k).

    1. Every module coasts (sigma = gamma = 0) from its initial state to t_f in the design model
       (Eq. 15, the re-plans' integrator): the Eq. 19 miss of module k, ``b_k = (X, V)`` (ECI,
       target from module 1's coasting state minus module k's).
    2. Thrust changes module k's state relative to the target by
       ``(int_0^T (T - s) a ds, int_0^T a ds)`` (double integrator in the inertial frame; the target
       moves with module 1, whose thrust enters through the rotation R(dOmega_1k), which keeps norms),
       ``|a| <= A_rel = T_k / m_1,min + T_k / m_k,min``, ``m_min = m - (C_k + D_k) T / c`` (the
       lightest mass reachable). The least control energy that produces b is
       ``E_min = 12 |X|^2 / T^3 - 12 X.V / T^2 + 4 |V|^2 / T`` (linear a(s)); a control with
       ``|a| <= A_rel`` has ``int |a|^2 <= A_rel int |a| = A_rel dv``, so it needs
       ``dv >= E_min / A_rel`` [m/s], and at most ``A_rel T`` is available. Out of reach when
       ``E_min / A_rel > (1 + REACH_MARGIN + (n T)^2) A_rel T`` (n: mean motion of module 1; not
       decided, i.e. reachable, when n T > 1, where the double integrator is no bound).
    3. Eq. 20: the masses can only fall, by at most ``(C_k + D_k) T / c`` (thrust and disposal at
       once), so ``max m - min m`` must not exceed that.

    Only necessary conditions: ``reachable`` may be True for a problem Newton cannot solve; it is
    False only when none can be. Eq. 18 (element targets of module 1) is not checked. Raises
    :class:`ConvergenceError` if the coasting integration fails."""
    n = problem.n_modules
    model = problem.model
    sc = problem.scaling
    horizon = float(problem.t_f)
    y0 = np.asarray(problem.initial_states, dtype=float)
    t_k, c_k, d_k = model.levels
    c = model.exhaust_velocity
    dm_avail = (c_k + d_k) * horizon / c
    dm_need = float(np.max(y0[:, 6]) - np.min(y0[:, 6])) if problem.constraints.masses else 0.0
    reasons = []
    if dm_need > dm_avail:
        reasons.append(f"the masses differ by {dm_need:.3g} kg > {dm_avail:.3g} kg the disposal can burn")
    dv_need, dv_avail, miss_r, miss_v = [], [], [], []
    if problem.constraints.relative:
        # coast: a large -lambda_m (S_sigma / C = 1 + 1e3, S_gamma > 0: both throttles < 1e-6 at q >= 100)
        # and a tiny lambda_v (the steering -lambda_v / |lambda_v| needs one)
        lam = np.zeros((n, 7))
        lam[:, 3] = 1e-9
        lam[:, 6] = -1e3 * c / sc.velocity
        yf_nd, _, _ = propagate_modules(problem, lam, q, with_stm=False, tol=int_tol)
        yf = sc.state_to_si(yf_nd)
        r1, v1 = yf[0, :3], yf[0, 3:6]
        a1 = float(semi_major_axis(r1, v1, model.mu))
        nt = math.sqrt(model.mu / abs(a1) ** 3) * horizon if a1 > 0 else math.inf
        margin = 1.0 + REACH_MARGIN + nt * nt
        m_min = y0[:, 6] - dm_avail
        for k in range(1, n):
            rt, vt = relative_target(
                r1,
                v1,
                problem.dt_1k[k - 1],
                math.cos(problem.dOmega_1k[k - 1]),
                math.sin(problem.dOmega_1k[k - 1]),
                model.mu,
                problem.relative_j2,
                model.re,
            )
            X, V = np.array(rt) - yf[k, :3], np.array(vt) - yf[k, 3:6]
            a_rel = t_k / max(m_min[0], 1e-300) + t_k / max(m_min[k], 1e-300)
            if np.any(m_min[[0, k]] <= 0):
                a_rel = math.inf
            T = horizon
            e_min = 12.0 * (X @ X) / T**3 - 12.0 * (X @ V) / T**2 + 4.0 * (V @ V) / T
            need, avail = e_min / a_rel, a_rel * T
            dv_need.append(float(need))
            dv_avail.append(float(avail))
            miss_r.append(float(np.linalg.norm(X)))
            miss_v.append(float(np.linalg.norm(V)))
            if nt <= 1.0 and need > margin * avail:
                reasons.append(
                    f"module {k + 1} misses Eq. 19 by {miss_r[-1]:.3g} m, {miss_v[-1]:.3g} m/s and needs "
                    f"dv >= {need:.3g} m/s > {avail:.3g} m/s available"
                )
    msg = ""
    if reasons:
        msg = f"target unreachable in the remaining {horizon:.4g} s: " + "; ".join(reasons)
    return Reachability(
        not reasons,
        horizon,
        tuple(dv_need),
        tuple(dv_avail),
        tuple(miss_r),
        tuple(miss_v),
        dm_need,
        dm_avail,
        msg,
    )


def replan(
    nominal: ClusterProblem, measured_states, tau_s, plan_states, plan_costates, q, nu_guess=(), options=None
):
    """One re-plan (Eq. 42) at smoothing ``q``, warm-started from the previous plan propagated to
    tau: its design states ``plan_states`` and costates ``plan_costates`` (SI, (N, 7)), which solve
    the TPBVP from ``plan_states`` (at the plan's q).

    0. *reachability* (``replan_reach_check``): if :func:`replan_reachability` shows that no control
       within the design thrust meets Eqs. 19-20 in the remaining horizon, Newton is not run: the
       record says ``skipped: target unreachable in the remaining X s: ... needs dv >= Y m/s > Z m/s
       available`` with the residual of the plan's costates (one plain integration);
    1. *direct*: :func:`replan_newton` from the plan's costates, first at ``replan_q_start`` (default
       100: the Eqs. 36-37 throttle is smooth over ten times more of S, and Newton converges from the
       plan's costates in 5-10 iterations where at q = 1e3 it needs 8 to > 40 near the end of the
       maneuver), to ``replan_ladder_tol``, then at ``q`` from that solution to ``replan_tol``
       (``replan_direct_iter`` iterations each); if that fails, again from the plan's costates up the
       ladder of :func:`replan_q_retry_ladder` (10 -> 100 -> q: with 40-160 s to go Newton at q = 100
       from the plan crawls for > 25 damped steps where q = 10 converges in 8);
    2. *homotopy* (if 1 fails): the initial states move from the plan's to the measured ones,
       ``Y(s) = Y_plan + s (Y_hat - Y_plan)``, s = 0 -> 1, Newton at ``q`` at each s from a secant
       predictor; the step in s starts at ``replan_step``, doubles after a success and halves
       after a failure (down to ``replan_min_step``).

    Returns ``(TPBVPSolution or None, ReplanRecord)``; never raises on non-convergence (the record
    says where and why it failed)."""
    o = options or ClosedLoopOptions()
    t0 = _time.perf_counter()
    y_hat = np.asarray(measured_states, dtype=float)
    y_plan = np.asarray(plan_states, dtype=float)
    nu_guess = np.asarray(nu_guess, dtype=float)
    zs_plan = np.concatenate([np.asarray(plan_costates, dtype=float).ravel(), nu_guess])
    p = replan_problem(nominal, y_hat, tau_s)
    int_tol = o.replan_int_tol or None
    counts = {"jacobians": 0, "residuals": 0}
    its = 0
    r = None
    if o.replan_reach_check:
        reach = replan_reachability(p, q, o.replan_int_tol or REPLAN_INT_TOL)
        if not reach.reachable:  # no control meets Eqs. 19-20: Newton would stall on it
            counts["residuals"] += 1
            try:
                f0 = replan_residual(p, _z_nd(p, zs_plan), q, False, int_tol)[0]
                res0 = float(np.max(np.abs(f0)))
            except ConvergenceError:
                res0 = math.inf
            dt = _time.perf_counter() - t0
            msg = f"skipped: {reach.message} (residual of the plan's costates {res0:.3g})"
            return None, ReplanRecord(float(tau_s), False, 0, res0, dt, msg, 0, counts["residuals"])
    ladders = [ladder for ladder in (replan_q_ladder(q, o), replan_q_retry_ladder(q, o)) if ladder]
    tried = []
    if o.replan_direct_iter > 0:
        for ladder in ladders:
            path = "direct" + (f" (q {' -> '.join(f'{v:g}' for v in ladder)})" if len(ladder) > 1 else "")
            z = _z_nd(p, zs_plan)
            for qi in ladder:
                tol_i = o.replan_tol if qi == q else max(o.replan_tol, o.replan_ladder_tol)
                r = replan_newton(p, z, qi, tol_i, o.replan_direct_iter, int_tol, o.replan_chord, counts)
                its += r.iterations
                if not r.converged:
                    tried.append(f"{path} failed at q = {qi:g}: {r.message}")
                    break
                z = r.z
            if r.converged:
                if tried:
                    path = f"{path}, after {'; '.join(tried)}"
                break
    if r is None or not r.converged:
        path = "homotopy"
        s_ok, zs_ok, prev = 0.0, zs_plan, None  # s = 0: the plan itself
        step = o.replan_step
        steps = 0
        while s_ok < 1.0:
            s_new = min(1.0, s_ok + step)
            ps = replan_problem(nominal, y_plan + s_new * (y_hat - y_plan), tau_s)
            guess = zs_ok if prev is None else zs_ok + (zs_ok - prev[1]) * (s_new - s_ok) / (s_ok - prev[0])
            r = replan_newton(
                ps, _z_nd(ps, guess), q, o.replan_tol, o.replan_max_iter, int_tol, o.replan_chord, counts
            )
            its += r.iterations
            steps += 1
            if r.converged:
                prev = (s_ok, zs_ok)
                s_ok, zs_ok = s_new, _z_si(ps, r.z)
                step *= 2.0
            else:
                step *= 0.5
                if step < o.replan_min_step:
                    r = replace(
                        r, message=f"stalled at s = {s_ok:.3g} (step < {o.replan_min_step:g}): {r.message}"
                    )
                    break
        path = f"homotopy ({steps} steps)" + (f", after {'; '.join(tried)}" if tried else "")
    dt = _time.perf_counter() - t0
    msg = f"{path}: {r.message}"
    rec = ReplanRecord(
        float(tau_s),
        bool(r.converged),
        int(its),
        float(r.residual),
        dt,
        msg,
        counts["jacobians"],
        counts["residuals"],
    )
    if not r.converged:
        return None, rec
    sol = TPBVPSolution(p, q, r.z, True, its, r.residual, (), dt, msg)
    return sol, rec


def run_closed_loop(
    nominal_solution: TPBVPSolution,
    inputs: dict,
    mode: str,
    options: ClosedLoopOptions | None = None,
    truth: TruthModel | None = None,
) -> ClosedLoopResult:
    """Fly one run (``mode`` "open" or "closed") from its random ``inputs`` (:func:`sample_inputs`).

    The nominal plan is ``nominal_solution`` (the TPBVP from the nominal initial states at t_i,
    normally the cached establishment of the scenario). Deterministic from its arguments."""
    if mode not in ("open", "closed"):
        raise InvalidInputError(f"mode must be 'open' or 'closed', got {mode!r}")
    options = options or ClosedLoopOptions()
    nominal = nominal_solution.problem
    truth = truth or GeopotentialMsisTruth(cd=nominal.model.cd, area=nominal.model.area)
    n = nominal.n_modules
    eps = np.asarray(inputs["eps_T_N"], dtype=float)
    if eps.shape != (n,):
        raise InvalidInputError(f"inputs['eps_T_N'] needs {n} entries, got shape {eps.shape}")
    t_n = nominal.model.thrust_n
    if np.any(t_n + eps <= 0):
        raise InvalidInputError(
            f"thrust error eps_T_N {eps.tolist()} makes a thrust T_n + eps <= 0 (T_n = {t_n} N)"
        )
    f_k = (t_n + eps) / t_n
    taus = [float(t) for t in inputs.get("replan_times_s", [])]
    noise = np.asarray(inputs.get("noise", np.zeros((len(taus), n, 7))), dtype=float).reshape(len(taus), n, 7)
    if taus != [float(t) for t in options.replan_times(nominal.t_f)] and mode == "closed":
        raise InvalidInputError(
            f"inputs were sampled for re-plans at {taus} s but the options re-plan at "
            f"{options.replan_times(nominal.t_f)} s: sample the inputs with the same replan_s"
        )
    t0, c0 = _time.perf_counter(), _time.process_time()
    plan = plan_from_solution(nominal_solution, 0.0, "nominal")
    y = np.array(nominal.initial_states)
    nu = np.array(nominal_solution.nu_elem)
    cuts = taus if mode == "closed" else []
    bounds = [0.0] + cuts + [nominal.t_f]
    records, switches = [], [[] for _ in range(n)]
    for j in range(len(bounds) - 1):
        seg = fly_segment(nominal, truth, plan, y, bounds[j], bounds[j + 1], f_k, law=options.flight_law)
        y = seg.truth
        for k in range(n):
            switches[k].extend(seg.switches[k])
        if j + 1 < len(bounds) - 1:
            tau = bounds[j + 1]
            y_hat = y + noise[j]
            # the previous plan, propagated to tau, is kept if the re-plan fails
            plan = Plan(tau, seg.plan_states, seg.plan_costates, plan.q, plan.source)
            sol, rec = replan(
                nominal,
                y_hat,
                tau,
                seg.plan_states,
                seg.plan_costates,
                options.replan_q or nominal_solution.q,
                nu,
                options,
            )
            records.append(rec)
            if sol is not None:
                plan = plan_from_solution(sol, tau, f"replan@{tau:g}")
                nu = np.array(sol.nu_elem)
    metrics = eq67_metrics(y, nominal)
    return ClosedLoopResult(
        mode,
        y,
        metrics,
        tuple(records),
        tuple(tuple(s) for s in switches),
        _time.perf_counter() - t0,
        truth=truth.to_json(),
        cpu_s=_time.process_time() - c0,
    )

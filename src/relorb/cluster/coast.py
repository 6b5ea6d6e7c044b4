"""Post-maneuver coast of the cluster ([MMG14], Sections II, V and VI.A), with events.

After the establishment maneuver the modules fly ballistically until the distance bounds of
Eq. 1 / Eq. 65 (D_min <= d_ij <= D_max) or the element tolerances of Eq. 2 on module 1 are
violated. :func:`coast` propagates the N modules with heyoka and records, as non-terminal events,
every crossing of d_ij = D_min, d_ij = D_max and of the Eq. 2 bounds of a_1, e_1, i_1
(osculating, Eqs. 18a-c); it also reports the secular distance trend (Section V: a least-squares
slope of d_ij(t)) and the bounds of Eqs. 6 and 9 evaluated with V_max, eta_max, eta_min of the
coast of module 1 (Eq. 7).

The force model is a parameter: ``force(x, y, z, vx, vy, vz, m) -> (ax, ay, az)`` in plain
arithmetic (numpy / heyoka). :func:`design_force` is Eq. 15b without thrust; a richer model (e.g.
from :mod:`relorb.dynamics.forces`) can be passed instead, with its own ``force_key`` for the
integrator cache.

Units: SI (m, m/s, kg, s); angles in rad.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from ..constants import SECONDS_PER_DAY
from ..errors import ConvergenceError, InvalidInputError, RelorbError
from ..orbit.elements import state_cartesian_to_elements
from ..orbit.mean_osc import osculating_to_mean
from ..orbit.secular import secular_rates_j2
from ..output import progress
from .establish import establish
from .hamiltonian import eccentricity, inclination, semi_major_axis
from .model import MAX_COAST_SAMPLES, DesignModel, design_acceleration
from .scenario import parse_cluster_scenario

_CACHE: dict = {}


def design_force(model: DesignModel):
    """Eq. 15b with T = 0 (two-body + J2 + constant-density drag), as a force callable."""
    kd = model.rho * model.cd * model.area

    def force(x, y, z, vx, vy, vz, m):
        return design_acceleration(
            x,
            y,
            z,
            vx,
            vy,
            vz,
            m,
            0.0,
            0.0,
            0.0,
            mu=model.mu,
            re=model.re,
            j2=model.j2,
            rho_cd_area=kd,
            omega=model.omega,
        )

    return force


def secular_drift(states, model: DesignModel):
    """Section V quantified: mean semi-major axes (first-order J2 osculating -> mean map of
    :mod:`relorb.orbit.mean_osc`) and the secular along-track drift of each module relative to
    module 1, ``a_1 [(d omega/dt + dM/dt)_k - (...)_1 + (dOmega/dt_k - dOmega/dt_1) cos i_1]``
    (Eq. 64 differentiated, secular J2 rates; equal ballistic coefficients cancel the drag).

    ``states`` (N, >= 6) [m, m/s]. Returns ``(mean_da_m, drift_m_per_day)`` for k = 1..N
    (module 1: zeros); a negative drift means module k falls behind module 1.
    """

    s = np.asarray(states, dtype=float)
    mean = osculating_to_mean(state_cartesian_to_elements(s[:, :6], model.mu), model.j2, model.mu, model.re)
    rates = secular_rates_j2(mean, model.j2, model.mu, model.re)
    a1, i1 = mean[0, 0], mean[0, 2]
    du = (rates[:, 4] + rates[:, 5]) - (rates[0, 4] + rates[0, 5])
    dO = rates[:, 3] - rates[0, 3]
    drift = a1 * (du + dO * math.cos(i1)) * SECONDS_PER_DAY
    return tuple(float(v) for v in mean[:, 0] - a1), tuple(float(v) for v in drift)


def pairs_of(n):
    """Index pairs (i, j), i < j, of the N modules (Eq. 1 / Eq. 65)."""
    return [(i, j) for i in range(n) for j in range(i + 1, n)]


def distance_bounds(dt_1k, dOmega_1k, v_max, eta_min, eta_max):
    """Eqs. 6 and 9: ``[lower, upper]`` [m] for every pair (i, j), i < j (module 1 = index 0), with
    Delta t_11 = Delta Omega_11 = 0, Delta t_kl = Delta t_1l - Delta t_1k and the same for Omega.
    ``v_max`` [m/s], ``eta_*`` [m] (Eq. 7) of module 1."""
    dts = [0.0] + list(dt_1k)
    dOs = [0.0] + list(dOmega_1k)
    out = []
    for i, j in pairs_of(len(dts)):
        dt = abs(dts[j] - dts[i])
        dO = abs(dOs[j] - dOs[i])
        lo = 2.0 * eta_min * math.sin(dO / 2.0) - v_max * dt
        hi = v_max * dt + 2.0 * eta_max * math.sin(dO / 2.0)
        out.append((lo, hi))
    return out


@dataclass(frozen=True)
class CoastEvent:
    """A crossing found by the event detection of :func:`coast`."""

    t_s: float
    kind: str  # "D_min", "D_max", "a", "e", "i"
    which: str  # pair "12" or bound "min"/"max"
    direction: int  # +1 increasing through the threshold, -1 decreasing


@dataclass(frozen=True)
class CoastResult:
    """A coast arc. ``t`` (M,) s, ``distances`` (P, M) m for ``pairs``; ``elements1`` (M, 3) holds
    a_1 [m], e_1, i_1 [rad] (osculating); ``bounds`` are Eqs. 6/9 per pair [m];
    ``trend_m_per_day`` the least-squares slope of each d_ij(t); ``events`` every crossing;
    ``first_violation_s`` the first time a constraint of Eq. 1/2 is violated (None if never);
    ``mean_da_m`` / ``drift_pred_m_per_day``: :func:`secular_drift` at the start of the coast;
    ``missed_crossings``: crossings of D_min / D_max seen between two samples that the event
    detection did not report (``success`` requires none: the events are the record of Eq. 1)."""

    scenario: str
    days: float
    t: np.ndarray
    distances: np.ndarray
    pairs: tuple
    elements1: np.ndarray
    bounds: tuple
    trend_m_per_day: tuple
    events: tuple
    first_violation_s: float | None
    d_min: float
    d_max: float
    compute_s: float
    mean_da_m: tuple = ()
    drift_pred_m_per_day: tuple = ()
    missed_crossings: int = 0

    @property
    def success(self):
        """The coast reached ``days`` with finite states and every distance-threshold crossing seen on
        the samples was found by the event detection (a failed integration raises instead)."""
        return bool(
            self.missed_crossings == 0
            and np.all(np.isfinite(self.distances))
            and self.t[-1] >= self.days * SECONDS_PER_DAY * (1 - 1e-12)
        )

    @property
    def message(self):
        state = (
            "within the bounds of Eqs. 1-2"
            if self.within_bounds
            else f"first violation of Eqs. 1-2 at t = {self.first_violation_s:.1f} s"
        )
        check = (
            "every sampled threshold crossing was detected"
            if self.missed_crossings == 0
            else f"{self.missed_crossings} sampled threshold crossings were NOT detected as events"
        )
        return f"coasted {self.days:g} days, {len(self.events)} events, {state}; {check}"

    @property
    def within_bounds(self):
        return self.first_violation_s is None

    def to_json(self) -> dict:
        """Keys: scenario, days, d_min_m, d_max_m, pairs, distance_initial_m, distance_min_m,
        distance_max_m, distance_final_m, trend_m_per_day, bounds_eq6_9_m ([lower, upper] per pair),
        a1_range_m, e1_range, i1_range_deg, events ([{t_s, kind, which, direction}]),
        first_violation_s (null if none), within_bounds, compute_s, mean_da_m (mean a_k - a_1),
        along_track_drift_pred_m_per_day (Section V prediction for k = 1..N, relative to module 1)."""
        d = self.distances
        return {
            "scenario": self.scenario,
            "days": float(self.days),
            "d_min_m": float(self.d_min),
            "d_max_m": float(self.d_max),
            "pairs": [f"{i + 1}{j + 1}" for i, j in self.pairs],
            "distance_initial_m": [float(v) for v in d[:, 0]],
            "distance_min_m": [float(v) for v in d.min(axis=1)],
            "distance_max_m": [float(v) for v in d.max(axis=1)],
            "distance_final_m": [float(v) for v in d[:, -1]],
            "trend_m_per_day": [float(v) for v in self.trend_m_per_day],
            "bounds_eq6_9_m": [[float(lo), float(hi)] for lo, hi in self.bounds],
            "a1_range_m": [float(self.elements1[:, 0].min()), float(self.elements1[:, 0].max())],
            "e1_range": [float(self.elements1[:, 1].min()), float(self.elements1[:, 1].max())],
            "i1_range_deg": [
                math.degrees(self.elements1[:, 2].min()),
                math.degrees(self.elements1[:, 2].max()),
            ],
            "events": [
                {"t_s": e.t_s, "kind": e.kind, "which": e.which, "direction": e.direction}
                for e in self.events
            ],
            "first_violation_s": self.first_violation_s,
            "within_bounds": self.within_bounds,
            "compute_s": float(self.compute_s),
            "mean_da_m": list(self.mean_da_m),
            "along_track_drift_pred_m_per_day": list(self.drift_pred_m_per_day),
        }


def _integrator(n, force, force_key, d_min, d_max, elem_bounds):
    key = (n, force_key, d_min, d_max, tuple(sorted(elem_bounds.items())) if elem_bounds else None)
    if key in _CACHE:
        return _CACHE[key]
    import heyoka as hy

    t0 = _time.perf_counter()
    X = [list(hy.make_vars(*[f"x{k}_{i}" for i in range(6)])) for k in range(n)]
    sys = []
    for k in range(n):
        x = X[k]
        ax, ay, az = force(x[0], x[1], x[2], x[3], x[4], x[5], hy.par[k])
        sys += [(x[0], x[3]), (x[1], x[4]), (x[2], x[5]), (x[3], ax), (x[4], ay), (x[5], az)]
    log = []
    evs = []

    def cb_factory(kind, which):
        def cb(ta, t, d_sgn):
            log.append((t, kind, which, int(d_sgn)))

        return cb

    for i, j in pairs_of(n):
        d2 = sum((X[i][c] - X[j][c]) ** 2 for c in range(3))
        name = f"{i + 1}{j + 1}"
        if d_min > 0:
            evs.append(hy.nt_event(d2 - d_min**2, cb_factory("D_min", name)))
        evs.append(hy.nt_event(d2 - d_max**2, cb_factory("D_max", name)))
    if elem_bounds:
        r1, v1 = X[0][0:3], X[0][3:6]
        mu = elem_bounds["mu"]
        funcs = {"a": semi_major_axis(r1, v1, mu), "e": eccentricity(r1, v1, mu)}
        # i from cos i = h_z / h (avoids acos in the event equation)
        hx = r1[1] * v1[2] - r1[2] * v1[1]
        hy_ = r1[2] * v1[0] - r1[0] * v1[2]
        hz = r1[0] * v1[1] - r1[1] * v1[0]
        cos_i = hz / (hx * hx + hy_ * hy_ + hz * hz) ** 0.5
        for name in ("a", "e"):
            lo, hi = elem_bounds[name]
            evs.append(hy.nt_event(funcs[name] - lo, cb_factory(name, "min")))
            evs.append(hy.nt_event(funcs[name] - hi, cb_factory(name, "max")))
        lo, hi = elem_bounds["i"]
        evs.append(hy.nt_event(cos_i - math.cos(lo), cb_factory("i", "min")))
        evs.append(hy.nt_event(cos_i - math.cos(hi), cb_factory("i", "max")))
    ta = hy.taylor_adaptive(sys, np.zeros(6 * n) + 1.0, pars=np.ones(n), nt_events=evs, compact_mode=True)
    progress(
        f"cluster: compiled coast integrator ({n} modules, {len(evs)} events) "
        f"in {_time.perf_counter() - t0:.1f} s"
    )
    _CACHE[key] = (ta, log)
    return _CACHE[key]


def _missed_crossings(dist, pairs, events, d_min, d_max):
    """Sign changes of d_ij - D on the sample grid (D = D_min if > 0, D_max) beyond the events the
    integrator reported for that pair and threshold: 0 when the event detection saw every crossing."""
    missed = 0
    for row, (i, j) in zip(dist, pairs):
        name = f"{i + 1}{j + 1}"
        for kind, d in (("D_min", d_min), ("D_max", d_max)):
            if kind == "D_min" and d <= 0:
                continue
            sampled = int(np.count_nonzero(np.diff(np.sign(row - d)) != 0))
            found = sum(1 for e in events if e.kind == kind and e.which == name)
            missed += max(0, sampled - found)
    return missed


def check_days(days, sample_s=60.0, what="days"):
    """A coast duration must be finite, long enough for two samples and at most :data:`MAX_COAST_SAMPLES`
    samples long (InvalidInputError naming ``what``)."""
    if isinstance(days, bool) or not (
        isinstance(days, (int, float)) and math.isfinite(days) and days * SECONDS_PER_DAY >= 2 * sample_s
    ):
        raise InvalidInputError(
            f"{what}: the coast must last a finite time of at least two samples "
            f"({2 * sample_s:g} s), got {days!r}"
        )
    if days * SECONDS_PER_DAY / sample_s > MAX_COAST_SAMPLES:
        limit = MAX_COAST_SAMPLES * sample_s / SECONDS_PER_DAY
        raise InvalidInputError(
            f"{what}: a coast of {days:g} days sampled every {sample_s:g} s would hold "
            f"{days * SECONDS_PER_DAY / sample_s:.3g} samples in memory; the limit is {MAX_COAST_SAMPLES:,} "
            f"samples ({limit:.0f} days): coast at most {limit:.0f} days, in several runs if needed"
        )


def coast(
    final_states,
    days,
    *,
    model: DesignModel,
    dt_1k,
    dOmega_1k,
    d_min,
    d_max,
    targets=None,
    tolerances=None,
    force=None,
    force_key=None,
    sample_s=60.0,
    scenario="",
) -> CoastResult:
    """Propagate the cluster ballistically for ``days`` from ``final_states`` (N, 7) [m, m/s, kg]
    (the end of the maneuver). ``targets`` = {a, e, i} (a_D, e_D, i_D) and ``tolerances`` = the
    Eq. 2 half-widths; both None to skip the element events. ``force``: see the module docstring
    (default :func:`design_force` of ``model``)."""
    t0 = _time.perf_counter()
    check_days(days, sample_s)
    s = np.asarray(final_states, dtype=float)
    if s.ndim != 2 or s.shape[1] != 7 or not np.all(np.isfinite(s)):
        raise InvalidInputError(
            f"final_states must be a finite (N, 7) array [m, m/s, kg], got shape {s.shape}"
        )
    n = s.shape[0]
    if force is None:
        force = design_force(model)
        force_key = ("design", model)
    elif force_key is None:
        force_key = ("custom", id(force))
    elem_bounds = None
    if targets is not None and tolerances is not None:
        elem_bounds = {k: (targets[k] - tolerances[k], targets[k] + tolerances[k]) for k in ("a", "e", "i")}
        elem_bounds["mu"] = model.mu
    ta, log = _integrator(n, force, force_key, float(d_min), float(d_max), elem_bounds)
    log.clear()
    ta.state[:] = s[:, :6].ravel()
    ta.time = 0.0
    ta.pars[:] = s[:, 6]
    tf = days * SECONDS_PER_DAY
    grid = np.arange(0.0, tf + 0.5 * sample_s, sample_s)
    res = ta.propagate_grid(grid)
    out = res[-1]
    import heyoka as hy

    if res[0] != hy.taylor_outcome.time_limit or not np.all(np.isfinite(out)):
        raise ConvergenceError(
            f"the coast integration stopped early ({res[0]}) at t = {ta.time:.1f} s "
            f"of {tf:.1f} s; no distances are reported"
        )
    X = out.reshape(grid.size, n, 6)
    prs = pairs_of(n)
    dist = np.array([np.linalg.norm(X[:, i, :3] - X[:, j, :3], axis=1) for i, j in prs])
    r1, v1 = X[:, 0, :3].T, X[:, 0, 3:6].T
    el1 = np.stack(
        [semi_major_axis(r1, v1, model.mu), eccentricity(r1, v1, model.mu), inclination(r1, v1)], axis=1
    )
    days_axis = grid / SECONDS_PER_DAY
    trend = tuple(float(np.polyfit(days_axis, d, 1)[0]) for d in dist)
    v_max = float(np.max(np.linalg.norm(X[:, 0, 3:6], axis=1)))
    eta = np.hypot(X[:, 0, 0], X[:, 0, 1])
    bounds = tuple(distance_bounds(dt_1k, dOmega_1k, v_max, float(eta.min()), float(eta.max())))
    events = tuple(CoastEvent(float(t), kind, which, d) for t, kind, which, d in sorted(log))
    missed = _missed_crossings(dist, prs, events, d_min, d_max)
    # a violation: distances outside [D_min, D_max] or module-1 elements outside Eq. 2
    viol = np.zeros(grid.size, dtype=bool)
    viol |= np.any((dist < d_min) | (dist > d_max), axis=0)
    if elem_bounds:
        for c, k in enumerate(("a", "e", "i")):
            lo, hi = elem_bounds[k]
            viol |= (el1[:, c] < lo) | (el1[:, c] > hi)
    first = None
    if np.any(viol):
        idx = int(np.argmax(viol))
        first = float(grid[idx])
        ev_times = [e.t_s for e in events if e.t_s <= first + 1e-9]
        if ev_times:
            first = max(ev_times) if idx > 0 else first
    try:
        mean_da, drift = secular_drift(s, model)
    except RelorbError:  # the mean-element map refuses e.g. the critical inclination
        mean_da, drift = (), ()
    return CoastResult(
        scenario=scenario,
        days=float(days),
        t=grid,
        distances=dist,
        pairs=tuple(prs),
        elements1=el1,
        bounds=bounds,
        trend_m_per_day=trend,
        events=events,
        first_violation_s=first,
        d_min=float(d_min),
        d_max=float(d_max),
        compute_s=_time.perf_counter() - t0,
        mean_da_m=mean_da,
        drift_pred_m_per_day=drift,
        missed_crossings=missed,
    )


def coast_scenario(name_or_path, days=None, use_cache=True, verbose=True) -> CoastResult:
    """CLI entry point of ``relorb cluster coast SCENARIO --days D``: establish (cached), then coast
    on the design model for ``days`` (default: the scenario's ``coast.days``, 30)."""

    scn = parse_cluster_scenario(name_or_path)
    d = scn.coast_days if days is None else float(days)
    check_days(d)  # before the (possibly long) establishment
    est = establish(scn, use_cache=use_cache, verbose=verbose)
    p = scn.problem
    if verbose:
        progress(f"cluster: coasting {scn.name} for {d:g} days on the design model")
    targets = None
    if scn.tolerances is not None and all(
        (p.constraints.track_a, p.constraints.track_e, p.constraints.track_i)
    ):
        targets = {"a": p.a_D, "e": p.e_D, "i": p.i_D}
    # the law that is flown (issue 11): the polished on-off law when it met its targets
    start = est.onoff.final_states if est.onoff is not None and est.onoff.success else est.final_states
    return coast(
        start,
        d,
        model=p.model,
        dt_1k=p.dt_1k,
        dOmega_1k=p.dOmega_1k,
        d_min=scn.d_min,
        d_max=scn.d_max,
        targets=targets,
        tolerances=scn.tolerances if targets else None,
        scenario=scn.name,
    )

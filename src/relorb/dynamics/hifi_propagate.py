"""High-fidelity propagation of several satellites together (heyoka batch mode), in GCRF and TT.

Each satellite obeys ``d/dt [r, v] = [v, a(r, v, t)]`` with ``a`` the sum of the force terms of a
:class:`~relorb.dynamics.force_spec.ForceSpec` (:func:`relorb.dynamics.force_spec.acceleration_terms`).
The satellites are integrated in heyoka's batch mode (Biscani & Izzo: one Taylor integrator whose
state holds ``batch_size`` copies of the system, each with its own time step, evaluated with SIMD
instructions); more satellites than a batch are run batch after batch. Satellite parameters
(``cd A / m``, ``cr A / m``) are runtime parameters, so one compiled integrator serves any cluster.

The fast path (default): the span is cut into segments (<= 1 day, aligned with the EOP nodes at 0h
UTC, :func:`relorb.dynamics.segment_env.segment_bounds`); per segment the Earth orientation and the
Sun/Moon positions are polynomials in time refreshed as runtime parameters
(:mod:`relorb.dynamics.segment_env`, fit errors measured per segment and reported). ``exact=True``
puts the exact series inside the ODE instead (the reference; ~20x slower).

Shadow boundaries (umbra / penumbra of the SRP shadow model) are heyoka *terminal* events whose
callback lets the integration continue: the step that reaches a boundary ends exactly on it, so no
Taylor step straddles the kink of the shadow function (measured in issue 10: 13.9 m/day of error
otherwise). Every crossing is counted (``eclipse_crossings``).

| quantity              | unit                      |
|-----------------------|---------------------------|
| states                | m, m/s, GCRF              |
| t (samples)           | s TT since J2000.0        |
| epochs in/out         | UTC ISO strings (ms)      |
| tol                   | heyoka relative/absolute tolerance |
| elapsed_s             | wall-clock seconds of the integration (fits included, JIT excluded) |
"""

from __future__ import annotations

import math
import os
import threading
import time
from dataclasses import dataclass
from dataclasses import field as _field

import numpy as np

from ..errors import InvalidInputError, RelorbError
from .force_spec import ForceSpec, shadow_events, total_acceleration

DEFAULT_TOL = 1e-12
SAT_PARS = 2  # hy.par[0] = cd A / m, hy.par[1] = cr A / m
VELOCITY_SCALE_S = 1000.0
"""The ODE's velocity variables are u = v * VELOCITY_SCALE_S [m]: heyoka's error control applies one
tolerance to the max-norm of the whole state (~7e6 m in LEO), which would let the velocity (~7.5e3 m/s)
err by tol * 7e6 m/s per step; with u of the size of r, velocity errors are held to ~1/1000 of that.
Measured (4 x 4 gravity + dual-cone SRP, half a day, 1e-12 vs 1e-15): 0.81 m without the scaling."""
_SCALE = np.array([1.0, 1.0, 1.0, VELOCITY_SCALE_S, VELOCITY_SCALE_S, VELOCITY_SCALE_S])


@dataclass(frozen=True)
class Satellite:
    """One satellite of a high-fidelity propagation.

    | field        | unit            |
    |--------------|-----------------|
    | name         | -               |
    | state_gcrf_m | m, m/s (GCRF, at the epoch) |
    | mass_kg      | kg              |
    | cd           | -               |
    | drag_area_m2 | m^2             |
    | cr           | -               |
    | srp_area_m2  | m^2             |
    """

    name: str
    state_gcrf_m: tuple
    mass_kg: float = 1.0
    cd: float = 2.2
    drag_area_m2: float = 0.0
    cr: float = 1.0
    srp_area_m2: float = 0.0

    def __post_init__(self):
        s = np.asarray(self.state_gcrf_m, dtype=float)
        if s.shape != (6,) or not np.all(np.isfinite(s)):
            raise InvalidInputError(
                f"satellite {self.name!r}: state_gcrf_m must be 6 finite numbers "
                f"[x, y, z, vx, vy, vz] in m and m/s, got {self.state_gcrf_m!r}"
            )
        if np.linalg.norm(s[:3]) < 6.3e6:
            raise InvalidInputError(
                f"satellite {self.name!r}: |r| = {np.linalg.norm(s[:3]) / 1e3:.1f} km is inside "
                "the Earth; give a GCRF position in metres"
            )
        object.__setattr__(self, "state_gcrf_m", tuple(float(c) for c in s))
        for k in ("mass_kg", "cd", "drag_area_m2", "cr", "srp_area_m2"):
            val = getattr(self, k)
            if (
                isinstance(val, bool)
                or not isinstance(val, (int, float))
                or not math.isfinite(val)
                or val < 0
            ):
                raise InvalidInputError(
                    f"satellite {self.name!r}: {k} must be a finite number >= 0, got {val!r}"
                )
            object.__setattr__(self, k, float(val))
        if self.mass_kg <= 0:
            raise InvalidInputError(f"satellite {self.name!r}: mass_kg must be > 0, got {self.mass_kg}")

    @property
    def drag_k(self) -> float:
        """cd * drag_area / mass [m^2/kg]."""
        return self.cd * self.drag_area_m2 / self.mass_kg

    @property
    def srp_k(self) -> float:
        """cr * srp_area / mass [m^2/kg]."""
        return self.cr * self.srp_area_m2 / self.mass_kg

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "state_gcrf_m": list(self.state_gcrf_m),
            "mass_kg": self.mass_kg,
            "cd": self.cd,
            "drag_area_m2": self.drag_area_m2,
            "cr": self.cr,
            "srp_area_m2": self.srp_area_m2,
        }


@dataclass(frozen=True)
class HifiResult:
    """Result of :func:`propagate_hifi`.

    | field             | shape / type   | unit / meaning                                   |
    |-------------------|----------------|--------------------------------------------------|
    | success, message  | bool, str      | every batch reached the final time with finite states |
    | epoch_utc, final_epoch_utc | str   | UTC ISO (ms)                                     |
    | t0_tt_s, t1_tt_s  | float          | TT s since J2000.0                               |
    | names             | tuple of str   | satellites, in input order                       |
    | final_states      | (k, 6)         | m, m/s GCRF at t1 (at the time reached if not success) |
    | t_samples         | (n,)           | TT s of the samples (every sample_s from t0)     |
    | states            | (n, k, 6)      | sampled states                                   |
    | steps             | int            | Taylor steps, summed over the satellites         |
    | eclipse_crossings | (k,) ints      | shadow-boundary crossings per satellite          |
    | elapsed_s         | float          | wall-clock integration time (JIT excluded)       |
    | jit_s             | float          | compilation time of this call (0 when cached)    |
    | stats             | dict           | tol, batch size, segments, worst fit errors, ... |
    """

    success: bool
    message: str
    epoch_utc: str
    final_epoch_utc: str
    t0_tt_s: float
    t1_tt_s: float
    names: tuple
    final_states: np.ndarray
    t_samples: np.ndarray
    states: np.ndarray
    steps: int
    eclipse_crossings: tuple
    elapsed_s: float
    jit_s: float
    force_model: dict
    stats: dict = _field(default_factory=dict)

    @property
    def days(self) -> float:
        return (self.t1_tt_s - self.t0_tt_s) / 86400.0

    def to_json(self) -> dict:
        return {
            "success": self.success,
            "message": self.message,
            "epoch_utc": self.epoch_utc,
            "final_epoch_utc": self.final_epoch_utc,
            "days": self.days,
            "force_model": self.force_model,
            "satellites": list(self.names),
            "final_states_m": self.final_states.tolist(),
            "elapsed_s": self.elapsed_s,
            "steps": int(self.steps),
            "eclipse_crossings": int(sum(self.eclipse_crossings)),
            "eclipse_crossings_per_satellite": [int(c) for c in self.eclipse_crossings],
            "samples": int(self.t_samples.size),
            "stats": self.stats,
        }


class _Crossings:
    """Terminal-event callback: count the crossing of batch element ``idx`` and continue."""

    def __init__(self, batch_size):
        self.n = [0] * batch_size

    def __call__(self, ta, d_sgn, idx):
        self.n[idx] += 1
        return True


_CACHE: dict = {}
_CACHE_LOCK = threading.Lock()


def _build(spec: ForceSpec, batch_size: int, tol: float, exact: bool, compact_mode: bool):
    """(integrator, layout, n_events, lock, jit seconds) for a configuration, cached."""
    key = (spec, batch_size, tol, exact, compact_mode)
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
    if hit is not None:
        return hit[:4] + (0.0,)
    import heyoka as hy

    from .segment_env import ExactEnvironment, ParLayout, SegmentEnvironment

    x, y, z, ux, uy, uz = hy.make_vars("x", "y", "z", "ux", "uy", "uz")
    vx, vy, vz = ux * (1.0 / VELOCITY_SCALE_S), uy * (1.0 / VELOCITY_SCALE_S), uz * (1.0 / VELOCITY_SCALE_S)
    layout = ParLayout(offset=SAT_PARS)
    env = ExactEnvironment(spec) if exact else SegmentEnvironment(layout)
    sat = {"drag_k": hy.par[0], "srp_k": hy.par[1]}
    acc = total_acceleration(spec, (x, y, z), (vx, vy, vz), hy.time, sat, env)
    T = VELOCITY_SCALE_S
    sys_ = [(x, vx), (y, vy), (z, vz), (ux, T * acc[0]), (uy, T * acc[1]), (uz, T * acc[2])]
    evs = shadow_events(spec, (x, y, z), env)
    npar = SAT_PARS + (0 if exact else layout.size)
    t0 = time.perf_counter()
    direction = {-1: hy.event_direction.negative, 1: hy.event_direction.positive}
    t_events = [hy.t_event_batch(e, callback=_Crossings(batch_size), direction=direction[d]) for e, d in evs]
    ta = hy.taylor_adaptive_batch(
        sys_, np.zeros((6, batch_size)), tol=tol, compact_mode=compact_mode, t_events=t_events
    )
    if ta.pars.shape[0] > npar:
        raise RelorbError(f"internal: the ODE uses {ta.pars.shape[0]} runtime parameters, expected <= {npar}")
    jit = time.perf_counter() - t0
    entry = (ta, layout if not exact else None, len(evs), threading.Lock())
    with _CACHE_LOCK:
        _CACHE.setdefault(key, entry)
        entry = _CACHE[key]
    return entry + (jit,)


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def default_batch_size(k: int, threads: int | None = None) -> int:
    """Satellites per heyoka batch for ``k`` satellites on ``threads`` threads (None: :func:`usable_cpus`):
    ``min(SIMD width, ceil(k / min(k, threads)))``, so that the batches keep every thread busy.

    Measured (2026-12-22, issue 11: the three Table 2 modules under the 21 x 21 coasting model, AVX2, SIMD
    width 4): a step costs ~0.72 ms for a batch of 2 and ~1.14 ms for a batch of 3 or 4, so one batch of 3
    on one core ran 1.07 s per simulated day and two batches of 2 on two cores 0.72 s (1.5x faster in wall
    clock, 1.27x the CPU). The batch lanes are independent: the states agree (bit for bit in that run)."""
    import heyoka as hy

    simd = int(hy.recommended_simd_size())
    workers = max(1, min(k, usable_cpus() if threads is None else int(threads)))
    return max(1, min(simd, -(-k // workers)))


def sample_times(t0: float, t1: float, sample_s: float | None) -> np.ndarray:
    """TT seconds t0, t0 + sample_s, ... <= t1 (plus t1 if the grid misses it by more than 1 ms);
    empty without ``sample_s``."""
    if sample_s is None:
        return np.zeros(0)
    if not (isinstance(sample_s, (int, float)) and math.isfinite(sample_s) and sample_s > 0):
        raise InvalidInputError(f"sample_s must be a positive number of seconds, got {sample_s!r}")
    n = int(math.floor((t1 - t0) / sample_s + 1e-9))
    ts = t0 + sample_s * np.arange(n + 1)
    if t1 - ts[-1] > 1e-3:
        ts = np.append(ts, t1)
    return ts


def _check_data_span(spec: ForceSpec, t0: float, t1: float):
    from .earth_orientation import check_eop_span

    check_eop_span(t0, t1, spec.eop_data(), allow_predicted=spec.allow_predicted)
    if spec.drag == "nrlmsise00":
        from .spaceweather import check_span, resolve

        check_span(resolve(spec.space_weather_file), t0, t1, spec.allow_predicted)
    elif spec.drag == "jb08":
        from .spaceweather import check_jb08_span, read_jb08_files

        check_jb08_span(read_jb08_files(), t0, t1)


def propagate_hifi(
    spec: ForceSpec,
    satellites,
    epoch_utc: str,
    days: float,
    *,
    sample_s: float | None = None,
    tol: float = DEFAULT_TOL,
    exact: bool = False,
    batch_size: int | None = None,
    compact_mode: bool = True,
    progress: bool | None = None,
    segment_s: float | None = None,
    threads: int | None = None,
) -> HifiResult:
    """Propagate ``satellites`` (a sequence of :class:`Satellite`) under ``spec`` from ``epoch_utc``
    for ``days`` days.

    | argument     | meaning                                                                       |
    |--------------|-------------------------------------------------------------------------------|
    | spec         | :class:`~relorb.dynamics.force_spec.ForceSpec`                                |
    | satellites   | states at the epoch (GCRF), masses, areas, coefficients                      |
    | epoch_utc    | UTC ISO string                                                                |
    | days         | span [days of 86400 s], > 0                                                   |
    | sample_s     | sampling interval [s] of ``states`` (None: final states only)                 |
    | tol          | heyoka tolerance (1e-12: 0.4 m/day from 1e-15 in DESIGN.md's measurement)     |
    | exact        | exact series inside the ODE instead of the per-segment polynomials (slow)     |
    | batch_size   | satellites per heyoka batch (default: :func:`default_batch_size`)             |
    | compact_mode | heyoka compact mode (the 21 x 21 models need it: > 400 s JIT without)         |
    | progress     | progress lines on stderr (default: for spans over 3 days)                     |
    | segment_s    | maximum segment length [s] of the fast path (default 86400)                   |
    | threads      | batches run in parallel threads (default: up to the number of CPUs)           |

    Returns a frozen :class:`HifiResult`; a failed integration is ``success=False`` with the reason
    (never raised past, never returned as success). Bad input raises InvalidInputError.
    """
    import heyoka as hy

    from ..output import progress as _progress
    from .segment_env import SEGMENT_MAX_S, fit_segment, segment_bounds
    from .timescales import tt_seconds_from_utc, utc_from_tt_seconds

    if not isinstance(spec, ForceSpec):
        raise InvalidInputError(f"spec must be a ForceSpec, got {type(spec).__name__}")
    sats = list(satellites)
    if not sats or not all(isinstance(s, Satellite) for s in sats):
        raise InvalidInputError("satellites must be a non-empty sequence of Satellite")
    if isinstance(days, bool) or not isinstance(days, (int, float)) or not (0 < days < float("inf")):
        raise InvalidInputError(f"days must be a positive finite number, got {days!r}")
    if not (isinstance(tol, float) and 1e-18 < tol < 1e-3):
        raise InvalidInputError(f"tol must be a float in (1e-18, 1e-3), got {tol!r}")
    k = len(sats)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise InvalidInputError(f"threads must be a positive integer or None, got {threads!r}")
    B = default_batch_size(k, threads) if batch_size is None else int(batch_size)
    if B < 1:
        raise InvalidInputError(f"batch_size must be >= 1, got {batch_size!r}")
    seg_max = SEGMENT_MAX_S if segment_s is None else float(segment_s)
    if not 60.0 <= seg_max <= SEGMENT_MAX_S:
        raise InvalidInputError(f"segment_s must be in [60, 86400] s, got {segment_s!r}")
    t0 = tt_seconds_from_utc(epoch_utc)
    t1 = t0 + float(days) * 86400.0
    _check_data_span(spec, t0, t1)
    if progress is None:
        progress = days > 3.0
    ts_samples = sample_times(t0, t1, sample_s)
    segs = segment_bounds(t0, t1, spec.eop_data(), seg_max)
    ta, layout, n_events, lock, jit = _build(spec, B, tol, exact, compact_mode)
    n_batches = math.ceil(k / B)
    states = np.full((ts_samples.size, k, 6), np.nan)
    final = np.full((k, 6), np.nan)
    crossings = [0] * k
    steps = 0
    ok, msg = True, "reached the final epoch"
    t_reached = t1
    fit_worst = {"rotation_rad": 0.0, "sun_m": 0.0, "moon_m": 0.0, "tide_step2": 0.0}
    fits = {}
    if layout is not None:  # compile the fits' numeric functions now: JIT, not integration time
        from .earth_orientation import rotation_gcrf_to_itrf
        from .ephemerides import sun_moon_numeric
        from .segment_env import era_pm

        w = time.perf_counter()
        rotation_gcrf_to_itrf(t0, spec.eop_data())
        era_pm(spec.eop_data(), np.array([t0]))
        sun_moon_numeric(t0, sun_thresh=spec.sun_thresh, moon_thresh=spec.moon_thresh)
        jit += time.perf_counter() - w
    wall0 = time.perf_counter()
    if layout is not None:  # all segment fits first (shared by the batches, checked each)
        for si, (a, bnd) in enumerate(segs):
            fit = fit_segment(spec, a, bnd, layout, check=True)
            fits[si] = fit
            fit_worst["rotation_rad"] = max(fit_worst["rotation_rad"], fit.rotation_error_rad)
            fit_worst["sun_m"] = max(fit_worst["sun_m"], fit.sun_error_m)
            fit_worst["moon_m"] = max(fit_worst["moon_m"], fit.moon_error_m)
            fit_worst["tide_step2"] = max(fit_worst["tide_step2"], fit.tide2_error)

    def run_batch(tb, b):
        """Integrate batch b on integrator tb; fills its columns of states/final/crossings.
        Returns (steps, ok, message, time reached)."""
        idx = list(range(b * B, min(k, (b + 1) * B)))
        cols = idx + [idx[-1]] * (B - len(idx))  # pad with copies of the last satellite
        nsteps = 0
        tb.set_time(np.full(B, t0))
        tb.state[:] = (np.array([sats[j].state_gcrf_m for j in cols]) * _SCALE).T
        npar = tb.pars.shape[0]
        for row, val in ((0, "drag_k"), (1, "srp_k")):
            if row < npar:
                tb.pars[row, :] = [getattr(sats[j], val) for j in cols]
        events = list(tb.t_events) if n_events else []
        for ev in events:
            ev.callback.n = [0] * B
        for si, (a, bnd) in enumerate(segs):
            if layout is not None and npar > SAT_PARS:  # a model may use no segment parameter at all
                tb.pars[SAT_PARS:, :] = fits[si].pars[: npar - SAT_PARS, None]
            sel = (ts_samples >= a) & (ts_samples <= bnd) if ts_samples.size else None
            want = sel is not None and bool(np.any(sel))
            try:
                ret = tb.propagate_until(bnd, c_output=want)
            except (RuntimeError, ValueError) as exc:  # heyoka's errors on invalid states: report them
                return nsteps, False, f"heyoka failed in segment {si} of batch {b}: {exc}", a
            outcomes = tb.propagate_res
            for col in range(len(idx)):
                nsteps += int(outcomes[col][3])
            bad = [str(o[0]) for o in outcomes[: len(idx)] if o[0] != hy.taylor_outcome.time_limit]
            if bad or not np.all(np.isfinite(tb.state)):
                tr = np.asarray(tb.time, dtype=float)
                msg_b = (
                    f"integration stopped before {utc_from_tt_seconds(bnd, allow_beyond_leap_table=True)} "
                    f"UTC (segment {si}, satellites {[sats[j].name for j in idx]}): "
                    f"{bad or 'non-finite state'}"
                )
                return nsteps, False, msg_b, float(np.min(tr)) if np.all(np.isfinite(tr)) else a
            if want:
                out = ret[0](np.repeat(ts_samples[sel][:, None], B, axis=1))  # (n, 6, B)
                for col, j in enumerate(idx):
                    states[sel, j, :] = out[:, :, col] / _SCALE
            if progress and (si % max(1, len(segs) // 10) == 0 or si == len(segs) - 1):
                _progress(
                    f"propagate: batch {b + 1}/{n_batches}, day {(bnd - t0) / 86400:.1f}/{days:g}, "
                    f"{nsteps} steps, {time.perf_counter() - wall0:.1f} s"
                )
        for col, j in enumerate(idx):
            final[j] = tb.state[:, col] / _SCALE
            crossings[j] = sum(ev.callback.n[col] for ev in events)
        return nsteps, True, "", t1

    n_workers = max(1, min(n_batches, usable_cpus() if threads is None else int(threads)))
    with lock:
        if n_workers == 1:
            results = [run_batch(ta, b) for b in range(n_batches)]
        else:  # heyoka releases the GIL while it integrates
            import copy
            from concurrent.futures import ThreadPoolExecutor

            tas = [ta] + [copy.deepcopy(ta) for _ in range(n_workers - 1)]
            results = [None] * n_batches

            def worker(w):
                for b in range(w, n_batches, n_workers):
                    results[b] = run_batch(tas[w], b)

            with ThreadPoolExecutor(n_workers) as ex:
                list(ex.map(worker, range(n_workers)))
    for nst, ok_b, msg_b, tr in results:
        steps += nst
        if not ok_b and ok:
            ok, msg, t_reached = False, msg_b, tr
        elif not ok_b:
            t_reached = min(t_reached, tr)
    elapsed = time.perf_counter() - wall0
    if ok and ts_samples.size and not np.all(np.isfinite(states)):
        ok, msg = False, "some samples are not finite"
    stats = {
        "tol": tol,
        "batch_size": B,
        "batches": n_batches,
        "threads": n_workers,
        "segments": len(segs),
        "exact": bool(exact),
        "compact_mode": bool(compact_mode),
        "shadow_event_functions": n_events,
    }
    if layout is not None:
        stats["segment_fit_max_error"] = fit_worst
        stats["segment_fits_checked"] = len(fits)
    return HifiResult(
        success=ok,
        message=msg,
        epoch_utc=utc_from_tt_seconds(t0),
        final_epoch_utc=utc_from_tt_seconds(t_reached, allow_beyond_leap_table=True),
        t0_tt_s=t0,
        t1_tt_s=t_reached,
        names=tuple(s.name for s in sats),
        final_states=final,
        t_samples=ts_samples,
        states=states,
        steps=steps,
        eclipse_crossings=tuple(crossings),
        elapsed_s=elapsed,
        jit_s=jit,
        force_model=spec.to_json(),
        stats=stats,
    )


def clear_cache() -> None:
    """Drop the compiled integrators (tests that count compilations)."""
    with _CACHE_LOCK:
        _CACHE.clear()


__all__ = [
    "DEFAULT_TOL",
    "HifiResult",
    "RelorbError",
    "Satellite",
    "clear_cache",
    "propagate_hifi",
    "default_batch_size",
    "sample_times",
    "usable_cpus",
]

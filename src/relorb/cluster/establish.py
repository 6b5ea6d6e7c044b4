"""The establishment maneuver of a cluster scenario ([MMG14] Section VI.A), cached on disk.

:func:`establish_scenario` parses the scenario, runs the continuation of
:func:`relorb.cluster.continuation.solve_continuation` (or resumes it from the cache), samples the
solution and computes what the paper reports: propellant per module, final masses, the terminal
metrics of Eq. 67, thrust / disposal arcs and Theorem 1's a_k(t_f) > a_1(t_f).

Cache: one JSON file per problem in ``$RELORB_CACHE_DIR`` (default ``~/.cache/relorb/cluster``),
written atomically (temp file + ``os.replace``) after every converged continuation step, so an
interrupted run resumes from its last q. The file name is ``establish-<sha256 of the problem>.json``
only (never the scenario's ``name``: a name cannot place a file outside the cache root). A file read
back is data, not trust (:func:`load_checkpoint`): its size, JSON form, version, problem hash, the
shape and finiteness of ``z``, the range of ``q`` are checked and the boundary residual is
re-evaluated with the current code before it is used. A cache directory that cannot be written
(read-only, full) costs the resume, never the result: a warning on stderr, and the solve goes on.
"""

from __future__ import annotations

import hashlib
import json
import os
import time as _time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RelorbError
from ..output import progress, write_atomic
from ..result import fields_json
from .continuation import ContinuationStep, TPBVPSolution, default_schedule, solve_continuation
from .hamiltonian import semi_major_axis, terminal_metrics
from .problem import module_params_canonical, params_from_pars
from .scenario import ClusterScenario, parse_cluster_scenario
from .shooting import propagate_modules, shooting_residual
from .trajectory import Trajectory, on_arcs, sample_solution

CACHE_VERSION = 3
#: Largest checkpoint file read back (bytes); the bundled case writes ~1 kB.
MAX_CHECKPOINT_BYTES = 1 << 20


def cache_dir() -> Path:
    """Where establishment solutions are cached: ``$RELORB_CACHE_DIR`` or ``~/.cache/relorb/cluster``."""
    return Path(os.environ.get("RELORB_CACHE_DIR", Path.home() / ".cache" / "relorb" / "cluster"))


def _problem_key(scn: ClusterScenario) -> str:
    """SHA-256 (hex) of everything that defines the solution: model, initial states, t_f, Eq. 19 offsets,
    targets, constraints, disposal weight and the continuation range (not the scenario's name)."""
    p = scn.problem
    blob = json.dumps(
        {
            "v": CACHE_VERSION,
            "model": repr(p.model),
            "y0": np.asarray(p.initial_states).tolist(),
            "tf": p.t_f,
            "dt": p.dt_1k,
            "dO": p.dOmega_1k,
            "targets": [p.a_D, p.e_D, p.i_D],
            "cs": repr(p.constraints),
            "eps": p.disposal_preference,
            "q": scn.q_final,
            "q0": scn.q_start,
            **({"rel": p.relative_model} if p.relative_model != "paper" else {}),
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()


def checkpoint_path(scn: ClusterScenario, root=None) -> Path:
    """The cache file of a scenario's problem: ``root / establish-<hash>.json`` (root: :func:`cache_dir`)."""
    return Path(cache_dir() if root is None else root) / f"establish-{_problem_key(scn)}.json"


def load_checkpoint(scn: ClusterScenario, path, tol=1e-10):
    """A verified checkpoint ``(z, q, iterations, solve_s, steps)`` or None (with the reason) if the file is
    absent, unreadable, malformed, for another problem, or does not solve the problem at its q.

    Checks: size <= MAX_CHECKPOINT_BYTES; a JSON object of version CACHE_VERSION and this problem's hash;
    ``z`` a list of ``n_unknowns`` finite floats; ``q`` finite in [q_start, q_final]; then the canonical
    shooting residual re-evaluated at (z, q) with the current code must be finite and <= 10 tol (a margin
    of 10 over the solver's tol for the round-off of a fresh integration: the bundled case re-evaluates
    to 1.4e-11 with tol 1e-10)."""
    path = Path(path)
    try:
        if not path.is_file():
            return None, "no checkpoint"
        if path.stat().st_size > MAX_CHECKPOINT_BYTES:
            return None, f"larger than {MAX_CHECKPOINT_BYTES} bytes"
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        return None, f"unreadable ({type(exc).__name__})"
    p = scn.problem
    if not isinstance(data, dict) or data.get("v") != CACHE_VERSION or data.get("key") != _problem_key(scn):
        return None, "another version or problem"
    z, q = data.get("z"), data.get("q")
    if (
        not isinstance(z, list)
        or len(z) != p.n_unknowns
        or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in z)
    ):
        return None, f"z is not a list of {p.n_unknowns} numbers"
    z = np.array(z, dtype=float)
    if not np.all(np.isfinite(z)):
        return None, "z is not finite"
    if (
        not isinstance(q, (int, float))
        or isinstance(q, bool)
        or not np.isfinite(q)
        or not scn.q_start * (1 - 1e-12) <= q <= scn.q_final * (1 + 1e-12)
    ):
        return None, "q out of the continuation range"
    it, solve_s = data.get("iterations", 0), data.get("solve_s", 0.0)
    if not isinstance(it, int) or isinstance(it, bool) or it < 0:
        it = 0
    if not isinstance(solve_s, (int, float)) or not np.isfinite(solve_s) or solve_s < 0:
        solve_s = 0.0
    steps = ()
    raw = data.get("steps", [])
    if isinstance(raw, list):
        try:
            steps = tuple(ContinuationStep(float(a), int(b), float(c), bool(d)) for a, b, c, d in raw)
        except (TypeError, ValueError):
            steps = ()
    try:
        F, _ = shooting_residual(p, z, float(q), with_jac=False)
    except (RelorbError, ArithmeticError, ValueError) as exc:
        return None, f"the residual cannot be evaluated ({type(exc).__name__})"
    res = float(np.max(np.abs(F)))
    if not np.isfinite(res) or res > 10 * tol:
        return None, f"does not solve the problem (boundary residual {res:.2e} > {10 * tol:.0e})"
    return (z, float(q), it, float(solve_s), steps), "verified"


class _Checkpointer:
    """Writes checkpoints; a cache that cannot be written is reported once and then left alone."""

    def __init__(self, path: Path, enabled: bool, verbose: bool):
        self.path, self.enabled, self.verbose = path, enabled, verbose

    def write(self, doc: dict) -> None:
        if not self.enabled:
            return
        try:
            write_atomic(self.path, json.dumps(doc))
        except (OSError, ValueError) as exc:
            self.enabled = False
            progress(
                f"cluster: warning: cannot write the cache {self.path.parent} "
                f"({getattr(exc, 'strerror', None) or exc}); the solve goes on without checkpoints "
                "(set RELORB_CACHE_DIR to a writable directory to keep them)"
            )


@dataclass(frozen=True)
class EstablishmentResult:
    """Outcome of an establishment maneuver (all SI).

    | field            | meaning                                                      | unit |
    |------------------|--------------------------------------------------------------|------|
    | scenario         | scenario name                                                |      |
    | solution         | :class:`TPBVPSolution` at the last q                         |      |
    | trajectory       | :class:`Trajectory` sampled on a uniform grid                |      |
    | final_states     | (N, 7) [r, v, m] at t_f                                      | m, m/s, kg |
    | propellant_kg    | m_k(t_i) - m_k(t_f) (thrust + disposal)                      | kg   |
    | metrics          | Eq. 67: dr_m, dv_mps, dm_kg (k = 2..N)                       |      |
    | thrust_arcs_s    | per module, [[t_on, t_off], ...] where sigma > 1/2           | s    |
    | disposal_arcs_s  | per module, where gamma > 1/2                                | s    |
    | a_final_m        | osculating a_k(t_f) (Eq. 18a)                                | m    |
    | theorem1         | a_k(t_f) > a_1(t_f) for every k >= 2                         |      |
    | onoff_fraction   | per module, fraction of time with sigma and gamma within 1e-2 of 0 or 1 | - |
    | from_cache       | whether the solution was read from the cache                 |      |
    | singular_fraction | per module, fraction of time with sigma or gamma in (1e-2, 1 - 1e-2) | - |
    | degenerate       | some module is singular at q_final (None below SINGULAR_MIN_Q) |      |
    | onoff            | the flown on-off law after the switching-time polish (or None) |      |
    | command_profile  | per module, the flown law as commands (:func:`relorb.cluster.onoff.command_profile`) | |
    | onoff_attempted  | the polish was started (it may have failed: ``onoff`` None)   |      |

    ``success`` is the TPBVP's convergence (``tpbvp_success``) *and*, when the on-off polish was run, the flown
    law meeting its targets (``onoff_success``: 1 cm, 1e-5 m/s, 1 mg; None when the polish was not run).
    ``flown_final_states`` / ``flown_propellant_kg``: the law that is flown (the polished on-off law when it
    met its targets, else the smoothed law of the continuation).
    """  # noqa: E501  wide table in the docstring

    scenario: str
    solution: TPBVPSolution
    trajectory: Trajectory
    final_states: np.ndarray
    propellant_kg: tuple
    metrics: dict
    thrust_arcs_s: tuple
    disposal_arcs_s: tuple
    a_final_m: tuple
    theorem1: bool
    onoff_fraction: tuple
    from_cache: bool = False
    #: per module, fraction of the maneuver with sigma or gamma strictly inside (1e-2, 1 - 1e-2)
    singular_fraction: tuple = ()
    #: a module is singular (``degenerate``): assessed only at q >= SINGULAR_MIN_Q, else None
    degenerate: bool | None = None
    #: the flown on-off law (:class:`relorb.cluster.onoff.OnOffPolish`) or None (``onoff_message`` says why)
    onoff: object = None
    onoff_message: str = ""
    command_profile: tuple = ()
    onoff_attempted: bool = False

    @property
    def converged(self):
        """The TPBVP (smoothed law) converged (the continuation's own flag; see ``success``)."""
        return self.solution.converged

    @property
    def tpbvp_success(self) -> bool:
        """The TPBVP continuation converged to its tolerance (the smoothed law of Eqs. 36-37)."""
        return bool(self.solution.converged)

    @property
    def onoff_success(self) -> bool | None:
        """The flown on-off law meets its targets (1 cm, 1e-5 m/s, 1 mg); False if the polish was run and
        failed or missed them; None if it was not run (q below SINGULAR_MIN_Q or ``polish=False``)."""
        if not self.onoff_attempted:
            return None
        return bool(self.onoff is not None and self.onoff.success)

    @property
    def success(self) -> bool:
        """TPBVP converged and, when the on-off polish was run, the flown law meets its targets."""
        return self.tpbvp_success and self.onoff_success is not False

    @property
    def flown_final_states(self) -> np.ndarray:
        """(N, 7) end states of the law that is flown: the polished on-off law when it met its targets,
        else the smoothed law (m, m/s, kg)."""
        return self.onoff.final_states if self.onoff_success else self.final_states

    @property
    def flown_propellant_kg(self) -> tuple:
        """Per module, m_k(t_i) - m_k(t_f) of the law that is flown (kg)."""
        m0 = self.solution.problem.initial_states[:, 6]
        return tuple(float(v) for v in m0 - self.flown_final_states[:, 6])

    @property
    def message(self):
        return self.solution.message

    def to_json(self) -> dict:
        """``{"scenario", "success", "tpbvp_success", "converged", "q_final", "iterations", "solve_s",
        "boundary_residual", "propellant_kg", "final_mass_kg", "metrics": {"dr_m", "dv_mps", "dm_kg"},
        "thrust_arcs_s", "disposal_arcs_s", "a_final_m"}``; boundary_residual is the max-norm of the canonical
        shooting residual (see :mod:`relorb.cluster.shooting`)."""
        s = self.solution
        return {
            "scenario": self.scenario,
            "success": bool(self.success),
            "tpbvp_success": bool(self.tpbvp_success),
            "converged": bool(s.converged),
            "q_final": float(s.q),
            "iterations": int(s.iterations),
            "solve_s": float(s.solve_s),
            "boundary_residual": float(s.boundary_residual),
            "propellant_kg": [float(v) for v in self.propellant_kg],
            "final_mass_kg": [float(v) for v in self.final_states[:, 6]],
            "metrics": {k: [float(x) for x in v] for k, v in self.metrics.items()},
            "thrust_arcs_s": [list(map(list, a)) for a in self.thrust_arcs_s],
            "disposal_arcs_s": [list(map(list, a)) for a in self.disposal_arcs_s],
            "a_final_m": [float(v) for v in self.a_final_m],
            **self._onoff_json(),
        }

    def _onoff_json(self) -> dict:
        """The keys of the flown on-off law (issue 11): ``onoff_residual_m``, ``onoff_residual_mps`` (largest
        Eq. 19 miss over k = 2..N), ``onoff_mass_spread_kg`` (Eq. 20 miss), ``onoff_propellant_kg``,
        ``onoff_success`` (targets 1 cm, 1e-5 m/s, 1 mg met; false when the polish failed, null when it did
        not run), ``onoff_message``, ``degenerate``, ``singular_modules`` (1-based) and ``command_profile``;
        the others null when the polish did not run or failed."""
        o = self.onoff
        sing = (
            [k + 1 for k, f in enumerate(self.singular_fraction) if f > SINGULAR_FRACTION]
            if self.degenerate is not None
            else None
        )
        return {
            "onoff_residual_m": None if o is None else float(o.residual_m),
            "onoff_residual_mps": None if o is None else float(o.residual_mps),
            "onoff_mass_spread_kg": None if o is None else float(o.mass_spread_kg),
            "onoff_propellant_kg": None
            if o is None
            else [float(v) for v in self.solution.problem.initial_states[:, 6] - o.final_states[:, 6]],
            "onoff_success": self.onoff_success,
            "onoff_message": self.onoff_message,
            "degenerate": self.degenerate,
            "singular_modules": sing,
            "command_profile": list(self.command_profile) if o is not None else None,
        }


#: A module is *singular* (the degenerate case of Eq. 17 + Eq. 20) when its sigma or gamma stays strictly
#: inside (1e-2, 1 - 1e-2) for more than this fraction of the maneuver at q >= SINGULAR_MIN_Q. Measured at
#: q = 1e6, eps = 0: DSM2 of Table 2 1.0 (gamma singular throughout); Sec. VI.B at most 0.001 (the
#: switching transitions only). 0.05 sits between them with a factor 20 on either side.
SINGULAR_FRACTION = 0.05
#: Below this q every smoothed throttle is partly interior and singularity cannot be told apart; the
#: on-off polish is not started either (at q = 10 the on-off arcs read from the smoothed law have a
#: different structure from the flown optimum; from q = 1e3 the polish converges, measured).
SINGULAR_MIN_Q = 1e4


def summarize(
    scn: ClusterScenario, sol: TPBVPSolution, from_cache=False, n_points=2901, polish=True
) -> EstablishmentResult:
    """Sample a solution and compute the paper's quantities (see :class:`EstablishmentResult`); with
    ``polish``, the switching-time polish of the on-off law and its command profile
    (:mod:`relorb.cluster.onoff`), with the singular modules (if any) given the lexicographic tie-break."""
    p = sol.problem
    sc = p.scaling
    n = p.n_modules
    Yf, _, _ = propagate_modules(p, sol.z[: 7 * n].reshape(n, 7), sol.q, with_stm=False)
    final = sc.state_to_si(Yf)
    tr = sample_solution(sol, n_points)
    prop = tuple(float(v) for v in p.initial_states[:, 6] - final[:, 6])
    dr, dv, dm = terminal_metrics(final, p.dt_1k, p.dOmega_1k, p.model.mu, p.relative_j2, p.model.re)
    a_f = tuple(float(semi_major_axis(final[k, :3], final[k, 3:6], p.model.mu)) for k in range(n))
    thrust_arcs = tuple(tuple(tuple(a) for a in on_arcs(tr.t, tr.sigma[k] > 0.5)) for k in range(n))
    disp_arcs = tuple(tuple(tuple(a) for a in on_arcs(tr.t, tr.gamma[k] > 0.5)) for k in range(n))

    def crisp(x):
        return float(np.mean((x < 1e-2) | (x > 1 - 1e-2)))

    onoff = tuple(min(crisp(tr.sigma[k]), crisp(tr.gamma[k])) for k in range(n))
    sing = tuple(1.0 - min(crisp(tr.sigma[k]), crisp(tr.gamma[k])) for k in range(n))
    degenerate = bool(max(sing) > SINGULAR_FRACTION) if sol.q >= SINGULAR_MIN_Q else None
    pol, pol_msg, profile, attempted = None, "not run", (), False
    if polish and sol.q < SINGULAR_MIN_Q:
        pol_msg = (
            f"not run: q = {sol.q:g} < {SINGULAR_MIN_Q:g}, the smoothed law is too far from on-off to "
            "start the switching-time polish"
        )
    elif polish:
        from .onoff import command_profile, polish_onoff

        singular = tuple(k for k in range(n) if sing[k] > SINGULAR_FRACTION) if degenerate else ()
        attempted = True
        try:
            pol = polish_onoff(p, sol.z[: 7 * n].reshape(n, 7), q=sol.q, singular=singular)
            pol_msg = pol.message + (
                "" if pol.success else "; the targets (1 cm, 1e-5 m/s, 1 mg) are NOT met"
            )
            profile = tuple(command_profile(p, pol, names=scn.module_names))
        except RelorbError as exc:
            pol, pol_msg = None, f"the on-off polish failed: {exc}"
            progress(f"cluster: {scn.name}: {pol_msg}")
    return EstablishmentResult(
        scenario=scn.name,
        solution=sol,
        trajectory=tr,
        final_states=final,
        propellant_kg=prop,
        metrics={"dr_m": dr, "dv_mps": dv, "dm_kg": dm},
        thrust_arcs_s=thrust_arcs,
        disposal_arcs_s=disp_arcs,
        a_final_m=a_f,
        theorem1=all(a_f[k] > a_f[0] for k in range(1, n)),
        onoff_fraction=onoff,
        from_cache=from_cache,
        singular_fraction=sing,
        degenerate=degenerate,
        onoff=pol,
        onoff_message=pol_msg,
        command_profile=profile,
        onoff_attempted=attempted,
    )


def establish(
    scn: ClusterScenario, use_cache=True, verbose=True, tol=1e-10, cache_root=None, polish=True
) -> EstablishmentResult:
    """Solve (or load / resume) the establishment maneuver of a parsed scenario.

    ``cache_root``: the cache directory (default :func:`cache_dir`); ``use_cache=False`` neither reads
    nor writes it. A cached solution's ``solve_s`` / ``iterations`` are those of the run that computed it
    (``from_cache`` says so, and the message reads "converged (cached)")."""
    p = scn.problem
    path = checkpoint_path(scn, cache_root)
    sched = default_schedule(scn.q_start, scn.q_final, 2)
    z0, q_start, prev_it, prev_s, prev_steps = None, sched[0], 0, 0.0, ()
    if use_cache:
        found, why = load_checkpoint(scn, path, tol)
        if found is not None:
            z0, q_start, prev_it, prev_s, prev_steps = found
            if verbose:
                progress(f"cluster: {scn.name}: cached solution at q = {q_start:g} ({path})")
        elif verbose and why != "no checkpoint":
            progress(f"cluster: {scn.name}: ignoring the cache file {path}: {why}")
    if z0 is not None and q_start >= scn.q_final * (1 - 1e-12):
        F, _ = shooting_residual(p, z0, q_start, with_jac=False)
        sol = TPBVPSolution(
            p, q_start, z0, True, prev_it, float(np.max(np.abs(F))), prev_steps, prev_s, "converged (cached)"
        )
        return summarize(scn, sol, from_cache=True, polish=polish)

    t0 = _time.perf_counter()
    ckpt = _Checkpointer(path, use_cache, verbose)

    def record(q, z, iters, steps=()):
        return {
            "v": CACHE_VERSION,
            "key": _problem_key(scn),
            "q": float(q),
            "z": [float(x) for x in z],
            "iterations": int(prev_it + iters),
            "solve_s": prev_s + _time.perf_counter() - t0,
            "steps": [[s.q, s.iterations, s.residual, s.converged] for s in (*prev_steps, *steps)],
        }

    def on_step(q, z, iters):
        ckpt.write(record(q, z, iters))

    if z0 is None:
        schedule = sched
    else:
        schedule = [q_start] + [q for q in sched if q > q_start * (1 + 1e-12)]
        if verbose:
            progress(f"cluster: {scn.name}: resuming the continuation from q = {q_start:g}")
    sol = solve_continuation(p, schedule, z0=z0, tol=tol, verbose=verbose, on_step=on_step)
    from dataclasses import replace

    if prev_it or prev_steps:
        sol = replace(
            sol,
            iterations=sol.iterations + prev_it,
            solve_s=sol.solve_s + prev_s,
            steps=tuple(prev_steps) + tuple(sol.steps),
        )
    if sol.converged:  # the last checkpoint again, now with the whole continuation table
        ckpt.write(
            {
                **record(sol.q, sol.z, sol.iterations - prev_it, sol.steps[len(prev_steps) :]),
                "solve_s": sol.solve_s,
            }
        )
    return summarize(scn, sol, polish=polish)


def establish_scenario(name_or_path, use_cache=True, verbose=True, polish=True) -> EstablishmentResult:
    """CLI entry point of ``relorb cluster establish SCENARIO``: parse, solve (cached), summarise.
    Raises :class:`ConvergenceError` (with the last converged solution) if the continuation fails."""
    scn = parse_cluster_scenario(name_or_path)
    if verbose:
        progress(
            f"cluster: establishing {scn.name} ({scn.problem.n_modules} modules, t_f = {scn.problem.t_f:g} s)"
        )
    return establish(scn, use_cache=use_cache, verbose=verbose, polish=polish)


@dataclass(frozen=True)
class OnOffReplay:
    """The establishment flown with the exact on-off laws (Eqs. 31 and 33) from the converged
    initial costates, integrated by scipy's DOP853 with events at every switch (independent of
    the heyoka integrator). ``final_states`` (N, 7) SI; ``metrics`` Eq. 67; ``switches`` per
    module (times of sign changes of S_sigma, S_gamma) [s]; ``a1_error_m`` = a_1(t_f) - a_D."""

    final_states: np.ndarray
    metrics: dict
    switches: tuple
    propellant_kg: tuple
    a1_error_m: float
    #: |a_1(t_f) - a_D| the on-off replay is expected to meet [m] (the smoothed solution at q = 1e6
    #: flown with the exact law meets Eq. 19 to ~0.1 m, see :mod:`relorb.cluster.problem`)
    tolerance_m: float = 1.0

    @property
    def success(self) -> bool:
        """The on-off replay ends within ``tolerance_m`` of the target semi-major axis."""
        return bool(np.all(np.isfinite(self.final_states)) and abs(self.a1_error_m) <= self.tolerance_m)

    @property
    def message(self) -> str:
        return f"on-off replay: a_1(t_f) - a_D = {self.a1_error_m:.3g} m (tolerance {self.tolerance_m:g} m)"

    def to_json(self) -> dict:
        return fields_json(self)


def replay_onoff(result: EstablishmentResult, rtol=1e-12) -> OnOffReplay:
    """Fly the on-off version (Eqs. 31, 33) of a solution (see :class:`OnOffReplay`)."""
    from scipy.integrate import solve_ivp

    from .hamiltonian import costate_rhs, optimal_direction, state_rhs, switching_functions

    sol = result.solution
    p = sol.problem
    sc = p.scaling
    pars = module_params_canonical(p, sol.q)
    y0 = sc.state_to_nd(p.initial_states)
    n = p.n_modules
    lam0 = sol.z[: 7 * n].reshape(n, 7)
    tf = p.t_f / sc.time
    finals, switches = [], []

    def s_funcs(t, x):
        mp = params_from_pars(pars, t)
        _, nrm = optimal_direction(x[10], x[11], x[12])
        return switching_functions(nrm, x[13], x[6], mp)

    for k in range(n):
        x = np.concatenate([y0[k], lam0[k]])
        t = 0.0
        sw = []
        while t < tf:
            ss, sg = s_funcs(t, x)
            sig = 1.0 if ss < 0 else 0.0
            gam = 1.0 if sg < 0 else 0.0

            def rhs(tt, xx, sig=sig, gam=gam):
                mp = params_from_pars(pars, tt)
                u, _ = optimal_direction(xx[10], xx[11], xx[12])
                return np.array(state_rhs(xx[:7], sig, gam, u, mp) + costate_rhs(xx[:7], xx[7:], sig, u, mp))

            def ev_s(tt, xx):
                return s_funcs(tt, xx)[0]

            def ev_g(tt, xx):
                return s_funcs(tt, xx)[1]

            ev_s.terminal = ev_g.terminal = True
            r = solve_ivp(
                rhs, (t, tf), x, method="DOP853", rtol=rtol, atol=1e-14, events=(ev_s, ev_g), first_step=None
            )
            x = r.y[:, -1]
            t_new = r.t[-1]
            if r.status == 1:
                sw.append(float(t_new * sc.time))
                # step just past the switch with the new control (avoid re-triggering the event)
                t_next = min(tf, t_new + 1e-9)
                x = x + (t_next - t_new) * rhs(t_new, x)
                t_new = t_next
            t = t_new
        finals.append(x[:7])
        switches.append(tuple(sw))
    final = sc.state_to_si(np.array(finals))
    dr, dv, dm = terminal_metrics(final, p.dt_1k, p.dOmega_1k, p.model.mu, p.relative_j2, p.model.re)
    a1 = float(semi_major_axis(final[0, :3], final[0, 3:6], p.model.mu))
    return OnOffReplay(
        final_states=final,
        metrics={"dr_m": dr, "dv_mps": dv, "dm_kg": dm},
        switches=tuple(switches),
        propellant_kg=tuple(float(v) for v in p.initial_states[:, 6] - final[:, 6]),
        a1_error_m=a1 - p.a_D,
    )

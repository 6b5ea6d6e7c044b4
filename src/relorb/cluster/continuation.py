"""Smoothing continuation of [MMG14] Eqs. 36-37: the TPBVP solved at increasing q, warm-started
from the previous q, and the solution record :class:`TPBVPSolution`.

* **Start**: the first guess of :mod:`.first_guess` and a short damped-Newton solve at the first q.
  If no scaling of the guess converges there, the guess is retried at the next two scheduled q
  (Modes I and V converge from q = 10, not from 1).
* **Robustness**: a failed step is halved in log q; if a step stalls (the branch folds: with ample
  thrust the low-q branch has costates ~ 0 and steering that cancels the surplus thrust; seen at
  q ~ 2 for Section VI.B), the continuation restarts from a fresh linearised guess at the next
  scheduled q.
* **Speed**: Broyden quasi-Newton by default (:func:`~relorb.cluster.newton.newton_solve`), the last
  matrix carried to the next q, and an adaptive step in log q with a secant predictor
  (``adaptive=True``): 7-8 q steps instead of 13 to q = 1e6, ~5x less CPU than exact Newton on the
  fixed schedule for the same solution (benchmarks/bench_cluster.py).
* **Convergence**: max-norm of the canonical residual <= ``tol`` (default 1e-10: about 0.7 mm
  in position, 1e-6 m/s in velocity, 6e-10 kg in mass); otherwise :class:`ConvergenceError`.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConvergenceError
from ..output import progress
from .first_guess import linearised_guess
from .newton import newton_solve
from .problem import ClusterProblem
from .shooting import JACOBIAN_TOL, shooting_residual


@dataclass(frozen=True)
class ContinuationStep:
    """One step of the continuation: q, Newton iterations, final max residual, converged."""

    q: float
    iterations: int
    residual: float
    converged: bool


@dataclass(frozen=True)
class TPBVPSolution:
    """A converged solution of the smoothed TPBVP at smoothing ``q`` (canonical ``z``).

    ``costate0`` is in SI (lambda_r [N s/m], lambda_v [kg], lambda_m [m/s]), shape (N, 7);
    ``nu_elem`` are the multipliers of the active Eq. 18 rows (canonical)."""

    problem: ClusterProblem
    q: float
    z: np.ndarray
    converged: bool
    iterations: int
    boundary_residual: float
    steps: tuple
    solve_s: float
    message: str = ""

    @property
    def success(self):
        """Converged: the max-norm of the canonical boundary residual is within the Newton tolerance."""
        return self.converged

    def to_json(self) -> dict:
        """q, the unknowns (canonical), the initial costates (SI), the residual and the steps."""
        return {
            "success": bool(self.success),
            "message": self.message,
            "q": float(self.q),
            "z": [float(v) for v in self.z],
            "costate0": self.costate0.tolist(),
            "iterations": int(self.iterations),
            "boundary_residual": float(self.boundary_residual),
            "steps": [
                [float(s.q), int(s.iterations), float(s.residual), bool(s.converged)] for s in self.steps
            ],
            "solve_s": float(self.solve_s),
        }

    @property
    def costate0(self):
        n = self.problem.n_modules
        return self.problem.scaling.costate_to_si(self.z[: 7 * n].reshape(n, 7))

    @property
    def nu_elem(self):
        return self.z[7 * self.problem.n_modules :]


SLOW_STEP_JACOBIANS = 10
"""A continuation step that needed more exact Jacobians than this halves the next step in log q (the
3-orbit re-establishment of :func:`solve_continuation`'s measurement: 18 and 21 at q = 1e5 and 1e6 with
1-decade steps, against at most 8 per step for Table 2)."""


def default_schedule(q0=1.0, q_final=1e4, per_decade=2):
    """Continuation values of q (Eqs. 36-37): ``per_decade`` geometric steps per decade from q0."""
    k = int(round(math.log10(q_final / q0) * per_decade))
    return [q0 * 10 ** (i / per_decade) for i in range(k + 1)]


def solve_continuation(
    problem: ClusterProblem,
    q_schedule=None,
    z0=None,
    tol=1e-10,
    max_iter=40,
    guess_peaks=(1.2, 2.0, 0.8, 3.0, 0.5),
    min_ratio=1.25,
    verbose=True,
    on_step=None,
    restart=True,
    jacobian="broyden",
    adaptive=True,
    max_decades=1.0,
    jac_tol=JACOBIAN_TOL,
    guess_max_iter=20,
):
    """Solve the TPBVP at increasing q (warm start from the previous q). If a step fails, the
    step in log q is halved (down to a ratio ``min_ratio``). Without ``z0`` the first guess is
    :func:`linearised_guess` (tried with the scalings ``guess_peaks``). Raises
    :class:`ConvergenceError` (with the last converged :class:`TPBVPSolution` as ``result``) if
    the continuation cannot reach the last q. ``on_step(q, z, iterations)`` is called after every
    converged step (used to checkpoint). With ``restart``, a stalled step (a fold of the solution
    branch in q) is retried from a fresh :func:`linearised_guess` at the next scheduled q.

    ``jacobian``: the Newton mode of :func:`~relorb.cluster.newton.newton_solve` ("broyden": one exact
    variational Jacobian per q step, then rank-one updates, the last matrix passed on to the next q;
    "exact": the variational Jacobian at every iterate, the method before issue 11's speed work);
    ``jac_tol``: the integration tolerance of the Broyden mode's Jacobians (the residual stays at
    :data:`~relorb.cluster.shooting.INTEGRATOR_TOL`).

    ``adaptive``: only the first and last entries of ``q_schedule`` are used (the first guess is still
    retried at the next two scheduled q); from the first converged q the step in log10 q starts at
    1/2 decade, doubles after a step that converged with at most 2 exact Jacobians, is halved after a
    failure (down to ``min_ratio``) or a step that needed more than :data:`SLOW_STEP_JACOBIANS`, and is
    capped at ``max_decades``; the starting point of each step is
    the secant predictor in log q from the last two solutions, or the last solution if its residual is
    smaller at the new q (one residual-only evaluation each).

    ``max_decades`` = 1 and ``guess_max_iter`` = 20 (the Newton steps allowed to each first guess; the
    continuation steps keep ``max_iter``) were measured on a 3-orbit re-establishment of the mission
    (mazal2014-mission, the Table 2 cluster 30 days after its establishment, every module slowed by 10 m/s,
    t_f = 17400 s; /tmp scripts of 2026-12-22, CPU s on a loaded machine): with 2 decades the step
    q = 1e4 -> 1e6 failed after 40 iterations (~60 % of the solve), and the first guesses that fail at q = 1
    spend 40 iterations each before the next one is tried (the ones that converge take 6-7). The solve took
    171 CPU s before, 66 s with max_decades = 1; Table 2's establishment is unchanged (11-12 CPU s, one more
    q step, the same 57.885 g)."""
    t0 = _time.perf_counter()
    sched = list(q_schedule) if q_schedule is not None else default_schedule()
    steps = []
    total_it = 0
    q = sched[0]
    if z0 is None:
        res = None
        # the first guess is tried at the first q and, if no scaling converges there, at the next
        # two scheduled q (Modes I and V, and ample thrust, converge from q = 10 but not from 1)
        for _attempt in range(3):
            for gp in guess_peaks:
                zg = linearised_guess(problem, q, guess_peak=gp)
                res = newton_solve(
                    problem,
                    zg,
                    q,
                    tol=tol,
                    max_iter=min(max_iter, guess_max_iter),
                    levenberg_marquardt=False,
                    jacobian=jacobian,
                    jac_tol=jac_tol,
                )
                total_it += res.iterations
                if verbose:
                    progress(
                        f"cluster: first guess (peak {gp}) at q = {q:g}: "
                        f"{'converged' if res.converged else 'failed'} in {res.iterations} it, "
                        f"|F| = {res.residual:.2e}"
                    )
                if res.converged:
                    break
            if res.converged or len(sched) < 2:
                break
            steps.append(ContinuationStep(q, res.iterations, res.residual, False))
            sched = sched[1:]
            q = sched[0]
    else:
        res = newton_solve(problem, z0, q, tol=tol, max_iter=max_iter, jacobian=jacobian, jac_tol=jac_tol)
        total_it += res.iterations
    steps.append(ContinuationStep(q, res.iterations, res.residual, res.converged))
    if not res.converged:
        raise ConvergenceError(
            f"TPBVP did not converge at the first q = {q:g}: {res.message}, |F| = {res.residual:.3e}",
            result=None,
        )

    def accept(q_ok, z_ok, residual, message="converged"):
        """A converged continuation step: the best solution so far, reported to ``on_step``."""
        if on_step is not None:
            on_step(q_ok, z_ok, total_it)
        return TPBVPSolution(
            problem, q_ok, z_ok, True, total_it, residual, tuple(steps), _time.perf_counter() - t0, message
        )

    z = res.z
    best = accept(q, z, res.residual)
    J = res.jacobian
    prev = None  # the solution before (q, z), for the secant predictor
    q_end = sched[-1]
    h = 0.5  # adaptive step in log10 q
    targets = sched[1:] if not adaptive else ([min(q_end, q * 10**h)] if q < q_end * (1 - 1e-12) else [])
    i = 0
    while i < len(targets):
        q_next = targets[i]
        z_start = z
        if adaptive and prev is not None:
            z_start = _predict(problem, prev, (q, z), q_next)
        r = newton_solve(
            problem, z_start, q_next, tol=tol, max_iter=max_iter, jacobian=jacobian, jac_tol=jac_tol, jac0=J
        )
        if not r.converged and J is not None:  # the carried Jacobian misled: once more without it
            total_it += r.iterations
            r = newton_solve(
                problem, z_start, q_next, tol=tol, max_iter=max_iter, jacobian=jacobian, jac_tol=jac_tol
            )
        total_it += r.iterations
        steps.append(ContinuationStep(q_next, r.iterations, r.residual, r.converged))
        if verbose:
            progress(
                f"cluster: q = {q_next:.4g}: {'converged' if r.converged else 'FAILED'} in "
                f"{r.iterations} it, |F| = {r.residual:.2e}"
            )
        if r.converged:
            prev = (q, z)
            z, q, J = r.z, q_next, r.jacobian
            best = accept(q, z, r.residual)
            i += 1
            if adaptive and q < q_end * (1 - 1e-12):
                if r.jacobians <= 2:
                    h = min(2.0 * h, max_decades)
                elif r.jacobians > SLOW_STEP_JACOBIANS:  # a hard step: the next one shorter
                    h = max(0.5 * h, math.log10(min_ratio))
                del targets[i:]
                targets.append(min(q_end, q * 10**h))
        else:
            J = None
            if adaptive:
                h = 0.5 * math.log10(q_next / q)
            q_mid = math.sqrt(q * q_next)
            if q_next / q < min_ratio:
                # the branch folds (seen at q ~ 2 when thrust is ample: the low-q branch has
                # costates ~ 0 and steering that cancels the surplus thrust). Restart from a fresh
                # linearised guess at the next scheduled q.
                restarted = False
                more = q_next < q_end * (1 - 1e-12) if adaptive else i + 1 < len(targets)
                if restart and more:
                    q_new = min(q_end, q_next * 10**0.5) if adaptive else targets[i + 1]
                    for gp in guess_peaks:
                        rr = newton_solve(
                            problem,
                            linearised_guess(problem, q_new, guess_peak=gp),
                            q_new,
                            tol=tol,
                            max_iter=max_iter,
                            jacobian=jacobian,
                            jac_tol=jac_tol,
                        )
                        total_it += rr.iterations
                        if rr.converged:
                            break
                    steps.append(ContinuationStep(q_new, rr.iterations, rr.residual, rr.converged))
                    if verbose:
                        progress(
                            f"cluster: restart from the linearised guess at q = {q_new:.4g}: "
                            f"{'converged' if rr.converged else 'FAILED'}, |F| = {rr.residual:.2e}"
                        )
                    if rr.converged:
                        z, q, J, prev = rr.z, q_new, rr.jacobian, None
                        best = accept(q, z, rr.residual, "converged (restarted)")
                        del targets[: i + 2]
                        i = 0
                        restarted = True
                        if adaptive and q < q_end * (1 - 1e-12):
                            h = 0.5
                            targets = [min(q_end, q * 10**h)]
                if not restarted:
                    best = replace(
                        best, steps=tuple(steps), iterations=total_it, solve_s=_time.perf_counter() - t0
                    )
                    raise ConvergenceError(
                        f"continuation stalled between q = {q:.4g} and {q_next:.4g}: "
                        f"{r.message}, |F| = {r.residual:.3e}",
                        result=best,
                    )
                continue
            targets.insert(i, q_mid)
    return replace(best, steps=tuple(steps), iterations=total_it, solve_s=_time.perf_counter() - t0)


def _predict(problem, prev, cur, q_next):
    """Secant predictor in log q from two solutions ``prev`` = (q0, z0), ``cur`` = (q1, z1) to ``q_next``;
    the predictor is kept only if its residual-only max-norm at ``q_next`` is below that of z1."""
    (q0, z0), (q1, z1) = prev, cur
    zp = z1 + (z1 - z0) * math.log(q_next / q1) / math.log(q1 / q0)
    best, best_r = z1, math.inf
    for zc in (z1, zp):
        try:
            F, _ = shooting_residual(problem, zc, q_next, with_jac=False)
        except ConvergenceError:
            continue
        r = float(np.max(np.abs(F)))
        if r < best_r:
            best, best_r = zc, r
    return best


def resolve(
    solution: TPBVPSolution,
    problem: ClusterProblem,
    tol=1e-10,
    max_iter=30,
    jacobian="broyden",
    jac_tol=JACOBIAN_TOL,
):
    """Warm re-solve of a (perturbed) problem at the solution's q from its costates (``jacobian``: the
    Newton mode of :func:`~relorb.cluster.newton.newton_solve`; "broyden" needs more, cheaper steps, so
    its ``max_iter`` is raised to at least 40)."""
    t0 = _time.perf_counter()
    if jacobian == "broyden":
        max_iter = max(max_iter, 40)
    r = newton_solve(
        problem, solution.z, solution.q, tol=tol, max_iter=max_iter, jacobian=jacobian, jac_tol=jac_tol
    )
    sol = TPBVPSolution(
        problem,
        solution.q,
        r.z,
        r.converged,
        r.iterations,
        r.residual,
        (ContinuationStep(solution.q, r.iterations, r.residual, r.converged),),
        _time.perf_counter() - t0,
        r.message,
    )
    if not r.converged:
        raise ConvergenceError(
            f"warm re-solve did not converge: {r.message}, |F| = {r.residual:.3e}", result=sol
        )
    return sol

"""The certified optimum: :class:`OptimalResult` and its assembly from burns and a dual
multiplier (weak duality of [CD18] App. A gives the bound, the primer conditions the proof)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...errors import ConvergenceError, InvalidOrbitError
from ...orbit.kepler import wrap_2pi
from ..plan import Maneuver, ManeuverPlan, OptimumInfo
from .primer import PrimerCheck, burn_probe_epochs, check_primer_conditions, primer_vector


def optimum_tolerance_m(droe_m) -> float:
    """Residual an optimal plan promises at most: 1e-6 of the largest target component, at least 1e-6 m."""
    return 1e-6 * max(1.0, float(np.max(np.abs(droe_m))))


@dataclass(frozen=True)
class OptimalResult:
    """Fuel-optimal impulsive plan with its proof (convex or primer-iterative method).

    | field           | meaning                                                              | unit |
    |-----------------|----------------------------------------------------------------------|------|
    | plan            | :class:`ManeuverPlan` of the optimum (burns above threshold, merged)  | -    |
    | cost_mps        | sum of burn magnitudes of ``plan``                                    | m/s  |
    | dual            | (6,) multiplier, p(t) = B(t)^T dual (zeros on uncontrolled rows)       | m/s  |
    | dual_bound_mps  | certified lower bound dual^T droe / max_t |p| (weak duality)          | m/s  |
    | primer_max      | max_t |p(t)| over the window (continuous maximisation)                 | -    |
    | primer_t_s      | epochs of the primer history                                          | s    |
    | primer          | (K, 3) primer history p(t) in RTN                                     | -    |
    | residual_m      | max a|reached - target| over the controlled rows, through the model  | m    |
    | conditions      | :class:`PrimerCheck` of Appendix A at ``plan``                       | -    |
    | unique          | False when many epoch sets are equally good (flat |p| / optimal face)  | -    |
    | grid_cost_mps   | first plan, on the grid (within ``grid_accept`` of the grid optimum)   | m/s  |
    | iterations      | refinement (or primer-iteration) steps                                | -    |
    | solves          | SOCP solves                                                           | -    |
    | wall_time_s     | total wall time                                                       | s    |
    | history         | per step (cost_mps, dual_bound_mps, primer_max, n_epochs)              | -    |
    | status          | last clarabel status                                                  | -    |
    """

    plan: ManeuverPlan
    cost_mps: float
    dual: np.ndarray
    dual_bound_mps: float
    primer_max: float
    primer_t_s: np.ndarray
    primer: np.ndarray
    residual_m: float
    conditions: PrimerCheck
    unique: bool
    grid_cost_mps: float
    iterations: int
    solves: int
    wall_time_s: float
    history: tuple
    status: str
    method: str
    rows: tuple
    grid: int
    success: bool
    message: str

    @property
    def gap(self) -> float:
        """Relative optimality gap (cost - dual bound) / cost (certified)."""
        return (self.cost_mps - self.dual_bound_mps) / self.cost_mps if self.cost_mps > 0 else 0.0

    def to_json(self) -> dict:
        """``relorb optimize --json``: the keys of ``relorb plan --json`` plus the certificate."""
        out = self.plan.to_json()
        out.update(
            {
                "method": self.method,
                "rows": list(self.rows),
                "grid": int(self.grid),
                "dual_bound_mps": float(self.dual_bound_mps),
                "primer_max": float(self.primer_max),
                "optimality_gap": float(self.gap),
                "grid_cost_mps": float(self.grid_cost_mps),
                "unique": bool(self.unique),
                "dual_mps": [float(x) for x in self.dual],
                "primer_conditions": self.conditions.message,
                "iterations": int(self.iterations),
                "solves": int(self.solves),
                "wall_time_s": float(self.wall_time_s),
                "solver_status": self.status,
                "success": bool(self.success),
                "message": self.message,
            }
        )
        return out


def build_plan(
    response,
    droe,
    idx,
    t,
    dv,
    *,
    scheme,
    notes,
    scenario,
    paper_bound_mps,
    details,
    droe_j2=None,
    dual_bound_mps=None,
    B=None,
):
    """ManeuverPlan of burns (t, dv) through ``response`` (reached, residual, J2 coupling).

    ``coupling_m`` = a (reached through the full J2 STM - droe_j2), all six ROE, in the model's ROE set
    (as ``impulsive.closed_form.planner``; ``droe_j2`` defaults to ``droe``). ``B``: ``response.matrix(t)``
    (k, 6, 3) if the caller has it (in the order of ``t``)."""
    a = float(response.chief[0])
    order = np.argsort(t)
    t, dv = np.asarray(t, dtype=float)[order], np.asarray(dv, dtype=float).reshape(-1, 3)[order]
    if t.size:
        B = response.matrix(t) if B is None else np.asarray(B, dtype=float)[order]
        reached = np.einsum("kij,kj->i", B, dv)
        u = wrap_2pi(response.angle(t))
    else:
        reached = np.zeros(6)
        u = np.zeros(0)
    resid = float(np.max(np.abs(reached[list(idx)] - droe[list(idx)]))) * a
    coupling = None
    try:
        full = response.full_j2()
        if t.size:
            r_qns = np.einsum("kij,kj->i", full.matrix(t), dv)
        else:
            r_qns = np.zeros(6)
        if response.kind != "quasi-nonsingular":
            r_qns = response.qns_to_kind_final() @ r_qns
        coupling = a * (r_qns - (droe if droe_j2 is None else np.asarray(droe_j2, dtype=float)))
    except InvalidOrbitError as exc:  # the Eq. 4 set is singular for this chief (equatorial): said so
        coupling = None
        notes = tuple(notes) + (f"no J2 coupling: {exc}",)
    mans = tuple(
        Maneuver(t_s=float(tk), u_rad=float(uk), dv_rtn_mps=np.array(d)) for tk, uk, d in zip(t, u, dv)
    )
    return ManeuverPlan(
        model=response.model,
        scheme=scheme,
        droe_m=a * droe,
        maneuvers=mans,
        paper_bound_mps=float(paper_bound_mps),
        residual_m=resid,
        controlled=tuple(idx),
        reached_m=a * reached,
        coupling_m=coupling,
        notes=tuple(notes),
        scenario=scenario,
        details=tuple(details),
        tolerance_m=optimum_tolerance_m(a * droe),
        lower_bound_mps=None if dual_bound_mps is None else float(dual_bound_mps),
    )


def certified_bound(lam, droe, mx) -> float:
    """Weak duality: lam scaled so that max_t |p(t)| = 1 gives dv >= lam^T droe / max|p| (m/s).
    A zero target has lam = 0 and p = 0: the bound is 0."""
    return max(0.0, float(lam @ droe)) / mx.max_norm if mx.max_norm > 0.0 else 0.0


def finish_result(
    response,
    droe,
    idx,
    lam,
    mx,
    t_b,
    dv_b,
    *,
    method,
    converged,
    unique,
    notes,
    grid_cost,
    iterations,
    solves,
    t_wall,
    history,
    status,
    grid,
    scenario,
    paper_bound_mps,
    tol,
    per_orbit,
    raise_on_failure=True,
    droe_j2=None,
    primer_grid=None,
):
    """Assemble the :class:`OptimalResult` of burns ``(t_b, dv_b)`` certified by ``lam`` (shared by
    both methods); raises ConvergenceError with the result attached when it is not certified.
    ``mx`` is the :func:`~.primer.primer_maxima` of ``lam`` (its ``max_norm`` certified, the bound's
    denominator); ``primer_grid`` the :class:`~.primer.PrimerGrid` it was scanned on (the primer history
    is read from it)."""
    cost = float(np.sum(np.linalg.norm(dv_b, axis=1)))
    bound = certified_bound(lam, droe, mx)
    # B at the burns and around them (the primer conditions' slopes) by one evaluation, shared with the plan
    t_b = np.atleast_1d(np.asarray(t_b, dtype=float))
    probe_B = response.matrix(burn_probe_epochs(response, t_b)) if t_b.size else None
    cond = check_primer_conditions(
        response, lam, t_b, dv_b, tol=max(tol, 1e-6) * 10, per_orbit=per_orbit, maxima=mx, probe_B=probe_B
    )
    info = OptimumInfo(
        dual_bound_mps=bound,
        primer_max=mx.max_norm,
        unique=unique,
        axes="".join("RTN"[j] for j in response.axes),
    )
    plan = build_plan(
        response,
        droe,
        idx,
        t_b,
        dv_b,
        scheme=method,
        notes=notes,
        scenario=scenario,
        paper_bound_mps=paper_bound_mps,
        details=(info,),
        droe_j2=droe_j2,
        dual_bound_mps=bound,
        B=None if probe_B is None else probe_B[: t_b.size],
    )
    tp = mx.grid_t_s
    gap_ok = cost == 0.0 or (cost - bound) <= 10 * max(tol, 1e-9) * cost
    res_ok = plan.success
    success = bool(converged and gap_ok and cond.success and res_ok)
    if success:
        message = (
            f"optimal: {len(plan.maneuvers)} burns, {cost:.6g} m/s, certified within "
            f"{100 * (cost - bound) / max(cost, 1e-300):.2g} % by the dual bound; {cond.message}"
        )
    else:
        message = (
            f"{method}: not certified after {iterations} steps: cost {cost:.6g} m/s vs dual bound "
            f"{bound:.6g} m/s; {cond.message}; residual {plan.residual_m:.3g} m"
        )
    result = OptimalResult(
        plan=plan,
        cost_mps=cost,
        dual=lam,
        dual_bound_mps=bound,
        primer_max=mx.max_norm,
        primer_t_s=tp,
        primer=primer_vector(response, lam, tp) if primer_grid is None else primer_grid.primer(lam),
        residual_m=plan.residual_m,
        conditions=cond,
        unique=unique,
        grid_cost_mps=grid_cost,
        iterations=iterations,
        solves=solves,
        wall_time_s=time.perf_counter() - t_wall,
        history=tuple(history),
        status=status,
        method=method,
        rows=tuple(idx),
        grid=grid,
        success=success,
        message=message,
    )
    if not success and raise_on_failure:
        raise ConvergenceError(message, result=result)
    return result

"""Plan schemes: the paper's closed form, the certified optimum, or ``auto`` (issue 13).

``plan_reconfiguration(reconf, scheme=...)`` is what ``relorb plan --scheme`` runs:

| scheme | what it returns | cost (this machine, ratios in ``benchmarks/bench_auto.py``) |
|---|---|---|
| ``"closed-form"`` | the closed forms of [CD18] Sec. V-VI (``closed_form.planner``), as the paper | ~0.6-9 ms |
| ``"optimal"`` | the certified convex optimum (``optimal.optimize``) of the same problem | ~17-47 ms |
| ``"auto"`` | the closed form when it is within ``max_gap`` of a TRUE lower bound, else the optimum | the closed form + the bound (~5-16 ms), or + the optimum (~17-35 ms) |

The "same problem" is the reconfiguration's control layer (``layers.layer_of(model, naive)``), its
Eq. 15 target and its ``control`` rows; the optimum's burns may point anywhere (RTN). ``auto``'s
bound is the cheap weak-duality bound of :mod:`relorb.impulsive.certify` (which reproduces Eq. 22
where that is a bound, and is a bound for every e), tried first with the maxima of |p| in closed form
(``certify.analytic_lower_bound``: no scan of B(t)); when the closed form is not certified by it,
the optimum is computed (warm-started from the closed form's epochs and the maxima of the bound's
primer, on the bound's own scan of B(t)) and certified by its own dual bound ([CD18] App. A). That dual
bound is a true lower bound too: when the closed form is within ``max_gap`` of it, ``auto`` returns the
closed form after all (with that bound, and a note giving the optimum's cost; 6 of 150 random cases of the
test generator), else the optimum. So the plan ``auto`` returns costs at most ``(1 + max_gap)`` times the
optimum, and never less than it (the optimum is the minimum).

Every plan of this module carries ``lower_bound_mps`` (a true bound) and an :class:`AutoInfo`
record: ``scheme_used, gap_pct, max_gap_pct, bound_source, closed_form_dv_mps, reason`` (JSON keys).
"""  # noqa: E501 (Markdown tables)

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ConvergenceError, InvalidInputError, UnreachableTargetError
from .certify import BOUND_PER_ORBIT, analytic_lower_bound, true_lower_bound
from .closed_form.planner import plan_reconfiguration as plan_closed_form
from .layers import ROW_SETS, layer_of
from .optimal.optimize import optimize
from .optimal.primer import CERT_RTOL, PrimerGrid, grid_local_maxima
from .optimal.response import ImpulseResponse
from .optimal.result import build_plan, optimum_tolerance_m
from .plan import AutoInfo
from .problem import Reconfiguration
from .range_checks import check_ranges

SCHEMES = ("closed-form", "optimal", "auto")
#: Default ``max_gap``: the closed form is accepted within 1 % of the true lower bound.
DEFAULT_MAX_GAP = 0.01
#: Candidate epochs of the optimum's first SOCP in ``auto`` / ``optimal``, uniform in the burn anomaly (the
#: exchange steps and the Newton polish then move the burns to continuous time, so the grid only needs to
#: bracket the active maxima of |p|; ``relorb optimize`` keeps 600). Chosen in ``benchmarks/bench_auto.py``.
AUTO_GRID = 200


def _with(plan, *, lower_bound, info, reconf, strict):
    notes = check_ranges(reconf, plan.total_dv_mps, strict=strict)
    return replace(
        plan,
        lower_bound_mps=float(lower_bound),
        details=tuple(plan.details) + (info,),
        notes=tuple(plan.notes) + tuple(n for n in notes if n not in plan.notes),
    )


def _closed_form_answer(cf, bound, gap, source, reason, *, max_gap, reconf, strict):
    """``cf`` returned as the answer: its :class:`AutoInfo` (``max_gap`` fraction, None for --scheme
    closed-form) and the true lower bound ``bound`` (m/s) that ``gap`` (%) is measured against."""
    info = AutoInfo(
        scheme_used="closed-form",
        gap_pct=gap,
        max_gap_pct=None if max_gap is None else 100.0 * max_gap,
        bound_source=source,
        closed_form_dv_mps=cf.total_dv_mps,
        reason=reason,
    )
    return _with(cf, lower_bound=bound, info=info, reconf=reconf, strict=strict)


def _gap_pct(total, bound):
    """100 (total - bound) / bound. The bound's max of |p| is an upper estimate within ``CERT_RTOL``
    (1e-11 relative, ``optimal.primer``) of a sampled value, so the bound sits up to that far below the
    exact weak-duality value: a gap inside 10 x that resolution (1e-8 %), or a bound above the total by
    round-off, is a gap of 0."""
    if bound <= 0:
        return 0.0 if total == 0 else None
    gap = 100.0 * (total - bound) / bound
    return 0.0 if -1e-6 < gap <= 1e3 * CERT_RTOL else gap


def _optimum(reconf, naive, grid, primer_grid=None, initial_epochs=None):
    layer = layer_of(reconf.model, naive)
    return optimize(
        reconf.chief,
        reconf.droe,
        reconf.window_s,
        model=layer,
        rows=reconf.control,
        grid=grid,
        scenario=reconf.name,
        droe_j2=reconf.droe_j2,
        primer_grid=primer_grid,
        per_orbit=BOUND_PER_ORBIT,
        initial_epochs=initial_epochs,
    )


def combined_plan(reconf, plan, naive=False, response=None):
    """The closed-form plan with its cross-track part moved onto the triplet's epochs (issue 13 item 2).

    A burn that does in-plane and cross-track work at one epoch costs ``sqrt(dv_T^2 + dv_N^2)``, less than
    the two apart. The triplet's epochs are kept (they carry the in-plane optimality of Sec. V); the
    cross-track change ``d(di)`` is shared by two of them (one cross-track burn at a latitude u moves di
    along (cos u, sin u), so two epochs half an orbit apart are not enough and two others are needed):
    for each pair, the linear system of all six ROE through the layer's ``B(t) = Phi(t_f, t) Gamma(t)``
    (Eqs. 5/8/12, 10/13: the J2 coupling included) is solved for the three tangential and two
    cross-track components. The cheapest pair that reaches the target within the plan's tolerance is
    returned, or None when none is cheaper than ``plan`` (or the plan has no two parts). ``response``: the
    layer's :class:`~.optimal.response.ImpulseResponse` of ``reconf`` if the caller has it.
    """
    if reconf.control != "all":
        return None
    tan = [m for m in plan.maneuvers if m.dv_rtn_mps[1] != 0.0 and m.dv_rtn_mps[2] == 0.0]
    if len(tan) != 3 or len(plan.maneuvers) < 4:
        return None
    if response is None:
        response = ImpulseResponse(reconf.chief, reconf.window_s, layer_of(reconf.model, naive))
    t = np.array([m.t_s for m in tan])
    B = response.matrix(t)  # (3, 6, 3)
    droe = np.asarray(reconf.droe, dtype=float)
    a = reconf.a_m
    best = None
    for i, j in ((0, 1), (0, 2), (1, 2)):
        A = np.column_stack([B[0][:, 1], B[1][:, 1], B[2][:, 1], B[i][:, 2], B[j][:, 2]])  # (6, 5)
        x = np.linalg.lstsq(A, droe, rcond=None)[0]
        if a * np.max(np.abs(A @ x - droe)) > optimum_tolerance_m(a * droe):
            continue
        dv = np.zeros((3, 3))
        dv[:, 1] = x[:3]
        dv[i, 2], dv[j, 2] = x[3], x[4]
        cost = float(np.sum(np.linalg.norm(dv, axis=1)))
        if best is None or cost < best[0]:
            best = (cost, dv)
    if best is None or best[0] >= plan.total_dv_mps:
        return None
    saving = plan.total_dv_mps - best[0]
    note = (
        "combined burns: the cross-track change shares two of the triplet's epochs; "
        f"{best[0]:.6g} m/s instead "
        f"of {plan.total_dv_mps:.6g} m/s for separate burns (saving {saving:.3g} m/s, "
        f"{100 * saving / plan.total_dv_mps:.2f} %)"
    )
    return build_plan(
        response,
        droe,
        ROW_SETS["all"],
        t,
        best[1],
        scheme=plan.scheme + " + combined vector burns",
        notes=tuple(n for n in plan.notes) + (note,),
        scenario=reconf.name,
        paper_bound_mps=plan.paper_bound_mps,
        details=tuple(plan.details),
        droe_j2=reconf.droe_j2,
        B=B,
    )


def plan_reconfiguration(
    reconf: Reconfiguration,
    naive: bool = False,
    *,
    scheme: str = "closed-form",
    max_gap: float = DEFAULT_MAX_GAP,
    strict: bool = False,
    grid: int = AUTO_GRID,
):
    """A maneuver plan of ``reconf`` by ``scheme`` (module docstring); returns a ManeuverPlan.

    ``max_gap`` (fraction, default 0.01) is ``auto``'s acceptance gap of the closed form against the
    true lower bound. ``strict`` refuses (``InvalidInputError``) a reconfiguration outside the linear
    model's range (``range_checks``), which otherwise only adds notes with the size of the error.
    """
    if scheme not in SCHEMES:
        raise InvalidInputError(f"unknown scheme {scheme!r}; choose one of {', '.join(SCHEMES)}")
    mg = float(max_gap)
    if not (0.0 <= mg < 1.0):
        raise InvalidInputError(f"max_gap must be a fraction in [0, 1) (0.01 = 1 %), got {max_gap!r}")
    check_ranges(reconf, strict=strict)  # the linearisation check needs no plan: refuse before planning
    layer = layer_of(reconf.model, naive)
    rows = ROW_SETS[reconf.control]
    cf = cf_error = None
    if scheme in ("closed-form", "auto"):
        try:
            cf = plan_closed_form(reconf, naive=naive)
        except UnreachableTargetError as exc:
            if scheme == "closed-form":
                raise
            cf_error = str(exc)
    # one response of the layer for the combined plan, the bound's primer scan and the optimum (its
    # validated chief and its J2 coupling's matrices built once)
    response = ImpulseResponse(reconf.chief, reconf.window_s, layer) if cf is not None else None
    if cf is not None and scheme == "auto":
        comb = combined_plan(reconf, cf, naive, response)
        if comb is not None:
            cf = comb
        # the near-circular layers: Eq. 22's terms with max|p| in closed form certify most closed forms
        # without the scan of B(t) (impulsive.certify.analytic_lower_bound)
        quick = analytic_lower_bound(reconf.chief, reconf.droe, reconf.window_s, layer, rows)
        gap = None if quick is None else _gap_pct(cf.total_dv_mps, quick.bound_mps)
        if gap is not None and gap <= 100.0 * mg:
            return _closed_form_answer(
                cf,
                quick.bound_mps,
                gap,
                f"weak duality, multiplier {quick.which!r}, max|p| in closed form "
                "(impulsive.certify.analytic_lower_bound)",
                f"the closed form is within {gap:.3g} % of a true lower bound (<= {100 * mg:g} %)",
                max_gap=mg,
                reconf=reconf,
                strict=strict,
            )
    pgrid = None
    if cf is not None:
        # the primer scan's matrices B(t), shared by the bound and (if needed) the optimum's certificate
        pgrid = PrimerGrid(response, BOUND_PER_ORBIT)
        # auto needs the certified bound only if it can certify the closed form (bound >= total / (1 + mg))
        needed = cf.total_dv_mps / (1.0 + mg) / (1.0 + 1e-6) if scheme == "auto" else None
        tb = true_lower_bound(
            reconf.chief, reconf.droe, reconf.window_s, layer, rows, plan=cf, primer_grid=pgrid, needed=needed
        )
        gap = _gap_pct(cf.total_dv_mps, tb.bound_mps) if tb.success else None
        certified = gap is not None and gap <= 100.0 * mg
        if scheme == "closed-form" or certified:
            reason = (
                "the paper's closed form (--scheme closed-form)"
                if scheme == "closed-form"
                else f"the closed form is within {gap:.3g} % of a true lower bound (<= {100 * mg:g} %)"
            )
            return _closed_form_answer(
                cf,
                tb.bound_mps,
                gap,
                f"weak duality, multiplier {tb.which!r} (impulsive.certify)",
                reason,
                max_gap=mg if scheme == "auto" else None,
                reconf=reconf,
                strict=strict,
            )
    try:
        warm = None
        if cf is not None and tb.which != "none":
            # warm start: the closed form's epochs and the local maxima of its bound's |p| (>= 0.5 of the
            # largest) join the initial grid (measured in benchmarks/bench_auto.py: the exchange then finds
            # the active maxima in fewer steps; on a coarser grid it sometimes needs more)
            g = pgrid.norms(tb.dual)
            ismax = grid_local_maxima(g)
            ismax[[0, -1]] = True  # and both ends of the window
            warm = np.concatenate([[m.t_s for m in cf.maneuvers], pgrid.t_s[ismax & (g >= 0.5 * g.max())]])
        opt = _optimum(reconf, naive, grid, pgrid, warm)
    except ConvergenceError as exc:
        if cf is None:
            raise
        if not tb.success:  # the bound was skipped (it could not certify the closed form): computed now
            tb = true_lower_bound(
                reconf.chief, reconf.droe, reconf.window_s, layer, rows, plan=cf, primer_grid=pgrid
            )
            gap = _gap_pct(cf.total_dv_mps, tb.bound_mps)
        return _closed_form_answer(
            cf,
            tb.bound_mps,
            gap,
            f"weak duality, multiplier {tb.which!r} (impulsive.certify)",
            f"the optimum was not certified ({exc}); the closed form is returned, {gap:.3g} % above "
            "the true lower bound",
            max_gap=mg,
            reconf=reconf,
            strict=strict,
        )
    plan = opt.plan
    gap = _gap_pct(opt.cost_mps, opt.dual_bound_mps)
    cf_gap = None if cf is None else _gap_pct(cf.total_dv_mps, opt.dual_bound_mps)
    if scheme == "auto" and cf_gap is not None and cf_gap <= 100.0 * mg:
        # the cheap bound could not certify the closed form, the optimum's dual bound (the dual bound of
        # the convex problem, issue 13 item 1) does: the closed form is returned, the optimum named beside it
        saving = cf.total_dv_mps - opt.cost_mps
        note = (
            f"the certified optimum costs {opt.cost_mps:.6g} m/s ({len(plan.maneuvers)} burns), "
            f"{100 * saving / cf.total_dv_mps:.2g} % less than this closed form: --scheme optimal returns it"
        )
        return _closed_form_answer(
            replace(cf, notes=tuple(cf.notes) + (note,)),
            opt.dual_bound_mps,
            cf_gap,
            "the optimum's dual bound (weak duality, [CD18] App. A)",
            f"the closed form is within {cf_gap:.3g} % of the optimum's dual bound (<= {100 * mg:g} %); its "
            f"own cheap bound ({tb.which!r}) did not certify it, so the optimum was computed to do so",
            max_gap=mg,
            reconf=reconf,
            strict=strict,
        )
    if scheme == "optimal":
        reason = "the certified optimum (--scheme optimal)"
    elif cf is None:
        reason = f"the closed form cannot plan this reconfiguration ({cf_error}); the certified optimum"
    else:
        reason = (
            f"the closed form ({cf.total_dv_mps:.6g} m/s) is "
            + ("infinitely" if cf_gap is None else f"{cf_gap:.3g} %")
            + f" above the optimum's dual bound (> {100 * mg:g} %): the certified optimum"
        )
    info = AutoInfo(
        scheme_used="optimal",
        gap_pct=gap,
        max_gap_pct=100.0 * mg if scheme == "auto" else None,
        bound_source="the optimum's dual bound (weak duality, [CD18] App. A)",
        closed_form_dv_mps=None if cf is None else cf.total_dv_mps,
        reason=reason,
    )
    return _with(plan, lower_bound=opt.dual_bound_mps, info=info, reconf=reconf, strict=strict)


def plan_scenario(
    name_or_path, naive: bool = False, *, scheme="closed-form", max_gap=DEFAULT_MAX_GAP, strict=False
):
    """``relorb plan SCENARIO [--naive] [--scheme S] [--max-gap G] [--strict]``: :func:`plan_reconfiguration`
    of a bundled scenario name or a TOML path."""
    return plan_reconfiguration(
        Reconfiguration.from_scenario(name_or_path), naive, scheme=scheme, max_gap=max_gap, strict=strict
    )

"""Report topic ``cluster``: [MMG14]'s establishment maneuver (Fig. 6, Section VI.A) and the
post-maneuver coast on the design model, via :mod:`relorb.cluster`.

Figures: ``cluster_fig6a_controls.png`` (sigma, gamma, mass per module), ``cluster_fig6b_steering.png``
(alpha, delta, inter-module distances during the maneuver), ``cluster_fig6c_thrust_rtn.png``
(T_r, T_t, T_n), ``cluster_fig6d_elements.png`` (a, e, i of every module),
``cluster_coast.png`` (30-day coast: d_ij vs D_min / D_max and the Eq. 6/9 bounds).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..constants import SECONDS_PER_DAY
from .core import Section, markdown_table, progress, pyplot, save_figure

SCENARIO = "mazal2014-establishment"
PAPER_PROPELLANT_KG = 0.060  # "approximately 60 grams of propellant per module" (Section VI.A)
STYLES = ("-", "--", "-")
WIDTHS = (1.2, 1.2, 2.4)  # the paper: solid DSM1, dashed DSM2, bold DSM3


def _continuous_deg(angle_rad, shown=None):
    """An angle history in degrees for plotting, NaN where not ``shown``: unwrapped within each contiguous
    shown arc (no 360-degree jump inside an arc: the raw alpha of DSM3 jumped from -90 to 270 deg where it
    crossed the branch cut of its atan2, which is no change of direction), each arc shifted by whole turns
    so that its mean lies in [-180, 180)."""
    a = np.asarray(angle_rad, dtype=float)
    shown = np.ones(a.shape, dtype=bool) if shown is None else np.asarray(shown, dtype=bool)
    out = np.full(a.shape, np.nan)
    idx = np.flatnonzero(shown)
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1) + 1
    for arc in np.split(idx, breaks):
        d = np.degrees(np.unwrap(a[arc]))
        out[arc] = d - 360.0 * np.floor((np.mean(d) + 180.0) / 360.0)
    return out


def _elements(states, mu):
    from ..cluster.hamiltonian import eccentricity, inclination, semi_major_axis

    r = np.moveaxis(states[..., :3], -1, 0)
    v = np.moveaxis(states[..., 3:6], -1, 0)
    return semi_major_axis(r, v, mu), eccentricity(r, v, mu), inclination(r, v)


def section(out_dir: Path, use_cache: bool = True) -> Section:
    """The ``cluster`` report section: [MMG14] Fig. 6 (establishment of Table 2) and a 30-day coast.

    The establishment solutions are cached in ``out_dir/cache/cluster`` (an interrupted report resumes;
    nothing outside ``out_dir`` is read); ``use_cache=False`` solves from nothing and writes no cache."""
    plt = pyplot()

    from ..cluster.coast import coast
    from ..cluster.establish import establish, replay_onoff
    from ..cluster.scenario import parse_cluster_scenario
    from ..orbit.frames import rtn_matrix

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scn = parse_cluster_scenario(SCENARIO)
    p = scn.problem
    progress(f"cluster: establishment maneuver (continuation to q = {scn.q_final:g})")
    cache_root = out_dir / "cache" / "cluster"
    est = establish(scn, use_cache=use_cache, cache_root=cache_root)
    progress("cluster: the same with the paper's cost (no disposal preference), to q = 1e4")
    scn0 = replace(scn, problem=replace(p, disposal_preference=0.0), q_final=1e4)
    est0 = establish(scn0, use_cache=use_cache, cache_root=cache_root)
    progress("cluster: propellant along the continuation (q = 1 .. 1e3)")
    from ..cluster.continuation import TPBVPSolution, default_schedule, solve_continuation
    from ..cluster.trajectory import sample_solution

    seen = []
    solve_continuation(
        p, default_schedule(1.0, 1e3, 2), verbose=False, on_step=lambda q, z, it: seen.append((q, z))
    )
    prop_vs_q = []
    for q_, z_ in seen:
        tr_ = sample_solution(TPBVPSolution(p, q_, z_, True, 0, 0.0, (), 0.0), 1001)
        prop_vs_q.append((float(q_), float(np.mean(tr_.states[:, 0, 6] - tr_.states[:, -1, 6]))))
    prop_vs_q.append((float(est.solution.q), float(np.mean(est.propellant_kg))))
    if est.onoff is not None:
        # issue 11: the law that is flown (the command profile after the switching-time polish), replayed
        # by scipy's DOP853; the switching functions of a singular module (eps = 0) cannot be flown as such
        progress("cluster: flying the command profile (polished on-off law) with scipy DOP853")
        from types import SimpleNamespace

        from ..cluster.hamiltonian import semi_major_axis as _sma
        from ..cluster.hamiltonian import terminal_metrics as _tm
        from ..cluster.onoff import replay_command_profile

        fin = replay_command_profile(p, json.loads(json.dumps(est.to_json()["command_profile"])))
        dr_, dv_, dm_ = _tm(fin, p.dt_1k, p.dOmega_1k, p.model.mu, p.relative_j2, p.model.re)
        rep = SimpleNamespace(
            metrics={"dr_m": dr_, "dv_mps": dv_, "dm_kg": dm_},
            a1_error_m=float(_sma(fin[0, :3], fin[0, 3:6], p.model.mu) - p.a_D),
        )
    else:
        progress("cluster: flying the exact on-off law (Eqs. 31, 33) from the final costates")
        rep = replay_onoff(est)
    progress("cluster: 30-day coast on the design model")
    targets = {"a": p.a_D, "e": p.e_D, "i": p.i_D}
    cst = coast(
        est.final_states,
        30.0,
        model=p.model,
        dt_1k=p.dt_1k,
        dOmega_1k=p.dOmega_1k,
        d_min=scn.d_min,
        d_max=scn.d_max,
        targets=targets,
        tolerances=scn.tolerances,
        scenario=scn.name,
    )

    tr = est.trajectory
    t_min = tr.t / 60.0
    n = p.n_modules
    names = scn.module_names
    figs = []

    def style(k):
        return dict(ls=STYLES[k % 3], lw=WIDTHS[k % 3], label=names[k])

    # ---- Fig. 6a: sigma, gamma, mass
    fig, axes = plt.subplots(n + 1, 1, figsize=(9, 2.1 * (n + 1)), sharex=True)
    for k in range(n):
        axes[k].plot(t_min, tr.sigma[k], color="tab:blue", lw=1.2, label=r"$\sigma$")
        axes[k].plot(t_min, tr.gamma[k], color="tab:red", lw=1.2, ls="--", label=r"$\gamma$")
        axes[k].set_ylabel(names[k])
        axes[k].set_ylim(-0.05, 1.05)
        axes[k].grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    for k in range(n):
        axes[n].plot(t_min, tr.states[k, :, 6], color="k", **style(k))
    axes[n].set_ylabel("mass (kg)")
    axes[n].legend(fontsize=8)
    axes[n].set_xlabel("time (min)")
    fig.suptitle("Fig. 6(a): on-off throttle, disposal and masses")
    figs.append("cluster_fig6a_controls.png")
    save_figure(fig, out_dir / figs[-1], dpi=110)

    # ---- Fig. 6b: steering angles and distances
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    on = tr.sigma > 0.5
    for k in range(n):
        a = _continuous_deg(tr.alpha[k], on[k])
        d = np.where(on[k], np.degrees(tr.delta[k]), np.nan)
        axes[0].plot(t_min, a, color="k", **style(k))
        axes[1].plot(t_min, d, color="k", **style(k))
    axes[0].set_ylabel(r"$\alpha$ (deg)")
    axes[1].set_ylabel(r"$\delta$ (deg)")
    axes[0].legend(fontsize=8)
    from ..cluster.coast import pairs_of

    for (i, j), ls in zip(pairs_of(n), ("-", "--", ":")):
        dij = np.linalg.norm(tr.states[i, :, :3] - tr.states[j, :, :3], axis=1)
        axes[2].plot(t_min, dij / 1e3, ls=ls, color="k", label=f"$d_{{{i + 1}{j + 1}}}$")
    axes[2].set_ylabel("distance (km)")
    axes[2].legend(fontsize=8)
    axes[2].set_xlabel("time (min)")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(r"Fig. 6(b): steering angles (shown while thrusting) and inter-module distances")
    figs.append("cluster_fig6b_steering.png")
    save_figure(fig, out_dir / figs[-1], dpi=110)

    # ---- Fig. 6c: thrust in RTN
    R = rtn_matrix(tr.states[..., :6])
    t_rtn = np.einsum("...ij,...j->...i", R, tr.thrust_eci)
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.0), sharex=True)
    for c, lab in enumerate(("$T_r$", r"$T_\theta$", "$T_h$")):
        for k in range(n):
            axes[c].plot(t_min, t_rtn[k, :, c] * 1e3, color="k", **style(k))
        axes[c].set_ylabel(lab + " (mN)")
        axes[c].grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[2].set_xlabel("time (min)")
    fig.suptitle("Fig. 6(c): thrust in the RTN frame of each module")
    figs.append("cluster_fig6c_thrust_rtn.png")
    save_figure(fig, out_dir / figs[-1], dpi=110)

    # ---- Fig. 6d: tracked elements
    a, e, inc = _elements(tr.states, p.model.mu)
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.0), sharex=True)
    for k in range(n):
        axes[0].plot(t_min, a[k] / 1e3, color="k", **style(k))
        axes[1].plot(t_min, e[k], color="k", **style(k))
        axes[2].plot(t_min, np.degrees(inc[k]), color="k", **style(k))
    axes[0].axhline(p.a_D / 1e3, color="tab:red", lw=0.8, ls=":", label="$a_D$")
    axes[1].axhline(p.e_D, color="tab:red", lw=0.8, ls=":", label="$e_D$")
    axes[2].axhline(math.degrees(p.i_D), color="tab:red", lw=0.8, ls=":", label="$i_D$")
    for ax, lab in zip(axes, ("a (km)", "e", "i (deg)")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[2].set_xlabel("time (min)")
    fig.suptitle("Fig. 6(d): osculating a, e, i during the maneuver")
    figs.append("cluster_fig6d_elements.png")
    save_figure(fig, out_dir / figs[-1], dpi=110)

    # ---- coast
    fig, ax = plt.subplots(1, 1, figsize=(9, 4.5))
    days = cst.t / SECONDS_PER_DAY
    colors = ("tab:blue", "tab:orange", "tab:green")
    for (i, j), d, (lo, hi), col, tr_ in zip(
        cst.pairs, cst.distances, cst.bounds, colors, cst.trend_m_per_day
    ):
        ax.plot(days, d / 1e3, color=col, lw=0.5, label=f"$d_{{{i + 1}{j + 1}}}$, trend {tr_:+.0f} m/day")
        ax.hlines([lo / 1e3, hi / 1e3], days[0], days[-1], colors=col, linestyles=":", lw=1.0)
    ax.axhline(scn.d_min / 1e3, color="r", lw=1.0, label="$D_{min}$")
    ax.axhline(scn.d_max / 1e3, color="r", lw=1.0, ls="--", label="$D_{max}$")
    ax.set_yscale("log")
    ax.set_xlabel("days after the maneuver")
    ax.set_ylabel("distance (km)")
    ax.set_title("Coast on the design model (J2 + drag); dotted: Eq. 6/9 bounds")
    ax.grid(alpha=0.3, which="both")
    ax.legend(
        fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0
    )  # outside: no curve hidden
    figs.append("cluster_coast.png")
    save_figure(fig, out_dir / figs[-1], dpi=110)

    # ---- tables and summary
    j = est.to_json()
    j0 = est0.to_json()
    prop = j["propellant_kg"]
    rows = [
        [
            names[k],
            f"{prop[k] * 1e3:.2f}",
            f"{PAPER_PROPELLANT_KG * 1e3:.0f} (approx.)",
            f"{j0['propellant_kg'][k] * 1e3:.2f}",
            f"{j['final_mass_kg'][k]:.9f}",
            f"{j['a_final_m'][k] - p.a_D:+.4f}",
            len(j["thrust_arcs_s"][k]),
            f"{sum(b - a_ for a_, b in j['disposal_arcs_s'][k]):.0f}",
            f"{est.onoff_fraction[k]:.4f}",
            f"{est0.onoff_fraction[k]:.3f}",
        ]
        for k in range(n)
    ]
    t1 = markdown_table(
        [
            "module",
            "propellant ours (g)",
            "paper (g)",
            "paper's cost, eps=0 (g)",
            "m(t_f) (kg)",
            "a(t_f) - a_D (m)",
            "thrust arcs",
            "disposal (s)",
            "on-off fraction",
            "on-off fraction eps=0",
        ],
        rows,
    )
    mrows = [
        [
            f"1-{k + 2}",
            f"{j['metrics']['dr_m'][k]:.3g}",
            f"{j['metrics']['dv_mps'][k]:.3g}",
            f"{j['metrics']['dm_kg'][k]:.3g}",
            f"{rep.metrics['dr_m'][k]:.3g}",
            f"{rep.metrics['dv_mps'][k]:.3g}",
            f"{rep.metrics['dm_kg'][k]:.3g}",
        ]
        for k in range(n - 1)
    ]
    t2 = markdown_table(
        [
            "pair",
            "dr (m) smoothed",
            "dv (m/s) smoothed",
            "dm (kg) smoothed",
            "dr (m) on-off flown",
            "dv (m/s) on-off flown",
            "dm (kg) on-off flown",
        ],
        mrows,
    )
    steps = [
        [f"{s.q:.3g}", s.iterations, f"{s.residual:.2e}", "yes" if s.converged else "no"]
        for s in est.solution.steps
    ]
    t3 = (
        markdown_table(["q", "Newton iterations", "max residual", "converged"], steps)
        if steps
        else "(the cache holds no continuation table: it was written by an older relorb; "
        "`relorb reproduce --force "
        "--no-cache` recomputes it)"
    )
    c_k = p.model.levels[1]
    t5 = markdown_table(
        ["q (ours, on S/C_k)", "paper's q (1/N)", "propellant per module (g)"],
        [[f"{q_:.3g}", f"{q_ / c_k:.3g}", f"{m_ * 1e3:.2f}"] for q_, m_ in prop_vs_q],
    )
    cj = cst.to_json()
    drift = cj["along_track_drift_pred_m_per_day"]
    pred = [abs(drift[jj] - drift[ii]) if drift else float("nan") for ii, jj in cst.pairs]
    crow = [
        [
            pr,
            f"{cj['distance_initial_m'][i] / 1e3:.3f}",
            f"{cj['distance_min_m'][i] / 1e3:.3f}",
            f"{cj['distance_max_m'][i] / 1e3:.3f}",
            f"{cj['trend_m_per_day'][i]:+.1f}",
            f"{pred[i]:.1f}",
            f"[{cj['bounds_eq6_9_m'][i][0] / 1e3:.3f}, {cj['bounds_eq6_9_m'][i][1] / 1e3:.3f}]",
        ]
        for i, pr in enumerate(cj["pairs"])
    ]
    t4 = markdown_table(
        [
            "pair",
            "d(t_f) (km)",
            "min (km)",
            "max (km)",
            "trend (m/day)",
            "|along-track drift| predicted (m/day)",
            "Eq. 6/9 bounds (km)",
        ],
        crow,
    )
    increasing = all(v > 0 for v in cj["trend_m_per_day"])
    r1 = float(np.linalg.norm(est.final_states[0, :3]))
    n1 = math.sqrt(p.model.mu / j["a_final_m"][0] ** 3)
    y_k = [r1 * (n1 * dt + dO * math.cos(p.i_D)) for dt, dO in zip(p.dt_1k, p.dOmega_1k)]
    trend_text = (
        "The secular trend of every distance is increasing, as Section V prefers: Theorem 1 gives "
        "a_k > a_1, and Eq. 64 puts module k "
        + ", ".join(f"{y / 1e3:+.2f} km" for y in y_k)
        + " along-track of DSM1 (behind when negative), so the modules with the longer period fall further "
        "behind."
        if increasing
        else "Not every secular trend is increasing: "
        + ", ".join(f"d_{pr} {v:+.1f} m/day" for pr, v in zip(cj["pairs"], cj["trend_m_per_day"]))
        + "."
    )
    outside = [
        pr
        for pr, (lo, hi), dmin, dmax in zip(
            cj["pairs"], cj["bounds_eq6_9_m"], cj["distance_min_m"], cj["distance_max_m"]
        )
        if dmin < lo or dmax > hi
    ]
    bound_text = (
        f"under J2 and drag the distances of pairs {', '.join(outside)} leave them during the coast"
        if outside
        else "the distances stay inside them for the whole coast"
    )
    md = f"""Scenario `{SCENARIO}` (Table 2, Section VI.A): three modules, Mode IV thrusters
(T_n = {p.model.thrust_n} N, Isp = {p.model.isp_s} s), t_f = {p.t_f:g} s, Eqs. 18-20 active. Solved by single
shooting with heyoka variational equations and continuation in q (applied to S/C_k; the paper's
q [1/N] = our q / C_k) up to q = {j["q_final"]:g}: {j["iterations"]} Newton iterations,
{j["solve_s"]:.1f} s{" (time of the earlier run that computed it: this run read the solution from `cache/` and re-checked its residual)" if est.from_cache else " (this run)"}, boundary residual {j["boundary_residual"]:.1e}
(canonical units), converged = {j["converged"]}.

{t1}

Propellant: ours {np.mean(prop) * 1e3:.2f} g per module against the paper's "approximately 60 g"
({(np.mean(prop) / PAPER_PROPELLANT_KG - 1) * 100:+.1f} %). The paper does not list its exact solution
(Fig. 6 only), so agreement at the few-percent level is what can be checked. The smoothed solutions
spend more than the on-off optimum; the paper stopped at its q = 1e4 1/N, which is our q = {1e4 * c_k:.0f}:

{t5}

With the paper's cost
(eps = 0) the optimum is degenerate for DSM2: it must burn more than it needs (Eq. 20) and does so on
singular arcs (sigma, gamma strictly between 0 and 1 for most of the maneuver, on-off fraction
{est0.onoff_fraction[1]:.3f}); the flown law breaks the tie lexicographically (the regular modules first,
then DSM2 alone, disposing in one arc from t_i; eps = {p.disposal_preference}), at the same propellant
({(np.mean(prop) - np.mean(j0["propellant_kg"])) * 1e3:+.3f} g per module against the q = 1e4 solution).

Terminal constraints (Eq. 67 metrics): for the smoothed law at the final q, and for the on-off law that is
flown (the command profile after the switching-time polish, millisecond epochs) replayed by an independent
integrator (scipy DOP853):

{t2}

Theorem 1: a_k(t_f) > a_1(t_f) holds ({", ".join(f"a_{k + 1} - a_1 = {j['a_final_m'][k] - j['a_final_m'][0]:+.4f} m" for k in range(1, n))}).
Its proof is incomplete: Eq. 51 drops the second-order energy terms (dv^2/2 - mu dr^2/r^3), and the
correct condition is e < 1/sqrt(3) = 0.577 instead of 0.681 (see `relorb.cluster.theory`).

Continuation:

{t3}

Coast of 30 days on the design model (J2 + constant-density drag) from the terminal states, with
events on D_min = {scn.d_min:g} m, D_max = {scn.d_max / 1e3:g} km (Eq. 65) and the Eq. 2 tolerances of DSM1:
within bounds = {cj["within_bounds"]}, {len(cj["events"])} events.

{t4}

{trend_text}
The prediction column is Section V made quantitative: mean a_k - a_1 = {", ".join(f"{v:+.2f} m" for v in cj["mean_da_m"][1:])}
(first-order J2 mean elements; the osculating differences are only {", ".join(f"{j['a_final_m'][k] - j['a_final_m'][0]:+.3f} m" for k in range(1, n))}),
and the secular J2 rates turn them into along-track drifts; the distance grows a little slower than
the along-track separation because part of d_ij is cross-track (the Delta Omega offset).
The Eq. 6/9 bounds are Keplerian statements about the exact Eq. 5 states; {bound_text} (the paper: "for
full astrodynamical models the obtained theoretical bounds are not strictly valid"). Extrapolating the 30-day trend of d_12 to the 3-year mission gives
{(cj["distance_final_m"][0] + cj["trend_m_per_day"][0] * (3 * 365.25 - 30)) / 1e3:.0f} km < D_max, consistent with
Fig. 7(a) (bounded for the whole mission); the 3-year high-fidelity mission, with its re-establishments, is the
section "Mission lifetime" below.

![Fig. 6(a)]({figs[0]})

*Fig. 6(a) of [MMG14]: throttle sigma and disposal gamma of each module (on-off at the final q) and the
module masses, equal at t_f (Eq. 20).*

![Fig. 6(b)]({figs[1]})

*Fig. 6(b): steering angles alpha (continuous within each thrust arc, each arc in [-180, 180) deg) and delta, drawn only while the module
thrusts, and the inter-module distances during the maneuver.*

![Fig. 6(c)]({figs[2]})

*Fig. 6(c): thrust of each module in its own RTN frame (radial, along-track, cross-track), mN.*

![Fig. 6(d)]({figs[3]})

*Fig. 6(d): osculating a, e, i of every module; dotted red: the targets a_D, e_D, i_D of Eq. 18 (tracked by DSM1).*

![Coast]({figs[4]})

*Coast of 30 days on the design model from the terminal states: inter-module distances (log scale) with
D_min / D_max (red) and the Eq. 6/9 bounds (dotted, one colour per pair); the legend gives each secular trend.*
"""  # noqa: E501  report template: each line is a line of the written Markdown
    summary = {
        "scenario": SCENARIO,
        "establishment": j,
        "propellant_per_module_g": {"ours": float(np.mean(prop) * 1e3), "paper": PAPER_PROPELLANT_KG * 1e3},
        "propellant_vs_q": [
            {"q": q_, "q_paper_per_N": q_ / c_k, "propellant_kg": m_} for q_, m_ in prop_vs_q
        ],
        "paper_cost_eps0": {
            "propellant_kg": j0["propellant_kg"],
            "onoff_fraction": list(est0.onoff_fraction),
            "q_final": j0["q_final"],
        },
        "onoff_fraction": list(est.onoff_fraction),
        "theorem1": {
            "holds": bool(est.theorem1),
            "a_k_minus_a_1_m": [j["a_final_m"][k] - j["a_final_m"][0] for k in range(1, n)],
        },
        "onoff_replay_metrics": {k: [float(x) for x in v] for k, v in rep.metrics.items()},
        "onoff_replay_a1_error_m": rep.a1_error_m,
        "coast": cj,
    }
    return Section(
        key="cluster",
        title="Cluster establishment and coast ([MMG14], Fig. 6, Section VI.A)",
        markdown=md,
        summary=summary,
        figures=tuple(figs),
    )

"""Report topic ``mission``: [MMG14]'s mission lifetime (Fig. 1 loop, Fig. 7) flown by
:func:`relorb.cluster.mission.run_mission`, beside the seed's claim (Sec. VI.A: "only one initial
establishment maneuver, consuming approximately 60 grams of propellant per module", the bounds of Eqs. 1-2
never exceeded in 3 years).

Runs (the Table 2 cluster, 3 years each in the scenarios):

| label             | scenario                     | drag                                            | epoch      | Eq. 19 terminal model |
|-------------------|------------------------------|-------------------------------------------------|------------|-----------------------|
| ussa76-2023       | mazal2014-mission            | USSA76 (static, the seed's)                     | 2023-06-01 | paper                 |
| ussa76-2023-j2    | mazal2014-mission-j2         | USSA76                                          | 2023-06-01 | J2 in the time shift  |
| msis-max-2023     | mazal2014-mission-msis-max   | NRLMSISE-00, observed space weather (solar max) | 2023-06-01 | paper                 |
| msis-min-2018     | mazal2014-mission-msis-min   | NRLMSISE-00, observed space weather (solar min) | 2018-06-01 | paper                 |

A 3-year run costs ~10 CPU min (more when it re-establishes), so the report does not fly them itself.
For each run it takes, in this order:

1. a *finished* run of the same mission (same scenario file and options: the hash in ``mission.json``)
   in ``$RELORB_MISSION_RESULTS/<label>`` (e.g. the ``--out`` directories of ``relorb cluster mission``)
   or in ``out_dir/mission/<label>`` (an earlier report);
2. otherwise it flies the run for :data:`SHORT_DAYS` days only (checkpointed in ``out_dir/mission/<label>``,
   resumed from there) and says so in the text; the 3-year numbers measured on this project's machine are
   then shown from :mod:`relorb.report.mission_recorded` (numbers only, with the commit and date of the
   runs), labelled as a record, not as this report's result.

``RELORB_MISSION_YEARS`` (or ``years``) forces the length of every run (flown here, resumed).

| quantity | unit |
|----------|------|
| propellant | g per module |
| distances  | km |
"""  # noqa: E501  wide table in the docstring

from __future__ import annotations

import os
import shutil
from dataclasses import replace
from pathlib import Path

from .core import Section, markdown_table, progress

#: (label, scenario, drag, terminal model); the epoch is the scenario's ``mission.epoch_utc``
RUNS = (
    ("ussa76-2023", "mazal2014-mission", "USSA76", "paper"),
    ("ussa76-2023-j2", "mazal2014-mission-j2", "USSA76", "j2"),
    ("msis-max-2023", "mazal2014-mission-msis-max", "NRLMSISE-00 (solar max)", "paper"),
    ("msis-min-2018", "mazal2014-mission-msis-min", "NRLMSISE-00 (solar min)", "paper"),
)
#: length of a run the report flies itself when no finished run is found [days]
SHORT_DAYS = 30.0


def _row(label, name, drag, model, epoch, doc, source):
    est = doc["establishments"]
    return [
        label,
        drag,
        model,
        epoch[:10],
        f"{doc['years']:.4g} ({doc['coast_days'] / 365.25:.3f})",
        source,
        "yes" if doc["success"] else f"no: {doc['message']}",
        len(est),
        sum(1 for e in est if not e["converged"]),
        sum(1 for e in est if e["converged"] and e.get("flown") == "smoothed"),
        len(doc["violations"]),
        "; ".join(f"{v['epoch_utc'][:10]} {v['bound']} {v['which']}" for v in doc["violations"]) or "-",
        ", ".join(f"{1e3 * p:.2f}" for p in doc["propellant_kg"]),
        ", ".join(f"{d / 1e3:.3g}" for d in doc["distance_min_m"]),
        ", ".join(f"{d / 1e3:.4g}" for d in doc["distance_max_m"]),
    ]


HEADER = [
    "run",
    "drag",
    "Eq. 19",
    "epoch",
    "years (coasted)",
    "source",
    "completed",
    "establishments",
    "failed",
    "flown smoothed",
    "violations",
    "violation epochs (bound, which)",
    "propellant [g/module]",
    "min distance [km] (12, 13, 23)",
    "max distance [km] (12, 13, 23)",
]


def _finished(label, name, cfg, out_dir):
    """(doc, directory) of a finished run of this mission, or (None, None)."""
    from ..cluster.mission import finished_result

    dirs = []
    if os.environ.get("RELORB_MISSION_RESULTS"):
        dirs.append(Path(os.environ["RELORB_MISSION_RESULTS"]) / label)
    dirs.append(out_dir / "mission" / label)
    for d in dirs:
        doc = finished_result(d, name, cfg)
        if doc is not None:
            return doc, d
    return None, None


def section(out_dir: Path, years: float | None = None) -> Section:
    """Read (or fly short) the runs of :data:`RUNS`; see the module docstring."""
    from ..cluster import parse_cluster_scenario
    from ..cluster.establish import establish
    from ..cluster.mission import design_coast_figure, mission_config, run_mission

    out_dir = Path(out_dir)
    if years is None and os.environ.get("RELORB_MISSION_YEARS"):
        years = float(os.environ["RELORB_MISSION_YEARS"])
    rows, figures, short = [], [], []
    summary = {
        "seed_claim": {"establishments": 1, "propellant_g_per_module": 60.0, "violations": 0, "years": 3.0},
        "runs": {},
    }
    for label, name, drag, model in RUNS:
        cfg = mission_config(name, years=years)
        doc, src = (None, None) if years is not None else _finished(label, name, cfg, out_dir)
        run_dir = out_dir / "mission" / label
        if doc is not None:
            progress(f"mission: {label}: the finished run in {src}")
            source = "finished run" if src == run_dir else f"finished run ({src})"
            fig = Path(src) / "fig7_mission.png"
            if src != run_dir and fig.is_file():
                run_dir.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(fig, run_dir / "fig7_mission.png")
        else:
            if years is None:
                cfg = replace(cfg, years=SHORT_DAYS / 365.25)
                short.append(label)
            progress(f"mission: {label}: flying {cfg.years * 365.25:.4g} days")
            res = run_mission(name, run_dir, resume=True, cfg=cfg, verbose=True)
            doc = res.to_json()
            source = "flown here"
        doc = {k: v for k, v in doc.items() if k not in ("force_model",)}
        summary["runs"][label] = {**doc, "source": source, "drag": drag, "terminal_model": model}
        rows.append(_row(label, name, drag, model, cfg.epoch_utc, doc, source))
        if (run_dir / "fig7_mission.png").is_file():
            figures.append(f"mission/{label}/fig7_mission.png")
    scn = parse_cluster_scenario("mazal2014-mission")
    est = establish(scn, verbose=False)
    design_coast_figure(out_dir / "mission" / "fig7_design_30d.png", scn, est, 30.0)
    figures.append("mission/fig7_design_30d.png")
    seed_row = ["[MMG14] (claim, Sec. VI.A, Fig. 7)", "USSA76", "paper", "-", "3", "the paper", "yes"]
    seed_row += [1, 0, 0, 0, "-", "~60", "> 0.1 (Eq. 1)", "< 250 (Eq. 1)"]
    runs = summary["runs"]
    if "msis-max-2023" in runs and "msis-min-2018" in runs:
        hi, lo = runs["msis-max-2023"], runs["msis-min-2018"]

        def brief(r):
            return (
                f"{len(r['establishments'])} establishment(s), {len(r['violations'])} violation(s) "
                f"({', '.join(v['epoch_utc'][:10] + ' ' + v['bound'] for v in r['violations']) or 'none'}), "
                f"{1e3 * max(r['propellant_kg']):.2f} g per module over {r['coast_days'] / 365.25:.3g} yr"
            )

        summary["solar_activity"] = {"max": brief(hi), "min": brief(lo)}
        solar = [
            "Solar activity (NRLMSISE-00, observed space weather): at the cycle-25 maximum (2023-06-01) "
            f"{brief(hi)}; at the cycle 24/25 minimum (2018-06-01) {brief(lo)}. The static USSA76 of the "
            "seed sees neither.",
            "",
        ]
    else:
        solar = []
    md = [
        "Seed 001 Sec. VI.A claims one establishment of ~60 g per module and no violation of Eqs. 1-2 in 3 "
        "years under the coasting model (Fig. 7). Ours (Eq. 2 on osculating elements, as Sec. II says; the "
        "on-off law flown as polished, else the smoothed law ('flown smoothed'); re-establishments from the "
        "coast's osculating states at the violation, with the same terminal constraints over 3 orbits "
        "(`mission.reestablish_t_f_s`); a failed establishment ends a run and is counted in 'failed'):",
        "",
        markdown_table(HEADER, [seed_row] + rows),
        "",
        *solar,
    ]
    if short:
        md += [
            f"**Not the 3-year mission:** {', '.join(short)} were flown here for {SHORT_DAYS:g} days only "
            "(no finished 3-year run of the same scenario and options was found in "
            "`$RELORB_MISSION_RESULTS/<run>` or in this report's `mission/<run>`; a 3-year run is ~10 CPU "
            "min: `relorb cluster mission SCENARIO --out DIR/<run>`, then `RELORB_MISSION_RESULTS=DIR`).",
            "",
        ]
        rec = _recorded()
        if rec is not None:
            summary["recorded"] = rec
            md += [
                f"Recorded 3-year runs ({rec['note']}; numbers only, not recomputed by this report):",
                "",
                markdown_table(HEADER, [r["row"] for r in rec["runs"]]),
                "",
            ]
    summary["short_runs"] = short
    summary["headline"] = "; ".join(
        f"{r[0]}: {r[7]} establishment(s), {r[10]} violation(s), {r[12]} g ({r[4]} yr, {r[5]})" for r in rows
    )
    md += [f"![{f}]({f})" for f in figures]
    return Section(
        key="mission",
        title="Mission lifetime ([MMG14] Fig. 1 loop, Fig. 7)",
        markdown="\n".join(md),
        summary=summary,
        figures=tuple(figures),
    )


def _recorded():
    """The recorded 3-year runs (:data:`relorb.report.mission_recorded.RECORDED`, a copy) or None."""
    import copy

    try:
        from .mission_recorded import RECORDED

        rec = copy.deepcopy(RECORDED)
        for r in rec["runs"]:
            args = (r["label"], r["scenario"], r["drag"], r["terminal_model"], r["epoch_utc"], r["result"])
            r["row"] = _row(*args, "recorded")
        return rec
    except (ImportError, KeyError, TypeError, ValueError):
        return None

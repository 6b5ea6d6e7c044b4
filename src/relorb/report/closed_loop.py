"""[MMG14] Fig. 8: histograms of the Eq. 67 metrics, open loop (light) vs closed loop (dark).

* :func:`fig8_figure` draws the three histograms from a campaign table (``pyarrow.Table`` or a
  list of record dicts with ``mode``, ``success`` and the ``delta_*`` columns);
* :func:`campaign_figures` is the ``cluster-closed-loop`` hook of ``relorb campaign report``;
* :func:`section` is the ``closed-loop`` topic of ``relorb reproduce``: a 22-run campaign of
  ``mazal2014-closed-loop`` (1160 s re-plans, as the paper), resumed from its store if present.

| metric      | unit |
|-------------|------|
| delta_r_m   | m    |
| delta_v_mps | m/s  |
| delta_m_kg  | kg   |
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .core import Section, markdown_table, progress, pyplot, save_figure

METRICS = (
    ("delta_r_m", "position miss [m]"),
    ("delta_v_mps", "velocity miss [m/s]"),
    ("delta_m_kg", "mass mismatch [kg]"),
)
FIG8 = "fig8_closed_loop.png"


def _rows(table):
    return table.to_pylist() if hasattr(table, "to_pylist") else list(table)


def fig8_figure(table, path, bins: int = 12) -> dict:
    """Draw Fig. 8 (three panels, logarithmic bins shared by both modes) into ``path``; returns the
    values drawn ``{metric: {"open": [...], "closed": [...]}}`` (successful records only)."""
    rows = _rows(table)
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    drawn = {}
    for ax, (col, label) in zip(axes, METRICS):
        vals = {
            m: [
                float(r[col])
                for r in rows
                if r.get("mode") == m
                and r.get("success", True)
                and r.get(col) is not None
                and math.isfinite(float(r[col]))
                and float(r[col]) > 0
            ]
            for m in ("open", "closed")
        }
        drawn[col] = vals
        allv = vals["open"] + vals["closed"]
        if allv:
            lo, hi = min(allv), max(allv)
            edges = (
                np.geomspace(lo / 1.05, hi * 1.05, bins + 1) if hi > lo else np.array([lo / 1.1, hi * 1.1])
            )
            ax.hist(
                vals["open"], bins=edges, color="#9ecae1", edgecolor="k", linewidth=0.5, label="open loop"
            )
            ax.hist(
                vals["closed"],
                bins=edges,
                color="#08306b",
                alpha=0.85,
                edgecolor="k",
                linewidth=0.5,
                label="closed loop",
            )
            ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
    fig.suptitle("[MMG14] Fig. 8: Eq. 67 metrics (largest over k), open vs closed loop")
    save_figure(fig, path)
    return drawn


def campaign_figures(table, manifest, out_dir) -> list:
    """``relorb campaign report`` hook of the cluster-closed-loop kind: writes Fig. 8."""
    fig8_figure(table, Path(out_dir) / FIG8)
    return [FIG8]


def _stats(v):
    if not v:
        return None, None, None
    a = np.asarray(v, dtype=float)
    return float(np.median(a)), float(np.percentile(a, 95)), float(a.max())


def section(out_dir: Path, n_runs: int = 22, seed: int = 1, options: dict | None = None) -> Section:
    """The ``closed-loop`` topic: a ``n_runs`` campaign (seed 1) of mazal2014-closed-loop in
    ``out_dir/closed-loop-campaign`` (resumed if there), Fig. 8 and the metric table."""
    from ..campaign import store
    from ..campaign.engine import run_campaign

    camp = Path(out_dir) / "closed-loop-campaign"
    resume = (camp / "campaign.json").exists()
    progress(f"closed-loop: {n_runs}-run campaign in {camp}{' (resuming)' if resume else ''}")
    res = run_campaign(
        "mazal2014-closed-loop", camp, n_runs=n_runs, seed=seed, options=options or {}, resume=resume
    )
    manifest = store.read_manifest(camp)
    table = store.read_records(camp, manifest["modes"])
    drawn = fig8_figure(table, Path(out_dir) / FIG8)
    rows = []
    summary = {
        "runs": res.runs,
        "failed": res.failed,
        "closed_loop_better_fraction": res.closed_loop_better_fraction,
        "elapsed_s": res.elapsed_s,
        "metrics": {},
    }
    for col, _label in METRICS:
        for mode in ("open", "closed"):
            med, p95, mx = _stats(drawn[col][mode])
            rows.append([col, mode, med, p95, mx])
            summary["metrics"].setdefault(col, {})[mode] = {"median": med, "p95": p95, "max": mx}
    recs = _rows(table)
    replans = [r for r in recs if r.get("mode") == "closed"]
    n_rp = sum(int(r.get("replans") or 0) for r in replans)
    n_fail = sum(int(r.get("replans_failed") or 0) for r in replans)
    summary["replans"], summary["replans_failed"] = n_rp, n_fail
    frac = res.closed_loop_better_fraction
    md = "\n".join(
        [
            (
                f"{res.runs} Monte Carlo runs (seed {seed}, re-plan every 1160 s as the paper), "
                "truth model EGM2008 10x10 + "
                "NRLMSISE-00, thrust errors eps_Tk ~ N(0, 0.010 N), Eq. 41 noise. "
                "The paper shows histograms only "
                "(no numbers): its claim is that the closed loop reduces every metric."
            ),
            "",
            markdown_table(["metric", "mode", "median", "p95", "max"], rows),
            "",
            (
                "Closed loop better on every metric in "
                f"{'-' if frac is None else f'{100 * frac:.0f} %'} of the runs; "
                f"{n_fail} of {n_rp} re-plans failed (the previous plan was kept)."
            ),
            "",
            f"![Fig. 8]({FIG8})",
            "",
        ]
    )
    return Section(
        key="closed_loop",
        title="Closed-loop guidance under errors ([MMG14], Sec. VI.B, Fig. 8)",
        markdown=md,
        summary=summary,
        figures=(FIG8,),
    )

"""``relorb reproduce``: every figure and table of both seeds, side by side with ours.

Each topic is a module of this package with ``section(out_dir) -> Section`` (see
:mod:`relorb.report.core`). This module runs them in order, keeps each finished
section in ``out_dir/sections/<key>.json`` so an interrupted run resumes where it
stopped, and writes ``summary.json`` and ``report.md`` atomically.

The output directory is checked writable before anything is computed. ``summary.json`` says
``"complete": false`` (``"state": "running"``) from the start of a run until its end, so an
interrupted run never leaves an old ``complete: true`` behind. A ``sections/*.json`` that cannot
be read back (corrupt, truncated, another layout) is recomputed. ``report.md`` opens with a summary
table of every topic. With ``use_cache=False`` no cache outside ``out_dir`` is read or written (the
cluster topic solves from nothing); by default the cluster topic keeps its solver cache in
``out_dir/cache``, never in ``~/.cache``, so a report depends only on what its own runs left.
"""

from __future__ import annotations

import importlib
import inspect
import json
import time
from dataclasses import asdict
from pathlib import Path

from .. import __version__
from ..output import check_writable_dir, write_atomic
from ..result import jsonable
from .core import Section, markdown_table, progress

#: The report topics, in the order they appear in report.md.
TOPICS = (
    "stm_accuracy",
    "formation",
    "optimal",
    "cluster",
    "formation-robustness",
    "force-terms",
    "closed-loop",
    "mission",
)


def _load_cached(topic: str, out_dir: Path, cache_dir: Path) -> Section | None:
    """The finished section of an earlier run, if it and all its figures are still there."""
    cached = cache_dir / f"{topic}.json"
    if not cached.exists():
        return None
    try:
        data = json.loads(cached.read_text(encoding="utf-8"))
        figures = tuple(str(f) for f in data.get("figures", ()))
        section = Section(**{**data, "figures": figures})
        if (
            section.key != topic
            or not isinstance(section.markdown, str)
            or not isinstance(section.summary, dict)
            or not isinstance(section.title, str)
            or any("/" in f or f.startswith(".") for f in figures)
        ):
            raise ValueError("not a section of this topic")
    except (OSError, ValueError, TypeError, AttributeError, RecursionError) as exc:
        progress(f"{topic}: {cached} is unreadable ({type(exc).__name__}); recomputing the section")
        return None
    if not all((out_dir / f).exists() for f in figures):
        return None
    return section


def _run_topic(topic: str, out_dir: Path, cache_dir: Path, force: bool, use_cache: bool = True) -> Section:
    if not force:
        section = _load_cached(topic, out_dir, cache_dir)
        if section is not None:
            progress(f"{topic}: reusing the finished section in {cache_dir} (use --force to redo)")
            return section
    module = importlib.import_module(f"relorb.report.{topic.replace('-', '_')}")
    progress(f"{topic}: running")
    t0 = time.perf_counter()
    kw = {"use_cache": use_cache} if "use_cache" in inspect.signature(module.section).parameters else {}
    section = module.section(out_dir, **kw)
    progress(f"{topic}: done in {time.perf_counter() - t0:.1f} s")
    write_atomic(cache_dir / f"{topic}.json", json.dumps(asdict(section), indent=1, default=jsonable))
    return section


def _headline(topic, summary) -> str:
    """One line of the report's opening summary from a section's summary (empty when nothing fits)."""
    try:
        if topic == "cluster":
            e = summary["establishment"]
            return (
                f"propellant {summary['propellant_per_module_g']['ours']:.2f} g per module (paper ~60 g), "
                f"converged = {e['converged']} at q = {e['q_final']:g}, coast within bounds = "
                f"{summary['coast']['within_bounds']}"
            )
        if topic == "formation":
            ok = [n for n, t in summary["tests"].items() if t.get("status") == "ok"]
            return f"{len(ok)} of {len(summary['tests'])} tests of [CD18] planned and flown with J2"
        if topic == "stm_accuracy":
            ch = summary["chiefs"]
            return (
                f"{len(ch)} chiefs x {len(summary['models'])} STM models flown to 30 days; "
                "every run verified = "
                f"{all(c.get('success') for c in ch.values())}"
            )
        if topic == "optimal":
            return (
                f"{len(summary['tests'])} tests optimised with a dual certificate; "
                "the optimum is below Eq. 21 "
                f"(no bound) in {summary['eq21_fails']} of {len(summary['eq21_scan'])} scanned cases"
            )
        for key in ("headline", "summary"):
            if isinstance(summary.get(key), str):
                return summary[key]
    except (KeyError, TypeError, ValueError):
        pass
    return ""


def reproduce(out_dir, topics=TOPICS, force=False, use_cache=True) -> dict:
    """Run the report ``topics`` into ``out_dir``; return the summary written to ``summary.json``.

    ``report.md`` and ``summary.json`` always cover every topic of :data:`TOPICS`: a topic not asked
    for this time is taken from an earlier run's ``sections/`` if there, else marked ``"not run"``.
    A topic whose module fails is recorded with ``"status": "failed"`` and its error message, the
    others still run, and the summary's ``"complete"`` is then false. ``use_cache=False``: see the
    module docstring. Raises InvalidInputError, before computing anything, if ``out_dir`` cannot be
    written.
    """
    out_dir = check_writable_dir(Path(out_dir))
    cache_dir = check_writable_dir(out_dir / "sections", "sections directory")
    summary = {
        "relorb_version": __version__,
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "complete": False,
        "state": "running",
        "cache": "out_dir/cache" if use_cache else "none",
        "sections": {},
    }

    def save_summary():
        write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2, default=jsonable))

    save_summary()  # complete: false until this run ends (an interrupted run leaves it so)
    body, rows = [], []
    try:
        for i, topic in enumerate(TOPICS, 1):
            if topic in topics:
                progress(f"[{i}/{len(TOPICS)}] {topic}")
                try:
                    section = _run_topic(topic, out_dir, cache_dir, force, use_cache)
                except Exception as exc:  # a broken topic must not hide the others
                    progress(f"{topic}: FAILED: {type(exc).__name__}: {exc}")
                    summary["sections"][topic] = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
                    body.append(f"## {topic}\n\n**Failed**: `{type(exc).__name__}: {exc}`\n")
                    rows.append([topic, "**failed**", f"{type(exc).__name__}: {exc}"])
                    save_summary()
                    continue
            else:
                section = _load_cached(topic, out_dir, cache_dir)
                if section is None:
                    summary["sections"][topic] = {"status": "not run"}
                    body.append(f"## {topic}\n\n*Not run* (`relorb reproduce --only {topic}` runs it).\n")
                    rows.append([topic, "not run", f"`relorb reproduce --only {topic}` runs it"])
                    continue
            summary["sections"][section.key] = {
                "status": "ok",
                "title": section.title,
                "figures": list(section.figures),
                **section.summary,
            }
            body.append(f"## {section.title}\n\n{section.markdown}\n")
            rows.append(
                [f"[{section.title}](#{_anchor(section.title)})", "ok", _headline(topic, section.summary)]
            )
            save_summary()
    except KeyboardInterrupt:
        summary["state"] = "interrupted"
        save_summary()
        raise
    summary["complete"] = all(s.get("status") == "ok" for s in summary["sections"].values())
    summary["state"] = "finished"
    head = (
        f"# relorb reproduction report\n\nrelorb {__version__}, {summary['generated_utc']}. "
        "Every number below "
        "is computed by this run (or resumed from `sections/`"
        + (", and the cluster solver's cache in `cache/`" if use_cache else "; no solver cache was used")
        + "); the paper's value stands beside ours with the tolerance we defend.\n\n"
        f"## Summary\n\nComplete: **{'yes' if summary['complete'] else 'no'}**.\n\n"
        + markdown_table(["section", "status", "result"], rows)
        + "\n"
    )
    write_atomic(out_dir / "report.md", "\n".join([head, *body]))
    save_summary()
    return summary


def _anchor(title: str) -> str:
    """The GitHub-style anchor of a Markdown heading."""
    keep = "".join(c for c in title.lower() if c.isalnum() or c in " -_")
    return keep.replace(" ", "-")

"""The ``mission`` report topic (relorb.report.mission): slow (it flies the mission runs), resumable."""

from __future__ import annotations

import pytest


def test_mission_is_a_topic():
    from relorb.report.reproduce import TOPICS

    assert "mission" in TOPICS


@pytest.mark.slow
def test_mission_section_short_runs(tmp_path, monkeypatch):
    """The section flies its four runs (here 5 days each: RELORB_MISSION_YEARS), writes Fig. 7 per run and the
    30-day design-model coast, and a second call resumes from the checkpoints (no segment recomputed)."""
    from relorb.report import mission

    monkeypatch.setenv("RELORB_MISSION_YEARS", repr(5.0 / 365.25))
    monkeypatch.setenv("RELORB_CACHE_DIR", str(tmp_path / "cache"))
    sec = mission.section(tmp_path)
    assert sec.key == "mission" and len(sec.summary["runs"]) == 4
    for f in sec.figures:
        assert (tmp_path / f).is_file(), f
    for run in sec.summary["runs"].values():
        assert run["success"] and run["establishments"][0]["converged"]
    again = mission.section(tmp_path)
    assert all(r["resumed_segments"] == r["segments"] for r in again.summary["runs"].values())


def test_recorded_runs_are_rows_of_the_table():
    """The recorded 3-year runs (relorb.report.mission_recorded) fill the table; each says whether it
    completed, how many establishments, and its propellant per module."""
    from relorb.report.mission import HEADER, _recorded

    rec = _recorded()
    assert rec is not None and rec["runs"] and "note" in rec
    for r in rec["runs"]:
        assert len(r["row"]) == len(HEADER) and r["row"][5] == "recorded"
        res = r["result"]
        assert len(res["propellant_kg"]) == 3 and len(res["establishments"]) >= 1
        # a completed run has every establishment converged; a run that stopped names the failed one
        if res["completed"]:
            assert all(e["converged"] for e in res["establishments"])
        else:
            assert not res["establishments"][-1]["converged"] and "failed" in res["message"]

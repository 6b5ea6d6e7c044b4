"""The cluster report topic writes Fig. 6's content and the coast, with a JSON-able summary."""

import json

import pytest


@pytest.mark.slow
def test_cluster_section(tmp_path, monkeypatch):
    monkeypatch.setenv("RELORB_CACHE_DIR", str(tmp_path / "cache"))
    from relorb.report.cluster import section

    s = section(tmp_path)
    assert s.key == "cluster"
    for f in s.figures:
        assert (tmp_path / f).stat().st_size > 10_000
    assert len(s.figures) == 5
    summary = json.loads(json.dumps(s.summary))
    assert summary["propellant_per_module_g"]["paper"] == 60.0
    assert summary["coast"]["days"] == 30.0
    assert summary["theorem1"]["holds"]
    assert "Fig. 6" in s.markdown
    # issue 9: the continuation table is always there, the timing says whose it is, and the cache is the
    # report's own (OUT/cache/cluster), never RELORB_CACHE_DIR / ~/.cache
    assert "| q | Newton iterations |" in s.markdown and "(this run)" in s.markdown
    assert list((tmp_path / "cache" / "cluster").glob("establish-*.json"))
    assert not list((tmp_path / "cache").glob("establish-*.json"))  # RELORB_CACHE_DIR is not used
    again = section(tmp_path)
    assert "| q | Newton iterations |" in again.markdown
    assert "time of the earlier run that computed it" in again.markdown
    assert again.summary["establishment"]["propellant_kg"] == pytest.approx(
        s.summary["establishment"]["propellant_kg"], rel=1e-12
    )
    assert "*Fig. 6(a) of [MMG14]" in s.markdown  # captions under the figures

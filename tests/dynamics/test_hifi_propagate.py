"""propagate_hifi (relorb.dynamics.hifi_propagate): batch propagation, sampling, shadow events,
failures reported as such, input checks. One small compiled model shared (tests/hifi_shared.py)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import hifi_shared as hs

from relorb.dynamics.hifi_propagate import Satellite, default_batch_size, propagate_hifi, sample_times
from relorb.errors import InvalidInputError


def test_small_run_succeeds_with_its_proof():
    r = hs.small_run()
    assert r.success, r.message
    assert r.names == ("DSM1", "DSM2", "DSM3")
    assert r.final_states.shape == (3, 6) and hs.finite(r.final_states)
    assert r.epoch_utc == "2024-03-01T00:00:00.000"
    assert r.final_epoch_utc == "2024-03-01T02:24:00.000"  # 0.1 day later
    assert r.days == pytest.approx(0.1)
    assert r.steps > 0 and r.elapsed_s > 0
    assert r.stats["batch_size"] == default_batch_size(3) and r.stats["segments"] == 1
    err = r.stats["segment_fit_max_error"]
    assert 0 < err["rotation_rad"] < 1e-10 and 0 < err["moon_m"] < 0.1
    doc = r.to_json()
    assert doc["final_states_m"] == r.final_states.tolist() and doc["success"] is True


def test_samples_start_at_the_initial_state_and_end_at_the_final_one():
    r = hs.small_run()
    # 8640 s / 300 s = 28.8: samples at 0, 300, ..., 8400 s, then the final epoch 8640 s
    assert r.t_samples.size == 30
    assert np.allclose(np.diff(r.t_samples[:-1]), 300.0) and r.t_samples[-1] - r.t_samples[
        0
    ] == pytest.approx(8640.0)
    for j, s in enumerate(hs.small_satellites()):
        assert np.allclose(r.states[0, j], s.state_gcrf_m, rtol=0, atol=1e-6)
    # the last sample is at t1: the continuous output equals the final state
    assert np.allclose(r.states[-1], r.final_states, rtol=0, atol=1e-6)


def test_energy_like_sanity_radius_stays_in_leo():
    r = hs.small_run()
    rad = np.linalg.norm(r.states[:, :, :3], axis=2)
    # DSM3 (the example state) is on a 6570 x 6880 km orbit; DSM1-2 near 6980 km
    assert np.all(rad > 6.55e6) and np.all(rad < 7.1e6)


def test_eclipse_crossings_match_the_sampled_shadow_function():
    """Each orbit through the Earth's shadow crosses 4 boundaries (penumbra in, umbra in, umbra out,
    penumbra out): the count from the events must be 4 x the umbra passes seen in a 10 s sampling of the
    shadow function along the trajectory (H2's numeric nu), +-2 for a pass cut by the span's ends."""
    from relorb.dynamics.ephemerides import sun_moon_numeric
    from relorb.dynamics.hifi_propagate import propagate_hifi
    from relorb.dynamics.srp import shadow_numeric

    r = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 0.1, sample_s=10.0)
    assert r.success
    sun, _ = sun_moon_numeric(r.t_samples)
    for j in range(3):
        nu = np.asarray(shadow_numeric(r.states[:, j, :3].T, sun, "dual-cone"))
        umbra = nu == 0.0
        entries = int(np.sum(umbra[1:] & ~umbra[:-1])) + int(umbra[0])
        assert entries >= 1
        assert abs(r.eclipse_crossings[j] - 4 * entries) <= 2, (j, r.eclipse_crossings[j], entries)


def test_one_satellite_alone_equals_its_batch_column():
    """Batch mode must not couple satellites: DSM3 alone (its batch padded with copies of itself, the
    same compiled integrator) ends where it ends next to DSM1 and DSM2 (each column has its own steps)."""
    sats = hs.small_satellites()
    alone = propagate_hifi(hs.small_spec(), [sats[2]], hs.EPOCH, 0.1, batch_size=3)
    assert alone.final_states.shape == (1, 6) and alone.stats["batch_size"] == 3
    batch = hs.small_run()
    assert alone.success
    assert np.linalg.norm(alone.final_states[0, :3] - batch.final_states[2, :3]) < 1e-9


def test_two_batches_in_two_threads_equal_one_batch():
    """Six satellites with batch_size 3: two batches, run in two threads on copies of the integrator;
    each batch must reproduce the single-batch run of the same three satellites."""
    import dataclasses

    sats = list(hs.small_satellites())
    six = sats + [dataclasses.replace(s, name=s.name + "b") for s in sats]
    r = propagate_hifi(hs.small_spec(), six, hs.EPOCH, 0.1, batch_size=3, threads=2, sample_s=300.0)
    ref = hs.small_run()
    assert r.success and r.stats["batches"] == 2 and r.stats["threads"] == 2
    assert np.array_equal(r.final_states[:3], ref.final_states) and np.array_equal(
        r.final_states[3:], ref.final_states
    )
    assert np.array_equal(r.states[:, 3:], ref.states)
    assert r.steps == 2 * ref.steps and r.eclipse_crossings == 2 * ref.eclipse_crossings


def test_default_batches_keep_every_thread_busy():
    """The default batch size splits the satellites over the threads (at most the SIMD width per batch)."""
    import heyoka as hy

    simd = int(hy.recommended_simd_size())
    assert default_batch_size(1, 2) == 1 and default_batch_size(3, 1) == min(3, simd)
    assert default_batch_size(3, 2) == 2 and default_batch_size(4, 2) == 2
    assert default_batch_size(100, 2) == simd and 1 <= default_batch_size(3) <= simd
    r = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 0.1, threads=2, sample_s=300.0)
    ref = hs.small_run()
    assert r.stats["batch_size"] == 2 and r.stats["batches"] == 2 and r.stats["threads"] == 2
    assert np.allclose(r.final_states, ref.final_states, rtol=0, atol=1e-9)


def test_sampled_and_unsampled_runs_agree():
    a = hs.small_run()
    b = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 0.1)
    assert b.t_samples.size == 0 and b.states.shape == (0, 3, 6)
    assert np.array_equal(a.final_states, b.final_states)  # sampling reads the dense output only


def test_two_segments_equal_one_segment():
    """Refreshing the polynomials at a segment boundary must not change the trajectory beyond the fit
    errors: 0.1 day as one segment vs as 4 segments of 36 min (different fits, same exact functions)."""
    a = hs.small_run()
    b = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 0.1, segment_s=2160.0)
    assert b.stats["segments"] == 4
    assert np.max(np.linalg.norm(a.final_states[:, :3] - b.final_states[:, :3], axis=1)) < 1e-3


def test_failure_is_reported_not_returned_as_success():
    """A satellite released at 6400 km with 1 km/s falls into the Earth: heyoka hits a non-finite state
    (r -> 0) or the run is flagged; never success with NaN."""
    sats = list(hs.small_satellites())
    sats[1] = Satellite("FALL", (6.4e6, 0.0, 0.0, 0.0, 1000.0, 0.0), 6.0, 2.2, 0.11, 1.3, 0.11)
    r = propagate_hifi(hs.small_spec(), sats, hs.EPOCH, 0.1)
    assert not r.success
    assert "FALL" in r.message or "finite" in r.message


@pytest.mark.parametrize(
    "kw, what",
    [
        (dict(days=0.0), "days"),
        (dict(days=float("nan")), "days"),
        (dict(tol=1e-2), "tol"),
        (dict(sample_s=-1.0), "sample_s"),
        (dict(segment_s=10.0), "segment_s"),
        (dict(batch_size=0), "batch_size"),
        (dict(threads=0), "threads"),
    ],
)
def test_bad_arguments(kw, what):
    args = dict(days=0.1)
    args.update(kw)
    days = args.pop("days")
    with pytest.raises(InvalidInputError, match=what):
        propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, days, **args)


def test_span_outside_the_eop_table_is_refused():
    with pytest.raises(InvalidInputError, match="EOP"):
        propagate_hifi(hs.small_spec(), hs.small_satellites(), "2026-06-01T00:00:00", 400.0)


def test_satellite_checks():
    with pytest.raises(InvalidInputError, match="inside the Earth"):
        Satellite("X", (1e6, 0, 0, 0, 7e3, 0), 1.0)
    with pytest.raises(InvalidInputError, match="mass_kg"):
        Satellite("X", (7e6, 0, 0, 0, 7e3, 0), 0.0)
    with pytest.raises(InvalidInputError, match="6 finite"):
        Satellite("X", (7e6, 0, 0, 0, 7e3), 1.0)


def test_sample_times():
    assert list(sample_times(0.0, 10.0, 4.0)) == [0.0, 4.0, 8.0, 10.0]
    assert list(sample_times(0.0, 8.0, 4.0)) == [0.0, 4.0, 8.0]
    assert sample_times(0.0, 8.0, None).size == 0


@pytest.mark.slow
def test_fast_path_equals_exact_series_in_the_ode():
    """The per-segment polynomials (fast path) against the exact rotation/ephemeris series inside the
    ODE, full small model, 3 satellites, 1 day: measured 3e-7 m after 0.25 day for 21 x 21 (the fit
    errors, 1e-11 rad and 1e-12 relative, scaled by the orbit's sensitivity); bound 1 mm."""
    a = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 1.0)
    b = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 1.0, exact=True)
    assert a.success and b.success
    assert sum(a.eclipse_crossings) == sum(b.eclipse_crossings)
    assert np.max(np.linalg.norm(a.final_states[:, :3] - b.final_states[:, :3], axis=1)) < 1e-3


@pytest.mark.slow
def test_tolerance_convergence_with_shadow_events():
    """1e-12 vs 1e-14 over one day of the small model (SRP with dual-cone shadow, events at the
    boundaries, velocity scaling): measured ~1 mm for 4 x 4 over half a day; bound 1 cm."""
    a = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 1.0, tol=1e-12)
    b = propagate_hifi(hs.small_spec(), hs.small_satellites(), hs.EPOCH, 1.0, tol=1e-14)
    assert np.max(np.linalg.norm(a.final_states[:, :3] - b.final_states[:, :3], axis=1)) < 1e-2


def test_model_without_runtime_parameters_runs_on_the_fast_path():
    """Point mass + relativity uses no segment (nor satellite) parameter: it used to fail with
    'could not broadcast input array from shape (98,1) into shape (0,1)'. Same ODE as the exact path."""
    from relorb.dynamics.force_spec import make_force_spec

    spec = make_force_spec(gravity="point-mass", relativity=True)
    sats = hs.small_satellites()[:1]
    fast = propagate_hifi(spec, sats, hs.EPOCH, 0.05)
    exact = propagate_hifi(spec, sats, hs.EPOCH, 0.05, exact=True)
    assert fast.success and exact.success, (fast.message, exact.message)
    # the two paths build the same expressions here: equal to the integration's round-off (1 um)
    assert np.allclose(fast.final_states[:, :3], exact.final_states[:, :3], rtol=0, atol=1e-6)


def test_explicit_heyoka_eop_table_gives_identical_results():
    import heyoka as hy

    from relorb.dynamics.force_spec import make_force_spec

    sats = hs.small_satellites()[:1]
    a = propagate_hifi(make_force_spec(gravity="j2"), sats, hs.EPOCH, 0.05)
    b = propagate_hifi(make_force_spec(gravity="j2", eop=hy.eop_data()), sats, hs.EPOCH, 0.05)
    assert a.success and b.success
    assert np.array_equal(a.final_states, b.final_states)
    assert (
        b.force_model["eop"]["source"] == "user table"
        and b.force_model["eop"]["sha1"] == a.force_model["eop"]["sha1"]
    )

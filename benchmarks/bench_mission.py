"""Speed of the mission loop (relorb.cluster.mission): time per simulated year and the share spent in the
establishment solves (TPBVP + on-off polish) vs the coast propagation (high-fidelity coasting model).

    python benchmarks/bench_mission.py [--scenario mazal2014-mission] [--years 0.25] [--tol 1e-12]
    python benchmarks/bench_mission.py --tol-study [--days 10]

The TPBVP cache is bypassed (a cold establishment every time: RELORB_CACHE_DIR points to a fresh temporary
folder). Wall-clock and process CPU seconds are both printed, with the load average: on a shared machine
the CPU figure is the stable one.

``--tol-study``: the coast alone (the three Table 2 modules from the mission epoch, the scenario's coasting
model, 60 s samples as the mission's event detection uses) at heyoka tolerances 1e-14 (reference), 1e-12
(the default), 1e-11, 1e-10, 1e-9 and at tol 1e-12 without batch mode (one module per integrator), side by
side in one run: CPU s per simulated day and the largest error against the 1e-14 run of the pair distances,
the positions and DSM1's osculating a.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time


def _load():
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def tol_study(scenario, days):
    import numpy as np

    from relorb.cluster import parse_cluster_scenario
    from relorb.cluster.coast import pairs_of
    from relorb.cluster.mission import (
        _pole_rotation,
        _rotate_states,
        coast_satellites,
        elements_aei,
        mission_config,
    )
    from relorb.dynamics.hifi_propagate import propagate_hifi
    from relorb.dynamics.timescales import tt_seconds_from_utc

    cfg = mission_config(scenario)
    scn = parse_cluster_scenario(scenario)
    p0 = scn.problem
    st = _rotate_states(_pole_rotation(tt_seconds_from_utc(cfg.epoch_utc)).T, p0.initial_states)
    sats = coast_satellites(st, scn.module_names, p0.model, cfg)
    mu = cfg.spec.field.gm
    prs = pairs_of(len(sats))
    cases = [(1e-14, None), (1e-12, None), (1e-12, 1), (1e-11, None), (1e-10, None), (1e-9, None)]
    out = {}
    for tol, B in cases:
        kw = dict(sample_s=60.0, tol=tol, progress=False, batch_size=B, threads=1)
        propagate_hifi(cfg.spec, sats, cfg.epoch_utc, 0.01, **kw)  # JIT of this tolerance / batch size
        w, c = time.perf_counter(), time.process_time()
        r = propagate_hifi(cfg.spec, sats, cfg.epoch_utc, days, **kw)
        wall, cpu = time.perf_counter() - w, time.process_time() - c
        out[(tol, B)] = (r, cpu)
        print(
            f"tol {tol:g}, batch {'1 (scalar)' if B == 1 else 'all modules'}: {days:g} days in CPU "
            f"{cpu:.2f} s (wall {wall:.2f} s), {cpu / days:.3f} CPU s per simulated day; {_load()}",
            flush=True,
        )

    def dist(X):
        return np.array([np.linalg.norm(X[:, i, :3] - X[:, j, :3], axis=1) for i, j in prs])

    ref, cref = out[(1e-14, None)]
    base_cpu = out[(1e-12, None)][1]
    dref, aref = dist(ref.states), elements_aei(ref.states[:, 0, :3], ref.states[:, 0, 3:], mu)[0]
    for (tol, B), (r, cpu) in out.items():
        if tol == 1e-14:
            continue
        dd = np.max(np.abs(dist(r.states) - dref))
        dp = np.max(np.linalg.norm(r.states[:, :, :3] - ref.states[:, :, :3], axis=2))
        da = np.max(np.abs(elements_aei(r.states[:, 0, :3], r.states[:, 0, 3:], mu)[0] - aref))
        print(
            f"tol {tol:g}, batch {'1' if B == 1 else 'all'}: CPU ratio to tol 1e-12 batched "
            f"{cpu / base_cpu:.2f}; "
            f"over {days:g} days vs 1e-14: max |d_ij error| {dd:.2e} m, max |r error| {dp:.2e} m, "
            f"max |a_1 error| {da:.2e} m"
        )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="mazal2014-mission")
    ap.add_argument("--years", type=float, default=0.25)
    ap.add_argument("--tol", type=float, default=None)
    ap.add_argument("--tol-study", action="store_true")
    ap.add_argument("--days", type=float, default=10.0, help="span of --tol-study [days]")
    args = ap.parse_args()
    if args.tol_study:
        tol_study(args.scenario, args.days)
        return
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["RELORB_CACHE_DIR"] = os.path.join(tmp, "cache")
        from dataclasses import replace

        from relorb.cluster.mission import mission_config, run_mission

        cfg = mission_config(args.scenario, years=args.years, tol=args.tol)
        # compile the coasting model's integrator first (JIT is not mission time): a short dry run
        w = time.perf_counter()
        run_mission(
            args.scenario,
            os.path.join(tmp, "warm"),
            cfg=replace(cfg, years=0.2 / 365.25, chunk_days=0.05),
            verbose=False,
        )
        print(f"warm-up (JIT + one establishment): {time.perf_counter() - w:.1f} s wall")
        os.environ["RELORB_CACHE_DIR"] = os.path.join(tmp, "cache-run")  # a cold establishment in the run
        w, c0 = time.perf_counter(), time.process_time()
        res = run_mission(args.scenario, os.path.join(tmp, "run"), cfg=cfg, verbose=False)
        wall, cpu = time.perf_counter() - w, time.process_time() - c0
    doc = res.to_json()
    coast_days = doc["coast_days"]
    print(
        f"scenario {args.scenario}, {args.years:g} years ({coast_days:.1f} coast days), tol {cfg.tol:g}: "
        f"{len(res.establishments)} establishments, {len(res.violations)} violations, success {res.success}; "
        f"{_load()}"
    )
    print(
        f"wall {wall:.1f} s, CPU {cpu:.1f} s; per simulated year: wall {wall / args.years:.1f} s, "
        f"CPU {cpu / args.years:.1f} s"
    )
    ec, cc = doc["establish_cpu_s"], doc["coast_cpu_s"]
    tot = ec + cc
    print(
        f"establishment solves: CPU {ec:.1f} s ({100 * ec / tot:.0f} %), wall {res.establish_s:.1f} s; "
        f"propagation + event detection: CPU {cc:.1f} s ({100 * cc / tot:.0f} %), wall {res.coast_s:.1f} s"
    )
    per_day = cc / max(coast_days, 1e-9)
    print(
        f"coast: {per_day:.3f} CPU s per simulated day; 3-year projection (one establishment + 1096 coast "
        f"days): CPU {(ec / max(1, len(res.establishments)) + 1096 * per_day) / 60:.1f} min"
    )


if __name__ == "__main__":
    main()

"""Benchmark: the campaign engine on 1 vs 2 Dask worker processes (relorb.campaign.engine).

Side by side in one run, on the same campaign (same seed, so the same records):

* in-process (``workers=0``), the reference;
* a LocalCluster of 1 worker process and one of 2 (``threads_per_worker=1``), each started before
  the clock and warmed by a 2-run campaign per worker (imports and the kind's per-process cache),
  so the ratio is the throughput of the workers, not their start-up; the start-up is printed too.

The default kind is ``toy-kepler`` made CPU-bound (fixed-step RK4 in pure Python, ``--steps`` per
mode): the GIL is held, so only processes run it in parallel. ``--closed-loop`` runs the cluster
closed-loop kind on ``mazal2014-closed-loop`` instead (~3 s of CPU per run).

Target (issue 12, item 5): 2 workers >= 1.8x one worker. On a machine whose 2 cores are shared
with other jobs the wall-clock ratio is lower than on an idle one and noisy: the load average is
printed beside it, and the scaling is also measured by CPU accounting: the CPU time
(``time.process_time``) each worker process spends during the timed campaign, read with
``client.run`` before and after. ``cpu speed-up = CPU(1 worker) / max over workers CPU(2 workers)``
is the speed-up the 2 workers would have on 2 dedicated cores (work duplicated per worker and load
imbalance count against it; the scheduler's own CPU, in this process, is printed too). The
workers' thread settings (OMP/MKL/OpenBLAS, heyoka's TBB pool) are printed as the workers see them.

Run: python benchmarks/bench_campaign.py [--runs N] [--steps S] [--closed-loop]
(the 22-run Fig. 8 campaign: --closed-loop --runs 22)
"""

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path

from relorb.campaign import read_records, run_campaign
from relorb.campaign.engine import LOCAL_CLUSTER_QUIET

TARGET_RATIO = 1.8

TOY = """name = "toy-bench"
[toy]
a_m = 7000e3
e = 0.001
i_deg = 50.0
coast_s = 3000.0
dv_sigma_mps = 0.1
meas_sigma_mps = 0.01
steps = {steps}
"""


def timed_on_cluster(n_workers, scenario, out, runs, seed, options):
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        silence_logs=logging.ERROR,
        **LOCAL_CLUSTER_QUIET,
    )
    client = Client(cluster)
    client.wait_for_workers(n_workers)
    startup = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        run_campaign(
            scenario,
            out / "warm",
            n_runs=2 * n_workers,
            seed=seed + 1,
            options=options,
            client=client,
            show_progress=False,
        )
        warm = time.perf_counter() - t0
        t0 = time.perf_counter()
        before = client.run(_served)
        cpu0 = client.run(time.process_time)
        main0 = time.process_time()
        res = run_campaign(
            scenario,
            out / "timed",
            n_runs=runs,
            seed=seed,
            options=options,
            client=client,
            show_progress=False,
        )
        wall = time.perf_counter() - t0
        main_cpu = time.process_time() - main0
        cpu1 = client.run(time.process_time)
        after = client.run(_served)
        split = sorted(after[w] - before.get(w, 0) for w in after)
        cpu = sorted(cpu1[w] - cpu0.get(w, 0.0) for w in cpu1)
        threads = sorted(set(client.run(_threads).values()))
    finally:
        client.close()
        cluster.close()
    return wall, startup, warm, res, split, cpu, main_cpu, threads


def _threads():
    """The thread settings a worker process runs with."""
    names = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
    env = tuple(os.environ.get(v, "-") for v in names)
    try:
        import heyoka as hy

        tbb = hy.get_nthreads()
    except ImportError:
        tbb = "-"
    return f"OMP/MKL/OpenBLAS {'/'.join(env)}, heyoka TBB threads {tbb}"


# timing columns: the only ones allowed to differ between executions
TIMINGS = ("elapsed_s", "run_s", "cpu_s", "replan_s_total", "replan_s_max")


def _served():
    """(run, mode) pairs the toy kind flew in this worker process so far (0 for another kind)."""
    import sys

    toy = sys.modules.get("relorb.campaign.kinds.toy")
    return toy.RUNS if toy else 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--steps", type=int, default=40000, help="RK4 steps per mode of the toy kind")
    ap.add_argument(
        "--closed-loop", action="store_true", help="the cluster closed-loop kind instead of the toy"
    )
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if args.closed_loop:
            scenario, options, what = (
                "mazal2014-closed-loop",
                {},
                "cluster closed loop, mazal2014-closed-loop",
            )
        else:
            scenario = tmp / "toy.toml"
            scenario.write_text(TOY.format(steps=args.steps))
            options, what = {}, f"toy-kepler, {args.steps} RK4 steps per mode"
        print(f"campaign: {what}, {args.runs} runs x 2 modes, seed 1; load average {os.getloadavg()[0]:.2f}")

        rows = []
        if not args.closed_loop:
            t0 = time.perf_counter()
            ref = run_campaign(
                scenario,
                tmp / "seq",
                n_runs=args.runs,
                seed=1,
                options=options,
                workers=0,
                show_progress=False,
            )
            rows.append(("in-process (workers=0)", time.perf_counter() - t0, None, None, ref))
        splits, cpus = {}, {}
        for n in (1, 2):
            wall, startup, warm, res, split, cpu, main_cpu, threads = timed_on_cluster(
                n, scenario, tmp / f"w{n}", args.runs, 1, options
            )
            rows.append((f"LocalCluster, {n} worker(s)", wall, startup, warm, res))
            splits[n] = split
            cpus[n] = cpu
            print(
                f"{n} worker(s): wall {wall:.2f} s, worker CPU {[round(c, 2) for c in cpu]} s, "
                f"scheduler/client CPU {main_cpu:.2f} s; {threads}; load average {os.getloadavg()[0]:.2f}"
            )

        print(
            f"{'executor':<28} {'wall [s]':>9} {'per run [s]':>12} {'start-up [s]':>13} {'warm-up [s]':>12}"
        )
        for name, wall, startup, warm, res in rows:
            su = "" if startup is None else f"{startup:13.2f}"
            wu = "" if warm is None else f"{warm:12.2f}"
            print(
                f"{name:<28} {wall:9.2f} {wall / args.runs:12.3f} {su:>13} {wu:>12}   ({res.failed} failed)"
            )
        t1 = rows[-2][1]
        t2 = rows[-1][1]
        tables = []
        for d in (["seq"] if not args.closed_loop else []) + ["w1/timed", "w2/timed"]:
            t = read_records(tmp / d)
            tables.append(t.drop_columns([c for c in TIMINGS if c in t.column_names]))
        same = all(t.equals(tables[0]) for t in tables[1:])
        print(f"records identical across executors (timing columns {TIMINGS} aside): {same}")
        if args.closed_loop:
            t = read_records(tmp / "w2/timed").to_pylist()
            for mode in ("open", "closed"):
                c = sorted(r["cpu_s"] for r in t if r["mode"] == mode)
                w = sorted(r["run_s"] for r in t if r["mode"] == mode)
                print(
                    f"per run, {mode:6s}: CPU median {c[len(c) // 2]:.2f} s, max {c[-1]:.2f} s, "
                    f"sum {sum(c):.1f} s; "
                    f"wall median {w[len(w) // 2]:.2f} s, max {w[-1]:.2f} s"
                )
        if not args.closed_loop:
            print(f"(run, mode) pairs flown per worker: 1 worker {splits[1]}, 2 workers {splits[2]}")
        ratio = t1 / t2
        print(
            f"speed-up 2 workers vs 1, wall clock: {ratio:.2f}x (target >= {TARGET_RATIO}x: "
            f"{'met' if ratio >= TARGET_RATIO else 'NOT met'}); load average now {os.getloadavg()[0]:.2f}"
        )
        cpu_ratio = sum(cpus[1]) / max(cpus[2])
        print(
            f"speed-up 2 workers vs 1, CPU accounting: {cpu_ratio:.2f}x = {sum(cpus[1]):.1f} s / "
            f"max({', '.join(f'{c:.1f}' for c in cpus[2])}) s (target >= {TARGET_RATIO}x: "
            f"{'met' if cpu_ratio >= TARGET_RATIO else 'NOT met'}); total worker CPU 2 vs 1: "
            f"{sum(cpus[2]) / sum(cpus[1]):.2f}"
        )


if __name__ == "__main__":
    main()

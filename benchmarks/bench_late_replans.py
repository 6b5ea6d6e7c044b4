"""Benchmark: the last re-plans of a 60 s closed loop ([MMG14] Sec. VI.B), before and after the
reachability check and the retry ladder of ``closed_loop.replan``, side by side in one process.

Per seed, one closed-loop run (truth EGM2008 10x10 + NRLMSISE-00, mazal2014-closed-loop, re-plans
every ``--replan-s`` s) with each option set:

* ``before``: ``replan_reach_check=False, replan_q_retry=0`` (the strategy before this change);
* ``after``: the defaults (reachability check, retry ladder 10 -> 100 -> q);
* ``min_horizon_200``: the defaults and ``min_horizon_s=200`` (no re-plan with < 200 s to go).

Printed per run: wall and process CPU time with the load average, re-plans (failed, skipped as
unreachable), the failures' times and messages, and the Eq. 67 metrics.

Run: python benchmarks/bench_late_replans.py [--seeds 1 2] [--replan-s 60]
"""

import argparse
import os
import time

import numpy as np

from relorb.cluster import closed_loop as cl
from relorb.cluster.establish import establish
from relorb.cluster.scenario import parse_cluster_scenario

VARIANTS = {
    "before": {"replan_reach_check": False, "replan_q_retry": 0.0},
    "after": {},
    "min_horizon_200": {"min_horizon_s": 200.0},
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--replan-s", type=float, default=60.0)
    args = ap.parse_args()
    sol = establish(parse_cluster_scenario("mazal2014-closed-loop"), verbose=False).solution
    p = sol.problem
    truth = cl.GeopotentialMsisTruth(cd=p.model.cd, area=p.model.area)
    cl.flight_integrator(truth)
    print(f"load average {os.getloadavg()[0]:.2f}")
    for seed in args.seeds:
        for name, kw in VARIANTS.items():
            o = cl.ClosedLoopOptions(replan_s=args.replan_s, **kw)
            inp = cl.sample_inputs(np.random.default_rng(seed), p, o)
            w, c = time.perf_counter(), time.process_time()
            r = cl.run_closed_loop(sol, inp, "closed", o, truth=truth)
            w, c = time.perf_counter() - w, time.process_time() - c
            rec = r.record()
            skipped = sum(1 for f in rec["replan_failures"] if f["message"].startswith("skipped"))
            late = [x for x in r.replans if x.tau_s >= p.t_f - 400.0]
            late_cpu = sum(x.solve_s for x in late)
            print(
                f"seed {seed} {name:16s}: wall {w:6.1f} s, CPU {c:6.1f} s (load {os.getloadavg()[0]:.1f}); "
                f"{rec['replans']} re-plans, {rec['replans_failed']} failed ({skipped} skipped unreachable), "
                f"last 400 s: {sum(x.iterations for x in late)} it, {late_cpu:.1f} s wall; "
                f"delta_r {rec['delta_r_m']:.2f} m, delta_v {rec['delta_v_mps']:.4f} m/s, "
                f"delta_m {rec['delta_m_kg']:.2e} kg",
                flush=True,
            )
            for f in rec["replan_failures"]:
                print(f"    {f['tau_s']:.0f} s: {f['message'][:220]}")


if __name__ == "__main__":
    main()

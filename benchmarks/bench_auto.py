"""Benchmark: ``plan --scheme auto`` vs the closed form and the certified optimum, side by side (issue 13).

For every bundled Chernick scenario (its own ``control`` and ``control = "all"``) and ``--random`` (20) seeded
random reconfigurations (the generator of ``tests/impulsive/test_auto.py``), each in the same run (the worst
case is the target's measure, so the sample is not small: with 6 random cases, the default before
2026-12-22, the worst fallback was ~29 ms, with 40 ~36 ms on the same machine):

* ``closed``: the closed form alone (``closed_form.planner.plan_reconfiguration``), the paper's scheme;
* ``auto``: ``impulsive.auto.plan_reconfiguration(scheme="auto")``: closed form + its true bound, and the
  optimum when the closed form is not certified within 1 %;
* ``optimal``: the certified optimum alone (``scheme="optimal"``).

Each is timed as the best of ``--repeat`` calls (the load of a shared machine only slows calls down);
the table prints ms and the ratios auto / closed and auto / optimal, the worst auto time against the
target of 20 ms, and the worst auto time and auto / closed ratio separately for the two paths (closed
form certified; optimum computed). Absolute times depend on the machine: the load average is printed
beside them (before and after the run). ``--cpu`` times process CPU instead of wall clock.

``--against SRC`` times ``auto`` of another source tree (``git archive <commit> src | tar -x -C /tmp/base``,
then ``--against /tmp/base/src``) in a worker process beside this tree's, case by case and alternately
(so both see the same load): the before/after table with the ratio new / old.

Run: python benchmarks/bench_auto.py [--repeat N] [--random N] [--cpu] [--against SRC]
"""

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from relorb.impulsive.auto import plan_reconfiguration
from relorb.impulsive.closed_form.planner import plan_reconfiguration as closed_form
from relorb.impulsive.problem import Reconfiguration

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "impulsive"))
from test_auto import _random_reconfiguration  # noqa: E402  (the test's seeded generator)

TARGET_MS = 20.0


def best_ms(f, repeat):
    """Best wall time of ``repeat`` calls, ms. With ``CPU = True`` the process CPU time instead: on a machine
    shared with other jobs the wall time counts the waits for a core, the CPU time does not, so it is the
    closer estimate of an idle machine's wall time (OpenBLAS may run 2 threads: its CPU time then counts
    both; the planners' hot loops do not call BLAS on large arrays)."""
    out = []
    clock = time.process_time if CPU else time.perf_counter
    for _ in range(repeat):
        t = clock()
        f()
        out.append(clock() - t)
    return 1e3 * min(out)


CPU = False


def cases_of(n_random):
    """(label, Reconfiguration) of the benchmark: the bundled scenarios (own control and "all") and
    ``n_random`` seeded random ones (the generator of tests/impulsive/test_auto.py)."""
    cases = []
    for n in range(1, 8):
        r = Reconfiguration.from_scenario(f"chernick2018-test{n}")
        cases.append((f"test{n} {r.control}", r))
        if r.control != "all":
            cases.append((f"test{n} all", r.with_(control="all")))
    rng = np.random.default_rng(7)
    for j in range(n_random):
        r = _random_reconfiguration(rng, eccentric=bool(j % 2))
        cases.append((f"random{j} {'ecc' if j % 2 else 'nc'} {r.control}", r))
    return cases


def worker(n_random, repeat):
    """--worker: for each case index read on stdin, print the best auto time (ms), the scheme used and
    the delta-v of this process's relorb (the tree on its PYTHONPATH)."""
    cases = cases_of(n_random)
    for line in sys.stdin:
        r = cases[int(line)][1]
        p = plan_reconfiguration(r, scheme="auto")
        t = best_ms(lambda r=r: plan_reconfiguration(r, scheme="auto"), repeat)
        print(f"{t!r} {p.info['scheme_used']} {p.total_dv_mps!r}", flush=True)


def against(src, args):
    """Before/after: ``auto`` of the tree ``src`` (worker process) and of this one, alternately per case."""
    cases = cases_of(args.random)
    env = dict(os.environ, PYTHONPATH=str(Path(src).resolve()))
    cmd = [sys.executable, __file__, "--worker", "--random", str(args.random), "--repeat", str(args.repeat)]
    w = subprocess.Popen(
        cmd + (["--cpu"] if CPU else []), env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    what = "process CPU time" if CPU else "wall time"
    print(
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; best of {args.repeat} calls x 2 "
        f"alternations, {what}; old = {src}"
    )
    print(f"{'case':28s} {'old ms':>8s} {'new ms':>8s} {'new/old':>7s}  used (old / new)   same dv")
    worst = [0.0, 0.0]
    paths = {"closed-form": [], "optimal": []}
    for i, (label, r) in enumerate(cases):
        old, new = [], []
        for _ in range(2):
            w.stdin.write(f"{i}\n")
            w.stdin.flush()
            t, used_old, dv_old = w.stdout.readline().split()
            old.append(float(t))
            p = plan_reconfiguration(r, scheme="auto")
            new.append(best_ms(lambda r=r: plan_reconfiguration(r, scheme="auto"), args.repeat))
        to, tn = min(old), min(new)
        worst = [max(worst[0], to), max(worst[1], tn)]
        same = abs(float(dv_old) - p.total_dv_mps) <= 1e-6 * p.total_dv_mps
        used = f"{used_old:11s}/ {p.info['scheme_used']:11s}"
        path = "optimal" if "optimal" in (used_old, p.info["scheme_used"]) else "closed-form"
        paths[path].append((to, tn))
        print(f"{label:28s} {to:8.2f} {tn:8.2f} {tn / to:7.2f}  {used} {same}")
    w.stdin.close()
    w.wait()
    for path, rows in paths.items():
        if rows:
            q = np.array([n / o for o, n in rows])
            print(
                f"auto using {path:11s}: {len(rows):2d} cases, new/old median {np.median(q):.2f} "
                f"({q.min():.2f}..{q.max():.2f}), worst old {max(o for o, _ in rows):.1f} ms, new "
                f"{max(n for _, n in rows):.1f} ms"
            )
    print(
        f"worst auto: old {worst[0]:.1f} ms, new {worst[1]:.1f} ms (target <= {TARGET_MS:g} ms); "
        f"load average now {os.getloadavg()[0]:.1f}"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--random", type=int, default=20)
    ap.add_argument("--cpu", action="store_true", help="time process CPU instead of wall clock")
    ap.add_argument("--against", metavar="SRC", help="another tree's src/ to compare auto with")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    global CPU
    CPU = args.cpu
    if args.worker:
        return worker(args.random, args.repeat)
    if args.against:
        return against(args.against, args)
    cases = cases_of(args.random)
    what = "process CPU time" if CPU else "wall time"
    load = os.getloadavg()[0]
    print(f"load average {load:.1f} on {os.cpu_count()} cores; best of {args.repeat} calls, {what}")
    print(
        f"{'case':28s} {'closed ms':>9s} {'auto ms':>8s} {'opt ms':>8s} {'auto/closed':>11s} "
        f"{'auto/opt':>8s}  used         gap %"
    )
    worst = 0.0
    paths = {"closed-form": [], "optimal": []}
    for label, r in cases:
        try:
            closed_form(r)
            t_c = best_ms(lambda r=r: closed_form(r), args.repeat)
        except Exception:  # noqa: BLE001 - the closed form cannot plan it: auto falls back to the optimum
            t_c = float("nan")
        p = plan_reconfiguration(r, scheme="auto")
        t_a = best_ms(lambda r=r: plan_reconfiguration(r, scheme="auto"), args.repeat)
        t_o = best_ms(lambda r=r: plan_reconfiguration(r, scheme="optimal"), max(1, args.repeat // 2))
        worst = max(worst, t_a)
        paths[p.info["scheme_used"]].append((t_a, t_a / t_c if t_c == t_c else float("nan")))
        print(
            f"{label:28s} {t_c:9.2f} {t_a:8.2f} {t_o:8.2f} {t_a / t_c:11.1f} {t_a / t_o:8.2f}  "
            f"{p.info['scheme_used']:12s} {p.info['gap_pct']:.3g}"
        )
    for used, rows in paths.items():
        if rows:
            ta = [a for a, _ in rows]
            ratio = [q for _, q in rows if q == q]
            print(
                f"auto using {used:11s}: {len(rows):2d} cases, worst {max(ta):.1f} ms, auto/closed "
                f"{min(ratio):.1f}..{max(ratio):.1f}"
            )
    print(
        f"worst auto: {worst:.1f} ms (target <= {TARGET_MS:g} ms on this machine: "
        f"{'met' if worst <= TARGET_MS else 'NOT met'}); load average now {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    main()

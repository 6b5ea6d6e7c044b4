"""Benchmark: the closed loop of [MMG14] Sec. VI.B (relorb.cluster.closed_loop), side by side.

In one process, on the bundled ``mazal2014-closed-loop`` scenario (nominal plan from the
establishment cache; solved first if absent); every time is wall and process CPU
(``time.process_time``), with the load average (the machine may be shared):

* compile: the flight integrator (truth EGM2008 10x10 + NRLMSISE-00 + plan state/costates) and the
  re-plans' shooting integrators (Taylor tolerance ``REPLAN_INT_TOL``);
* open loop: one run flown in the truth model (no re-plans);
* one re-plan at t = 1160 s from the flown, measured state (Eq. 40), warm from the plan's costates
  propagated there, at the nominal q (1e6) and at the default re-plan q (1e3): the re-plan of
  ``closed_loop.replan`` (q ladder 100 -> q, line search on plain residuals, chord steps, tolerance
  1e-10) against the solver core's ``newton.newton_solve`` from the same start (the direct step of
  the re-plan before; ``--no-core`` skips it, at q = 1e6 it takes a minute);
* closed loop, one run per seed, re-planning every 1160 s (the paper) and every ``--fast`` s
  (default 60): time per run, per re-plan, failed re-plans, and the Eq. 67 metrics.

Targets (issue 12): a warm re-plan <= 1 s; a closed-loop run with 1160 s re-plans <= 10 s.

Run: python benchmarks/bench_closed_loop.py [--seeds 1 2] [--fast 60] [--no-core]
"""

import argparse
import os
import time

import numpy as np

from relorb.cluster import closed_loop as cl
from relorb.cluster.establish import establish
from relorb.cluster.newton import newton_solve
from relorb.cluster.scenario import parse_cluster_scenario
from relorb.cluster.shooting import module_integrator, module_integrator_batch

TARGET_REPLAN_S = 1.0
TARGET_RUN_S = 10.0


class Clock:
    """Wall and process CPU time of a block."""

    def __enter__(self):
        self.w, self.c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.w, time.process_time() - self.c

    def __str__(self):
        return f"wall {self.wall:7.2f} s, CPU {self.cpu:6.2f} s (load {os.getloadavg()[0]:.1f})"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--fast", type=float, default=60.0, help="the short re-plan interval [s]")
    ap.add_argument("--no-core", action="store_true", help="skip the solver core's Newton re-plans")
    args = ap.parse_args()
    scn = parse_cluster_scenario("mazal2014-closed-loop")
    sol = establish(scn, verbose=False).solution
    p = sol.problem
    truth = cl.GeopotentialMsisTruth(cd=p.model.cd, area=p.model.area)
    print(
        f"scenario {scn.name}: N = {p.n_modules}, t_f = {p.t_f:g} s, nominal q = {sol.q:g}; "
        f"truth {truth.to_json()['name']}; load average {os.getloadavg()[0]:.2f}"
    )
    with Clock() as c:
        cl.flight_integrator(truth)
    print(f"compile flight integrator             : {c}")
    with Clock() as c:
        module_integrator_batch(tol=cl.REPLAN_INT_TOL)
        module_integrator(variational=False, tol=cl.REPLAN_INT_TOL)
    print(f"compile re-plan integrators (tol {cl.REPLAN_INT_TOL:g}): {c}")

    o = cl.ClosedLoopOptions()
    inputs = cl.sample_inputs(np.random.default_rng(args.seeds[0]), p, o)
    with Clock() as c:
        op = cl.run_closed_loop(sol, inputs, "open", o, truth=truth)
    print(f"open loop run                         : {c}  (delta_r {op.metrics['delta_r_m']:.1f} m)")

    # one re-plan at 1160 s from the flown state
    f_k = (p.model.thrust_n + np.array(inputs["eps_T_N"])) / p.model.thrust_n
    plan = cl.plan_from_solution(sol, 0.0, "nominal")
    seg = cl.fly_segment(p, truth, plan, p.initial_states, 0.0, 1160.0, f_k)
    y_hat = seg.truth + np.array(inputs["noise"][0])
    pr = cl.replan_problem(p, y_hat, 1160.0)
    z0 = cl._z_nd(pr, np.concatenate([seg.plan_costates.ravel(), sol.nu_elem]))
    times = {}
    for q in (sol.q, o.replan_q):
        with Clock() as c:
            _, rec = cl.replan(p, y_hat, 1160.0, seg.plan_states, seg.plan_costates, q, sol.nu_elem, o)
        times[q] = c.cpu
        print(
            f"re-plan at 1160 s, q = {q:8.3g}, replan : {c}  ({rec.iterations} it, {rec.jacobians} "
            f"Jacobians + {rec.residuals} residuals; {rec.message}) target {TARGET_REPLAN_S:g} s"
        )
        if not args.no_core:
            with Clock() as c2:
                r = newton_solve(pr, z0, q, tol=o.replan_tol, max_iter=25, levenberg_marquardt=False)
            print(
                f"  same, solver core newton_solve       : {c2}  ({r.iterations} it, {r.message}); "
                f"replan is x{c2.cpu / c.cpu:.1f} faster (CPU)"
            )

    # closed loops
    rows = {}
    for replan_s in (1160.0, args.fast):
        oo = cl.ClosedLoopOptions(replan_s=replan_s)
        for seed in args.seeds:
            inp = cl.sample_inputs(np.random.default_rng(seed), p, oo)
            with Clock() as c:
                r = cl.run_closed_loop(sol, inp, "closed", oo, truth=truth)
            rec = r.record()
            rows.setdefault(replan_s, []).append((c.wall, c.cpu, rec))
            fails = "; ".join(f"{f['tau_s']:.0f} s" for f in rec["replan_failures"])
            fails = f" at {fails}" if fails else ""
            print(
                f"closed, re-plan every {replan_s:6.0f} s, seed {seed}: {c}  "
                f"({rec['replans']} re-plans, {rec['replans_failed']} failed{fails}, "
                f"{rec['replan_s_total'] / max(1, rec['replans']):.2f} s per re-plan (wall), max "
                f"{rec['replan_s_max']:.2f} s)  delta_r {rec['delta_r_m']:.2f} m, "
                f"delta_v {rec['delta_v_mps']:.4f} m/s, delta_m {rec['delta_m_kg']:.2e} kg"
                + (f"  target {TARGET_RUN_S:g} s" if replan_s == 1160.0 else "")
            )
    slow, fast = rows[1160.0], rows[args.fast]
    t_ratio = np.mean([c for _, c, _ in fast]) / np.mean([c for _, c, _ in slow])
    print(f"cost of re-planning every {args.fast:g} s vs 1160 s: x{t_ratio:.1f} CPU time per run")
    for col in ("delta_r_m", "delta_v_mps", "delta_m_kg"):
        a = np.median([r[col] for _, _, r in slow])
        b = np.median([r[col] for _, _, r in fast])
        print(f"  {col:12s}: median {a:.4g} (1160 s) -> {b:.4g} ({args.fast:g} s), improvement x{a / b:.1f}")


if __name__ == "__main__":
    main()

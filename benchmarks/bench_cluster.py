"""Benchmark: the cooperative on-off establishment TPBVP of seed 001 (relorb.cluster.continuation).

Every case is timed twice in one process, today's method beside the previous one (ratios), with
process CPU time beside wall time and the load average (the machine is shared):

* **previous** ("exact"): damped Newton with the variational Jacobian (98 equations, tol 1e-14) at
  every iterate, the fixed schedule of 2 q steps per decade from q = 1 to q_final;
* **new** ("broyden", adaptive): one variational Jacobian per q step at tol 1e-8 (JACOBIAN_TOL), Broyden
  rank-one updates between them with residual-only integrations (tol 1e-14), the Jacobian carried to the
  next q, and an adaptive step in log q (secant predictor; 1/2, 1, 2 decades).

Cases (bundled ``mazal2014-establishment``, Table 2, q_final = 1e6 unless --q-final):

* compile: JIT of the integrators and the residual function (first call in a process);
* cold Table 2: the continuation from the linearised first guess;
* cold new geometry (issues 11 and 12): Table 2's initial states moved by +-500 m, +-0.5 m/s (fixed seed),
  continuation + the on-off switching-time polish (relorb.cluster.onoff) that gives the flown law; the
  flown propellant and the residuals of the flown law (issue 11 targets 1 cm, 1e-5 m/s, 1 mg) are printed;
  the new method also stopped at q = 1e4 (then polished) to show what stopping early costs in propellant;
* warm re-solve: one re-solve at q_final from a perturbed initial state (+-50 m, +-5 cm/s, -1 g);
* warm re-plans at tau = 1160, 2320, 3480, 4640 s (the paper's re-planning interval, Sec. VI.B): the
  remaining horizon from the nominal state at tau with the measurement noise of Eq. 41, warm-started from
  the nominal costates at tau.

Targets: a cold establishment from a new geometry <= 10 s (issue 11 item 6), a warm re-plan <= 1 s
(issue 12 item 5), on this machine (2 cores, shared).

Run: python benchmarks/bench_cluster.py [--q-final Q] [--quick]
"""

import argparse
import os
import time
from dataclasses import replace

import numpy as np

from relorb.cluster.continuation import TPBVPSolution, default_schedule, resolve, solve_continuation
from relorb.cluster.onoff import law_integrator, polish_onoff
from relorb.cluster.scenario import parse_cluster_scenario
from relorb.cluster.shooting import (
    JACOBIAN_TOL,
    module_integrator,
    module_integrator_batch,
    residual_functions,
)
from relorb.cluster.trajectory import sample_solution

TARGET_NEW_GEOMETRY_S = 10.0
TARGET_WARM_S = 1.0

METHODS = {
    "previous": {"jacobian": "exact", "adaptive": False},
    "new": {"jacobian": "broyden", "adaptive": True},
}


def timed(fn):
    """(result or the exception, wall s, CPU s)."""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        out = fn()
    except Exception as exc:  # noqa: BLE001 - a benchmark reports a failure, it does not hide it
        out = exc
    return out, time.perf_counter() - t0, time.process_time() - c0


def line(label, wall, cpu, target=None, ref=None, note=""):
    s = f"{label:44s}: {cpu:7.2f} s CPU {wall:7.2f} s wall"
    if target is not None:
        s += f"  target {target:g} s: {'MET' if cpu <= target else 'not met'} (CPU/target {cpu / target:.2f})"
    if ref is not None:
        s += f"  vs previous {cpu / ref:.2f}"
    return s + (f"  [{note}]" if note else "")


def print_warm(results, label):
    """One line per method of a warm solve ``{name: (result or exception, wall s, CPU s)}``, the new method's
    CPU time as a ratio of the previous one's."""
    for name, (r, w, c) in results.items():
        note = (
            f"FAILED: {r}"
            if isinstance(r, Exception)
            else f"{r.iterations} it, residual {r.boundary_residual:.1e}"
        )
        prev = results["previous"][2] if name == "new" else None
        print(line(f"{label}, {name}", w, c, TARGET_WARM_S, prev, note))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--q-final", type=float, default=None)
    ap.add_argument("--quick", action="store_true", help="skip the cold Table 2 case of the previous method")
    args = ap.parse_args()
    scn = parse_cluster_scenario("mazal2014-establishment")
    p = scn.problem
    n = p.n_modules
    q_final = args.q_final or scn.q_final
    print(f"scenario {scn.name}: N = {n}, t_f = {p.t_f:g} s, q_final = {q_final:g}, load {os.getloadavg()}")

    _, w, c = timed(
        lambda: (
            module_integrator(variational=True),
            module_integrator(variational=False),
            module_integrator_batch(),
            module_integrator_batch(tol=JACOBIAN_TOL),
            residual_functions(n, p.constraints),
            law_integrator(),
        )
    )
    print(line("compile (first call in process)", w, c))

    # ---- cold Table 2
    cold = {}
    for name, kw in METHODS.items():
        if name == "previous" and args.quick:
            continue
        cold[name] = timed(
            lambda kw=kw: solve_continuation(p, default_schedule(1.0, q_final, 2), verbose=False, **kw)
        )
    sol = cold["new"][0]
    if isinstance(sol, Exception):
        raise sol
    ref = cold["previous"][2] if "previous" in cold else None
    for name, (s, w, c) in cold.items():
        note = (
            f"FAILED: {s}"
            if isinstance(s, Exception)
            else f"{s.iterations} it, {len(s.steps)} q steps, residual {s.boundary_residual:.1e}"
        )
        print(line(f"cold Table 2 to q_final, {name}", w, c, ref=ref if name == "new" else None, note=note))
    if "previous" in cold and not isinstance(cold["previous"][0], Exception):
        dz = np.max(np.abs(cold["previous"][0].z - sol.z))
        print(
            f"  same solution: max |z_new - z_previous| = {dz:.1e} (canonical; Newton tolerance 1e-10 on F)"
        )

    # ---- cold new geometry + on-off polish
    rng_g = np.random.default_rng(11)
    y_new = np.array(p.initial_states)
    y_new[:, :3] += rng_g.uniform(-500, 500, size=(n, 3))
    y_new[:, 3:6] += rng_g.uniform(-0.5, 0.5, size=(n, 3))
    p_new = p.with_initial_states(y_new)

    def establish_new(kw, q_end):
        s = solve_continuation(p_new, default_schedule(1.0, q_end, 2), verbose=False, **kw)
        pol = polish_onoff(p_new, s.z[: 7 * n].reshape(n, 7), q=s.q, singular=(1,))
        return s, pol

    cases = [("previous", METHODS["previous"], q_final), ("new", METHODS["new"], q_final)]
    if q_final > 1e4:
        cases.append(("new, stopped at q = 1e4", METHODS["new"], 1e4))
    new = {label: timed(lambda kw=kw, q=q: establish_new(kw, q)) for label, kw, q in cases}
    props = {}
    for label, (out, w, c) in new.items():
        if isinstance(out, Exception):
            note = f"FAILED: {out}"
        else:
            s, pol = out
            props[label] = p_new.initial_states[:, 6] - pol.final_states[:, 6]
            note = (
                f"{s.iterations} it, {len(s.steps)} q steps to {s.q:g}, residual {s.boundary_residual:.1e}; "
                f"flown on-off law: {np.mean(props[label]) * 1e3:.6f} g/module, {pol.residual_m:.1e} m, "
                f"{pol.residual_mps:.1e} m/s, {pol.mass_spread_kg:.1e} kg, targets "
                f"{'met' if pol.success else 'NOT met'}"
            )
        print(
            line(
                f"cold new geometry + polish, {label}",
                w,
                c,
                TARGET_NEW_GEOMETRY_S,
                new["previous"][2] if label != "previous" else None,
                note,
            )
        )
    for label in props:
        if label != "previous" and "previous" in props:
            d = np.max(np.abs(props[label] - props["previous"]))
            print(f"  flown propellant, {label} - previous: {d * 1e6:.4f} mg (largest over the modules)")

    # ---- warm re-solve from a perturbed t_i
    rng = np.random.default_rng(1)
    y = np.array(p.initial_states)
    y[:, :3] += rng.uniform(-50, 50, size=(n, 3))
    y[:, 3:6] += rng.uniform(-0.05, 0.05, size=(n, 3))
    y[:, 6] -= 1e-3
    p_w = p.with_initial_states(y)
    res = {
        name: timed(lambda kw=kw: resolve(sol, p_w, jacobian=kw["jacobian"])) for name, kw in METHODS.items()
    }
    print_warm(res, "warm re-solve (perturbed t_i)")

    # ---- warm re-plans along the nominal trajectory
    tr = sample_solution(sol, n_points=int(p.t_f) + 1)
    for t_re in (1160.0, 2320.0, 3480.0, 4640.0):
        k = int(round(t_re))
        y_re = tr.states[:, k].copy()
        y_re[:, :3] += rng.normal(0, 5.0, size=(n, 3))  # sigma_r = 5 m (Eq. 41)
        y_re[:, 3:6] += rng.normal(0, 0.02, size=(n, 3))  # sigma_v = 0.02 m/s
        y_re[:, 6] += rng.normal(0, 5e-5, size=n)  # sigma_m = 5e-5 kg
        # the time-dependent disposal weight refers to the remaining arc: keep it off for the re-plan
        p_re = replace(p.with_initial_states(y_re, t_f=p.t_f - t_re), disposal_preference=0.0)
        lam_re = p_re.scaling.costate_to_nd(tr.costates[:, k])
        seed = TPBVPSolution(
            p_re, sol.q, np.concatenate([lam_re.ravel(), sol.nu_elem]), True, 0, 0.0, (), 0.0
        )
        rp = {
            name: timed(lambda kw=kw: resolve(seed, p_re, jacobian=kw["jacobian"]))
            for name, kw in METHODS.items()
        }
        print_warm(rp, f"warm re-plan at tau = {t_re:g} s")
    print(f"load average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()

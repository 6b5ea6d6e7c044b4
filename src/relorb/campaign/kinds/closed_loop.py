"""``cluster-closed-loop``: the Monte Carlo campaign of [MMG14] Sec. VI.B (Fig. 8).

One run = one draw of the thrust errors ``eps_Tk`` (Eq. 66) and of the measurement noise of every
re-plan (Eqs. 40-41), flown in both modes on the same draw: ``open`` (the nominal plan as a
function of time) and ``closed`` (re-planned every ``replan_s``). The physics is
:mod:`relorb.cluster.closed_loop`; this module only adapts it to the engine's protocol.

Scenario: a cluster scenario with a ``[closed_loop]`` table (``mazal2014-closed-loop``):

| key | meaning | unit |
|---|---|---|
| closed_loop.replan_interval_s | default ``replan_s`` | s |
| closed_loop.sigma_r_m, sigma_v_mps, sigma_m_kg | Eq. 41 | m, m/s, kg |
| closed_loop.thrust_error_sigma_N | std of eps_Tk (Eq. 66) | N |
| closed_loop.truth_epoch (optional) | UTC epoch of the truth model (space weather) | ISO |

Options (campaign ``options`` / CLI): ``replan_s`` and any field of
:class:`~relorb.cluster.closed_loop.ClosedLoopOptions` (``replan_q``, ``replan_tol``,
``replan_direct_iter``, ``flight_law``, ...), plus ``truth_epoch``, ``truth_degree``.

Per-process caches: the parsed scenario and its nominal solution (the establishment, from the
disk cache of :mod:`relorb.cluster.establish` when it is there) and the compiled heyoka
integrators (module caches of the cluster solver (:mod:`relorb.cluster.continuation`,
:mod:`relorb.cluster.newton`) and :mod:`relorb.cluster.closed_loop`), built once per worker process.
"""

from __future__ import annotations

from ...cluster.closed_loop import (
    ClosedLoopOptions,
    GeopotentialMsisTruth,
    run_closed_loop,
    sample_inputs,
)
from ...errors import InvalidInputError
from ...scenarios import load_scenario
from . import CampaignKind, register, register_report

NAME = "cluster-closed-loop"
COLUMNS = (
    "delta_r_m",
    "delta_v_mps",
    "delta_m_kg",
    "replans",
    "replans_failed",
    "replan_s_total",
    "replan_s_max",
    "replan_iterations",
    "run_s",
    "cpu_s",
)
_TRUTH_KEYS = ("truth_epoch", "truth_degree")
_CACHE: dict = {}


def _single_threaded_in_a_worker():
    """In a Dask worker process: heyoka's TBB pool (parallel compilation, parallel mode) to one thread,
    so that N workers on N cores do not oversubscribe them (the nanny already sets OMP, MKL and
    OpenBLAS threads to 1: ``distributed.nanny.pre-spawn-environ``). Nothing outside a worker."""
    try:
        from distributed import get_worker

        get_worker()
    except (ImportError, ValueError):
        return
    import heyoka as hy

    hy.set_nthreads(1)


def _setup(options: dict):
    """(scenario, nominal solution, ClosedLoopOptions, truth) for these options, cached per process."""
    from ...cluster.establish import establish
    from ...cluster.scenario import parse_cluster_scenario

    ref = options["scenario"]
    opts = {k: v for k, v in options.items() if k != "scenario"}
    key = (ref, tuple(sorted((k, repr(v)) for k, v in opts.items())))
    if key in _CACHE:
        return _CACHE[key]
    if ("scn", ref) not in _CACHE:
        _single_threaded_in_a_worker()
        scn = parse_cluster_scenario(ref)
        est = establish(scn, use_cache=True, verbose=False)
        _CACHE[("scn", ref)] = (scn, est.solution, load_scenario(ref))
    scn, nominal, sf = _CACHE[("scn", ref)]
    fields = {
        "replan_s": sf.get("closed_loop.replan_interval_s", float, 1160.0),
        "sigma_r_m": sf.get("closed_loop.sigma_r_m", float, 5.0),
        "sigma_v_mps": sf.get("closed_loop.sigma_v_mps", float, 0.02),
        "sigma_m_kg": sf.get("closed_loop.sigma_m_kg", float, 5e-5),
        "thrust_error_sigma_N": sf.get("closed_loop.thrust_error_sigma_N", float, 0.010),
    }
    fields.update({k: v for k, v in opts.items() if k not in _TRUTH_KEYS})
    cl_opts = ClosedLoopOptions.from_dict(fields)
    m = scn.problem.model
    truth = GeopotentialMsisTruth(
        cd=m.cd,
        area=m.area,
        degree=int(opts.get("truth_degree", 10)),
        order=int(opts.get("truth_degree", 10)),
        epoch=str(opts.get("truth_epoch", sf.get("closed_loop.truth_epoch", str, "2024-03-01T00:00:00"))),
    )
    _CACHE[key] = (scn, nominal, cl_opts, truth)
    return _CACHE[key]


def sample(rng, options: dict) -> dict:
    """eps_Tk (Eq. 66) and the Eq. 41 noise of every re-plan time (shared by both modes)."""
    scn, _, o, _ = _setup(options)
    return sample_inputs(rng, scn.problem, o)


def run(inputs: dict, options: dict, mode: str) -> dict:
    """Fly one run in ``mode``; the record of :meth:`ClosedLoopResult.record` (Eq. 67 metrics,
    re-plan counts and failures, timings)."""
    if mode not in ("open", "closed"):
        raise InvalidInputError(f"{NAME}: unknown mode {mode!r} (open, closed)")
    _, nominal, o, truth = _setup(options)
    rec = run_closed_loop(nominal, inputs, mode, o, truth=truth).record()
    # one string (the store takes scalars and lists of numbers): "t = 2320 s: ...; t = 3480 s: ..."
    rec["replan_failures"] = "; ".join(
        f"t = {f['tau_s']:.0f} s: {f['message']} (|F| = {f['residual']:.2e})" for f in rec["replan_failures"]
    )
    return rec


def accepts(scenario) -> bool:
    return scenario.has("closed_loop") and scenario.has("modules")


KIND = CampaignKind(
    name=NAME, modes=("open", "closed"), sample=sample, run=run, columns=COLUMNS, accepts=accepts
)
register(KIND)


def _report(table, manifest, out_dir):
    from ...report.closed_loop import campaign_figures

    return campaign_figures(table, manifest, out_dir)


register_report(NAME, _report)

"""The ``relorb`` command line: it parses, calls the library, prints.

With ``--json`` a command prints exactly one JSON document on stdout; progress and
logs go to stderr. Errors of the project's own types print one line
``relorb: error: ...`` on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import unicodedata

import numpy as np

from . import __version__
from .errors import RelorbError
from .impulsive.layers import ROW_SETS
from .result import jsonable


def printable(text) -> str:
    """``text`` with terminal control characters (C0, DEL, C1: ESC sequences, bells, ...) escaped as
    ``\\xNN`` / ``\\uNNNN``, so a scenario name cannot drive the terminal. Newlines and tabs are kept."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(
        c
        if c in "\n\t" or unicodedata.category(c) not in ("Cc", "Cf")
        else (f"\\x{ord(c):02x}" if ord(c) < 0x100 else f"\\u{ord(c):04x}")
        for c in text
    )


def _human(value) -> str:
    """A value for the human-readable output: floats with 6 significant digits, nested lists kept."""
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, str):
        return printable(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_human(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_human(v)}" for k, v in value.items()) + "}"
    return str(value)


def _emit(doc: dict, as_json: bool) -> None:
    if sys.stdout is None:  # started with stdout closed (`>&-`): nowhere to print the result
        raise OSError(9, "stdout is closed")
    if as_json:
        try:
            text = json.dumps(doc, default=jsonable, allow_nan=False)
        except ValueError:  # NaN or infinity: not JSON, and never a result we should print as one
            raise RelorbError("the result holds NaN or infinite values; it is not printed as JSON") from None
        sys.stdout.write(text)
        sys.stdout.write("\n")
        return
    maneuvers = doc.get("maneuvers")
    for key, value in doc.items():
        if key == "maneuvers":
            continue
        if isinstance(value, list) and value and all(isinstance(v, str) for v in value) and key == "notes":
            for i, note in enumerate(value):
                print(f"{key if i == 0 else '':>20}: {note}")
            continue
        print(f"{key:>20}: {_human(value)}")
    if maneuvers:
        print(
            f"{'':>20}  {'t [s]':>10} {'u [deg]':>10} "
            f"{'dv_R [m/s]':>12} {'dv_T [m/s]':>12} {'dv_N [m/s]':>12}"
        )
        for m in maneuvers:
            r, t, n = m["dv_rtn_mps"]
            print(f"{'':>20}  {m['t_s']:10.1f} {np.degrees(m['u_rad']):10.3f} {r:12.6f} {t:12.6f} {n:12.6f}")


def _cmd_scenarios(args):
    from .scenarios import bundled_names, load_scenario

    if args.template:
        from .scenarios.templates import TEMPLATES

        if sys.stdout is None:
            raise OSError(9, "stdout is closed")
        sys.stdout.write(TEMPLATES[args.template])
        return 0
    rows = []
    for n in bundled_names():
        sf = load_scenario(n)
        rows.append(
            {"name": n, "kind": sf.kind, "path": sf.source, "description": " ".join(sf.description.split())}
        )
    if args.json:
        _emit({"scenarios": rows}, True)
    else:
        _emit({}, False)  # checks that stdout is open
        for row in rows:
            print(f"{row['name']:<26} {row['kind']:<10} {printable(row['description'])}")
            print(f"{'':<26} {'':<10} {printable(row['path'])}")


def _expect_kind(scenario, kind):
    """Load the scenario once to refuse a file of another kind before any computation (ScenarioError)."""
    from .scenarios import load_scenario

    return load_scenario(scenario, kind=kind)


def _cmd_plan(args):
    from .impulsive.auto import plan_scenario

    _expect_kind(args.scenario, "formation")
    if not 0 <= args.max_gap < 100:
        raise RelorbError(f"--max-gap must be a percentage in [0, 100), got {args.max_gap}")
    plan = plan_scenario(
        args.scenario, naive=args.naive, scheme=args.scheme, max_gap=args.max_gap / 100.0, strict=args.strict
    )
    _emit(plan.to_json(), args.json)


def _cmd_validate(args):
    from .errors import ConvergenceError
    from .validation.reconfiguration import validate_scenario

    _expect_kind(args.scenario, "formation")
    result = validate_scenario(args.scenario, naive=args.naive)
    if not result.success:
        raise ConvergenceError(f"validation of {args.scenario} failed: {result.message}", result=result)
    _emit(result.to_json(), args.json)


def _cmd_optimize(args):
    from .impulsive.optimal.optimize import optimize_scenario

    _expect_kind(args.scenario, "formation")
    result = optimize_scenario(
        args.scenario, grid=args.grid, method=args.method, rows=args.rows, axes=args.axes
    )
    _emit(result.to_json(), args.json)


def _cmd_reproduce(args):
    from .report.reproduce import TOPICS, reproduce

    topics = TOPICS if not args.only else tuple(t.strip() for t in args.only.split(","))
    unknown = [t for t in topics if t not in TOPICS]
    if unknown:
        raise RelorbError(f"unknown report topic(s) {unknown}; choose from {', '.join(TOPICS)}")
    summary = reproduce(args.out, topics=topics, force=args.force, use_cache=not args.no_cache)
    doc = {
        "out": str(args.out),
        "complete": summary["complete"],
        "sections": {k: v["status"] for k, v in summary["sections"].items()},
    }
    _emit(doc, args.json)
    failed = [t for t in topics if summary["sections"].get(t, {}).get("status") != "ok"]
    if failed:
        print(f"relorb: error: report topic(s) failed: {', '.join(failed)} (see report.md)", file=sys.stderr)
        return 1
    return 0


def _cmd_cluster_establish(args):
    from .cluster import establish_scenario

    _expect_kind(args.scenario, "cluster")
    result = establish_scenario(args.scenario)
    doc = result.to_json()
    if not args.json and doc.get("command_profile"):  # the human view: the flown arcs, not every direction
        doc = {
            **doc,
            "command_profile": [
                f"{m['module']}: thrust {[[a['on_s'], a['off_s']] for a in m['thrust_arcs']]} s, "
                f"disposal {[[a['on_s'], a['off_s']] for a in m['disposal_arcs']]} s"
                for m in doc["command_profile"]
            ],
        }
    _emit(doc, args.json)
    if not args.json and result.from_cache:
        print(
            f"{'':>20}  (solution read from the cache; "
            "solve_s and iterations are those of the run that computed it)"
        )
    if not args.json:  # Theorem 1 of [MMG14] is a difference of centimetres on ~7000 km: show it
        da = ", ".join(f"{a - doc['a_final_m'][0]:+.4f}" for a in doc["a_final_m"][1:])
        print(f"{'a_k - a_1 (Thm. 1)':>20}: [{da}] m")


def _cmd_cluster_coast(args):
    from .cluster import coast_scenario
    from .cluster.coast import check_days

    if args.days is not None:
        check_days(args.days, what="--days")
    _expect_kind(args.scenario, "cluster")
    _emit(coast_scenario(args.scenario, args.days).to_json(), args.json)


def _cmd_cluster_mission(args):
    """``relorb cluster mission``: the mission loop of [MMG14] Fig. 1.

    See relorb.cluster.mission and docs/cluster.md.
    """
    from .cluster.mission import mission_config, run_mission

    _expect_kind(args.scenario, "cluster")
    if args.resume and not args.out:
        from .errors import InvalidInputError

        raise InvalidInputError("--resume needs --out DIR (the directory of the run to continue)")
    cfg = mission_config(args.scenario, years=args.years, epoch_utc=args.epoch, elements=args.elements)
    result = run_mission(args.scenario, args.out, resume=args.resume, cfg=cfg)
    doc = result.to_json()
    doc.pop("force_model", None)
    _emit(doc, args.json)
    return 0 if result.success else 1


def _cmd_campaign(args):
    """``relorb campaign run`` / ``report``: Monte Carlo campaigns (relorb.campaign, docs/campaign.md)."""
    if args.campaign_command == "report":
        from .report.campaign import campaign_report

        _emit(campaign_report(args.dir), args.json)
        return 0
    from .campaign.engine import run_campaign

    if args.workers is not None and args.scheduler:
        raise RelorbError("give --workers or --scheduler, not both")
    options = {}
    if args.replan_s is not None:
        if not 0 < args.replan_s < float("inf"):
            raise RelorbError(f"--replan-s must be a positive finite number of seconds, got {args.replan_s}")
        options["replan_s"] = args.replan_s
    try:
        result = run_campaign(
            args.scenario,
            args.out,
            n_runs=args.runs,
            seed=args.seed,
            options=options,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
        )
    except KeyboardInterrupt:
        print(
            f"relorb: error: campaign interrupted; the finished runs are kept in {args.out}, "
            "rerun with --resume to finish it",
            file=sys.stderr,
        )
        return 130
    doc = result.to_json()
    if args.json:
        _emit(doc, True)
        return 0
    frac = doc["closed_loop_better_fraction"]
    print(
        f"{doc['runs']} runs, {doc['failed']} failed, {doc['elapsed_s']:.1f} s; closed loop better on every "
        f"delta_* metric in {'-' if frac is None else f'{100 * frac:.0f} %'} of the runs; "
        f"records in {args.out}"
    )
    for column, per_mode in doc["metrics"].items():
        for mode, st in per_mode.items():
            vals = "  ".join(f"{k} {'-' if v is None else f'{v:.4g}'}" for k, v in st.items())
            print(f"{column:>20} {mode:>8}: {vals}")
    return 0


def _cmd_propagate(args):
    from .errors import ConvergenceError
    from .scenarios.propagation import load_propagation

    scen = load_propagation(args.scenario)
    sample_s = scen.sample_s
    if args.oem and sample_s is None:
        sample_s = 60.0  # an OEM needs samples; the scenario gave no sample_s
    result = scen.propagate(sample_s=sample_s if args.oem else None)
    if not result.success:
        raise ConvergenceError(f"propagation of {scen.name} failed: {result.message}", result=result)
    if args.oem:
        from .oem import write_result_oem

        write_result_oem(args.oem, result, comment=f"scenario {scen.name}: {scen.description}")
    doc = {
        "scenario": scen.name,
        "epoch_utc": result.epoch_utc,
        "final_epoch_utc": result.final_epoch_utc,
        "days": result.days,
        "force_model": result.force_model,
        "satellites": list(result.names),
        "final_states_m": result.final_states.tolist(),
        "elapsed_s": result.elapsed_s,
        "steps": int(result.steps),
        "eclipse_crossings": int(sum(result.eclipse_crossings)),
    }
    _emit(doc, args.json)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="relorb",
        description="relorb: formation and cluster flight guidance (seeds 000 and 001). "
        "Run `relorb scenarios` for the bundled scenarios, `relorb COMMAND -h` for a command's options.",
    )
    p.add_argument("--version", action="version", version=f"relorb {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    json_help = "print exactly one JSON document on stdout (progress and errors go to stderr)"
    scenario_help = "a bundled scenario name (see `relorb scenarios`) or a TOML file"

    def scenario_command(name, func, help_text, naive=False):
        sp = sub.add_parser(name, help=help_text)
        sp.add_argument("scenario", help=scenario_help)
        sp.add_argument("--json", action="store_true", help=json_help)
        if naive:
            sp.add_argument("--naive", action="store_true", help="ignore J2 in the control layer")
        sp.set_defaults(func=func)
        return sp

    sp = sub.add_parser(
        "scenarios", help="list the bundled scenarios (name, kind, file), or print a template"
    )
    sp.add_argument("--json", action="store_true", help=json_help)
    sp.add_argument(
        "--template",
        choices=("formation", "cluster", "propagate"),
        help="print a commented scenario template of this kind on stdout",
    )
    sp.set_defaults(func=_cmd_scenarios)
    sp = scenario_command(
        "plan", _cmd_plan, "impulsive maneuver plan ([CD18]): closed form, optimum or auto", naive=True
    )
    sp.add_argument(
        "--scheme",
        choices=("auto", "closed-form", "optimal"),
        default="auto",
        help="auto (default): the closed form if certified within --max-gap of a true lower "
        "bound, else the certified optimum; closed-form: the paper's; optimal: the optimum",
    )
    sp.add_argument("--max-gap", type=float, default=1.0, help="auto's accepted gap in %% (default 1)")
    sp.add_argument(
        "--strict",
        action="store_true",
        help="refuse where the linear or near-circular model no longer holds (else: notes)",
    )
    scenario_command(
        "validate", _cmd_validate, "plan, then fly it by numerical integration with J2", naive=True
    )
    sp = scenario_command("optimize", _cmd_optimize, "convex global optimum with its primer vector")
    sp.add_argument("--grid", type=int, default=600, help="number of candidate burn epochs (default 600)")
    sp.add_argument(
        "--method",
        choices=("convex", "primer-iterative"),
        default="convex",
        help="convex: one second-order cone program over the grid (default); primer-iterative: "
        "the primer-vector iteration",
    )
    sp.add_argument(
        "--rows",
        choices=tuple(ROW_SETS),
        default=None,
        help="which ROE the optimum controls: all six, the in-plane four [da, dlambda, dex, dey] or "
        "the out-of-plane two [dix, diy] (default: the scenario's reconfiguration.control)",
    )
    sp.add_argument(
        "--axes",
        choices=("rtn", "rt", "t", "n", "tn", "r"),
        default="rtn",
        help="impulse axes allowed (default rtn; t = tangential only, as the paper's triplets)",
    )

    sp = sub.add_parser("reproduce", help="reproduce the figures and tables of both seeds")
    sp.add_argument("--out", required=True, help="output directory for report.md, summary.json, PNGs")
    from .report.reproduce import TOPICS

    sp.add_argument("--only", help=f"comma-separated topics to run, of: {', '.join(TOPICS)} (default: all)")
    sp.add_argument("--force", action="store_true", help="recompute sections finished by an earlier run")
    sp.add_argument(
        "--no-cache",
        action="store_true",
        help="do not read or write the cluster solution cache ($RELORB_CACHE_DIR or "
        "~/.cache/relorb/cluster): every number is computed by this run",
    )
    sp.add_argument("--json", action="store_true", help=json_help)
    sp.set_defaults(func=_cmd_reproduce)

    sp = sub.add_parser("propagate", help="high-fidelity propagation of a propagation scenario (GCRF, TT)")
    sp.add_argument("scenario", help="a bundled propagation scenario name or a TOML file")
    sp.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    sp.add_argument("--oem", metavar="FILE", help="write the sampled states as a CCSDS OEM 2.0 (KVN) file")
    sp.set_defaults(func=_cmd_propagate)

    cl = sub.add_parser("cluster", help="cluster flight with on-off thrusters ([MMG14])")
    csub = cl.add_subparsers(dest="cluster_command", required=True)
    sp = csub.add_parser("establish", help="optimal cooperative establishment maneuver (TPBVP)")
    sp.add_argument("scenario", help=scenario_help)
    sp.add_argument("--json", action="store_true", help=json_help)
    sp.set_defaults(func=_cmd_cluster_establish)
    sp = csub.add_parser("coast", help="coast the cluster after the maneuver, with distance-bound events")
    sp.add_argument("scenario", help=scenario_help)
    sp.add_argument(
        "--days",
        type=float,
        default=None,
        help="coast length in days (default: the scenario's coast.days, 30; at most "
        "1111 days, the samples are kept in memory)",
    )
    sp.add_argument("--json", action="store_true", help=json_help)
    sp.set_defaults(func=_cmd_cluster_coast)

    sp = csub.add_parser(
        "mission", help="the mission loop of Fig. 1: establish, coast (high fidelity), re-establish"
    )
    sp.add_argument("scenario", help=scenario_help)
    sp.add_argument(
        "--years", type=float, default=None, help="mission length in years (default: mission.years)"
    )
    sp.add_argument(
        "--epoch", default=None, help="UTC epoch of the first establishment (default: mission.epoch_utc)"
    )
    sp.add_argument(
        "--elements",
        choices=("osculating", "mean"),
        default=None,
        help="Eq. 2 on osculating elements or on a one-orbit trailing mean (default: mission.elements)",
    )
    sp.add_argument(
        "--out", default=None, help="checkpoint and output directory (segments/, OEMs, maneuvers, figures)"
    )
    sp.add_argument(
        "--resume", action="store_true", help="continue the run in --out (same scenario and options)"
    )
    sp.add_argument("--json", action="store_true", help=json_help)
    sp.set_defaults(func=_cmd_cluster_mission)

    cp = sub.add_parser("campaign", help="Monte Carlo campaigns, in-process or on Dask (docs/campaign.md)")
    cpsub = cp.add_subparsers(dest="campaign_command", required=True)
    sp = cpsub.add_parser("run", help="run (or --resume) a campaign on a scenario, records in --out")
    sp.add_argument(
        "scenario", help="a bundled scenario name or a TOML file; its campaign kind is found from it"
    )
    sp.add_argument("--runs", type=int, required=True, help="number of runs")
    sp.add_argument(
        "--seed", type=int, default=0, help="campaign seed (run i uses SeedSequence(seed).spawn(runs)[i])"
    )
    sp.add_argument("--out", required=True, help="campaign folder: campaign.json, parts/, records.parquet")
    sp.add_argument(
        "--workers",
        type=int,
        default=None,
        help="Dask LocalCluster worker processes (default: one per core; 0 = in this process)",
    )
    sp.add_argument("--scheduler", default=None, help="address tcp://HOST:PORT of an existing Dask scheduler")
    sp.add_argument("--replan-s", type=float, default=None, help="re-planning interval of a closed loop [s]")
    sp.add_argument("--resume", action="store_true", help="finish the campaign in --out (same arguments)")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=_cmd_campaign)
    sp = cpsub.add_parser("report", help="histograms per metric and mode, and report.md, written into DIR")
    sp.add_argument("dir", help="a campaign folder written by `relorb campaign run`")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=_cmd_campaign)
    return p


def _context(args, message: str) -> str:
    """An error message that names the scenario file (and the window key for a window too short for the
    plan), for errors raised after the file was read by code that does not know it."""
    scenario = getattr(args, "scenario", None)
    if scenario is None:
        return message
    try:
        from .scenarios import scenario_path

        source = str(scenario_path(scenario))
    except RelorbError:
        return message
    if source in message:
        return message
    if (
        "tangential-burn opportunities" in message and message.startswith("the window")
    ) or message.startswith("no cross-track burn opportunity inside the window"):
        try:
            from .scenarios import load_scenario

            rec = load_scenario(scenario).data.get("reconfiguration", {})
            key = "window_s" if "window_s" in rec else "window_orbits"
            return f"{source}: key 'reconfiguration.{key}': {message}"
        except RelorbError:
            pass
    return f"{source}: {message}"


def _quiet_stdout():
    """Point stdout at /dev/null so that the interpreter's final flush cannot fail again."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    except OSError:
        pass


def main(argv=None) -> int:
    """Run the command line. Exit status: 0 success, 1 a report topic failed or a reader went away,
    2 an error (one line ``relorb: error: ...`` on stderr), 130 interrupted (Ctrl-C)."""
    args = build_parser().parse_args(argv)
    try:
        status = args.func(args) or 0
        if sys.stdout is not None:
            sys.stdout.flush()  # a full disk shows here, not in the interpreter's exit
        return status
    except RelorbError as exc:
        print(f"relorb: error: {printable(_context(args, str(exc)))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("relorb: interrupted", file=sys.stderr)
        if argv is None:  # the real command: leave now, so no second interrupt during the interpreter's
            sys.stderr.flush()  # shutdown (threads, JIT handlers) turns exit 130 into death by SIGINT
            os._exit(130)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): stop quietly
        _quiet_stdout()
        return 1
    except OSError as exc:  # stdout closed or a full disk (`> /dev/full`); file errors name their file
        where = exc.filename or "stdout"
        print(
            f"relorb: error: cannot write to {printable(where)}: {exc.strerror or exc}; check the output "
            "destination (disk space, permissions)",
            file=sys.stderr,
        )
        _quiet_stdout()
        return 2


if __name__ == "__main__":
    sys.exit(main())

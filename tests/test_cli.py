"""End-to-end tests of the command line on the bundled scenarios.

The CLI runs in a subprocess, as a user runs it: ``--json`` must print exactly one JSON
document on stdout, errors one line on stderr with exit status 2.
"""

import json
import os
import re
import subprocess
import sys

import pytest

from relorb.scenarios import bundled_names


def run(*args, check=True, env=None):
    proc = subprocess.run(
        [sys.executable, "-m", "relorb.cli", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=None if env is None else {**os.environ, **env},
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"relorb {' '.join(args)} exited {proc.returncode}:\n{proc.stderr}")
    return proc


def run_json(*args, env=None):
    proc = run(*args, "--json", env=env)
    return json.loads(proc.stdout)  # exactly one document: json.loads rejects trailing data


def test_version():
    assert run("--version").stdout.startswith("relorb ")


def test_scenarios_lists_every_bundled_one():
    doc = run_json("scenarios")
    assert [row["name"] for row in doc["scenarios"]] == bundled_names()
    assert all(row["description"] for row in doc["scenarios"])


def test_unknown_scenario_is_a_clean_error():
    proc = run("plan", "no-such-scenario", check=False)
    assert proc.returncode == 2
    assert proc.stderr.startswith("relorb: error:")
    assert "Traceback" not in proc.stderr


def test_malformed_scenario_file_names_file_and_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('name = "bad"\ndescription = "x"\n[chief]\na_km = "x"\n')
    proc = run("plan", str(p), check=False)
    assert proc.returncode == 2
    assert "bad.toml" in proc.stderr and "Traceback" not in proc.stderr


def test_reproduce_rejects_unknown_topic(tmp_path):
    proc = run("reproduce", "--out", str(tmp_path), "--only", "nonsense", check=False)
    assert proc.returncode == 2 and "unknown report topic" in proc.stderr


CHERNICK = [n for n in bundled_names() if n.startswith("chernick2018-")]
PLAN_KEYS = {"scenario", "model", "droe_m", "maneuvers", "total_dv_mps", "paper_bound_mps", "residual_m"}
VALIDATE_KEYS = {"scenario", "desired_roe_m", "achieved_roe_m", "error_m", "total_dv_mps"}


@pytest.mark.parametrize("name", CHERNICK)
@pytest.mark.parametrize("naive", [False, True])
def test_plan_on_every_chernick_scenario(name, naive):
    doc = run_json("plan", name, *(["--naive"] if naive else []))
    assert PLAN_KEYS <= doc.keys()
    assert doc["scenario"] == name
    assert len(doc["droe_m"]) == 6
    assert doc["maneuvers"], "a reconfiguration needs at least one burn"
    for m in doc["maneuvers"]:
        assert {"t_s", "u_rad", "dv_rtn_mps"} <= m.keys() and len(m["dv_rtn_mps"]) == 3
    total = sum(sum(c * c for c in m["dv_rtn_mps"]) ** 0.5 for m in doc["maneuvers"])
    assert doc["total_dv_mps"] == pytest.approx(total, rel=1e-12)
    assert doc["residual_m"] <= 1e-6


def test_plan_human_output_lists_the_burns():
    out = run("plan", "chernick2018-test1").stdout
    assert "total_dv_mps" in out and "dv_T [m/s]" in out


def test_validate_json_keys():
    doc = run_json("validate", "chernick2018-test1")
    assert VALIDATE_KEYS <= doc.keys()
    for key in ("desired_roe_m", "achieved_roe_m", "error_m"):
        assert len(doc[key]) == 6
    err = [a - d for a, d in zip(doc["achieved_roe_m"], doc["desired_roe_m"])]
    assert doc["error_m"] == pytest.approx(err, abs=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("name", CHERNICK)
@pytest.mark.parametrize("naive", [False, True])
def test_validate_on_every_chernick_scenario(name, naive):
    doc = run_json("validate", name, *(["--naive"] if naive else []))
    assert VALIDATE_KEYS <= doc.keys() and doc["success"]
    # measured worst |error| over the seven scenarios: 24.6 m J2-aware, 88.7 m naive (Test 2, dlambda;
    # see the formation report's error budget for why)
    bound = 150.0 if naive else 30.0
    assert max(abs(x) for x in doc["error_m"]) < bound, "a flown plan should land near its target"


@pytest.mark.parametrize("name", CHERNICK)
def test_optimize_on_every_chernick_scenario(name):
    doc = run_json("optimize", name, "--grid", "300")
    assert PLAN_KEYS | {"dual_bound_mps", "primer_max"} <= doc.keys()
    # weak duality: the certificate never exceeds the cost, and the primer vector is bounded by one
    assert doc["dual_bound_mps"] <= doc["total_dv_mps"] * (1 + 1e-6)
    assert doc["primer_max"] <= 1 + 1e-4
    # the optimum's stated tolerance (optimal/result.py optimum_tolerance_m): 1e-6 of the largest target
    assert doc["residual_m"] <= 1e-6 * max(1.0, max(abs(x) for x in doc["droe_m"]))
    assert doc["success"] is True
    # rows default to the scenario's control (issue 9): the rows the closed form controls
    assert doc["controlled"] == run_json("plan", name, "--scheme", "closed-form")["controlled"]


def test_optimize_is_never_above_the_closed_form_on_what_the_closed_form_controls():
    plan = run_json("plan", "chernick2018-test1")
    opt = run_json("optimize", "chernick2018-test1", "--rows", "in-plane")
    assert opt["total_dv_mps"] <= plan["total_dv_mps"] * (1 + 1e-6)


def test_optimize_rejects_a_bad_grid():
    proc = run("optimize", "chernick2018-test1", "--grid", "0", check=False)
    assert proc.returncode == 2 and proc.stderr.startswith("relorb: error:")


ESTABLISH_KEYS = {
    "scenario",
    "success",  # TPBVP converged and (when the polish ran) the flown on-off law meets its targets
    "tpbvp_success",
    "converged",
    "q_final",
    "iterations",
    "solve_s",
    "boundary_residual",
    "propellant_kg",
    "final_mass_kg",
    "metrics",
    "thrust_arcs_s",
    "disposal_arcs_s",
    "a_final_m",
    # issue 11: the flown on-off law and its command profile (added keys; the old ones unchanged)
    "onoff_residual_m",
    "onoff_residual_mps",
    "onoff_mass_spread_kg",
    "onoff_propellant_kg",
    "onoff_success",
    "onoff_message",
    "degenerate",
    "singular_modules",
    "command_profile",
}


@pytest.fixture(scope="module")
def cluster_cache(tmp_path_factory):
    """A fresh establishment cache, so the first command solves from nothing."""
    return {"RELORB_CACHE_DIR": str(tmp_path_factory.mktemp("cluster-cache"))}


@pytest.fixture(scope="module")
def established(cluster_cache):
    """`relorb cluster establish --json` run once, from nothing, into the module's cache."""
    return run_json("cluster", "establish", "mazal2014-establishment", env=cluster_cache)


def test_cluster_establish_json_contract(established):
    doc = established
    assert set(doc) == ESTABLISH_KEYS
    assert doc["converged"] is True
    n = len(doc["propellant_kg"])
    assert n == 3 and len(doc["final_mass_kg"]) == n and len(doc["a_final_m"]) == n
    assert set(doc["metrics"]) == {"dr_m", "dv_mps", "dm_kg"}
    assert all(len(v) == n - 1 for v in doc["metrics"].values())
    assert max(doc["final_mass_kg"]) - min(doc["final_mass_kg"]) <= 1e-6  # Eq. 20: equal final masses
    assert all(a > doc["a_final_m"][0] for a in doc["a_final_m"][1:])  # Theorem 1
    for arcs in doc["thrust_arcs_s"]:
        assert arcs and all(0.0 <= on < off for on, off in arcs)


def test_cluster_coast_from_the_cached_establishment(established, cluster_cache):
    proc = run("cluster", "coast", "mazal2014-establishment", "--days", "30", "--json", env=cluster_cache)
    doc = json.loads(proc.stdout)
    assert "cached solution" in proc.stderr, "the coast reuses the establishment solved above"
    assert doc["days"] == 30 and doc["within_bounds"] is True
    assert all(doc["d_min_m"] <= d <= doc["d_max_m"] for d in doc["distance_min_m"] + doc["distance_max_m"])


def test_cluster_coast_rejects_a_negative_duration():
    proc = run("cluster", "coast", "mazal2014-establishment", "--days", "-1", check=False)
    assert proc.returncode == 2 and proc.stderr.startswith("relorb: error:")


# ---- issue 9: first use, bad input, I/O faults ---------------------------------------------------


def one_error_line(proc, *needles):
    """Exit 2 and exactly one line `relorb: error: ...` on stderr containing every needle."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("relorb: error:")]
    assert len(errors) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for n in needles:
        assert n in errors[0], (n, errors[0])
    return errors[0]


def test_help_has_no_raw_markup_and_documents_every_option():
    top = run("--help").stdout
    assert "``" not in top and "relorb" in top
    opt = run("optimize", "--help").stdout
    for flag in ("--method", "--rows", "--json", "--grid"):
        assert flag in opt
    assert "primer-iterative" in opt and "in-plane" in opt and "JSON document" in opt
    rep = run("reproduce", "--help").stdout
    from relorb.report.reproduce import TOPICS

    flat = re.sub(r"-\s+", "-", " ".join(rep.split()))  # argparse may wrap a topic at its hyphen
    assert all(t in flat for t in TOPICS) and "--no-cache" in rep
    assert "30" in run("cluster", "coast", "--help").stdout


def test_scenarios_shows_kind_and_file_and_prints_templates(tmp_path):
    doc = run_json("scenarios")
    for row in doc["scenarios"]:
        assert row["kind"] in ("formation", "cluster", "propagate") and os.path.isfile(row["path"])
    human = run("scenarios").stdout
    assert "formation" in human and "cluster" in human and ".toml" in human
    from relorb.scenarios import load_scenario

    for kind in ("formation", "cluster", "propagate"):
        text = run("scenarios", "--template", kind).stdout
        p = tmp_path / f"{kind}.toml"
        p.write_text(text)
        assert load_scenario(p).kind == kind
    assert run_json("plan", str(tmp_path / "formation.toml"))["total_dv_mps"] > 0


def test_a_scenario_of_the_other_kind_names_the_command(tmp_path):
    one_error_line(
        run("plan", "mazal2014-establishment", check=False), "cluster scenario", "relorb cluster establish"
    )
    one_error_line(run("validate", "mazal2014-establishment", check=False), "cluster scenario")
    one_error_line(
        run("cluster", "establish", "chernick2018-test1", check=False), "formation scenario", "relorb plan"
    )


def _variant(tmp_path, name, old, new):
    from relorb.scenarios import scenario_path

    text = scenario_path(name).read_text()
    assert old in text
    p = tmp_path / "v.toml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize(
    "name, old, new, key",
    [
        ("chernick2018-test1", 'control = "in-plane"', 'contrl = "in-plane"', "reconfiguration.contrl"),
        ("chernick2018-test1", "window_orbits = 5", "window_orbits = 1e6", "reconfiguration.window_orbits"),
        ("chernick2018-test1", "window_orbits = 5", "window_s = 582.1", "reconfiguration.window_s"),
        ("chernick2018-test1", "i_deg = 8.0", "i_deg = -8", "chief.i_deg"),
        ("mazal2014-establishment", "T_n_N = 0.015", "T_n_N = 0", "thruster.T_n_N"),
        ("mazal2014-establishment", "isp_s = 70.0", "isp_s = 0", "thruster.isp_s"),
        ("mazal2014-establishment", 'mode = "IV"', 'mode = "X"', "thruster.mode"),
        (
            "mazal2014-establishment",
            "[tolerances]\na_m = 20.0e3",
            "[tolerances]\na_m = -1.0",
            "tolerances.a_m",
        ),
    ],
)
def test_bad_scenarios_give_one_line_naming_file_and_key(tmp_path, name, old, new, key):
    p = _variant(tmp_path, name, old, new)
    # the closed form is asked for: `auto` (the CLI default) answers a window too short for a triplet with
    # the certified optimum instead (test_window_too_short_for_the_closed_form_falls_back_to_the_optimum)
    cmd = ["plan", "--scheme", "closed-form"] if name.startswith("chernick") else ["cluster", "establish"]
    one_error_line(run(*cmd, str(p), check=False), str(p), f"key '{key}'")


def test_window_too_short_for_the_closed_form_falls_back_to_the_optimum(tmp_path):
    p = _variant(tmp_path, "chernick2018-test1", "window_orbits = 5", "window_s = 582.1")
    doc = json.loads(run("plan", str(p), "--json").stdout)
    assert doc["scheme_used"] == "optimal" and doc["residual_m"] < 1e-6 and "opportunities" in doc["reason"]
    assert doc["lower_bound_mps"] is not None and doc["total_dv_mps"] >= doc["lower_bound_mps"]


def test_coast_days_has_a_memory_limit():
    proc = run("cluster", "coast", "mazal2014-establishment", "--days", "1e7", check=False)
    one_error_line(proc, "--days", "samples")


def test_control_characters_in_names_are_escaped(tmp_path):
    p = _variant(
        tmp_path, "chernick2018-test1", 'name = "chernick2018-test1"', 'name = "x\\u001b[2Jy\\u0007"'
    )
    out = run("plan", str(p)).stdout
    assert "\x1b" not in out and "\x07" not in out and "\\x1b[2J" in out
    assert json.loads(run("plan", str(p), "--json").stdout)["scenario"] == "x\x1b[2Jy\x07"  # JSON escapes it


def test_closed_stdout_and_full_disk_are_one_line():
    closed = subprocess.run(
        [sys.executable, "-m", "relorb.cli", "scenarios", "--json"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
        preexec_fn=lambda: os.close(1),
    )
    one_error_line(closed, "stdout")
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "relorb.cli", "plan", "chernick2018-test1", "--json"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    one_error_line(proc, "No space left")


def test_reproduce_out_must_be_a_writable_directory(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    one_error_line(
        run("reproduce", "--out", str(f), "--only", "stm_accuracy", check=False), str(f), "existing file"
    )
    # a directory that cannot be created (its parent is a file: as a read-only directory, and root ignores
    # chmod) fails before any topic is computed
    proc = run("reproduce", "--out", str(f / "sub"), "--only", "stm_accuracy", check=False)
    one_error_line(proc, "cannot be written")
    assert "running" not in proc.stderr


def test_ctrl_c_is_one_line_exit_130_and_the_summary_says_incomplete(tmp_path):
    import signal

    out = tmp_path / "rep"
    # the cluster topic without cache solves the TPBVP to q = 1e6 (~30 s): long enough to be interrupted
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "relorb.cli",
            "reproduce",
            "--out",
            str(out),
            "--only",
            "cluster",
            "--force",
            "--no-cache",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a shell's background job inherits SIGINT ignored; Ctrl-C in a terminal is not
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    # interrupt during the continuation's Newton steps (Python code), not during heyoka's JIT compile: a
    # SIGINT delivered while LLVM compiles was seen lost here (the run went on to exit 0; noted for follow-up)
    import threading

    lines = []
    seen = threading.Event()

    def read():
        for line in proc.stderr:
            lines.append(line)
            if "converged in" in line:
                seen.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert seen.wait(240), "the continuation never started:\n" + "".join(lines)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=300)
    reader.join(timeout=30)
    err = "".join(lines)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "relorb: interrupted"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["state"] == "interrupted"

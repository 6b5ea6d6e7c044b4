"""The mission loop of [MMG14] Fig. 1: establish, coast, detect a violation of Eq. 1 / Eq. 2,
re-establish, coast again, until the end of the mission (Sec. II, Sec. VI.A, Fig. 7).

* **Establishment** (and every re-establishment): the TPBVP of Sec. III.E on the *design model*
  (Eq. 15: two-body + J2 + constant-density drag), solved by :func:`relorb.cluster.establish.establish`
  from the states at the start of the maneuver, with the scenario's terminal constraints (Eqs. 18-20).
  A re-establishment starts from the current osculating (true) states of the coast; its first guess is
  the linearised minimum-energy guess + smoothing continuation of :mod:`relorb.cluster.continuation`.
  A solve that fails is written in the record (``converged: false`` with the message) and ends the
  mission loop (``success`` False): nothing is flown after a maneuver that was not found.
  **The law flown**: the on-off law of the switching-time polish (:mod:`relorb.cluster.onoff`) when it
  meets its targets (1 cm, 1e-5 m/s, 1 mg); when the polish fails or misses them (seen on
  re-establishments where a module is singular in both sigma and gamma) the converged smoothed law of
  the TPBVP is flown instead (a throttled thrust, exact in the design model), the record says so
  (``success: false``, ``onoff_success: false``, ``flown: "smoothed"``), the loop goes on, and the
  mission's ``success`` is False (``completed`` True, ``onoff_failures`` lists them).
* **Coast**: the *coasting model* of Sec. VI.A, a :class:`~relorb.dynamics.force_spec.ForceSpec`
  (``[coast] forces``), all modules together in :func:`relorb.dynamics.hifi_propagate.propagate_hifi`,
  in GCRF with TT as the time variable, cut into arcs of ``chunk_days`` (each arc a checkpoint).
* **Frame mapping**: the design model (Eq. 15) is inertial with J2 about its z axis. For a maneuver that
  starts at TT ``t_k`` its frame is ITRF *frozen* at ``t_k``: ``r_design = R(t_k) r_GCRF`` and
  ``v_design = R(t_k) v_GCRF`` with ``R`` = :func:`relorb.dynamics.earth_orientation.rotation_gcrf_to_itrf`
  (IAU 2006/2000A + EOP), a constant rotation, so the design model's J2 axis is the true pole at ``t_k``
  (GCRF's z is off the pole by the precession-nutation since J2000, ~0.13 deg in 2024, half the i
  tolerance of Table 2). The design-model time t = 0 is the epoch ``t_k``; the final states go back with
  ``R(t_k)^T``. The first maneuver's initial states (Table 2's elements) are design-frame states at the
  mission epoch. Eq. 2's inclination is measured from the pole of date (the third row of ``R(t)``,
  interpolated linearly over an arc), a and e are frame-free (the coasting field's GM).
* **Events** (on the 60 s samples of every arc; between samples the states are interpolated by cubic
  Hermite polynomials in position and velocity, so a crossing between two samples is found too, to
  ~1e-2 s): every pair distance against ``D_min`` and ``D_max`` (Eq. 1 / 65), and module 1's
  ``|a - a_D|``, ``|e - e_D|``, ``|i - i_D|`` against the tolerances (Eq. 2). ``elements``:
  ``"osculating"`` (default: Sec. II of the seed says in so many words that Eq. 2's elements are
  osculating, with bounds wide enough for their natural oscillation) or ``"mean"`` (a trailing average
  over the last orbital period of a, i and the eccentricity vector; undefined, so not checked, during
  the first orbit after a maneuver).
* **Checkpoints**: every segment (establishment, coast arc) is written atomically to
  ``DIR/segments/NNNN.json`` (+ ``.npz`` samples) as it finishes; ``resume=True`` re-reads them,
  checks that they chain (epochs, states) and belong to the same mission (a hash of the scenario file
  and the options), and continues. Each arc starts from the stored end states of the previous segment
  (floats round-trip exactly through JSON), so a resumed run is bit-for-bit the uninterrupted one.

Units: SI (m, m/s, kg, s); epochs UTC ISO (ms) in records, TT seconds since J2000 inside.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import tempfile
import time as _time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..constants import SECONDS_PER_DAY
from ..errors import ConvergenceError, InvalidInputError, ScenarioError
from ..output import progress, write_atomic
from .coast import pairs_of
from .scenario import ClusterScenario, parse_cluster_scenario

MISSION_VERSION = 1
ELEMENT_MODES = ("osculating", "mean")
#: the detection sampling of a coast arc [s]; the Hermite interpolation between samples is accurate to
#: ~1e-2 m in relative position at 60 s (h^4 n^4 |dr| / 384 with |dr| = 250 km)
DETECT_SAMPLE_S = 60.0


@dataclass(frozen=True)
class MissionConfig:
    """The mission options of a cluster scenario (``[mission]``, ``[coast]``).

    | field           | meaning                                                      | unit |
    |-----------------|--------------------------------------------------------------|------|
    | years           | mission length (from the start of the first establishment)   | yr of 365.25 d |
    | epoch_utc       | start of the first establishment                             | UTC ISO |
    | spec            | the coasting model (ForceSpec)                               |      |
    | forces          | the ``[coast] forces`` table as written (for the record)     |      |
    | tol             | heyoka tolerance of the coast                                | -    |
    | chunk_days      | length of one coast arc (one checkpoint)                     | day  |
    | oem_sample_s    | sampling of the stored states (OEM, figures)                 | s    |
    | elements        | "osculating" or "mean" (Eq. 2 check, see the module doc)     |      |
    | cr, srp_area_m2 | SRP coefficient and area of every module (seed: none given)  | -, m^2 |
    | max_establishments | the loop stops (success False) after this many            |      |
    | reestablish_t_f_s | duration of a re-establishment (None: the maneuver's t_f)  | s    |
    """

    years: float
    epoch_utc: str
    spec: object
    forces: dict
    tol: float = 1e-12
    chunk_days: float = 30.0
    oem_sample_s: float = 600.0
    elements: str = "osculating"
    cr: float = 1.3
    srp_area_m2: float = 0.11
    max_establishments: int = 50
    reestablish_t_f_s: float | None = None


def _forces_spec(forces: dict, epoch_utc: str, source: str):
    """The ForceSpec of a ``[coast] forces`` table, validated by the ``relorb propagate`` parser."""
    from ..scenarios import ScenarioFile
    from ..scenarios.propagation import parse_propagation

    fake = {
        "name": "coast",
        "epoch_utc": epoch_utc,
        "days": 1.0,
        "forces": forces,
        "satellite": [
            {
                "name": "X",
                "state_gcrf_m": [7.0e6, 0.0, 0.0, 0.0, 7.5e3, 0.0],
                "mass_kg": 1.0,
                "cd": 2.2,
                "drag_area_m2": 0.1,
                "cr": 1.0,
                "srp_area_m2": 0.1,
            }
        ],
    }
    return parse_propagation(ScenarioFile(data=fake, source=f"{source} [coast]", kind="propagate")).spec


def mission_config(
    name_or_path, *, years=None, epoch_utc=None, forces=None, elements=None, tol=None, chunk_days=None
) -> MissionConfig:
    """Read ``[mission]`` (years, epoch_utc, elements, oem_sample_s, max_establishments) and ``[coast]``
    (forces, tol, chunk_days, cr, srp_area_m2) of a cluster scenario; keyword arguments override."""
    from ..scenarios import load_scenario

    sf = load_scenario(name_or_path, kind="cluster")
    src = sf.source
    ms = sf.data.get("mission", {})
    co = sf.data.get("coast", {})
    y = float(years if years is not None else ms.get("years", 3.0))
    if not (math.isfinite(y) and y > 0):
        raise InvalidInputError(f"years must be > 0, got {y!r}")
    ep = epoch_utc if epoch_utc is not None else ms.get("epoch_utc")
    if ep is None:
        raise ScenarioError(
            f"{src}: missing key 'mission.epoch_utc' (the UTC epoch of the first establishment)"
        )
    fo = forces if forces is not None else co.get("forces")
    if fo is None:
        raise ScenarioError(
            f"{src}: missing key 'coast.forces' (the coasting model, the [forces] table of relorb propagate)"
        )
    spec = _forces_spec(fo, ep, src)
    el = elements if elements is not None else ms.get("elements", "osculating")
    if el not in ELEMENT_MODES:
        raise InvalidInputError(f"elements must be one of {ELEMENT_MODES}, got {el!r}")
    t = float(tol if tol is not None else co.get("tol", 1e-12))
    cd = float(chunk_days if chunk_days is not None else co.get("chunk_days", 30.0))
    if not (1.0 / 24.0 <= cd <= 366.0):
        raise InvalidInputError(f"chunk_days must be in [1/24, 366] days, got {cd!r}")
    return MissionConfig(
        years=y,
        epoch_utc=str(ep),
        spec=spec,
        forces=dict(fo),
        tol=t,
        chunk_days=cd,
        oem_sample_s=float(ms.get("oem_sample_s", 600.0)),
        elements=el,
        cr=float(co.get("cr", 1.3)),
        srp_area_m2=float(co.get("srp_area_m2", sf.data["drag"]["area_m2"])),
        max_establishments=int(ms.get("max_establishments", 50)),
        reestablish_t_f_s=_reest_tf(ms.get("reestablish_t_f_s"), src),
    )


def _reest_tf(v, src):
    """``[mission] reestablish_t_f_s``: None or a positive duration [s]."""
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0 < float(v) < 30 * SECONDS_PER_DAY):
        raise ScenarioError(f"{src}: key 'mission.reestablish_t_f_s' must be a duration in (0, 30 days) s")
    return float(v)


# ---------------------------------------------------------------------------------------------
# elements and event detection


def elements_aei(r, v, mu, pole=None):
    """Osculating a [m], e, i [rad] and the eccentricity vector (..., 3) from GCRF r, v (..., 3);
    i is measured from ``pole`` (unit vectors (..., 3), the pole of date; None: GCRF's z)."""
    r = np.asarray(r, dtype=float)
    v = np.asarray(v, dtype=float)
    rn = np.linalg.norm(r, axis=-1)
    v2 = np.sum(v * v, axis=-1)
    a = 1.0 / (2.0 / rn - v2 / mu)
    h = np.cross(r, v)
    ev = np.cross(v, h) / mu - r / rn[..., None]
    hz = h[..., 2] if pole is None else np.sum(h * pole, axis=-1)
    i = np.arccos(np.clip(hz / np.linalg.norm(h, axis=-1), -1.0, 1.0))
    return a, np.linalg.norm(ev, axis=-1), i, ev


def _hermite(p0, v0, p1, v1, h, s):
    """Cubic Hermite interpolation of positions at fractions ``s`` (k,) of an interval of ``h`` s."""
    s = np.asarray(s)[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1


def distance_crossings(t, states, pairs, d_min, d_max, n_sub=24):
    """Every crossing of ``D_min`` / ``D_max`` by a pair distance on sampled states (n, N, 6) at ``t`` (n,):
    ``[(t_s, kind, pair_name, direction)]`` sorted by time. Between two samples the relative position is
    the cubic Hermite interpolant of the two sampled states (positions and velocities), searched on
    ``n_sub`` points and refined by bisection to 1e-3 s (so a grazing double crossing between two samples
    is found as well). Intervals far from a threshold (farther than the largest change the interpolant
    can make, |dv| h + |d(dr)|) are skipped."""
    out = []
    h_all = np.diff(t)
    for i, j in pairs:
        dr = states[:, i, :3] - states[:, j, :3]
        dv = states[:, i, 3:6] - states[:, j, 3:6]
        d = np.linalg.norm(dr, axis=1)
        reach = np.linalg.norm(dv, axis=1)[:-1] * h_all + np.abs(np.diff(d)) + 1.0
        name = f"{i + 1}{j + 1}"
        for kind, D in (("D_min", d_min), ("D_max", d_max)):
            if kind == "D_min" and D <= 0:
                continue
            near = np.nonzero(np.minimum(np.abs(d[:-1] - D), np.abs(d[1:] - D)) <= reach)[0]
            for k in near:
                h = h_all[k]

                def g(s, k=k, h=h, D=D, dr=dr, dv=dv):
                    p = _hermite(dr[k], dv[k], dr[k + 1], dv[k + 1], h, np.atleast_1d(s))
                    return np.linalg.norm(p, axis=1) - D

                ss = np.linspace(0.0, 1.0, n_sub + 1)
                gs = g(ss)
                gs[0], gs[-1] = d[k] - D, d[k + 1] - D  # the samples themselves
                for m in np.nonzero(np.sign(gs[:-1]) * np.sign(gs[1:]) < 0)[0]:
                    lo, hi, glo = ss[m], ss[m + 1], gs[m]
                    while (hi - lo) * h > 1e-3:
                        mid = 0.5 * (lo + hi)
                        gm = g(mid)[0]
                        if np.sign(gm) == np.sign(glo):
                            lo, glo = mid, gm
                        else:
                            hi = mid
                    direction = 1 if gs[m + 1] > gs[m] else -1
                    out.append((float(t[k] + 0.5 * (lo + hi) * h), kind, name, direction))
    return sorted(out)


def _violating(kind, direction):
    """A crossing that *enters* the forbidden region (Eq. 1: below D_min or above D_max)."""
    return (kind == "D_min" and direction < 0) or (kind == "D_max" and direction > 0)


def element_crossings(t, series, lo, hi, name):
    """Crossings of [lo, hi] by a sampled element series (linear interpolation between samples; the
    series may hold NaN where undefined): ``[(t_s, name, 'min'|'max', direction)]`` that leave the band."""
    out = []
    x = np.asarray(series, dtype=float)
    for bound, val, leave in (("min", lo, -1), ("max", hi, +1)):
        g = x - val
        ok = np.isfinite(g[:-1]) & np.isfinite(g[1:])
        idx = np.nonzero(ok & (np.sign(g[:-1]) != np.sign(g[1:])) & (g[:-1] != 0))[0]
        for k in idx:
            direction = 1 if g[k + 1] > g[k] else -1
            if direction != leave:
                continue
            s = g[k] / (g[k] - g[k + 1])
            out.append((float(t[k] + s * (t[k + 1] - t[k])), name, bound, direction))
    return sorted(out)


# ---------------------------------------------------------------------------------------------
# checkpoint files


def _write_bytes_atomic(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _save_samples(path: Path, t, states) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, t=np.asarray(t, float), states=np.asarray(states, float))
    _write_bytes_atomic(path, buf.getvalue())


def _mission_key(scn_text: str, cfg: MissionConfig) -> str:
    blob = json.dumps(
        {
            "v": MISSION_VERSION,
            "scenario": scn_text,
            "years": cfg.years,
            "epoch": cfg.epoch_utc,
            "forces": cfg.forces,
            "tol": cfg.tol,
            "chunk": cfg.chunk_days,
            "oem": cfg.oem_sample_s,
            "elements": cfg.elements,
            "cr": cfg.cr,
            "srp": cfg.srp_area_m2,
            "max_est": cfg.max_establishments,
            # only when set: the checkpoints of runs from before the key existed stay valid
            **({"reest_tf": cfg.reestablish_t_f_s} if cfg.reestablish_t_f_s is not None else {}),
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()


def mission_key(name_or_path, cfg: MissionConfig) -> str:
    """The hash that ``DIR/mission.json`` holds: the scenario file's content and the mission options (a
    resumed run, or a reader of finished results, checks it)."""
    from ..scenarios import load_scenario

    sf = load_scenario(name_or_path, kind="cluster")
    return _mission_key(json.dumps(sf.data, sort_keys=True, default=str), cfg)


def finished_result(out_dir, name_or_path, cfg: MissionConfig):
    """The ``result.json`` of a finished run of this mission in ``out_dir`` (same scenario file and options:
    the hash of ``mission.json``; every segment file it counts present), or None.

    A run is finished when its loop ended: the end of the mission, a failed establishment or
    ``max_establishments`` (a killed run writes no ``result.json``; a stale one from an earlier run with
    another segment count is refused)."""
    root = Path(out_dir)
    try:
        man = json.loads((root / "mission.json").read_text())
        doc = json.loads((root / "result.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(man, dict) or not isinstance(doc, dict):
        return None
    if man.get("key") != mission_key(name_or_path, cfg):
        return None
    nseg = len(list((root / "segments").glob("[0-9][0-9][0-9][0-9].json")))
    if doc.get("segments") != nseg or doc.get("message") == "mission not completed":
        return None
    return doc


class KillAfterSegment(Exception):
    """Raised by the ``RELORB_MISSION_KILL_AFTER`` hook (tests: a run killed between segments)."""


# ---------------------------------------------------------------------------------------------
# result


@dataclass(frozen=True)
class MissionResult:
    """Outcome of :func:`run_mission` (SI; epochs UTC).

    | field             | meaning                                                        | unit |
    |-------------------|----------------------------------------------------------------|------|
    | scenario, years   | scenario name, mission length                                  | -, yr |
    | establishments    | per maneuver: start epoch, propellant per module, converged, residual, ... | |
    | violations        | per event that triggered a re-establishment: epoch, bound, which | |
    | propellant_kg     | total per module                                               | kg   |
    | final_masses_kg   | per module at the end                                          | kg   |
    | distance_min_m/max_m | per pair over the whole mission (coast arcs, 60 s samples + events) | m |
    | segments          | the segment records (establishment / coast)                    |      |
    | elapsed_s         | wall time of this run (establishment solves + propagation)     | s    |
    | establish_s, coast_s | wall time spent in TPBVP solves / in the coast propagation  | s    |
    | success, message  | reached the end of the mission with every establishment converged | |
    """

    scenario: str
    years: float
    establishments: tuple
    violations: tuple
    propellant_kg: tuple
    final_masses_kg: tuple
    distance_min_m: tuple
    distance_max_m: tuple
    pairs: tuple
    segments: tuple
    elapsed_s: float
    establish_s: float
    coast_s: float
    success: bool
    message: str
    elements: str = "osculating"
    out_dir: str | None = None
    resumed_segments: int = 0
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """Keys: scenario, years, establishments, violations, propellant_kg, final_masses_kg,
        distance_min_m, distance_max_m (per pair, order of ``pairs``), pairs, elapsed_s, establish_s, coast_s,
        success, message, elements, out_dir, resumed_segments, coast_days, segments (count)."""
        coast_days = (
            sum((s["t1_tt_s"] - s["t0_tt_s"]) for s in self.segments if s["kind"] == "coast")
            / SECONDS_PER_DAY
        )
        return {
            "scenario": self.scenario,
            "years": self.years,
            "establishments": list(self.establishments),
            "violations": list(self.violations),
            "propellant_kg": list(self.propellant_kg),
            "final_masses_kg": list(self.final_masses_kg),
            "distance_min_m": list(self.distance_min_m),
            "distance_max_m": list(self.distance_max_m),
            "pairs": list(self.pairs),
            "elapsed_s": self.elapsed_s,
            "establish_s": self.establish_s,
            "coast_s": self.coast_s,
            "success": self.success,
            "message": self.message,
            "elements": self.elements,
            "out_dir": self.out_dir,
            "resumed_segments": self.resumed_segments,
            "coast_days": coast_days,
            "segments": len(self.segments),
            **self.extra,
        }


# ---------------------------------------------------------------------------------------------
# the loop


def _establishment_record(est, t0_tt, idx, scn: ClusterScenario, states0, utc):
    p = est.solution.problem
    tr = est.trajectory
    T_k, C_k, _ = p.model.levels
    c = p.model.exhaust_velocity
    dv, thrust_prop = [], []
    for k in range(p.n_modules):
        m = tr.states[k, :, 6]
        dv.append(float(np.trapezoid(tr.sigma[k] * T_k / m, tr.t)))
        thrust_prop.append(float(np.trapezoid(tr.sigma[k] * C_k / c, tr.t)))
    doc = est.to_json()
    o = est.onoff if est.onoff_success else None
    msg = est.message if est.onoff_success is not False else f"{est.message}; {est.onoff_message}"
    return {
        "kind": "establishment",
        "index": idx,
        "t0_tt_s": t0_tt,
        "t1_tt_s": t0_tt + p.t_f,
        "start_epoch_utc": utc(t0_tt),
        "end_epoch_utc": utc(t0_tt + p.t_f),
        # converged: the TPBVP converged (a maneuver was found: the loop goes on); success: and the flown
        # on-off law met its targets when the polish ran (else the smoothed law is flown, "flown": "smoothed")
        "converged": bool(est.tpbvp_success),
        "success": bool(est.success),
        "tpbvp_converged": bool(est.tpbvp_success),
        "onoff_success": est.onoff_success,
        "flown": "on-off" if o is not None else "smoothed",
        "message": msg,
        "residual": float(est.solution.boundary_residual),
        "onoff_residual_m": doc["onoff_residual_m"],
        "onoff_residual_mps": doc["onoff_residual_mps"],
        "onoff_mass_spread_kg": doc["onoff_mass_spread_kg"],
        "q_final": float(est.solution.q),
        # the law that is flown (the on-off law when the polish met its targets)
        "propellant_kg": [float(x) for x in est.flown_propellant_kg],
        "smoothed_propellant_kg": [float(x) for x in est.propellant_kg],
        "thrust_propellant_kg": thrust_prop,
        "dv_mps": dv,
        "thrust_arcs_s": (
            [[list(a) for a in m] for m in o.sigma_arcs_s] if o is not None else doc["thrust_arcs_s"]
        ),
        "disposal_arcs_s": (
            [[list(a) for a in m] for m in o.gamma_arcs_s] if o is not None else doc["disposal_arcs_s"]
        ),
        "metrics": doc["metrics"],
        "solve_s": float(est.solution.solve_s),
        "iterations": doc["iterations"],
        "from_cache": bool(est.from_cache),
        "start_states": np.asarray(states0).tolist(),
        "end_states": np.asarray(est.flown_final_states).tolist(),
    }


def coast_satellites(states, names, model, cfg: MissionConfig) -> list:
    """The modules as :class:`~relorb.dynamics.hifi_propagate.Satellite` records of a coast arc: GCRF states
    ``states`` (N, 7: m, m/s, kg), the design model's drag (Cd, area) and the mission's SRP (Cr, area)."""
    from ..dynamics.hifi_propagate import Satellite

    return [
        Satellite(
            nm,
            tuple(states[k, :6]),
            mass_kg=float(states[k, 6]),
            cd=model.cd,
            drag_area_m2=model.area,
            cr=cfg.cr,
            srp_area_m2=cfg.srp_area_m2,
        )
        for k, nm in enumerate(names)
    ]


def run_mission(
    name_or_path,
    out_dir=None,
    *,
    resume=False,
    years=None,
    verbose=True,
    cfg: MissionConfig | None = None,
    stop_after_segments: int | None = None,
    scenario: ClusterScenario | None = None,
    establish_fn=None,
) -> MissionResult:
    """Fly the mission of [MMG14] Fig. 1 for a cluster scenario (see the module docstring).

    ``out_dir``: the checkpoint / output directory (None: a temporary one is not kept: no resume, no files).
    ``resume``: continue from the segments in ``out_dir`` (they must be of this mission: same scenario file
    and options; otherwise InvalidInputError). ``stop_after_segments``: raise :class:`KillAfterSegment` once
    that many segments exist (tests: a killed run; also the env var ``RELORB_MISSION_KILL_AFTER``).
    ``establish_fn(scn) -> EstablishmentResult`` replaces :func:`establish` (tests)."""
    from ..dynamics.hifi_propagate import propagate_hifi
    from ..dynamics.timescales import tt_seconds_from_utc, utc_from_tt_seconds
    from .establish import establish

    wall0 = _time.perf_counter()
    scn = scenario if scenario is not None else parse_cluster_scenario(name_or_path)
    cfg = cfg if cfg is not None else mission_config(name_or_path, years=years)
    if years is not None and cfg.years != float(years):
        cfg = replace(cfg, years=float(years))
    if stop_after_segments is None and os.environ.get("RELORB_MISSION_KILL_AFTER"):
        stop_after_segments = int(os.environ["RELORB_MISSION_KILL_AFTER"])
    key = mission_key(name_or_path, cfg)
    p0 = scn.problem
    n = p0.n_modules
    prs = pairs_of(n)
    names = list(scn.module_names)
    mu = cfg.spec.field.gm
    tols = scn.tolerances
    cs = p0.constraints
    track = tols is not None and cs.track_a and cs.track_e and cs.track_i
    targets = {"a": p0.a_D, "e": p0.e_D, "i": p0.i_D}

    def utc(t):
        return utc_from_tt_seconds(t, allow_beyond_leap_table=True)

    t_start = tt_seconds_from_utc(cfg.epoch_utc)
    t_end = t_start + cfg.years * 365.25 * SECONDS_PER_DAY
    _check_span(cfg.spec, t_start, t_end)  # refuse a mission that leaves the EOP/space-weather data

    root = Path(out_dir) if out_dir is not None else None
    segdir = root / "segments" if root is not None else None
    segments: list = []
    samples: list = []  # (t, states) at oem_sample_s per coast arc
    resumed = 0
    if root is not None:
        from ..output import check_writable_dir

        check_writable_dir(root, "mission output directory")
        manifest = root / "mission.json"
        if resume and manifest.is_file():
            man = json.loads(manifest.read_text())
            if man.get("key") != key:
                raise InvalidInputError(
                    f"{root}: the checkpoints are of another mission (scenario file or options "
                    "differ); use another --out directory or drop --resume"
                )
            for f in sorted(segdir.glob("[0-9][0-9][0-9][0-9].json")):
                rec = json.loads(f.read_text())
                if segments and abs(rec["t0_tt_s"] - segments[-1]["t1_tt_s"]) > 1e-6:
                    raise InvalidInputError(
                        f"{f}: does not follow the previous segment; the checkpoints are "
                        "inconsistent (start again without --resume)"
                    )
                if rec["kind"] == "coast":
                    z = np.load(segdir / f"{rec['index']:04d}.npz")
                    samples.append((z["t"], z["states"]))
                segments.append(rec)
            resumed = len(segments)
        elif not resume:
            for f in list(segdir.glob("*")) if segdir.is_dir() else []:
                f.unlink()
        write_atomic(
            manifest,
            json.dumps(
                {
                    "v": MISSION_VERSION,
                    "key": key,
                    "scenario": scn.name,
                    "epoch_utc": cfg.epoch_utc,
                    "years": cfg.years,
                }
            ),
        )

    est_s = sum(s.get("wall_s", 0.0) for s in segments if s["kind"] == "establishment")
    coast_s = sum(s.get("compute_s", 0.0) for s in segments if s["kind"] == "coast")

    def save(rec, smp=None):
        segments.append(rec)
        if smp is not None:
            samples.append(smp)
        if segdir is not None:
            if smp is not None:
                _save_samples(segdir / f"{rec['index']:04d}.npz", *smp)
            write_atomic(segdir / f"{rec['index']:04d}.json", json.dumps(rec))
        if verbose:
            prop = _propellant(segments, n)
            progress(
                f"mission: {scn.name}: segment {rec['index']} ({rec['kind']}) done; day "
                f"{(rec['t1_tt_s'] - t_start) / SECONDS_PER_DAY:.1f} of {cfg.years * 365.25:.1f}; "
                f"{sum(1 for s in segments if s['kind'] == 'establishment')} establishments; propellant "
                f"{[round(1e3 * x, 2) for x in prop]} g"
            )
        if stop_after_segments is not None and len(segments) >= stop_after_segments:
            raise KillAfterSegment(f"stopped after {len(segments)} segments (test hook)")

    # where we are
    if segments:
        last = segments[-1]
        t = last["t1_tt_s"]
        states = np.array(last["end_states"], dtype=float)
        need_est = last["kind"] == "coast" and last.get("violation") is not None
        if last["kind"] == "establishment" and not last["converged"]:
            t = t_end  # the loop ended there
    else:
        t = t_start
        states = _rotate_states(_pole_rotation(t_start).T, p0.initial_states)  # design frame -> GCRF
        need_est = True
    failed = any(s["kind"] == "establishment" and not s["converged"] for s in segments)
    stopped = None

    while t < t_end - 1e-6 and not failed:
        if need_est:
            n_est = sum(1 for s in segments if s["kind"] == "establishment")
            if n_est >= cfg.max_establishments:
                stopped = f"stopped after {n_est} establishments (mission.max_establishments)"
                break
            R_k = _pole_rotation(t)
            # the first maneuver is Table 2's problem as written (design-frame states at the epoch)
            scn_k = (
                scn
                if n_est == 0
                else replace(
                    scn,
                    problem=p0.with_initial_states(_rotate_states(R_k, states), t_f=cfg.reestablish_t_f_s),
                )
            )
            if verbose:
                progress(f"mission: {scn.name}: establishment {n_est + 1} at {utc(t)} UTC")
            w, wc = _time.perf_counter(), _time.process_time()
            try:
                # the TPBVP's own cache (RELORB_CACHE_DIR) resumes an interrupted continuation
                est = (establish_fn or (lambda s: establish(s, verbose=verbose)))(scn_k)
                rec = _establishment_record(est, t, len(segments), scn_k, states, utc)
                rec["end_states"] = _rotate_states(R_k.T, est.flown_final_states).tolist()  # back to GCRF
                failed = not rec["converged"]
            except ConvergenceError as exc:
                rec = {
                    "kind": "establishment",
                    "index": len(segments),
                    "t0_tt_s": t,
                    "t1_tt_s": t,
                    "start_epoch_utc": utc(t),
                    "end_epoch_utc": utc(t),
                    "converged": False,
                    "success": False,
                    "tpbvp_converged": False,
                    "onoff_success": None,
                    "flown": None,
                    "message": str(exc),
                    "residual": None,
                    "propellant_kg": [0.0] * n,
                    "solve_s": _time.perf_counter() - w,
                    "start_states": states.tolist(),
                    "end_states": states.tolist(),
                }
                failed = True
            # the whole establishment (TPBVP continuation + on-off polish + sampling), wall clock
            rec["wall_s"] = _time.perf_counter() - w
            rec["cpu_s"] = _time.process_time() - wc
            est_s += rec["wall_s"]
            save(rec)
            if failed:
                break
            states = np.array(rec["end_states"], dtype=float)
            t = rec["t1_tt_s"]
            need_est = False
            continue
        # one coast arc
        days = min(cfg.chunk_days, (t_end - t) / SECONDS_PER_DAY)
        sats = coast_satellites(states, names, p0.model, cfg)
        w, wc = _time.perf_counter(), _time.process_time()
        ep = utc(t)
        # the arc runs from the exact TT t: the UTC string has ms, so pass the offset through days
        t_ep = tt_seconds_from_utc(ep)
        res = propagate_hifi(
            cfg.spec,
            sats,
            ep,
            days + (t - t_ep) / SECONDS_PER_DAY,
            sample_s=DETECT_SAMPLE_S,
            tol=cfg.tol,
            progress=False,
        )
        if not res.success:
            raise ConvergenceError(f"mission: the coast from {ep} UTC failed: {res.message}")
        ts = res.t_samples
        X = res.states
        zp = _pole_rotation(ts[0])[2], _pole_rotation(ts[-1])[2]
        viol = _first_violation(ts, X, prs, scn, targets, tols if track else None, mu, cfg.elements, zp)
        t1 = ts[-1]
        final = res.final_states
        if viol is not None:
            t_v = math.floor(viol["t_tt_s"] * 1000.0) / 1000.0 + 0.001  # just past the crossing, on the ms
            t_v = min(t_v, ts[-1])
            # on to t_v from the last detection sample before it (its state from the arc's dense output),
            # not from the start of the arc again (that cost up to chunk_days of integration per violation)
            kv = max(0, int(np.searchsorted(ts, t_v, side="right")) - 1)
            if t_v - ts[kv] <= 1e-3:
                final, t1 = X[kv], float(ts[kv])
            else:
                ep_v = utc(ts[kv])
                sats_v = coast_satellites(
                    np.concatenate([X[kv], states[:, 6:7]], axis=1), names, p0.model, cfg
                )
                r2 = propagate_hifi(
                    cfg.spec,
                    sats_v,
                    ep_v,
                    (t_v - tt_seconds_from_utc(ep_v)) / SECONDS_PER_DAY,
                    tol=cfg.tol,
                    progress=False,
                )
                if not r2.success:
                    raise ConvergenceError(
                        f"mission: the coast from {ep_v} UTC to the violation failed: {r2.message}"
                    )
                final, t1 = r2.final_states, r2.t1_tt_s
            keep = ts <= t1
            ts, X = ts[keep], X[keep]
            viol["epoch_utc"] = utc(viol["t_tt_s"])
        d = np.array([np.linalg.norm(X[:, i, :3] - X[:, j, :3], axis=1) for i, j in prs])
        step = max(1, int(round(cfg.oem_sample_s / DETECT_SAMPLE_S)))
        sel = np.arange(0, ts.size, step)
        smp = (ts[sel], X[sel])
        end_states = np.concatenate([final, states[:, 6:7]], axis=1)
        rec = {
            "kind": "coast",
            "index": len(segments),
            "t0_tt_s": t,
            "t1_tt_s": float(t1),
            "start_epoch_utc": ep,
            "end_epoch_utc": utc(t1),
            "days": (t1 - t) / SECONDS_PER_DAY,
            "distance_min_m": d.min(axis=1).tolist(),
            "distance_max_m": d.max(axis=1).tolist(),
            "violation": viol,
            "steps": int(res.steps),
            "compute_s": _time.perf_counter() - w,
            "cpu_s": _time.process_time() - wc,
            "eclipse_crossings": [int(c) for c in res.eclipse_crossings],
            "start_states": states.tolist(),
            "end_states": end_states.tolist(),
        }
        coast_s += rec["compute_s"]
        save(rec, smp)
        states = end_states
        t = float(t1)
        need_est = viol is not None

    est_recs = [s for s in segments if s["kind"] == "establishment"]
    viols = [dict(s["violation"]) for s in segments if s["kind"] == "coast" and s.get("violation")]
    coasts = [s for s in segments if s["kind"] == "coast"]
    dmin = np.min([s["distance_min_m"] for s in coasts], axis=0).tolist() if coasts else []
    dmax = np.max([s["distance_max_m"] for s in coasts], axis=0).tolist() if coasts else []
    failed = any(not s["converged"] for s in est_recs)
    reached = t >= t_end - 1e-6
    # establishments whose TPBVP converged but whose on-off polish failed or missed its targets: the
    # smoothed law was flown (a throttled thrust), recorded, and the mission is not a success
    smoothed = [i + 1 for i, s in enumerate(est_recs) if s["converged"] and not s.get("success", True)]
    completed = reached and not failed and stopped is None
    ok = completed and not smoothed
    msg = (
        "mission completed"
        if ok
        else f"establishment {len(est_recs)} failed: {est_recs[-1]['message']}"
        if failed
        else stopped or "mission not completed"
    )
    if completed and smoothed:
        msg = (
            f"mission completed, but the on-off polish of establishment(s) {smoothed} failed or missed its "
            "targets: the smoothed (throttled) law of the converged TPBVP was flown there"
        )
    final_states = np.array(segments[-1]["end_states"]) if segments else np.array(p0.initial_states)
    result = MissionResult(
        scenario=scn.name,
        years=cfg.years,
        establishments=tuple(
            {
                k: s.get(k)
                for k in (
                    "start_epoch_utc",
                    "end_epoch_utc",
                    "propellant_kg",
                    "converged",
                    "success",
                    "tpbvp_converged",
                    "onoff_success",
                    "flown",
                    "residual",
                    "onoff_residual_m",
                    "onoff_residual_mps",
                    "onoff_mass_spread_kg",
                    "message",
                    "dv_mps",
                    "thrust_arcs_s",
                    "disposal_arcs_s",
                    "solve_s",
                )
            }
            for s in est_recs
        ),
        violations=tuple(viols),
        propellant_kg=tuple(_propellant(segments, n)),
        final_masses_kg=tuple(float(x) for x in final_states[:, 6]),
        distance_min_m=tuple(dmin),
        distance_max_m=tuple(dmax),
        pairs=tuple(f"{i + 1}{j + 1}" for i, j in prs),
        segments=tuple(segments),
        elapsed_s=_time.perf_counter() - wall0,
        establish_s=est_s,
        coast_s=coast_s,
        success=ok,
        message=msg,
        elements=cfg.elements,
        out_dir=str(root) if root else None,
        resumed_segments=resumed,
        extra={
            "epoch_utc": cfg.epoch_utc,
            "force_model": cfg.forces,
            "tol": cfg.tol,
            # process CPU seconds (this process, all threads) of the segments, whichever run computed them
            "establish_cpu_s": sum(s.get("cpu_s", 0.0) for s in est_recs),
            "completed": completed,
            "onoff_failures": smoothed,
            "coast_cpu_s": sum(s.get("cpu_s", 0.0) for s in coasts),
        },
    )
    if root is not None:
        write_outputs(result, root, samples, names, scn, mu)
    return result


def _pole_rotation(t_tt_s):
    """R(t) with r_ITRF = R r_GCRF (IAU 2006/2000A + EOP): the design frame of a maneuver starting at t."""
    from ..dynamics.earth_orientation import rotation_gcrf_to_itrf

    return np.asarray(rotation_gcrf_to_itrf(float(t_tt_s)), dtype=float)


def _rotate_states(R, states):
    """Apply the constant rotation R to the r and v of (N, >= 6) states (mass column kept)."""
    out = np.array(states, dtype=float)
    out[:, 0:3] = out[:, 0:3] @ R.T
    out[:, 3:6] = out[:, 3:6] @ R.T
    return out


def _check_span(spec, t0, t1):
    """The EOP (and space-weather) tables must cover the whole mission.

    InvalidInputError before anything runs."""
    from ..dynamics.earth_orientation import check_eop_span

    check_eop_span(t0, t1, spec.eop_data(), allow_predicted=spec.allow_predicted)
    if spec.drag == "nrlmsise00":
        from ..dynamics.spaceweather import check_span, resolve

        check_span(resolve(spec.space_weather_file), t0, t1, spec.allow_predicted)


def _propellant(segments, n):
    tot = np.zeros(n)
    for s in segments:
        if s["kind"] == "establishment" and s["converged"]:
            tot += np.array(s["propellant_kg"])
    return [float(x) for x in tot]


def pole_series(ts, zp):
    """The pole of date (unit vectors, (n, 3)) at TT ``ts`` interpolated linearly between the arc's
    ends ``zp`` (precession ~20"/yr: the linear interpolation over a 30-day arc errs by < 0.01")."""
    s = (ts - ts[0]) / max(ts[-1] - ts[0], 1e-9)
    z = (1 - s)[:, None] * zp[0] + s[:, None] * zp[1]
    return z / np.linalg.norm(z, axis=1)[:, None]


def _first_violation(ts, X, prs, scn, targets, tols, mu, mode, zp):
    """The first event of the arc that leaves the bounds of Eq. 1 or Eq. 2 (None if none)."""
    cands = []
    # a violation already true at the first sample (the maneuver did not reach the bounds)
    d0 = [float(np.linalg.norm(X[0, i, :3] - X[0, j, :3])) for i, j in prs]
    for (i, j), d in zip(prs, d0):
        if d < scn.d_min or d > scn.d_max:
            cands.append((float(ts[0]), "D_min" if d < scn.d_min else "D_max", f"{i + 1}{j + 1}", 0))
    for ev in distance_crossings(ts, X, prs, scn.d_min, scn.d_max):
        if _violating(ev[1], ev[3]):
            cands.append(ev)
    if tols is not None:
        a, e, inc, ev = elements_aei(X[:, 0, :3], X[:, 0, 3:6], mu, pole_series(ts, zp))
        if mode == "mean":
            a, e, inc = _trailing_mean(ts, a, ev, inc, mu)
        for name, series in (("a", a), ("e", e), ("i", inc)):
            lo, hi = targets[name] - tols[name], targets[name] + tols[name]
            x0 = series[0]
            if np.isfinite(x0) and not lo <= x0 <= hi:
                cands.append((float(ts[0]), name, "min" if x0 < lo else "max", 0))
            cands += element_crossings(ts, series, lo, hi, name)
    if not cands:
        return None
    tv, kind, which, direction = min(cands)
    return {
        "t_tt_s": float(tv),
        "bound": kind,
        "which": which,
        "direction": int(direction),
        "modules": ([f"DSM{c}" for c in which] if kind in ("D_min", "D_max") else ["DSM1"]),
    }


def _trailing_mean(ts, a, ev, inc, mu):
    """Trailing average over one orbital period of a, i and the eccentricity vector (a mean-element estimate;
    NaN during the first orbit of each arc, where it is not checked)."""
    period = 2 * math.pi * math.sqrt(float(np.nanmean(a[: min(100, a.size)])) ** 3 / mu)
    dt = ts[1] - ts[0]
    w = max(2, int(round(period / dt)))

    def run(x):
        c = np.cumsum(np.concatenate([[0.0], x]))
        out = np.full(x.size, np.nan)
        out[w - 1 :] = (c[w:] - c[:-w]) / w
        return out

    am = run(a)
    im = run(inc)
    evm = np.stack([run(ev[:, c]) for c in range(3)], axis=1)
    return am, np.linalg.norm(evm, axis=1), im


# ---------------------------------------------------------------------------------------------
# files


def write_outputs(result: MissionResult, root: Path, samples, names, scn, mu):
    """OEM per module, maneuver history (CSV + JSON), result JSON and the Fig. 7 figures in ``root``."""
    from ..oem import write_oem

    root = Path(root)
    write_atomic(root / "result.json", json.dumps(result.to_json(), indent=1))
    rows = []
    for s in result.segments:
        if s["kind"] != "establishment":
            continue
        for k, nm in enumerate(names):
            rows.append(
                {
                    "start_epoch_utc": s["start_epoch_utc"],
                    "end_epoch_utc": s["end_epoch_utc"],
                    "module": nm,
                    "converged": s["converged"],
                    "residual": s.get("residual"),
                    "propellant_kg": s["propellant_kg"][k],
                    "dv_mps": (s.get("dv_mps") or [None] * len(names))[k],
                    "thrust_arcs_s": (s.get("thrust_arcs_s") or [[]] * len(names))[k],
                    "disposal_arcs_s": (s.get("disposal_arcs_s") or [[]] * len(names))[k],
                }
            )
    write_atomic(root / "maneuvers.json", json.dumps(rows, indent=1))
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(
        [
            "start_epoch_utc",
            "end_epoch_utc",
            "module",
            "converged",
            "residual",
            "propellant_kg",
            "dv_mps",
            "thrust_arcs_s",
            "disposal_arcs_s",
        ]
    )
    for r in rows:
        wr.writerow(
            [
                r["start_epoch_utc"],
                r["end_epoch_utc"],
                r["module"],
                r["converged"],
                r["residual"],
                r["propellant_kg"],
                r["dv_mps"],
                json.dumps(r["thrust_arcs_s"]),
                json.dumps(r["disposal_arcs_s"]),
            ]
        )
    write_atomic(root / "maneuvers.csv", buf.getvalue())
    if not samples:
        return
    t = np.concatenate([s[0] for s in samples])
    X = np.concatenate([s[1] for s in samples])
    keep = np.concatenate([[True], np.diff(t) > 1e-3])
    t, X = t[keep], X[keep]
    for k, nm in enumerate(names):
        write_oem(
            root / f"{nm}.oem",
            [nm],
            t,
            X[:, k : k + 1, :],
            comment=f"relorb cluster mission {result.scenario}: coast arcs (maneuvers not sampled)",
        )
    plot_fig7(
        root / "fig7_mission.png",
        t,
        X,
        scn,
        mu,
        title=f"{result.scenario}: mission ({result.elements} Eq. 2)",
    )


def plot_fig7(path, t, X, scn, mu, title=""):
    """[MMG14] Fig. 7 from sampled states (n, N, 6) at TT ``t`` (n,): see :func:`plot_fig7_series`."""
    d = np.array([np.linalg.norm(X[:, i, :3] - X[:, j, :3], axis=1) for i, j in pairs_of(X.shape[1])])
    zp = _pole_rotation(t[0])[2], _pole_rotation(t[-1])[2]
    a, e, inc, _ = elements_aei(X[:, 0, :3], X[:, 0, 3:6], mu, pole_series(t, zp))
    return plot_fig7_series(path, (t - t[0]) / SECONDS_PER_DAY, d, a, e, inc, scn, title)


def plot_fig7_series(path, days, d, a, e, inc, scn, title=""):
    """[MMG14] Fig. 7: (a) the pair distances ``d`` (P, n) [m] with D_min / D_max, (b) DSM1's
    a [m], e, i [rad] with the Eq. 2 band; PNG written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    for row, (i, j) in zip(d, pairs_of(scn.problem.n_modules)):
        ax[0].plot(days, row / 1e3, lw=0.6, label=f"d{i + 1}{j + 1}")
    ax[0].axhline(scn.d_max / 1e3, color="r", ls="--", lw=0.8, label="D_max")
    ax[0].axhline(max(scn.d_min, 1.0) / 1e3, color="k", ls="--", lw=0.8, label="D_min")
    ax[0].set_yscale("log")
    ax[0].set_ylabel("distance [km]")
    ax[0].legend(fontsize=7)
    p = scn.problem
    tol = scn.tolerances or {}
    for axk, y, tgt, tk, lab in (
        (ax[1], np.asarray(a) / 1e3, p.a_D / 1e3, tol.get("a", 0) / 1e3, "a1 [km]"),
        (ax[2], e, p.e_D, tol.get("e", 0), "e1"),
        (ax[3], np.degrees(inc), math.degrees(p.i_D), math.degrees(tol.get("i", 0)), "i1 [deg]"),
    ):
        axk.plot(days, y, lw=0.4)
        if tk:
            axk.axhline(tgt - tk, color="r", ls="--", lw=0.8)
            axk.axhline(tgt + tk, color="r", ls="--", lw=0.8)
        axk.set_ylabel(lab)
    ax[3].set_xlabel("days since the first coast")
    ax[0].set_title(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    _write_bytes_atomic(Path(path), buf.getvalue())
    return str(path)


def design_coast_figure(path, scn: ClusterScenario, est, days=30.0):
    """The same Fig. 7 panels for the design-model coast (:func:`relorb.cluster.coast.coast`, osculating
    elements) of ``days`` after the establishment ``est``."""
    from .coast import coast

    p = scn.problem
    c = coast(
        est.final_states,
        days,
        model=p.model,
        dt_1k=p.dt_1k,
        dOmega_1k=p.dOmega_1k,
        d_min=scn.d_min,
        d_max=scn.d_max,
        scenario=scn.name,
    )
    return plot_fig7_series(
        path,
        c.t / SECONDS_PER_DAY,
        c.distances,
        c.elements1[:, 0],
        c.elements1[:, 1],
        c.elements1[:, 2],
        scn,
        title=f"{scn.name}: {days:g}-day design-model coast",
    )


__all__ = [
    "ELEMENT_MODES",
    "KillAfterSegment",
    "MissionConfig",
    "MissionResult",
    "design_coast_figure",
    "distance_crossings",
    "element_crossings",
    "elements_aei",
    "finished_result",
    "mission_config",
    "mission_key",
    "plot_fig7",
    "run_mission",
]

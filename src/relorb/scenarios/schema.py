"""The keys a scenario file may hold, their types and ranges: checked when the file is loaded.

A scenario is one of three kinds, told apart by its tables:

| kind        | tables that mark it            | commands                                   |
|-------------|--------------------------------|--------------------------------------------|
| formation   | ``[chief]``, ``[reconfiguration]`` | ``relorb plan / validate / optimize FILE`` |
| cluster     | ``[[modules]]``, ``[maneuver]``, ``[thruster]`` | ``relorb cluster establish / coast FILE`` |
| propagate   | ``[forces]``, ``[[satellite]]`` | ``relorb propagate FILE``                  |

:func:`validate` checks a parsed formation or cluster file against :data:`SCHEMAS` before any
computation: unknown keys and tables (with the nearest valid key, ``difflib``), types (a list of
numbers holds numbers only: no booleans, no strings), finiteness, list lengths and the physical
ranges of the module table below. Every problem is a :class:`~relorb.errors.ScenarioError`
``FILE: key 'section.key': what is wrong; what to do``. A propagation file is recognised only
(its parser lives with ``relorb propagate``).

Ranges (SI unless the key says otherwise; angles in degrees):

| key                                   | accepted                                           |
|---------------------------------------|----------------------------------------------------|
| chief.a_km, modules.a_m, targets.a_m  | above the Earth's radius, at most 1e6 km (inside the Earth's sphere of influence, ~0.93e6 km) |
| e (all)                               | [0, 1)                                             |
| i_deg (all)                           | [0, 180]                                           |
| raan/argp/M/f _deg                    | [-360, 360]                                        |
| reconfiguration.window_orbits         | (0, 1000] (the control layer's limit, ``impulsive.problem.MAX_WINDOW_ORBITS``) |
| reconfiguration.window_s              | > 0 and at most 1000 Keplerian periods of the chief |
| reconfiguration.window_until_u_orbits | (0, 1000]: the window ends at u = 2 pi N ([CD18] Tests 3, 5) |
| reconfiguration.roe0_m / roef_m       | 6 numbers, each at most pi times the chief's a      |
| thruster.T_n_N                        | (0, 1000] N                                        |
| thruster.isp_s                        | (0, 1e5] s                                         |
| thruster.mode                         | a mode of [MMG14] Table 1 (``cluster.model.MODES``) |
| modules.mass_kg                       | (0, 1e5] kg                                        |
| tolerances.*                          | > 0 (e < 1, i_deg <= 180)                          |
| bounds.D_min_m < bounds.D_max_m       | 0 <= D_min < D_max                                 |
| coast.days                            | (0, ``cluster.model.MAX_COAST_DAYS``]              |
| maneuver.relative_model               | ``"paper"`` (Eq. 19 as printed) or ``"j2"`` (``cluster.problem.RELATIVE_MODELS``) |
"""  # noqa: E501  wide table in the docstring

from __future__ import annotations

import difflib
import math
import re

from ..constants import MU_EARTH, R_EARTH
from ..errors import ScenarioError, ScenarioOrbitError

#: Deepest nesting of tables / lists accepted anywhere in a file (bundled files use 2).
MAX_DEPTH = 16
#: Longest list accepted anywhere (a sweep of Test 3 / 6 has 18 values).
MAX_LIST = 100_000
#: Largest semi-major axis accepted (m): 1e6 km, beyond the Earth's sphere of influence (~9.3e5 km).
MAX_A_M = 1.0e9
#: Longest control window in orbits (the value of ``impulsive.problem.MAX_WINDOW_ORBITS``, checked
#: equal in tests/scenarios/test_schema.py).
MAX_WINDOW_ORBITS = 1000

KINDS = ("formation", "cluster", "propagate", "campaign")
#: The tables that mark a kind (see the module table).
MARKERS = {
    "formation": ("chief", "reconfiguration"),
    "cluster": ("modules", "maneuver", "thruster"),
    "propagate": ("forces", "satellite"),
    # a scenario of a campaign kind of its own (e.g. the engine's toy kind): the kind checks its keys
    "campaign": ("campaign", "toy"),
}
#: What a user runs for each kind.
COMMANDS = {
    "formation": "`relorb plan FILE`, `relorb validate FILE` or `relorb optimize FILE`",
    "cluster": "`relorb cluster establish FILE` or `relorb cluster coast FILE`",
    "propagate": "`relorb propagate FILE`",
    "campaign": "`relorb campaign run FILE`",
}


# ---------------------------------------------------------------------------------------------
# value checkers


class Num:
    """A finite number (int or float, never a bool) in [lo, hi] (open ends with ``lo_open`` / ``hi_open``)."""

    def __init__(self, lo=None, hi=None, *, lo_open=False, hi_open=False, integer=False, hint=""):
        self.lo, self.hi, self.lo_open, self.hi_open, self.integer, self.hint = (
            lo,
            hi,
            lo_open,
            hi_open,
            integer,
            hint,
        )

    def describe(self):
        kind = "an integer" if self.integer else "a number"
        if self.lo is not None and self.hi is not None:
            return (
                f"{kind} in {'(' if self.lo_open else '['}{self.lo:g}, "
                f"{self.hi:g}{')' if self.hi_open else ']'}"
            )
        if self.lo is not None:
            return f"{kind} {'>' if self.lo_open else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"{kind} {'<' if self.hi_open else '<='} {self.hi:g}"
        return f"a finite {'integer' if self.integer else 'number'}"

    def check(self, value, err):
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or (self.integer and not isinstance(value, int))
        ):
            err(f"must be {self.describe()}, got {_show(value)}")
        try:
            v = float(value)
        except OverflowError:
            err(f"must be {self.describe()}, got an integer of {len(str(abs(value)))} digits")
        if not math.isfinite(v):
            err(f"must be {self.describe()}, got {value!r} (NaN and infinities are not allowed)")
        lo_bad = self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo)
        hi_bad = self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi)
        if lo_bad or hi_bad:
            err(f"must be {self.describe()}, got {value!r}" + (f"; {self.hint}" if self.hint else ""))
        return value


class Vec:
    """A list of numbers, each checked by ``of`` (a :class:`Num`).

    It has ``length`` or [min_len, max_len] entries."""

    def __init__(self, length=None, *, of=None, min_len=0, max_len=MAX_LIST, distinct=False):
        self.length, self.of, self.min_len, self.max_len, self.distinct = (
            length,
            of or Num(),
            min_len,
            max_len,
            distinct,
        )

    def check(self, value, err):
        what = f"a list of {self.length} numbers" if self.length is not None else "a list of numbers"
        if not isinstance(value, list):
            err(f"must be {what}, got {_show(value)}")
        if self.length is not None and len(value) != self.length:
            err(f"must be {what}, got {len(value)} entries")
        if not self.min_len <= len(value) <= self.max_len:
            err(f"must hold {self.min_len} to {self.max_len} numbers, got {len(value)}")
        for j, x in enumerate(value):
            self.of.check(x, lambda msg, j=j: err(f"entry {j} {msg}"))
        if self.distinct and len(set(value)) != len(value):
            err(f"entries must be distinct, got {value!r}")
        return value


class Str:
    """A string, optionally one of ``choices`` (a tuple, or a callable returning one, for lazy imports)."""

    def __init__(self, choices=None, *, max_len=10_000, nonempty=False, upper=False):
        self.choices, self.max_len, self.nonempty, self.upper = choices, max_len, nonempty, upper

    def check(self, value, err):
        if not isinstance(value, str):
            err(f"must be a string, got {_show(value)}")
        if len(value) > self.max_len:
            err(f"must be at most {self.max_len} characters, got {len(value)}")
        if self.nonempty and not value.strip():
            err("must not be empty")
        choices = self.choices() if callable(self.choices) else self.choices
        if choices is not None and (value.upper() if self.upper else value) not in choices:
            near = difflib.get_close_matches(value, list(choices), n=1)
            err(
                f"must be one of {', '.join(map(repr, choices))}, got {value!r}"
                + (f"; did you mean {near[0]!r}?" if near else "")
            )
        return value


class Bool:
    def check(self, value, err):
        if not isinstance(value, bool):
            err(f"must be true or false, got {_show(value)}")
        return value


class Free:
    """A table whose content is not interpreted by the loader (``[paper]``: the paper's values); only its
    depth and the finiteness of nothing in particular are checked."""

    def check(self, value, err):
        if not isinstance(value, dict):
            err(f"must be a table, got {_show(value)}")
        return value


class Table:
    """A closed table: ``keys`` maps each allowed key to its checker.

    ``required`` lists the keys that must be there."""

    def __init__(self, keys, required=(), hints=None):
        self.keys, self.required, self.hints = keys, tuple(required), dict(hints or {})


class Tables:
    """An array of tables (``[[modules]]``) of ``table`` entries, at least ``min_len``."""

    def __init__(self, table, min_len=1, max_len=1000):
        self.table, self.min_len, self.max_len = table, min_len, max_len


# ---------------------------------------------------------------------------------------------
# the schemas


def _angle(hint="give the angle in degrees"):
    return Num(-360.0, 360.0, hint=hint)


_R_KM = R_EARTH / 1e3
_INC = Num(0.0, 180.0, hint="the inclination is in degrees, 0 to 180 (retrograde above 90)")
_ECC = Num(0.0, 1.0, hi_open=True, hint="relorb handles elliptic orbits only")
_A_M = Num(
    R_EARTH,
    MAX_A_M,
    lo_open=True,
    hint=f"the semi-major axis is in metres, above the Earth's radius ({R_EARTH:g} m) and at most 1e9 m",
)


def _formation_models():
    from ..impulsive.layers import SCENARIO_MODELS

    return SCENARIO_MODELS


def _control_sets():
    from ..impulsive.layers import ROW_SETS

    return tuple(ROW_SETS)


def _thruster_modes():
    from ..cluster.model import MODES

    return tuple(MODES)


def _max_coast_days():
    from ..cluster.model import MAX_COAST_DAYS

    return MAX_COAST_DAYS


_COMMON = {
    "name": Str(nonempty=True, max_len=1000),
    "description": Str(),
    "seed": Str(),
    "paper": Free(),
    # [campaign] kind = "..." picks the campaign kind that takes this scenario (relorb.campaign.kinds)
    "campaign": Free(),
}

FORMATION = Table(
    {
        **_COMMON,
        "chief": Table(
            {
                "a_km": Num(
                    _R_KM,
                    MAX_A_M / 1e3,
                    lo_open=True,
                    hint=(
                        f"the mean semi-major axis is in km, above the Earth's radius ({_R_KM:g} km) "
                        "and at most 1e6 km"
                    ),
                ),
                "e": _ECC,
                "i_deg": _INC,
                "raan_deg": _angle(),
                "argp_deg": _angle(),
                "M_deg": _angle(),
            },
            required=("a_km", "e", "i_deg", "raan_deg", "argp_deg", "M_deg"),
        ),
        "reconfiguration": Table(
            {
                "roe0_m": Vec(6),
                "roef_m": Vec(6),
                "window_orbits": Num(
                    0.0,
                    MAX_WINDOW_ORBITS,
                    lo_open=True,
                    hint="the control layer is for short windows; split a long reconfiguration with the "
                    "guidance layer (impulsive.guidance)",
                ),
                "window_s": Num(0.0, None, lo_open=True),
                # [CD18] Tests 3 and 5 (Eqs. 57, 63): the window ends when the chief's u reaches 2 pi N
                "window_until_u_orbits": Num(0.0, MAX_WINDOW_ORBITS, lo_open=True),
                "model": Str(_formation_models),
                "control": Str(_control_sets),
                "burn_k": Vec(3, of=Num(0, 100_000, integer=True), distinct=True),
            },
            required=("roe0_m", "roef_m"),
        ),
        "sweep": Table(
            {"key": Str(), "description": Str(), "values_m": Vec(min_len=1), "change_m": Vec()},
            required=("key", "values_m"),
        ),
    },
    required=("name", "chief", "reconfiguration"),
)

CLUSTER = Table(
    {
        **_COMMON,
        "maneuver": Table(
            {
                "t_f_s": Num(
                    0.0,
                    1.0e6,
                    lo_open=True,
                    hint="the maneuver length t_f - t_i in seconds ([MMG14]: 5800 s)",
                ),
                "disposal_preference": Num(0.0, 1.0, hi_open=True),
                "q_final": Num(0.0, 1e12, lo_open=True),
                "q_start": Num(0.0, 1e12, lo_open=True),
                "relative_model": Str(("paper", "j2")),
            },
            required=("t_f_s",),
        ),
        "thruster": Table(
            {
                "T_n_N": Num(
                    0.0, 1000.0, lo_open=True, hint="the nominal thrust is in newtons ([MMG14]: 0.015 N)"
                ),
                "isp_s": Num(
                    0.0, 1.0e5, lo_open=True, hint="the specific impulse is in seconds ([MMG14]: 70 s)"
                ),
                "mode": Str(_thruster_modes, upper=True),
            },
            required=("T_n_N", "isp_s"),
        ),
        "drag": Table(
            {
                "cd": Num(0.0, 10.0),
                "area_m2": Num(0.0, 1.0e4),
                "rho_kg_m3": Num(0.0, 1.3),
                "corotating": Bool(),
            },
            required=("cd", "area_m2", "rho_kg_m3"),
        ),
        "modules": Tables(
            Table(
                {
                    "name": Str(nonempty=True, max_len=200),
                    "a_m": _A_M,
                    "e": _ECC,
                    "i_deg": _INC,
                    "raan_deg": _angle(),
                    "argp_deg": _angle(),
                    "f_deg": _angle("the TRUE anomaly in degrees"),
                    "mass_kg": Num(0.0, 1.0e5, lo_open=True, hint="the module's mass in kg"),
                },
                required=("a_m", "e", "i_deg", "raan_deg", "argp_deg", "f_deg", "mass_kg"),
                hints={"M_deg": "f_deg", "nu_deg": "f_deg", "a_km": "a_m", "mass": "mass_kg"},
            ),
            min_len=2,
            max_len=50,
        ),
        "relative": Table(
            {"dt_1k_s": Vec(of=Num(-1e5, 1e5)), "dOmega_1k_deg": Vec(of=Num(-180.0, 180.0))},
            required=("dt_1k_s", "dOmega_1k_deg"),
        ),
        "targets": Table({"a_m": _A_M, "e": _ECC, "i_deg": _INC}),
        "tolerances": Table(
            {
                "a_m": Num(0.0, MAX_A_M, lo_open=True),
                "e": Num(0.0, 1.0, lo_open=True),
                "i_deg": Num(0.0, 180.0, lo_open=True),
            },
            required=("a_m", "e", "i_deg"),
        ),
        "constraints": Table({k: Bool() for k in ("track_a", "track_e", "track_i", "relative", "masses")}),
        "bounds": Table(
            {"D_min_m": Num(0.0, None), "D_max_m": Num(0.0, None, lo_open=True)},
            required=("D_min_m", "D_max_m"),
        ),
        "coast": Table(
            {
                "days": Num(0.0, None, lo_open=True),
                # relorb cluster mission: the coasting model (the [forces] table of relorb propagate,
                # checked by scenarios.propagation), its tolerance, the arc length of one checkpoint,
                # the SRP of the modules
                "forces": Free(),
                "tol": Num(1e-18, 1e-3, lo_open=True, hi_open=True),
                "chunk_days": Num(1.0 / 24.0, 366.0),
                "cr": Num(0.0, 10.0),
                "srp_area_m2": Num(0.0, 1.0e4),
            }
        ),
        "mission": Table(
            {
                "years": Num(0.0, 100.0, lo_open=True, hint="the mission length in years of 365.25 days"),
                "epoch_utc": Str(nonempty=True, max_len=40),
                "elements": Str(("osculating", "mean")),
                "oem_sample_s": Num(60.0, 86400.0),
                "max_establishments": Num(1, 10_000, integer=True),
                "reestablish_t_f_s": Num(60.0, 30 * 86400.0),
            }
        ),
        "closed_loop": Table(
            {
                "monte_carlo_runs": Num(1, 100_000, integer=True),
                "replan_interval_s": Num(0.0, None, lo_open=True),
                "sigma_r_m": Num(0.0, None),
                "sigma_v_mps": Num(0.0, None),
                "sigma_m_kg": Num(0.0, None),
                "thrust_error_sigma_N": Num(0.0, None),
            }
        ),
    },
    required=("name", "maneuver", "thruster", "drag", "modules", "relative", "bounds"),
)

SCHEMAS = {"formation": FORMATION, "cluster": CLUSTER}


# ---------------------------------------------------------------------------------------------


def _show(value):
    """A short, printable rendering of a bad value for an error message."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"a list of {len(value)} entries"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def depth_of(value, limit=MAX_DEPTH):
    """Nesting depth of tables / lists in ``value`` (iterative: no recursion), stopping past ``limit``."""
    stack, deepest = [(value, 0)], 0
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        if deepest > limit:
            return deepest
        if isinstance(node, dict):
            stack.extend((v, d + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, d + 1) for v in node)
    return deepest


def kind_of(data) -> str | None:
    """The kind of a parsed file (:data:`KINDS`) from its tables, or None if no kind's table is there."""
    found = [k for k in KINDS if k != "campaign" and any(m in data for m in MARKERS[k])]
    if not found and any(m in data for m in MARKERS["campaign"]):
        # a scenario of a campaign kind's own (a [campaign] table elsewhere only picks the kind)
        return "campaign"
    return found[0] if len(found) == 1 else (None if not found else "mixed")


def kind_of_key(key: str) -> str | None:
    """The kind whose schema holds the dotted ``key``'s first part (None for shared keys like ``name``)."""
    head = key.split(".")[0].split("[")[0]
    owners = [k for k, s in SCHEMAS.items() if head in s.keys and head not in _COMMON]
    if not owners and head in MARKERS["propagate"]:
        return "propagate"
    return owners[0] if len(owners) == 1 else None


def wrong_kind_message(source, data, found, wanted) -> str:
    """``FILE: this is a cluster scenario ...: run ...``.

    For a file of kind ``found`` given where ``wanted`` is read."""
    marks = ", ".join(f"[{m}]" for m in MARKERS[found] if m in data)
    return (
        f"{source}: this is a {found} scenario (it has {marks}), not a {wanted} scenario: run it with "
        f"{COMMANDS[found]} ({COMMANDS[wanted]} takes a {wanted} scenario)"
    )


def validate(data: dict, source: str, kind: str) -> None:
    """Check a parsed file of ``kind`` against :data:`SCHEMAS` (see the module docstring); ScenarioError."""
    _check_table(data, SCHEMAS[kind], source, "")
    if kind == "formation":
        _cross_formation(data, source)
    else:
        _cross_cluster(data, source)


#: Keys whose bad values are orbits the models cannot represent: reported as ScenarioOrbitError (also an
#: InvalidOrbitError, what the orbit code raises for them).
_ORBIT_KEYS = re.compile(r"^(chief\.(a_km|e|i_deg)|modules\[\d+\]\.(a_m|e|i_deg)|targets\.(a_m|e|i_deg))$")


def _fail(source, path, msg):
    cls = ScenarioOrbitError if _ORBIT_KEYS.match(path) else ScenarioError
    raise cls(f"{source}: key '{path}': {msg}")


def _check_table(data, table: Table, source, prefix):
    for key, value in data.items():
        path = f"{prefix}{key}"
        spec = table.keys.get(key)
        if spec is None:
            near = (
                [table.hints[key]]
                if key in table.hints
                else difflib.get_close_matches(key, list(table.keys), n=1, cutoff=0.6)
            )
            where = f"[{prefix[:-1]}]" if prefix else "the top level"
            raise ScenarioError(
                f"{source}: key '{path}': unknown key in {where}"
                + (f"; did you mean '{prefix}{near[0]}'?" if near else "")
                + f" (valid: {', '.join(sorted(table.keys))})"
            )
        if isinstance(spec, Table):
            if not isinstance(value, dict):
                _fail(source, path, f"must be a table [{path}], got {_show(value)}")
            _check_table(value, spec, source, path + ".")
        elif isinstance(spec, Tables):
            if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
                _fail(source, path, f"must be an array of tables [[{path}]], got {_show(value)}")
            if not spec.min_len <= len(value) <= spec.max_len:
                _fail(
                    source,
                    path,
                    f"needs {spec.min_len} to {spec.max_len} [[{path}]] tables, got {len(value)}",
                )
            for j, v in enumerate(value):
                _check_table(v, spec.table, source, f"{path}[{j}].")
        else:
            spec.check(value, lambda msg, path=path: _fail(source, path, msg))
    for key in table.required:
        if key not in data:
            raise ScenarioError(f"{source}: missing key '{prefix}{key}'")


def _cross_formation(data, source):
    chief, rec = data["chief"], data["reconfiguration"]
    a_m = float(chief["a_km"]) * 1e3
    rp = a_m * (1.0 - float(chief["e"]))
    if rp < R_EARTH:
        _fail(
            source,
            "chief.e",
            f"the perigee radius a (1 - e) = {rp / 1e3:.1f} km is inside the Earth "
            f"({R_EARTH / 1e3:.1f} km); raise chief.a_km or lower chief.e",
        )
    from ..relative.roe import SIN_I_MIN

    if abs(math.sin(math.radians(chief["i_deg"]))) < SIN_I_MIN:
        _fail(
            source,
            "chief.i_deg",
            f"{chief['i_deg']!r} deg is equatorial: the ROE of Eq. 4 of [CD18] are singular "
            "there (diy = dOmega sin i); use an inclined chief",
        )
    has_o, has_s = "window_orbits" in rec, "window_s" in rec
    if has_o + has_s + ("window_until_u_orbits" in rec) != 1:
        raise ScenarioError(
            f"{source}: key 'reconfiguration.window_orbits': give exactly one of "
            "'reconfiguration.window_orbits', 'reconfiguration.window_s' and "
            "'reconfiguration.window_until_u_orbits'"
        )
    if has_s:
        period = 2.0 * math.pi * math.sqrt(a_m**3 / MU_EARTH)
        if rec["window_s"] > MAX_WINDOW_ORBITS * period:
            _fail(
                source,
                "reconfiguration.window_s",
                f"{rec['window_s']:g} s is longer than {MAX_WINDOW_ORBITS} orbits "
                f"({MAX_WINDOW_ORBITS * period:.4g} s); "
                "the control layer is for short windows: "
                "split a long reconfiguration with the guidance layer",
            )
    for key in ("roe0_m", "roef_m"):
        big = [x for x in rec[key] if abs(x) > math.pi * a_m]
        if big:
            _fail(
                source,
                f"reconfiguration.{key}",
                f"{big[0]!r} m is more than pi times the chief's semi-major "
                "axis: not a relative orbit (a*ROE in metres)",
            )


def _cross_cluster(data, source):
    b = data["bounds"]
    if not b["D_min_m"] < b["D_max_m"]:
        _fail(
            source,
            "bounds.D_min_m",
            f"must be below bounds.D_max_m, got D_min_m = {b['D_min_m']!r} >= D_max_m = {b['D_max_m']!r}",
        )
    n = len(data["modules"])
    for key in ("dt_1k_s", "dOmega_1k_deg"):
        if len(data["relative"][key]) != n - 1:
            _fail(
                source,
                f"relative.{key}",
                f"must be a list of {n - 1} numbers (one per module k = 2..{n}), "
                f"got {len(data['relative'][key])}",
            )
    for j, m in enumerate(data["modules"]):
        rp = float(m["a_m"]) * (1.0 - float(m["e"]))
        if rp < R_EARTH:
            _fail(
                source,
                f"modules[{j}].e",
                f"the perigee radius a (1 - e) = {rp / 1e3:.1f} km is inside the Earth; raise a_m or lower e",
            )
    m = data["maneuver"]
    if "q_start" in m and m["q_start"] > m.get("q_final", 1e4):
        _fail(
            source,
            "maneuver.q_start",
            f"must not exceed maneuver.q_final, got {m['q_start']!r} > {m.get('q_final', 1e4)!r}",
        )
    cs = data.get("constraints", {})
    for c, key in (("track_a", "a_m"), ("track_e", "e"), ("track_i", "i_deg")):
        if cs.get(c, True) and key not in data.get("targets", {}):
            raise ScenarioError(
                f"{source}: missing key 'targets.{key}' (needed because constraints.{c} is true; "
                f"set constraints.{c} = false to drop it)"
            )
    days = data.get("coast", {}).get("days")
    if days is not None and days > _max_coast_days():
        _fail(
            source,
            "coast.days",
            f"must be at most {_max_coast_days():g} days, got {days!r} "
            "(see cluster.model.MAX_COAST_DAYS: the samples are held in memory)",
        )

"""Tests of the cluster scenario parser ([MMG14], Table 2 and Section VI)."""

import math

import numpy as np
import pytest

from relorb.cluster.scenario import parse_cluster_scenario
from relorb.errors import ScenarioError
from relorb.orbit.elements import state_cartesian_to_elements
from relorb.orbit.kepler import true_from_mean
from relorb.scenarios import scenario_path


def test_table2_true_anomaly_and_masses():
    scn = parse_cluster_scenario("mazal2014-establishment")
    p = scn.problem
    assert p.n_modules == 3 and p.t_f == 5800.0
    el = state_cartesian_to_elements(p.initial_states[0, :6])
    assert el[0] == pytest.approx(6982e3, rel=1e-12)
    f = true_from_mean(el[5], el[1])
    assert math.degrees(f) == pytest.approx(50.1, abs=1e-9)  # f is the TRUE anomaly
    assert math.degrees(el[5]) != pytest.approx(50.1, abs=0.1)  # ... not the mean anomaly
    np.testing.assert_allclose(p.initial_states[:, 6], 6.0)
    assert p.dt_1k == (0.1, 0.05)
    assert math.degrees(p.dOmega_1k[0]) == pytest.approx(-0.05)
    assert p.model.levels == pytest.approx((0.015, 0.015, 0.030))
    assert scn.d_min == 100.0 and scn.d_max == 250e3
    assert scn.tolerances["a"] == 20e3


def test_closed_loop_case_drops_eq18():
    scn = parse_cluster_scenario("mazal2014-closed-loop")
    cs = scn.problem.constraints
    assert not (cs.track_a or cs.track_e or cs.track_i) and cs.relative and cs.masses
    assert scn.problem.model.thrust_n == 0.080 and scn.problem.model.isp_s == 60.0
    np.testing.assert_allclose(scn.problem.initial_states[:, 6], 8.0)
    assert scn.problem.n_unknowns == 21


def test_errors_name_file_and_key(tmp_path):
    text = scenario_path("mazal2014-establishment").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("T_n_N = 0.015", 'T_n_N = "fast"'))
    with pytest.raises(ScenarioError, match=r"bad\.toml.*thruster\.T_n_N"):
        parse_cluster_scenario(bad)
    bad.write_text(text.replace("dt_1k_s = [0.1, 0.05]", "dt_1k_s = [0.1]"))
    with pytest.raises(ScenarioError, match=r"relative\.dt_1k_s"):
        parse_cluster_scenario(bad)
    bad.write_text(text.replace("e = 0.0025\ni_deg = 51.4667", "e = 1.5\ni_deg = 51.4667"))
    with pytest.raises(ScenarioError, match=r"modules\[1\]"):
        parse_cluster_scenario(bad)

"""Tests of relorb's mean -> osculating map that need no J2 formula to judge (issue 14).

Two kinds of judge, neither of which is a formula of the theory under test:

* Symmetry. For a mean orbit with e = 0 the argument of perigee is a label, not a physical
  quantity: only u = argp + M is. Any correct map must give the same osculating state whatever
  argp (at fixed u, a, i, raan). Likewise for i = 0 only the longitude of perigee raan + argp is
  physical (raan is a label), and for i = 180 deg only argp - raan. Orekit 13.1's
  BrouwerLyddanePropagator fails the e = 0 test by 3.5 to 25 km (docs/upstream/orekit-brouwer-lyddane.md).
* The true orbit. The osculating state a map produces is flown under J2 alone (relorb.dynamics.propagate,
  heyoka at tol 1e-14) for one anomalistic period T = 2 pi / (dM/dt); the one-orbit average of
  the true osculating eccentricity vector (e cos(raan + argp), e sin(raan + argp)) is compared with
  what the theory says it is. A first-order theory with a wrong first-order short-period term
  leaves an O(J2) residual there, which halves when J2 is halved (Orekit's: 1.6e-4 to 2.8e-3);
  a right one leaves O(J2^2), which falls by 4. The J2 scaling is the judge; the bounds are
  multiples of gamma2'^2 = (J2/2 (Re/a)^2 / eta^4)^2, measured as stated at each test.

Averages are rectangle-rule means over N equally spaced samples in [0, T): exact for the
harmonics of the orbital frequency below N, so the quadrature error is far below O(J2^2).

| symbol   | meaning                                                    | unit |
|----------|------------------------------------------------------------|------|
| gamma2'  | J2/2 (Re/a)^2 / (1 - e^2)^2, the size of the J2 corrections | -    |
| EPS      | float64 machine epsilon, 2.2e-16                           | -    |
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relorb.constants import J2, MU_EARTH, R_EARTH
from relorb.dynamics.forces import ForceModel
from relorb.dynamics.propagate import propagate
from relorb.errors import InvalidOrbitError
from relorb.orbit.elements import (
    state_cartesian_to_elements,
    state_elements_to_cartesian,
)
from relorb.orbit.mean_osc import mean_to_osculating
from relorb.orbit.secular import propagate_mean_j2, secular_rates_j2

EPS = float(np.finfo(float).eps)

#: samples per orbit for the averages (harmonics of the orbit frequency decay like e^k; e <= 0.8 here)
N_AVG = 128


def gamma2p(a, e, j2=J2):
    """gamma2' = J2/2 (Re/a)^2 / eta^4 (Schaub & Junkins Eq. F.3): the size of the first-order terms."""
    return 0.5 * j2 * (R_EARTH / a) ** 2 / (1.0 - e * e) ** 2


def states(elements):
    return state_elements_to_cartesian(mean_to_osculating(np.asarray(elements, dtype=float)))


# ---------------------------------------------------------------------------------------------
# symmetry: argp at e = 0, raan at i = 0 and i = 180 deg
#
# Tolerance: the states are built from angles of size up to ~4 pi with an absolute round-off of a
# few EPS each; the Kepler conversion turns an angle error into a position error |r| times it.
# Measured spread: <= 8 EPS a in position (1.2e-8 m at LEO), <= 3 EPS v in velocity. Bound 200 EPS a
# and 200 EPS v (3.1e-7 m, 3.4e-13 m/s at LEO): 25x the measured round-off, and 1e10 times below a
# first-order J2 dependence (gamma2' a ~ 3 km; Orekit 13.1's moves by 3.5 to 25 km).


def _spread(x):
    """Largest distance of the rows of x (n, 6) from the first row: (position m, velocity m/s)."""
    d = x - x[0]
    return np.max(np.linalg.norm(d[:, :3], axis=1)), np.max(np.linalg.norm(d[:, 3:], axis=1))


def _speed(a):
    return np.sqrt(MU_EARTH / a)


ARGPS = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)


@pytest.mark.parametrize(
    "a_km, i_deg, raan, u",
    [
        (6778.137, 51.6, 0.5, np.pi / 2),  # ISS-like, where Orekit 13.1 moves by 23 km
        (7078.137, 98.2, 4.0, 1.0),  # sun-synchronous (retrograde branch of the map)
        (7000.0, 10.0, 1.0, 2.0),  # near-equatorial
        (7000.0, 90.0, 0.3, 0.4),  # polar
        (26560.0, 55.0, 2.0, 5.0),  # MEO
        (7000.0, 0.0, 0.0, 1.0),  # equatorial and circular: only raan + argp + M is physical
    ],
)
def test_circular_mean_orbit_osculating_state_does_not_depend_on_argp(a_km, i_deg, raan, u):
    m = np.array([[a_km * 1e3, 0.0, np.radians(i_deg), raan, w, u - w] for w in ARGPS])
    x = states(m)
    dpos, dvel = _spread(x)
    assert dpos < 200 * EPS * m[0, 0], f"osculating position moves by {dpos:.3e} m as argp varies at e = 0"
    assert dvel < 200 * EPS * _speed(m[0, 0]), f"osculating velocity moves by {dvel:.3e} m/s"
    # not vacuous: the J2 correction itself is km, and a different u gives a different state
    plain = state_elements_to_cartesian(m[0])
    assert np.linalg.norm(x[0, :3] - plain[:3]) > 100.0
    other = states(m[0] + np.array([0, 0, 0, 0, 0, 1e-6]))
    assert np.linalg.norm(other[:3] - x[0, :3]) > 1e-7 * m[0, 0]


@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(6.8e6, 4.3e7),
    i=st.floats(0.0, np.pi),
    raan=st.floats(0.0, 2 * np.pi),
    u=st.floats(-2 * np.pi, 4 * np.pi),
    argps=st.lists(st.floats(-2 * np.pi, 4 * np.pi), min_size=2, max_size=6),
)
def test_circular_argp_invariance_any_orbit(a, i, raan, u, argps):
    """The same, for any circular orbit (e = 0 has no long-period terms, so even the critical
    inclination is admissible) and any argp, also outside [0, 2 pi)."""
    m = np.array([[a, 0.0, i, raan, w, u - w] for w in argps])
    dpos, dvel = _spread(states(m))
    assert dpos < 200 * EPS * a
    assert dvel < 200 * EPS * _speed(a)


RAANS = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)


@pytest.mark.parametrize("e", [0.0, 1e-3, 0.05, 0.3])
@pytest.mark.parametrize("retrograde", [False, True])
def test_equatorial_mean_orbit_osculating_state_does_not_depend_on_raan(e, retrograde):
    """i = 0: only the longitude of perigee raan + argp is physical; i = 180 deg: argp - raan.
    The map is defined there (Lyddane's form, F.18-F.22, and its mirrored retrograde form) and
    keeps i exactly: the osculating state must not depend on how the longitude is split."""
    a, M, lon = 10000e3, 0.3, 1.0  # perigee above the Earth at e = 0.3
    i = np.pi if retrograde else 0.0
    sgn = 1.0 if retrograde else -1.0  # argp = lon + sgn * raan keeps the physical longitude
    m = np.array([[a, e, i, r, lon + sgn * r, M] for r in RAANS])
    osc = mean_to_osculating(m)
    assert np.all(osc[:, 2] == i), osc[:, 2]  # an equatorial mean orbit stays equatorial
    dpos, dvel = _spread(state_elements_to_cartesian(osc))
    assert dpos < 200 * EPS * a, (
        f"position moves by {dpos:.3e} m as raan varies at i = {np.degrees(i):.0f} deg"
    )
    assert dvel < 200 * EPS * _speed(a), f"velocity moves by {dvel:.3e} m/s"


@pytest.mark.parametrize("retrograde", [False, True])
def test_map_is_continuous_into_the_equatorial_limit(retrograde):
    """The equatorial map is the limit of the inclined one: at i = delta (or 180 deg - delta) the state
    differs from the equatorial one by a displacement linear in delta, |dr| ~ a delta (out of plane),
    with no O(J2) jump. Ratio of the displacements for delta and delta / 10: 10 (measured 10.000)."""
    a, e, raan, lon, M = 7000e3, 0.01, 0.7, 1.0, 0.3
    sgn = 1.0 if retrograde else -1.0

    def x(delta):
        i = np.pi - delta if retrograde else delta
        return states([a, e, i, raan, lon + sgn * raan, M])

    d1 = np.linalg.norm(x(1e-6)[:3] - x(0.0)[:3])
    d2 = np.linalg.norm(x(1e-7)[:3] - x(0.0)[:3])
    assert d1 < 2.0 * a * 1e-6, f"{d1:.3e} m for delta = 1e-6 rad"
    assert abs(d1 / d2 - 10.0) < 0.01, d1 / d2


# ---------------------------------------------------------------------------------------------
# the true orbit: one-orbit average of the eccentricity vector


def _evec(el):
    el = np.atleast_2d(el)
    return np.stack([el[:, 1] * np.cos(el[:, 3] + el[:, 4]), el[:, 1] * np.sin(el[:, 3] + el[:, 4])], axis=-1)


_MODELS = {}


def _model(scale):
    """The point-mass + scale * J2 force model (one compiled heyoka integrator per scale, cached)."""
    if scale not in _MODELS:
        _MODELS[scale] = ForceModel(j2=scale * J2, name=f"j2x{scale}")
    return _MODELS[scale]


def orbit_average_residuals(m, scale=1.0):
    """Fly mean_to_osculating(m) under (scale * J2) for one anomalistic period T = 2 pi / (dM/dt)
    and return (true average - mean, true average - map average) of the e-vector, where

    * mean: the one-orbit average of the mean e-vector (the secular flow of m; it turns by
      d(raan + argp)/dt T ~ 1e-3 rad in an orbit, so it is averaged over the same samples);
    * map average: the one-orbit average of the map's own osculating e-vector along that flow,
      i.e. mean + the theory's long-period terms (O(J2 e), constant over an orbit to O(J2^2)).
    """
    j2 = scale * J2
    T = 2.0 * np.pi / secular_rates_j2(m, j2=j2)[5]
    t = np.arange(N_AVG) * T / N_AVG
    flow = propagate_mean_j2(m, t, j2=j2)
    x0 = state_elements_to_cartesian(mean_to_osculating(m, j2=j2))
    res = propagate(x0, np.append(t, T), force_model=_model(scale))
    assert res.success, res.message
    true_avg = _evec(state_cartesian_to_elements(res.states[:-1, 0])).mean(axis=0)
    return true_avg - _evec(flow).mean(axis=0), true_avg - _evec(mean_to_osculating(flow, j2=j2)).mean(axis=0)


def _ratio(m, which):
    r1 = orbit_average_residuals(m, 1.0)[which]
    r2 = orbit_average_residuals(m, 0.5)[which]
    return np.linalg.norm(r1), np.linalg.norm(r1) / np.linalg.norm(r2)


@pytest.mark.parametrize(
    "a_km, i_deg",
    [(6778.137, 51.6), (7078.137, 98.2), (7000.0, 10.0), (7000.0, 0.0), (7000.0, 150.0), (26560.0, 55.0)],
)
def test_circular_orbit_average_eccentricity_vector_is_zero_to_second_order(a_km, i_deg):
    """e = 0: a Lyddane-type theory has no long-period terms, so the one-orbit average of the true
    osculating e-vector must equal the mean one (zero) up to O(J2^2). Measured: 2.8e-9 (MEO) to
    1.8e-6 (i = 0, 7000 km), i.e. 2.8 to 9.0 gamma2'^2, falling by 3.99-4.01 when J2 is halved
    (Orekit 13.1: 3.3e-4 at the ISS orbit, halving with J2). Bounds: ratio in [3.5, 4.5] (a
    first-order error gives 2), |residual| < 30 gamma2'^2 (3x the largest measured)."""
    m = np.array([a_km * 1e3, 0.0, np.radians(i_deg), 0.5, 0.0, 1.0])
    r, ratio = _ratio(m, 0)
    assert 3.5 < ratio < 4.5, f"residual {r:.3e} falls by {ratio:.3f} when J2 is halved (4 expected)"
    assert r < 30.0 * gamma2p(m[0], 0.0) ** 2, f"{r:.3e} = {r / gamma2p(m[0], 0.0) ** 2:.1f} gamma2'^2"


# The orbits of the Orekit comparison (tests/test_against_orekit.py) and of the upstream report.
REPORT_ORBITS = {
    "circ": [6778137.0, 0.0, np.radians(51.6), 0.5, 0.0, 1.57],
    "iss": [6778137.0, 0.0005, np.radians(51.6), 0.5, 1.0, 2.0],
    "sso": [7078137.0, 0.001, np.radians(98.2), 4.0, 1.5, 0.3],
    "low_i": [7000000.0, 0.01, np.radians(10.0), 1.0, 3.0, 5.0],
    "iss_e01": [6778137.0, 0.01, np.radians(51.6), 0.5, 1.0, 2.0],
    "ecc": [8378137.0, 0.05, np.radians(28.5), 1.0, 3.0, 5.0],
    "e03": [12000000.0, 0.3, np.radians(40.0), 1.0, 3.0, 5.0],
}


@pytest.mark.parametrize("name", sorted(REPORT_ORBITS))
def test_orbit_average_eccentricity_vector_matches_the_mean_one(name):
    """The one-orbit average of the true osculating e-vector against the mean e-vector. Measured
    |average - mean| (J2, then J2/2): circ 9.5e-7 / 2.4e-7, iss 8.1e-8 / 2.3e-8, sso 8.5e-7 / 2.6e-7,
    low_i 2.0e-6 / 5.0e-7, iss_e01 2.8e-6 / 1.4e-6, ecc 3.2e-6 / 1.5e-6, e03 1.9e-5 / 9.4e-6; Orekit
    13.1's map on the same orbits: 1.8e-4 .. 2.8e-3, halving with J2. What is left for ours is the
    theory's long-period terms (O(J2 e): it halves with J2 when e >~ 0.01) plus O(J2^2): so
    |average - mean| < gamma2' (e + 30 gamma2') (e03: 0.35 of it; a wrong short-period term gives
    ~gamma2' at any e), and once the long-period terms are included (the map's own average along
    the mean flow) the residual is O(J2^2): it falls by 4 (3.98 to 4.05 measured over 400 random
    orbits) and stays below 500 gamma2'^2 (max measured 210, at e = 0.72)."""
    m = np.array(REPORT_ORBITS[name])
    g = gamma2p(m[0], m[1])
    to_mean = orbit_average_residuals(m)[0]
    assert np.linalg.norm(to_mean) < g * (m[1] + 30.0 * g), (
        f"|average - mean| = {np.linalg.norm(to_mean):.3e}"
    )
    r, ratio = _ratio(m, 1)
    assert 3.5 < ratio < 4.5, (
        f"|average - map average| {r:.3e} falls by {ratio:.3f} when J2 is halved (4 expected)"
    )
    assert r < 500.0 * g**2


ECC = st.one_of(st.just(0.0), st.floats(0.0, 0.02), st.floats(0.0, 0.8))
INCL = st.one_of(
    st.floats(0.0, np.radians(55.0)),
    st.floats(np.radians(72.0), np.radians(108.0)),
    # not exactly i = 180 deg: there the elements' convention (raan = 0 when equatorial, argp measured
    # about h = -z) makes this test's e-vector e (cos, sin)(raan + argp) jump from the mean input's (the
    # combination defined at i = pi is raan - argp), so the metric, not the map, breaks: hypothesis found
    # i = pi, e = 0.0156 (ratio 1.0); at i = 179.99 deg the same orbit gives 3.98 and 17 gamma2'^2.
    st.floats(np.radians(125.0), np.radians(179.99)),
)
ANGLE = st.floats(0.0, 2 * np.pi)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(6.8e6, 4.3e7), e=ECC, i=INCL, raan=ANGLE, argp=ANGLE, M=ANGLE)
def test_orbit_average_is_second_order_for_any_orbit(a, e, i, raan, argp, M):
    """Any orbit away from the critical inclination, perigee above 6600 km: the true one-orbit average
    of the e-vector equals the map's own average to O(J2^2): halving J2 divides it by 4 (bounds as in
    the previous test; 25 examples take ~1 s once the two integrators are compiled, ~1 s)."""
    e = min(e, 1.0 - 6.6e6 / a)
    m = np.array([a, e, i, raan, argp, M])
    g = gamma2p(a, e)
    r, ratio = _ratio(m, 1)
    assert 3.5 < ratio < 4.5, f"{m}: residual {r:.3e} falls by {ratio:.3f} when J2 is halved"
    assert r < 500.0 * g**2, f"{m}: {r:.3e} = {r / g**2:.0f} gamma2'^2"


def test_critical_inclination_is_refused_not_averaged():
    """Where the map refuses an orbit (e > 0 at the critical inclination), the average check has
    nothing to judge: the refusal is relorb's own error type with a message saying what to do."""
    m = np.array([7000e3, 0.01, np.arccos(np.sqrt(0.2)), 0.5, 1.0, 2.0])
    with pytest.raises(InvalidOrbitError, match="critical inclination"):
        orbit_average_residuals(m)

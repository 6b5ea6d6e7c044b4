"""Theorem 1 of [MMG14] (Section V): the terminal states of Eq. 19 give a_k(t_f) > a_1(t_f).

What the numbers say (``tests/cluster/test_theory.py``):

* **Eq. 51 is incomplete.** It inserts the second-order expansions of |v_k| and |r_k| (Eqs. 48,
  50, correct) into the *first-order* energy differential Eq. 45, but dv and dr are O(Delta t), so
  the second-order terms of the energy, ``dv^2 / 2 - mu dr^2 / r^3``, are of the same order
  Delta t^2 as the result and must be kept. With them

      mu / (2 a^2) da = mu v^2 Delta t^2 / (2 r^3) (sin^2 vs - 2 cos^2 vs)        (corrected 51)

  where vs is the flight-direction angle (angle between r_1 and v_1). Example (a = 8000 km,
  e = 0.6, cos f = -e, Delta t = 1 s): exact a_k - a_1 = -0.496 m, corrected Eq. 51 -0.498 m,
  printed Eq. 51 +1.744 m (wrong sign).
* **Hence the eccentricity bound changes**: cos^2 vs = e^2 sin^2 f / (1 + 2 e cos f + e^2) has
  its maximum e^2 (at cos f = -e), so da > 0 for every true anomaly iff e < 1/sqrt(3) = 0.5774,
  not e < sqrt(2 sqrt(3) - 3) = 0.6812 as stated. (The theorem's statement also misprints the
  bound as sqrt(2 sqrt 3) - 3, which is negative.) For the orbits of the paper (e < 0.1) the
  conclusion a_k(t_f) > a_1(t_f) stands.
* Eq. 59 has a spurious ``- e_1^2``: expanding xi = beta (1 + 2 e cos f + e^2) with Eq. 57 gives
  ``xi = -1 - 3 e cos f - 3 e^2 cos^2 f - e^3 cos f``; Eq. 63 (the maximum of xi) is consistent
  with this corrected form, not with the printed Eq. 59.

Units: SI (m, m/s, s).
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import MU_EARTH
from .hamiltonian import relative_target, semi_major_axis

#: Eccentricity below which Theorem 1 holds at every true anomaly (corrected; the paper's 0.68125).
THEOREM1_E_MAX = 1.0 / math.sqrt(3.0)
THEOREM1_E_MAX_PAPER = math.sqrt(2.0 * math.sqrt(3.0) - 3.0)


def theorem1_da(r1, v1, dt, mu=MU_EARTH):
    """a_k(t_f) - a_1(t_f) for the Eq. 19 state of module k built from module 1's (r1, v1) with
    shift ``dt`` [s] (the RAAN rotation does not change a). Returns ``(exact, eq51_paper,
    eq51_corrected)`` in m."""
    r1 = np.asarray(r1, dtype=float)
    v1 = np.asarray(v1, dtype=float)
    rt, vt = relative_target(r1, v1, dt, 1.0, 0.0, mu)
    a1 = float(semi_major_axis(r1, v1, mu))
    exact = float(semi_major_axis(np.array(rt), np.array(vt), mu)) - a1
    r = float(np.linalg.norm(r1))
    v = float(np.linalg.norm(v1))
    c = float(np.dot(r1, v1)) / (r * v)
    s2 = 1.0 - c * c
    k = 2.0 * a1 * a1 / mu
    paper = -k * mu * dt * dt / (2.0 * r**4) * (mu * c * c - v * v * r * s2)
    corrected = k * mu * v * v * dt * dt / (2.0 * r**3) * (s2 - 2.0 * c * c)
    return exact, paper, corrected


def xi_corrected(e, cos_f):
    """Corrected Eq. 59: xi = beta (1 + 2 e cos f + e^2) = -1 - 3 e cos f - 3 e^2 cos^2 f - e^3 cos f."""
    return -1.0 - 3.0 * e * cos_f - 3.0 * e * e * cos_f * cos_f - e**3 * cos_f


def xi_paper(e, cos_f):
    """Eq. 59 as printed (with the extra -e^2)."""
    return xi_corrected(e, cos_f) - e * e


def beta(e, cos_f):
    """Eq. 57: beta = e^2 sin^2 f / (1 + 2 e cos f + e^2) - 1 - e cos f."""
    return e * e * (1.0 - cos_f * cos_f) / (1.0 + 2.0 * e * cos_f + e * e) - 1.0 - e * cos_f

"""Design model of [MMG14] (Mazal, Mingotti & Gurfil): thrusters, dual-engine form, Eq. 15.

Each module ``k`` of the cluster carries the state ``y_k = [x, y, z, vx, vy, vz, m]`` (Eq. 16) in
ECI and obeys the *design model* (Eq. 15)::

    r'  = v                                                           (15a)
    v'  = a_kepler + a_J2 - rho |v| S Cd / (2 m) v + T / m            (15b)
    m'  = -sigma C / (Isp g0) - gamma D / (Isp g0)                    (15c)

with the thrust of the fictitious engine E1 (Eq. 14) ``T = sigma T_k [cos a cos d, sin a cos d, sin d]``
and the mass disposal of the fictitious engine E2. ``T_k, C_k, D_k`` depend on the thruster mode
(Table 1), in multiples of the nominal thrust ``T_n`` of one thruster.

The gravity terms come from :mod:`relorb.dynamics.forces` (single source of truth; Eq. 15b's J2 term
was checked there term by term against ``-3/2 J2 mu Re^2 / r^5 [x(1-5z^2/r^2), y(...), z(3-5z^2/r^2)]``,
which is the same expression). The drag term is ``forces.constant_density_drag`` with
``omega = 0`` by default, which is Eq. 15b as printed (drag along the inertial velocity); a
co-rotating atmosphere is available by setting ``omega = OMEGA_EARTH``.

Units (SI unless a :class:`Scaling` is applied):

| quantity          | symbol     | unit    |
|-------------------|------------|---------|
| position          | r          | m       |
| velocity          | v          | m/s     |
| mass              | m          | kg      |
| thrust, C_k, D_k  | T, C, D    | N       |
| specific impulse  | Isp        | s       |
| density           | rho        | kg/m^3  |
| area              | S          | m^2     |
| time              | t          | s       |
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..constants import G0, J2, MU_EARTH, R_EARTH
from ..dynamics.forces import constant_density_drag, j2_acceleration
from ..errors import InvalidInputError

#: Most samples a coast keeps in memory: the grid states (6 N floats per sample), the N(N-1)/2 distances
#: and module 1's a, e, i, about 0.2 kB per sample for N = 3. 1.6 million samples (~0.35 GB) cover
#: the 3-year mission of [MMG14] at the default 60 s sampling.
MAX_COAST_SAMPLES = 1_600_000
#: The longest coast at the default 60 s sampling (1111 days, just over [MMG14]'s 3-year mission).
MAX_COAST_DAYS = MAX_COAST_SAMPLES * 60.0 / 86400.0

#: Table 1 of [MMG14]: (T_k, C_k, D_k) as multiples of T_n for each thruster mode.
MODES = {
    "I": (math.sqrt(2.0), 2.0, 0.0),  # one thruster of each pair, orthogonal pairs
    "II": (0.0, 0.0, 2.0),  # both thrusters of one pair: disposal only
    "III": (0.0, 0.0, 4.0),  # both thrusters of both pairs: disposal only
    "IV": (1.0, 1.0, 2.0),  # one thruster of one pair and/or both of the other (default)
    "V": (1.0, 1.0, 0.0),  # one thruster of one pair, no disposal
}

#: Eq. 10: thrust directions of the four thrusters in the body frame.
THRUSTER_DIRECTIONS_BODY = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])


def thruster_levels(mode: str, thrust_n: float):
    """Table 1 of [MMG14]: ``(T_k, C_k, D_k)`` in N for thruster ``mode`` (I..V) and nominal thrust
    ``thrust_n`` [N] of a single thruster. ``T_k`` is the effective thrust of engine E1, ``C_k``
    its propellant flow times Isp g0, ``D_k`` the disposal flow of E2 times Isp g0."""
    key = str(mode).upper()
    if key not in MODES:
        raise InvalidInputError(
            f"unknown thruster mode {mode!r}; choose one of {', '.join(MODES)} (Table 1 of [MMG14])"
        )
    if not (thrust_n > 0 and math.isfinite(thrust_n)):
        raise InvalidInputError(
            f"nominal thrust T_n must be a positive finite number of newtons, got {thrust_n}"
        )
    t, c, d = MODES[key]
    return t * thrust_n, c * thrust_n, d * thrust_n


def body_thrust(kappa, thrust_n):
    """Eq. 11: thrust in the body frame [N] for on/off flags ``kappa`` (4 entries in {0, 1})."""
    k = np.asarray(kappa, dtype=float)
    return thrust_n * np.array([k[0] - k[1], k[2] - k[3], 0.0])


def body_mass_flow(kappa, thrust_n, isp_s):
    """Eq. 12: mass flow [kg/s] of the physical four-thruster array."""
    return -thrust_n / (isp_s * G0) * float(np.sum(kappa))


def dual_engine_mass_flow(sigma, gamma, c_k, d_k, isp_s):
    """Eq. 13 (= 15c): mass flow [kg/s] of the dual-engine form, throttle ``sigma``, disposal ``gamma``."""
    return -(sigma * c_k + gamma * d_k) / (isp_s * G0)


def thrust_vector(sigma, t_k, alpha, delta):
    """Eq. 14: ECI thrust [N] of engine E1 from throttle ``sigma``, level ``t_k`` [N], right ascension
    ``alpha`` and declination ``delta`` [rad]. Broadcasts; returns shape (..., 3)."""
    s = np.asarray(sigma, dtype=float) * t_k
    ca, sa, cd, sd = np.cos(alpha), np.sin(alpha), np.cos(delta), np.sin(delta)
    return np.stack([s * ca * cd, s * sa * cd, s * sd], axis=-1)


def dual_engine_to_thrusters(sigma_on: bool, gamma_on: bool, thrust_body_dir, mode="IV"):
    """Map a dual-engine command to the physical thrusters (Eq. 11 flags) for Mode IV/V/I.

    ``thrust_body_dir`` is the E1 direction in the body frame, which the attitude control aligns
    with a thruster axis (+x for modes IV and V). Returns the four ``kappa`` flags. Mode IV fires
    thruster 1 for thrust and the pair (3, 4) for disposal (no net force, Eq. 11)."""
    key = str(mode).upper()
    kappa = [0, 0, 0, 0]
    if key in ("IV", "V"):
        if sigma_on:
            kappa[0] = 1
        if gamma_on and key == "IV":
            kappa[2] = kappa[3] = 1
    elif key == "I":
        if sigma_on:
            kappa[0] = kappa[2] = 1
    elif key == "II":
        if gamma_on:
            kappa[0] = kappa[1] = 1
    elif key == "III":
        if gamma_on:
            kappa = [1, 1, 1, 1]
    else:
        raise InvalidInputError(f"unknown thruster mode {mode!r}")
    return kappa


@dataclass(frozen=True)
class DesignModel:
    """Parameters of the design model (Eq. 15) and of the thrusters (Table 1) shared by all modules.

    | field     | meaning                                       | unit     |
    |-----------|-----------------------------------------------|----------|
    | thrust_n  | nominal thrust of one thruster T_n            | N        |
    | isp_s     | specific impulse                              | s        |
    | mode      | thruster mode of Table 1 (I..V), IV default   |          |
    | cd        | drag coefficient C_D (equal for all modules)  | -        |
    | area      | cross-section S (equal for all modules)       | m^2      |
    | rho       | constant density of the design model          | kg/m^3   |
    | mu, re, j2| gravity of Eq. 15b                            | SI       |
    | omega     | atmosphere rotation rate (0: Eq. 15b as printed) | rad/s |
    """

    thrust_n: float
    isp_s: float
    mode: str = "IV"
    cd: float = 2.2
    area: float = 0.11
    rho: float = 0.0
    mu: float = MU_EARTH
    re: float = R_EARTH
    j2: float = J2
    omega: float = 0.0

    def __post_init__(self):
        thruster_levels(self.mode, self.thrust_n)  # validates mode and T_n
        for name in ("isp_s", "cd", "area", "rho", "mu", "re", "j2", "omega"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InvalidInputError(f"DesignModel.{name} must be a finite number, got {v!r}")
        if self.isp_s <= 0:
            raise InvalidInputError(f"DesignModel.isp_s must be > 0 s, got {self.isp_s}")
        if self.cd < 0 or self.area < 0 or self.rho < 0:
            raise InvalidInputError("DesignModel: cd, area and rho must be >= 0")
        object.__setattr__(self, "mode", str(self.mode).upper())

    @property
    def levels(self):
        """``(T_k, C_k, D_k)`` in N (Table 1)."""
        return thruster_levels(self.mode, self.thrust_n)

    @property
    def exhaust_velocity(self):
        """``Isp g0`` [m/s]."""
        return self.isp_s * G0

    def with_(self, **changes):
        return replace(self, **changes)


@dataclass(frozen=True)
class Scaling:
    """Canonical units used inside the solver: length L, time sqrt(L^3/mu), mass M.

    Derived: velocity L/T, force M L / T^2. The costates scale with the cost (force x time).
    """

    length: float
    mass: float
    mu: float = MU_EARTH

    @property
    def time(self):
        return math.sqrt(self.length**3 / self.mu)

    @property
    def velocity(self):
        return self.length / self.time

    @property
    def force(self):
        return self.mass * self.length / self.time**2

    @property
    def density(self):
        return self.mass / self.length**3

    def state_to_nd(self, y):
        """[r (m), v (m/s), m (kg)] -> canonical, shape (..., 7)."""
        y = np.array(y, dtype=float)
        y[..., :3] /= self.length
        y[..., 3:6] /= self.velocity
        y[..., 6] /= self.mass
        return y

    def state_to_si(self, y):
        y = np.array(y, dtype=float)
        y[..., :3] *= self.length
        y[..., 3:6] *= self.velocity
        y[..., 6] *= self.mass
        return y

    def costate_to_si(self, lam):
        """Canonical costates -> SI: lambda_r [N s/m], lambda_v [N s/(m/s) = kg], lambda_m [N s/kg = m/s]."""
        lam = np.array(lam, dtype=float)
        j = self.force * self.time  # unit of the cost [N s]
        lam[..., :3] *= j / self.length
        lam[..., 3:6] *= j / self.velocity
        lam[..., 6] *= j / self.mass
        return lam

    def costate_to_nd(self, lam):
        lam = np.array(lam, dtype=float)
        j = self.force * self.time
        lam[..., :3] /= j / self.length
        lam[..., 3:6] /= j / self.velocity
        lam[..., 6] /= j / self.mass
        return lam


def design_acceleration(x, y, z, vx, vy, vz, m, tx, ty, tz, *, mu, re, j2, rho_cd_area, omega=0.0):
    """Eq. 15b: acceleration of one module [m/s^2 or canonical]. ``(tx, ty, tz)`` is the thrust
    vector T_k (Eq. 14), ``rho_cd_area`` the product rho Cd S. Plain arithmetic: works on numpy
    arrays and heyoka expressions (gravity and drag from :mod:`relorb.dynamics.forces`)."""
    gx, gy, gz = j2_acceleration(x, y, z, mu, re, j2)
    dx, dy, dz = constant_density_drag(x, y, z, vx, vy, vz, rho_cd_area, 1.0, 1.0, m, omega)
    return (gx + dx + tx / m, gy + dy + ty / m, gz + dz + tz / m)


def design_rhs(state, sigma, gamma, alpha, delta, model: DesignModel):
    """Eq. 15 in SI for one module: ``state = [r, v, m]`` (7,), controls sigma, gamma in [0, 1] and
    steering angles alpha, delta [rad] (Eq. 14). Returns d(state)/dt (7,)."""
    s = np.asarray(state, dtype=float)
    t_k, c_k, d_k = model.levels
    thrust = thrust_vector(sigma, t_k, alpha, delta)
    ax, ay, az = design_acceleration(
        *s[:7],
        *thrust,
        mu=model.mu,
        re=model.re,
        j2=model.j2,
        rho_cd_area=model.rho * model.cd * model.area,
        omega=model.omega,
    )
    mdot = dual_engine_mass_flow(sigma, gamma, c_k, d_k, model.isp_s)
    return np.array([s[3], s[4], s[5], ax, ay, az, mdot])

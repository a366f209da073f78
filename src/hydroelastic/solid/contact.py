"""Contact of SPH particles with walls and with the particles of other bodies: a normal penalty with damping
and Coulomb friction (docs/method.md section 4).

Each particle a of spacing s_a is a small block of material whose surface lies s_a / 2 from its
centre. It touches a wall (a plane, unit normal n into the domain, signed distance d_a of its
centre) when d_a < s_a / 2, and a particle b of another body when |x_ab| < (s_a + s_b) / 2. The
overlap delta (m) is the amount by which those surfaces interpenetrate. The normal force is a
spring-dashpot acting in compression only,

    f_n = max(0, k delta - c v_n),   v_n the approach speed (m/s),

with the spring the stiffness of the material between the particle's centre and its surface:
half a column of cross-section V_a / s_a and length s_a / 2 of the contact modulus E_c (Pa),
k_a = 2 E_c V_a / s_a^2 (N/m; per metre of depth in 2D) against a rigid wall, and the two half
columns in series, k_ab = k_a k_b / (k_a + k_b), between particles. With E_c the body's Young's
modulus, the contact is as stiff as the body itself: its frequency sqrt(k_a / m_a) = sqrt(2) c_E / s_a
(c_E = sqrt(E / rho)) times the SPH sub-step cfl h / c_p (c_p >= c_E) stays below 1 at the default
cfl 0.5, inside the kick-drift-kick stability limit 2, so the contact is stable at the solid's own
sub-step. A linear spring integrated by kick-drift-kick is symplectic: on its own it neither gains nor
loses energy (the energy error is bounded, not growing). The dashpot c = 2 zeta sqrt(k m) (m the
particle's mass, or the pair's reduced mass) gives one particle's contact the coefficient of
restitution e (:func:`damping_ratio`, for a force that never pulls); e = 1 is no damping.

Friction is Coulomb's, f_t = -min(mu f_n, c_t |v_t|) v_t / |v_t| along the tangential slip velocity
v_t. Below the Coulomb limit the force is the damping c_t = m / (2 dt) that removes half the slip
in each sub-step dt (the stick branch, so a body held by friction stays put to within g dt of creep
speed rather than sliding); at the limit it is the kinetic friction mu f_n. Both branches oppose the
slip: friction never adds energy.

The kernels here add the forces (N) of every contact to an array; :class:`WallContact` holds one
body's walls and law, and :func:`pair_forces` the contact between two bodies' particles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..backend import FLOAT, plane_kernel, serial_kernel

#: sub-steps per period 2 pi / omega of the stiffest contact while a body may touch something. Kick-drift-kick
#: is stable up to omega dt = 2 (3 steps a period), but a penalty force switches on and off between steps,
#: and the energy that kink leaves is not bounded by the scheme's symplecticity: measured on one particle
#: thrown at a wall with no damping, it rebounds 1-11 % faster than it came at 6-10 steps a period (omega dt
#: 0.6-1, the SPH solid's own sub-step), 0.2 % at 20, 0.06 % at 30 (tests/test_contact.py). 20 is the DEM
#: rule of thumb too (a tenth to a fiftieth of the contact time)
CONTACT_STEPS = 20
#: m/s, the contact wave speed c_c = sqrt(E_c / rho) a rigid body's contact modulus defaults to. A rigid body
#: has no stiffness of its own; its penalty only has to keep the overlap small: each particle's spring carries
#: the whole body (WallContact), so a landing at up to 5 m/s overlaps by at most 0.1 spacing. Stiffer costs
#: sub-steps in proportion while the body touches (a 2D box resting on 16 particles: about 100 per 1 ms step)
RIGID_CONTACT_SPEED = 50.0
#: a body's restitution unless its case says otherwise: a particle's contact that loses three quarters of its
#: approach energy lets a rigid body dropped on the floor come to rest; an elastic body's own rebound hardly
#: depends on it (its vibration, not the dashpot, takes the energy: docs/notes/contact.md)
DEFAULT_RESTITUTION = 0.5


def restitution_of(zeta: float) -> float:
    """The coefficient of restitution of one contact whose dashpot has damping ratio zeta (closed form).

    The normal force acts in compression only, so the contact ends not where the overlap returns to
    zero but where k delta - c v_n does, when the damped oscillation's acceleration first vanishes:
    with x = e^(-zeta t) sin(b t) / b (omega = 1, b = sqrt(1 - zeta^2)) at b t* = atan2(2 zeta b,
    zeta^2 - b^2), e = |x'(t*)|. It is above the familiar exp(-pi zeta / b) of a dashpot that may pull,
    and reaches exp(-2) at critical damping.
    """
    z = float(zeta)
    if z < 1.0:
        b = math.sqrt(1.0 - z * z)
        theta = math.atan2(2.0 * z * b, z * z - b * b)
        return math.exp(-z * theta / b) * abs(b * math.cos(theta) - z * math.sin(theta)) / b
    z = max(z, 1.0 + 1e-9)
    root = math.sqrt(z * z - 1.0)
    r1, r2 = -z + root, -z - root
    t = math.log(r2 * r2 / (r1 * r1)) / (r1 - r2)
    return abs(r1 * math.exp(r1 * t) - r2 * math.exp(r2 * t)) / (r1 - r2)


#: the least restitution a contact may be given: exp(-2), at critical damping. A dashpot beyond it would
#: need c dt / m = 2 zeta omega dt < 2 with zeta > 1, which the sub-steps (omega dt up to 1) do not give
MIN_RESTITUTION = math.exp(-2.0)


def damping_ratio(restitution: float) -> float:
    """zeta of the compression-only spring-dashpot whose single contact rebounds with coefficient e (1: zeta = 0).

    The inverse of :func:`restitution_of` (monotonic in zeta), by bisection to 1e-12.
    """
    e = float(restitution)
    if not MIN_RESTITUTION <= e <= 1.0:
        raise ValueError(f"restitution must lie in [{MIN_RESTITUTION:.4f}, 1] (exp(-2): critical damping), not {e}")
    if e == 1.0:
        return 0.0
    low, high = 0.0, 1.0
    while high - low > 1e-12:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if restitution_of(mid) > e else (low, mid)
    return 0.5 * (low + high)


@dataclass(frozen=True)
class ContactLaw:
    """A body's contact: modulus E_c (Pa), Coulomb friction coefficient mu, restitution e of one particle's contact."""

    modulus: float
    friction: float = 0.0
    restitution: float = DEFAULT_RESTITUTION

    def __post_init__(self):
        if not self.modulus > 0.0:
            raise ValueError(f"contact modulus must be positive, not {self.modulus}")
        if self.friction < 0.0:
            raise ValueError(f"friction must not be negative, not {self.friction}")
        damping_ratio(self.restitution)

    @property
    def damping_ratio(self) -> float:
        """zeta of the dashpot (dimensionless)."""
        return damping_ratio(self.restitution)


def combined(a: ContactLaw, b: ContactLaw) -> tuple[float, float]:
    """(mu, zeta) of a contact between two bodies: the smaller friction and the larger damping of the two."""
    return min(a.friction, b.friction), max(a.damping_ratio, b.damping_ratio)


@dataclass(frozen=True)
class Wall:
    """A plane wall: unit normal (d,) pointing into the domain and its position n . x = offset (m)."""

    normal: np.ndarray
    offset: float
    name: str = ""


def box_walls(lower, upper, faces=None) -> list[Wall]:
    """The walls of the box [lower, upper] (m), those of ``faces`` only (names like 'x_low'; None: all)."""
    lower, upper = np.asarray(lower, dtype=FLOAT), np.asarray(upper, dtype=FLOAT)
    d = len(lower)
    walls = []
    for k in range(d):
        for side, sign, at in (("low", 1.0, lower[k]), ("high", -1.0, upper[k])):
            name = f"{'xyz'[k]}_{side}"
            if faces is None or name in faces:
                n = np.zeros(d, dtype=FLOAT)
                n[k] = sign
                walls.append(Wall(n, float(sign * at), name))
    return walls


def particle_stiffness(modulus: float, volumes: np.ndarray, spacing: float) -> np.ndarray:
    """k_a = 2 E_c V_a / s^2 (N/m, per metre of depth in 2D): half a column of the particle against a rigid wall."""
    return 2.0 * float(modulus) * np.asarray(volumes, dtype=FLOAT) / spacing ** 2


@plane_kernel
def _overlap(x, a, normals, offsets, w, radius):
    # how far (m) particle a's surface (radius from its centre) lies past wall w: > 0 when touching
    dist = -offsets[w]
    for i in range(x.shape[1]):
        dist += normals[w, i] * x[a, i]
    return radius - dist


@serial_kernel
def _wall_forces(x, v, radius, k, c, ct, mu, normals, offsets, out, overlap):
    # adds each wall's contact force to out (N); overlap[a]: the particle's largest overlap (m)
    n, d = x.shape
    for a in range(n):
        for w in range(normals.shape[0]):
            delta = _overlap(x, a, normals, offsets, w, radius)
            if delta <= 0.0:
                continue
            if delta > overlap[a]:
                overlap[a] = delta
            vn = 0.0
            for i in range(d):
                vn += normals[w, i] * v[a, i]
            fn = k[a] * delta - c[a] * vn
            if fn <= 0.0:
                continue
            for i in range(d):
                out[a, i] += fn * normals[w, i]
            if mu > 0.0:
                vt2 = 0.0
                for i in range(d):
                    vt = v[a, i] - vn * normals[w, i]
                    vt2 += vt * vt
                if vt2 > 0.0:
                    speed = math.sqrt(vt2)
                    ft = min(mu * fn, ct[a] * speed)
                    for i in range(d):
                        out[a, i] -= ft * (v[a, i] - vn * normals[w, i]) / speed


@serial_kernel
def _wall_energy(x, radius, k, normals, offsets):
    # the springs' potential energy sum k delta^2 / 2 (J, J/m in 2D)
    total = 0.0
    for a in range(x.shape[0]):
        for w in range(normals.shape[0]):
            delta = _overlap(x, a, normals, offsets, w, radius)
            if delta > 0.0:
                total += 0.5 * k[a] * delta * delta
    return total


class WallContact:
    """The walls one body's particles touch, with its contact law: forces (N) at each state.

    ``mass`` (N,) kg and ``volumes`` (N,) m^d of the particles (their initial volumes: the spring is
    the material's), ``spacing`` s (m). ``rigid``: the particles belong to one rigid body, which has
    no stiffness of its own to lend its contact: each particle's spring then carries the whole body,
    k = E_c V / s^2 (V the body's volume), so that a landing at speed v overlaps by at most
    v / c_c spacings (c_c = sqrt(E_c / rho)) however few particles touch, and the dashpot and the
    stick damping act on the body's mass shared by its touching particles, so that the body as a
    whole rebounds with the law's restitution.
    """

    def __init__(self, walls: list[Wall], law: ContactLaw, mass: np.ndarray, volumes: np.ndarray, spacing: float,
                 rigid: bool = False):
        self.walls = list(walls)
        self.law = law
        self.radius = 0.5 * float(spacing)
        d = np.asarray(walls[0].normal).shape[0] if walls else 0
        self.normals = np.array([w.normal for w in walls], dtype=FLOAT).reshape(len(walls), d)
        self.offsets = np.array([w.offset for w in walls], dtype=FLOAT)
        self.mass = np.asarray(mass, dtype=FLOAT)
        self.body_mass = float(np.sum(self.mass)) if rigid else None
        if rigid:
            self.stiffness = np.full(len(self.mass), float(law.modulus) * float(np.sum(volumes)) / spacing ** 2)
        else:
            self.stiffness = particle_stiffness(law.modulus, volumes, spacing)
        self.damping = 2.0 * law.damping_ratio * np.sqrt(self.stiffness * self.mass)
        #: (N,) m: each particle's largest overlap with a wall at the last evaluation (0: not touching)
        self.overlap = np.zeros(len(self.mass), dtype=FLOAT)
        #: m: the largest overlap of any evaluation so far
        self.largest = 0.0

    def distances(self, positions: np.ndarray) -> np.ndarray:
        """(N,) m: each particle's surface distance from its nearest wall (negative: overlapping)."""
        if not self.walls:
            return np.full(len(positions), np.inf)
        return np.min(positions @ self.normals.T - self.offsets, axis=1) - self.radius

    def add_forces(self, positions: np.ndarray, velocities: np.ndarray, dt: float, out: np.ndarray) -> None:
        """Add the walls' contact forces (N) at ``positions``, ``velocities`` to ``out``; dt (s) the sub-step."""
        self.overlap[:] = 0.0
        if not self.walls:
            return
        mass, damping = self.mass, self.damping
        if self.body_mass is not None:
            # a rigid body: M / (particles touching) per particle (on the particles' own mass, a body
            # landing flat on L layers would see its damping ratio fall as 1 / sqrt(L))
            touching = int(np.count_nonzero(self.distances(positions) < 0.0))
            if touching == 0:
                return
            mass = np.full_like(self.mass, self.body_mass / touching)
            damping = 2.0 * self.law.damping_ratio * np.sqrt(self.stiffness * mass)
        stick = mass / (2.0 * dt) if dt > 0.0 else np.zeros_like(mass)
        _wall_forces(positions, velocities, self.radius, self.stiffness, damping, stick,
                     float(self.law.friction), self.normals, self.offsets, out, self.overlap)
        self.largest = max(self.largest, float(np.max(self.overlap)) if len(self.overlap) else 0.0)

    def energy(self, positions: np.ndarray) -> float:
        """Potential energy of the contact springs (J; J/m in 2D)."""
        if not self.walls:
            return 0.0
        return float(_wall_energy(positions, self.radius, self.stiffness, self.normals, self.offsets))

    def omega(self) -> float:
        """The largest contact frequency sqrt(k_a / m_a) of the particles (rad/s), as against a rigid wall."""
        return float(np.sqrt(np.max(self.stiffness / self.mass))) if len(self.mass) else 0.0

    def near(self, positions: np.ndarray, reach: float) -> bool:
        """Whether a particle's surface lies within ``reach`` (m) of a wall."""
        return bool(self.walls) and len(positions) > 0 and float(np.min(self.distances(positions))) < reach


def reach(velocities: np.ndarray, dt: float, spacing: float) -> float:
    """How near (m) a surface must be to be touched within dt (s): twice the fastest particle's travel (it may
    speed up within the step) and a quarter spacing."""
    speed = float(np.sqrt(np.max(np.sum(velocities * velocities, axis=1)))) if len(velocities) else 0.0
    return 2.0 * speed * dt + 0.25 * spacing


def contact_dt(omega: float) -> float:
    """The sub-step (s) that resolves a contact of frequency omega (rad/s) in CONTACT_STEPS steps."""
    return 2.0 * math.pi / (CONTACT_STEPS * omega) if omega > 0.0 else math.inf


@dataclass
class ContactSide:
    """One body's side of a body-body contact: its particles' state and contact constants."""

    positions: np.ndarray   # (N, d) m
    velocities: np.ndarray  # (N, d) m/s
    mass: np.ndarray        # (N,) kg
    stiffness: np.ndarray   # (N,) N/m, k_a of particle_stiffness
    radius: float           # m, s / 2
    law: ContactLaw
    body_mass: float | None = None  # kg: a rigid body's, shared by its touching particles (as WallContact's)


def pair_forces(a: ContactSide, b: ContactSide, dt: float, out_a: np.ndarray, out_b: np.ndarray) -> float:
    """Add the contact forces (N) between the particles of two bodies to out_a, out_b; return the largest overlap (m).

    Equal and opposite pair by pair: the pair's linear momentum is kept to round-off. Only particles
    inside the overlap of the two bodies' bounding boxes (grown by the contact distance) are searched.
    """
    reach = a.radius + b.radius
    low = np.maximum(a.positions.min(axis=0), b.positions.min(axis=0)) - reach
    high = np.minimum(a.positions.max(axis=0), b.positions.max(axis=0)) + reach
    if np.any(low > high):
        return 0.0
    ia = np.flatnonzero(np.all((a.positions >= low) & (a.positions <= high), axis=1))
    ib = np.flatnonzero(np.all((b.positions >= low) & (b.positions <= high), axis=1))
    if len(ia) == 0 or len(ib) == 0:
        return 0.0
    from scipy.spatial import cKDTree
    pairs = cKDTree(a.positions[ia]).query_ball_tree(cKDTree(b.positions[ib]), reach)
    first = np.repeat(np.arange(len(ia)), [len(p) for p in pairs])
    if len(first) == 0:
        return 0.0
    pa = ia[first]
    pb = ib[np.concatenate([np.asarray(p, dtype=np.int64) for p in pairs])]
    sep = a.positions[pa] - b.positions[pb]           # from b to a
    r = np.linalg.norm(sep, axis=1)
    keep = (r < reach) & (r > 0.0)
    pa, pb, sep, r = pa[keep], pb[keep], sep[keep], r[keep]
    if len(r) == 0:
        return 0.0
    normal = sep / r[:, None]                          # pushes a away from b
    delta = reach - r
    k = a.stiffness[pa] * b.stiffness[pb] / (a.stiffness[pa] + b.stiffness[pb])
    ma, mb = (a.mass[pa] if a.body_mass is None else np.full(len(pa), a.body_mass / len(np.unique(pa))),
              b.mass[pb] if b.body_mass is None else np.full(len(pb), b.body_mass / len(np.unique(pb))))
    m = ma * mb / (ma + mb)
    mu, zeta = combined(a.law, b.law)
    rel = a.velocities[pa] - b.velocities[pb]
    vn = -np.sum(rel * normal, axis=1)                 # approach speed
    fn = np.maximum(k * delta + 2.0 * zeta * np.sqrt(k * m) * vn, 0.0)
    force = fn[:, None] * normal
    if mu > 0.0:
        vt = rel + vn[:, None] * normal
        speed = np.linalg.norm(vt, axis=1)
        slip = speed > 0.0
        ft = np.where(slip, np.minimum(mu * fn, m / (2.0 * dt) * speed), 0.0) if dt > 0.0 else mu * fn
        force -= (ft / np.where(slip, speed, 1.0))[:, None] * vt
    np.add.at(out_a, pa, force)
    np.add.at(out_b, pb, -force)
    return float(np.max(delta))


def pair_energy(a: ContactSide, b: ContactSide) -> float:
    """Potential energy of the springs between two bodies' particles (J; J/m in 2D)."""
    reach = a.radius + b.radius
    from scipy.spatial import cKDTree
    pairs = cKDTree(a.positions).sparse_distance_matrix(cKDTree(b.positions), reach, output_type="ndarray")
    if len(pairs) == 0:
        return 0.0
    i, j, r = pairs["i"], pairs["j"], pairs["v"]
    k = a.stiffness[i] * b.stiffness[j] / (a.stiffness[i] + b.stiffness[j])
    return float(np.sum(0.5 * k * np.maximum(reach - r, 0.0) ** 2))

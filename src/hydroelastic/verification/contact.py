"""Verification of contact (hydroelastic.solid.contact): bodies against a wall and against each other, in vacuum.

All three problems run through the coupled bodies (:class:`hydroelastic.coupling.bodies.Body`) and
:func:`hydroelastic.coupling.contact.advance_bodies`, the code path of a case file, with the
library's default contact law (restitution 0.5 per particle, the body's modulus):

- ``wall-bounce``: the ring of ``colliding-rings`` (Monaghan 2000; Gray, Monaghan & Swift 2001:
  rubber-like, r = 0.03 / 0.04 m, K = rho0 c0^2, G = 0.22 K) thrown at a floor at 0.059 c0, under
  gravity. A frictionless rigid wall is the mirror plane of the head-on collision of two such
  rings, so its rebound is theirs: the one-body ``colliding-rings`` run at the same resolution is
  the reference (within 5 %, issue 32's bound for the two-body version). It must bounce (a
  restitution in (0, 1]), its energy (kinetic + elastic + the contact springs' + gravity's) never
  exceed the initial one by more than the time integration's error, and no particle's surface
  overlap the wall by more than 0.1 spacing.
- ``sliding-block``: a rigid and an elastic block resting on a floor under a gravity tilted by a
  from the normal, Coulomb friction mu = 0.3: above the friction angle (a = 30 deg) the block slides
  with the acceleration g (sin a - mu cos a) (within 3 %); below it (a = 10 deg, tan a = 0.18 < mu)
  it sticks: its speed after T stays below 1 % of the frictionless g sin a T.
- ``two-bodies``: the colliding rings as two separate bodies meeting through the contact instead
  of through one body's SPH sums: rebound and energy at separation within 5 % of the one-body run
  (at 16 layers across the ring; the energies converge together with resolution, see ENERGY_TOLERANCE).
"""
from __future__ import annotations

import math

import numpy as np

from ..coupling.bodies import Body
from ..coupling.contact import advance_bodies
from ..post.plotting import pyplot
from ..rigid.body import RigidBody
from ..solid import Material, ParticleSet, SPHSolid, annulus, box
from ..solid.contact import RIGID_CONTACT_SPEED, ContactLaw, box_walls
from .base import Metric, VerificationResult, register
from .solid_collision import C0, GAP, INNER, OUTER, RHO0, SPEED, ring_material, run_rings

G = 9.81  # m/s^2


def ring_body(name: str, centre, velocity, layers: int, walls=(), gravity=None) -> Body:
    """An elastic ring of ``colliding-rings`` (``layers`` particles across its wall) as a coupled Body.

    Its contact law is the library's default for it: its Young's modulus, no friction, the default restitution.
    """
    m = ring_material()
    dx = (OUTER - INNER) / layers
    pos, vol = annulus(list(centre), INNER, OUTER, dx, stagger=True)
    p = ParticleSet.from_positions(pos, vol, RHO0, dx)
    p.velocities[:] = np.asarray(velocity, dtype=float)
    solid = SPHSolid(p, m, artificial_stress=0.3, alpha=0.1, beta=0.1, gravity=gravity)
    return Body(name, "elastic", p, solid.h, solid=solid, contact=ContactLaw(m.youngs_modulus), walls=list(walls))


def _energy(body: Body, gravity) -> float:
    """Kinetic + elastic + contact springs + gravity's potential (J/m), gravity (2,) m/s^2."""
    p = body.particles
    potential = -float(np.sum(p.mass * (p.positions @ np.asarray(gravity))))
    return p.kinetic_energy() + body.solid.strain_energy() + body._walls.energy(p.positions) + potential


def run_wall_bounce(layers: int, step: float = 2e-5) -> dict:
    """The ring thrown at the floor y = 0 from 3.5 mm above it; histories and the rebound."""
    floor = box_walls([-1.0, 0.0], [1.0, 1.0], ["y_low"])
    body = ring_body("ring", [0.0, OUTER + 0.5 * GAP], [0.0, -SPEED], layers, floor, gravity=[0.0, -G])
    body.solid.initialise()
    gravity = body.solid.gravity
    e0 = _energy(body, gravity)
    t, t_end = 0.0, 40.0 * OUTER / C0
    hist = {k: [] for k in ("t", "energy", "height", "vy")}
    while t < t_end - 1e-15:
        dt = min(step, t_end - t)
        advance_bodies([body], dt)
        t += dt
        p = body.particles
        hist["t"].append(t)
        hist["energy"].append(_energy(body, gravity) / e0)
        hist["height"].append(float(np.min(p.positions[:, 1])) - 0.5 * p.spacing)
        hist["vy"].append(float(np.mean(p.velocities[:, 1])))
    hist = {k: np.array(v) for k, v in hist.items()}
    return {"layers": layers, "particles": body.particles.n, "history": hist,
            "restitution": hist["vy"][-1] / SPEED, "energy_max": float(np.max(hist["energy"])),
            "overlap": body.contact_summary()["wall_overlap_max_spacings"], "spacing": body.particles.spacing}


def plot_wall_bounce(result: VerificationResult, path: str) -> None:
    """Energy and the ring's lowest surface point against time."""
    plt = pyplot()
    run = result.data["run"]
    h = run["history"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    tt = h["t"] * C0 / OUTER
    ax.plot(tt, h["energy"], "k")
    ax.set_xlabel("t c0 / r_outer"); ax.set_ylabel("(kinetic + elastic + contact + gravity) / initial")
    ax.set_title(f"ring on a wall, {run['layers']} layers: restitution {run['restitution']:.3f}"); ax.grid(alpha=0.3)
    bx.plot(tt, h["height"] / run["spacing"])
    bx.axhline(-0.1, color="r", ls="--", lw=0.8, label="overlap bound 0.1 spacing")
    bx.set_xlabel("t c0 / r_outer"); bx.set_ylabel("lowest surface point / spacing"); bx.grid(alpha=0.3)
    bx.legend(fontsize=7)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("wall-bounce", "an elastic ring thrown at a wall in vacuum: bounces as off its mirror image "
          "(colliding-rings), energy never grows, overlap below 0.1 spacing", plot=plot_wall_bounce)
def wall_bounce(quick: bool) -> VerificationResult:
    """Restitution in (0, 1] and within 5 % of colliding-rings'; energy <= initial + 0.1 %; overlap <= 0.1 spacing."""
    result = VerificationResult("wall-bounce")
    layers = 4 if quick else 8
    run = run_wall_bounce(layers)
    mirror = run_rings(layers)
    result.metrics["rebound"] = Metric(run["restitution"], None, (0.0, 1.0), kind="range",
                                       note="mean vertical velocity after / impact speed")
    result.metrics["rebound_vs_mirror"] = Metric(run["restitution"], mirror["restitution"], 0.05, kind="rel",
                                                 note="the one-body colliding rings at the same resolution")
    # kick-drift-kick keeps the energy of the springs to a bounded error of order (omega dt)^2 of the
    # energy in them; 0.1 % of the initial energy bounds it with room (measured: never above the start)
    result.metrics["energy_growth"] = Metric(run["energy_max"] - 1.0, 0.0, 1e-3, kind="max",
                                             note="largest (E - E0) / E0 over the run")
    result.metrics["overlap"] = Metric(run["overlap"], None, 0.1, kind="max", unit="spacings",
                                       note="largest overlap of a particle's surface with the wall")
    result.notes.append(f"{layers} layers, {run['particles']} particles: restitution {run['restitution']:.4f} "
                        f"(colliding rings {mirror['restitution']:.4f}), largest energy / initial "
                        f"{run['energy_max']:.6f}, largest overlap {run['overlap']:.4f} spacing")
    result.data["run"] = run
    return result


def block_body(kind: str, angle_deg: float, friction: float, spacing: float) -> Body:
    """A 0.1 m x 0.03 m block resting on the floor y = 0, gravity tilted by ``angle_deg`` (rigid or elastic)."""
    a = math.radians(angle_deg)
    gravity = np.array([G * math.sin(a), -G * math.cos(a)])
    pos, vol = box([0.1, 0.0], [0.2, 0.03], spacing)
    floor = box_walls([0.0, 0.0], [1.0, 1.0], ["y_low"])
    if kind == "elastic":
        m = Material(1000.0, 1e7, 0.3)
        p = ParticleSet.from_positions(pos, vol, m.density, spacing)
        solid = SPHSolid(p, m, gravity=gravity)
        return Body("block", "elastic", p, solid.h, solid=solid, contact=ContactLaw(m.youngs_modulus, friction),
                    walls=floor)
    density = 1000.0
    p = ParticleSet.from_positions(pos, vol, density, spacing)
    rigid = RigidBody.from_particles(p.mass, p.positions, gravity=gravity)
    return Body("block", "rigid", p, 1.3 * spacing, rigid=rigid,
                contact=ContactLaw(density * RIGID_CONTACT_SPEED ** 2, friction), walls=floor)


def run_block(kind: str, angle_deg: float, friction: float = 0.3, t_end: float = 0.2, spacing: float = 0.005,
              step: float = 1e-3) -> dict:
    """The block over t_end (s) in fluid-like steps of ``step`` (s); the along-slope acceleration fitted."""
    body = block_body(kind, angle_deg, friction, spacing)
    t = 0.0
    ts, xs = [], []
    while t < t_end - 1e-12:
        advance_bodies([body], step)
        t += step
        ts.append(t)
        xs.append(float(body.particles.centre_of_mass()[0]))
    ts, xs = np.array(ts), np.array(xs)
    # after the first 10 % (the block settling onto its contact springs), x = x0 + v0 t + a t^2 / 2
    late = ts > 0.1 * t_end
    a_fit = 2.0 * float(np.polyfit(ts[late], xs[late], 2)[0])
    a = math.radians(angle_deg)
    speed = float(np.mean(body.particles.velocities[:, 0]))
    return {"kind": kind, "angle": angle_deg, "friction": friction, "t": ts, "x": xs, "acceleration": a_fit,
            "expected": max(0.0, G * (math.sin(a) - friction * math.cos(a))), "speed": speed,
            "free_speed": G * math.sin(a) * t_end, "overlap": body.contact_summary()["wall_overlap_max_spacings"]}


def plot_blocks(result: VerificationResult, path: str) -> None:
    """Each block's displacement along the floor against the Coulomb solution."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for run in result.data["runs"]:
        t = run["t"]
        ax.plot(t, 1e3 * (run["x"] - 0.15), label=f"{run['kind']}, {run['angle']:g} deg")
        ax.plot(t, 1e3 * 0.5 * run["expected"] * t ** 2, "k:", lw=0.8)
    ax.set_xlabel("t (s)"); ax.set_ylabel("displacement along the floor (mm)")
    ax.set_title("blocks on a floor, mu = 0.3 (dotted: g (sin a - mu cos a) t^2 / 2)")
    ax.grid(alpha=0.3); ax.legend(fontsize=8)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("sliding-block", "rigid and elastic blocks on a floor under tilted gravity with Coulomb friction: "
          "g (sin a - mu cos a) above the friction angle, sticking below it", plot=plot_blocks)
def sliding_block(quick: bool) -> VerificationResult:
    """Acceleration within 3 % at 30 deg; speed below 1 % of frictionless at 10 deg; rigid and elastic."""
    result = VerificationResult("sliding-block")
    t_end, spacing = (0.05, 0.01) if quick else (0.3, 0.005)
    runs = []
    for kind in ("rigid", "elastic"):
        slide = run_block(kind, 30.0, t_end=t_end, spacing=spacing)
        stick = run_block(kind, 10.0, t_end=t_end, spacing=spacing)
        runs += [slide, stick]
        result.metrics[f"{kind}_acceleration"] = Metric(slide["acceleration"], slide["expected"], 0.03, kind="rel",
                                                        unit="m/s^2", note="g (sin a - mu cos a), a = 30 deg")
        result.metrics[f"{kind}_sticking"] = Metric(abs(stick["speed"]) / stick["free_speed"], 0.0, 0.01, kind="max",
                                                    note="speed after T / g sin a T, a = 10 deg < atan(mu)")
        result.notes.append(f"{kind}: a = {slide['acceleration']:.4f} m/s^2 (Coulomb {slide['expected']:.4f}); at "
                            f"10 deg speed {stick['speed']:.2e} m/s after {t_end:g} s (frictionless "
                            f"{stick['free_speed']:.3f}); largest overlap {max(slide['overlap'], stick['overlap']):.2e}"
                            f" spacing ({spacing * 1e3:g} mm)")
    result.data["runs"] = runs
    return result


def run_two_bodies(layers: int, step: float = 2e-5) -> dict:
    """The colliding rings as two bodies; the histories and separation state of ``run_rings``'s form."""
    xc = OUTER + 0.5 * GAP
    left = ring_body("left", [-xc, 0.0], [SPEED, 0.0], layers)
    right = ring_body("right", [xc, 0.0], [-SPEED, 0.0], layers)
    bodies = [left, right]
    for b in bodies:
        b.solid.initialise()
    e0 = sum(b.particles.kinetic_energy() for b in bodies)
    start = sum(b.particles.momentum() for b in bodies)
    scale = sum(float(np.sum(b.particles.mass * np.linalg.norm(b.particles.velocities, axis=1))) for b in bodies)
    support = 2.0 * left.solid.h
    t, t_end = 0.0, 40.0 * OUTER / C0
    hist = {k: [] for k in ("t", "gap", "energy", "v_left")}
    while t < t_end - 1e-15:
        dt = min(step, t_end - t)
        advance_bodies(bodies, dt)
        t += dt
        hist["t"].append(t)
        hist["gap"].append(float(np.min(right.particles.positions[:, 0]) - np.max(left.particles.positions[:, 0])))
        hist["energy"].append(sum(b.particles.kinetic_energy() + b.solid.strain_energy() for b in bodies) / e0)
        hist["v_left"].append(float(np.mean(left.particles.velocities[:, 0])))
    hist = {k: np.array(v) for k, v in hist.items()}
    touching = np.nonzero(hist["gap"] <= support)[0]
    separation = None
    if len(touching) and touching[-1] + 1 < len(hist["t"]) and hist["v_left"][-1] < 0.0:
        separation = float(hist["energy"][touching[-1] + 1])
    return {"layers": layers, "history": hist, "restitution": -hist["v_left"][-1] / SPEED,
            "energy_at_separation": separation,
            "momentum_drift": float(np.max(np.abs(sum(b.particles.momentum() for b in bodies) - start))) / scale,
            "overlap": max(b.contact_summary()["body_overlap_max_spacings"] for b in bodies)}


def plot_two_bodies(result: VerificationResult, path: str) -> None:
    """Energy and gap of the two-body collision against the one-body run."""
    plt = pyplot()
    two, one = result.data["two"], result.data["one"]["history"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    ax.plot(two["history"]["t"] * C0 / OUTER, two["history"]["energy"], label="two bodies, contact")
    ax.plot(one["t"] * C0 / OUTER, one["kinetic"] + one["elastic"], "--", label="one body, SPH sums")
    ax.set_xlabel("t c0 / r_outer"); ax.set_ylabel("(kinetic + elastic) / initial kinetic"); ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    bx.plot(two["history"]["t"] * C0 / OUTER, 1e3 * two["history"]["gap"], label="two bodies")
    bx.plot(one["t"] * C0 / OUTER, 1e3 * one["gap"], "--", label="one body")
    bx.set_xlabel("t c0 / r_outer"); bx.set_ylabel("gap between the rings (mm)"); bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


#: the energy at separation of the two-body run against the one-body run's, relative: 5 % (issue 32) at 16
#: layers, where they differ by 3.9 %; the two interface models (penalty contact between two bodies, one
#: body's SPH sums across the gap) part more at coarse resolution: -7.2 % at 4 layers, -6.8 % at 8, the
#: quick run's regression floor 10 % (docs/notes/contact.md)
ENERGY_TOLERANCE = {True: 0.10, False: 0.05}


@register("two-bodies", "the colliding rings as two separate bodies meeting through the contact: rebound and "
          "energy at separation as the one-body run's", plot=plot_two_bodies)
def two_bodies(quick: bool) -> VerificationResult:
    """Rebound within 5 % of colliding-rings', energy at separation within 5 % (16 layers); momentum; overlap."""
    result = VerificationResult("two-bodies")
    layers = 4 if quick else 16
    two, one = run_two_bodies(layers), run_rings(layers)
    sep_one = one["separation"]["energy"] if one["separation"] else float("nan")
    sep_two = two["energy_at_separation"] if two["energy_at_separation"] is not None else float("nan")
    result.metrics["rebound"] = Metric(two["restitution"], one["restitution"], 0.05, kind="rel",
                                       note="mean velocity of each ring after / -v, against the one-body run")
    result.metrics["energy_at_separation"] = Metric(sep_two, sep_one, ENERGY_TOLERANCE[quick], kind="rel",
                                                    note="(kinetic + elastic) / initial, against the one-body run")
    result.metrics["momentum"] = Metric(two["momentum_drift"], 0.0, 1e-10, kind="max", note="relative to sum m |v|")
    result.metrics["overlap"] = Metric(two["overlap"], None, 0.1, kind="max", unit="spacings",
                                       note="largest overlap of two particles' surfaces")
    result.notes.append(f"{layers} layers: restitution {two['restitution']:.4f} (one body {one['restitution']:.4f}), "
                        f"energy at separation {sep_two:.4f} (one body {sep_one:.4f}), largest overlap "
                        f"{two['overlap']:.4f} spacing")
    result.data.update(two=two, one=one)
    return result

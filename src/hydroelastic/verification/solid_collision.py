"""Verification ``colliding-rings``: two elastic rings meeting head-on bounce apart (SPH solid, M7-M11).

The case of Monaghan (2000, J. Comput. Phys. 159, 290, "SPH without a tensile instability") and
Gray, Monaghan & Swift (2001, Comput. Methods Appl. Mech. Engrg. 190, 6641, "SPH elastic dynamics"),
a standard test of the tensile instability: rings of inner radius 0.03 m and outer radius
0.04 m, each approaching the other at v = 0.059 c0, in a material with shear modulus
G = 0.22 rho0 c0^2 and the EOS P = c0^2 (rho - rho0), i.e. bulk modulus K = rho0 c0^2, so
nu = (3K - 2G) / (2 (3K + G)) = 0.3975 and E = 9 K G / (3K + G) = 0.615 rho0 c0^2. Only these
ratios matter. The papers themselves were not at hand: the numbers are those of two public
reproductions of the case, which agree on the geometry, v = 0.059 c0 and nu = 0.3975: PySPH's
solid-mechanics example (radii 0.03 / 0.04 m, 1 mm spacing, u = 0.059 c0) and Spheral's
RubberCylinders test ("See Monaghan 2000, JCP, 159, 290"; CGS: rho0 = 1.01 g/cm^3,
c0 = 8.52e4 cm/s, mu = 0.22 rho0 c0^2, vx0 = 0.059 c0), whose SI values are used here:
rho0 = 1010 kg/m^3, c0 = 852 m/s, E = 4.51e8 Pa and v = 50.3 m/s per ring. (A rendering with
rho 1200 kg/m^3, E 1e7 Pa and v = 59 m/s would not be the same case: "59" is the 0.059 c0.)

The rings start 7 mm apart (gap between the outer surfaces), out of each other's kernel
support: rings started within it (PySPH's 2 mm gap, at our 2.5 mm spacing) are joined from the first step by the corrected SPH sums (each surface particle's correction B and
velocity gradient take the other ring's particles as its own material), and measured here they
then stick together and vibrate as one body instead of bouncing.

The two rings are one particle set with no contact algorithm: across the gap they interact
through the SPH sums, as in the papers. Measured:

- ``rebound``: both rings leave with their velocities reversed, the post-collision centre
  velocity of each ring divided by -v (a restitution coefficient) within 0.05 of its limit with
  resolution, 0.794 (a layer study: 0.8035 / 0.7947 / 0.7938 at 4 / 8 / 16 layers);
- ``min_pair_distance``: the closest pair over the whole run in units of the initial spacing
  (no tensile clumping: above 1/2);
- ``momentum``: the total linear momentum drift relative to sum m |v|: 1e-10;
- ``energy_at_separation``: (kinetic + elastic) / initial kinetic energy at separation, the
  first sample after the last one with the rings within each other's kernel support (gap 2h):
  within 10 %. The energy taken by
  the artificial viscosity and the (non-potential) hourglass penalty is integrated alongside
  and reported; the three add up to the initial energy to within the time-integration error.
"""
from __future__ import annotations

import numpy as np

from ..post.plotting import pyplot
from ..solid import Material, ParticleSet, SPHSolid, annulus, neighbour_list
from .base import Metric, VerificationResult, register

RHO0 = 1010.0          # kg/m^3
C0 = 852.0             # m/s, bulk sound speed sqrt(K / rho0)
INNER, OUTER = 0.03, 0.04  # m
SPEED = 0.059 * C0     # m/s, each ring
GAP = 0.007            # m, initial gap between the rings' outer surfaces (> 2h at 4 layers and finer)
#: the rebound's limit with resolution and the band the metric holds it to (see colliding_rings)
REBOUND_LIMIT = 0.794
REBOUND_BAND = (REBOUND_LIMIT - 0.05, REBOUND_LIMIT + 0.05)


def ring_material() -> Material:
    """The rings' material: K = rho0 c0^2, G = 0.22 K (E = 4.51e8 Pa, nu = 0.3975)."""
    K = RHO0 * C0 ** 2
    G = 0.22 * K
    return Material(RHO0, 9.0 * K * G / (3.0 * K + G), (3.0 * K - 2.0 * G) / (2.0 * (3.0 * K + G)))


def run_rings(layers: int, t_end: float | None = None, artificial_stress: float = 0.3, alpha: float = 0.1,
              beta: float = 0.1, power_every: int = 4, **options) -> dict:
    """Two rings (``layers`` particles across the wall) colliding; histories and the separation state."""
    m = ring_material()
    dx = (OUTER - INNER) / layers
    xc = OUTER + 0.5 * GAP
    pa, va = annulus([-xc, 0.0], INNER, OUTER, dx, stagger=True)
    pb, vb = annulus([xc, 0.0], INNER, OUTER, dx, stagger=True)
    p = ParticleSet.from_positions(np.concatenate([pa, pb]), np.concatenate([va, vb]), RHO0, dx)
    left = np.arange(p.n) < len(pa)
    p.velocities[:, 0] = np.where(left, SPEED, -SPEED)
    solid = SPHSolid(p, m, artificial_stress=artificial_stress, alpha=alpha, beta=beta, **options)
    solid.initialise()
    t_end = 40.0 * OUTER / C0 if t_end is None else t_end
    e0 = p.kinetic_energy()
    scale = float(np.sum(p.mass * np.linalg.norm(p.velocities, axis=1)))
    start = p.momentum()
    support = 2.0 * solid.h

    def closest_pair() -> float:
        offsets, indices = neighbour_list(p.positions, 1.5 * dx)
        if len(indices) == 0:
            return 1.5 * dx
        a = np.repeat(np.arange(p.n), np.diff(offsets))
        return float(np.min(np.linalg.norm(p.positions[a] - p.positions[indices], axis=1)))

    dmin0 = closest_pair()
    dmin = dmin0
    w_visc = w_hg = 0.0
    power = solid.power_split()
    hist = {k: [] for k in ("t", "gap", "kinetic", "elastic", "viscous", "hourglass", "v_left")}
    separation = None
    k = 0
    while solid.time < t_end - 1e-15:
        dt = min(solid.stable_dt(), t_end - solid.time)
        if k % power_every == 0:
            power = solid.power_split()
        solid.step(dt)
        # the dissipated energy: power at the start of each sampling interval, held over it
        w_visc -= dt * power["viscosity"]
        w_hg -= dt * power["hourglass"]
        k += 1
        if k % 10 == 0 or solid.time >= t_end - 1e-15:
            dmin = min(dmin, closest_pair())
            gap = float(np.min(p.positions[~left, 0]) - np.max(p.positions[left, 0]))
            kin, ela = p.kinetic_energy(), solid.strain_energy()
            for key, val in (("t", solid.time), ("gap", gap), ("kinetic", kin / e0), ("elastic", ela / e0),
                             ("viscous", w_visc / e0), ("hourglass", w_hg / e0),
                             ("v_left", float(np.mean(p.velocities[left, 0])))):
                hist[key].append(val)
    hist = {key: np.array(val) for key, val in hist.items()}
    # separation: the first sample after the last one with the rings within each other's support
    touching = np.nonzero(hist["gap"] <= support)[0]
    contact = len(touching) > 0
    if contact and touching[-1] + 1 < len(hist["t"]) and hist["v_left"][-1] < 0.0:
        i = touching[-1] + 1
        separation = {"t": float(hist["t"][i]), "energy": float(hist["kinetic"][i] + hist["elastic"][i]),
                      "kinetic": float(hist["kinetic"][i]), "elastic": float(hist["elastic"][i]),
                      "viscous": float(hist["viscous"][i]), "hourglass": float(hist["hourglass"][i])}
    return {"layers": layers, "particles": p.n, "substeps": solid.step_count, "history": hist,
            "separation": separation, "contact": contact, "min_pair": dmin / dx, "min_pair_initial": dmin0 / dx,
            "momentum_drift": float(np.max(np.abs(p.momentum() - start))) / scale,
            "restitution": -float(np.mean(p.velocities[left, 0])) / SPEED,
            "t_end": t_end, "spacing": dx, "alpha": alpha, "beta": beta, "artificial_stress": artificial_stress}


def plot_rings(result: VerificationResult, path: str) -> None:
    """Energies and the gap between the rings against time."""
    plt = pyplot()
    run = result.data["run"]
    h = run["history"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    tt = h["t"] * C0 / OUTER
    ax.plot(tt, h["kinetic"], label="kinetic")
    ax.plot(tt, h["elastic"], label="elastic")
    ax.plot(tt, h["kinetic"] + h["elastic"], "k", label="kinetic + elastic")
    ax.plot(tt, h["viscous"], "--", label="taken by artificial viscosity")
    ax.plot(tt, h["hourglass"], ":", label="taken by hourglass penalty")
    ax.plot(tt, h["kinetic"] + h["elastic"] + h["viscous"] + h["hourglass"], "0.5", lw=0.8, label="sum")
    if run["separation"]:
        ax.axvline(run["separation"]["t"] * C0 / OUTER, color="r", lw=0.8)
    ax.set_xlabel("t c0 / r_outer"); ax.set_ylabel("energy / initial kinetic")
    ax.set_title(f"colliding rings, {run['layers']} layers; red: separation"); ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    bx.plot(tt, 1e3 * h["gap"])
    bx.axhline(1e3 * 2.6 * run["spacing"], color="k", ls="--", lw=0.8, label="kernel support 2h")
    bx.set_xlabel("t c0 / r_outer"); bx.set_ylabel("gap between rings (mm)"); bx.grid(alpha=0.3)
    bx.legend(fontsize=7)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("colliding-rings", "two elastic rings colliding head-on (Monaghan 2000; Gray, Monaghan & Swift 2001): "
          "rebound, no tensile clumping, momentum and energy", plot=plot_rings)
def colliding_rings(quick: bool) -> VerificationResult:
    """Rings bounce apart; closest pair > 0.5 spacing; momentum to 1e-10; KE + elastic within 10 % at separation."""
    result = VerificationResult("colliding-rings")
    run = run_rings(4 if quick else 8)
    sep = run["separation"]
    # the rebound converges with the layers across the ring wall: 0.8035 / 0.7947 / 0.7938 at 4 / 8 / 16
    # (docs/notes/contact.md, `python validation/contact_study.py rings 4 8 16`, the one-body column);
    # the band is that limit +-0.05, five times the 4-layer run's distance from it: a rebound outside
    # it is a broken solid (rings that stick, clump or gain energy), not resolution
    result.metrics["rebound"] = Metric(run["restitution"], REBOUND_LIMIT, REBOUND_BAND, kind="range",
                                       note="mean velocity of each ring after the collision / -v")
    result.metrics["min_pair_distance"] = Metric(run["min_pair"], None, 0.5, kind="min", unit="spacings")
    result.metrics["momentum"] = Metric(run["momentum_drift"], 0.0, 1e-10, kind="max",
                                        note="relative to sum m |v|")
    energy = sep["energy"] if sep else float("nan")
    result.metrics["energy_at_separation"] = Metric(energy, 1.0, 0.10, kind="rel",
                                                    note="(kinetic + elastic) / initial kinetic")
    result.notes.append(
        f"{run['layers']} layers, {run['particles']} particles, {run['substeps']} sub-steps, alpha = beta = "
        f"{run['alpha']:g}, artificial stress {run['artificial_stress']:g}: restitution {run['restitution']:.3f}, "
        f"closest pair {run['min_pair']:.3f} spacings (initially {run['min_pair_initial']:.3f}), momentum drift "
        f"{run['momentum_drift']:.2e}")
    if sep:
        result.notes.append(
            f"separation at t = {sep['t'] * 1e3:.3f} ms: kinetic {sep['kinetic']:.3f} + elastic {sep['elastic']:.3f} "
            f"= {sep['energy']:.3f} of the initial energy; artificial viscosity took {sep['viscous']:.3f}, the "
            f"hourglass penalty held {sep['hourglass']:.3f}; "
            f"sum {sep['energy'] + sep['viscous'] + sep['hourglass']:.3f}")
    else:
        result.notes.append("the rings did not separate within the run")
    if not quick:
        # what the choices buy: the standard viscosity alpha = beta = 1, and no artificial stress
        for label, kw in (("alpha = beta = 1", {"alpha": 1.0, "beta": 1.0}), ("no artificial stress",
                                                                               {"artificial_stress": 0.0})):
            other = run_rings(4, **kw)
            s = other["separation"]
            result.notes.append(
                f"4 layers, {label}: restitution {other['restitution']:.3f}, closest pair {other['min_pair']:.3f} "
                f"spacings, energy at separation {s['energy'] if s else float('nan'):.3f} (viscosity took "
                f"{s['viscous'] if s else float('nan'):.3f})")
    result.data["run"] = run
    return result

"""Contact studies behind docs/notes/contact.md: the penalty law's discretisation, and two bodies against one.

    python validation/contact_study.py law              # one particle on a wall: rebound against steps a period
    python validation/contact_study.py rings 4 8 16     # colliding rings, two bodies against one, by layers
    python validation/contact_study.py stiffness 4      # two bodies at 4 layers, contact stiffness x 0.25 ... 4

Each prints a Markdown table. ``rings 16`` takes about 10 minutes on 2 cores.
"""
from __future__ import annotations

import math
import sys

import numpy as np

from hydroelastic.solid.contact import ContactLaw, WallContact, box_walls
from hydroelastic.verification import contact as problems
from hydroelastic.verification.solid_collision import run_rings

FLOOR = box_walls([-1.0, 0.0], [1.0, 1.0], ["y_low"])


def one_particle(restitution: float, steps: int, phase: float) -> float:
    """Rebound / impact speed of one particle thrown at the floor by kick-drift-kick, ``steps`` a period."""
    spacing = 0.01
    mass, volume = np.array([1000.0 * spacing ** 2]), np.array([spacing ** 2])
    walls = WallContact(FLOOR, ContactLaw(1e7, 0.0, restitution), mass, volume, spacing)
    dt = 2.0 * math.pi / walls.omega() / steps
    x, v, a = np.array([[0.0, 0.5 * spacing + (2.0 + phase) * dt]]), np.array([[0.0, -1.0]]), np.zeros((1, 2))
    for _ in range(4 * steps + 10):
        v += 0.5 * dt * a
        x += dt * v
        f = np.zeros((1, 2))
        walls.add_forces(x, v, dt, f)
        a = f / mass[:, None]
        v += 0.5 * dt * a
    return float(v[0, 1])


def law_table() -> None:
    print("| e | steps a period | rebound / impact, over the phase of the steps (min - max) |")
    print("|---|---|---|")
    for e in (1.0, 0.8, 0.5, 0.2):
        for steps in (7, 10, 20, 30, 600):
            r = [one_particle(e, steps, p) for p in np.linspace(0.0, 1.0, 9)]
            print(f"| {e:g} | {steps} | {min(r):.4f} - {max(r):.4f} |")


def rings_table(layers: list[int]) -> None:
    print("| layers | rebound, two bodies | one body | energy at separation, two bodies | one body | difference |")
    print("|---|---|---|---|---|---|")
    for n in layers:
        two, one = problems.run_two_bodies(n), run_rings(n)
        e2, e1 = two["energy_at_separation"], one["separation"]["energy"]
        print(f"| {n} | {two['restitution']:.4f} | {one['restitution']:.4f} | {e2:.4f} | {e1:.4f} | "
              f"{100 * (e2 / e1 - 1):+.1f} % |")


def stiffness_table(layers: int) -> None:
    print("| stiffness factor | rebound | energy at separation | largest overlap (spacings) |")
    print("|---|---|---|---|")
    original = problems.ring_body
    for factor in (0.25, 0.5, 1.0, 2.0, 4.0):
        def scaled(*args, _f=factor, **kwargs):
            body = original(*args, **kwargs)
            body._walls.stiffness *= _f
            return body
        problems.ring_body = scaled
        try:
            two = problems.run_two_bodies(layers)
        finally:
            problems.ring_body = original
        print(f"| {factor:g} | {two['restitution']:.4f} | {two['energy_at_separation']:.4f} | {two['overlap']:.3f} |")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "law"
    if what == "law":
        law_table()
    elif what == "rings":
        rings_table([int(a) for a in sys.argv[2:]] or [4, 8])
    elif what == "stiffness":
        stiffness_table(int(sys.argv[2]) if len(sys.argv) > 2 else 4)
    else:
        sys.exit(f"unknown study {what!r}: law, rings or stiffness")

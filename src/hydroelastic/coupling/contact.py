"""Bodies that touch each other: the fluid step of a group of bodies in common sub-steps with their contact.

Each body touches its walls on its own (:class:`hydroelastic.coupling.bodies.Body`). Bodies whose
bounding boxes come within reach of each other over a fluid step form a group, and a group
advances in common sub-steps (the smallest stable sub-step of its members): each member takes the
first half of its sub-step to the new positions, the contact forces between every pair of members
are found there (:func:`hydroelastic.solid.contact.pair_forces`, equal and opposite pair by pair),
and each member finishes its sub-step with them. That is kick-drift-kick for the contact force as
for the bodies' own, so the pair contact is as stable, and conserves momentum as, the body's
own forces. A body with no contact law takes part in no group.
"""
from __future__ import annotations

import math

import numpy as np

from ..solid.contact import ContactSide, pair_forces
from .bodies import Body


def _box(body: Body, dt: float) -> tuple[np.ndarray, np.ndarray]:
    x = body.particles.positions
    grow = body.reach(dt)
    return x.min(axis=0) - grow, x.max(axis=0) + grow


def contact_groups(bodies: list[Body], dt: float) -> list[list[Body]]:
    """The bodies that may touch each other within dt (s), grouped; a body alone is a group of one."""
    n = len(bodies)
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    boxes = [_box(b, dt) if b.contact is not None and b.particles.n else None for b in bodies]
    for i in range(n):
        for j in range(i + 1, n):
            if boxes[i] is None or boxes[j] is None or (bodies[i].kind == bodies[j].kind == "prescribed"):
                continue
            (lo_i, hi_i), (lo_j, hi_j) = boxes[i], boxes[j]
            if np.all(lo_i <= hi_j) and np.all(lo_j <= hi_i):
                parent[root(i)] = root(j)
    groups: dict[int, list[Body]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(bodies[i])
    return list(groups.values())


def _side(body: Body) -> ContactSide:
    p = body.particles
    return ContactSide(p.positions, p.velocities, p.mass, body._walls.stiffness, 0.5 * p.spacing, body.contact,
                       body_mass=body.mass if body.kind != "elastic" else None)


def advance_group(group: list[Body], dt: float) -> int:
    """Advance bodies that may touch over the fluid step dt (s) in common sub-steps; returns their count."""
    boxes = [(*_box(b, dt), float(np.max(b._walls.stiffness))) for b in group]
    limit = min(b.stable_dt(dt, boxes[:k] + boxes[k + 1:]) for k, b in enumerate(group))
    substeps = max(1, math.ceil(dt / limit * (1.0 - 1e-12))) if math.isfinite(limit) else 1
    h = dt / substeps
    starts = [b.solid.time if b.solid is not None else 0.0 for b in group]
    for body in group:
        body.start_step()
    for _ in range(substeps):
        for body in group:
            body.begin_substep(h)
        forces = [np.zeros_like(b.particles.positions) for b in group]
        for i in range(len(group)):
            for j in range(i + 1, len(group)):
                if group[i].kind == group[j].kind == "prescribed":
                    continue
                overlap = pair_forces(_side(group[i]), _side(group[j]), h, forces[i], forces[j])
                for body in (group[i], group[j]):
                    body.largest_pair_overlap = max(body.largest_pair_overlap, overlap)
        for body, force in zip(group, forces):
            body.pair_force = force
            body.end_substep(h)
    for body, start in zip(group, starts):
        if body.solid is not None:
            body.solid.time = start + dt  # as SPHSolid.advance: the clock lands on the fluid's
        body.finish_step(dt, substeps)
    return substeps


def advance_bodies(bodies: list[Body], dt: float) -> int:
    """Every body over the fluid step dt (s), in contact groups; returns the largest sub-step count."""
    substeps = 0
    for group in contact_groups(bodies, dt):
        substeps = max(substeps, group[0].advance(dt) if len(group) == 1 else advance_group(group, dt))
    return substeps

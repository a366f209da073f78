"""A Model's state as a checkpoint holds it: every array and number the next step depends on, and back.

:func:`checkpoint_state` gives the arrays (with halos, SI units) and the clock (s, steps), the
free-surface particles with their random generator's state, and each body's own state;
:func:`restore_state` puts them back on a Model of the same case, so a resumed run is bit for bit
the run that was never stopped. ``io/checkpoint.py`` writes and reads the dict as HDF5.
"""
from __future__ import annotations

import json

import numpy as np

#: the Model's cell arrays a checkpoint keeps (the velocity and its CIP gradients go by component)
STATE_ARRAYS = ("phi_liquid", "phi_liquid_gradient", "phi_solid", "phi_gas", "pressure", "density",
                "viscosity", "solid_density")


def _cell_size(grid):
    """The cell size (m) a checkpoint records: one number for cubic cells (as always), else one per axis."""
    return float(grid.spacing[0]) if grid.isotropic else np.asarray(grid.spacing[:grid.dimension])


def checkpoint_state(model) -> dict:
    """Everything the next step depends on (arrays with halos, SI units; clock in s and steps)."""
    state: dict = {"time": float(model.time), "step_count": int(model.step_count),
                   "cells": np.asarray(model.grid.cells), "dx": _cell_size(model.grid),
                   "liquid_absorbed": float(model.liquid_absorbed), "liquid_relaxed": float(model.liquid_relaxed)}
    for c in range(3):
        state[f"velocity_{c}"] = model.velocity[c]
        state[f"velocity_gradient_{c}"] = model.velocity_gradient[c]
    for name in STATE_ARRAYS:
        state[name] = getattr(model, name)
    if hasattr(model, "effective_viscosity"):
        state["effective_viscosity"] = model.effective_viscosity
    if model.particles is not None:
        p = model.particles
        state["particles"] = {"positions": p.positions, "radius": p.radius, "phi_p": p.phi_p,
                              "rng": json.dumps(p.rng.bit_generator.state),
                              "enclosed_volume": float(p.enclosed_volume)}
    if model.bodies:
        state["bodies"] = {b.name: b.checkpoint_state() for b in model.bodies}
    return state


def restore_state(model, state: dict) -> None:
    """Set the model to a state from :meth:`checkpoint_state` (same grid), bit for bit."""
    cells = tuple(int(n) for n in state["cells"])
    saved = np.broadcast_to(np.asarray(state["dx"], dtype=float), (model.grid.dimension,))
    if cells != tuple(model.grid.cells) or tuple(saved) != tuple(model.grid.spacing[:model.grid.dimension]):
        raise ValueError(f"checkpoint grid {cells} cells of {np.asarray(state['dx']).tolist()} m does not match "
                         f"the case's {tuple(model.grid.cells)} cells of {_cell_size(model.grid)} m")
    model.time = float(state["time"])
    model.step_count = int(state["step_count"])
    model.liquid_absorbed = float(state.get("liquid_absorbed", 0.0))
    model.liquid_relaxed = float(state.get("liquid_relaxed", 0.0))
    for c in range(3):
        model.velocity[c][...] = state[f"velocity_{c}"]
        model.velocity_gradient[c][...] = state[f"velocity_gradient_{c}"]
    for name in STATE_ARRAYS:
        getattr(model, name)[...] = state[name]
    if "effective_viscosity" in state:
        model.effective_viscosity = np.array(state["effective_viscosity"])
    if "particles" in state:
        if model.particles is None:
            raise ValueError("the checkpoint holds free-surface particles but the case has them off")
        saved, p = state["particles"], model.particles
        p.positions = np.array(saved["positions"]).reshape(-1, 3)
        p.radius = np.array(saved["radius"]).reshape(-1)
        p.phi_p = np.array(saved["phi_p"]).reshape(-1)
        p.rng.bit_generator.state = json.loads(saved["rng"])
        if "enclosed_volume" in saved:
            p.enclosed_volume = float(saved["enclosed_volume"])
    saved_bodies = state.get("bodies", {})
    if set(saved_bodies) != {b.name for b in model.bodies}:
        raise ValueError(f"the checkpoint holds bodies {sorted(saved_bodies)} but the case has "
                         f"{sorted(b.name for b in model.bodies)}")
    for b in model.bodies:
        b.restore_state(saved_bodies[b.name])

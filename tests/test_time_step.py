"""The fluid's step limits by name, and what a run reports of the steps it took (summary.json's time_step)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hydroelastic.fluid.time_step import LIMITS, StepHistory, limiting, stable_dt, step_limits
from hydroelastic.verification.coupling_setup import tank


def _flow(water_level, u_liquid, u_gas):
    """A 2D tank (0.2 x 0.1 m, dx = 5 mm) at rest but for a uniform x velocity in the water and in the air."""
    model = tank([0.2, 0.1], 0.005, water_level=water_level)
    model.initialise()                                          # the mixture's density and viscosity
    g = model.grid
    wet = model.phi_gas <= 0.5
    u = model.velocity[0]
    u[...] = u_gas
    # x face i lies between cells i - 1 and i: one next to a wet cell carries the water's speed
    near = np.zeros(u.shape, dtype=bool)
    near[1:-1] = wet[:-1] | wet[1:]
    u[near] = u_liquid
    return model, g


def test_each_limit_is_its_formula_and_the_step_the_least_of_them():
    model, g = _flow(0.05, 0.4, 0.0)
    mu = model.viscosity
    limits = step_limits(g, model.velocity, model.phi_gas, mu, model.density, model.gravity, 0.25, 1e-2)
    assert set(limits) == set(LIMITS)
    assert limits["max_dt"] == 1e-2
    assert limits["liquid_cfl"] == pytest.approx(0.25 * 0.005 / 0.4, rel=1e-12)
    assert limits["gas_cfl"] == math.inf                  # the fastest face is next to the water
    nu = float(np.max(mu[g.interior()] / model.density[g.interior()]))
    assert limits["viscous"] == pytest.approx(0.8 * 0.005 ** 2 / (4 * nu), rel=1e-12)
    assert limits["gravity_wave"] == pytest.approx(0.25 * math.sqrt(0.005 / 9.81), rel=1e-12)
    assert limiting(limits) == "liquid_cfl"
    assert limiting({"max_dt": 1e-3}) == "max_dt"                 # a run without fluid: the bodies alone
    assert stable_dt(g, model.velocity, model.phi_gas, mu, model.density, model.gravity, 0.25, 1e-2) == \
        min(limits.values())


def test_fast_air_beside_slow_water_is_named_the_gas_limit():
    # air at 8 m/s over water at 0.4 m/s: one cfl for both faces, the air's face binds (a spray's air speed)
    model, g = _flow(0.05, 0.4, 8.0)
    limits = step_limits(g, model.velocity, model.phi_gas, model.viscosity, model.density, model.gravity, 0.25, 1e-2)
    assert limits["gas_cfl"] == pytest.approx(0.25 * 0.005 / 8.0, rel=1e-12) and limiting(limits) == "gas_cfl"
    # with its own, larger gas_cfl the air may go faster before it binds
    limits = step_limits(g, model.velocity, model.phi_gas, model.viscosity, model.density, model.gravity, 0.25, 1e-2,
                         gas_cfl=0.9)
    assert limits["gas_cfl"] == pytest.approx(0.9 * 0.005 / 8.0, rel=1e-12)


def test_the_step_history_reports_the_smallest_step_when_and_why_leaving_out_the_last_shortened_one():
    steps = StepHistory()
    for t, dt, why in ((0.0, 1e-3, "max_dt"), (1e-3, 2e-4, "gas_cfl"), (1.2e-3, 5e-4, "liquid_cfl"),
                       (1.7e-3, 1e-5, "end")):
        steps.append(t, dt, why)
    s = steps.summary()
    assert (s["smallest_s"], s["smallest_time_s"], s["smallest_limited_by"]) == (2e-4, 1e-3, "gas_cfl")
    assert s["median_s"] == 5e-4 and s["largest_s"] == 1e-3
    assert s["limited_by"] == {"max_dt": 1, "gas_cfl": 1, "liquid_cfl": 1, "end": 1}
    again = StepHistory()
    again.restore(steps.state())
    assert again.summary() == s


def test_a_run_reports_its_steps_in_the_summary_and_a_resumed_run_the_same(tmp_path):
    from hydroelastic.config.loader import load_case
    from hydroelastic.simulation import Interrupted, run_case
    case = ["grid.dx=0.005715", "time.end=0.3", "output.figures=false", "output.fields_interval=0.3"]
    straight = run_case(load_case("dam-break", case), tmp_path / "a", progress=False)["time_step"]
    assert straight["smallest_s"] <= straight["median_s"] <= straight["largest_s"] <= 1e-3
    assert straight["smallest_limited_by"] in LIMITS
    assert sum(straight["limited_by"].values()) == json.loads((tmp_path / "a" / "summary.json").read_text())["steps"]
    with pytest.raises(Interrupted):
        run_case(load_case("dam-break", case), tmp_path / "b", progress=False, stop_after_steps=40)
    resumed = run_case(load_case("dam-break", case), tmp_path / "b", progress=False, resume=True)["time_step"]
    assert resumed == straight


def test_the_liquid_the_flow_brings_through_the_domains_faces_is_its_upwind_flux():
    # 4 x 3 cells of 0.1 m, u = 0.5 m/s along x everywhere, walls in y (v = 0): through x_low the halo's liquid
    # comes in, through x_high the last column's leaves: 3 faces x phi x 0.5 m/s x dt / dx each
    from hydroelastic.fluid.volume_correction import boundary_inflow
    from hydroelastic.grid.staggered import FACES, StaggeredGrid
    g = StaggeredGrid((4, 3, 1), 0.1, dimension=2)
    faces = [g.zeros(f) for f in FACES]
    faces[0][...] = 0.5
    phi = g.zeros()
    phi[:3] = 1.0                          # the x_low halo full of liquid, and the first column
    dt = 0.01
    assert boundary_inflow(g, phi, faces, dt) == pytest.approx(3 * 0.5 * dt / 0.1, rel=1e-12)
    phi[...] = 1.0                         # liquid through and through: what comes in leaves
    assert boundary_inflow(g, phi, faces, dt) == pytest.approx(0.0, abs=1e-15)
    faces[0][...] = -0.5                   # reversed: the last column's halo is empty, the first column full
    phi[...] = 0.0
    phi[3] = 1.0
    assert boundary_inflow(g, phi, faces, dt) == pytest.approx(-3 * 0.5 * dt / 0.1, rel=1e-12)

"""The wave tank: relaxation zones (waves/relaxation.py), the wave gauge probe, the [waves] table, a short tank run.

The theories have their own tests (test_wave_theory.py), the gauge analysis too (test_wave_analysis.py).
"""
from __future__ import annotations

import numpy as np
import pytest

from hydroelastic.grid.staggered import CENTRE, FACES, StaggeredGrid
from hydroelastic.io.probes import surface_elevation
from hydroelastic.waves.relaxation import WaveZones, Zone, ramp, relaxation_weight
from hydroelastic.waves.theory import make_wave

WAVE = dict(height=0.06, depth=0.5, length=1.0)  # H / lambda = 0.06 in k d = pi: the tank's wave at half scale


def _zones(dimension=2, current=0.0, theory="airy"):
    """A 4 m x 0.7 m tank (dx = 2.5 cm) with still water 0.5 m deep, generation over x < 1 m, absorption over x > 2.5 m."""
    cells = (160, 28) if dimension == 2 else (160, 4, 28)
    grid = StaggeredGrid(cells, 0.025, dimension=dimension)
    wave = make_wave(theory, current=current, **WAVE)
    zones = [Zone("generation", 0.0, 1.0, "low"), Zone("absorption", 2.5, 4.0, "high")]
    halo = grid.halo
    ranges = [(halo[c] + 1, halo[c] + cells[c]) for c in range(dimension)]  # walls: boundary faces held
    return grid, wave, WaveZones(grid, wave, 0.5, zones, ramp_time=0.0, normal_ranges=ranges)


def test_the_weight_runs_from_the_computed_field_to_the_target():
    chi = np.linspace(0.0, 1.0, 101)
    w = relaxation_weight(chi)
    assert w[0] == 0.0 and w[-1] == pytest.approx(1.0, abs=1e-15)  # Jacobsen et al. 2012 eq. 6: exact ends
    assert np.all(np.diff(w) > 0.0)
    # chi^3.5 flat start: the inner tenth of the zone barely blends (w(0.1) = 1.8e-4)
    assert relaxation_weight(np.array([0.1]))[0] == pytest.approx((np.exp(0.1 ** 3.5) - 1) / (np.e - 1), rel=1e-12)
    assert ramp(0.0, 2.0) == 0.0 and ramp(1.0, 2.0) == pytest.approx(0.5) and ramp(2.0, 2.0) == 1.0


def test_a_zone_end_holds_the_target_and_its_inner_edge_the_computed_field():
    zone = Zone("generation", 0.0, 1.0, "low")
    assert zone.chi(np.array([0.0, 1.0]))[0] == 1.0 and zone.chi(np.array([1.0]))[0] == 0.0
    zone = Zone("absorption", 2.5, 4.0, "high")
    assert zone.chi(np.array([4.0]))[0] == 1.0 and zone.chi(np.array([2.5]))[0] == 0.0


@pytest.mark.parametrize("dimension", [2, 3])
def test_target_liquid_fraction_holds_the_theory_s_surface(dimension):
    grid, wave, zones = _zones(dimension)
    x = np.linspace(0.0, 1.0, 17)
    for t in (0.0, 0.3):
        phi = zones.target_phi(zones.zones[0], x, t)
        column = phi.sum(axis=1) * grid.dx  # the liquid column above the floor (m)
        np.testing.assert_allclose(column - 0.5, wave.elevation(x, t), atol=1e-12)  # exact: one partial cell
    still = zones.target_phi(zones.zones[1], x + 2.5, 0.3)
    np.testing.assert_allclose(still.sum(axis=1) * grid.dx, 0.5, atol=1e-12)


def test_target_velocity_is_the_theory_s_below_the_surface_and_the_current_above():
    grid, wave, zones = _zones(current=0.4)
    gen = zones.zones[0]
    x = np.array([0.3, 0.55])
    t = 0.2
    u = zones.target_velocity(gen, 0, x, t)
    heights = grid.coordinates(FACES[0])[1][zones._vertical_ranges[FACES[0]]]
    eta = wave.elevation(x, t)
    for i in range(len(x)):
        deep = heights < 0.5 + eta[i] - grid.dx  # wholly below the surface
        ref, _ = wave.velocity(np.full(deep.sum(), x[i]), heights[deep] - 0.5, t)
        np.testing.assert_allclose(u[i, deep], ref, rtol=1e-12)
        dry = heights > 0.5 + eta[i] + grid.dx
        np.testing.assert_allclose(u[i, dry], 0.4, rtol=1e-12)  # the gas moves with the current
    assert np.all(zones.target_velocity(zones.zones[1], 0, x + 2.5, t) == 0.4)  # still water on the current
    assert np.all(zones.target_velocity(zones.zones[1], 1, x + 2.5, t) == 0.0)


def test_the_blend_moves_each_field_by_its_weight_and_counts_the_liquid_it_adds():
    grid, wave, zones = _zones()
    phi = grid.zeros()
    velocity = [grid.zeros(f) for f in FACES]
    added = zones.apply(velocity, phi, 0.25)
    assert added == pytest.approx(float(phi[grid.interior()].sum()) * grid.cell_volume, rel=1e-12)
    # at the tank's ends the field is the target's; mid-tank, outside the zones, it is untouched
    i_end = grid.halo[0]
    column = phi[i_end, grid.interior()[1], 0]
    w_end = relaxation_weight(zones.zones[0].chi(grid.coordinates(CENTRE)[0][i_end:i_end + 1]))[0]
    target = zones.target_phi(zones.zones[0], grid.coordinates(CENTRE)[0][i_end:i_end + 1], 0.25)[0]
    np.testing.assert_allclose(column, w_end * target, rtol=1e-12)
    middle = grid.halo[0] + 70  # x = 1.76 m
    assert np.all(phi[middle] == 0.0) and np.all(velocity[0][middle] == 0.0)
    # the wall faces keep their (zero) velocity: the boundary conditions own them
    assert np.all(velocity[0][grid.halo[0]] == 0.0)


def test_the_gauge_reads_the_liquid_column_above_its_height():
    grid = StaggeredGrid((10, 8), 0.1, dimension=2)
    phi = grid.zeros()
    inner = phi[grid.interior()]
    inner[:, :4] = 1.0
    inner[:, 4, 0] = np.linspace(0.0, 0.9, 10)  # the surface at 0.4 m + 0.1 phi of the fifth row
    height = 0.4 + 0.1 * inner[:, 4, 0]
    x = grid.coordinates(CENTRE)[0][grid.interior()[0]]
    assert surface_elevation(grid, phi, (x[3], 0.4)) == pytest.approx(height[3] - 0.4, abs=1e-14)
    between = 0.5 * (x[3] + x[4])
    assert surface_elevation(grid, phi, (between, 0.3)) == pytest.approx(0.5 * (height[3] + height[4]) - 0.3,
                                                                        abs=1e-14)


@pytest.mark.parametrize("override, key, words", [
    ({"waves.height": 0.4}, "waves.height", "breaking"),
    ({"waves.absorption_length": 6.0}, "waves.absorption_length", "do not fit"),
    ({"grid.dx": 0.25}, "grid.dx", "cells per wavelength"),
    ({"grid.dx": 0.1}, "grid.dx", "cells per wave height"),
    ({"waves.current": 1.0}, "boundaries.x_low", "periodic"),
    ({"waves.period": 1.1}, "waves.length", "exactly one"),
    ({"waves.depth": 1.25}, "waves.depth", "must fit"),
    ({"numerics.free_surface_particles": True}, "numerics.free_surface_particles", "undo"),
])
def test_a_tank_that_cannot_work_is_refused_with_the_key_named(override, key, words):
    from hydroelastic.config.loader import CaseError, load_case
    with pytest.raises(CaseError) as error:
        load_case("wave-tank", override)
    assert key in str(error.value) and words in str(error.value)


@pytest.mark.parametrize("dx", ["0.05", "[0.1, 0.025]"])
def test_a_stopped_tank_resumes_bit_for_bit(tmp_path, dx):
    """The zones' only state is the liquid they added (Model.liquid_relaxed): a resumed tank is the straight run,
    on cubic cells and on 4:1 box cells (whose checkpoint records one size per axis)."""
    import json

    from hydroelastic.config.loader import load_case
    from hydroelastic.simulation import Interrupted, run_case
    overrides = [f"grid.dx={dx}", "time.end=0.6", "output.interval=0.02", "output.fields_interval=0",
                 "output.figures=false"]
    straight, stopped = tmp_path / "straight", tmp_path / "stopped"
    run_case(load_case("wave-tank", overrides), straight, progress=False)
    with pytest.raises(Interrupted):
        run_case(load_case("wave-tank", overrides), stopped, progress=False, stop_after_steps=23)
    run_case(load_case("wave-tank", overrides), stopped, progress=False, resume=True)
    assert (straight / "series.csv").read_bytes() == (stopped / "series.csv").read_bytes()
    relaxed = [json.loads((d / "summary.json").read_text())["liquid_relaxed"] for d in (straight, stopped)]
    assert relaxed[0] == relaxed[1] != 0.0


def test_the_tank_summary_reads_the_theory_s_wave_back(tmp_path):
    """summary.json's waves entry from a run directory whose gauges hold the theory's wave exactly: the
    target height and period to the analysis' accuracy (measured 1e-5 at 49 samples a period: 1e-4) and no
    reflection (measured 7e-6: the bound harmonics leak into the first one only through the finite record)."""
    from hydroelastic.config.loader import dump_case, load_case
    from hydroelastic.io.series import SeriesWriter
    from hydroelastic.post.wave_figures import describe, gauges, wave_summary
    case = load_case("wave-tank")
    (tmp_path / "case.toml").write_text(dump_case(case))
    wave = case.waves.make(9.81)
    positions = gauges(case, wave)
    t = np.arange(0.0, 10 * wave.absolute_period, wave.absolute_period / 49.3)
    writer = SeriesWriter(tmp_path / "series.csv", list(positions), append=False)
    for time in t:
        writer.write({"time": time, **{name: float(wave.elevation(np.array([x]), time)[0])
                                       for name, x in positions.items()}})
    writer.flush()
    entry = wave_summary(tmp_path)
    assert set(entry["gauges"]) == set(positions) and len(positions) == 10  # every gauge between the zones
    for g in entry["gauges"].values():
        assert abs(g["height_error"]) < 1e-4 and abs(g["period_error"]) < 1e-4
    assert entry["reflection"]["gauges"] == ["eta_5.0", "eta_5.5"]  # a quarter wavelength apart
    assert entry["reflection"]["coefficient"] < 1e-4
    assert len(describe(entry)) == 11

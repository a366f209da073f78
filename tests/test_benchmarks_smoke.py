"""The benchmark scripts' smoke modes run and write their JSON (the benchmarks themselves are not tests).

Every script in benchmarks/ has ``--smoke``: tiny sizes, no peer code, exit 0, its JSON at ``--json``.
These tests run each one in a subprocess on one thread and check the exit status and the JSON's
structure; never a timing or an accuracy figure (those are what the benchmarks are for).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def smoke(script: str, tmp_path) -> dict:
    """Run ``benchmarks/<script> --smoke --json PATH`` on one thread; assert exit 0; the JSON it wrote."""
    out = tmp_path / (script.removesuffix(".py") + ".json")
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "benchmarks", script), "--smoke", "--json", str(out)],
                          capture_output=True, text=True, timeout=900, env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    return json.loads(out.read_text())


def test_bench_interfoam_waves_smoke(tmp_path):
    """``bench_interfoam_waves.py --smoke``: our solver alone on 0.08 x 0.02 m cells to 1 s, exit 0, its JSON."""
    out = tmp_path / "waves.json"
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "benchmarks", "bench_interfoam_waves.py"), "--smoke",
                           "--json", str(out)], capture_output=True, text=True, timeout=900,
                          env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    data = json.loads(out.read_text())
    assert {"benchmark", "machine", "settings", "hydroelastic", "interFoam", "ratio_ours_over_interfoam",
            "cpu_ratio_ours_over_interfoam", "gauges", "reflection"} <= set(data)
    assert data["benchmark"] == "interfoam_waves"
    assert data["interFoam"] is None and data["ratio_ours_over_interfoam"] is None   # no peer in smoke mode
    ours = data["hydroelastic"]
    assert ours["cells"] == [375, 35] and ours["steps"] > 0
    assert {"wall_seconds", "cpu_seconds", "records"} <= set(ours)
    assert len(ours["records"]["time_s"]) == len(ours["records"]["10"]) > 1
    assert [g["x_m"] for g in data["gauges"]] == [2.0, 4.0, 6.0, 8.0, 10.0, 10.95, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0]
    assert all({"theory_height_m", "in_working_section", "developed", "hydroelastic"} <= set(g) for g in data["gauges"])
    assert data["settings"]["smoke"] is True and data["settings"]["end_s"] == 1.0
    assert "hydroelastic" in data["reflection"]


def test_bench_compile_smoke(tmp_path):
    """``bench_compile.py --smoke``: one child run of a 24 x 12 dam break on Numba's own cache."""
    data = smoke("bench_compile.py", tmp_path)
    assert data["smoke"] is True and data["case"] == "dam-break" and len(data["runs"]) == 1
    run = data["runs"][0]
    assert {"wall_s", "own_s", "compiles", "package", "compile_s", "n_compiles"} <= set(run)
    assert run["empty_cache"] is False and run["src"] is None


def test_bench_cylinder_smoke(tmp_path):
    """``bench_cylinder.py --smoke``: the quick preset on 100 x 75 cells to 2 ms."""
    data = smoke("bench_cylinder.py", tmp_path)
    assert data["preset"] == "quick" and data["smoke"] is True and data["end_s"] == 0.002
    assert data["cells"] == 7500 and data["particles"] > 0 and data["steps"] > 0
    assert {"solid", "pressure", "advection"} <= set(data["phase_share"])
    assert {"wall_s", "substeps_mean", "foreign_cpu_share", "max_abs_strain"} <= set(data)


def test_bench_interface_smoke(tmp_path):
    """``bench_interface.py --smoke``: (a) on 40 x 30 cells, one redistribution timed; (b) 1,000 particles on 16^3."""
    data = smoke("bench_interface.py", tmp_path)
    assert data["benchmark"] == "interface" and data["machine"]["smoke"] is True
    share = data["share"]
    assert share["cells"] == [40, 30] and share["steps"] == 2 and share["tries"] == 1
    assert share["redistributions_in_timed_steps"] == 1 and share["particles_min"] > 0
    assert set(share["phase_seconds_per_step"]) == {"cip_phi", "advect_particles", "correct", "redistribute",
                                                     "correct_by_particles", "copy_u"}
    assert "interface_share" in share
    [rk4] = data["rk4"]
    assert rk4["particles"] == 1000 and rk4["grid"] == [16, 16, 16] and "particles_per_second" in rk4


def test_bench_interfoam_smoke(tmp_path):
    """``bench_interfoam.py --smoke``: our dam break alone on 16 x 16 cells, past the last comparison time."""
    data = smoke("bench_interfoam.py", tmp_path)
    assert data["benchmark"] == "interfoam" and data["machine"]["interfoam"] is None
    [row] = data["results"]
    assert row["cells"] == 16 and row["interFoam"] is None and row["ratio_ours_over_interfoam"] is None
    ours = row["hydroelastic"]
    assert ours["cells"] == [16, 16] and ours["steps"] > 0
    assert {"wall_seconds", "cpu_seconds", "liquid_volume_change", "front_times", "front_m"} <= set(ours)
    assert set(ours["fronts"]) == {"1.5", "2", "2.5", "3"}
    assert all(math.isfinite(f["Z"]) for f in ours["fronts"].values())   # every comparison time reached


def test_bench_interfoam_obstacle_smoke(tmp_path):
    """``bench_interfoam_obstacle.py --smoke``: our obstacle dam break alone on 23 x 23 cells to 0.1 s."""
    data = smoke("bench_interfoam_obstacle.py", tmp_path)
    assert data["benchmark"] == "interfoam-obstacle" and data["machine"]["smoke"] is True
    [row] = data["results"]
    assert row["interFoam"] is None and "wall_ratio_ours_over_interfoam" not in row
    ours = row["hydroelastic"]
    assert ours["cells"] == 23 * 23 and ours["steps"] > 0 and ours["stalled"] is None
    assert abs(ours["reached_s"] - 0.1) < 1e-9
    assert {"wall_seconds", "gas_speed_max", "gas_speed_max_time_s", "liquid_volume_change"} <= set(ours)


def test_bench_pressure_smoke(tmp_path):
    """``bench_pressure.py --smoke``: MGPCG and PyAMG on 40 x 30 and 80 x 60, MGPCG on 16^3; targets not judged."""
    data = smoke("bench_pressure.py", tmp_path)
    assert data["benchmark"] == "pressure" and data["machine"]["smoke"] is True
    assert [(r["solver"], r["cells"]) for r in data["results"]] == [
        ("mgpcg", [40, 30]), ("mgpcg", [80, 60]), ("pyamg", [40, 30]), ("pyamg", [80, 60]), ("mgpcg", [16, 16, 16])]
    assert all(r["converged"] and r["repeat"] == 1 and r["tries"] == 1 for r in data["results"])
    summary = data["summary"]
    assert {"mgpcg_scaling_80x60_over_40x30", "pyamg_over_mgpcg_80x60", "mgpcg_40x30_seconds"} <= set(summary)
    assert summary["meets_400x300_target"] is None and summary["meets_scaling_target"] is None


def test_bench_pysph_smoke(tmp_path):
    """``bench_pysph.py --smoke``: our oscillating plate alone, 5 layers to 0.16 s; PySPH null."""
    data = smoke("bench_pysph.py", tmp_path)
    assert data["benchmark"] == "pysph" and data["pysph"] is None and data["ratio_ours_over_pysph"] is None
    assert data["pysph_not_run"] == "--smoke given" and data["machine"]["layers"] == 5
    [ours] = data["hydroelastic"]
    assert ours["code"] == "hydroelastic" and ours["threads"] == 1 and ours["particles"] > 0
    assert len(ours["t"]) == len(ours["tip_y"]) > 1
    assert {"period", "half_period", "amplitude", "period_theory", "run_seconds"} <= set(ours)


def test_bench_solid_smoke(tmp_path):
    """``bench_solid.py --smoke``: blocks of about 200 particles in 2D and 3D, 2 sub-steps each."""
    data = smoke("bench_solid.py", tmp_path)
    assert data["benchmark"] == "solid" and data["machine"]["smoke"] is True
    assert [(r["dimension"], r["threads"], r["steps"]) for r in data["results"]] == [(2, 1, 2), (3, 1, 2)]
    for r in data["results"]:
        assert r["particles"] > 0 and set(r["phase_seconds_per_step"]) == {"rates", "update_stress", "forces"}
        assert {"particle_updates_per_second", "neighbours_per_particle", "neighbour_rebuilds"} <= set(r)


def test_bench_solid_ab_smoke(tmp_path):
    """``bench_solid_ab.py --smoke``: this checkout alone (no baseline), 2D and 3D; the baseline's entries null."""
    data = smoke("bench_solid_ab.py", tmp_path)
    assert data["benchmark"] == "solid_ab" and data["smoke"] is True and data["baseline"] is None
    assert [r["dimension"] for r in data["results"]] == [2, 3]
    for r in data["results"]:
        assert r["particles"] > 0 and r["steps"] == 5 and r["rounds"] == 2 and "seconds_per_step" in r
        assert set(r["phase_seconds_per_step"]) == {"rates", "update_stress", "forces"}
        assert r["baseline_seconds_per_step"] is None and r["ratio_median"] is None
        assert r["max_position_difference_m"] is None


def test_bench_step_smoke(tmp_path):
    """``bench_step.py --smoke``: the resized dam break on 40 x 30 and 12^3 cells, 2 timed steps each."""
    data = smoke("bench_step.py", tmp_path)
    assert data["benchmark"] == "step" and data["machine"]["smoke"] is True
    assert [r["cells"] for r in data["results"]] == [[40, 30], [12, 12, 12]]
    for r in data["results"]:
        assert r["steps"] == 2 and len(r["pressure_iterations"]) == len(r["dt"]) == 2
        assert set(r["phase_seconds_per_step"]) == {"advect", "non_advection", "project", "other"}
        assert {"cell_updates_per_second", "pressure_solve_share", "build_seconds", "tries"} <= set(r)

"""The benchmark scripts' smoke modes run and write their JSON (the benchmarks themselves are not tests)."""
from __future__ import annotations

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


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

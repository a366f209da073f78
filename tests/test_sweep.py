"""``hydroelastic sweep`` (hydroelastic.sweep): values, planning and validation, runs in parallel, resume, sweep.csv."""
from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import hydroelastic
from hydroelastic.cli import main
from hydroelastic.io.checkpoint import latest_checkpoint
from hydroelastic.sweep import (SweepError, parse_sets, plan_sweep, run_names, run_sweep, split_values,
                                write_sweep_csv)

#: a 30 x 15 dam break to t = 0.05 s (50 steps, under a second once compiled), no figures
TINY = ["grid.dx=0.011430", "time.end=0.05", "output.figures=false"]
SWEPT = "fluids.1.density=998,1000"


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def _flat(summary: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in summary.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[f"{prefix}{key}"] = value
    return out


def _assert_row_is_the_summary(row: dict[str, str], run_dir: Path) -> None:
    numbers = _flat(json.loads((run_dir / "summary.json").read_text()))
    assert numbers, run_dir
    for key, value in numbers.items():
        assert float(row[key]) == value, (key, row[key], value)    # every bit: floats written with repr
    assert row["run_dir"] == run_dir.name


# ------------------------------------------------------------------ values and planning (nothing runs)
def test_values_split_on_top_level_commas_only():
    assert split_values("0.06,0.07") == ["0.06", "0.07"]
    assert split_values("0.06, 0.07 ,0.08") == ["0.06", "0.07", "0.08"]
    assert split_values("[0.5, 0.0],[1.0, 0.0]") == ["[0.5, 0.0]", "[1.0, 0.0]"]
    assert split_values("[0.5, 0.0]") == ["[0.5, 0.0]"]
    assert split_values('"a,b",c') == ['"a,b"', "c"]
    assert split_values("{ type = \"wall\", x = [1, 2] },{ type = \"outflow\" }") == [
        '{ type = "wall", x = [1, 2] }', '{ type = "outflow" }']
    items, swept = parse_sets(["time.end=0.1", "bodies.0.inner_radius=0.06,0.07", "domain.upper=[0.4, 0.2]"])
    assert items[0] == "time.end=0.1" and items[2] == "domain.upper=[0.4, 0.2]"
    assert [(s.key, s.values) for s in swept] == [("bodies.0.inner_radius", ["0.06", "0.07"])]
    for bad, why in (("grid.dx", "expected KEY=VALUE"), ("grid.dx=0.01,,0.02", "empty value"),
                     ("grid.dx=0.01,0.01", "given twice")):
        with pytest.raises(SweepError, match=why):
            parse_sets([bad])
    with pytest.raises(SweepError, match="given twice"):
        parse_sets(["grid.dx=0.01,0.02", "grid.dx=0.03"])


def test_run_names_are_safe_and_unique():
    keys = ["bodies.0.inner_radius", "bodies.0.spacing"]
    names = run_names([{keys[0]: "0.06", keys[1]: "0.00125"}, {keys[0]: "0.07", keys[1]: "0.00125"}], keys)
    assert names == ["inner_radius=0.06__spacing=0.00125", "inner_radius=0.07__spacing=0.00125"]
    clash = ["fluids.0.density", "fluids.1.density"]
    assert run_names([{clash[0]: "1.2", clash[1]: "998"}], clash) == ["fluids.0.density=1.2__fluids.1.density=998"]
    odd = run_names([{"k": "[0.4, 0.2]"}, {"k": "[0.4,0.2]"}, {"k": '"a/b"'}], ["k"])
    assert odd == ["k=0.4_0.2", "k=0.4_0.2-2", "k=a_b"]
    assert all("/" not in n and " " not in n for n in odd)


def test_plan_loads_every_combination_and_zip_pairs_them(tmp_path):
    runs = plan_sweep("dam-break", TINY + ["fluids.1.density=998,1000", "fluids.0.density=1.2,1.3,1.4"], tmp_path)
    assert len(runs) == 6 and runs[0].name == "fluids.1.density=998__fluids.0.density=1.2"
    assert [(r.case.fluids[1].density, r.case.fluids[0].density) for r in runs[:4]] == [
        (998, 1.2), (998, 1.3), (998, 1.4), (1000, 1.2)]
    assert all(r.case.time.end == 0.05 and r.case.grid.dx == 0.011430 and r.state == "fresh" for r in runs)
    zipped = plan_sweep("dam-break", TINY + ["fluids.1.density=998,1000", "fluids.0.density=1.2,1.3"], tmp_path,
                        zip_values=True)
    assert [(r.case.fluids[1].density, r.case.fluids[0].density) for r in zipped] == [(998, 1.2), (1000, 1.3)]
    listed = plan_sweep("dam-break", ["domain.upper=[0.4, 0.2],[0.5, 0.2]", "grid.dx=0.05"], tmp_path)
    assert [list(r.case.domain.upper)[:2] for r in listed] == [[0.4, 0.2], [0.5, 0.2]]
    assert [r.name for r in listed] == ["upper=0.4_0.2", "upper=0.5_0.2"]
    with pytest.raises(SweepError, match="nothing to sweep"):
        plan_sweep("dam-break", TINY, tmp_path)
    assert not any(tmp_path.iterdir())          # planning writes nothing


def test_bad_values_are_rejected_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "sweep"
    code = main(["sweep", "dam-break", *sum((["--set", s] for s in TINY), []), "--set", "fluids.1.density=998,-1,abc",
                 "--jobs", "2", "--out", str(out)])
    err = capsys.readouterr().err.splitlines()
    assert code == 1
    # the loader's one-line errors, as `hydroelastic run --set fluids.1.density=-1` prints them
    assert err == ["error: case file dam-break.toml: fluids.1.density = -1: must be greater than 0 (kg/m^3) "
                   "(set by --set)",
                   "error: case file dam-break.toml: fluids.1.density = \"abc\": must be a number (kg/m^3) "
                   "(set by --set)"]
    assert main(["run", "dam-break", "--set", "fluids.1.density=-1", "--out", str(tmp_path / "one")]) == 1
    assert capsys.readouterr().err.splitlines() == err[:1]
    assert not out.exists()


def test_zip_with_lists_of_different_lengths_is_one_line(tmp_path, capsys):
    code = main(["sweep", "dam-break", "--set", "fluids.1.density=998,1000", "--set", "grid.dx=0.01,0.02,0.03",
                 "--zip", "--out", str(tmp_path / "z")])
    assert code == 1
    assert capsys.readouterr().err.splitlines() == [
        "error: sweep: --zip takes lists of one length: fluids.1.density has 2 values, grid.dx has 3 values"]
    assert main(["sweep", "dam-break", "--set", SWEPT, "--jobs", "0", "--out", str(tmp_path / "z")]) == 1
    assert "--jobs 0" in capsys.readouterr().err
    assert not (tmp_path / "z").exists()


# ------------------------------------------------------------------ two values, two jobs, one stopped and resumed
def test_two_values_two_jobs_one_interrupted_then_resumed(tmp_path, capsys):
    out = tmp_path / "sweep"
    lines: list[str] = []
    outcome = run_sweep("dam-break", TINY + [SWEPT], out, jobs=2, log=lines.append,
                        stop_after_steps={"density=1000": 20})   # as if Ctrl-C reached that run at step 20
    assert outcome.status == {"density=998": "finished", "density=1000": "interrupted"}
    assert outcome.exit_code == 3
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["density=1000", "density=998"]
    assert any(line.startswith("started density=998 (1/2") for line in lines)
    assert any(line.startswith("finished density=998 in") for line in lines)
    assert any(line.startswith("interrupted density=1000 in") and "stopped at step 20" in line for line in lines)
    done, stopped = out / "density=998", out / "density=1000"
    assert hydroelastic.open_run(done).case.fluids[1].density == 998
    assert not (stopped / "summary.json").exists() and latest_checkpoint(stopped) is not None
    rows = _rows(out / "sweep.csv")
    assert [r["fluids.1.density"] for r in rows] == ["998", "1000"]
    assert [r["status"] for r in rows] == ["finished", "interrupted"]
    _assert_row_is_the_summary(rows[0], done)
    assert rows[1]["steps"] == "" and rows[1]["run_dir"] == "density=1000"

    kept = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in done.rglob("*") if p.is_file()}
    assert [r.state for r in plan_sweep("dam-break", TINY + [SWEPT], out)] == ["kept", "resume"]
    args = ["sweep", "dam-break", *sum((["--set", s] for s in TINY), []), "--set", SWEPT, "--jobs", "2",
            "--out", str(out), "--plot", "steps"]
    capsys.readouterr()
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "sweep: kept density=998 (finished earlier)" in captured.err
    assert "sweep: resuming density=1000 (2/2" in captured.err and "sweep: finished density=1000" in captured.err
    assert "2 of 2 runs finished" in captured.out
    # the finished run is untouched: every file's content and modification time
    assert {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in done.rglob("*") if p.is_file()} == kept

    # the resumed run is the uninterrupted one, bit for bit
    reference = hydroelastic.run("dam-break", tmp_path / "straight", overrides=TINY + ["fluids.1.density=1000"])
    resumed = hydroelastic.open_run(stopped)
    assert resumed.case == reference.case
    assert list(resumed.series) == list(reference.series)
    for column, values in reference.series.items():
        assert np.array_equal(resumed.series[column], values), column
    assert resumed.summary["steps"] == reference.summary["steps"] == 50
    assert resumed.summary["references"] == reference.summary["references"]

    rows = _rows(out / "sweep.csv")
    assert [r["status"] for r in rows] == ["kept", "finished"]
    _assert_row_is_the_summary(rows[0], done)
    _assert_row_is_the_summary(rows[1], stopped)
    assert float(rows[1]["references.front.max_abs_relative_deviation"]) == \
        reference.summary["references"]["front"]["max_abs_relative_deviation"]
    figure = out / "sweep-steps.png"
    assert figure.is_file() and figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # a third time: everything kept, nothing runs
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file() and p.parent != out}
    capsys.readouterr()
    assert main(args[:-2]) == 0
    assert capsys.readouterr().err.count("sweep: kept") == 2
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file() and p.parent != out} == before


def test_a_changed_case_runs_afresh_and_csv_marks_runs_not_run(tmp_path):
    runs = plan_sweep("dam-break", TINY + [SWEPT], tmp_path)
    stale = runs[0].out
    stale.mkdir(parents=True)
    (stale / "case.toml").write_text(hydroelastic.dump_case(hydroelastic.load_case("dam-break", TINY)))
    (stale / "summary.json").write_text(json.dumps({"steps": 1}))
    assert [r.state for r in plan_sweep("dam-break", TINY + [SWEPT], tmp_path)] == ["fresh", "fresh"]
    path = write_sweep_csv(tmp_path, runs, {})
    rows = _rows(path)
    assert [r["status"] for r in rows] == ["finished", "not_run"] and rows[0]["steps"] == "1"


def test_sigterm_stops_the_workers_with_checkpoints_and_the_sweep_resumes(tmp_path):
    """A real SIGTERM to `hydroelastic sweep` while both runs step: exit 3, checkpoints, then a rerun finishes them."""
    out = tmp_path / "sweep"
    sets = ["grid.dx=0.011430", "time.end=0.4", "output.figures=false"]   # about 400 steps each
    cmd = [sys.executable, "-m", "hydroelastic", "sweep", "dam-break", "--set", SWEPT, "--jobs", "2", "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    t0 = time.monotonic()
    series = [out / "density=998" / "series.csv", out / "density=1000" / "series.csv"]
    while proc.poll() is None and not all(s.exists() and len(s.read_bytes().splitlines()) >= 3 for s in series):
        assert time.monotonic() - t0 < 300, "the runs wrote no series rows within 300 s"
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 3, err
    rows = _rows(out / "sweep.csv")
    assert "interrupted" in [r["status"] for r in rows], err
    for row in rows:
        if row["status"] == "interrupted":
            assert latest_checkpoint(out / row["run_dir"]) is not None
            assert not (out / row["run_dir"] / "summary.json").exists()
    assert "run the same sweep again to resume" in err
    assert main(["sweep", "dam-break", "--set", SWEPT, *sum((["--set", s] for s in sets), []), "--jobs", "2",
                 "--out", str(out)]) == 0
    rows = _rows(out / "sweep.csv")
    assert [r["status"] for r in rows] in (["finished", "finished"], ["kept", "finished"], ["finished", "kept"])
    for row in rows:
        _assert_row_is_the_summary(row, out / row["run_dir"])
        assert abs(float(row["time"]) - 0.4) < 1e-12

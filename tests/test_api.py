"""The Python API (docs/api.md): the page's examples run, and RunResult reads a run directory's files right."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hydroelastic
from hydroelastic.io.series import read_series
from hydroelastic.io.vtk import read_vti, read_vtp
from hydroelastic.post.run_result import RunFileError, RunResult

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "api.md"


def python_blocks(text: str) -> list[str]:
    """The ```python blocks of a Markdown page, in order."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_the_api_page_examples_run(tmp_path, monkeypatch):
    # every python block of docs/api.md, in order and in one namespace, as a reader would paste them
    blocks = python_blocks(PAGE.read_text(encoding="utf-8"))
    assert len(blocks) >= 6
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "docs_api"}
    for number, block in enumerate(blocks, start=1):
        try:
            exec(compile(block, f"docs/api.md, python block {number}", "exec"), namespace)
        except Exception as exc:
            raise AssertionError(f"docs/api.md python block {number} failed: {type(exc).__name__}: {exc}\n"
                                 f"{block}") from exc
    assert (tmp_path / "runs" / "dam-break-coarse" / "series.csv").is_file()


def test_the_namespace_is_small_and_stable():
    assert sorted(hydroelastic.__all__) == sorted(["__version__", "Case", "CaseError", "load_case", "dump_case",
                                                   "run", "open_run", "RunResult"])
    for name in hydroelastic.__all__:
        assert getattr(hydroelastic, name) is not None
    from hydroelastic import api
    assert hydroelastic.run is api.run and hydroelastic.RunResult is RunResult
    assert set(hydroelastic.__all__) <= set(dir(hydroelastic))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        hydroelastic.nothing  # noqa: B018


def test_importing_the_package_loads_no_solver():
    code = ("import sys, hydroelastic\n"
            "heavy = [m for m in ('hydroelastic.simulation', 'hydroelastic.api', 'hydroelastic.model', 'numba',"
            " 'matplotlib') if m in sys.modules]\nprint(heavy)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]"


def test_overrides_as_a_mapping_are_the_set_strings():
    as_map = hydroelastic.load_case("dam-break", {"grid.dx": np.float64(0.005), "time.end": 0.1,
                                                  "domain.upper": (0.4, 0.2), "numerics.les": False})
    as_set = hydroelastic.load_case("dam-break", ["grid.dx=0.005", "time.end=0.1", "domain.upper=[0.4, 0.2]",
                                                  "numerics.les=false"])
    assert as_map == as_set and as_map.grid.dx == 0.005 and as_map.domain.upper[0] == 0.4
    assert hydroelastic.load_case("dam-break", "time.end=0.2").time.end == 0.2   # one string is one override
    with pytest.raises(hydroelastic.CaseError, match="grid.dx"):
        hydroelastic.load_case("dam-break", {"grid.dx": -1.0})
    with pytest.raises(hydroelastic.CaseError, match="not a case value"):
        hydroelastic.load_case("dam-break", {"grid.dx": None})


# ------------------------------------------------------------------ RunResult on a tiny run
@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A 30 x 15 dam break to t = 0.05 s, fields every 0.025 s, with free-surface particles."""
    out = tmp_path_factory.mktemp("tiny") / "run"
    result = hydroelastic.run("dam-break", out, overrides={
        "grid.dx": 0.01143, "time.end": 0.05, "output.fields_interval": 0.025, "output.figures": False,
        "numerics.free_surface_particles": True})
    return result


def test_run_returns_the_directory_it_wrote(tiny):
    assert isinstance(tiny, RunResult) and (tiny.path / "case.toml").is_file()
    assert tiny.case.grid.dx == 0.01143 and tiny.case.time.end == 0.05
    on_disk = json.loads((tiny.path / "summary.json").read_text())
    assert tiny.summary == on_disk and on_disk["steps"] == tiny.summary["steps"] > 0
    assert abs(tiny.summary["time"] - 0.05) < 1e-12


def test_series_arrays_are_the_csv_columns(tiny):
    csv = read_series(tiny.path / "series.csv")
    assert list(tiny.series) == list(csv) == ["time", "front", "height_left", "p_bottom_left", "liquid_volume",
                                              "kinetic_energy"]
    for name, column in csv.items():
        assert np.array_equal(tiny.series[name], column)
    assert np.array_equal(tiny.time, np.arange(11) * 0.005) or np.allclose(tiny.time, np.arange(11) * 0.005,
                                                                           rtol=0, atol=1e-12)
    assert abs(tiny.series["liquid_volume"][0] - 0.05715 * 0.1143) < 1e-9    # m^2: the column a x 2a
    assert tiny.series is tiny.series                                         # read once


def test_fields_by_time(tiny):
    fields = tiny.fields
    assert len(fields) == 3 and np.allclose(fields.times, [0.0, 0.025, 0.05], atol=1e-12)
    last = fields.at(0.05)
    assert fields.index(0.04) == 2 and fields.index(0.01) == 0
    origin, spacing, cells, arrays = read_vti(fields.paths[-1])
    assert last.cells == cells == (30, 15, 1) and last.spacing == spacing and last.origin == origin
    for name, array in arrays.items():
        assert np.array_equal(last[name], array)
    assert last["velocity"].shape == (30, 15, 1, 3)
    first = fields[0]
    phi0 = first["phi_liquid"][:, :, 0]                  # the column: 5 x 10 cells of 11.43 mm
    assert first.time == 0.0 and phi0[:5, :10].min() == 1.0 and phi0[5:, :].max() == 0.0 and phi0[:, 10:].max() == 0.0
    assert np.allclose(last.centres("y"), (np.arange(15) + 0.5) * 0.01143)
    with pytest.raises(LookupError, match="nearest output is at t = 0.05 s"):
        fields.at(0.2, tolerance=0.01)
    with pytest.raises(KeyError, match="there are: velocity"):
        last["vorticity"]


def test_free_surface_particles_by_time(tiny):
    particles = tiny.particles()
    assert len(particles) == 3
    snap = particles[-1]
    points, arrays = read_vtp(particles.paths[-1])
    assert np.array_equal(snap.positions, points) and np.array_equal(snap["radius"], arrays["radius"])
    assert len(snap) == len(points) > 0 and abs(snap.time - 0.05) < 1e-12
    with pytest.raises(KeyError, match="bodies with particle files: none"):
        tiny.particles("ring")
    assert tiny.bodies == [] and tiny.gauges == {}
    with pytest.raises(KeyError, match="no body 'ring'"):
        tiny.body("ring")


def test_open_run_reads_the_same_run(tiny):
    again = hydroelastic.open_run(tiny.path)
    assert again.case == tiny.case and again.summary == tiny.summary
    assert all(np.array_equal(again.series[c], tiny.series[c]) for c in tiny.series)


def test_to_dataframe_needs_pandas(tiny):
    import importlib.util
    if importlib.util.find_spec("pandas") is None:      # not a dependency: a one-line ImportError naming it
        with pytest.raises(ImportError, match="needs pandas, which is not installed") as info:
            tiny.to_dataframe()
        assert "\n" not in str(info.value)
    else:
        frame = tiny.to_dataframe()
        assert list(frame.columns) == list(tiny.series)[1:]
        assert np.array_equal(frame["front"].to_numpy(), tiny.series["front"])
        assert np.array_equal(frame.index.to_numpy(), tiny.time)


def test_a_temporary_run_is_removed_on_close():
    with hydroelastic.run("hydrostatic", overrides={"time.end": 0.002, "output.interval": 0.001,
                                                       "output.figures": False}) as result:
        path = result.path
        assert (path / "series.csv").is_file() and np.allclose(result.time, [0.0, 0.001, 0.002], atol=1e-12)
    assert not path.exists()


def test_a_temporary_run_is_removed_when_its_result_is_collected():
    import gc
    result = hydroelastic.run("hydrostatic", overrides={"time.end": 0.001, "output.figures": False})
    path = result.path
    assert path.is_dir()
    del result
    gc.collect()
    assert not path.exists()


def test_run_takes_a_case_with_overrides_and_reports_bad_arguments(tmp_path):
    from hydroelastic.api import OutputFolderError, _as_case
    case = hydroelastic.load_case("cylinder-entry")
    moved = _as_case(case, {"bodies.0.velocity": [0.0, -1.5], "time.end": 0.01})
    assert moved.bodies[0].velocity == (0.0, -1.5) or list(moved.bodies[0].velocity) == [0.0, -1.5]
    assert moved.time.end == 0.01 and moved.grid.dx == case.grid.dx == 0.006   # the quick preset kept
    assert _as_case(case, None) is case
    with pytest.raises(hydroelastic.CaseError, match="bodies.0.spacing"):
        hydroelastic.run(case, tmp_path / "x", overrides={"bodies.0.spacing": -1.0})
    with pytest.raises(TypeError, match="not int"):
        hydroelastic.run(3)
    with pytest.raises(ValueError, match="give out"):
        hydroelastic.run("hydrostatic", resume=True)
    (tmp_path / "a-file").write_text("")
    with pytest.raises(OutputFolderError, match="a-file") as info:
        hydroelastic.run("hydrostatic", tmp_path / "a-file" / "run")
    assert info.value.disk_full is False and isinstance(info.value, OSError)
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())


# ------------------------------------------------------------------ bodies and gauges, without a solver
def _body_run(path: Path) -> Path:
    """A hand-written run directory with one body, two gauges and a body particle file."""
    from hydroelastic.io.series import SeriesWriter
    from hydroelastic.io.vtk import PvdCollection, write_vtp
    path.mkdir()
    columns = ["p_below", "ring.x", "ring.y", "ring.vy", "ring.p1", "gauge1.strain", "gauge2.strain"]
    with SeriesWriter(path / "series.csv", columns) as series:
        for k in range(4):
            t = 0.001 * k
            series.write([t, 10.0 * k, 0.6, 0.678 - 2.8 * t, -2.8, 100.0 * k, 1e-6 * k, -2e-6 * k])
    (path / "fields").mkdir()
    pvd = PvdCollection(path / "fields" / "fluid.pvd")
    for k, t in enumerate((0.0, 0.002)):
        write_vtp(path / "fields" / f"ring_{k:05d}.vtp", np.array([[0.6, 0.6 - t, 0.0], [0.7, 0.6, 0.0]]),
                  {"hoop_strain": np.array([1e-6 * k, -1e-6 * k])})
        pvd.add(t, f"ring_{k:05d}.vtp", part=2)
    return path


def test_bodies_and_gauges(tmp_path):
    run = RunResult(_body_run(tmp_path / "run"))
    assert run.bodies == ["ring"]
    ring = run.body("ring")
    assert list(ring) == ["time", "x", "y", "vy", "p1"]
    assert np.array_equal(ring["vy"], [-2.8] * 4) and np.allclose(ring["y"], 0.678 - 2.8 * ring["time"])
    assert list(run.gauges) == ["gauge1", "gauge2"] and np.allclose(run.gauges["gauge2"], [0, -2e-6, -4e-6, -6e-6])
    particles = run.particles("ring")
    assert np.allclose(particles.times, [0.0, 0.002]) and len(run.fields) == 0
    assert np.allclose(particles.at(0.0019)["hoop_strain"], [1e-6, -1e-6])
    assert particles.at(0.0019).positions[0, 1] == pytest.approx(0.598)
    with pytest.raises(RunFileError, match="no fluid field files"):
        run.fields.at(0.0)


def test_missing_files_are_clear_errors(tmp_path):
    with pytest.raises(RunFileError, match="is not a directory"):
        hydroelastic.open_run(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunFileError, match="not a run directory"):
        hydroelastic.open_run(tmp_path / "empty")
    run = RunResult(_body_run(tmp_path / "run"))        # a run that has not ended: no summary, no case.toml
    with pytest.raises(RunFileError, match=r"summary.json does not exist \(the run writes it when it ends\)"):
        run.summary  # noqa: B018
    with pytest.raises(RunFileError, match="case.toml does not exist"):
        run.case  # noqa: B018
    (run.path / "series.csv").write_text("time,front")    # a header not yet complete
    with pytest.raises(RunFileError, match="no complete header line"):
        RunResult(run.path).series  # noqa: B018
    with pytest.raises(FileNotFoundError):
        RunResult(run.path).particles()[0]


def test_the_cli_runs_and_plots_through_the_api(tmp_path, monkeypatch, capsys):
    from hydroelastic import api
    from hydroelastic.cli import main
    calls = []

    def execute(case, out, progress=False, resume=False):
        calls.append((case.name, Path(out), progress, resume))
        return {"steps": 7, "time": case.time.end}
    monkeypatch.setattr(api, "execute", execute)
    assert main(["run", "hydrostatic", "--set", "time.end=0.01", "--out", str(tmp_path / "r"), "--quiet"]) == 0
    assert calls == [("hydrostatic", tmp_path / "r", False, False)]
    assert capsys.readouterr().out == f"results in {tmp_path / 'r'}\n"
    drawn = []
    monkeypatch.setattr(RunResult, "make_figures", lambda self: drawn.append(self.path) or [self.path / "f.png"])
    (tmp_path / "r" / "series.csv").write_text("time\n0.0\n")
    assert main(["plot", str(tmp_path / "r")]) == 0
    assert drawn == [tmp_path / "r"] and capsys.readouterr().out == f"{tmp_path / 'r' / 'f.png'}\n"

"""The command line: cases, run (with a stand-in solver), verify, exit codes and one-line errors."""
from __future__ import annotations

import json
import subprocess
import sys
import types
from pathlib import Path

import pytest

from hydroelastic.cli import main
from hydroelastic.config.loader import builtin_cases, load_case
from hydroelastic.verification.base import PROBLEMS, Metric, Problem, VerificationResult

BUILTIN = ["cylinder-entry", "dam-break", "hydrostatic", "lid-driven-cavity"]


def _one_error_line(err: str) -> str:
    """The single stderr line, checked to be one 'error:' line without a traceback."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and "Traceback" not in err
    return lines[0]


@pytest.fixture
def fake_solver(monkeypatch, tmp_path):
    """Replace hydroelastic.simulation by a module whose run_case records its calls and returns ``behaviour``."""
    calls = []
    state = {"behaviour": {"steps": 3, "time": 0.01}}

    def run_case(case, out_dir, progress=True, resume=False):
        calls.append((case, Path(out_dir), progress))
        (Path(out_dir) / "series.csv").write_text("t\n0\n")
        behaviour = state["behaviour"]
        if isinstance(behaviour, BaseException):
            raise behaviour
        return behaviour

    module = types.ModuleType("hydroelastic.simulation")
    module.run_case = run_case

    class Interrupted(Exception):
        checkpoint = None
    module.Interrupted = Interrupted
    monkeypatch.setitem(sys.modules, "hydroelastic.simulation", module)
    monkeypatch.chdir(tmp_path)
    return calls, state


# ---------------------------------------------------------------------------------------- cases
def test_cases_lists_the_builtins(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == sorted(builtin_cases())
    for name in BUILTIN:
        line = next(x for x in out if x.startswith(name + " "))
        assert load_case(name).expected_runtime in line
    assert "Martin & Moyce" in next(x for x in out if x.startswith("dam-break "))


def test_cases_show_prints_the_file(capsys):
    assert main(["cases", "--show", "dam-break"]) == 0
    assert capsys.readouterr().out == builtin_cases()["dam-break"].read_text()


def test_cases_show_unknown(capsys):
    assert main(["cases", "--show", "dam-brak"]) == 1
    assert "did you mean 'dam-break'" in _one_error_line(capsys.readouterr().err)


# ---------------------------------------------------------------------------------------- run
def test_run_bad_set_is_one_line(capsys, fake_solver):
    assert main(["run", "dam-break", "--set", "grid.dx=-0.01"]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert "grid.dx = -0.01: must be greater than 0 (m)" in line
    assert fake_solver[0] == []


def test_run_unknown_key_suggests(capsys, fake_solver):
    assert main(["run", "dam-break", "--set", "time.ned=1"]) == 1
    assert "did you mean 'time.end'?" in _one_error_line(capsys.readouterr().err)


def test_run_missing_file(capsys, fake_solver):
    assert main(["run", "nowhere/case.toml"]) == 1
    assert "file not found" in _one_error_line(capsys.readouterr().err)


def test_run_calls_run_case_and_picks_fresh_dirs(capsys, fake_solver):
    calls, _ = fake_solver
    assert main(["run", "hydrostatic", "--set", "time.end=0.01", "--quiet"]) == 0
    assert main(["run", "hydrostatic", "--quiet"]) == 0
    assert main(["run", "hydrostatic"]) == 0
    dirs = [c[1] for c in calls]
    assert dirs == [Path("runs/hydrostatic"), Path("runs/hydrostatic-2"), Path("runs/hydrostatic-3")]
    assert calls[0][0].time.end == 0.01 and calls[1][0].time.end == 1.0
    assert [c[2] for c in calls] == [False, False, True]
    out = capsys.readouterr().out
    assert "results in runs/hydrostatic-3" in out and "steps: 3" in out


@pytest.mark.parametrize("cached, shown", [(False, True), (True, False), (None, False)])
def test_run_says_when_the_kernels_are_compiled_first(capsys, fake_solver, monkeypatch, cached, shown):
    # a first run spends a minute or two compiling before its first step: say so, once
    import hydroelastic.fluid.poisson
    monkeypatch.setattr(hydroelastic.fluid.poisson, "solver_kernels_cached", lambda: cached)
    assert main(["run", "hydrostatic"]) == 0
    assert ("compiling the numerical kernels" in capsys.readouterr().out) == shown
    assert main(["run", "hydrostatic", "--quiet"]) == 0
    assert "compiling" not in capsys.readouterr().out


def test_kernels_cached_follows_numbas_cache_index(tmp_path, monkeypatch):
    # a kernel defined in a fresh module has no cache entry until its first compile writes one
    (tmp_path / "fresh_kernel_mod.py").write_text(
        "import numba\n\n@numba.njit(cache=True)\ndef add_one(x):\n    return x + 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import fresh_kernel_mod
    from hydroelastic.backend import kernels_cached
    assert kernels_cached(fresh_kernel_mod.add_one) is False
    assert fresh_kernel_mod.add_one(1) == 2
    assert kernels_cached(fresh_kernel_mod.add_one) is True
    assert kernels_cached(object()) is None  # not a cached Numba kernel: cannot tell


def test_run_explicit_out(capsys, fake_solver, tmp_path):
    calls, _ = fake_solver
    assert main(["run", "lid-driven-cavity", "--out", str(tmp_path / "here"), "--quiet"]) == 0
    assert calls[0][1] == tmp_path / "here" and (tmp_path / "here").is_dir()


def test_run_interrupted(capsys, fake_solver):
    fake_solver[1]["behaviour"] = KeyboardInterrupt()
    assert main(["run", "dam-break", "--quiet"]) == 3
    assert "interrupted" in capsys.readouterr().err


def test_run_diverged_summary(capsys, fake_solver):
    fake_solver[1]["behaviour"] = {"diverged": True, "reason": "dt below min_dt"}
    assert main(["run", "dam-break", "--quiet"]) == 2
    assert "diverged" in _one_error_line(capsys.readouterr().err)


def test_run_diverged_exception(capsys, fake_solver):
    class DivergedError(RuntimeError):
        pass

    fake_solver[1]["behaviour"] = DivergedError("step 5: pressure is not finite")
    assert main(["run", "dam-break", "--quiet"]) == 2
    assert "pressure is not finite" in _one_error_line(capsys.readouterr().err)


def test_run_solver_crash_is_one_line(capsys, fake_solver, monkeypatch):
    monkeypatch.delenv("HYDROELASTIC_DEBUG", raising=False)
    fake_solver[1]["behaviour"] = ValueError("boom")
    assert main(["run", "dam-break", "--quiet"]) == 1
    assert "ValueError: boom" in _one_error_line(capsys.readouterr().err)


def test_module_entry_point_bad_set():
    proc = subprocess.run([sys.executable, "-m", "hydroelastic", "run", "dam-break", "--set", "grid.dx=-1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert "must be greater than 0" in _one_error_line(proc.stderr)


# ---------------------------------------------------------------------------------------- arguments
@pytest.mark.parametrize("argv", [[], ["frobnicate"], ["run"], ["run", "dam-break", "--bogus"],
                                  ["verify", "--json"]])
def test_argument_errors_are_one_line(argv, capsys):
    assert main(argv) == 1
    _one_error_line(capsys.readouterr().err)


def test_help_documents_exit_codes(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for text in ("0  success", "1  bad input", "2  the run diverged", "3  interrupted", "4  verification failed"):
        assert text in out


# ---------------------------------------------------------------------------------------- verify
def _fake_problem(name: str, value: float) -> Problem:
    """A problem with one 'max' metric that passes when value <= 1."""
    def run(quick: bool) -> VerificationResult:
        return VerificationResult(name=name, metrics={"error": Metric(value=value, reference=0.0, tolerance=1.0,
                                                                      unit="m")})

    def plot(result: VerificationResult, path: str) -> None:
        Path(path).write_text(f"figure of {result.name}")

    return Problem(name=name, summary=f"fake problem {name}", run=run, plot=plot)


@pytest.fixture
def fake_problems(monkeypatch):
    """Register a passing, a failing and a crashing problem."""
    import hydroelastic.verification  # noqa: F401  (imports the real problems first)

    monkeypatch.setitem(PROBLEMS, "fake-pass", _fake_problem("fake-pass", 0.5))
    monkeypatch.setitem(PROBLEMS, "fake-fail", _fake_problem("fake-fail", 2.0))

    def crash(quick):
        raise RuntimeError("solver exploded")

    monkeypatch.setitem(PROBLEMS, "fake-crash", Problem(name="fake-crash", summary="crashes", run=crash))


def test_verify_list(capsys, fake_problems):
    assert main(["verify", "--list"]) == 0
    out = capsys.readouterr().out
    assert "fake-pass" in out and "fake problem fake-pass" in out


def test_verify_unknown_name(capsys, fake_problems):
    assert main(["verify", "nonexistent"]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert "nonexistent" in line and "fake-pass" in line


def test_verify_pass_json_plots(capsys, fake_problems, tmp_path):
    code = main(["verify", "fake-pass", "--quick", "--json", str(tmp_path / "v.json"), "--plots", str(tmp_path / "p")])
    assert code == 0
    out = capsys.readouterr().out
    assert "problem" in out and "tolerance" in out and "pass" in out and "<= 1" in out
    payload = json.loads((tmp_path / "v.json").read_text())
    assert payload["results"][0]["name"] == "fake-pass" and payload["results"][0]["passed"] is True
    assert (tmp_path / "p" / "fake-pass.png").read_text() == "figure of fake-pass"


def test_verify_failure_exit_4(capsys, fake_problems, tmp_path):
    assert main(["verify", "fake-pass", "fake-fail", "--json", str(tmp_path / "v.json")]) == 4
    assert "FAIL" in capsys.readouterr().out
    results = json.loads((tmp_path / "v.json").read_text())["results"]
    assert [r["passed"] for r in results] == [True, False]


def test_verify_crash_counts_as_failure(capsys, fake_problems, tmp_path):
    assert main(["verify", "fake-crash", "--json", str(tmp_path / "v.json")]) == 4
    assert "solver exploded" in capsys.readouterr().out
    result = json.loads((tmp_path / "v.json").read_text())["results"][0]
    assert result["passed"] is False and "solver exploded" in result["error"]


def test_an_interrupt_inside_a_problem_stops_verify(capsys, fake_problems, tmp_path):
    """A signal turns into the simulation's Interrupted inside a problem's run (run_case stops cleanly): verify
    stops there with exit 3, prints the problems done so far, runs none after it and writes no JSON."""
    from hydroelastic.simulation import Interrupted
    ran = []

    def stopped(quick):
        raise Interrupted("stopped at step 12, t = 0.1 s", None)

    def after(quick):
        ran.append("after")
        raise AssertionError("must not run")

    import hydroelastic.verification.base as base
    base.PROBLEMS["fake-stopped"] = Problem(name="fake-stopped", summary="interrupted", run=stopped)
    base.PROBLEMS["fake-after"] = Problem(name="fake-after", summary="never runs", run=after)
    try:
        code = main(["verify", "fake-pass", "fake-stopped", "fake-after", "--json", str(tmp_path / "v.json")])
    finally:
        del base.PROBLEMS["fake-stopped"], base.PROBLEMS["fake-after"]
    captured = capsys.readouterr()
    assert code == 3 and ran == []
    assert "fake-stopped interrupted (stopped at step 12" in captured.err
    assert "fake-pass" in captured.out and not (tmp_path / "v.json").exists()


def test_verify_prints_a_problems_progress_and_then_silences_it(capsys, monkeypatch):
    from hydroelastic.verification import progress

    def run(quick: bool) -> VerificationResult:
        progress("run 1 of 2 done")
        return VerificationResult(name="fake-slow", metrics={"error": Metric(0.5, 0.0, 1.0)})

    monkeypatch.setitem(PROBLEMS, "fake-slow", Problem(name="fake-slow", summary="reports progress", run=run))
    assert main(["verify", "fake-slow"]) == 0
    err = capsys.readouterr().err.splitlines()
    line = next(x for x in err if "run 1 of 2 done" in x)
    assert line.startswith("verify: fake-slow: run 1 of 2 done (") and line.endswith(" s)")
    progress("after the command")  # nobody listens once verify has returned
    assert "after the command" not in capsys.readouterr().err

"""Checkpoints and exact restart: a stopped and resumed run equals one that was never stopped, bit for bit."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hydroelastic.cli import main
from hydroelastic.config.loader import load_case
from hydroelastic.io.checkpoint import latest_checkpoint, list_checkpoints, read_checkpoint, write_checkpoint
from hydroelastic.simulation import Interrupted, run_case

# a coarse dam break (a / 10: 60 x 30 cells) over 0.06 s, fields every 0.01 s: about 150 steps
OVERRIDES = ["grid.dx=0.005715", "time.end=0.06", "output.interval=0.002", "output.fields_interval=0.01",
             "output.figures=false"]


def _case(extra=()):
    return load_case("dam-break", OVERRIDES + list(extra))


def _outputs(run_dir: Path) -> dict[str, bytes]:
    """The files a user reads: series.csv, the .pvd and every field file."""
    files = {"series.csv": (run_dir / "series.csv").read_bytes(),
             "fluid.pvd": (run_dir / "fields" / "fluid.pvd").read_bytes()}
    for p in sorted((run_dir / "fields").glob("*.vt[ip]")):
        files[p.name] = p.read_bytes()
    return files


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight")
    run_case(_case(), out, progress=False)
    return out


def test_stop_and_resume_is_bitwise_identical(uninterrupted, tmp_path):
    with pytest.raises(Interrupted) as info:
        run_case(_case(), tmp_path, progress=False, stop_after_steps=37)
    assert info.value.checkpoint is not None and info.value.checkpoint.exists()
    summary = run_case(_case(), tmp_path, progress=False, resume=True)
    assert summary["resumed_from"].endswith("checkpoint_000000037.h5")
    a, b = _outputs(uninterrupted), _outputs(tmp_path)
    assert a.keys() == b.keys()
    for name in a:
        assert a[name] == b[name], f"{name} differs after the restart"


def test_stop_twice_and_resume(uninterrupted, tmp_path):
    """Stop twice, resuming in between, then resume to the end."""
    for stop in (9, 23):
        with pytest.raises(Interrupted):
            run_case(_case(), tmp_path, progress=False, resume=stop != 9, stop_after_steps=stop)
    run_case(_case(), tmp_path, progress=False, resume=True)
    assert _outputs(uninterrupted) == _outputs(tmp_path)


def test_finished_run_extended_equals_a_longer_run(tmp_path):
    """--resume with a later time.end continues from the final checkpoint.

    Not bitwise: the short run's last step was shortened to land on its end time. The series must
    continue without gaps or repeated rows, and agree with the longer run to the O(dt) that one
    shortened step makes (front and kinetic energy within 1 %).
    """
    from hydroelastic.io.series import read_series
    long_dir, short_dir = tmp_path / "long", tmp_path / "short"
    run_case(_case(["time.end=0.08"]), long_dir, progress=False)
    run_case(_case(["time.end=0.04"]), short_dir, progress=False)
    run_case(_case(["time.end=0.08"]), short_dir, progress=False, resume=True)
    a, b = read_series(long_dir / "series.csv"), read_series(short_dir / "series.csv")
    assert len(a["time"]) == len(b["time"]) and np.all(np.diff(b["time"]) > 0)
    np.testing.assert_allclose(b["time"], a["time"], rtol=0, atol=1e-9)
    for col in ("front", "kinetic_energy"):
        np.testing.assert_allclose(b[col], a[col], rtol=1e-2, atol=1e-6)


def test_sigterm_writes_a_checkpoint_and_resume_completes(uninterrupted, tmp_path):
    """A real SIGTERM to `hydroelastic run` at an arbitrary moment: exit 3, then --resume gives the same files.

    The signal goes as soon as the run has written its first rows (its progress, not a wall-clock window),
    to a run set to end at 2 s that it cannot reach first, so exit 3 is asserted, never skipped. The
    resumed run ends at 0.06 s (the shared uninterrupted run) or, where the signal was handled later
    than that, at the next 0.01 s of output after its checkpoint, against a run straight to that time."""
    run_dir = tmp_path / "run"
    cmd = [sys.executable, "-m", "hydroelastic", "run", "dam-break", "--out", str(run_dir), "--quiet"]
    for o in OVERRIDES + ["time.end=2.0"]:  # far beyond where it is when the signal comes
        cmd += ["--set", o]
    env = dict(os.environ, NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "1"))
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    t0 = time.monotonic()
    series = run_dir / "series.csv"
    while proc.poll() is None and (not series.exists() or len(series.read_bytes().splitlines()) < 3):
        assert time.monotonic() - t0 < 300, "the run wrote no series row within 300 s"
        time.sleep(0.002)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 3, err
    assert "--resume" in err
    assert latest_checkpoint(run_dir) is not None
    stopped_at = read_checkpoint(latest_checkpoint(run_dir))[0]["time"]
    if stopped_at < 0.06:
        end, reference = 0.06, uninterrupted
    else:
        end, reference = round(math.floor(stopped_at / 0.01 + 1) * 0.01, 10), tmp_path / "reference"
        run_case(_case([f"time.end={end}"]), reference, progress=False)
    assert main(["run", "--resume", str(run_dir), "--quiet", "--set", f"time.end={end}"]) == 0
    assert _outputs(reference) == _outputs(run_dir)


def test_checkpoint_round_trip_keep_and_torn_files(tmp_path):
    state = {"time": 0.125, "step_count": 7, "u": np.arange(12.0).reshape(3, 4), "nested": {"x": 1.5}}
    for step in range(1, 5):
        write_checkpoint(tmp_path, step, dict(state, step_count=step), {"next_out": 0.5, "opt": None}, keep=2)
    assert [p.name for p in list_checkpoints(tmp_path)] == ["checkpoint_000000003.h5", "checkpoint_000000004.h5"]
    model, sim = read_checkpoint(latest_checkpoint(tmp_path))
    assert model["step_count"] == 4 and model["time"] == 0.125 and model["nested"]["x"] == 1.5
    np.testing.assert_array_equal(model["u"], state["u"])
    assert sim["opt"] is None
    # a torn newest file (killed mid-write before the rename would never be named so; a damaged one may be)
    (tmp_path / "checkpoints" / "checkpoint_000000009.h5").write_bytes(b"\x89HDF\r\n torn")
    assert latest_checkpoint(tmp_path).name == "checkpoint_000000004.h5"


def test_resume_without_checkpoint_is_one_line(tmp_path, capsys):
    from hydroelastic.config.loader import dump_case
    (tmp_path / "case.toml").write_text(dump_case(_case()))
    assert main(["run", "--resume", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "no valid checkpoint" in err[0]
    assert main(["run", "--resume", str(tmp_path / "nowhere")]) == 1


def test_blow_up_stops_with_a_clear_message_and_resumes_safer(tmp_path, capsys):
    """CFL far above 1 with the time-step control off: exit 2, one message naming the quantity and the
    key to change, a diagnostic snapshot; the kept checkpoint then resumes with adaptive steps."""
    run_dir = tmp_path / "run"
    args = ["run", "dam-break", "--out", str(run_dir), "--quiet"]
    for o in OVERRIDES + ["time.adaptive=false", "time.max_dt=0.02", "output.checkpoint_steps=1000"]:
        args += ["--set", o]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: the run diverged: step ")
    assert "Courant number" in err[0] and "time.cfl" in err[0] and "time.adaptive" in err[0]
    assert list((run_dir / "fields").glob("diverged_*.vti"))
    assert latest_checkpoint(run_dir) is not None
    assert main(["run", "--resume", str(run_dir), "--quiet", "--set", "time.adaptive=true"]) == 0


def test_plot_redraws_the_figures_of_an_unfinished_run(tmp_path, capsys):
    with pytest.raises(Interrupted):
        run_case(_case(), tmp_path, progress=False, stop_after_steps=40)
    assert not (tmp_path / "figures").exists()
    assert main(["plot", str(tmp_path)]) == 0
    for name in ("series.png", "snapshots.png"):
        assert (tmp_path / "figures" / name).stat().st_size > 10_000
    assert main(["plot", str(tmp_path / "nowhere")]) == 1
    assert capsys.readouterr().err.strip().startswith("error:")


def test_restart_with_free_surface_particles_is_bitwise_and_writes_them(tmp_path):
    """Particles (positions, radii, random-number state) travel through the checkpoint exactly."""
    from hydroelastic.io.vtk import read_vtp
    extra = ["numerics.free_surface_particles=true", "numerics.redistribute_every=5"]
    straight, stopped = tmp_path / "straight", tmp_path / "stopped"
    run_case(_case(extra), straight, progress=False)
    with pytest.raises(Interrupted):
        run_case(_case(extra), stopped, progress=False, stop_after_steps=33)  # between redistributions
    run_case(_case(extra), stopped, progress=False, resume=True)
    a, b = _outputs(straight), _outputs(stopped)
    assert a == b
    vtps = sorted((straight / "fields").glob("particles_*.vtp"))
    assert len(vtps) == len(list((straight / "fields").glob("fluid_*.vti")))
    points, data = read_vtp(vtps[-1])
    assert points.shape[0] > 100 and set(data) >= {"radius", "phi_p"}
    assert b"particles_00000.vtp" in a["fluid.pvd"]


def _checkpoint_step(run_dir: Path) -> int:
    """The step of the newest checkpoint file a run has renamed into place (0 when none)."""
    names = list_checkpoints(run_dir)
    return int(names[-1].stem.split("_")[1]) if names else 0


def test_sigkill_at_random_moments_always_resumes_exactly(tmp_path):
    """SIGKILLs at seeded random moments, each followed by --resume (or a fresh start when no checkpoint
    exists yet), in 2 chains of up to 3 kills that then run to the end: every file a kill leaves parses
    (temporary files are ignored), and each chain's result equals the run that was never stopped, bit
    for bit. A kill moment is set by the run's progress, not by the wall clock: the process is killed
    a seeded 0-50 ms after its newest checkpoint reaches a seeded step (between 7 and 80 % of the run,
    drawn anew for each kill), so every kill lands inside the run after a new checkpoint on any machine
    (a slow one only waits longer) and the number of attempts is fixed (3 kills + 1 resume per chain);
    each attempt has a 300 s limit that fails the test instead of looping."""
    import random
    import shutil
    import xml.etree.ElementTree as ET

    from hydroelastic.io.series import read_series
    from hydroelastic.io.vtk import read_vti

    chains, kills_per_chain, every, limit = 2, 3, 7, 300.0
    rng = random.Random(1234)
    run_dir, reference = tmp_path / "run", tmp_path / "reference"
    longer = ["grid.dx=0.0028575", "time.end=0.15"]  # ~500 steps of 120 x 60: the kills land in the run
    total_steps = run_case(_case(longer), reference, progress=False)["steps"]
    sets = []
    for o in OVERRIDES + longer + [f"output.checkpoint_steps={every}"]:
        sets += ["--set", o]
    fresh = [sys.executable, "-m", "hydroelastic", "run", "dam-break", "--out", str(run_dir), "--quiet"] + sets
    resume = [sys.executable, "-m", "hydroelastic", "run", "--resume", str(run_dir), "--quiet"]
    env = dict(os.environ, NUMBA_NUM_THREADS="1")

    def start():
        return subprocess.Popen(resume if latest_checkpoint(run_dir) is not None else fresh,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)

    def check_leftovers():
        """What a kill leaves: complete files, or temporary ones that resume ignores."""
        if (run_dir / "series.csv").exists():
            read_series(run_dir / "series.csv")
        if (run_dir / "fields" / "fluid.pvd").exists():
            ET.parse(run_dir / "fields" / "fluid.pvd")
        for vti in (run_dir / "fields").glob("*.vti") if (run_dir / "fields").exists() else []:
            read_vti(vti)

    for chain in range(1, chains + 1):
        shutil.rmtree(run_dir, ignore_errors=True)
        kills = 0
        for _ in range(kills_per_chain):
            target = max(_checkpoint_step(run_dir) + every, rng.randrange(every, int(0.8 * total_steps)))
            delay = rng.uniform(0.0, 0.05)
            proc = start()
            t0 = time.monotonic()
            while proc.poll() is None and _checkpoint_step(run_dir) < target:
                assert time.monotonic() - t0 < limit, f"no checkpoint at step {target} within {limit} s"
                time.sleep(0.002)
            time.sleep(delay)
            if proc.poll() is None:
                proc.kill()
                kills += 1
            proc.wait()
            if proc.returncode == 0:  # it finished before the kill: the chain is complete
                break
            assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
            check_leftovers()
        else:
            proc = start()
            try:
                proc.wait(timeout=limit)
            except subprocess.TimeoutExpired:
                proc.kill()
                pytest.fail(f"chain {chain}: the resumed run did not finish within {limit} s")
            assert proc.returncode == 0, proc.stderr.read().decode()
        # the first kill waits for a checkpoint at most 80 % into the run, so it lands unless the run's
        # last 20 % (about 100 steps) takes under 50 ms
        assert kills >= 1, f"chain {chain}: the run finished before its first kill"
        assert _outputs(reference) == _outputs(run_dir), f"chain {chain} differs after its {kills} kills"

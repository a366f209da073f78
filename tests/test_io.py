"""Run-directory writers: VTK XML (vti, vtp, pvd), CSV series, atomic writes, progress lines."""
from __future__ import annotations

import io
import os
import re
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from hydroelastic.io.atomic import atomic_write_bytes, atomic_write_text
from hydroelastic.io.progress import Progress, format_eta
from hydroelastic.io.series import SeriesWriter, read_series
from hydroelastic.io.vtk import PvdCollection, read_vti, read_vtp, write_vti, write_vtp

LINE_RE = re.compile(
    r"^t = \d+\.\d{4,} / \d+\.\d{4,} s  dt = \d\.\de[+-]\d\d s  step \d+  \d+\.\d steps/s  eta (\?|\d+ s|\d+ min \d\d s|\d+ h \d\d min)$"
)


def _random_fields(rng, cells):
    return {
        "p": rng.standard_normal(cells),
        "phi_liquid": rng.random(cells),
        "velocity": rng.standard_normal(cells + (3,)),
    }


# --------------------------------------------------------------------------- vti
@pytest.mark.parametrize("cells", [(7, 5, 1), (6, 4, 3)], ids=["2d", "3d"])
def test_vti_round_trip_bitwise(tmp_path, cells):
    rng = np.random.default_rng(0)
    fields = _random_fields(rng, cells)
    fields["p"][0, 0, 0] = np.nan
    fields["p"][1, 0, 0] = -np.inf
    origin, dx = (-0.1, 0.25, 1e-3), 0.1 / 3
    path = tmp_path / "f.vti"
    write_vti(path, origin, dx, cells, fields)
    o, s, c, data = read_vti(path)
    assert o == origin and s == (dx, dx, dx) and c == cells
    assert set(data) == set(fields)
    for name, arr in fields.items():
        assert data[name].shape == arr.shape and data[name].dtype == np.float64
        assert data[name].tobytes() == np.ascontiguousarray(arr).tobytes(), name


def test_vti_xml_has_what_paraview_needs(tmp_path):
    cells = (4, 3, 1)
    rng = np.random.default_rng(1)
    path = tmp_path / "f.vti"
    write_vti(path, (0.0, 0.0), 0.5, cells[:2], _random_fields(rng, cells))
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "ImageData"
    assert root.get("header_type") == "UInt64" and root.get("byte_order") == "LittleEndian"
    image = root.find("ImageData")
    assert image.get("WholeExtent") == "0 4 0 3 0 0"  # 2D: flat extent, nx*ny cells
    assert [float(v) for v in image.get("Origin").split()] == [0.0, 0.0, 0.0]
    assert [float(v) for v in image.get("Spacing").split()] == [0.5, 0.5, 0.5]
    piece = image.find("Piece")
    assert piece.get("Extent") == image.get("WholeExtent")
    arrays = {a.get("Name"): a for a in piece.find("CellData").findall("DataArray")}
    assert set(arrays) == {"p", "phi_liquid", "velocity"}
    for name, a in arrays.items():
        assert a.get("type") == "Float64" and a.get("format") == "binary"
        assert a.get("NumberOfComponents") == ("3" if name == "velocity" else "1")
    # 3D extent is the point extent 0 nx 0 ny 0 nz
    write_vti(path, (0, 0, 0), (1.0, 2.0, 3.0), (2, 3, 4), {"p": np.zeros((2, 3, 4))})
    assert ET.parse(path).getroot().find("ImageData").get("WholeExtent") == "0 2 0 3 0 4"


def test_vti_x_fastest_order_and_float32(tmp_path):
    cells = (3, 2, 2)
    a = np.arange(12, dtype=np.float64).reshape(cells)
    path = tmp_path / "f.vti"
    write_vti(path, (0, 0, 0), 1.0, cells, {"a": a, "flag": a > 5}, float32=True)
    root = ET.parse(path).getroot()
    elem = root.find("ImageData/Piece/CellData/DataArray")
    assert elem.get("type") == "Float32"
    import base64

    blob = base64.b64decode(elem.text.strip())
    assert int(np.frombuffer(blob[:8], "<u8")[0]) == a.size * 4
    flat = np.frombuffer(blob[8:], "<f4")
    assert np.array_equal(flat, a.ravel(order="F"))  # x varies fastest
    _, _, _, data = read_vti(path)
    assert data["a"].dtype == np.float32 and np.array_equal(data["a"], a)
    assert data["flag"].dtype == np.uint8 and np.array_equal(data["flag"], a > 5)


def test_vti_rejects_wrong_shape(tmp_path):
    with pytest.raises(ValueError):
        write_vti(tmp_path / "f.vti", (0, 0, 0), 1.0, (3, 2, 1), {"p": np.zeros((3, 3, 1))})


# --------------------------------------------------------------------------- vtp
def test_vtp_round_trip(tmp_path):
    rng = np.random.default_rng(2)
    pts = rng.standard_normal((11, 3))
    data = {"mass": rng.random(11), "velocity": rng.standard_normal((11, 3)), "id": np.arange(11)}
    path = tmp_path / "p.vtp"
    write_vtp(path, pts, data)
    root = ET.parse(path).getroot()
    assert root.get("type") == "PolyData"
    piece = root.find("PolyData/Piece")
    assert piece.get("NumberOfPoints") == "11" and piece.get("NumberOfVerts") == "11"
    p2, d2 = read_vtp(path)
    assert p2.tobytes() == pts.tobytes()
    assert d2["mass"].tobytes() == data["mass"].tobytes()
    assert d2["velocity"].shape == (11, 3) and d2["velocity"].tobytes() == data["velocity"].tobytes()
    assert np.array_equal(d2["id"], data["id"])
    # empty particle set and 2D points
    write_vtp(path, np.zeros((0, 3)), {"mass": np.zeros(0)})
    p3, d3 = read_vtp(path)
    assert p3.shape == (0, 3) and d3["mass"].shape == (0,)
    write_vtp(path, np.ones((2, 2)))
    assert np.array_equal(read_vtp(path)[0], [[1, 1, 0], [1, 1, 0]])


# --------------------------------------------------------------------------- pvd
def test_pvd_in_order_and_reopen(tmp_path):
    path = tmp_path / "fluid.pvd"
    pvd = PvdCollection(path)
    for n, t in enumerate([0.0, 0.1, 0.2]):
        pvd.add(t, f"fluid/fluid_{n:06d}.vti")
        ET.parse(path)  # valid after every add
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    ds = root.findall("Collection/DataSet")
    assert [float(d.get("timestep")) for d in ds] == [0.0, 0.1, 0.2]
    assert ds[1].get("file") == "fluid/fluid_000001.vti" and ds[1].get("part") == "0"

    again = PvdCollection(path)  # resumed run
    assert again.times == [0.0, 0.1, 0.2] and len(again) == 3
    again.add(0.3, "fluid/fluid_000003.vti")
    assert [t for t, _, _ in PvdCollection(path).entries] == [0.0, 0.1, 0.2, 0.3]
    # resuming from t = 0.1 drops the later (overwritten) entries and replaces t = 0.1
    again.add(0.1, "fluid/fluid_000001.vti")
    assert PvdCollection(path).times == [0.0, 0.1]
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


# --------------------------------------------------------------------------- series
def test_series_round_trip_bitwise(tmp_path):
    rng = np.random.default_rng(3)
    path = tmp_path / "forces.csv"
    rows = rng.standard_normal((20, 3)) * 10.0 ** rng.integers(-300, 300, (20, 3))
    rows[:, 0] = np.cumsum(rng.random(20)) / 3.0
    rows[5, 1] = np.nan
    with SeriesWriter(path, ["fx", "fy"]) as w:
        for r in rows[:10]:
            w.write({"time": r[0], "fx": r[1], "fy": r[2]})
        for r in rows[10:]:
            w.write(r)
    assert path.read_text().splitlines()[0] == "time,fx,fy"
    data = read_series(path)
    assert list(data) == ["time", "fx", "fy"]
    table = np.column_stack([data["time"], data["fx"], data["fy"]])
    assert table.tobytes() == rows.tobytes()
    with pytest.raises(ValueError):
        SeriesWriter(tmp_path / "x.csv", ["a"]).write({"time": 0.0})


def test_series_torn_line_dropped_and_truncated(tmp_path):
    path = tmp_path / "s.csv"
    w = SeriesWriter(path, ["e"])
    w.write((0.1, 1.5))
    w.write((0.2, 2.5))
    w.close()
    with open(path, "ab") as f:
        f.write(b"0.3,3.")  # a kill in the middle of a row
    data = read_series(path)
    assert np.array_equal(data["time"], [0.1, 0.2]) and np.array_equal(data["e"], [1.5, 2.5])
    with SeriesWriter(path, ["e"]) as w:  # resume appends after cutting the torn line
        w.write((0.3, 3.5))
    assert path.read_text() == "time,e\n0.1,1.5\n0.2,2.5\n0.3,3.5\n"
    with SeriesWriter(path, ["e"], truncate_after=0.2) as w:
        w.write((0.25, 9.0))
    assert np.array_equal(read_series(path)["time"], [0.1, 0.2, 0.25])
    with pytest.raises(ValueError):
        SeriesWriter(path, ["other"])
    with SeriesWriter(path, ["other"], append=False) as w:  # a fresh run replaces the file
        w.write((0.0, 7.0))
    assert path.read_text() == "time,other\n0.0,7.0\n"
    # torn header: the file restarts cleanly
    path.write_bytes(b"tim")
    assert read_series(path) == {}
    with SeriesWriter(path, ["e"]) as w:
        w.write((0.0, 1.0))
    assert path.read_text() == "time,e\n0.0,1.0\n"


def test_series_flush_every(tmp_path):
    path = tmp_path / "s.csv"
    w = SeriesWriter(path, ["a"], flush_every=3)
    w.write((0.0, 1.0))
    w.write((1.0, 2.0))
    assert len(read_series(path)["time"]) == 0  # buffered
    w.write((2.0, 3.0))
    assert len(read_series(path)["time"]) == 3
    w.write((3.0, 4.0))
    w.close()
    assert len(read_series(path)["time"]) == 4


# --------------------------------------------------------------------------- atomic
def test_atomic_write_replaces_and_leaves_no_temp(tmp_path):
    path = tmp_path / "a.txt"
    atomic_write_text(path, "first\n")
    atomic_write_text(path, "second\n")
    assert path.read_text() == "second\n"
    atomic_write_bytes(path, b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_atomic_write_failure_keeps_old_content(tmp_path, monkeypatch):
    path = tmp_path / "a.txt"
    atomic_write_text(path, "old")

    def boom(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        atomic_write_text(path, "new")
    monkeypatch.undo()
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


# --------------------------------------------------------------------------- progress
class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_progress_plain_lines_non_tty():
    stream, logged, clock = io.StringIO(), [], FakeClock()
    with Progress(0.5, stream=stream, log=logged.append, clock=clock) as prog:
        for step in range(1, 1001):
            clock.now += 0.01  # 100 steps/s of wall time
            prog.update(step * 5e-4, 5e-4, step)
    lines = stream.getvalue().splitlines()
    assert lines == logged
    # 10 s of wall time: lines at ~5 s and ~10 s after the first update, plus the final line
    assert 2 <= len(lines) <= 4
    for line in lines:
        assert LINE_RE.match(line), line
    assert lines[0].startswith("t = 0.2505 / 0.5000 s  dt = 5.0e-04 s  step 501  100.0 steps/s  eta 5 s")
    assert lines[-1] == "t = 0.5000 / 0.5000 s  dt = 5.0e-04 s  step 1000  100.0 steps/s  eta 0 s"


def test_progress_disabled_and_log_only():
    stream, logged = io.StringIO(), []
    with Progress(1.0, enabled=False, stream=stream, log=logged.append, interval=0.0) as prog:
        for step in range(5):
            prog.update(0.1 * step, 0.1, step)
            time.sleep(0.001)
    assert stream.getvalue() == ""
    assert logged and all(LINE_RE.match(line) for line in logged)


class ClosedPipe(io.StringIO):
    """A stdout whose reader went away (`hydroelastic ... | head`): every write fails."""

    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")


def test_progress_survives_a_closed_pipe_and_keeps_logging():
    logged, clock = [], FakeClock()
    with Progress(0.5, stream=ClosedPipe(), log=logged.append, clock=clock) as prog:
        for step in range(1, 1001):
            clock.now += 0.01
            prog.update(step * 5e-4, 5e-4, step)     # would raise on the first line without the guard
    assert not prog.enabled
    assert logged and logged[-1].startswith("t = 0.5000 / 0.5000 s") and all(LINE_RE.match(x) for x in logged)


def test_cli_output_into_a_closed_pipe_is_no_traceback(monkeypatch, capsys):
    from hydroelastic.cli import EXIT_OK, main
    monkeypatch.setattr("sys.stdout", ClosedPipe())
    assert main(["cases"]) == EXIT_OK
    assert capsys.readouterr().err == ""


def test_progress_tty_rich_bar_runs():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    stream = Tty()
    with Progress(1.0, stream=stream) as prog:
        for step in range(50):
            prog.update(step / 50, 0.02, step)
    assert "t = " in stream.getvalue() and "steps/s" in stream.getvalue()


def test_progress_update_between_refreshes_does_no_work(monkeypatch):
    """The per-step cost is one clock read and one comparison: ``_tick`` (sampling, formatting, output)
    runs only when a refresh is due. Counted with a simulated clock (2^-10 s per step, exact in binary), not
    timed: with the display off it runs once (the base sample); as plain lines every 5 s over the 97.7 s of
    100 000 steps it runs at 0, 5, ..., 95 s (20 times) and writes 19 lines, then the final one."""
    ticks = []
    original = Progress._tick
    monkeypatch.setattr(Progress, "_tick", lambda self, now: (ticks.append(now), original(self, now)))
    for enabled, expected_ticks, expected_lines in ((False, 1, 0), (True, 20, 19)):
        ticks.clear()
        clock = iter(i * 2.0**-10 for i in range(10**6))
        stream = io.StringIO()
        with Progress(100.0, enabled=enabled, stream=stream, interval=5.0, clock=lambda: next(clock)) as prog:
            for step in range(100_000):
                prog.update(step * 1e-3, 1e-3, step)
            assert len(ticks) == expected_ticks
            assert stream.getvalue().count("\n") == expected_lines
        assert stream.getvalue().count("\n") == expected_lines + enabled  # + the final line


def test_format_eta():
    assert format_eta(9.2) == "9 s"
    assert format_eta(725) == "12 min 05 s"
    assert format_eta(7500) == "2 h 05 min"
    assert format_eta(float("inf")) == "?"

"""Bad case files through the command line: each answers exit code 1 and one clear ``error:`` line.

Every entry of ``BAD`` is the built-in dam-break case with one thing wrong (an edit of its TOML text, a
``--set``, or a bad file), run as ``hydroelastic run CASE --out DIR --quiet`` with the solver replaced by a
stand-in that must never be called. ``tests/test_config.py`` checks the loader's messages one by one; this
table checks what a user sees at the terminal.
"""
from __future__ import annotations

import re
import sys
import types
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from hydroelastic.cli import main
from hydroelastic.config.loader import builtin_case_text

DAM = builtin_case_text("dam-break")


def edit(pattern: str, repl: str, text: str = DAM) -> str:
    """``text`` with the first match of a multi-line regex replaced (the pattern must match)."""
    new, n = re.subn(pattern, repl, text, count=1, flags=re.MULTILINE)
    assert n == 1, f"pattern {pattern!r} not found in the dam-break case"
    return new


def line_of(pattern: str, text: str = DAM) -> int:
    """1-based line number of the first line matching ``pattern``."""
    match = re.search(pattern, text, flags=re.MULTILINE)
    assert match, pattern
    return text.count("\n", 0, match.start()) + 1


def drop_block(header: str, first_line: str, text: str = DAM) -> str:
    """``text`` without the table that starts with ``header`` followed by ``first_line`` (up to a blank line)."""
    return edit(rf"^{re.escape(header)}\n{re.escape(first_line)}\n(?:.+\n)*\n?", "", text)


AIR = ('[[fluids]]', 'name = "air"')
WATER_REGION = r'^shape = "box"\nlower = .*\nupper = .*$'
FIRST_PROBE_POINT = r"^point = \[0\.0, 0\.001\].*$"
P_PROBE_POINT = r"^point = \[0\.001, 0\.001\].*$"
X_LOW = r"^x_low = .*$"
Y_HIGH = r"^y_high = .*$"


@dataclass
class Bad:
    """One bad input: the case text (or bytes, or a special CASE argument), --set options, expected answer."""

    id: str
    expect: str | list[str]            # fragment(s) every one of which must appear in stderr
    text: str | bytes | None = None    # the case file (default: dam-break unchanged)
    sets: list[str] = field(default_factory=list)
    case: str | None = None            # instead of a file: a built-in name, or <dir>, <rundir>, <missing>
    lines: int = 1                     # at most this many error lines


BAD = [
    # ---- unknown keys: a suggestion when one is close, else the list of known keys
    Bad("unknown key in a table", "unknown key 'time.maxdt' (did you mean 'time.max_dt'?)",
        edit(r"^max_dt = ", "maxdt = ")),
    Bad("misspelt table", "unknown key 'gird' (did you mean 'grid'?)", edit(r"^\[grid\]$", "[gird]")),
    Bad("misspelt array of tables", "unknown key 'probe' (did you mean 'probes'?)",
        edit(r"^\[\[probes\]\]$", "[[probe]]")),
    Bad("unknown key, no close match", ["unknown key 'solver' (known keys: ", "boundaries, description"],
        edit(r"^expected_runtime = .*$", '\\g<0>\nsolver = "fast"')),
    Bad("misspelt key in inline table", "unknown key 'boundaries.x_low.slipp' (did you mean 'boundaries.x_low.slip'?)",
        edit(X_LOW, 'x_low = { type = "wall", slipp = true }')),
    Bad("misspelt face", "unknown key 'boundaries.x_lo' (did you mean 'boundaries.x_low'?)",
        edit(X_LOW, 'x_lo = { type = "wall", slip = true }')),
    Bad("misspelt required probe key", "unknown key 'probes.2.quantiy' (did you mean 'probes.2.quantity'?)",
        edit(r'^quantity = "pressure"$', 'quantiy = "pressure"')),
    Bad("misspelt fluid key", "unknown key 'fluids.1.viscosty' (did you mean 'fluids.1.viscosity'?)",
        edit(r"^viscosity = 1e-3 ", "viscosty = 1e-3 ")),
    # ---- wrong types
    Bad("number as string", 'grid.dx = "0.0028575": must be a number (m)', edit(r"^dx = \S+", 'dx = "0.0028575"')),
    Bad("dimension as string", 'domain.dimension = "2": must be the integer 2 or 3',
        edit(r"^dimension = 2", 'dimension = "2"')),
    Bad("bool as string", 'boundaries.x_low.slip = "yes": must be true or false',
        edit(X_LOW, 'x_low = { type = "wall", slip = "yes" }')),
    Bad("scalar for a vector", "domain.upper = 0.3429: must be a list [...]",
        edit(r"^upper = \[0\.3429, .*$", "upper = 0.3429")),
    Bad("string in a vector", 'domain.upper.0 = "a": must be a number (m)',
        edit(r"^upper = \[0\.3429, ", 'upper = ["a", ')),
    Bad("name as number", "name = 42: must be a string (in quotes)", edit(r'^name = "dam-break"$', "name = 42")),
    Bad("table as value", "grid = 0.0028575: must be a table",
        edit(r"^\[grid\]\ndx = .*$", "", edit(r'^name = "dam-break"$', '\\g<0>\ngrid = 0.0028575'))),
    # ---- out of range
    Bad("negative density", "fluids.1.density = -1000.0: must be greater than 0 (kg/m^3)",
        edit(r"^density = 1000\.0", "density = -1000.0")),
    Bad("negative viscosity", "fluids.0.viscosity = -1.8e-05: must be at least 0 (Pa s)",
        edit(r"^viscosity = 1\.8e-5", "viscosity = -1.8e-5")),
    Bad("cfl 0", "time.cfl = 0.0: must be greater than 0", edit(r"^cfl = \S+", "cfl = 0.0")),
    Bad("cfl above 1", "time.cfl = 2.0: must be at most 1", edit(r"^cfl = \S+", "cfl = 2.0")),
    Bad("dx zero", "grid.dx = 0.0: must be greater than 0 (m)", edit(r"^dx = \S+", "dx = 0.0")),
    Bad("dx larger than the domain", ["grid.dx = 1.0: larger than the domain (lengths 0.3429, 0.17145 m)",
                                      "at least 2 cells along each axis", "try dx = 0.085725 (4 x 2 cells)"],
        edit(r"^dx = \S+", "dx = 1.0")),
    Bad("dx not dividing the domain", ["grid.dx = 0.003: domain lengths 0.3429, 0.17145 m are not whole multiples",
                                       "(114.3, 57.15 cells); try dx = 0.003007894737 (114 x 57 cells)"],
        edit(r"^dx = \S+", "dx = 0.003")),
    Bad("billions of cells", ["grid.dx = 2.8575e-06: gives 7200000000 cells, more than grid.max_cells = 50000000",
                              "too many cells: 120000 x 60000"], edit(r"^dx = \S+", "dx = 2.8575e-6")),
    Bad("cell guard raised to billions", "grid.max_cells = 100000000000: must be at most 1e+09",
        edit(r"^dx = \S+", "dx = 2.8575e-6\nmax_cells = 100_000_000_000")),
    Bad("smagorinsky too large", "numerics.smagorinsky = 0.9: must be at most 0.5",
        DAM.replace("[numerics]\n", "[numerics]\nsmagorinsky = 0.9\n")),
    Bad("zero threads", "numerics.threads = 0: must be at least 1", DAM.replace("[numerics]\n", "[numerics]\nthreads = 0\n")),
    Bad("negative output interval", "output.interval = -0.005: must be greater than 0 (s)",
        edit(r"^interval = \S+", "interval = -0.005")),
    Bad("unknown solver", "numerics.poisson = \"mgcg\": must be 'mgpcg' or 'pyamg' (did you mean 'mgpcg'?)",
        DAM.replace("[numerics]\n", '[numerics]\npoisson = "mgcg"\n')),
    # ---- missing required tables and keys
    Bad("missing [domain]", "missing required key 'domain' (the box domain and gravity)",
        drop_block("[domain]", "dimension = 2                  # 2D")),
    Bad("missing [[fluids]]", "fluids: missing: a case needs [[fluids]] (or, solid only, [[bodies]])",
        drop_block("[[fluids]]", 'name = "water"', drop_block(*AIR))),
    Bad("missing fluid density", "missing required key 'fluids.1.density' (density [kg/m^3])",
        edit(r"^density = 1000\.0.*\n", "")),
    Bad("missing name", "missing required key 'name'", edit(r'^name = "dam-break"\n', "")),
    # ---- fluids and regions
    Bad("two liquids", 'fluids.1.phase = "liquid": a second liquid: at most one fluid per phase',
        edit(r"^sound_speed = .*\n", "", edit(r'^phase = "gas"$', 'phase = "liquid"'))),
    Bad("three fluids", "fluids: allows at most 2 entries",
        DAM + '\n[[fluids]]\nname = "oil"\nphase = "liquid"\ndensity = 900.0\nviscosity = 0.1\n'),
    Bad("phase typo", "fluids.1.phase = \"liquit\": must be 'gas' or 'liquid' (did you mean 'liquid'?)",
        edit(r'^phase = "liquid"$', 'phase = "liquit"')),
    Bad("region of a phase with no fluid", 'regions.0.phase = "gas": no gas is defined in [[fluids]]',
        edit(r'^phase = "liquid"\nshape', 'phase = "gas"\nshape', drop_block(*AIR))),
    Bad("box outside the domain", "regions.0: the box (lower = [1.0, 1.0], upper = [2.0, 2.0]) lies outside the domain "
                                  "(x in [0, 0.3429], y in [0, 0.17145] m)",
        edit(WATER_REGION, 'shape = "box"\nlower = [1.0, 1.0]\nupper = [2.0, 2.0]')),
    Bad("circle outside the domain", "regions.0: the circle (center = [-0.1, -0.1], radius = 0.1) lies outside",
        edit(WATER_REGION, 'shape = "circle"\ncenter = [-0.1, -0.1]\nradius = 0.1')),
    Bad("half-space filling nothing", "regions.0: the half-space (point = [0.0, 0.0], normal = [0.0, 1.0]) fills no "
                                      "part of the domain",
        edit(WATER_REGION, 'shape = "half-space"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]')),
    Bad("shape typo", "regions.0.shape = \"bx\": must be 'box', 'circle', 'sphere', 'polygon' or 'half-space' "
                      "(did you mean 'box'?)", edit(r'^shape = "box"$', 'shape = "bx"')),
    Bad("key of another shape", "regions.0.radius = 0.1: not used by shape 'box' (it takes lower, upper)",
        edit(r'^shape = "box"$', 'shape = "box"\nradius = 0.1')),
    # ---- probes
    Bad("probe outside the domain", "probes.2.point = [0.5, 0.001]: outside the domain (x in [0, 0.3429], "
                                    "y in [0, 0.17145] m)", edit(P_PROBE_POINT, "point = [0.5, 0.001]")),
    Bad("unknown probe quantity",
        ['probes.2.quantity = "pressur": must be \'pressure\', ', "(did you mean 'pressure'?)"],
        edit(r'^quantity = "pressure"$', 'quantity = "pressur"')),
    # ---- boundaries
    Bad("boundary type typo", "boundaries.x_low.type = \"wal\": type must be one of 'wall', 'inflow', 'outflow', "
                              "'periodic' (did you mean 'wall'?)",
        edit(X_LOW, 'x_low = { type = "wal", slip = true }')),
    Bad("boundary without type", "boundaries.x_low: needs a 'type' key: one of 'wall', 'inflow', 'outflow', 'periodic'",
        edit(X_LOW, "x_low = { slip = true }")),
    Bad("boundary as a word", 'boundaries.x_low = "wall": must be a table', edit(X_LOW, 'x_low = "wall"')),
    Bad("periodic on one side", 'boundaries.x_high.type = "periodic": periodic must be set on both x_low and x_high',
        edit(r"^x_high = .*$", 'x_high = { type = "periodic" }')),
    Bad("inflow with velocity and table", "boundaries.x_low.table: an inflow takes either velocity or table, not both",
        edit(X_LOW, 'x_low = { type = "inflow", velocity = [0.1, 0.0], table = [[0.0, 0.0, 0.0], [1.0, 0.1, 0.0]] }')),
    Bad("inflow table times", "boundaries.x_low.table: times (first column) must increase strictly",
        edit(X_LOW, 'x_low = { type = "inflow", table = [[1.0, 0.1, 0.0], [0.5, 0.1, 0.0]] }')),
    # ---- time
    Bad("end time zero", "time.end = 0.0: must be greater than 0 (s)", edit(r"^end = \S+", "end = 0.0")),
    Bad("end time negative", "time.end = -0.35: must be greater than 0 (s)", edit(r"^end = \S+", "end = -0.35")),
    Bad("max_dt below min_dt", "time.min_dt = 0.01: must be smaller than time.max_dt = 0.001 s",
        edit(r"^max_dt = .*$", "\\g<0>\nmin_dt = 0.01")),
    Bad("step never stable: gravity", "exceeds the gravity-wave limit sqrt(dx / g) = 0.0171 s of this grid with "
                                      "time.adaptive = false", sets=["time.adaptive=false", "time.max_dt=0.05"]),
    Bad("step never stable: viscosity", "the explicit viscous step limit on this grid is 0.00163 s, below the floor",
        sets=["time.min_dt=0.01", "time.max_dt=0.02", "fluids.1.viscosity=1.0"]),
    Bad("particle conservation with an outflow", "holds the liquid volume of a closed domain, but y_high let",
        sets=["numerics.particle_conservation=enclosed", "numerics.phi_volume_correction=false",
              "boundaries.y_high.type=outflow"]),
    Bad("gas cfl above 0.9", "time.gas_cfl = 1.0: must be at most 0.9", sets=["time.gas_cfl=1.0"]),
    Bad("gas cfl with THINC", "THINC keeps phi in [0, 1] only for a CFL number up to 0.5",
        sets=["time.gas_cfl=0.8", "numerics.phi_scheme=thinc"]),
    Bad("cfl with THINC", "time.cfl = 0.6: THINC keeps phi in [0, 1] only for a CFL number up to 0.5; lower time.cfl",
        sets=["time.cfl=0.6", "time.gas_cfl=0.5", "numerics.phi_scheme=thinc"]),
    Bad("density ratio", "density ratio 1e+06 between the phases exceeds 1e+05",
        sets=["fluids.0.density=0.001"]),
    # ---- vectors against the dimension
    Bad("3-component wall velocity in 2D", "boundaries.y_high.velocity = [1.0, 0.0, 0.0]: needs 2 components "
                                           "(domain.dimension = 2)",
        edit(Y_HIGH, 'y_high = { type = "wall", slip = false, velocity = [1.0, 0.0, 0.0] }')),
    Bad("3-component probe point in 2D", "probes.0.point = [0.0, 0.001, 0.0]: needs 2 components",
        edit(FIRST_PROBE_POINT, "point = [0.0, 0.001, 0.0]")),
    Bad("3-component lower corner in 2D", "domain.lower = [0.0, 0.0, 0.0]: needs 2 components (domain.dimension = 2), "
                                          "got 3",
        edit(r"^lower = \[0\.0, 0\.0\]( +# m, lower-left)", "lower = [0.0, 0.0, 0.0]\\1")),
    Bad("3D with 2-component vectors", ["domain.lower = [0.0, 0.0]: needs 3 components (domain.dimension = 3)",
                                        "domain.upper = [0.3429, 0.17145]: needs 3 components"],
        edit(r"^dimension = 2", "dimension = 3"), lines=3),
    Bad("dimension 4", "domain.dimension = 4: must be 2 or 3", edit(r"^dimension = 2", "dimension = 4")),
    # ---- the file itself
    Bad("malformed TOML", ["TOML syntax error: Expected newline or end of document after a statement",
                           f"(at line {line_of(r'^dx = ')}, column 16)"], edit(r"^dx = \S+", "\\g<0> 0.1")),
    Bad("unclosed string", ["TOML syntax error: Illegal character", f"(at line {line_of(r'^name = ')}, column 18)"],
        edit(r'^name = "dam-break"$', 'name = "dam-break')),
    Bad("key given twice", ["TOML syntax error: Cannot overwrite a value", f"(at line {line_of(r'^dx = ') + 1}, "],
        edit(r"^dx = .*$", "\\g<0>\ndx = 0.005")),
    Bad("not UTF-8", "not UTF-8 text: byte 0xef at line 1, column 7 (a case file is UTF-8 TOML: save it as UTF-8)",
        DAM.replace("Martin", "Mart\xefn", 1).encode("latin-1")),
    Bad("UTF-16", "not UTF-8 text: byte 0xff at line 1, column 1", DAM.encode("utf-16")),
    Bad("empty file", "the file holds no keys (empty or only comments)", ""),
    Bad("comments only", "start from 'hydroelastic cases --show dam-break'", "# a case, some day\n\n"),
    Bad("directory as CASE", "is a directory, not a case file; give the path of a .toml file", case="<dir>"),
    Bad("run directory as CASE", "is a directory, not a case file; to continue the run in it use --resume",
        case="<rundir>"),
    Bad("missing file", "file not found", case="<missing>"),
    Bad("unknown built-in", "unknown case 'hydrostatik' (did you mean 'hydrostatic'?)", case="hydrostatik"),
    # ---- --set
    Bad("--set without =", "--set time.end: expected key=value", sets=["time.end"]),
    Bad("--set without value", "--set grid.dx=: no value after '='", sets=["grid.dx="]),
    Bad("--set without key", "--set =0.1: bad key '' (use dotted keys such as grid.dx)", sets=["=0.1"]),
    Bad("--set empty segment", "--set grid..dx=0.1: bad key 'grid..dx'", sets=["grid..dx=0.1"]),
    Bad("--set unclosed array", "--set domain.upper=[1, 2: '[1, 2' is not a valid TOML value",
        sets=["domain.upper=[1, 2"]),
    Bad("--set unknown key", "--set numerics.poison=pyamg: unknown key 'numerics.poison' (did you mean "
                             "'numerics.poisson'?)", sets=["numerics.poison=pyamg"]),
    Bad("--set unknown table", "unknown key 'outptu' (did you mean 'output'?)", sets=["outptu.interval=1"]),
    Bad("--set wrong type", 'time.end = "soon": must be a number (s) (set by --set)', sets=["time.end=soon"]),
    Bad("--set into a value", "'grid.dx' is a value, not a table: it has no key 'x'", sets=["grid.dx.x=1"]),
    Bad("--set past the list", "'probes' has 5 entries (indices 0..4): no index 9", sets=["probes.9.name=x"]),
]


@pytest.fixture
def solver_calls(monkeypatch):
    """A stand-in solver module: records calls (there must be none for bad input)."""
    calls = []

    def run_case(case, out_dir, progress=True, resume=False):
        calls.append(case)
        return {"steps": 0}

    module = types.ModuleType("hydroelastic.simulation")
    module.run_case = run_case

    class Interrupted(Exception):
        checkpoint = None
    module.Interrupted = Interrupted
    monkeypatch.setitem(sys.modules, "hydroelastic.simulation", module)
    return calls


def _case_argument(bad: Bad, tmp_path: Path) -> str:
    """Write the case file (or make the special CASE) and return the CASE argument."""
    if bad.case == "<dir>":
        (tmp_path / "cases").mkdir()
        return str(tmp_path / "cases")
    if bad.case == "<rundir>":
        (tmp_path / "runs" / "mine").mkdir(parents=True)
        (tmp_path / "runs" / "mine" / "case.toml").write_text(DAM)
        return str(tmp_path / "runs" / "mine")
    if bad.case == "<missing>":
        return str(tmp_path / "nowhere" / "case.toml")
    if bad.case is not None:
        return bad.case
    path = tmp_path / "case.toml"
    content = DAM if bad.text is None else bad.text
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return str(path)


@pytest.mark.parametrize("bad", BAD, ids=[b.id for b in BAD])
def test_bad_input_answers_one_clear_line(bad, tmp_path, capsys, solver_calls):
    argv = ["run", _case_argument(bad, tmp_path), "--out", str(tmp_path / "out"), "--quiet"]
    for item in bad.sets:
        argv += ["--set", item]
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    assert code == 1, f"exit code {code}, stderr:\n{err}"
    assert solver_calls == []
    lines = [line for line in err.splitlines() if line.strip()]
    assert 1 <= len(lines) <= bad.lines, err
    assert all(line.startswith("error: ") for line in lines), err
    for fragment in [bad.expect] if isinstance(bad.expect, str) else bad.expect:
        assert fragment in err, f"expected {fragment!r} in:\n{err}"


def test_the_table_is_large_and_every_edit_changes_the_case():
    assert len(BAD) >= 40
    assert len({b.id for b in BAD}) == len(BAD)
    for bad in BAD:
        assert bad.text != DAM or bad.sets or bad.case, bad.id


def test_the_unedited_case_runs(tmp_path, capsys, solver_calls):
    """The control: dam-break itself passes, so each entry above fails for its one change."""
    path = tmp_path / "case.toml"
    path.write_text(DAM)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert len(solver_calls) == 1 and solver_calls[0].cells == (120, 60, 1)


@pytest.mark.parametrize("text", [
    "\ufeff" + DAM,                                                                # a byte-order mark
    edit(WATER_REGION, 'shape = "box"\nlower = [-1.0, -1.0]\nupper = [0.05715, 0.1143]'),  # reaching past the walls
    edit(r"^interval = \S+", "interval = 1.0"),                                    # output interval beyond time.end
], ids=["byte-order mark", "region partly outside", "interval after end"])
def test_accepted_edge_cases(text, tmp_path, capsys, solver_calls):
    path = tmp_path / "case.toml"
    path.write_bytes(text.encode("utf-8"))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0, capsys.readouterr().err
    assert len(solver_calls) == 1

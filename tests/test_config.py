"""Case files: the schema, the loader, --set overrides and one-line error messages."""
from __future__ import annotations

import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydroelastic.config.loader import (CaseError, apply_overrides, builtin_case_text, builtin_cases, case_summary,
                                         dump_case, load_case, loads_case, validate_case)
from hydroelastic.config.schema import Case, WallBoundarySpec

BASE = """\
name = "base"
description = "a small valid case\\nsecond line"

[domain]
dimension = 2
lower = [0.0, 0.0]
upper = [1.0, 0.5]

[grid]
dx = 0.05

[time]
end = 0.1

[[fluids]]
name = "air"
phase = "gas"
density = 1.2
viscosity = 1.8e-5
sound_speed = 340.0

[[fluids]]
name = "water"
phase = "liquid"
density = 1000.0
viscosity = 1e-3

[[regions]]
phase = "liquid"
shape = "box"
lower = [0.0, 0.0]
upper = [0.25, 0.25]

[[probes]]
name = "p"
quantity = "pressure"
point = [0.1, 0.1]
"""


AIR = """[[fluids]]
name = "air"
phase = "gas"
density = 1.2
viscosity = 1.8e-5
sound_speed = 340.0

"""
LIQUID_ONLY = BASE.replace(AIR, "")


def base_dict() -> dict:
    """The base case as a dict."""
    return tomllib.loads(BASE)


# ---------------------------------------------------------------------------------------- valid cases
@pytest.mark.parametrize("name", ["dam-break", "hydrostatic", "lid-driven-cavity"])
def test_builtin_cases_load(name):
    case = load_case(name)
    assert isinstance(case, Case)
    assert name in builtin_cases()
    assert case_summary(name) and "\n" not in case_summary(name)
    assert case.expected_runtime


def test_builtin_case_details():
    dam = load_case("dam-break")
    assert dam.cells == (120, 60, 1)
    assert [p.name for p in dam.probes] == ["front", "height_left", "p_bottom_left", "liquid_volume",
                                            "kinetic_energy"]
    assert dam.phases["gas"].sound_speed == 340.0 and dam.phases["liquid"].density == 1000.0
    assert dam.output.fields_interval == 0.025
    assert load_case("hydrostatic").cells == (50, 100, 1)
    assert load_case("hydrostatic").boundaries.y_high.type == "outflow"
    cavity = load_case("lid-driven-cavity")
    assert cavity.cells == (64, 64, 1) and cavity.numerics.les is False
    assert cavity.domain.gravity == [0.0, 0.0] and cavity.boundaries.y_high.velocity == [1.0, 0.0]


def test_liquid_only_case():
    case = loads_case(LIQUID_ONLY)
    assert list(case.phases) == ["liquid"]


def test_defaults_are_filled():
    case = loads_case(BASE)
    assert case.domain.gravity == [0.0, -9.81]
    assert case.boundaries.x_low == WallBoundarySpec(slip=True)
    assert case.boundaries.z_low is None
    assert case.output.fields_interval == pytest.approx(0.1)
    assert case.time.cfl == 0.25 and case.numerics.poisson == "mgpcg"


def test_3d_defaults():
    data = base_dict()
    data["domain"].update(dimension=3, lower=[0, 0, 0], upper=[1, 0.5, 0.5])
    data["regions"][0].update(lower=[0, 0, 0], upper=[0.2, 0.2, 0.2])
    data["probes"][0]["point"] = [0.1, 0.1, 0.1]
    case = validate_case(data)
    assert case.domain.gravity == [0.0, 0.0, -9.81]
    assert case.cells == (20, 10, 10)
    assert case.boundaries.z_high == WallBoundarySpec(slip=True)
    assert loads_case(dump_case(case)) == case


@pytest.mark.parametrize("name", ["dam-break", "hydrostatic", "lid-driven-cavity"])
def test_round_trip_builtin(name):
    case = load_case(name)
    assert loads_case(dump_case(case)) == case


def test_round_trip_rich_case(tmp_path):
    # an open boundary needs the dam-break case's closed-tank volume correction off
    case = load_case("dam-break", ["numerics.phi_volume_correction=false",
                                   "boundaries.x_low.type=inflow", "boundaries.x_low.table=[[0, 0, 0], [1, 0.5, 0]]",
                                   "boundaries.x_high.type=outflow", "boundaries.x_high.pressure=12.5",
                                   'regions.1.phase="gas"', 'regions.1.shape="circle"',
                                   "regions.1.center=[0.02, 0.05]", "regions.1.radius=0.01",
                                   "regions.1.velocity=[0.1, -0.2]", "numerics.threads=2",
                                   'description="line one\nline two \\"quoted\\""'])
    path = tmp_path / "case.toml"
    path.write_text(dump_case(case))
    again = load_case(path)
    assert again == case
    assert again.boundaries.x_low.table == [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]]


def test_absorbing_open_lid_reaches_the_model():
    """An open lid set to absorb the spray (Outflow absorb_liquid) reaches the model; a plain outflow face does not."""
    from hydroelastic.cases.builder import boundary_conditions
    from hydroelastic.grid.boundary import Outflow
    lid = boundary_conditions(load_case("cylinder-entry", ["boundaries.y_high.absorb_liquid=true"])).faces[1][1]
    assert isinstance(lid, Outflow) and lid.absorb_liquid and lid.pressure == 0.0
    for name in ("hydrostatic", "cylinder-entry"):
        plain = boundary_conditions(load_case(name)).faces[1][1]
        assert isinstance(plain, Outflow) and not plain.absorb_liquid


def test_overrides():
    case = load_case("dam-break", ["fluids.1.density=998", "boundaries.y_high.type=outflow", "time.end=0.01",
                                   "numerics.phi_volume_correction=false",
                                   "numerics.les=false", 'name="dam-small"', "expected_runtime=two seconds"])
    assert case.fluids[1].density == 998.0
    assert case.boundaries.y_high.type == "outflow" and case.boundaries.y_high.pressure == 0.0
    assert case.time.end == 0.01 and case.numerics.les is False
    assert case.name == "dam-small" and case.expected_runtime == "two seconds"


def test_override_creates_missing_tables():
    case = loads_case(BASE, overrides=["numerics.smagorinsky=0.1", "boundaries.y_high.slip=false",
                                       "probes.1.name=ke", "probes.1.quantity=kinetic_energy"])
    assert case.numerics.smagorinsky == 0.1
    assert case.boundaries.y_high == WallBoundarySpec(slip=False)
    assert case.probes[1].quantity == "kinetic_energy"


def test_apply_overrides_returns_keys():
    data = base_dict()
    assert apply_overrides(data, ["grid.dx=0.1", "time.cfl = 0.5"]) == {"grid.dx", "time.cfl"}
    assert data["grid"]["dx"] == 0.1 and data["time"]["cfl"] == 0.5


# ---------------------------------------------------------------------------------------- bad inputs
def _replace(old: str, new: str) -> str:
    """The base TOML with one piece of text replaced."""
    assert old in BASE
    return BASE.replace(old, new)


BAD = [
    ("negative dx", "set", ["grid.dx=-0.01"], "grid.dx = -0.01: must be greater than 0 (m)"),
    ("unknown key", "toml", _replace("end = 0.1", "end = 0.1\ncfll = 0.3"),
     "unknown key 'time.cfll' (did you mean 'time.cfl'?)"),
    ("wrong type", "toml", _replace("end = 0.1", 'end = "soon"'), 'time.end = "soon": must be a number (s)'),
    ("wrong type bool", "set", ["numerics.les=yes"], 'numerics.les = "yes": must be true or false'),
    ("vector length", "toml", _replace("upper = [0.25, 0.25]", "upper = [0.25, 0.25, 0.1]"),
     "regions.0.upper = [0.25, 0.25, 0.1]: needs 2 components"),
    ("gravity length", "set", ["domain.gravity=[0, 0, -9.81]"], "domain.gravity = [0.0, 0.0, -9.81]: needs 2 components"),
    ("periodic one side", "set", ["boundaries.x_low.type=periodic"],
     "periodic must be set on both x_low and x_high"),
    ("sound speed on liquid", "set", ["fluids.1.sound_speed=1500"],
     "fluids.1.sound_speed = 1500.0: only a gas may have a sound speed"),
    ("probe outside", "set", ["probes.0.point=[2.0, 0.1]"], "probes.0.point = [2.0, 0.1]: outside the domain"),
    ("duplicate probes", "set", ['probes.1.name="p"', "probes.1.quantity=max_speed"],
     'probes.1.name = "p": duplicate probe name'),
    ("region missing radius", "set", ['regions.1.phase="gas"', 'regions.1.shape="circle"', "regions.1.center=[0.5, 0.2]"],
     "regions.1.radius: missing: shape 'circle' needs center, radius"),
    ("z boundary in 2D", "set", ["boundaries.z_low.type=wall"], "boundaries.z_low: z boundaries exist only in 3D"),
    ("non-integer cells", "set", ["grid.dx=0.03"], "not whole multiples of dx"),
    ("dx suggestion", "set", ["grid.dx=0.03"], "try dx = 0.02941176471 (34 x 17 cells)"),
    ("bodies", "toml", BASE + '\n[[bodies]]\nname = "b"\nkind = "rigid"\nshape = "circle"\ncenter = [0.5, 0.2]\n'
     'radius = 0.1\ndensity = 500.0\n', "missing required key 'bodies.0.spacing' (particle spacing"),
    ("syntax error", "toml", _replace("dx = 0.05", "dx = = 0.05"), "TOML syntax error"),
    ("syntax error line", "toml", _replace("dx = 0.05", "dx = = 0.05"), "line 10"),
    ("missing file", "file", "no/such/case.toml", "case file no/such/case.toml: file not found"),
    ("unknown builtin", "file", "dam-brake", "unknown case 'dam-brake' (did you mean 'dam-break'?)"),
    ("set unknown key", "set", ["grid.dxx=0.1"], "--set grid.dxx=0.1: unknown key 'grid.dxx' (did you mean 'grid.dx'?)"),
    ("set unknown table", "set", ["gird.dx=0.1"], "unknown key 'gird' (did you mean 'grid'?)"),
    ("set no equals", "set", ["grid.dx"], "--set grid.dx: expected key=value"),
    ("set list needs index", "set", ["fluids.density=3"], "address an entry by index, e.g. 'fluids.0.density'"),
    ("set index out of range", "set", ["fluids.7.density=3"], "'fluids' has 2 entries (indices 0..1): no index 7"),
    ("literal", "set", ["fluids.0.phase=plasma"], "fluids.0.phase = \"plasma\": must be 'gas' or 'liquid'"),
    ("one per phase", "toml", _replace("sound_speed = 340.0\n", "").replace('phase = "gas"', 'phase = "liquid"'),
     "a second liquid: at most one fluid per phase"),
    ("missing section", "toml", _replace("[time]\nend = 0.1\n", ""), "missing required key 'time'"),
    ("missing key", "toml", _replace("end = 0.1", "cfl = 0.2"), "missing required key 'time.end'"),
    ("cfl range", "set", ["time.cfl=1.5"], "time.cfl = 1.5: must be at most 1"),
    ("upper below lower", "set", ["domain.upper=[1.0, -1.0]"], "upper y (-1 m) must exceed lower y (0 m)"),
    ("inflow needs one", "set", ["boundaries.x_low.type=inflow"], "an inflow needs either velocity or table"),
    ("global probe point", "set", ["probes.0.quantity=max_speed"], "'max_speed' is a global quantity"),
    ("point probe without point", "toml", _replace("point = [0.1, 0.1]\n", ""), "'pressure' needs a point"),
    ("wall normal velocity", "set", ["boundaries.y_high.velocity=[0.0, 1.0]"], "a wall moves only along itself"),
    ("unknown boundary type", "set", ["boundaries.x_low.type=door"], "type must be one of 'wall', 'inflow'"),
    ("too many cells", "set", ["grid.max_cells=100"], "gives 200 cells, more than grid.max_cells = 100"),
    ("nan", "set", ["time.end=nan"], "time.end = nan: must be a finite number (s)"),
    ("dimension float", "set", ["domain.dimension=2.0"], "domain.dimension = 2.0: must be the integer 2 or 3"),
    ("velocity_z in 2D", "set", ["probes.0.quantity=velocity_z"], "velocity_z exists only in 3D"),
    ("region phase undefined", "toml", LIQUID_ONLY.replace('phase = "liquid"\nshape', 'phase = "gas"\nshape'),
     'regions.0.phase = "gas": no gas is defined in [[fluids]]'),
    ("probe name pattern", "set", ['probes.0.name="a b"'], 'probes.0.name = "a b": may use only letters'),
    ("min_dt above max_dt", "set", ["time.min_dt=0.5"], "must be smaller than time.max_dt"),
]


def _load_bad(kind, payload, tmp_path):
    """Load one bad input the way a user would."""
    if kind == "set":
        path = tmp_path / "base.toml"
        path.write_text(BASE)
        return load_case(path, payload)
    if kind == "toml":
        path = tmp_path / "bad.toml"
        path.write_text(payload)
        return load_case(path)
    return load_case(payload)


@pytest.mark.parametrize("label, kind, payload, expected", BAD, ids=[b[0] for b in BAD])
def test_bad_input_one_line(label, kind, payload, expected, tmp_path):
    with pytest.raises(CaseError) as info:
        _load_bad(kind, payload, tmp_path)
    message = str(info.value)
    assert expected in message
    assert "\n" not in message, message
    assert len(info.value.problems) == 1


def test_bad_input_table_is_large():
    assert len(BAD) >= 15


def test_message_names_the_file(tmp_path):
    with pytest.raises(CaseError, match=r"^case file dam-break.toml: grid.dx = -0.01: must be greater than 0 \(m\)"):
        load_case("dam-break", ["grid.dx=-0.01"])


def test_several_problems_give_several_lines():
    with pytest.raises(CaseError) as info:
        loads_case(BASE, overrides=["grid.dx=-1", "time.end=0", "numerics.smagorinsky=2"])
    assert len(info.value.problems) == 3
    assert str(info.value).count("\n") == 2


def test_not_a_directory(tmp_path):
    with pytest.raises(CaseError, match="is a directory"):
        load_case(tmp_path)


def test_show_text_is_the_file():
    assert builtin_case_text("dam-break") == builtin_cases()["dam-break"].read_text()
    with pytest.raises(CaseError, match="unknown case"):
        builtin_case_text("nope")


# ---------------------------------------------------------------------------------------- fuzzing
SCALARS = st.one_of(st.booleans(), st.integers(min_value=-10**20, max_value=10**20),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                    st.sampled_from([0, 1, 2, 3, -1, 0.0, 1e-9, 1e9, "gas", "liquid", "wall", "periodic", "inflow",
                                     "outflow", "circle", "box", "sphere", "polygon", "half-space", "pressure",
                                     "liquid_front", "max_speed", "velocity_z"]))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=8)
KEYS = st.one_of(st.text(max_size=8), st.sampled_from(
    ["type", "velocity", "table", "radius", "center", "points", "point", "normal", "lower", "upper", "z_low",
     "z_high", "sound_speed", "gravity", "dx", "end", "fields_interval", "threads", "name", "phase", "shape"]))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_mutations_load_or_raise_case_error(data):
    case = base_dict()
    for _ in range(data.draw(st.integers(1, 3))):
        node = case
        while isinstance(node, (dict, list)) and node and data.draw(st.booleans()):
            key = data.draw(st.sampled_from(list(node) if isinstance(node, dict) else range(len(node))))
            if not isinstance(node[key], (dict, list)):
                break
            node = node[key]
        op = data.draw(st.sampled_from(["set", "add", "delete"]))
        if isinstance(node, dict):
            if op == "delete" and node:
                del node[data.draw(st.sampled_from(list(node)))]
            elif op == "add" or not node:
                node[data.draw(KEYS)] = data.draw(VALUES)
            else:
                node[data.draw(st.sampled_from(list(node)))] = data.draw(VALUES)
        elif isinstance(node, list):
            if op == "delete" and node:
                node.pop(data.draw(st.integers(0, len(node) - 1)))
            elif op == "add" or not node:
                node.append(data.draw(VALUES))
            else:
                node[data.draw(st.integers(0, len(node) - 1))] = data.draw(VALUES)
    try:
        result = validate_case(case)
    except CaseError as exc:
        assert str(exc) and all(line.startswith("case file ") for line in exc.problems)
    else:
        assert isinstance(result, Case)
        assert loads_case(dump_case(result)) == result


OVERRIDE_KEYS = st.sampled_from(["grid.dx", "time.end", "fluids.0.density", "fluids.1", "fluids.2.name",
                                 "boundaries.x_low.type", "boundaries.y_high.velocity", "regions.0.shape",
                                 "probes.0", "probes.0.point.1", "domain", "numerics.threads", "bodies.0.x",
                                 "output.fields_interval", "name", "grid.dx.more", "", "a..b", "regions.x"])


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.one_of(OVERRIDE_KEYS, st.text(max_size=10)),
                          st.one_of(st.text(max_size=10), st.sampled_from(["1", "-1", "[0, 1]", "true", "{a = 1}",
                                                                           '"x"', "nan", "[[0,1,0]]", "periodic"]))),
                max_size=3))
def test_random_overrides_load_or_raise_case_error(pairs):
    try:
        loads_case(BASE, overrides=[f"{k}={v}" for k, v in pairs])
    except CaseError as exc:
        assert str(exc)


# ----------------------------------------------------------------------------- one source for every setting
def test_every_model_setting_has_a_case_key_with_the_same_default():
    # config/numerics.py is the one source: a Model setting without a key could not be set from a case file,
    # and a different default would make a Model built in Python differ from the same case run from a file
    import dataclasses

    from hydroelastic.cases.builder import DERIVED_NUMERICS, model_numerics
    from hydroelastic.config.numerics import NumericsSpec
    from hydroelastic.model import Numerics

    spec = NumericsSpec()
    settings = [f for f in dataclasses.fields(Numerics) if f.name not in DERIVED_NUMERICS]
    missing = [f.name for f in settings if f.name not in NumericsSpec.model_fields]
    assert not missing, f"Model settings without a [numerics] key: {missing}"
    assert {f.name: f.default for f in settings} == {f.name: getattr(spec, f.name) for f in settings}
    assert model_numerics(spec) == Numerics()
    # and each key reaches the Model: a case's non-default value arrives unchanged
    changed = NumericsSpec(body_slip=True, elastic_predictor=False, body_velocity_after_step=False, seed=7,
                           poisson_rtol=1e-6, phi_scheme="thinc")
    numerics = model_numerics(changed)
    assert (numerics.body_slip, numerics.elastic_predictor, numerics.body_velocity_after_step, numerics.seed,
            numerics.poisson_rtol, numerics.phi_scheme) == (True, False, False, 7, 1e-6, "thinc")


def test_the_validation_cases_load():
    # the case files under validation/cases are run by hand (docs/notes): they must stay valid as the schema moves
    from pathlib import Path

    from hydroelastic.config.loader import load_case
    cases = sorted((Path(__file__).parents[1] / "validation" / "cases").glob("*.toml"))
    assert cases
    for path in cases:
        case = load_case(str(path))
        assert case.bodies or case.fluids, path.name

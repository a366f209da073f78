"""Fuzzing the case-file loader: whatever the text, ``loads_case`` returns a Case or raises CaseError.

Three kinds of input, all through the text front door (``loads_case``), as a user's file would come:

* random TOML documents (random tables, arrays, dates, numbers, strings, dumped with tomli_w);
* structural mutations of the built-in cases (``src/hydroelastic/cases/*.toml``): values of the wrong
  type, deleted keys, unknown keys, out-of-range and non-finite numbers, tables where values belong and
  values where tables belong, tables moved into other tables, entries of arrays of tables dropped or
  duplicated;
* text mutations of the built-in files (lines deleted, duplicated or swapped, bytes inserted, the file
  cut short) and random ``--set`` overrides on them.

A Case that loads must also survive what ``hydroelastic run`` does with it before the solver starts:
``case.cells``, ``dump_case`` and reloading the dump.  A CaseError must have one line per problem, each
starting with ``case file``.  The profile is derandomized (the same examples every run) and small enough
for the whole file to take a few seconds (``HYDROELASTIC_FUZZ_EXAMPLES=N`` runs N fresh examples a test).
"""
from __future__ import annotations

import copy
import datetime as dt
import math
import os
import re
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydroelastic.config.loader import (CaseError, builtin_case_text, builtin_cases, dump_case, load_case,
                                         loads_case)
from hydroelastic.config.schema import Case

NAMES = sorted(builtin_cases())
TEXTS = {name: builtin_case_text(name) for name in NAMES}
DATA = {name: tomllib.loads(text) for name, text in TEXTS.items()}

# HYDROELASTIC_FUZZ_EXAMPLES=5000 fuzzes longer, with fresh random examples each run
_LONG = int(os.environ.get("HYDROELASTIC_FUZZ_EXAMPLES", "0"))
FUZZ = settings(max_examples=_LONG or 100, deadline=None, derandomize=not _LONG, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


def _raw_pydantic(line: str) -> bool:
    """Whether a message line is pydantic's own wording rather than the loader's (a gap in the messages)."""
    return any(w in line for w in ("Input should", "Unable to parse", "input_value", "pydantic", "Value error,"))


def check(text: str, overrides=()) -> None:
    """The property: a Case (that dumps and reloads to itself) or a CaseError of 'case file' lines."""
    try:
        case = loads_case(text, label="fuzz.toml", overrides=overrides)
    except CaseError as exc:
        assert exc.problems and all(line.startswith("case file fuzz.toml") for line in exc.problems), exc.problems
        assert all("\n" not in line for line in exc.problems)
        assert all(not _raw_pydantic(line) for line in exc.problems), exc.problems
        assert "Traceback" not in str(exc)
        return
    assert isinstance(case, Case)
    nx, ny, nz = case.cells
    assert min(nx, ny, nz) >= 1
    again = loads_case(dump_case(case), label="dump")
    assert again == case


# ---------------------------------------------------------------------------------------- values
KEYWORDS = ["type", "name", "phase", "shape", "quantity", "dimension", "lower", "upper", "dx", "end", "cfl",
            "max_dt", "min_dt", "density", "viscosity", "sound_speed", "center", "radius", "point", "points",
            "velocity", "slip", "x_low", "y_high", "z_low", "interval", "fields_interval", "threads", "gravity",
            "normal", "bodies", "fluids", "regions", "probes", "grid", "domain", "time", "output", "numerics"]
WORDS = ["gas", "liquid", "solid", "wall", "periodic", "inflow", "outflow", "box", "circle", "sphere",
         "polygon", "half-space", "pressure", "liquid_front", "liquid_height", "max_speed", "velocity_z",
         "", " ", "dam-break", "a" * 300, "\u00e9\u00e8", "\x00", "\n"]
NUMBERS = st.one_of(
    st.sampled_from([0, 1, 2, 3, 4, -1, -0.0, 0.0, 1e-300, 5e-324, 1e300, 1.7976931348623157e308, 2**63, -2**63,
                     2**64 + 1, 10**400, math.inf, -math.inf, math.nan, 0.5, 1e-9, 1e9, 0.0028575, 120]),
    st.integers(min_value=-10**30, max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
)
SCALARS = st.one_of(
    NUMBERS, st.booleans(), st.sampled_from(WORDS), st.text(max_size=10),
    st.datetimes(min_value=dt.datetime(1, 1, 1), max_value=dt.datetime(9999, 12, 31)),
    st.dates(), st.times(),
)
KEYS = st.one_of(st.sampled_from(KEYWORDS), st.text(max_size=8))
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(KEYS, inner, max_size=4)),
    max_leaves=10,
)


def dumps(doc: dict) -> str | None:
    """TOML text of a document, or None when tomli_w cannot write it (e.g. a key it refuses)."""
    try:
        return tomli_w.dumps(doc)
    except (TypeError, ValueError):
        return None


# ---------------------------------------------------------------------------------------- random documents
@FUZZ
@given(st.dictionaries(KEYS, VALUES, max_size=8))
def test_random_toml_documents(doc):
    text = dumps(doc)
    if text is not None:
        check(text)


@FUZZ
@given(st.text(max_size=200))
def test_random_text(text):
    check(text)


@FUZZ
@given(st.sampled_from(NAMES), st.dictionaries(st.sampled_from(list(DATA["dam-break"]) + KEYWORDS[:10]), VALUES,
                                               max_size=4))
def test_builtin_case_with_tables_replaced(name, replacement):
    doc = copy.deepcopy(DATA[name])
    doc.update(replacement)
    text = dumps(doc)
    if text is not None:
        check(text)


# ---------------------------------------------------------------------------------------- structural mutations
def _containers(node, path=()):
    """Every (path, table or list) in a document, the root first."""
    yield path, node
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        if isinstance(value, (dict, list)):
            yield from _containers(value, (*path, key))


def _wrong_type(value):
    """Strategy: a value of another kind than ``value`` (or an out-of-range one of the same kind)."""
    if isinstance(value, bool):
        return st.one_of(NUMBERS, st.sampled_from(WORDS), st.just([value]))
    if isinstance(value, (int, float)):
        return st.one_of(NUMBERS, st.just(-value), st.just(value * 1e12), st.just(str(value)),
                         st.just([value]), st.just({"value": value}), st.booleans())
    if isinstance(value, str):
        return st.one_of(st.sampled_from(WORDS), st.text(max_size=12), NUMBERS, st.just([value]),
                         st.just({"type": value}))
    if isinstance(value, list):
        return st.one_of(st.just(value[:-1]), st.just(value + value), st.just(value[:1] * 5), st.just([]),
                         st.just([value]), st.lists(NUMBERS, max_size=4), SCALARS, st.just(dict(enumerate(value))))
    if isinstance(value, dict):
        return st.one_of(st.just({}), SCALARS, st.just([value]), st.just([value, value]), st.just(list(value)),
                         st.just({"type": "wall", **value}), st.just({"type": "periodic"}))
    return VALUES


@FUZZ
@given(st.sampled_from(NAMES), st.data())
def test_mutated_builtin_cases(name, data):
    doc = copy.deepcopy(DATA[name])
    for _ in range(data.draw(st.integers(1, 4), label="mutations")):
        containers = list(_containers(doc))
        _, node = data.draw(st.sampled_from(containers), label="where")
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        op = data.draw(st.sampled_from(["retype", "delete", "insert", "nest", "move", "duplicate"]), label="op")
        if not keys:
            op = "insert"
        if op == "insert":
            if isinstance(node, dict):
                node[data.draw(KEYS, label="new key")] = data.draw(VALUES, label="new value")
            else:
                node.append(data.draw(VALUES, label="new item"))
            continue
        key = data.draw(st.sampled_from(keys), label="key")
        if op == "retype":
            node[key] = data.draw(_wrong_type(node[key]), label="value")
        elif op == "delete":
            del node[key]
        elif op == "nest":  # one level too deep: the value inside a table or a list of itself
            node[key] = data.draw(st.sampled_from([{"value": node[key]}, [node[key]], {str(key): node[key]}]))
        elif op == "move":  # a table or value moved into another table
            value = node.pop(key) if isinstance(node, dict) else node.pop(key)
            _, target = data.draw(st.sampled_from(list(_containers(doc))), label="target")
            if isinstance(target, dict):
                target[str(key)] = value
            else:
                target.append(value)
        elif op == "duplicate" and isinstance(node, list):
            node.append(copy.deepcopy(node[key]))
        elif op == "duplicate":
            node[f"{key}_2"] = copy.deepcopy(node[key])
    text = dumps(doc)
    if text is not None:
        check(text)


# ---------------------------------------------------------------------------------------- text mutations
@FUZZ
@given(st.sampled_from(NAMES), st.data())
def test_text_mutations_of_builtin_cases(name, data):
    lines = TEXTS[name].splitlines(keepends=True)
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        op = data.draw(st.sampled_from(["delete", "duplicate", "swap", "insert", "cut", "replace"]), label="op")
        i = data.draw(st.integers(0, max(len(lines) - 1, 0)), label="line")
        if not lines:
            lines = [data.draw(st.text(max_size=20))]
        elif op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = data.draw(st.integers(0, len(lines) - 1), label="other line")
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "insert":
            pos = data.draw(st.integers(0, len(lines[i])), label="column")
            piece = data.draw(st.one_of(st.sampled_from(["[", "]", "=", '"', "#", "\n", ".", ",", "[[x]]\n",
                                                         "{", "}", "1e999", "-", "nan", "x = 1\n"]),
                                        st.text(max_size=4)), label="piece")
            lines[i] = lines[i][:pos] + piece + lines[i][pos:]
        elif op == "cut":
            text = "".join(lines)
            pos = data.draw(st.integers(0, len(text)), label="cut at")
            lines = text[:pos].splitlines(keepends=True)
        else:  # replace the value after '=' on a line
            if "=" in lines[i]:
                head = lines[i].split("=", 1)[0]
                value = data.draw(st.sampled_from(["0", "-1", "1e308", "nan", "-inf", "true", '"x"', "[]",
                                                   "[1, 2, 3, 4]", "{}", '{ type = "inflow" }', "2026-01-01",
                                                   "12:00:00", "[[1], [2]]", "0x10", "1_000"]), label="value")
                lines[i] = f"{head}= {value}\n"
    check("".join(lines))


OVERRIDE_KEYS = st.one_of(st.sampled_from([
    "grid.dx", "time.end", "time.cfl", "domain.dimension", "domain.upper", "domain.upper.0", "domain.gravity",
    "fluids.0.density", "fluids.1.phase", "fluids.2", "fluids.2.name", "regions.0.shape", "regions.0.radius",
    "regions.5", "boundaries.x_low.type", "boundaries.x_low.velocity", "boundaries.z_low.type",
    "boundaries.y_high", "probes.0.point", "probes.0.point.5", "probes.9.name", "output.interval",
    "output.checkpoint_keep", "numerics.threads", "numerics.les", "bodies.0", "name", "name.x", "x.y.z",
    "grid", "time", "fluids", "0", "fluids.-1.density", "fluids.00.density",
    "preset", "presets", "presets.quick", "presets.quick.grid.dx", "bodies.0.spacing", "bodies.0.kind",
    "bodies.0.shape", "bodies.0.material", "bodies.1", "bodies.0.ring_gauges.count", "bodies.0.dofs",
]), st.text(max_size=12))
OVERRIDE_VALUES = st.one_of(st.sampled_from([
    "0", "-1", "2", "3", "1e-12", "1e308", "nan", "inf", "true", '"x"', "[]", "[0, 1]", "[0, 1, 2]", "[[0, 1]]",
    "{}", '{ type = "outflow" }', '{ type = "periodic" }', "periodic", "gas", "circle", "2026-01-01", "{a = 1}",
    "[", "{", '"', "'", "quick", "paper", "rigid", "elastic", "annulus", "pvc", '{ "grid.dx" = 0.01 }',
]), st.text(max_size=10))


@FUZZ
@given(st.sampled_from(NAMES), st.lists(st.tuples(OVERRIDE_KEYS, OVERRIDE_VALUES), min_size=1, max_size=4))
def test_random_overrides_on_builtin_cases(name, pairs):
    check(TEXTS[name], overrides=[f"{k}={v}" for k, v in pairs])


@FUZZ
@given(st.binary(max_size=300), st.sampled_from(NAMES), st.integers(0, 10**6))
def test_random_bytes_in_a_case_file(blob, name, where):
    """A file of any bytes (not UTF-8, a BOM, NULs, a binary splice into a real case) through load_case."""
    import tempfile

    raw = TEXTS[name].encode("utf-8")
    at = where % (len(raw) + 1)
    for data in (blob, raw[:at] + blob + raw[at:]):
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "fuzz.toml"
            path.write_bytes(data)
            try:
                case = load_case(path)
            except CaseError as exc:
                assert exc.problems and all(line.startswith(f"case file {path}") for line in exc.problems)
                assert all(not _raw_pydantic(line) for line in exc.problems), exc.problems
            else:
                assert isinstance(case, Case)


# ---------------------------------------------------------------------------------------- explicit edge cases
DAM = TEXTS["dam-break"]
# Inputs worth keeping as fixed examples: (what replaces the first line matching the pattern, expected message).
EDGES = [
    (r"^dimension = .*$", "dimension = 100000000000000000000000000000", "domain.dimension = 1000"),  # found: raw
    (r"^dimension = .*$", "dimension = 9223372036854775808", "is too large"),  # 2**63: pydantic's raw text before
    (r"^dx = .*$", "dx = 1979-05-27", "grid.dx = 1979-05-27: must be a number"),
    (r"^cfl = .*$", "cfl = 12:00:00", "time.cfl = 12:00:00: must be a number"),
    (r"^end = .*$", "end = nan", "time.end = nan: must be a finite number"),
    (r"^end = .*$", "end = -inf", "time.end = -inf: must be a finite number"),
    (r"^dx = .*$", "dx = 5e-324", "more than grid.max_cells"),
    (r"^\[grid\]$", "[grid.dx]", "grid.dx: must be a number"),
    (r"^\[domain\]$", "[[domain]]", "must be a table"),
    (r"^name = .*$", "name = [\"dam-break\"]", "name = [\"dam-break\"]: must be a string"),
]

# Found: a body's spacing of 1e308 made a cross-check overflow (OverflowError escaped the loader).
FOUND_OVERRIDES = [("cylinder-entry", ["bodies.0.spacing=1e308"]), ("cylinder-entry", ["bodies.0.outer_radius=1e308"])]


@pytest.mark.parametrize("name, overrides", [f for f in FOUND_OVERRIDES if f[0] in TEXTS] or
                         [pytest.param("-", [], marks=pytest.mark.skip(reason="case not present"))])
def test_found_overrides_are_case_errors(name, overrides):
    with pytest.raises(CaseError) as info:
        loads_case(TEXTS[name], label="fuzz.toml", overrides=overrides)
    assert all(line.startswith("case file fuzz.toml") for line in info.value.problems)


@pytest.mark.parametrize("pattern, line, expect", EDGES, ids=[e[1][:40] for e in EDGES])
def test_edge_inputs_are_one_line_case_errors(pattern, line, expect):
    text, n = re.subn(pattern, lambda _m: line, DAM, count=1, flags=re.MULTILINE)
    assert n == 1
    with pytest.raises(CaseError) as info:
        loads_case(text, label="fuzz.toml")
    assert any(expect in p for p in info.value.problems), info.value.problems
    assert all(not _raw_pydantic(p) for p in info.value.problems), info.value.problems


# ---------------------------------------------------------------------------------------- every number, extreme
EXTREMES = [1e308, -1e308, 5e-324, -5e-324, 0, -0.0, math.nan, math.inf, -math.inf, 2**63, -10**30]


def _numeric_leaves(node, path=()):
    """Paths of every number in a document (lists of numbers included, entry by entry)."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            yield (*path, key)
        elif isinstance(value, (dict, list)):
            yield from _numeric_leaves(value, (*path, key))


@pytest.mark.parametrize("name", NAMES)
def test_every_number_of_the_builtin_cases_at_extremes(name):
    """Each number of each built-in case, one at a time, set to an extreme value: Case or CaseError."""
    for path in _numeric_leaves(DATA[name]):
        for value in EXTREMES:
            doc = copy.deepcopy(DATA[name])
            node = doc
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = value
            check(tomli_w.dumps(doc))


# ---------------------------------------------------------------------------------------- found by the fuzzer
@pytest.mark.parametrize("name", NAMES)
def test_every_builtin_case_dumps_and_reloads(name):
    """Found: a case with dotted keys in a table (cylinder-entry's [presets], ``"grid.dx" = ...``) was dumped
    with the keys unquoted, so case.toml of its run read back as nested tables and failed to load."""
    check(TEXTS[name])


@FUZZ
@given(st.dictionaries(st.text(max_size=12), st.one_of(st.integers(-5, 5), st.text(max_size=4)), max_size=4))
def test_dumped_keys_read_back_as_the_same_keys(table):
    from hydroelastic.config.loader import _emit_table

    lines: list[str] = []
    _emit_table({"t": {"inner": table}}, [], lines)
    assert tomllib.loads("\n".join(lines)) == {"t": {"inner": table}}

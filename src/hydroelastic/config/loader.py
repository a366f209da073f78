"""Loading case files: built-in lookup, TOML parsing, ``--set`` overrides, one-line error messages, dumping.

Every bad input raises :class:`CaseError` whose message has one line per problem, e.g.
``case file dam-break.toml: grid.dx = -0.01: must be greater than 0 (m)``; never a traceback.
"""
from __future__ import annotations

import difflib
import math
import re
import tomllib
import types
import typing
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

import tomli_w
from pydantic import BaseModel, ValidationError

from .common import NO_VALUE, CaseProblems
from .schema import DEFAULT_FACE, Case

__all__ = ["CaseError", "builtin_cases", "builtin_case_text", "case_summary", "load_case", "loads_case",
           "validate_case", "apply_overrides", "override_lines", "dump_case", "run_case_table"]


class CaseError(Exception):
    """A bad case input; ``problems`` holds one line per problem, ``str(error)`` joins them."""

    def __init__(self, problems: str | list[str]):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        self.problems = [" ".join(p.split()) for p in self.problems] or ["invalid case"]
        super().__init__("\n".join(self.problems))


# ---------------------------------------------------------------------------------------- built-in cases
def builtin_cases() -> dict[str, Path]:
    """The built-in case files shipped in the package's ``cases/`` folder, by name (the file stem), in name order."""
    folder = Path(str(resources.files("hydroelastic") / "cases"))
    return {p.stem: p for p in sorted(folder.glob("*.toml"), key=lambda p: p.stem)}


def _suggest(word: str, choices: Iterable[str], n: int = 1) -> list[str]:
    """The closest matches of ``word`` among ``choices`` (difflib)."""
    return difflib.get_close_matches(str(word), [str(c) for c in choices], n=n, cutoff=0.6)


def _unknown_builtin(name: str) -> CaseError:
    """The error for a name that is neither a built-in case nor a file."""
    cases = builtin_cases()
    close = _suggest(name, cases)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return CaseError(f"unknown case '{name}'{hint}: built-in cases are {', '.join(cases) or 'none'}; "
                     "or give the path of a .toml file")


def builtin_case_text(name: str) -> str:
    """The TOML text of a built-in case, verbatim."""
    cases = builtin_cases()
    if name not in cases:
        raise _unknown_builtin(name)
    return cases[name].read_text(encoding="utf-8")


def case_summary(name: str) -> str:
    """The first line of a built-in case's description ('' when it has none)."""
    try:
        data = tomllib.loads(builtin_case_text(name))
    except tomllib.TOMLDecodeError:
        return ""
    description = data.get("description", "")
    return description.strip().splitlines()[0].strip() if isinstance(description, str) and description.strip() else ""


def _resolve(source: str | Path) -> tuple[Path, str]:
    """The file behind a built-in name or a path, and the label used in messages."""
    if isinstance(source, Path):
        return source, str(source)
    text = str(source)
    cases = builtin_cases()
    if text in cases:
        return cases[text], cases[text].name
    path = Path(text)
    if path.suffix == ".toml" or path.exists() or "/" in text or "\\" in text:
        return path, text
    raise _unknown_builtin(text)


# ---------------------------------------------------------------------------------------- loading
#: what ``overrides`` may be: ``key=value`` strings as ``--set`` takes them, or a mapping {dotted key: value}
Overrides = Iterable[str] | Mapping[str, Any] | str | None


def load_case(source: str | Path, overrides: Overrides = ()) -> Case:
    """Load a built-in case (by name) or a TOML file, apply overrides and validate.

    ``overrides`` are ``--set``'s dotted keys, as ``["grid.dx=0.005", "time.end=0.1"]`` or as a mapping
    ``{"grid.dx": 0.005, "time.end": 0.1}`` (values in the case file's SI units); applied in order,
    after the file's preset, as on the command line. Raises :class:`CaseError` (one line per problem).
    """
    overrides = override_lines(overrides)
    path, label = _resolve(source)
    prefix = f"case file {label}"
    if path.is_dir():
        hint = (f"; to continue the run in it use --resume {label}, to rerun it give {path / 'case.toml'}"
                if (path / "case.toml").is_file() else "; give the path of a .toml file")
        raise CaseError(f"{prefix}: is a directory, not a case file{hint}")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CaseError(f"{prefix}: file not found") from None
    except IsADirectoryError:
        raise CaseError(f"{prefix}: is a directory, not a case file") from None
    except OSError as exc:
        raise CaseError(f"{prefix}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark (some Windows editors) is fine
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise CaseError(f"{prefix}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at line {line}, column {column} "
                        "(a case file is UTF-8 TOML: save it as UTF-8)") from None
    return loads_case(text, label=label, overrides=overrides)


def loads_case(text: str, label: str = "<string>", overrides: Overrides = ()) -> Case:
    """Parse TOML text as a case, apply overrides (as :func:`load_case`) and validate (``label`` names it)."""
    overrides = override_lines(overrides)
    prefix = f"case file {label}"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{prefix}: TOML syntax error: {exc}") from None
    if not data:
        raise CaseError(f"{prefix}: the file holds no keys (empty or only comments): a case needs at least name, "
                        "[domain], [grid], [time] and [[fluids]]; start from 'hydroelastic cases --show dam-break'")
    keys = apply_overrides(data, overrides, prefix=prefix)
    if apply_preset(data, prefix):
        # the preset sets its keys over the file's; the command line's --set still has the last word
        apply_overrides(data, overrides, prefix=prefix)
    return validate_case(data, label=label, override_keys=keys)


def apply_preset(data: dict, prefix: str = "case") -> bool:
    """Apply the ``[presets.<preset>]`` table (dotted keys -> values) named by the case's ``preset`` key.

    Returns whether a preset was applied. The applied tables are dropped: the case then holds
    the resolved values, and ``preset`` stays as the record of where they came from (so a run
    directory's case.toml reloads to the same case).
    """
    presets, name = data.get("presets"), data.get("preset")
    if name is None or not presets:
        return False
    if not isinstance(name, str):
        raise CaseError(f"{prefix}: preset: must be a preset name (text), got {name!r}")
    if not isinstance(presets, dict):
        raise CaseError(f"{prefix}: presets: must be a table of [presets.<name>] tables")
    if name not in presets:
        close = _suggest(name, presets)
        hint = f"did you mean '{close[0]}'? " if close else ""
        raise CaseError(f"{prefix}: preset = {name!r}: unknown preset ({hint}known: {', '.join(sorted(presets))})")
    table = presets[name]
    if not isinstance(table, dict):
        raise CaseError(f"{prefix}: presets.{name}: must be a table of dotted keys and values")
    for key, value in table.items():
        segments = str(key).split(".")
        if any(not seg for seg in segments):
            raise CaseError(f"{prefix}: presets.{name}: bad key '{key}' (use dotted keys such as \"grid.dx\")")
        _set_path(data, segments, value, f"{prefix}: presets.{name}.\"{key}\"")
    del data["presets"]
    return True


def validate_case(data: Any, label: str = "<dict>", override_keys: Iterable[str] = ()) -> Case:
    """Validate a case given as a dict (as parsed from TOML); CaseError with one line per problem."""
    prefix = f"case file {label}"
    try:
        return Case.model_validate(data)
    except ValidationError as exc:
        raise CaseError(format_validation_error(exc, prefix, set(override_keys))) from None
    except RecursionError:
        raise CaseError(f"{prefix}: the case is nested too deeply") from None
    except ArithmeticError as exc:  # a cross-check computing with an extreme value (e.g. 1e308 ** 2)
        why = exc.args[-1] if exc.args and isinstance(exc.args[-1], str) else type(exc).__name__
        raise CaseError(f"{prefix}: a value is too large or too small to work with ({why.lower()}): "
                        "check the numbers of the case (or the --set values)") from None


def dump_case(case: Case) -> str:
    """The fully resolved case as TOML text; ``loads_case(dump_case(c)) == c``."""
    header = f"# hydroelastic case '{case.name}', fully resolved (every default written out; SI units)\n\n"
    lines: list[str] = []
    _emit_table(case.model_dump(mode="python", exclude_none=True), [], lines)
    return header + "\n".join(lines) + "\n"


def run_case_table(run_dir: str | Path) -> dict | None:
    """The raw TOML table of a run directory's case.toml (what :func:`dump_case` wrote), or None if unreadable.

    Not validated: the figures read it after the run, also of a run made by another version.
    """
    try:
        return tomllib.loads((Path(run_dir) / "case.toml").read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_key(key: Any) -> str:
    """A TOML key: bare when it can be, else quoted (a key such as 'grid.dx' must stay one key)."""
    key = str(key)
    return key if _BARE_KEY.fullmatch(key) else tomli_w.dumps({key: 0}).rsplit("=", 1)[0].strip()


def _toml_value(value: Any) -> str:
    """One TOML value on one line (arrays and tables inline); scalars formatted by tomli_w."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    multiline = isinstance(value, str) and "\n" in value
    return tomli_w.dumps({"v": value}, multiline_strings=multiline).split("=", 1)[1].strip()


def _is_table_array(value: Any) -> bool:
    """Whether a value is written as [[array of tables]]."""
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _emit_table(table: dict, path: list[str], lines: list[str]) -> None:
    """Append a table's TOML: its plain keys, then sub-tables, then arrays of tables."""
    def inline(v: Any) -> bool:
        return isinstance(v, dict) and bool(path) and all(not isinstance(x, dict) for x in v.values())

    for key, value in table.items():
        if not (isinstance(value, dict) and not inline(value)) and not _is_table_array(value):
            lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, value in table.items():
        if isinstance(value, dict) and not inline(value):
            lines.extend(["", f"[{'.'.join(map(_toml_key, [*path, key]))}]"])
            _emit_table(value, [*path, key], lines)
        elif _is_table_array(value):
            for item in value:
                lines.extend(["", f"[[{'.'.join(map(_toml_key, [*path, key]))}]]"])
                _emit_table(item, [*path, key], lines)


# ---------------------------------------------------------------------------------------- schema walking
def _unwrap(ann: Any) -> Any:
    """Strip Annotated and Optional from a type annotation."""
    while True:
        origin = typing.get_origin(ann)
        if origin is typing.Annotated:
            ann = typing.get_args(ann)[0]
            continue
        if origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(ann) if a is not type(None)]
            if len(args) == 1:
                ann = args[0]
                continue
        return ann


def _is_model(ann: Any) -> bool:
    """Whether an annotation is a pydantic model class."""
    return isinstance(ann, type) and issubclass(ann, BaseModel)


def _union_models(ann: Any) -> list[type[BaseModel]]:
    """The model members of a union annotation (a discriminated union of boundary kinds), else []."""
    if typing.get_origin(ann) in (typing.Union, types.UnionType):
        members = [_unwrap(a) for a in typing.get_args(ann) if a is not type(None)]
        if members and all(_is_model(m) for m in members):
            return members
    return []


def _tag(model: type[BaseModel]) -> Any:
    """The ``type`` literal of a boundary model."""
    field = model.model_fields.get("type")
    args = typing.get_args(_unwrap(field.annotation)) if field else ()
    return args[0] if args else None


def _fields_of(ann: Any) -> dict[str, Any] | None:
    """The fields of a model or of the union of models (None when ``ann`` has no named keys)."""
    if _is_model(ann):
        return dict(ann.model_fields)
    members = _union_models(ann)
    if members:
        merged: dict[str, Any] = {}
        for m in members:
            merged.update(m.model_fields)
        return merged
    return None


def _walk(loc: tuple) -> tuple[list[str], Any, dict[str, Any] | None]:
    """Map a pydantic error location to (user key parts, FieldInfo of the last field, fields at the last table)."""
    ann: Any = Case
    parts: list[str] = []
    info = None
    fields_here = _fields_of(Case)
    for item in loc:
        ann = _unwrap(ann)
        members = _union_models(ann)
        if members and isinstance(item, str) and any(_tag(m) == item for m in members):
            ann = next(m for m in members if _tag(m) == item)  # tag of a discriminated union: not a key
            fields_here = _fields_of(ann)
            continue
        if isinstance(item, str) and "[" in item and item.endswith("]"):
            continue  # an internal step name such as 'function-after[...]'
        parts.append(str(item))
        fields = _fields_of(ann)
        if fields is not None:
            fields_here = fields
            if item in fields:
                info = fields[item]
                ann = info.annotation
            else:
                ann = None
        elif typing.get_origin(ann) is list and typing.get_args(ann):
            ann = typing.get_args(ann)[0]
        else:
            ann = None
    return parts, info, fields_here


def _unit_of(info: Any) -> str:
    """The unit stored with a field ('' for none or dimensionless)."""
    extra = getattr(info, "json_schema_extra", None)
    unit = extra.get("unit", "") if isinstance(extra, dict) else ""
    return "" if unit in ("", "1") else str(unit)


# ---------------------------------------------------------------------------------------- error text
def _show(value: Any, limit: int = 60) -> str:
    """A value as TOML-like text, shortened."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = '"' + value.replace('"', '\\"') + '"'
    elif isinstance(value, float):
        text = repr(value) if math.isfinite(value) else str(value)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(_show(v, limit) for v in value) + "]"
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k} = {_show(v, limit)}" for k, v in value.items()) + "}"
    elif value is None:
        text = "(nothing)"
    else:
        text = str(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


_TYPE_WORDS = {
    "float_type": "must be a number", "float_parsing": "must be a number", "finite_number": "must be a finite number",
    "int_type": "must be an integer", "int_parsing": "must be an integer", "int_from_float": "must be an integer",
    "int_parsing_size": "is too large: must be an integer of at most 19 digits",
    "bool_type": "must be true or false", "bool_parsing": "must be true or false",
    "string_type": "must be a string (in quotes)", "list_type": "must be a list [...]",
    "dict_type": "must be a table", "model_type": "must be a table", "model_attributes_type": "must be a table",
    "none_required": "must be left out",
}


_QUOTED = re.compile(r"'([^']*)'")  # the quoted choices in pydantic's "'a', 'b' or 'c'"


def _did_you_mean(value: Any, choices: list[str]) -> str:
    """' (did you mean 'x'?)' for a string close to one of ``choices``, else ''."""
    close = _suggest(value, choices) if isinstance(value, str) and choices else []
    return f" (did you mean '{close[0]}'?)" if close else ""


def _describe(err: dict, info: Any) -> tuple[str, bool]:
    """The message for one pydantic error, and whether the field's unit applies to it."""
    kind, ctx = err.get("type", ""), err.get("ctx") or {}
    bounds = {"greater_than": ("must be greater than", "gt"), "greater_than_equal": ("must be at least", "ge"),
              "less_than": ("must be less than", "lt"), "less_than_equal": ("must be at most", "le")}
    if kind in bounds:
        words, key = bounds[kind]
        bound = ctx.get(key)
        return f"{words} {bound:g}" if isinstance(bound, (int, float)) else f"{words} {bound}", True
    if kind in _TYPE_WORDS:
        return _TYPE_WORDS[kind], kind.startswith(("float", "finite"))
    if kind == "literal_error":
        expected = str(ctx.get("expected", "one of the allowed values"))
        return f"must be {expected}{_did_you_mean(err.get('input'), _QUOTED.findall(expected))}", False
    if kind == "too_short":
        n = ctx.get("min_length")
        return f"needs at least {n} entr{'y' if n == 1 else 'ies'}", False
    if kind == "too_long":
        n = ctx.get("max_length")
        return f"allows at most {n} entr{'y' if n == 1 else 'ies'}", False
    if kind == "string_too_short":
        return "must not be empty", False
    if kind == "string_too_long":
        return f"must be at most {ctx.get('max_length')} characters", False
    if kind == "string_pattern_mismatch":
        return f"may use only letters, digits and _ . - (pattern {ctx.get('pattern')})", False
    if kind == "union_tag_invalid":
        tags = str(ctx.get("expected_tags"))
        return f"type must be one of {tags}{_did_you_mean(ctx.get('tag'), _QUOTED.findall(tags))}", False
    if kind == "union_tag_not_found":
        return "needs a 'type' key: one of 'wall', 'inflow', 'outflow', 'periodic'", False
    msg = str(err.get("msg", "invalid value"))
    return (msg[len("Value error, "):] if msg.startswith("Value error, ") else msg), False


def _from_override(key: str, override_keys: set[str]) -> bool:
    """Whether a key was set (or touched) by --set."""
    return any(key == k or key.startswith(k + ".") or k.startswith(key + ".") for k in override_keys)


def _line(prefix: str, key: str, value: Any, message: str, override_keys: set[str]) -> str:
    """One line: 'prefix: key = value: message'."""
    where = key if value is NO_VALUE else f"{key} = {_show(value)}"
    where = where or "case"
    note = " (set by --set)" if key and _from_override(key, override_keys) else ""
    return f"{prefix}: {where}: {message}{note}"


def format_validation_error(exc: ValidationError, prefix: str, override_keys: set[str] = frozenset()) -> list[str]:
    """One line per problem in a pydantic ValidationError, with keys as the user writes them."""
    lines: list[str] = []
    errors = exc.errors(include_url=False)
    meant = set()  # keys that an unknown key is taken for: their 'missing' line would only repeat it
    for err in errors:
        if err.get("type") == "extra_forbidden":
            parts, _, fields_here = _walk(tuple(err.get("loc", ())))
            close = _suggest(parts[-1], fields_here or ()) if parts else []
            if close:
                meant.add(".".join([*parts[:-1], close[0]]))
    for err in errors:
        if err.get("type") == "missing" and ".".join(_walk(tuple(err.get("loc", ())))[0]) in meant:
            continue
        try:
            lines.extend(_format_one(err, prefix, override_keys))
        except Exception:  # never let formatting itself fail
            loc = ".".join(str(x) for x in err.get("loc", ()))
            lines.append(f"{prefix}: {loc or 'case'}: {err.get('msg', 'invalid value')}")
    seen: set[str] = set()
    return [x for x in lines if not (x in seen or seen.add(x))]


def _format_one(err: dict, prefix: str, override_keys: set[str]) -> list[str]:
    """The line(s) for one pydantic error dict."""
    parts, info, fields_here = _walk(tuple(err.get("loc", ())))
    key = ".".join(parts)
    kind = err.get("type", "")
    cause = (err.get("ctx") or {}).get("error")
    if isinstance(cause, CaseProblems):
        out = []
        for rel, value, message in cause.problems:
            full = ".".join(p for p in (key, rel) if p)
            out.append(_line(prefix, full, value, message, override_keys))
        return out
    if kind == "extra_forbidden":
        known = sorted(fields_here or ())
        parent = ".".join(parts[:-1])
        close = _suggest(parts[-1], known) if parts else []
        if close:
            hint = f"did you mean '{'.'.join([*parts[:-1], close[0]])}'?"
        else:
            hint = f"known keys{' in ' + parent if parent else ''}: {', '.join(known)}"
        note = " (set by --set)" if _from_override(key, override_keys) else ""
        return [f"{prefix}: unknown key '{key}' ({hint}){note}"]
    if kind == "missing":
        desc = getattr(info, "description", None)
        return [f"{prefix}: missing required key '{key}'" + (f" ({desc})" if desc else "")]
    message, with_unit = _describe(err, info)
    unit = _unit_of(info)
    if with_unit and unit:
        message += f" ({unit})"
    value = err.get("input", NO_VALUE)
    if kind == "union_tag_invalid" and isinstance(value, dict):
        value = value.get("type", NO_VALUE)
        key = f"{key}.type" if key else "type"
    if kind in ("too_short", "too_long") or isinstance(value, dict):
        value = NO_VALUE  # a whole list or table is too long to repeat
    elif kind == "union_tag_not_found":
        value = NO_VALUE
    return [_line(prefix, key, value, message, override_keys)]


# ---------------------------------------------------------------------------------------- overrides
def parse_value(text: str) -> Any:
    """A --set value: parsed as a TOML value (1e-3, true, [0, 1], "text"), else the plain string.

    A value that starts like an array or an inline table must parse (ValueError otherwise).
    """
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError as exc:
        if text.strip().startswith(("[", "{")):
            reason = str(exc).split(" (at line")[0]
            raise ValueError(f"'{text.strip()}' is not a valid TOML value ({reason})") from None
        return text.strip()


def _child_annotation(ann: Any, key: str) -> Any:
    """Annotation of ``key`` in a model or union of models."""
    fields = _fields_of(ann) or {}
    return fields[key].annotation


def _new_container(ann: Any) -> Any:
    """An empty table or list to create for a missing key, seeded with a face's default."""
    ann = _unwrap(ann)
    if typing.get_origin(ann) is list:
        return []
    if _union_models(ann):
        return dict(DEFAULT_FACE)
    return {}


def _plain(value: Any) -> Any:
    """A value of TOML's types: numpy scalars and arrays as numbers and lists, tuples as lists, paths as text."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy scalar or array
        return _plain(value.tolist())
    return value


def override_lines(overrides: Overrides) -> list[str]:
    """Overrides as ``--set``'s ``key=value`` lines: a mapping's values written as TOML, one string kept whole."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        lines = []
        for key, value in overrides.items():
            try:
                lines.append(f"{key}={_toml_value(_plain(value))}")
            except TypeError:
                raise CaseError(f"case: override {key}: {value!r} ({type(value).__name__}) is not a case value "
                                "(a number, true/false, text, or a list or table of them)") from None
        return lines
    return [str(o) for o in overrides]


def apply_overrides(data: dict, overrides: Iterable[str], prefix: str = "case") -> set[str]:
    """Apply ``dotted.key=value`` strings to the parsed case dict in order; return the keys set.

    List entries take an index (``fluids.1.density=998``); an index one past the end appends an entry.
    Setting a boundary's ``type`` to another kind starts that face afresh (``boundaries.y_high.type=outflow``).
    """
    keys: set[str] = set()
    for raw in overrides or ():
        text = str(raw)
        where = f"{prefix}: --set {text}"
        if "=" not in text:
            raise CaseError(f"{where}: expected key=value")
        key, value_text = (s.strip() for s in text.split("=", 1))
        segments = key.split(".")
        if not key or any(not s for s in segments):
            raise CaseError(f"{where}: bad key '{key}' (use dotted keys such as grid.dx)")
        if not value_text:
            raise CaseError(f"{where}: no value after '=' (e.g. grid.dx=0.005, numerics.les=false, "
                            "domain.upper=[1.0, 0.5], name=\"my-case\")")
        try:
            value = parse_value(value_text)
        except ValueError as exc:
            raise CaseError(f"{where}: {exc}; write arrays as [0.0, 1.0], tables as {{ type = \"wall\" }}") from None
        _set_path(data, segments, value, where)
        keys.add(key)
    return keys


def _set_path(data: dict, segments: list[str], value: Any, where: str) -> None:
    """Set one dotted path in ``data``, checked against the schema as it goes."""
    node: Any = data
    ann: Any = Case
    done: list[str] = []
    for i, seg in enumerate(segments):
        last = i == len(segments) - 1
        ann = _unwrap(ann)
        here = ".".join(done) or "the case"
        if typing.get_origin(ann) is list:
            if not isinstance(node, list):
                raise CaseError(f"{where}: '{here}' is not a list in the case file")
            if not seg.isdigit():
                raise CaseError(f"{where}: '{here}' is a list: address an entry by index, "
                                f"e.g. '{here}.0.{seg}'")
            index = int(seg)
            if index > len(node):
                raise CaseError(f"{where}: '{here}' has {len(node)} entr{'y' if len(node) == 1 else 'ies'}"
                                f"{f' (indices 0..{len(node) - 1})' if node else ''}: no index {index}")
            item_ann = typing.get_args(ann)[0] if typing.get_args(ann) else Any
            if last:
                node[index:index + 1] = [value]
                return
            if index == len(node):
                node.append(_new_container(item_ann))
            node, ann = node[index], item_ann
        elif _fields_of(ann) is not None:
            fields = _fields_of(ann)
            if seg not in fields:
                full = ".".join([*done, seg])
                close = _suggest(seg, fields)
                hint = (f"did you mean '{'.'.join([*done, close[0]])}'?" if close
                        else f"known keys{' in ' + here if done else ''}: {', '.join(sorted(fields))}")
                raise CaseError(f"{where}: unknown key '{full}' ({hint})")
            if not isinstance(node, dict):
                raise CaseError(f"{where}: '{here}' is not a table in the case file")
            child_ann = _child_annotation(ann, seg)
            if last:
                if seg == "type" and _union_models(ann) and node.get("type") != value:
                    node.clear()  # a new kind of boundary: drop the old kind's keys
                node[seg] = value
                return
            if seg not in node or node[seg] is None:
                node[seg] = _new_container(child_ann)
            node, ann = node[seg], child_ann
        elif ann is dict or typing.get_origin(ann) is dict or ann is Any:
            if not isinstance(node, dict):
                raise CaseError(f"{where}: '{here}' is not a table in the case file")
            if last:
                node[seg] = value
                return
            node = node.setdefault(seg, {})
            ann = Any
        else:
            raise CaseError(f"{where}: '{here}' is a value, not a table: it has no key '{seg}'")
        done.append(seg)

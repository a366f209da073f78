"""The documentation agrees with the code: the generated case-file reference, the case pages, the quick start."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import BaseModel

from hydroelastic.config import schema as config
from hydroelastic.config.loader import builtin_cases, load_case
from hydroelastic.config.schema_doc import REGENERATE, case_reference_markdown

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def test_case_reference_is_up_to_date():
    page = DOCS / "case-file.md"
    assert page.exists(), f"docs/case-file.md is missing: run `{REGENERATE}`"
    assert page.read_text(encoding="utf-8") == case_reference_markdown(), (
        f"docs/case-file.md differs from the schema in src/hydroelastic/config/schema.py: regenerate it with `{REGENERATE}`")


def test_case_reference_lists_every_key():
    text = case_reference_markdown()
    models = [m for m in vars(config).values() if isinstance(m, type) and issubclass(m, BaseModel)
              and m.__module__ == config.__name__ and not m.__name__.startswith("_")]
    assert len(models) >= 13
    for model in models:
        for name in model.model_fields:
            if model is config.Case and name in ("domain", "grid", "time", "boundaries", "numerics", "output"):
                assert f"## `[{name}]`" in text, f"table [{name}] is not in the case-file reference"
                continue
            if model is config.Case and name in ("fluids", "regions", "bodies", "probes", "references", "profiles"):
                assert f"## `[[{name}]]`" in text, f"array of tables [[{name}]] is not in the case-file reference"
                continue
            assert f"| `{name}` |" in text, f"{model.__name__}.{name} is not in the case-file reference"
    for kind in config.BOUNDARY_TYPES:
        assert f'### `type = "{kind}"`' in text
    for shape in config.SHAPE_KEYS:
        assert f"| `{shape}` |" in text
    for quantity in config.POINT_QUANTITIES + config.LINE_QUANTITIES + config.GLOBAL_QUANTITIES:
        assert f"| `{quantity}` |" in text


def test_case_reference_module_prints_the_page():
    proc = subprocess.run([sys.executable, "-m", "hydroelastic.config.schema_doc"], capture_output=True, text=True,
                          timeout=120, check=True)
    assert proc.stdout == case_reference_markdown()


@pytest.mark.parametrize("name", sorted(builtin_cases()))
def test_every_builtin_case_has_a_page(name):
    page = DOCS / "cases" / f"{name}.md"
    assert page.exists(), f"docs/cases/{name}.md is missing"
    text = page.read_text(encoding="utf-8")
    case = load_case(name)
    for probe in case.probes:
        assert f"`{probe.name}`" in text, f"docs/cases/{name}.md does not describe probe '{probe.name}'"
    assert "runtime" in text.lower() and "reference" in text.lower()


def test_getting_started_quotes_the_readme_quick_start():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    guide = (DOCS / "getting-started.md").read_text(encoding="utf-8")
    quick = [line for line in readme.splitlines() if line.startswith("python3 -m venv .venv")]
    assert len(quick) == 2
    for command in quick:
        assert command in guide.splitlines(), f"docs/getting-started.md lacks the README command: {command}"

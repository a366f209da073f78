"""What every table of the case schema shares: the base model, the field helper, the problem list.

The schema's models (:mod:`.schema`, :mod:`.bodies`) derive from :class:`SpecModel` (unknown keys are
errors, no silent type coercion, finite floats) and declare their fields with :func:`spec_field`, whose
description carries the unit, so the case-file reference is generated from the schema
(:mod:`.schema_doc`). Validators that need more than one field raise :class:`CaseProblems`.
"""
from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

NO_VALUE = object()  # marks a problem that has no single offending value to print

AXES = "xyz"


class CaseProblems(ValueError):
    """One or more problems found by a validator: ``problems`` is a list of (relative key, value, message)."""

    def __init__(self, problems: list[tuple[str, Any, str]]):
        self.problems = list(problems)
        super().__init__("; ".join(f"{k}: {m}" if k else m for k, _, m in self.problems))


def spec_field(default: Any = ..., *, unit: str, doc: str, **constraints: Any) -> Any:
    """A pydantic Field whose description ends with its unit in brackets ('1' = dimensionless)."""
    text = f"{doc} [{unit}]" if unit else doc
    return Field(default, description=text, json_schema_extra={"unit": unit}, **constraints)


def short_float(v: float) -> str:
    """A float as short text (6 significant digits)."""
    return f"{v:.6g}"


class SpecModel(BaseModel):
    """Common settings: unknown keys are errors, no silent type coercion, floats must be finite."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

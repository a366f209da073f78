"""Reference data sets: measured or published curves, as CSV files, found by name and read.

A data set is a CSV file: ``#`` comment lines (its source first), one header line naming the
columns, then rows of numbers. The data sets shipped with hydroelastic live in
``hydroelastic/data/`` and are named by their file name (``martin_moyce_a2.25in.csv``); any other
name is taken as a file path. The case schema checks a ``[[references]]`` or ``[[profiles]]``
entry's data set with these readers; :mod:`hydroelastic.post.references` compares runs with them.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["builtin_data", "reference_path", "load_reference"]


def builtin_data() -> dict[str, Path]:
    """The data sets shipped in the package's ``data/`` folder, by file name."""
    folder = Path(str(resources.files("hydroelastic") / "data"))
    return {p.name: p for p in sorted(folder.glob("*.csv"))}


def reference_path(name: str) -> Path:
    """The file of a data set: a shipped one by its name, else ``name`` as a path (FileNotFoundError if none)."""
    shipped = builtin_data()
    if name in shipped:
        return shipped[name]
    path = Path(name).expanduser()
    if path.is_file():
        return path.resolve()
    raise FileNotFoundError(f"no data set '{name}': neither a file nor one of the shipped data sets "
                            f"({', '.join(shipped) or 'none'})")


def load_reference(name: str, columns=(0, 1)) -> tuple[np.ndarray, list[str]]:
    """Rows (n, 2) of two columns (indices or header names) of a data set, and those columns' names.

    Raises ValueError naming the file and line when a row is not numbers or is too short, or
    naming the header when a column name is not in it.
    """
    path = reference_path(name)
    lines = [(k, ln.strip()) for k, ln in enumerate(path.read_text().splitlines(), start=1)]
    lines = [(k, ln) for k, ln in lines if ln and not ln.startswith("#")]
    if len(lines) < 2:
        raise ValueError(f"{path}: needs a header line and at least one row of numbers")
    header = [h.strip() for h in lines[0][1].split(",")]
    if any(isinstance(c, str) for c in columns):
        missing = [c for c in columns if isinstance(c, str) and c not in header]
        if missing:
            raise ValueError(f"{path}: no column {', '.join(map(repr, missing))}; its columns are "
                             f"{', '.join(header)}")
        columns = tuple(header.index(c) if isinstance(c, str) else int(c) for c in columns)
    rows = []
    for k, ln in lines[1:]:
        cells = ln.split(",")
        try:
            rows.append([float(cells[c]) for c in columns])
        except (ValueError, IndexError):
            raise ValueError(f"{path}, line {k}: expected numbers in columns {columns[0] + 1} and "
                             f"{columns[1] + 1}, got '{ln}'") from None
    names = [header[c] if c < len(header) else f"column {c + 1}" for c in columns]
    return np.array(rows, dtype=float), names

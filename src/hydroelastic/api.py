"""The Python API: load a case, run it, open a run directory (docs/api.md). ``hydroelastic run`` uses it too.

::

    import hydroelastic
    case = hydroelastic.load_case("dam-break", {"grid.dx": 0.005715, "time.end": 0.1})
    result = hydroelastic.run(case)                    # a temporary directory; out="runs/x" keeps it
    result.series["front"]                             # m, one value per output time
    hydroelastic.open_run("runs/dam-break").summary    # a run made earlier, by the CLI or the API

Overrides are ``--set``'s dotted keys (``grid.dx``, ``bodies.0.thickness``, ``fluids.1.density``), as a
mapping or as ``key=value`` strings; values are in the case file's SI units (m, s, kg/m^3, Pa).
"""
from __future__ import annotations

import os
import shutil
import tempfile
import warnings
from pathlib import Path
from typing import Any

from .config.loader import CaseError, Overrides, load_case
from .config.schema import Case
from .post.run_result import RunResult

__all__ = ["load_case", "run", "open_run", "OutputFolderError", "check_output_folder", "execute"]


class OutputFolderError(OSError):
    """The output folder cannot be created or written (``disk_full``: the disk has no room for the run)."""

    def __init__(self, message: str, disk_full: bool = False):
        super().__init__(message)
        self.disk_full = disk_full


def check_output_folder(out: Path, case: Case) -> tuple[Any, str | None]:
    """Create ``out`` and write-test it: (a problem with ``.message`` and ``.disk_full``, or None; a warning, or None).

    The warning says when the free space looks too small for the run's checkpoints.
    """
    from .io.output_folder import prepare_output_folder
    return prepare_output_folder(Path(out), case)


def execute(case: Case, out: Path, progress: bool = False, resume: bool = False) -> dict:
    """Run a validated case into ``out`` (the solver's summary dict); the steps :func:`run` and the CLI share.

    Raises what the solver raises: ``hydroelastic.simulation.DivergedError`` (a time step below
    ``time.min_dt`` or a non-finite value), ``hydroelastic.simulation.Interrupted`` (SIGINT / SIGTERM,
    after a checkpoint), OSError (a full disk).
    """
    from .simulation import run_case
    return run_case(case, Path(out), progress=progress, resume=resume)


def _as_case(case: Case | str | os.PathLike, overrides: Overrides) -> Case:
    """A Case as it is (overrides applied to its dump), a built-in name or a .toml path loaded."""
    if isinstance(case, Case):
        if not overrides:
            return case
        from .config.loader import dump_case, loads_case
        return loads_case(dump_case(case), label=f"'{case.name}'", overrides=overrides)
    if isinstance(case, (str, os.PathLike)):
        return load_case(case, overrides)
    raise TypeError(f"run() takes a Case, a built-in case name or a .toml path, not {type(case).__name__}")


def run(case: Case | str | os.PathLike, out: str | os.PathLike | None = None, *, overrides: Overrides = None,
        progress: bool = False, resume: bool = False) -> RunResult:
    """Run a case and return its :class:`RunResult`.

    ``case``: a :class:`Case` (from :func:`load_case`), a built-in case name or a .toml path;
    ``overrides``: ``--set``'s dotted keys as a mapping ``{"time.end": 0.1}`` or ``key=value`` strings,
    applied over ``case`` (SI units). ``out``: the run directory, created if needed (``None``: a new
    temporary directory, removed by ``result.close()``, at the end of a ``with`` block or when the result
    is garbage-collected). ``progress``: the progress line on stderr. ``resume``: continue the run in
    ``out`` from its newest checkpoint (with a later ``time.end`` to extend a finished one).

    Raises :class:`CaseError` for a bad case or override, :class:`OutputFolderError` for an output folder
    that cannot be written, and what :func:`execute` raises. A warning (``ResourceWarning``) says when the
    free space looks too small for the checkpoints.
    """
    case = _as_case(case, overrides)
    temporary = out is None
    if temporary:
        if resume:
            raise ValueError("resume=True continues the run in an existing out directory: give out")
        out = tempfile.mkdtemp(prefix=f"hydroelastic-{case.name}-")
    out = Path(out)
    problem, warning = check_output_folder(out, case)
    if problem is not None:
        if temporary:
            shutil.rmtree(out, ignore_errors=True)
        raise OutputFolderError(problem.message, problem.disk_full)
    if warning is not None:
        warnings.warn(warning, ResourceWarning, stacklevel=2)
    try:
        summary = execute(case, out, progress=progress, resume=resume)
    except BaseException:
        if temporary:
            shutil.rmtree(out, ignore_errors=True)
        raise
    summary = {k: v for k, v in summary.items() if k not in ("out_dir", "figures")}
    return RunResult(out, case=case, summary=summary, temporary=temporary)


def open_run(path: str | os.PathLike) -> RunResult:
    """Open a run directory (of a finished, stopped or running run, by the CLI or :func:`run`): its :class:`RunResult`.

    Nothing is read until asked for; RunFileError (a FileNotFoundError) if ``path`` is not a run directory.
    """
    return RunResult(path)


__all__ += ["CaseError", "Case", "RunResult"]

"""A run's output folder: made and write-tested before the first step, and the one line when the disk stops a run.

:func:`prepare_output_folder` creates the folder, writes (and fsyncs) a small file in it and
estimates whether the free space holds the checkpoints; :func:`disk_stop_message` says, for a run
that a full or unwritable disk stopped, which file it was writing, why, and which checkpoint to
resume from. Both return text; the caller decides how to report it.
"""
from __future__ import annotations

import errno
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .atomic import disk_error, disk_problem, errno_of
from .checkpoint import latest_checkpoint

#: disk problems that more free space cures
_SPACE = ("disk full", "disk quota exceeded", "file too large for the file system")


@dataclass(frozen=True)
class FolderProblem:
    """Why a run cannot write its output folder: ``message``; ``disk_full`` when freeing space cures it."""

    message: str
    disk_full: bool


def _why(exc: OSError) -> str:
    """The reason of an OSError in words, without the file name."""
    return exc.strerror or str(exc) or type(exc).__name__


def _file_in_the_way(path: Path) -> Path | None:
    """The nearest existing ancestor of ``path`` (or ``path`` itself) that is not a folder, if any."""
    for candidate in [path, *path.parents]:
        if candidate.exists() or candidate.is_symlink():
            return None if candidate.is_dir() else candidate
    return None


def checkpoint_bytes(case: Any) -> int:
    """A rough size of one checkpoint (bytes): every state array in float64 over the cells and their halos."""
    nx, ny, nz = case.cells
    dim = case.domain.dimension
    halo_cells = (nx + 6) * (ny + 6) * ((nz + 6) if dim == 3 else 1)
    return int(halo_cells * 8 * (20 + 3 * dim + dim * dim))


def _write_test(folder: Path) -> OSError | None:
    """Write (4 KiB, fsync-ed) and remove a temporary file in ``folder``; the OSError if that fails."""
    probe = None
    try:
        fd, probe = tempfile.mkstemp(prefix=".hydroelastic-write-test.", suffix=".tmp", dir=folder)
        try:
            os.write(fd, b"\0" * 4096)
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        return exc
    finally:
        if probe is not None:
            try:
                os.unlink(probe)
            except OSError:
                pass
    return None


def folder_write_problem(folder: Path) -> str | None:
    """Why no file can be written in ``folder`` (created if missing), or None when one can."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        problem = _write_test(folder)
    except OSError as exc:
        problem = exc
    if problem is None:
        return None
    blocker = _file_in_the_way(folder)
    return f"{blocker} is a file, not a folder" if blocker is not None else _why(problem)


def _full(exc: OSError) -> bool:
    return disk_problem(exc) in ("disk full", "disk quota exceeded")


def prepare_output_folder(out: Path, case: Any) -> tuple[FolderProblem | None, str | None]:
    """Create ``out`` and make sure a file can be written in it: (the problem or None, a warning or None).

    The warning (no stop) says when the free space looks too small for the checkpoints
    (``output.checkpoint_keep`` + 1 of :func:`checkpoint_bytes` each).
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        if _full(exc):
            return FolderProblem(f"disk full: cannot create the output folder {out} ({_why(exc)}); free some "
                                 "space and try again", disk_full=True), None
        blocker = _file_in_the_way(out)
        if blocker is not None or exc.errno in (errno.ENOTDIR, errno.EEXIST):
            what = f"{blocker} is a file, not a folder" if blocker is not None else _why(exc)
            return FolderProblem(f"cannot create the output folder {out}: {what}; give another --out", False), None
        return FolderProblem(f"cannot create the output folder {out}: {_why(exc)}; give another --out", False), None
    exc = _write_test(out)
    if exc is not None:
        if _full(exc):
            return FolderProblem(f"disk full: cannot write in the output folder {out} ({_why(exc)}); free some "
                                 "space and try again", disk_full=True), None
        return FolderProblem(f"cannot write in the output folder {out}: {_why(exc)}; give another --out or make "
                             "it writable", False), None
    try:
        free = shutil.disk_usage(out).free
    except OSError:
        return None, None
    need = checkpoint_bytes(case) * (int(getattr(case.output, "checkpoint_keep", 2) or 2) + 1)
    if free < need:
        return None, (f"only {free / 2**20:.0f} MiB free in {out}; the checkpoints alone need about "
                      f"{need / 2**20:.0f} MiB: the run may stop with 'disk full' (exit code 5)")
    return None, None


def _checkpoint_when(path: Path) -> str:
    """' (step N, t = T s)' read from a checkpoint's attributes, '' when they cannot be read."""
    try:
        import h5py
        with h5py.File(path, "r") as f:
            step = int(f.attrs["step"])
            t = f["model"].attrs.get("time")
        return f" (step {step}" + (f", t = {float(t):.6g} s)" if t is not None else ")")
    except Exception:
        return ""


def disk_stop_message(exc: BaseException, out: Path) -> str:
    """One line for a run stopped by the disk (full, read-only, not writable): the file, the reason and the
    checkpoint to resume from."""
    err, problem = disk_error(exc), disk_problem(exc)
    target = err.filename if err is not None and err.filename else out
    fix = ("free some space" if problem in _SPACE
           else f"make {out} writable" if problem in ("permission denied", "read-only file system")
           else "check the disk")
    try:
        last = latest_checkpoint(out)
    except Exception:  # reading on a failing disk: do not let the report itself fail
        last = None
    if last is not None:
        where = f"; the last good checkpoint is {last}{_checkpoint_when(last)}: {fix}, then resume with: " \
                f"hydroelastic run --resume {out}"
    else:
        where = f"; no checkpoint was written yet: {fix} and run again"
    reason = os.strerror(errno_of(err)) if err is not None else str(exc)  # HDF5's long text: just the errno's
    return f"{problem}: the run stopped writing {target} ({reason}){where}"

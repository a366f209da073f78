"""Atomic file writes: a reader (or a kill) sees either the old file or the new one, never a torn one.

The data go to a temporary file in the same folder (``.<name>.<random>.tmp``),
which is flushed and ``os.fsync``-ed, then ``os.replace``-d over the target
(atomic on POSIX and on Windows for files on the same volume). The folder is
fsync-ed afterwards where the platform allows it, so the rename itself survives
a power cut.
"""
from __future__ import annotations

import contextlib
import os
import tempfile

__all__ = ["atomic_replace", "atomic_write_bytes", "atomic_write_text"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def _fsync_dir(folder: str) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # Windows cannot open a folder
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_replace(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; when the block ends, fsync it and rename it over ``path``.

    The block writes the whole file at the temporary path (by name, so libraries such as h5py
    can write it too). If the block raises, the temporary file is removed and ``path`` is untouched.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    name = os.path.basename(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder)
    os.close(fd)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        # mkstemp creates 0600; give the file the permissions open() would have given it.
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    _fsync_dir(folder)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` (bytes) to ``path`` atomically via a fsync-ed temp file and os.replace."""
    with atomic_replace(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` (str, encoded with ``encoding``) to ``path`` atomically; newlines are kept as given."""
    atomic_write_bytes(path, text.encode(encoding))

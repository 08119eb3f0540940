"""Atomic file writes: a temporary file in the same folder, then os.replace."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import OutputError

__all__ = ["write_atomic", "replace_atomic", "ensure_dir", "staging_dir"]


def ensure_dir(path: str | os.PathLike[str]) -> Path:
    """Create the folder ``path`` (and parents) if needed; :class:`~goursat_sym.errors.OutputError` if it cannot be.

    >>> import tempfile, pathlib
    >>> ensure_dir(pathlib.Path(tempfile.mkdtemp()) / "a" / "b").is_dir()
    True
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"output folder {path}: expected a folder that can be created, got {exc.__class__.__name__}: "
            f"{exc.strerror or exc}. Choose another output location or fix its permissions."
        ) from exc
    return path


def staging_dir(parent: str | os.PathLike[str], prefix: str) -> Path:
    """A new empty folder inside ``parent`` (created if needed) for files that are moved in place later.

    :class:`~goursat_sym.errors.OutputError` if ``parent`` cannot be created or written.

    >>> import tempfile, pathlib
    >>> staging_dir(pathlib.Path(tempfile.mkdtemp()) / "out", ".stage-").name.startswith(".stage-")
    True
    """
    parent = ensure_dir(parent)
    try:
        return Path(tempfile.mkdtemp(dir=parent, prefix=prefix))
    except OSError as exc:
        raise OutputError(
            f"output folder {parent}: expected a folder this process can write, got {exc.__class__.__name__}: "
            f"{exc.strerror or exc}. Choose another --out folder, or fix its permissions."
        ) from exc


def write_atomic(path: str | os.PathLike[str], data: str | bytes, mode: int = 0o644) -> Path:
    """Write ``data`` to ``path`` so that readers see the old or the new file, never a part.

    The data goes to a temporary file in the destination folder, is flushed
    and fsynced, and replaces ``path`` with :func:`os.replace` (atomic on
    POSIX and Windows).  Concurrent writers of identical data are safe.
    The file gets ``mode`` whatever the umask (the kernel cache writes 0600).
    A folder that cannot be created or written, or a failed write, raises
    :class:`~goursat_sym.errors.OutputError` and leaves ``path`` as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "x.txt"
    >>> _ = write_atomic(p, "hello")
    >>> p.read_text()
    'hello'
    """
    raw = data.encode("utf-8") if isinstance(data, str) else data
    return replace_atomic(path, lambda tmp: Path(tmp).write_bytes(raw), mode=mode)


def replace_atomic(
    path: str | os.PathLike[str], write: Callable[[str], object], suffix: str = ".tmp", mode: int = 0o644
) -> Path:
    """Let ``write(tmp)`` fill a temporary file beside ``path``, fsync it and move it onto ``path`` atomically.

    The one mechanism behind every file goursat_sym writes (:func:`write_atomic`, mesh export).
    ``suffix`` ends the temporary name (writers that choose a format from it, such as meshio,
    need the real one); the file gets ``mode``.  A folder that cannot be created or written, or a failed write, raises
    :class:`~goursat_sym.errors.OutputError`; the temporary file is removed and ``path`` stays as it was.
    """
    path = Path(path)
    ensure_dir(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    except OSError as exc:
        raise OutputError(
            f"output {path}: expected a writable directory {path.parent}, got {exc.__class__.__name__}: "
            f"{exc.strerror or exc}. Choose another output location or fix its permissions."
        ) from exc
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise OutputError(
                f"output {path}: expected to write it, got {exc.__class__.__name__}: "
                f"{exc.strerror or exc}. Free disk space or choose another output location; nothing was written."
            ) from exc
        raise
    return path

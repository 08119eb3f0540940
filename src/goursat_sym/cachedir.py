"""The kernel cache folder: where it is, and that it is ours alone.

Everything goursat_sym keeps for later processes lives under one folder,
:func:`cache_dir`: ``$GOURSAT_SYM_CACHE`` if set, else
``$XDG_CACHE_HOME/goursat_sym`` or ``~/.cache/goursat_sym``.  It holds the
generated modules of user surfaces (and regenerated built-ins), their family
files, the text-key index, compiled code objects and Numba's cache.  Whoever
can write there can make goursat_sym run code, so:

* folders are created with mode 0700 (:func:`private_dir`, missing parents
  too) and files with :data:`FILE_MODE` 0600, whatever the umask;
* before anything is read from a folder of the cache, the folder is checked
  (:func:`check_private`, once per process and folder): it must be owned by
  this user (or root) and not writable by group or others, else
  :class:`~goursat_sym.errors.CacheSecurityError` names it and the fix.

A folder that is only readable by others (0755, as ``mkdir`` makes it under
the usual umask) is accepted.  On systems without ``os.getuid`` (Windows)
nothing is checked.  This module imports no layer.
"""

from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

from .errors import CacheSecurityError, OutputError

__all__ = ["DIR_MODE", "FILE_MODE", "cache_dir", "check_private", "check_tree", "private_dir"]

#: Mode of every folder the cache creates.
DIR_MODE = 0o700
#: Mode of every file the cache writes.
FILE_MODE = 0o600

_CHECKED: set[str] = set()
_LOCK = threading.Lock()


def cache_dir() -> Path:
    """Directory of generated modules for user surfaces (and regenerated built-ins), and of Numba's cache."""
    env = os.environ.get("GOURSAT_SYM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "goursat_sym"


def _refusal(path: Path, st: os.stat_result, uid: int) -> str:
    got = []
    if st.st_uid not in (uid, 0):
        got.append(f"owned by uid {st.st_uid} (you are uid {uid})")
    if st.st_mode & 0o022:
        who = " and ".join(name for bit, name in ((0o020, "group"), (0o002, "others")) if st.st_mode & bit)
        got.append(f"writable by {who} (mode {stat.S_IMODE(st.st_mode):04o})")
    return (
        f"kernel cache folder {path}: expected a folder owned by you and writable by you only, got one "
        f"{' and '.join(got)}. Whoever can write there can make goursat_sym run code, so nothing is read from it. "
        f"Run `chmod 700 {path}` if it is yours, or point GOURSAT_SYM_CACHE at a private folder "
        "(`mkdir -m 700 DIR`)."
    )


def check_private(path: str | os.PathLike[str]) -> None:
    """Refuse the cache folder ``path`` if another user owns it or group or others can write it.

    Checked once per process and folder (a stat); a folder that does not exist (yet) or is not a folder is
    not checked (nothing can be read from it; writing there fails with an
    :class:`~goursat_sym.errors.OutputError`).  Root-owned folders are accepted (root can write anywhere).

    >>> import tempfile
    >>> check_private(tempfile.mkdtemp())   # mkdtemp makes 0700 folders
    """
    key = os.fspath(path)
    if key in _CHECKED or not hasattr(os, "getuid"):
        return
    try:
        st = os.stat(key)
    except OSError:
        return
    if not stat.S_ISDIR(st.st_mode):
        return
    uid = os.getuid()
    if st.st_uid not in (uid, 0) or st.st_mode & 0o022:
        raise CacheSecurityError(_refusal(Path(key), st, uid))
    with _LOCK:
        _CHECKED.add(key)


def check_tree(path: str | os.PathLike[str]) -> None:
    """:func:`check_private` on the cache folder and on every folder from it down to the folder ``path``.

    Nothing is checked for a ``path`` outside :func:`cache_dir` (the package's ``generated/``, say).
    """
    root, path = cache_dir(), Path(path)
    try:
        rel = path.relative_to(root)
    except ValueError:
        return
    check_private(root)
    for part in rel.parts:
        root = root / part
        check_private(root)


def private_dir(path: str | os.PathLike[str]) -> Path:
    """Create the cache folder ``path`` (and missing parents) with mode 0700 whatever the umask; check it.

    An existing folder is checked as by :func:`check_tree`.  A folder that cannot be created raises
    :class:`~goursat_sym.errors.OutputError`.

    >>> import tempfile, pathlib, stat
    >>> d = private_dir(pathlib.Path(tempfile.mkdtemp()) / "a" / "b")
    >>> oct(stat.S_IMODE(d.stat().st_mode)), oct(stat.S_IMODE(d.parent.stat().st_mode))
    ('0o700', '0o700')
    """
    path = Path(path)
    missing = []
    p = path
    while not p.is_dir() and p != p.parent:
        missing.append(p)
        p = p.parent
    try:
        for d in reversed(missing):
            try:
                os.mkdir(d, DIR_MODE)
            except FileExistsError:
                if not d.is_dir():
                    raise
                continue  # another process made it: checked below
            os.chmod(d, DIR_MODE)  # mkdir's mode is masked by the umask
    except OSError as exc:
        raise OutputError(
            f"kernel cache folder {path}: expected a folder that can be created, got {exc.__class__.__name__}: "
            f"{exc.strerror or exc}. Choose another output location (GOURSAT_SYM_CACHE) or fix its permissions."
        ) from exc
    check_tree(path)
    return path

"""Numba's cache of goursat_sym's kernels: in the kernel cache folder, private, never fatal.

Numba caches the machine code of a ``cache=True`` function as pickles, by
default beside its source (``__pycache__``) or in ``~/.cache/numba``.  For
goursat_sym's own functions (the runtime's modules and the generated modules:
``__module__`` under ``goursat_sym.`` or ``goursat_sym_generated.``) this
module changes three things:

* **where**: :class:`KernelCacheLocator`, put first in Numba's list of cache
  locators by :func:`install`, keeps them in ``<cache>/numba/<folder>_<hash>/``
  (``<cache>`` is :func:`~goursat_sym.cachedir.cache_dir`), so that a
  read-only site-packages or HOME does not matter while ``GOURSAT_SYM_CACHE``
  is writable.  A ``NUMBA_CACHE_DIR`` the user set is kept when Numba can use
  it (their choice of place, with the modes Numba gives its files); when it
  cannot, ours is used;
* **modes**: folders 0700, files 0600 whatever the umask, and an existing
  folder is checked as the rest of the cache
  (:class:`~goursat_sym.errors.CacheSecurityError`);
* **damage**: a cache file that cannot be loaded (truncated, random bytes:
  any error while loading it) is removed and the function compiled again; a
  failed save (a full disk, a read-only folder: any error) leaves the
  function compiled but uncached.  Either gives one
  :class:`~goursat_sym.errors.KernelCacheWarning` per folder and process.

The guard wraps each dispatcher's cache object (:func:`guard`):
:func:`njit` is ``numba.njit`` for the runtime's own modules, and the loader
calls :func:`guard_module` on each generated module it executes.  The loader
also records the bytes it executed (:func:`register_source`), which give
Numba's source stamp, so the stamp is that of the code that runs.  A healthy
load or save gains a ``try`` and a ``chmod`` per file saved; a damaged file
costs one failed unpickle, then the usual compile.  A load registers only the
symbols the machine code links (:func:`_link_symbols`), not Numba's whole
lowering registry, which a compile refreshes itself.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numba
import numba.cpython.hashing  # registers the hash secret's symbols (see _link_symbols)
from numba.core import caching, config
from numba.core.dispatcher import Dispatcher
from numba.core.runtime import rtsys

from ..cachedir import FILE_MODE, cache_dir, check_tree, private_dir
from ..errors import KernelCacheWarning
from ..warn import warn
from . import typing_memo

__all__ = [
    "KernelCacheLocator",
    "install",
    "njit",
    "guard",
    "guard_module",
    "register_source",
    "numba_dir",
    "has_saved",
    "tally_path",
    "read_tally",
    "write_tally",
]

_OURS = ("goursat_sym.", "goursat_sym_generated.")
_STAMPS: dict[str, bytes] = {}
_WARNED: set[tuple[str, str]] = set()
_LOCK = threading.Lock()


def numba_dir() -> Path:
    """The folder of Numba's cache of goursat_sym's kernels: ``<cache>/numba``."""
    return cache_dir() / "numba"


def register_source(path: str | os.PathLike[str], source: bytes) -> None:
    """Record the bytes executed for the module file ``path``: Numba's source stamp of its functions."""
    _STAMPS[os.fspath(path)] = hashlib.sha256(source).digest()


class KernelCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """Numba's cache of one of goursat_sym's functions, in ``<cache>/numba/`` (folders 0700)."""

    def __init__(self, py_func: Callable[..., Any], py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = os.fspath(numba_dir() / self.get_suitable_cache_subpath(py_file))

    def get_cache_path(self) -> str:
        return self._cache_path

    def ensure_cache_path(self) -> None:
        """Create the folder privately (an :class:`~goursat_sym.errors.OutputError`, an OSError, if it cannot be)."""
        private_dir(self._cache_path)
        tempfile.TemporaryFile(dir=self._cache_path).close()

    def get_source_stamp(self) -> Any:
        stamp = _STAMPS.get(self._py_file)
        return stamp if stamp is not None else super().get_source_stamp()

    @classmethod
    def from_function(cls, py_func: Callable[..., Any], py_file: str) -> KernelCacheLocator | None:
        if not str(getattr(py_func, "__module__", None) or "").startswith(_OURS) or not os.path.exists(py_file):
            return None
        user_dir = config.CACHE_DIR  # type: ignore[attr-defined]  # numba.core.config sets it at run time
        if user_dir and caching.UserProvidedCacheLocator.from_function(py_func, py_file) is not None:
            return None  # the user's NUMBA_CACHE_DIR, and Numba can use it
        self = cls(py_func, py_file)
        check_tree(self._cache_path)  # an existing folder that others can write: CacheSecurityError
        return self


def install() -> None:
    """Put :class:`KernelCacheLocator` first in Numba's cache locators (once; it declines other functions).

    Also installs :mod:`.typing_memo` (the typing of built-in scalar operations resolved once), so
    that whatever compiles goursat_sym's kernels has it.
    """
    typing_memo.install()
    classes = caching.CacheImpl._locator_classes
    if KernelCacheLocator not in classes:
        classes.insert(0, KernelCacheLocator)


def _warn_once(kind: str, folder: str, message: str) -> None:
    with _LOCK:
        if (kind, folder) in _WARNED:
            return
        _WARNED.add((kind, folder))
    warn(message, KernelCacheWarning)


def _files(inner: caching.Cache) -> list[Path]:
    """The index and data files of one function's cache."""
    base = inner._impl.filename_base
    try:
        with os.scandir(inner.cache_path) as it:
            return [
                Path(e.path)
                for e in it
                if e.name == f"{base}.nbi" or (e.name.startswith(f"{base}.") and e.name.endswith(".nbc"))
            ]
    except OSError:
        return []


def _link_symbols(target_context: Any) -> None:
    """Register the symbols that cached machine code links: what loading needs of Numba's refresh.

    Numba's own ``Cache.load_overload`` refreshes the target context first: it imports and
    registers every lowering module (scipy.linalg among them), ~0.4 s of a warm process's first
    call.  Rebuilding cached code needs only the symbols it links: Numba's C helpers and libm
    (registered when the context is made), the runtime's (NRT: ``rtsys.initialize``, which does
    its work once and returns at once afterwards; loads run under Numba's compiler lock) and the
    hash secret (registered by importing ``numba.cpython.hashing``, at the top of this module).
    Whatever compiles later refreshes then.
    """
    rtsys.initialize(target_context)


class _GuardedCache(caching._Cache):
    """A dispatcher's Numba cache whose load and save never raise (see the module docstring)."""

    def __init__(self, inner: caching.Cache) -> None:
        self._inner = inner

    @property
    def cache_path(self) -> str:
        return self._inner.cache_path

    def enable(self) -> None:
        self._inner.enable()

    def disable(self) -> None:
        self._inner.disable()

    def flush(self) -> None:
        try:
            self._inner.flush()
        except Exception as exc:
            self._save_failed(exc)

    def load_overload(self, sig: Any, target_context: Any) -> Any:
        try:
            _link_symbols(target_context)
            with self._inner._guard_against_spurious_io_errors():
                return self._inner._load_overload(sig, target_context)
        except Exception as exc:
            removed, kept = [], []
            for path in _files(self._inner):
                try:
                    path.unlink()
                    removed.append(path.name)
                except OSError:
                    kept.append(path.name)
            fix = (f"removed {', '.join(removed)}" if removed else "") + (
                f"{'; ' if removed else ''}could not remove {', '.join(kept)}: delete that folder" if kept else ""
            )
            _warn_once(
                "load",
                self.cache_path,
                f"Numba's cache of {self._inner._py_func.__qualname__} in {self.cache_path}: expected a "
                f"readable cache file, got {exc.__class__.__name__}: {exc}. {fix or 'nothing to remove'}; "
                "compiling it again (other damaged files in this folder are replaced without a warning).",
            )
            return None

    def save_overload(self, sig: Any, data: Any) -> None:
        try:
            self._inner.save_overload(sig, data)
        except Exception as exc:
            self._save_failed(exc)
            return
        if isinstance(self._inner._impl.locator, KernelCacheLocator):
            for path in _files(self._inner):
                try:
                    os.chmod(path, FILE_MODE)
                except OSError:
                    pass

    def _save_failed(self, exc: Exception) -> None:
        _warn_once(
            "save",
            self.cache_path,
            f"Numba's cache of {self._inner._py_func.__qualname__}: expected to save it in {self.cache_path}, "
            f"got {exc.__class__.__name__}: {exc}. The kernels run compiled but uncached and compile again in "
            f"the next process: free disk space or point GOURSAT_SYM_CACHE ({cache_dir()}) at a writable "
            "folder.",
        )


def _index_path(dispatcher: Any) -> str | None:
    """The path of Numba's index file for ``dispatcher`` (None without a cache)."""
    inner = getattr(dispatcher, "_cache", None)
    inner = getattr(inner, "_inner", inner)  # a guarded cache (:func:`guard`)
    index = getattr(getattr(inner, "_cache_file", None), "_index_path", None)
    return index if isinstance(index, str) else None


def has_saved(dispatcher: Any) -> bool:
    """Whether Numba's cache holds saved machine code of ``dispatcher`` (its index file exists).

    False for a function without a cache (``cache=False``, or one Numba cannot place); a stale index
    (another source) counts as saved: loading it finds out, and compiles.
    """
    index = _index_path(dispatcher)
    return index is not None and os.path.exists(index)


def tally_path(dispatcher: Any, kind: str) -> str | None:
    """Where the work of ``dispatcher``'s twins of ``kind`` in earlier processes is kept (beside its index).

    None for a function without a cache.  The file holds one decimal integer
    (:func:`read_tally`, :func:`write_tally`).
    """
    index = _index_path(dispatcher)
    return None if index is None else f"{index}.{kind}"


def read_tally(path: str | None) -> int:
    """The integer in ``path``; 0 if there is none (no file, unreadable, not a small non-negative integer)."""
    if path is None:
        return 0
    try:
        with open(path, "rb") as f:
            text = f.read(24)
        return max(0, int(text.decode("ascii")))
    except (OSError, ValueError, UnicodeDecodeError):
        return 0


def write_tally(path: str | None, value: int) -> None:
    """Replace ``path`` by ``value`` (best effort: a tally is advice, so a failed write is dropped, not raised).

    Written to a private temporary file and renamed (readers see the old or the new number), without
    the fsync of :func:`goursat_sym.atomic.write_atomic`: a tally lost in a crash only delays a compile.
    """
    if path is None:
        return
    tmp = f"{path}.{os.getpid()}.{threading.get_ident()}.tmp"
    try:
        os.makedirs(os.path.dirname(path), mode=0o700, exist_ok=True)
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, FILE_MODE)
        with os.fdopen(fd, "w") as f:
            f.write(str(int(value)))
        os.replace(tmp, path)
    except OSError:
        with contextlib.suppress(OSError):
            os.remove(tmp)


def guard(dispatcher: Any) -> Any:
    """Wrap the Numba cache of ``dispatcher`` (a ``cache=True`` dispatcher; anything else is returned as is)."""
    if isinstance(dispatcher, Dispatcher) and isinstance(getattr(dispatcher, "_cache", None), caching.Cache):
        dispatcher._cache = _GuardedCache(dispatcher._cache)  # type: ignore[attr-defined]  # Numba-private attribute
    return dispatcher


def guard_module(module: ModuleType) -> None:
    """:func:`guard` every dispatcher defined in ``module``."""
    for value in list(vars(module).values()):
        if isinstance(value, Dispatcher) and getattr(value.py_func, "__module__", None) == module.__name__:
            guard(value)


def njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(**options)`` with the cache directed and guarded (for the runtime's own modules)."""
    install()
    jit = numba.njit(**options)

    def decorate(func: Callable[..., Any]) -> Any:
        return guard(jit(func))

    return decorate

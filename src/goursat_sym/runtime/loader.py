"""Importing a generated kernel module from its checked bytes (no SymPy: the model finds and checks the file).

Each module is imported once per process under a name that carries its
inputs hash, so two surfaces with the same expressions share the compiled
kernels.  The loader executes the bytes it is given (those the store
checked, :func:`goursat_sym.codegen.store.verified_source`), after checking
their ``# file-sha256:`` line once more (:mod:`goursat_sym.kernelfile`): the
file is not read again between the check and the import, and Python's
``__pycache__`` is not used (compiled code is kept in the kernel cache,
:mod:`.codecache`).  Numba compiles each family on its first call and caches
the machine code in the kernel cache (``cache=True``, :mod:`.jitcache`).  A
family generated after its module lives in a file of its own
(:func:`import_family_module`).
"""

from __future__ import annotations

import atexit
import gc
import importlib.util
import sys
import threading
from pathlib import Path
from types import ModuleType

from ..errors import CacheSecurityError, KernelError, StaleKernelError
from ..kernelfile import verified
from . import jitcache
from .codecache import code_for

__all__ = ["import_kernel_module", "import_family_module", "loaded_module"]

_LOCK = threading.RLock()
_LOADED: dict[str, ModuleType] = {}
_FREEZE_AT_EXIT: list[bool] = []


def _freeze_at_exit() -> None:
    """Register ``gc.freeze`` at exit, once: the interpreter's last collections walk Numba's object graph.

    Frozen objects are left to the operating system, like the rest of the process's memory (exit handlers
    registered after this one run before it, unchanged); the exit time saved: ``docs/design-notes.md``.
    """
    if not _FREEZE_AT_EXIT:
        _FREEZE_AT_EXIT.append(True)
        atexit.register(gc.freeze)


def loaded_module(sha: str) -> ModuleType | None:
    """The module already imported for inputs hash ``sha``, if any."""
    return _LOADED.get(sha)


def import_kernel_module(path: Path, sha: str, source: bytes | None = None) -> ModuleType:
    """Import the generated module at ``path`` and check that it was written for inputs hash ``sha``.

    ``source`` is the file's bytes as checked by the caller (the model passes
    what the store verified); without it the file is read here, once.  Either
    way the bytes must match their ``# file-sha256:`` line.
    """
    return _import(path, sha, sha, f"goursat_sym_generated.{path.stem}_{sha[:12]}", source)


def import_family_module(
    path: Path, sha: str, family: str, source: bytes | None = None, part: str = "libm"
) -> ModuleType:
    """Import the file of one kernel ``family`` (written for inputs hash ``sha``) once per process.

    ``part="simd"``: the file of its vectorised driver (``<family>_simd.py``), a module of its own.
    """
    tag = family + ("_simd" if part == "simd" else "")
    mod = _import(path, sha, f"{sha}:{tag}", f"goursat_sym_generated.{path.parent.name}_{sha[:12]}.{tag}", source)
    if family not in getattr(mod, "FAMILIES", ()):
        raise KernelError(
            f"kernel family file {path}: expected the family {family!r}, got "
            f"{list(getattr(mod, 'FAMILIES', ()))}. Delete it to regenerate."
        )
    return mod


def _checked(path: Path, source: bytes | None) -> tuple[bytes, str]:
    """(bytes, digest) of the module at ``path``: ``source`` or the file read once, matching its hash line."""
    if source is None:
        try:
            source = path.read_bytes()
        except OSError as exc:
            raise KernelError(
                f"kernel module: expected a readable file, got {path} ({exc.__class__.__name__}: "
                f"{exc.strerror or exc}). Delete it to regenerate."
            ) from exc
    digest = verified(source)
    if digest is None:
        raise KernelError(
            f"kernel module {path}: expected bytes that match its # file-sha256 line, got a file that "
            "does not (edited, truncated or not a generated module); it was not executed. "
            "Delete it to regenerate."
        )
    return source, digest


def _import(path: Path, sha: str, key: str, name: str, source: bytes | None) -> ModuleType:
    with _LOCK:
        if key in _LOADED:
            return _LOADED[key]
        data, digest = _checked(path, source)
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None:
            raise KernelError(f"kernel module: expected an importable file, got {path}. Delete it to regenerate.")
        code = code_for(data, path, digest)
        mod = importlib.util.module_from_spec(spec)
        jitcache.install()
        jitcache.register_source(path, data)
        sys.modules[name] = mod
        try:
            # Safe: ``code`` is compiled from ``data``, the bytes whose whole-file SHA-256 was just
            # verified (``_checked``) in a folder only this user can write; no user text is executed.
            exec(code, mod.__dict__)
        except CacheSecurityError:
            del sys.modules[name]
            raise
        except Exception as exc:  # pragma: no cover - corrupt file that passed the hash check
            del sys.modules[name]
            raise KernelError(
                f"kernel module {path}: expected it to import, got {exc!r}. Delete it to regenerate."
            ) from exc
        if getattr(mod, "INPUTS_SHA256", None) != sha:
            del sys.modules[name]
            raise StaleKernelError(
                f"kernel module {path}: expected inputs hash {sha}, got another. Delete it to regenerate."
            )
        jitcache.guard_module(mod)
        _LOADED[key] = mod
        _freeze_at_exit()
        return mod

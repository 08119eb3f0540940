"""Importing a generated kernel module from its file (no SymPy: the model finds and checks the file).

Each module is imported once per process under a name that carries its
inputs hash, so two surfaces with the same expressions share the compiled
kernels; Numba compiles each family on its first call and caches the machine
code next to the file (``cache=True``).  A family generated after its module
lives in a file of its own (:func:`import_family_module`).
"""

from __future__ import annotations

import atexit
import gc
import importlib.util
import sys
import threading
from pathlib import Path
from types import ModuleType

from ..errors import KernelError, StaleKernelError

__all__ = ["import_kernel_module", "import_family_module", "loaded_module"]

_LOCK = threading.RLock()
_LOADED: dict[str, ModuleType] = {}
_FREEZE_AT_EXIT: list[bool] = []


def _freeze_at_exit() -> None:
    """Register ``gc.freeze`` at exit, once: the interpreter's last collections walk Numba's object graph.

    Measured: 0.16-0.27 s of every exit of a process that loaded a kernel module, 0.02 s with the
    objects frozen (they are left to the operating system, like the rest of the process's memory;
    exit handlers registered after this one run before it, unchanged).
    """
    if not _FREEZE_AT_EXIT:
        _FREEZE_AT_EXIT.append(True)
        atexit.register(gc.freeze)


def loaded_module(sha: str) -> ModuleType | None:
    """The module already imported for inputs hash ``sha``, if any."""
    return _LOADED.get(sha)


def import_kernel_module(path: Path, sha: str) -> ModuleType:
    """Import the generated module at ``path`` and check that it was written for inputs hash ``sha``."""
    return _import(path, sha, sha, f"goursat_sym_generated.{path.stem}_{sha[:12]}")


def import_family_module(path: Path, sha: str, family: str) -> ModuleType:
    """Import the file of one kernel ``family`` (written for inputs hash ``sha``) once per process."""
    mod = _import(path, sha, f"{sha}:{family}", f"goursat_sym_generated.{path.parent.name}_{sha[:12]}.{family}")
    if family not in getattr(mod, "FAMILIES", ()):
        raise KernelError(f"kernel family file {path}: expected the family {family!r}, got "
                          f"{list(getattr(mod, 'FAMILIES', ()))}. Delete it to regenerate.")
    return mod


def _import(path: Path, sha: str, key: str, name: str) -> ModuleType:
    with _LOCK:
        if key in _LOADED:
            return _LOADED[key]
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise KernelError(f"kernel module: expected an importable file, got {path}. Delete it to regenerate.")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        try:
            spec.loader.exec_module(mod)
        except Exception as exc:  # pragma: no cover - corrupt file that passed the hash check
            del sys.modules[name]
            raise KernelError(
                f"kernel module {path}: expected it to import, got {exc!r}. Delete it to regenerate.") from exc
        if getattr(mod, "INPUTS_SHA256", None) != sha:
            raise StaleKernelError(
                f"kernel module {path}: expected inputs hash {sha}, got another. Delete it to regenerate.")
        _LOADED[key] = mod
        _freeze_at_exit()
        return mod

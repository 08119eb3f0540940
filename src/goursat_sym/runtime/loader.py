"""Importing a generated kernel module from its file (no SymPy: the model finds and checks the file).

Each module is imported once per process under a name that carries its
inputs hash, so two surfaces with the same expressions share the compiled
kernels; Numba compiles each family on its first call and caches the machine
code next to the file (``cache=True``).
"""

from __future__ import annotations

import importlib.util
import sys
import threading
from pathlib import Path
from types import ModuleType

from ..errors import KernelError, StaleKernelError

__all__ = ["import_kernel_module", "loaded_module"]

_LOCK = threading.RLock()
_LOADED: dict[str, ModuleType] = {}


def loaded_module(sha: str) -> ModuleType | None:
    """The module already imported for inputs hash ``sha``, if any."""
    return _LOADED.get(sha)


def import_kernel_module(path: Path, sha: str) -> ModuleType:
    """Import the generated module at ``path`` and check that it was written for inputs hash ``sha``."""
    with _LOCK:
        if sha in _LOADED:
            return _LOADED[sha]
        name = f"goursat_sym_generated.{path.stem}_{sha[:12]}"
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
        _LOADED[sha] = mod
        return mod

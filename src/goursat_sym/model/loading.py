"""Finding or generating the kernel module of an expression set, and importing it (once per process).

The model layer joins the two halves: :mod:`goursat_sym.codegen.store` finds a
usable file or generates one, :mod:`goursat_sym.runtime.loader` imports it.
"""

from __future__ import annotations

import threading
from types import ModuleType

from ..codegen import ExpressionSet, ensure_module, inputs_hash
from ..runtime.loader import import_kernel_module, loaded_module

__all__ = ["load_module"]

_LOCK = threading.Lock()


def load_module(es: ExpressionSet, builtin: bool = False) -> ModuleType:
    """The loaded kernel module for ``es``, generated first if no usable file exists."""
    sha = inputs_hash(es)
    mod = loaded_module(sha)
    if mod is not None:
        return mod
    with _LOCK:
        mod = loaded_module(sha)
        if mod is None:
            mod = import_kernel_module(ensure_module(es, builtin=builtin), sha)
        return mod

"""Code generation: SymPy expressions -> deterministic Numba modules (printer, hashing, emission, storage).

The names are imported on first use (PEP 562): the store (paths, header
checks, the text-key index) works without SymPy; emission imports it.

>>> from goursat_sym.codegen import ExpressionSet, inputs_hash
>>> import sympy as sp
>>> from goursat_sym.symbolic.symbols import u, v
>>> es = ExpressionSet(pieces=((2 + sp.cos(u), sp.sin(u), sp.Integer(0)),), V1=sp.cos(v), V2=sp.sin(v), params=())
>>> len(inputs_hash(es))
64
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> submodule that defines it.
_EXPORTS: dict[str, str] = {
    "GENERATOR_VERSION": "expression_set",
    "ExpressionSet": "expression_set",
    "generator_fingerprint": "expression_set",
    "inputs_hash": "expression_set",
    "module_source": "emit",
    "generate": "emit",
    "cache_dir": "store",
    "generated_dir": "store",
    "module_path": "store",
    "module_status": "store",
    "ensure_module": "store",
}

__all__ = list(_EXPORTS)

_SUBMODULES = frozenset({"emit", "expression_set", "index", "printer", "store"})


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'goursat_sym.codegen' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)

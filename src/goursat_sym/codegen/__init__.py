"""Code generation: SymPy expressions -> deterministic Numba modules (printer, hashing, emission, storage).

The names here import no SymPy: the inputs hash (:mod:`.expression_set`) and
the store (paths, header checks, :mod:`.store`; the text-key index,
:mod:`.index`).  Emission imports SymPy at its top, so its functions are
imported from :mod:`.emit` itself (``from goursat_sym.codegen.emit import
module_source, generate``).

>>> from goursat_sym.codegen import ExpressionSet, inputs_hash
>>> import sympy as sp
>>> from goursat_sym.symbolic.symbols import u, v
>>> es = ExpressionSet(pieces=((2 + sp.cos(u), sp.sin(u), sp.Integer(0)),), V1=sp.cos(v), V2=sp.sin(v), params=())
>>> len(inputs_hash(es))
64
"""

from __future__ import annotations

from . import index, store
from .expression_set import GENERATOR_VERSION, ExpressionSet, generator_fingerprint, inputs_hash
from .store import cache_dir, ensure_module, generated_dir, module_path, module_status

__all__ = [
    "GENERATOR_VERSION",
    "ExpressionSet",
    "generator_fingerprint",
    "inputs_hash",
    "cache_dir",
    "generated_dir",
    "module_path",
    "module_status",
    "ensure_module",
    "index",
    "store",
]

"""Families of shells (:mod:`.family`): the banana seedpod (its kernels live in the repository's ``generated/``)
and any parametric ``GoursatSurface``; :func:`family_of` turns a name or a surface into its family."""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

from ...atomic import write_atomic
from ...codegen.store import file_status, generated_dir, module_status
from .banana import Banana, banana, banana_surface, builtin_expression_sets
from .banana_family import BananaFamily, banana_family
from .family import Family, Options, Order, Parameter, Quantity, user_quantity
from .registry import DEFAULT_FAMILY, family_of, member_family, registered
from .registry import register as register_family
from .surface_family import SurfaceFamily, surface_family

if TYPE_CHECKING:
    from ...codegen.expression_set import ExpressionSet

__all__ = [
    "Banana",
    "banana",
    "banana_surface",
    "builtin_expression_sets",
    "generate_builtins",
    "Family",
    "Order",
    "Parameter",
    "Quantity",
    "Options",
    "user_quantity",
    "BananaFamily",
    "banana_family",
    "SurfaceFamily",
    "surface_family",
    "family_of",
    "member_family",
    "register_family",
    "registered",
    "DEFAULT_FAMILY",
]


@cache
def _builtin_source(es: ExpressionSet | None) -> str:
    """The text of a built-in module (``None``: the shared jet kernels), derived once per process.

    A check after a regeneration (or a second check) in one process compares with the same text
    without deriving it again: the generator's output is a pure function of its inputs.
    """
    if es is None:
        from ...codegen.jet_kernels import module_source as chain_source

        return chain_source()
    from ...codegen.emit import module_source

    return module_source(es)


def generate_builtins(
    directory: str | os.PathLike[str] | None = None, check: bool = False, derive: bool = True
) -> dict[str, str]:
    """Write (or, with ``check``, compare) the built-in modules in ``directory``.

    Parameters
    ----------
    directory : path, optional
        Defaults to the repository's ``generated/``.
    check : bool
        Only compare: nothing is written.  A file whose header is not current for its inputs
        (missing, edited, other inputs or toolchain: :func:`~goursat_sym.codegen.store.file_status`)
        is reported without deriving it; a current one is derived again and compared byte for byte.
    derive : bool
        With ``check``: False stops at the header, the test the runtime applies before it loads a
        shipped module (inputs hash of the current sources and expressions, SymPy and Numba
        versions, the file's own hash): seconds instead of the ~50 s of SymPy a derivation takes.

    Returns
    -------
    dict
        file path -> "ok", "written", or (with ``check``) "missing", "corrupt"
        (edited or truncated), "toolchain" (written by another SymPy/Numba) or
        "stale" (any other difference).
    """
    from ...codegen.expression_set import chain_inputs_hash
    from ...codegen.jet_kernels import MODULE_NAME

    out: dict[str, str] = {}
    d = Path(directory) if directory is not None else generated_dir()
    items: list[tuple[str, ExpressionSet | None]] = [(es.name, es) for es in builtin_expression_sets()]
    for name, es in [*items, (MODULE_NAME, None)]:
        path = d / f"{name}.py"
        if check:  # a file that is not current for its inputs differs: said without deriving it
            status = module_status(path, es) if es else file_status(path, chain_inputs_hash())
            if status != "ok" or not derive:
                out[str(path)] = status if status in ("ok", "missing", "corrupt", "toolchain") else "stale"
                continue
        text = _builtin_source(es)
        old = path.read_text(encoding="utf-8") if path.exists() else None
        if old == text:
            out[str(path)] = "ok"
        elif check:
            out[str(path)] = "stale"
        else:
            write_atomic(path, text)
            out[str(path)] = "written"
    return out

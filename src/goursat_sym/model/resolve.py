"""From a GoursatSurface's inputs to a checked surface: the text route (no SymPy) or the SymPy route.

:func:`initialise` runs the checks of :class:`~.surface.GoursatSurface` in
their documented order and picks a route by the text key of the inputs
(:mod:`.textkey`):

* **text route** -- the key names a usable module (the cache index for a user
  surface, the ``# text-key:`` header of ``generated/<name>.py`` for a
  built-in): the text parsed and passed the symbolic checks in an earlier
  process, so nothing is parsed now (the fields stay :class:`~.lazyexpr.LazyExpr`)
  and the sampled domain checks run on the shape kernels of that module;
* **SymPy route** -- anything else (a new surface, SymPy objects as inputs):
  every expression is parsed and checked now and the domain checks run on
  lambdified expressions, as they always did; the module is generated when
  first needed, and the text key recorded then (:class:`~.loading.SurfaceKernels`).

Either way the surface, its errors and its warnings are the same.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from contextlib import nullcontext
from functools import cached_property
from typing import Any

from ..codegen import index
from ..codegen.store import find_builtin
from ..errors import ExpressionError, FoldError, RangeError, RestShapeWarning, in_field
from ..kernelspec import normalise_families
from ..progress import stage
from ..runtime.kernels import Kernels
from ..warn import warn
from .domain import DomainFacts, check_domain, from_kernels, lambdified
from .inputs import (
    given_pieces,
    normalise_folds,
    normalise_meridian,
    normalise_params,
    normalise_pieces,
    piece_paths,
    used_params,
    warn_unused_params,
)
from .lazyexpr import raw_field
from .loading import SurfaceKernels
from .piece import check_range, piece_marker
from .rest_shape import rest_shape_message, unfolded
from .textkey import text_key

#: The :class:`~.surface.GoursatSurface` being initialised (not imported: surface imports this module).
Surface = Any

__all__ = ["initialise", "surface_kernels", "with_families"]


def _set(s: Any, name: str, value: Any) -> None:
    object.__setattr__(s, name, value)


def _lookup(key: str | None, name: str | None) -> tuple[tuple[Any, str], dict[str, Any]] | None:
    """((module path, inputs hash), index facts) of the module the text key names, or None."""
    if key is None:
        return None
    if name is not None:
        found = find_builtin(name, key)
        return (found, {}) if found else None
    entry = index.lookup(key)
    return ((entry[0], entry[1]), entry[2]) if entry else None


def initialise(s: Surface) -> None:
    """Normalise and check the inputs of ``s`` (``__post_init__``), choosing the route by the text key."""
    params = normalise_params(s.params)
    _set(s, "params", params)
    names = tuple(params)
    raws = given_pieces(s.pieces, raw_field(s, "U1"), raw_field(s, "U2"), raw_field(s, "U3"), s.u_range)
    key = text_key([r[:3] for r in raws], raw_field(s, "V1"), raw_field(s, "V2"), names, s.name)
    hit = _lookup(key, s.name)
    lazy = hit is not None
    paths = piece_paths(len(raws), single=s.pieces is None)  # prefixes of an error's field
    with nullcontext() if lazy else stage("parsing the surface's expressions (SymPy)"):
        pieces = normalise_pieces(raws, names, lazy, paths)
        _set(s, "pieces", pieces)
        _set(s, "u_range", (pieces[0].u_range[0], pieces[-1].u_range[1]))
        if len(pieces) == 1:
            for n in ("U1", "U2", "U3"):
                _set(s, n, raw_field(pieces[0], n))
        for n in ("V1", "V2"):
            _set(s, n, normalise_meridian(raw_field(s, n), n, names, lazy))
    if s.v_range is None:
        raise RangeError("v_range: expected a pair (a, b), got None. Give v_range=(a, b).", field="v_range")
    _set(s, "v_range", check_range(s.v_range, "v_range"))
    tangent = isinstance(s.folds, str) and s.folds == "tangent"
    _set(s, "fold_rule", "tangent" if tangent else None)
    if not tangent:
        _set(s, "folds", normalise_folds(s.folds, s.u_range))
    if s.name is not None and not (isinstance(s.name, str) and s.name.isidentifier()):
        raise ExpressionError(f"name: expected an identifier, got {s.name!r}. Use letters, digits and _.", field="name")
    if s.eps0 is not None and (isinstance(s.eps0, bool) or s.eps0 not in (1, -1)):
        raise FoldError(
            f"eps0: expected +1 or -1 (the sign of eps on the first panel), got {s.eps0!r}. "
            "Give eps0=1 (default) or eps0=-1 to flip every eps.",
            field="eps0",
        )
    if s.families is not None:
        with in_field("families"):
            _set(s, "families", normalise_families(s.families))
    markers = tuple(m for r in raws if (m := piece_marker(list(r[:3]))) is not None)
    source = SurfaceKernels(s, builtin=s.name is not None, known=hit[0] if hit else None, text_key=key, markers=markers)
    _set(s, "_kernel_source", source)
    facts = _domain(s, source, lazy, paths)
    _set(s, "_domain", facts)
    if s.name is None:  # built-in families keep one parameter list for all their modules
        used = hit[1].get("used_params") if hit else None
        if not isinstance(used, list):
            used = used_params(s.pieces, s.V1, s.V2, names)
        _set(s, "_used_params", list(used))
        warn_unused_params(s.params, used)
    if tangent:
        _set(s, "folds", facts.w_sign_changes)
    eps0 = s.eps0 if s.eps0 is not None else (facts.w_sign0 if tangent else 1)
    _set(s, "eps0", int(eps0))
    reflected = unfolded(facts.w_sign_changes, s.folds, s.u_range)
    if reflected and s.name is None:  # built-in families document their folds (banana: ERRATA 12)
        warn(rest_shape_message(reflected), RestShapeWarning)


def with_families(s: Surface, families: Sequence[str] | None) -> Surface:
    """A copy of the checked surface ``s`` allowed only ``families`` (None: all), without checking it again.

    The families decide what may be derived and called, not the module (the inputs hash
    leaves them out), so the copy shares the inputs, the domain facts and the loaded module
    of ``s``: its checks ran, and its warnings were given, once (a scene asks for both).
    """
    new = copy.copy(s)
    for name in _cached_names(type(s)):  # expression_set, compiled: they hold the families
        new.__dict__.pop(name, None)
    _set(new, "families", None if families is None else normalise_families(tuple(families)))
    _set(new, "_kernel_source", dataclasses.replace(s._kernel_source, owner=new))
    return new


def _cached_names(cls: type) -> set[str]:
    return {n for k in cls.__mro__ for n, v in vars(k).items() if isinstance(v, cached_property)}


def surface_kernels(s: Surface) -> Kernels:
    """The surface's :class:`~goursat_sym.runtime.kernels.Kernels` (module loaded on first use)."""
    source: SurfaceKernels = s._kernel_source
    return Kernels(source.module, provide=source.provide, allowed=s.families)


def _domain(s: Surface, source: SurfaceKernels, lazy: bool, paths: tuple[str, ...]) -> DomainFacts:
    ranges = tuple(p.u_range for p in s.pieces)
    if lazy:
        values = from_kernels(surface_kernels(s), s.param_values)
    else:
        values = lambdified(s.pieces, s.V1, s.V2, s.param_names, s.param_values)
    return check_domain(ranges, s.v_range, values, paths)

"""From a GoursatSurface's inputs to a checked surface: the text route (no SymPy) or the SymPy route.

:func:`check_inputs` runs the checks of :class:`~.surface.GoursatSurface` in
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

Either way the surface, its errors and its warnings are the same.  It knows the
inputs, not the surface class: the surface stores what :class:`Checked` holds.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from contextlib import nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..codegen import index
from ..codegen.expression_set import ExpressionSet
from ..codegen.store import find_builtin
from ..errors import ExpressionError, FoldError, RangeError, RestShapeWarning, in_field
from ..kernelspec import normalise_families
from ..memo import LRU, bits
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
from .lazyexpr import LazyExpr, raw_field
from .loading import SurfaceKernels
from .piece import check_range, piece_marker
from .rest_shape import rest_shape_message, unfolded
from .textkey import text_key

__all__ = ["Checked", "check_inputs"]

#: The sampled domain facts of the surfaces checked last, by text key, route, parameter values and
#: ranges (everything the samples depend on): a family's member built twice with the same numbers,
#: a :class:`~.families.banana.Banana`'s helper surface and its shell, is sampled once.
_DOMAIN: LRU[DomainFacts] = LRU(256)


@dataclass(frozen=True)
class Checked:
    """What checking a surface's inputs gives: its normalised fields and what the checks found.

    ``fields`` maps field names of :class:`~.surface.GoursatSurface` to their normalised
    values (U1 ... V2 as stored: a :class:`~.lazyexpr.LazyExpr` stays unparsed);
    ``kernel_source`` finds or makes its kernel module, ``domain`` holds the sampled facts.
    """

    fields: dict[str, Any]
    kernel_source: SurfaceKernels
    domain: DomainFacts


def _lookup(key: str | None, name: str | None) -> tuple[tuple[Any, str], dict[str, Any]] | None:
    """((module path, inputs hash), index facts) of the module the text key names, or None."""
    if key is None:
        return None
    if name is not None:
        found = find_builtin(name, key)
        return (found, {}) if found else None
    entry = index.lookup(key)
    return ((entry[0], entry[1]), entry[2]) if entry else None


def _value(x: Any) -> Any:
    return x.value if isinstance(x, LazyExpr) else x


def check_inputs(given: Mapping[str, Any], expressions: Callable[[], ExpressionSet]) -> Checked:
    """Normalise and check a surface's inputs in their documented order, choosing the route by the text key.

    ``given`` maps the fields of :class:`~.surface.GoursatSurface` to what its ``__init__`` got
    (U1 ... V2 unparsed); ``expressions`` gives the surface's expression set, read only when a
    module must be generated.
    """
    out: dict[str, Any] = {}
    params = normalise_params(given["params"])
    out["params"] = params
    names = tuple(params)
    raws = given_pieces(given["pieces"], given["U1"], given["U2"], given["U3"], given["u_range"])
    key = text_key([r[:3] for r in raws], given["V1"], given["V2"], names, given["name"])
    name = given["name"]
    hit = _lookup(key, name)
    lazy = hit is not None
    paths = piece_paths(len(raws), single=given["pieces"] is None)  # prefixes of an error's field
    with nullcontext() if lazy else stage("parsing the surface's expressions (SymPy)"):
        pieces = normalise_pieces(raws, names, lazy, paths)
        out["pieces"] = pieces
        out["u_range"] = u_range = (pieces[0].u_range[0], pieces[-1].u_range[1])
        if len(pieces) == 1:
            for n in ("U1", "U2", "U3"):
                out[n] = raw_field(pieces[0], n)
        for n in ("V1", "V2"):
            out[n] = normalise_meridian(given[n], n, names, lazy)
    if given["v_range"] is None:
        raise RangeError("v_range: expected a pair (a, b), got None. Give v_range=(a, b).", field="v_range")
    out["v_range"] = v_range = check_range(given["v_range"], "v_range")
    folds = given["folds"]
    tangent = isinstance(folds, str) and folds == "tangent"
    out["fold_rule"] = "tangent" if tangent else None
    if not tangent:
        out["folds"] = folds = normalise_folds(folds, u_range)
    if name is not None and not (isinstance(name, str) and name.isidentifier()):
        raise ExpressionError(f"name: expected an identifier, got {name!r}. Use letters, digits and _.", field="name")
    eps0 = given["eps0"]
    if eps0 is not None and (isinstance(eps0, bool) or eps0 not in (1, -1)):
        raise FoldError(
            f"eps0: expected +1 or -1 (the sign of eps on the first panel), got {eps0!r}. "
            "Give eps0=1 (default) or eps0=-1 to flip every eps.",
            field="eps0",
        )
    families = given["families"]
    if families is not None:
        with in_field("families"):
            out["families"] = families = normalise_families(families)
    markers = tuple(m for r in raws if (m := piece_marker(list(r[:3]))) is not None)
    used: list[str] | None = None
    if name is None:  # built-in families keep one parameter list for all their modules
        known = hit[1].get("used_params") if hit else None  # the text route: no expression parsed
        if isinstance(known, list):
            used = list(known)
        else:
            used = used_params(pieces, _value(out["V1"]), _value(out["V2"]), names)
    source = SurfaceKernels(
        expressions,
        builtin=name is not None,
        known=hit[0] if hit else None,
        text_key=key,
        markers=markers,
        used_params=used,
    )
    values = np.array([params[n] for n in names], dtype=np.float64)

    def sampled() -> DomainFacts:
        if lazy:
            checks = from_kernels(Kernels(source.module, provide=source.provide, allowed=families), values)
        else:
            checks = lambdified(pieces, _value(out["V1"]), _value(out["V2"]), names, values)
        return check_domain(tuple(p.u_range for p in pieces), v_range, checks, paths)

    if key is None:  # SymPy objects as inputs: nothing names them but themselves
        facts = sampled()
    else:
        numbers = bits(values, [p.u_range for p in pieces], v_range)
        facts = _DOMAIN.get_or((key, lazy, names, *numbers, tuple(paths)), sampled)
    if used is not None:
        warn_unused_params(params, used)
    if tangent:
        out["folds"] = folds = facts.w_sign_changes
    out["eps0"] = int(eps0 if eps0 is not None else (facts.w_sign0 if tangent else 1))
    reflected = unfolded(facts.w_sign_changes, folds, u_range)
    if reflected and name is None:  # built-in families document their folds (banana: ERRATA 12)
        warn(rest_shape_message(reflected), RestShapeWarning)
    return Checked(out, source, facts)

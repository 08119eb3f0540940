"""The model of a scene: built from its spec, the model's typed errors turned into SceneErrors naming the key.

The parser checks only the TOML types.  Every value (ranges, folds, contiguous
pieces, expressions and their symbols, parameters, the banana's angles and
fold) is checked by the model objects themselves: :class:`~goursat_sym.model.surface.Piece`,
:class:`~goursat_sym.model.surface.GoursatSurface` and
:class:`~goursat_sym.model.families.banana.Banana`.  The scene key of a refusal
comes from the structure, never from the text of the message:

* each piece is built on its own (``surface.pieces[k]``, or ``surface`` for the U1, U2, U3
  form), and when it fails, each of its entries on its own (``.U1``, ``.U2``, ``.U3``, ``.u_range``);
* where one entry alone can raise the surface's exception, its class names it:
  :class:`~goursat_sym.errors.RangeError` -> ``surface.v_range`` (the u ranges were built with
  their pieces), :class:`~goursat_sym.errors.FoldError` -> ``surface.folds``;
* otherwise the model is asked again with one entry kept and every other one replaced by
  a neutral value it always accepts (the profile (1, u), U3 = 0, the meridian (1, v), the
  banana of Fig. 3): the first entry refused alone, with the same exception class, is the key.
  A failure of two entries together names the piece (a jump between pieces) or the table
  (V1 + U3 = 0 somewhere).

>>> from goursat_sym.app.scene.spec import PieceSpec, SurfaceSpec
>>> bad = SurfaceSpec((PieceSpec("2 + cos(u)", "sin(u)", u_range=(0.0, 2.0)),), "cos(v)", "-2*sin(v)", (-1.0, 1.0))
>>> try:
...     user_surface(bad, None, "<doc>", None)
... except SceneError as exc:
...     print(exc.key)
surface.V2
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator, Sequence
from functools import lru_cache
from typing import Any, Protocol

from ...constants import BANANA_DEFAULTS
from ...errors import (
    DegenerateSurfaceError,
    FoldError,
    GoursatError,
    MissingParameterError,
    ParameterValueError,
    PieceError,
    RangeError,
    SceneError,
    UnknownSymbolError,
)
from ...model.families.banana import PARAMS, Banana, banana_surface
from ...model.surface import GoursatSurface, Piece

__all__ = ["scene_error", "piece_keys", "user_surface", "banana_shell"]

#: A profile the model accepts on every u range: U1^2 + U2^2 = 1 + u^2 > 0, |U'| = 1, real, C1 across pieces.
NEUTRAL_PIECE: dict[str, str] = {"U1": "1", "U2": "u", "U3": "0"}
#: A meridian it accepts with that profile: V2' = 1 > 0, V1 + U3 = 1.
NEUTRAL_MERIDIAN: dict[str, Any] = {"V1": "1", "V2": "v", "v_range": (-1.0, 1.0)}
BANANA_KEYS: tuple[str, ...] = (*PARAMS, "v0")

#: What the model's fix means in a scene file, by exception class.
_SCENE_FIX: dict[type[GoursatError], str] = {
    UnknownSymbolError: " In a scene: give each free symbol a value in [surface] as params = {name = value}.",
    MissingParameterError: " In a scene: write params = {name = <number>} in [surface].",
    ParameterValueError: " In a scene: write params = {name = <finite number>} in [surface].",
}


class PieceLike(Protocol):
    """What :func:`user_surface` reads of a piece (:class:`~.spec.PieceSpec`)."""

    @property
    def U1(self) -> str: ...
    @property
    def U2(self) -> str: ...
    @property
    def U3(self) -> str: ...
    @property
    def u_range(self) -> tuple[float, float]: ...


class SurfaceLike(Protocol):
    """What :func:`user_surface` reads of a surface spec (:class:`~.spec.SurfaceSpec`)."""

    @property
    def pieces(self) -> Sequence[PieceLike]: ...
    @property
    def V1(self) -> str: ...
    @property
    def V2(self) -> str: ...
    @property
    def v_range(self) -> tuple[float, float]: ...
    @property
    def folds(self) -> tuple[float, ...] | str: ...
    @property
    def params(self) -> tuple[tuple[str, float], ...]: ...


class BananaLike(Protocol):
    """What :func:`banana_shell` reads of a banana spec (:class:`~.spec.BananaSpec`); hashable."""

    @property
    def R1(self) -> float: ...
    @property
    def alpha1(self) -> float: ...
    @property
    def alpha2(self) -> float: ...
    @property
    def b(self) -> float: ...
    @property
    def c(self) -> float: ...
    @property
    def d(self) -> float: ...
    @property
    def v0(self) -> float: ...
    @property
    def fold(self) -> str | float: ...
    def __hash__(self) -> int: ...


def scene_error(where: str, source: str | None, key: str, text: str) -> SceneError:
    """``SceneError("scene <where>: <key>: <text>")`` with its key and file."""
    return SceneError(f"scene {where}: {key}: {text}", key=key, path=source)


def _refused(where: str, source: str | None, key: str, exc: GoursatError, fix: str = "") -> SceneError:
    """The model's message after the scene key (its own ``name:`` dropped when the key ends with that name)."""
    text, leaf = str(exc), key.rsplit(".", 1)[-1]
    text = text[len(leaf) + 2:] if text.startswith(f"{leaf}: ") else text
    return scene_error(where, source, key, text + fix)


def _refuses(make: Callable[..., Any], exc_type: type[BaseException], kwargs: dict[str, Any]) -> bool:
    """Whether ``make(**kwargs)`` raises ``exc_type`` (another GoursatError, or none, is no); its warnings are muted."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            make(**kwargs)
        except exc_type:
            return True
        except GoursatError:
            return False
    return False


def piece_keys(n: int) -> tuple[str, ...]:
    """Scene keys of ``n`` pieces: ``surface`` for one (the U1, U2, U3 form), ``surface.pieces[k]`` otherwise."""
    return ("surface",) if n == 1 else tuple(f"surface.pieces[{k}]" for k in range(n))


def _piece(p: PieceLike, key: str, where: str, source: str | None) -> Piece:
    try:
        return Piece(U1=p.U1, U2=p.U2, U3=p.U3, u_range=p.u_range)
    except GoursatError as exc:
        alone = [(n, {**NEUTRAL_PIECE, n: getattr(p, n)}) for n in ("U1", "U2", "U3")]
        alone.append(("u_range", {**NEUTRAL_PIECE, "u_range": p.u_range}))
        entry = next((n for n, kw in alone if _refuses(Piece, type(exc), kw)), None)
        raise _refused(where, source, f"{key}.{entry}" if entry else key, exc) from exc


def user_surface(spec: SurfaceLike, families: tuple[str, ...] | None, where: str, source: str | None,
                 keys: Sequence[str] | None = None) -> GoursatSurface:
    """The GoursatSurface of ``spec`` (only ``families`` generated; None = all).

    ``keys`` are the scene keys of the pieces (default :func:`piece_keys`).  Raises
    :class:`~goursat_sym.errors.SceneError` naming the key the model refused.
    """
    keys = tuple(keys) if keys is not None else piece_keys(len(spec.pieces))
    pieces = tuple(_piece(p, k, where, source) for p, k in zip(spec.pieces, keys))
    rest = dict(V1=spec.V1, V2=spec.V2, v_range=spec.v_range, folds=spec.folds, params=dict(spec.params))
    try:
        return GoursatSurface(pieces=pieces, families=families, **rest)
    except GoursatError as exc:
        if isinstance(exc, RangeError):
            key = "surface.v_range"
        elif isinstance(exc, FoldError):
            key = "surface.folds"
        else:
            probes = _surface_probes(type(exc), pieces, keys, rest)
            key = next((k for k, kw in probes if _refuses(GoursatSurface, type(exc), kw)), "surface")
        raise _refused(where, source, key, exc, _SCENE_FIX.get(type(exc), "")) from exc


def _surface_probes(cls: type[GoursatError], pieces: tuple[Piece, ...], keys: tuple[str, ...],
                    rest: dict[str, Any]) -> Iterator[tuple[str, dict[str, Any]]]:
    """(key, GoursatSurface arguments with only that key's entries real), in scene order."""
    neutral: dict[str, Any] = {"pieces": (Piece(**NEUTRAL_PIECE),), **NEUTRAL_MERIDIAN}
    for name, value in rest["params"].items():
        yield f"surface.params.{name}", {**neutral, "params": {name: value}}
    if cls is PieceError:  # between pieces k and k + 1: their u ranges leave a gap, or the curves do not meet
        for k in range(len(pieces) - 1):
            ends = tuple(Piece(**NEUTRAL_PIECE, u_range=p.u_range) for p in pieces[k:k + 2])
            yield f"{keys[k + 1]}.u_range", {**neutral, "pieces": ends}
        for k in range(len(pieces) - 1):
            yield keys[k + 1], {**rest, "folds": (), "pieces": pieces[k:k + 2]}
        return
    params = {"params": rest["params"]}
    real_v = {"v_range": rest["v_range"], **params}
    alone = cls is not DegenerateSurfaceError  # one expression: unparsable, unknown symbols, not real
    if alone:
        yield "surface.V1", {**neutral, **real_v, "V1": rest["V1"]}
    yield "surface.V2", {**neutral, **real_v, "V2": rest["V2"]}
    for p, key in zip(pieces, keys):
        if alone:
            for n in ("U1", "U2", "U3"):
                yield f"{key}.{n}", {**neutral, **params, "pieces": (Piece(**{**NEUTRAL_PIECE, n: getattr(p, n)},
                                                                          u_range=p.u_range),)}
        yield key, {**neutral, **params, "pieces": (Piece(U1=p.U1, U2=p.U2, U3=0, u_range=p.u_range),)}


@lru_cache(maxsize=32)
def _shell(spec: BananaLike) -> Banana:
    """One Banana per spec: the parser (which checks it) and the scene share it."""
    return Banana(spec.R1, spec.alpha1, spec.alpha2, spec.b, spec.c, spec.d, spec.v0, fold=spec.fold)


def banana_shell(spec: BananaLike, where: str, source: str | None) -> Banana:
    """The :class:`~goursat_sym.Banana` of ``spec``; raises SceneError naming the refused key (``banana.alpha2``)."""
    try:
        return _shell(spec)
    except GoursatError as exc:
        values = {k: getattr(spec, k) for k in BANANA_KEYS}
        neutral = {k: BANANA_DEFAULTS[k] for k in BANANA_KEYS}
        key = next((f"banana.{k}" for k in BANANA_KEYS if _refuses(banana_surface, GoursatError,
                                                                    {**neutral, k: values[k]})), None)
        if key is None:
            key = "banana" if _refuses(banana_surface, GoursatError, values) else "banana.fold"
        raise _refused(where, source, key, exc) from exc

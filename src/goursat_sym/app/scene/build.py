"""The model of a scene: built once from its spec, the model's typed errors turned into SceneErrors naming the key.

The parser checks only the TOML types.  Every value (ranges, folds, contiguous
pieces, expressions and their symbols, parameters, a family's parameters) is checked
by the model objects themselves: :class:`~goursat_sym.model.surface.Piece`,
:class:`~goursat_sym.model.surface.GoursatSurface` and the family's ``build``.  The key of
a refusal is the error's ``field`` (:attr:`goursat_sym.errors.GoursatError.field`, set where
the model raised it) in the scene's words, never guessed from the text of the message:

* ``[surface]``: ``pieces[k].<entry>`` -> the key of piece k (``surface.pieces[k]``, or
  ``surface`` for the U1, U2, U3 form) with its entry, ``V1``, ``v_range``, ``folds``,
  ``params.a`` -> ``surface.<field>``; no field (V1 + U3 = 0 somewhere) -> ``surface``;
* a registered family's table ``[<family>]``: a parameter's name -> ``<family>.<name>``;
  anything else -> the table.

>>> from goursat_sym.app.scene.spec import PieceSpec, SurfaceSpec
>>> bad = SurfaceSpec((PieceSpec("2 + cos(u)", "sin(u)", u_range=(0.0, 2.0)),), "cos(v)", "-2*sin(v)", (-1.0, 1.0))
>>> try:
...     user_surface(bad, None, "<doc>", None)
... except SceneError as exc:
...     print(exc.key)
surface.V2
>>> surface_key("pieces[1].u_range", ("surface.pieces[0]", "surface.pieces[1]")), surface_key(None, ("surface",))
('surface.pieces[1].u_range', 'surface')
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any, Protocol

from ...constants import SCENE_DEFAULTS
from ...errors import (
    GoursatError,
    MissingParameterError,
    ParameterValueError,
    SceneError,
    UnknownSymbolError,
    in_field,
)
from ...model.families.family import Family
from ...model.families.registry import family_of
from ...model.surface import GoursatSurface, Piece

__all__ = [
    "scene_error",
    "piece_keys",
    "surface_key",
    "member_key",
    "with_defaults",
    "table_family",
    "user_surface",
    "family_member",
]

#: What the model's fix means in a scene file, by exception class.
_SCENE_FIX: dict[type[GoursatError], str] = {
    UnknownSymbolError: " In a scene: give each free symbol a value in [surface] as params = {name = value}.",
    MissingParameterError: " In a scene: write params = {name = <number>} in [surface].",
    ParameterValueError: " In a scene: write params = {name = <finite number>} in [surface].",
}
_PIECE = re.compile(r"^pieces\[(\d+)\](?:\.(.*))?$")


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


class MemberLike(Protocol):
    """What :func:`family_member` reads of a family member's spec (:class:`~.spec.MemberSpec`)."""

    @property
    def table(self) -> str: ...
    @property
    def values(self) -> dict[str, Any]: ...


def scene_error(where: str, source: str | None, key: str, text: str) -> SceneError:
    """``SceneError("scene <where>: <key>: <text>")`` with its key and file."""
    return SceneError(f"scene {where}: {key}: {text}", key=key, path=source)


def _refused(where: str, source: str | None, key: str, exc: GoursatError, fix: str = "") -> SceneError:
    """The model's message after the scene key (its own ``name:`` dropped when the key ends with that name)."""
    text, leaf = str(exc), key.rsplit(".", 1)[-1]
    text = text[len(leaf) + 2 :] if text.startswith(f"{leaf}: ") else text
    return scene_error(where, source, key, text + fix)


def piece_keys(n: int) -> tuple[str, ...]:
    """Scene keys of ``n`` pieces: ``surface`` for one (the U1, U2, U3 form), ``surface.pieces[k]`` otherwise."""
    return ("surface",) if n == 1 else tuple(f"surface.pieces[{k}]" for k in range(n))


def surface_key(field: str | None, keys: Sequence[str]) -> str:
    """The scene key of a model error's ``field`` on a ``[surface]`` whose pieces have the scene keys ``keys``."""
    if field is None:
        return "surface"
    m = _PIECE.match(field)
    if m and int(m.group(1)) < len(keys):
        return f"{keys[int(m.group(1))]}.{m.group(2)}" if m.group(2) else keys[int(m.group(1))]
    return f"surface.{field}"


def member_key(field: str | None, table: str, family: Family) -> str:
    """The scene key of a model error's ``field`` on a family member's ``[table]``: its parameter, or the table."""
    return f"{table}.{field}" if field in family.parameter_names else table


def user_surface(
    spec: SurfaceLike,
    families: tuple[str, ...] | None,
    where: str,
    source: str | None,
    keys: Sequence[str] | None = None,
) -> GoursatSurface:
    """The GoursatSurface of ``spec`` (only ``families`` generated; None = all), built once.

    ``keys`` are the scene keys of the pieces (default :func:`piece_keys`).  Raises
    :class:`~goursat_sym.errors.SceneError` naming the key of the refused field.
    """
    keys = tuple(keys) if keys is not None else piece_keys(len(spec.pieces))
    try:
        pieces = []
        for k, p in enumerate(spec.pieces):
            with in_field(f"pieces[{k}]"):
                pieces.append(Piece(U1=p.U1, U2=p.U2, U3=p.U3, u_range=p.u_range))
        return GoursatSurface(
            pieces=tuple(pieces),
            families=families,
            V1=spec.V1,
            V2=spec.V2,
            v_range=spec.v_range,
            folds=spec.folds,
            params=dict(spec.params),
        )
    except GoursatError as exc:
        key = surface_key(exc.field, keys)
        raise _refused(where, source, key, exc, _SCENE_FIX.get(type(exc), "")) from exc


def with_defaults(family: Family, defaults: Mapping[str, Any]) -> Family:
    """``family`` with the parameters named in ``defaults`` given those defaults (a scene's own values)."""
    return replace(
        family,
        parameters=tuple(replace(p, default=defaults[p.name]) if p.name in defaults else p for p in family.parameters),
    )


def table_family(table: str) -> Family:
    """The registered family a scene's ``[table]`` names, with the scenes' defaults for it
    (:data:`~goursat_sym.constants.SCENE_DEFAULTS`)."""
    return with_defaults(family_of(table), SCENE_DEFAULTS.get(table, {}))


def family_member(spec: MemberLike, family: Family, where: str, source: str | None) -> Any:
    """``family.build(spec.values)``, built once; a refusal raises SceneError naming ``<table>.<parameter>``."""
    try:
        return family.build(spec.values)
    except GoursatError as exc:
        raise _refused(where, source, member_key(exc.field, spec.table, family), exc) from exc

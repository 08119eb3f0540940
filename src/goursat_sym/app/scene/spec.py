"""What a scene declares: a surface (or a member of a registered family) and the outputs, as frozen dataclasses.

Each output's options are stated once, here: a field of its dataclass made by :func:`count`,
:func:`number`, :func:`flag`, :func:`choice`, :func:`poisson`, :func:`h_list` or
:func:`v_values` carries its default and an :class:`Option` (its kind, bounds and the fix
an error suggests); :func:`options` lists them.  The parser (:mod:`.reader`) reads this
schema, checks each TOML value against it and builds the output by keyword; rules between
options are the output's :meth:`Output.conflict`.  The values of a ``[surface]`` or of a
family's table are checked by the model when it is built (:mod:`.build`).  Built directly, a
spec is trusted until then.

>>> PointsOutput((HValue(0.5, of_h_max=True),), n_u=8).families(has_folds=False)
('profile', 'theta', 'meridian')
>>> str(HValue(0.5, of_h_max=True)), HValue(0.5, of_h_max=True).resolve(0.4), HValue.parse("0.25*h_max")
('0.5*h_max', 0.2, HValue(value=0.25, of_h_max=True))
>>> {o.name: (o.default, o.option.kind) for o in options(FoldAnglesOutput)}
{'h': (None, 'h'), 'n_v': (32, 'count')}
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from ...constants import MESH_FIELD_FORMATS, MESH_FORMATS, POISSON, SIGMA
from ...kernelspec import SHAPE_FAMILIES, families_for
from ..figures import FIGURES
from . import build

if TYPE_CHECKING:
    from ...model.surface import GoursatSurface

__all__ = [
    "HValue",
    "PieceSpec",
    "SurfaceSpec",
    "MemberSpec",
    "Option",
    "OptionField",
    "options",
    "Conflict",
    "Output",
    "PointsOutput",
    "CurvatureOutput",
    "EnergyOutput",
    "FoldAnglesOutput",
    "MeshOutput",
    "FiguresOutput",
    "ViewOutput",
    "OUTPUT_KINDS",
    "MAX_GRID",
]

#: Largest grid count a scene may ask for along u or v.
MAX_GRID = 10_000
_H_RE = re.compile(r"^\s*(?:([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*\*\s*)?h_max\s*$")


@dataclass(frozen=True)
class HValue:
    """A deformation h: absolute (``value``) or relative to h_max (``value * h_max``)."""

    value: float
    of_h_max: bool = False

    @classmethod
    def parse(cls, text: str) -> HValue | None:
        """``"h_max"`` or ``"<fraction>*h_max"`` as an HValue (the fraction not checked), None for any other text."""
        m = _H_RE.match(text)
        if not m:
            return None
        return cls(float(m.group(1)) if m.group(1) else 1.0, True)

    def resolve(self, h_max: float) -> float:
        """The deformation for a surface whose h_max is ``h_max``."""
        return self.value * h_max if self.of_h_max else self.value

    @property
    def label(self) -> str:
        """Short text for file names: ``0.1`` or ``0.999hmax``."""
        return f"{self.value:g}hmax" if self.of_h_max else f"{self.value:g}"

    def __str__(self) -> str:
        return f"{self.value!r}*h_max" if self.of_h_max else repr(self.value)


@dataclass(frozen=True)
class PieceSpec:
    """One smooth piece of a user profile: expressions as strings, and its u range."""

    U1: str
    U2: str
    U3: str = "0"
    u_range: tuple[float, float] = (0.0, 1.0)


@dataclass(frozen=True)
class SurfaceSpec:
    """A user surface: pieces (one for the U1, U2, U3 form), V1, V2, ranges, folds, params.

    ``folds`` is a tuple of u positions, or ``"tangent"`` (folds where w = U1 U2' - U2 U1'
    changes sign, found by the model; counted as folded when choosing kernel families).
    Its family is that of the built surface (its ``params``; :func:`goursat_sym.model.families.family_of`).
    """

    table: ClassVar[str] = "surface"
    pieces: tuple[PieceSpec, ...]
    V1: str
    V2: str
    v_range: tuple[float, float]
    folds: tuple[float, ...] | str = ()
    params: tuple[tuple[str, float], ...] = ()

    @property
    def has_folds(self) -> bool:
        return bool(self.folds)

    @property
    def u_range(self) -> tuple[float, float]:
        return (self.pieces[0].u_range[0], self.pieces[-1].u_range[1])

    @property
    def values(self) -> dict[str, Any]:
        """The parameter values (``params``)."""
        return dict(self.params)

    def with_values(self, values: Mapping[str, Any]) -> SurfaceSpec:
        """This spec with some ``params`` given new values (names checked by the caller)."""
        return dataclasses.replace(self, params=tuple((n, values.get(n, x)) for n, x in self.params))

    def build(
        self, families: tuple[str, ...] | None = None, where: str = "<scene>", source: str | None = None
    ) -> GoursatSurface:
        """The GoursatSurface (generating only ``families``; None = all).

        Raises :class:`~goursat_sym.errors.SceneError` naming the key the model refused.
        """
        return build.user_surface(self, families, where, source)


@dataclass(frozen=True)
class MemberSpec:
    """A member of a registered family: the scene's table named after the family, and its parameter values.

    ``params`` holds (name, value) in the family's order; ``spec.values`` is them as a dict and
    ``spec.<name>`` one of them (``spec.fold``).  The family checks the values when it builds the
    member (:mod:`.build`).

    >>> m = MemberSpec("ring", (("r", 0.5),))
    >>> m.values, m.r, m.with_values({"r": 0.6}).r
    ({'r': 0.5}, 0.5, 0.6)
    """

    table: str
    params: tuple[tuple[str, Any], ...] = ()

    @property
    def values(self) -> dict[str, Any]:
        """The family's parameter values."""
        return dict(self.params)

    def with_values(self, values: Mapping[str, Any]) -> MemberSpec:
        """This spec with some parameters given new values (names checked by the caller)."""
        return dataclasses.replace(self, params=tuple((n, values.get(n, x)) for n, x in self.params))

    def __getattr__(self, name: str) -> Any:
        if name in ("table", "params") or name.startswith("__"):  # not set yet (copying, unpickling)
            raise AttributeError(name)
        for n, x in self.params:
            if n == name:
                return x
        raise AttributeError(f"{type(self).__name__} of [{self.table}] has no parameter {name!r}")


# --------------------------------------------------------------------------- the options' schema
@dataclass(frozen=True)
class Option:
    """How a scene reads one option of an output: what kind of value, its bounds, the fix an error suggests.

    ``kind``: ``"h"`` (deformations: numbers >= 0 or ``"<fraction>*h_max"``), ``"count"`` (an
    integer in [lo, hi]), ``"number"`` (a finite number within the bounds), ``"poisson"``
    (Poisson's ratio in (-1, 0.5]),
    ``"flag"`` (a boolean), ``"choice"`` (one of ``choices``), ``"v"`` (numbers inside the
    scene's v_range), ``"names"`` (a non-empty array of ``choices``).  ``fix`` may use
    ``{name}`` and ``{default}``.
    """

    kind: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    fix: str = ""

    def bounds(self) -> str:
        """The bounds in interval notation (``" in [1e-14, 0.1]"``), or ``""``."""
        if self.lo is None and self.hi is None:
            return ""
        left = "-inf" if self.lo is None else repr(self.lo)
        right = "inf" if self.hi is None else repr(self.hi)
        return (
            f" in {'(' if self.lo_open or self.lo is None else '['}{left}, {right}"
            f"{')' if self.hi_open or self.hi is None else ']'}"
        )

    def admits(self, x: float) -> bool:
        """Whether the number ``x`` is finite and within the bounds."""
        lo_ok = self.lo is None or (x > self.lo if self.lo_open else x >= self.lo)
        hi_ok = self.hi is None or (x < self.hi if self.hi_open else x <= self.hi)
        return math.isfinite(x) and lo_ok and hi_ok


@dataclass(frozen=True)
class OptionField:
    """One option of an output class: its name, its default (None: required, or None itself) and its :class:`Option`."""

    name: str
    default: Any
    required: bool
    option: Option


def _opt(default: Any, option: Option) -> Any:
    required = default is dataclasses.MISSING
    kw: dict[str, Any] = {} if required else {"default": default}
    return dataclasses.field(metadata={"option": option}, **kw)


def h_list(required: bool = True) -> Any:
    """Deformations h (a number, a list, ``"<fraction>*h_max"``); not required: empty by default."""
    return _opt(dataclasses.MISSING if required else (), Option("h"))


def count(default: int, lo: int = 2, hi: int = MAX_GRID) -> Any:
    """A grid count in [lo, hi]."""
    return _opt(default, Option("count", lo=lo, hi=hi, fix="write {name} = {default}, say."))


def number(
    default: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    fix: str = "",
) -> Any:
    """A finite number within the bounds."""
    return _opt(default, Option("number", lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, fix=fix))


def poisson() -> Any:
    """Poisson's ratio ``nu`` in (-1, 0.5], default :data:`~goursat_sym.constants.POISSON`."""
    return _opt(
        POISSON,
        Option(
            "poisson",
            lo=-1.0,
            hi=0.5,
            lo_open=True,
            fix=f"nu is Poisson's ratio here, in (-1, 0.5]: write nu = {POISSON}.",
        ),
    )


def flag(default: bool | None) -> Any:
    """A boolean (``default`` None: decided by the output when not given)."""
    return _opt(default, Option("flag"))


def choice(default: str, choices: tuple[str, ...]) -> Any:
    """One of ``choices``."""
    return _opt(default, Option("choice", choices=choices))


def v_values() -> Any:
    """v values inside the scene's v_range (None: an n_v grid instead)."""
    return _opt(None, Option("v", fix="give v inside v_range."))


def options(cls: type[Output]) -> tuple[OptionField, ...]:
    """The options of an output class, in declaration order (what the parser reads)."""
    out = []
    for f in dataclasses.fields(cls):
        opt = f.metadata.get("option")
        if opt is not None:
            required = f.default is dataclasses.MISSING
            out.append(OptionField(f.name, None if required else f.default, required, opt))
    return tuple(out)


@dataclass(frozen=True)
class Conflict:
    """Two options that do not go together (:meth:`Output.conflict`): the key at fault, expected, got, the fix."""

    key: str
    expected: str
    got: str
    fix: str


@dataclass(frozen=True)
class Output:
    """Base of the output specs; ``kind`` is the key in ``[outputs]``.

    Grid counts are ``n_u``, ``n_v`` (``nu`` is Poisson's ratio).
    ``exclusive``: pairs of options that may not both be given.
    """

    kind: ClassVar[str] = ""
    exclusive: ClassVar[tuple[tuple[str, str], ...]] = ()

    def families(self, has_folds: bool) -> tuple[str, ...]:
        """Kernel families this output needs (the shape families are always there)."""
        return SHAPE_FAMILIES

    def conflict(self, table: str, closed: bool) -> Conflict | None:
        """Options that do not go together in a scene whose model is its ``[table]``; ``closed``: whether the
        family closes the member's shell by its mirror image and planar caps (``Family.closed_by_mirror``)."""
        return None


@dataclass(frozen=True)
class PointsOutput(Output):
    """Points S(u, v, h) on an n_u x n_v grid (or at the given v values): CSV h, u, v, x, y, z."""

    kind: ClassVar[str] = "points"
    exclusive: ClassVar[tuple[tuple[str, str], ...]] = (("v", "n_v"),)
    h: tuple[HValue, ...] = h_list()
    n_u: int = count(32)
    n_v: int = count(32, lo=1)
    v: tuple[float, ...] | None = v_values()


@dataclass(frozen=True)
class CurvatureOutput(Output):
    """K, H, k1, k2 on an n_u x n_v grid: CSV h, u, v, K, H, k1, k2."""

    kind: ClassVar[str] = "curvature"
    h: tuple[HValue, ...] = h_list()
    n_u: int = count(32)
    n_v: int = count(32)

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + families_for("curvatures")


@dataclass(frozen=True)
class EnergyOutput(Output):
    """Bending, fold and total energies: CSV h, E_b, E_fold, E_total, error (``nu``: Poisson's ratio)."""

    kind: ClassVar[str] = "energy"
    h: tuple[HValue, ...] = h_list()
    rtol: float = number(1e-8, 1e-14, 1e-1, fix="write rtol = 1e-8, say.")
    nu: float = poisson()
    sigma: float = number(SIGMA, 0.0, lo_open=True, fix=f"sigma > 0: write sigma = {SIGMA:.5g}, say.")
    B: float = number(1.0, 0.0, lo_open=True, fix="B > 0: write B = 1.0.")
    model: str = choice("paper", ("paper", "koiter"))

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + _energy_families(has_folds)


@dataclass(frozen=True)
class FoldAnglesOutput(Output):
    """Fold angles alpha_i(v, h) on n_v points of v: CSV fold, u, v, h, alpha (header only without folds)."""

    kind: ClassVar[str] = "fold_angles"
    h: tuple[HValue, ...] = h_list()
    n_v: int = count(32, lo=1)

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + (families_for("fold_angles") if has_folds else ())


@dataclass(frozen=True)
class MeshOutput(Output):
    """Meshes at each h, written by ``goursat_sym.app.export.write_mesh``: mesh_h<h>.<format>.

    ``fields`` (vtu, vtk only; default False, so a mesh is shape only) adds the point data
    K, H, k1, k2 and the bending density (Poisson's ratio ``nu``): curvature kernels.
    ``caps`` (with ``mirror``) closes the v ends of a shell its family closes by the mirror image.
    """

    kind: ClassVar[str] = "mesh"
    h: tuple[HValue, ...] = h_list()
    n_u: int = count(64)
    n_v: int = count(64)
    format: str = choice("vtu", MESH_FORMATS)
    mirror: bool = flag(False)
    caps: bool = flag(False)
    fields: bool = flag(False)
    nu: float = poisson()

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + (families_for("curvatures") if self.fields else ())

    def conflict(self, table: str, closed: bool) -> Conflict | None:
        if self.fields and self.format not in MESH_FIELD_FORMATS:
            return Conflict(
                "fields",
                f"fields = true only with format in {list(MESH_FIELD_FORMATS)}",
                f"format = {self.format!r}",
                'use format = "vtu", or drop fields.',
            )
        if self.caps and not self.mirror:
            return Conflict(
                "caps",
                "caps = true only with mirror = true",
                "mirror = false",
                "add mirror = true (the caps close the mirrored shell).",
            )
        if self.caps and not closed:
            return Conflict(
                "caps",
                "caps = true only for a shell its family closes by the mirror image and planar caps",
                f"a [{table}] scene, whose family does not",
                "drop caps (mirror = true alone adds the mirror image).",
            )
        return None


@dataclass(frozen=True)
class FiguresOutput(Output):
    """Paper figures by name, rendered by :func:`goursat_sym.app.figures.render_figures` into ``<name>.png``.

    In a scene it is an array of names (``figures = ["fig3"]``), not a table.
    """

    kind: ClassVar[str] = "figures"
    names: tuple[str, ...] = _opt(
        dataclasses.MISSING, Option("names", choices=tuple(FIGURES), fix='write figures = ["fig3"].')
    )


@dataclass(frozen=True)
class ViewOutput(Output):
    """An interactive HTML view (:func:`goursat_sym.app.view.view`): ``view.html``, one frame per h.

    ``h`` empty: 24 values in [0, 0.99 h_max].  ``mirror`` None: on where the scene's family closes the shell
    by its mirror image (``Family.closed_by_mirror``).
    """

    kind: ClassVar[str] = "view"
    h: tuple[HValue, ...] = h_list(required=False)
    field: str = choice("H", ("K", "H", "k1", "k2", "bending_density"))
    n_u: int = count(64)
    n_v: int = count(64)
    mirror: bool | None = flag(None)
    nu: float = poisson()
    energy: bool = flag(True)

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + families_for("curvatures") + (_energy_families(has_folds) if self.energy else ())


def _energy_families(has_folds: bool) -> tuple[str, ...]:
    """The families of the energies (the fold energy's only with folds)."""
    return families_for("energy") + (families_for("fold_energy") if has_folds else ())


OUTPUT_KINDS: dict[str, type[Output]] = {
    c.kind: c
    for c in (PointsOutput, CurvatureOutput, EnergyOutput, FoldAnglesOutput, MeshOutput, FiguresOutput, ViewOutput)
}

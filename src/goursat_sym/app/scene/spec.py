"""What a scene declares: the surface (or built-in family) and the outputs, as frozen dataclasses.

The parser (:mod:`.parse`) fills these from TOML after checking the types; the
values are checked by the model when it is built (:mod:`.build`).  Built
directly, a spec is trusted until then.

>>> PointsOutput((HValue(0.5, of_h_max=True),), n_u=8).families(has_folds=False)
('profile', 'theta', 'meridian')
>>> str(HValue(0.5, of_h_max=True)), HValue(0.5, of_h_max=True).resolve(0.4)
('0.5*h_max', 0.2)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from ...constants import BANANA_DEFAULTS, POISSON, SIGMA
from ...kernelspec import SHAPE_FAMILIES
from ...model.renamed import RENAMED, check_renamed
from . import build

if TYPE_CHECKING:
    from ...model.families.banana import Banana
    from ...model.surface import GoursatSurface

__all__ = ["HValue", "PieceSpec", "SurfaceSpec", "BananaSpec", "Output", "PointsOutput", "CurvatureOutput",
           "EnergyOutput", "FoldAnglesOutput", "MeshOutput", "FiguresOutput", "ViewOutput",
           "OUTPUT_KINDS"]


@dataclass(frozen=True)
class HValue:
    """A deformation h: absolute (``value``) or relative to h_max (``value * h_max``)."""

    value: float
    of_h_max: bool = False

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
    """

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

    def build(self, families: tuple[str, ...] | None = None, where: str = "<scene>",
              source: str | None = None) -> GoursatSurface:
        """The GoursatSurface (generating only ``families``; None = all).

        Raises :class:`~goursat_sym.errors.SceneError` naming the key the model refused.
        """
        return build.user_surface(self, families, where, source)


@dataclass(frozen=True)
class BananaSpec:
    """The built-in banana seedpod family (:class:`goursat_sym.Banana`)."""

    R1: float
    alpha1: float
    alpha2: float
    b: float
    c: float
    d: float
    v0: float
    fold: str | float = BANANA_DEFAULTS["fold"]

    @property
    def has_folds(self) -> bool:
        return self.fold != "none"

    @property
    def v_range(self) -> tuple[float, float]:
        return (-self.v0, self.v0)

    def build(self, where: str = "<scene>", source: str | None = None) -> Banana:
        """The Banana shell; raises :class:`~goursat_sym.errors.SceneError` naming the key the model refused."""
        return build.banana_shell(self, where, source)


@dataclass(frozen=True)
class Output:
    """Base of the output specs; ``kind`` is the key in ``[outputs]``.

    Grid counts are ``n_u``, ``n_v``; the old ``nu``/``nv`` raise
    :class:`~goursat_sym.errors.RenamedArgumentError` naming the new spelling
    (``nu`` is Poisson's ratio, a field of :class:`EnergyOutput` only).
    """

    kind: ClassVar[str] = ""

    def __new__(cls, *args: Any, **kwargs: Any) -> Output:
        names = {f.name for f in dataclasses.fields(cls)}
        check_renamed(cls.__name__, {k: x for k, x in kwargs.items() if k in RENAMED and k not in names})
        return super().__new__(cls)

    def families(self, has_folds: bool) -> tuple[str, ...]:
        """Kernel families this output needs (the shape families are always there)."""
        return SHAPE_FAMILIES


@dataclass(frozen=True)
class PointsOutput(Output):
    """Points S(u, v, h) on an n_u x n_v grid (or at the given v values): CSV h, u, v, x, y, z."""

    kind: ClassVar[str] = "points"
    h: tuple[HValue, ...]
    n_u: int = 32
    n_v: int = 32
    v: tuple[float, ...] | None = None


@dataclass(frozen=True)
class CurvatureOutput(Output):
    """K, H, k1, k2 on an n_u x n_v grid: CSV h, u, v, K, H, k1, k2."""

    kind: ClassVar[str] = "curvature"
    h: tuple[HValue, ...]
    n_u: int = 32
    n_v: int = 32

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + ("curvature", "curvature_rest")


@dataclass(frozen=True)
class EnergyOutput(Output):
    """Bending, fold and total energies: CSV h, E_b, E_fold, E_total, error (``nu``: Poisson's ratio)."""

    kind: ClassVar[str] = "energy"
    h: tuple[HValue, ...]
    rtol: float = 1e-8
    nu: float = POISSON
    sigma: float = SIGMA
    B: float = 1.0
    model: str = "paper"

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + ("bending", "forms", "forms_rest") + (("normal_delta",) if has_folds else ())


@dataclass(frozen=True)
class FoldAnglesOutput(Output):
    """Fold angles alpha_i(v, h) on n_v points of v: CSV fold, u, v, h, alpha (header only without folds)."""

    kind: ClassVar[str] = "fold_angles"
    h: tuple[HValue, ...]
    n_v: int = 32

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + (("normal", "normal_rest") if has_folds else ())


@dataclass(frozen=True)
class MeshOutput(Output):
    """Meshes at each h, written by ``goursat_sym.app.export.write_mesh``: mesh_h<h>.<format>.

    ``fields`` (vtu, vtk only; default False, so a mesh is shape only) adds the point data
    K, H, k1, k2 and the bending density (Poisson's ratio ``nu``): curvature kernels.
    """

    kind: ClassVar[str] = "mesh"
    h: tuple[HValue, ...]
    n_u: int = 64
    n_v: int = 64
    format: str = "vtu"
    mirror: bool = False
    caps: bool = False
    fields: bool = False
    nu: float = POISSON

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + (("curvature", "curvature_rest") if self.fields else ())


@dataclass(frozen=True)
class FiguresOutput(Output):
    """Paper figures by name, rendered by :func:`goursat_sym.app.figures.render_figures` into ``<name>.png``."""

    kind: ClassVar[str] = "figures"
    names: tuple[str, ...]


@dataclass(frozen=True)
class ViewOutput(Output):
    """An interactive HTML view (:func:`goursat_sym.app.view.view`): ``view.html``, one frame per h.

    ``h`` empty: 24 values in [0, 0.99 h_max].  ``mirror`` None: on for a ``[banana]`` scene.
    """

    kind: ClassVar[str] = "view"
    h: tuple[HValue, ...] = ()
    field: str = "H"
    n_u: int = 64
    n_v: int = 64
    mirror: bool | None = None
    nu: float = POISSON
    energy: bool = True

    def families(self, has_folds: bool) -> tuple[str, ...]:
        energy = ("bending", "forms", "forms_rest") + (("normal_delta",) if has_folds else ()) if self.energy else ()
        return SHAPE_FAMILIES + ("curvature", "curvature_rest") + energy


OUTPUT_KINDS: dict[str, type[Output]] = {
    c.kind: c for c in (PointsOutput, CurvatureOutput, EnergyOutput, FoldAnglesOutput, MeshOutput, FiguresOutput,
                        ViewOutput)
}

"""Scenes: a TOML file that declares a surface and the outputs wanted, and compiles only what they need.

A scene declares EITHER a user surface ``[surface]`` (expressions as strings) OR a built-in
family ``[banana]``, and the outputs in ``[outputs]``::

    [scene]                                  # optional
    name = "quickstart"
    description = "README surface"

    [surface]                                # U1, U2, U3 (default 0), u_range -- or [[surface.pieces]]
    U1 = "a + cos(u)"
    U2 = "sin(u)"
    U3 = "0.3*u"
    V1 = "cos(v)"
    V2 = "2*sin(v)"
    u_range = [0, 2]
    v_range = [-1, 1]
    folds = [1.0]                            # optional
    params = {a = 2.0}                       # optional

    # [[surface.pieces]]                     # instead of U1, U2, U3, u_range: contiguous pieces
    # U1 = "2 + cos(u)"; U2 = "sin(u)"; U3 = 0; u_range = [0, 1]

    # [banana]                               # instead of [surface]
    # R1 = 1.0; alpha1 = 0.7752; alpha2 = 0.7752; b = 1.0; c = 10.0; d = 10.0; v0 = 0.94
    # fold = "jun1"                          # "none" (default), "jun1", "jun2", "tangent" or a number

    [outputs]
    points = {h = [0.0, 0.1], nu = 32, nv = 32}          # or v = [0.0] instead of nv (a trace)
    curvature = {h = [0.1], nu = 16, nv = 16}
    energy = {h = [0.01, 0.1], rtol = 1e-6, nu = 0.3}    # nu is Poisson's ratio here; sigma, B, model
    fold_angles = {h = [0.1], nv = 32}
    mesh = {h = 0.1, nu = 64, nv = 64, format = "vtu", mirror = true}   # fields = true: K, H, k1, k2 data
    figures = ["fig3"]                                   # rendered by scripts/reproduce_figures.py

``h`` is a number, a list of numbers, or strings ``"0.999*h_max"`` / ``"h_max"`` resolved
against the surface's h_max.  Every mistake raises :class:`~goursat_sym.errors.SceneError`
naming the key (``outputs.energy.rtol``), what was expected, what was got and the fix.

Model only what a scene requires: :meth:`Scene.families` lists the kernel families its
outputs need, and :meth:`Scene.surface` builds a :class:`~goursat_sym.GoursatSurface`
whose generated module contains only those (shape only: profile, theta, meridian; curvature
(and a mesh with ``fields = true``) adds curvature and curvature_rest; energy adds bending, forms, forms_rest and, with folds,
normal_delta; fold angles add normal and normal_rest when there are folds).  Built-in
families (``[banana]``) use the committed module in ``generated/``, which has every family.

Examples
--------
>>> sc = builtin_scene("shape_only")
>>> sc.families()
('profile', 'theta', 'meridian')
>>> [o.kind for o in sc.outputs]
['points', 'mesh']
"""

from __future__ import annotations

import difflib
import importlib
import io
import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ...errors import GoursatError, KernelError, SceneError

if TYPE_CHECKING:
    from ...model.families.banana import Banana
    from ...model.surface import GoursatSurface

__all__ = [
    "HValue",
    "PieceSpec",
    "SurfaceSpec",
    "BananaSpec",
    "Output",
    "PointsOutput",
    "CurvatureOutput",
    "EnergyOutput",
    "FoldAnglesOutput",
    "MeshOutput",
    "FiguresOutput",
    "OUTPUT_KINDS",
    "Scene",
    "load_scene",
    "parse_scene",
    "builtin_scene",
    "list_builtin_scenes",
]

#: Kernel families every surface needs (structure, theta, z, points, meshes).
SHAPE_FAMILIES: tuple[str, ...] = ("profile", "theta", "meridian")
MESH_FORMATS = ("vtu", "vtk", "ply", "obj", "stl")
MESH_FIELD_FORMATS = ("vtu", "vtk")
FIGURES = ("fig1", "fig2", "fig3", "fig4")
BANANA_FOLDS = ("none", "jun1", "jun2", "tangent")
MAX_GRID = 10_000


# --------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class HValue:
    """A deformation h: absolute (``value``) or relative to h_max (``value * h_max``)."""

    value: float
    of_h_max: bool = False

    def resolve(self, h_max: float) -> float:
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
    """A user surface: pieces (one for the U1, U2, U3 form), V1, V2, ranges, folds, params."""

    pieces: tuple[PieceSpec, ...]
    V1: str
    V2: str
    v_range: tuple[float, float]
    folds: tuple[float, ...] = ()
    params: tuple[tuple[str, float], ...] = ()

    @property
    def has_folds(self) -> bool:
        return bool(self.folds)

    @property
    def u_range(self) -> tuple[float, float]:
        return (self.pieces[0].u_range[0], self.pieces[-1].u_range[1])

    def build(self, families: tuple[str, ...] | None = None) -> GoursatSurface:
        """The GoursatSurface (generating only ``families``; None = all)."""
        from ...model.surface import GoursatSurface, Piece

        common = dict(V1=self.V1, V2=self.V2, v_range=self.v_range, folds=self.folds, params=dict(self.params),
                      families=families)
        if len(self.pieces) == 1:
            p = self.pieces[0]
            return GoursatSurface(U1=p.U1, U2=p.U2, U3=p.U3, u_range=p.u_range, **common)
        return GoursatSurface(pieces=[Piece(U1=p.U1, U2=p.U2, U3=p.U3, u_range=p.u_range) for p in self.pieces],
                              **common)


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
    fold: str | float = "none"

    @property
    def has_folds(self) -> bool:
        return self.fold != "none"

    @property
    def v_range(self) -> tuple[float, float]:
        return (-self.v0, self.v0)

    def build(self) -> Banana:
        from ...model.families.banana import Banana

        return Banana(self.R1, self.alpha1, self.alpha2, self.b, self.c, self.d, self.v0, fold=self.fold)


@dataclass(frozen=True)
class Output:
    """Base of the output specs; ``kind`` is the key in ``[outputs]``."""

    kind: ClassVar[str] = ""

    def families(self, has_folds: bool) -> tuple[str, ...]:
        """Kernel families this output needs (beyond nothing: the shape families are always there)."""
        return SHAPE_FAMILIES


@dataclass(frozen=True)
class PointsOutput(Output):
    """Points S(u, v, h) on a nu x nv grid (or at the given v values): CSV h, u, v, x, y, z."""

    kind: ClassVar[str] = "points"
    h: tuple[HValue, ...]
    nu: int = 32
    nv: int = 32
    v: tuple[float, ...] | None = None


@dataclass(frozen=True)
class CurvatureOutput(Output):
    """K, H, k1, k2 on a nu x nv grid: CSV h, u, v, K, H, k1, k2."""

    kind: ClassVar[str] = "curvature"
    h: tuple[HValue, ...]
    nu: int = 32
    nv: int = 32

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + ("curvature", "curvature_rest")


@dataclass(frozen=True)
class EnergyOutput(Output):
    """Bending, fold and total energies: CSV h, E_b, E_fold, E_total, error."""

    kind: ClassVar[str] = "energy"
    h: tuple[HValue, ...]
    rtol: float = 1e-8
    nu: float = 0.3
    sigma: float = 2 / math.sqrt(3)
    B: float = 1.0
    model: str = "paper"

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + ("bending", "forms", "forms_rest") + (("normal_delta",) if has_folds else ())


@dataclass(frozen=True)
class FoldAnglesOutput(Output):
    """Fold angles alpha_i(v, h) on nv points of v: CSV fold, u, v, h, alpha (header only without folds)."""

    kind: ClassVar[str] = "fold_angles"
    h: tuple[HValue, ...]
    nv: int = 32

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + (("normal", "normal_rest") if has_folds else ())


@dataclass(frozen=True)
class MeshOutput(Output):
    """Meshes at each h, written by ``goursat_sym.export.write_mesh``: mesh_h<h>.<format>.

    ``fields`` (vtu, vtk only; default False, so a mesh is shape only) adds the point data
    K, H, k1, k2 and the bending density (Poisson's ratio ``poisson``): curvature kernels.
    """

    kind: ClassVar[str] = "mesh"
    h: tuple[HValue, ...]
    nu: int = 64
    nv: int = 64
    format: str = "vtu"
    mirror: bool = False
    caps: bool = False
    fields: bool = False
    poisson: float = 0.3

    def families(self, has_folds: bool) -> tuple[str, ...]:
        return SHAPE_FAMILIES + (("curvature", "curvature_rest") if self.fields else ())


@dataclass(frozen=True)
class FiguresOutput(Output):
    """Paper figures by name, rendered by scripts/reproduce_figures.py (source checkouts) into ``<name>.png``."""

    kind: ClassVar[str] = "figures"
    names: tuple[str, ...]


OUTPUT_KINDS: dict[str, type[Output]] = {
    c.kind: c for c in (PointsOutput, CurvatureOutput, EnergyOutput, FoldAnglesOutput, MeshOutput, FiguresOutput)
}


# --------------------------------------------------------------------------- the scene
@dataclass(frozen=True)
class Scene:
    """A surface (or built-in family) spec and the outputs to compute from it.

    Build one with :func:`load_scene`, :func:`parse_scene` or :func:`builtin_scene`
    (they validate everything); direct construction trusts its arguments.
    """

    name: str
    spec: SurfaceSpec | BananaSpec
    outputs: tuple[Output, ...]
    description: str = ""
    source: str | None = field(default=None, compare=False)

    @property
    def where(self) -> str:
        return self.source or f"<{self.name}>"

    @property
    def has_folds(self) -> bool:
        return self.spec.has_folds

    def output(self, kind: str) -> Output | None:
        """The output spec of ``kind``, or None."""
        return next((o for o in self.outputs if o.kind == kind), None)

    def families(self) -> tuple[str, ...]:
        """The kernel families the outputs need, in ``codegen.FAMILIES`` order (shape families always)."""
        from ...kernelspec import normalise_families

        wanted: set[str] = set(SHAPE_FAMILIES)
        for o in self.outputs:
            wanted.update(o.families(self.has_folds))
        return normalise_families(tuple(wanted))

    # ------------------------------------------------------------ surface
    @cached_property
    def _banana(self) -> Banana:
        try:
            return self.spec.build()  # type: ignore[union-attr]
        except SceneError:
            raise
        except GoursatError as exc:
            key = "banana.fold" if "fold" in str(exc) else "banana"
            raise SceneError(f"scene {self.where}: {key}: {exc}", key=key, path=self.source) from exc

    @cached_property
    def _surface(self) -> GoursatSurface:
        if isinstance(self.spec, BananaSpec):
            return self._banana.surface
        return _build_user_surface(self.spec, self.families(), self.where, self.source)

    def surface(self, all_families: bool = False) -> GoursatSurface:
        """The GoursatSurface; its module has only :meth:`families` unless ``all_families``.

        A ``[banana]`` scene returns ``Banana(...).surface``, served by the committed
        ``generated/`` module (all families, nothing to generate).
        """
        if all_families and isinstance(self.spec, SurfaceSpec):
            return _build_user_surface(self.spec, None, self.where, self.source)
        return self._surface

    def banana(self) -> Banana:
        """The :class:`~goursat_sym.Banana` shell of a ``[banana]`` scene."""
        if not isinstance(self.spec, BananaSpec):
            raise SceneError(
                f"scene {self.where}: banana: expected a [banana] scene, got a [surface] scene. "
                "Use scene.surface() for user surfaces.", key="banana", path=self.source)
        return self._banana

    # ---------------------------------------------------------------- run
    def run(self, outdir: str | Path) -> dict[str, tuple[Path, ...]]:
        """Compute every output and write it into ``outdir``; returns kind -> written paths.

        Files: ``points.csv``, ``curvature.csv``, ``energy.csv``, ``fold_angles.csv``
        (CSV with a header line, ``%.17g``) and ``mesh_h<h>.<format>`` (by
        ``goursat_sym.export.write_mesh``, e.g. ``mesh_h0.26.vtu``, ``mesh_h0.999hmax.vtu``).
        All or nothing: everything is checked and computed first (meshes into a staging
        folder inside ``outdir``), then each file is put in place atomically
        (:func:`goursat_sym.atomic.write_atomic`, :func:`os.replace`).
        """
        import os
        import shutil
        import tempfile

        from ...atomic import ensure_dir, write_atomic

        outdir = Path(outdir)
        write_mesh = self._preflight()
        s = self.surface()
        h_max = s.h_max
        texts: dict[str, tuple[Path, str]] = {}
        for o in self.outputs:
            hs = _resolve_h(o, h_max, self.where, self.source)
            try:
                if isinstance(o, PointsOutput):
                    texts[o.kind] = (outdir / "points.csv", _points_csv(s, o, hs))
                elif isinstance(o, CurvatureOutput):
                    texts[o.kind] = (outdir / "curvature.csv", _curvature_csv(s, o, hs))
                elif isinstance(o, EnergyOutput):
                    texts[o.kind] = (outdir / "energy.csv", _energy_csv(s, o, hs))
                elif isinstance(o, FoldAnglesOutput):
                    texts[o.kind] = (outdir / "fold_angles.csv", _fold_angles_csv(s, o, hs))
            except (SceneError, KernelError):
                raise
            except GoursatError as exc:
                raise SceneError(f"scene {self.where}: outputs.{o.kind}: {exc}", key=f"outputs.{o.kind}",
                                 path=self.source) from exc
        written: dict[str, tuple[Path, ...]] = {}
        mesh = self.output("mesh")
        staged: list[tuple[Path, Path]] = []
        staging = None
        created = not outdir.exists()
        ok = False
        try:
            if isinstance(mesh, MeshOutput):
                ensure_dir(outdir)
                staging = Path(tempfile.mkdtemp(dir=outdir, prefix=".scene-staging-"))
                kw: dict[str, Any] = dict(nu=mesh.nu, nv=mesh.nv, mirror=mesh.mirror, fmt=mesh.format,
                                          fields=mesh.fields)
                if mesh.caps:
                    kw["caps"] = True
                if mesh.fields:
                    kw["poisson"] = mesh.poisson
                for hv, x in zip(mesh.h, _resolve_h(mesh, h_max, self.where, self.source)):
                    name = f"mesh_h{hv.label}.{mesh.format}"
                    try:
                        write_mesh(s, staging / name, h=x, **kw)
                    except (SceneError, KernelError):
                        raise
                    except GoursatError as exc:
                        raise SceneError(f"scene {self.where}: outputs.mesh: {exc}", key="outputs.mesh",
                                         path=self.source) from exc
                    except ImportError as exc:
                        raise SceneError(
                            f"scene {self.where}: outputs.mesh: expected the exporter's dependencies, got "
                            f"{exc.__class__.__name__}: {exc}. Fix: pip install 'goursat_sym[export]' (meshio), "
                            "or remove outputs.mesh.", key="outputs.mesh", path=self.source) from exc
                    staged.append((staging / name, outdir / name))
            figs = self.output("figures")
            if isinstance(figs, FiguresOutput):
                ensure_dir(outdir)
                if staging is None:
                    staging = Path(tempfile.mkdtemp(dir=outdir, prefix=".scene-staging-"))
                fig_dir = staging / "figures"
                _run_figures_script(figs.names, fig_dir, self.where, self.source)
                for name in figs.names:
                    staged.append((fig_dir / f"{name}.png", outdir / f"{name}.png"))
                written_figs = tuple(outdir / f"{name}.png" for name in figs.names)
            else:
                written_figs = ()
            for kind, (path, text) in texts.items():
                written[kind] = (write_atomic(path, text),)
            for tmp, final in staged:
                os.replace(tmp, final)
            meshes = tuple(final for _, final in staged if final not in written_figs)
            if meshes:
                written["mesh"] = meshes
            if written_figs:
                written["figures"] = written_figs
            ok = True
        finally:
            if staging is not None:
                shutil.rmtree(staging, ignore_errors=True)
                if not ok and created:
                    shutil.rmtree(outdir, ignore_errors=True)  # empty: it held only the staging folder
        return written

    def _preflight(self):  # noqa: ANN202
        """Refuse what cannot be produced before anything is computed or written."""
        figs = self.output("figures")
        if isinstance(figs, FiguresOutput) and _figures_script() is None:
            raise SceneError(
                f"scene {self.where}: outputs.figures: expected scripts/reproduce_figures.py next to the package "
                "(a source checkout), got none. Run from a checkout, or remove outputs.figures.",
                key="outputs.figures", path=self.source)
        if self.output("mesh") is None:
            return None
        from .. import export

        return export.write_mesh


def _figures_script() -> Path | None:
    """scripts/reproduce_figures.py of the source checkout this package runs from, if any."""
    p = Path(__file__).resolve().parents[4] / "scripts" / "reproduce_figures.py"
    return p if p.is_file() else None


def _run_figures_script(names: tuple[str, ...], out: Path, where: str, source: str | None) -> None:
    """Render the named paper figures into ``out`` with scripts/reproduce_figures.py (a subprocess)."""
    import subprocess
    import sys

    script = _figures_script()
    assert script is not None
    res = subprocess.run([sys.executable, str(script), "--quiet", "--out", str(out), "--only", ",".join(names)],
                         capture_output=True, text=True, check=False)
    missing = [n for n in names if not (out / f"{n}.png").is_file()]
    if res.returncode != 0 or missing:
        tail = (res.stderr or res.stdout).strip().splitlines()[-1:] or ["no output"]
        raise SceneError(f"scene {where}: outputs.figures: expected {list(names)} rendered, got exit code "
                         f"{res.returncode} ({tail[0]}). Run scripts/reproduce_figures.py directly to see why.",
                         key="outputs.figures", path=source)


def _build_user_surface(spec: SurfaceSpec, families: tuple[str, ...] | None, where: str,
                        source: str | None) -> GoursatSurface:
    from ...kernelspec import ALL_FAMILIES

    if families is not None and tuple(families) == ALL_FAMILIES:
        families = None
    try:
        return spec.build(families)
    except GoursatError as exc:
        key = _surface_key(str(exc), len(spec.pieces))
        raise SceneError(f"scene {where}: {key}: {exc}", key=key, path=source) from exc


def _surface_key(msg: str, npieces: int) -> str:
    """Best dotted key for an error message of GoursatSurface."""
    m = re.match(r"piece (\d+) (U[123])", msg)
    if m:
        return f"surface.{m.group(2)}" if npieces == 1 else f"surface.pieces[{m.group(1)}].{m.group(2)}"
    m = re.match(r"pieces? (\d+)(?: and (\d+))?", msg)
    if m:
        if npieces == 1:
            return "surface"
        return f"surface.pieces[{m.group(2) or m.group(1)}]"
    for key in ("V1 + U3", "V1", "V2", "u_range", "v_range", "folds", "params"):
        if msg.startswith(key):
            return "surface." + key.split()[0]
    return "surface"


def _resolve_h(o: Output, h_max: float, where: str, source: str | None) -> list[float]:
    hs = getattr(o, "h", ())
    out = []
    for i, hv in enumerate(hs):
        x = hv.resolve(h_max)
        if not (math.isfinite(x) and 0.0 <= x <= h_max):
            key = f"outputs.{o.kind}.h[{i}]"
            raise SceneError(
                f"scene {where}: {key}: expected 0 <= h <= h_max={h_max!r}, got {hv} = {x!r}. "
                "Reduce h (or write it as a fraction of h_max, e.g. \"0.99*h_max\").", key=key, path=source)
        out.append(x)
    return out


# --------------------------------------------------------------------------- output writers
def _csv(columns: dict[str, np.ndarray]) -> str:
    data = np.column_stack([np.asarray(c, dtype=float).ravel() for c in columns.values()]) if columns else None
    buf = io.StringIO()
    if data is None or data.shape[0] == 0:
        return ",".join(columns) + "\n"
    np.savetxt(buf, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    return buf.getvalue()


def _grid(s: GoursatSurface, nu: int, nv: int | None, v: tuple[float, ...] | None) -> tuple[np.ndarray, np.ndarray]:
    uu = np.linspace(*s.u_range, nu)
    vv = np.asarray(v, dtype=float) if v is not None else np.linspace(*s.v_range, nv)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    return U.ravel(), V.ravel()


def _points_csv(s: GoursatSurface, o: PointsOutput, hs: list[float]) -> str:
    U, V = _grid(s, o.nu, o.nv, o.v)
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("h", "u", "v", "x", "y", "z")}
    for h in hs:
        P = s.points(U, V, h)
        for k, a in zip(cols, (np.full(U.shape, h), U, V, P[:, 0], P[:, 1], P[:, 2])):
            cols[k].append(a)
    return _csv({k: np.concatenate(a) for k, a in cols.items()})


def _curvature_csv(s: GoursatSurface, o: CurvatureOutput, hs: list[float]) -> str:
    U, V = _grid(s, o.nu, o.nv, None)
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("h", "u", "v", "K", "H", "k1", "k2")}
    for h in hs:
        c = s.curvatures(U, V, h)
        for k, a in zip(cols, (np.full(U.shape, h), U, V, c.K, c.H, c.k1, c.k2)):
            cols[k].append(a)
    return _csv({k: np.concatenate(a) for k, a in cols.items()})


def _energy_csv(s: GoursatSurface, o: EnergyOutput, hs: list[float]) -> str:
    h = np.asarray(hs, dtype=float)
    Eb, eb = s.bending_energy(h, nu=o.nu, B=o.B, rtol=o.rtol, model=o.model, return_error=True)
    if s.folds:
        Ef, ef = s.fold_energy(h, sigma=o.sigma, B=o.B, rtol=o.rtol, return_error=True)
    else:
        Ef, ef = np.zeros_like(h), np.zeros_like(h)
    return _csv({"h": h, "E_b": Eb, "E_fold": Ef, "E_total": np.asarray(Eb) + Ef, "error": np.asarray(eb) + ef})


def _fold_angles_csv(s: GoursatSurface, o: FoldAnglesOutput, hs: list[float]) -> str:
    vv = np.linspace(*s.v_range, o.nv)
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("fold", "u", "v", "h", "alpha")}
    for i, uf in enumerate(s.folds):
        for h in hs:
            a = s.fold_angle(i, vv, h)
            for k, x in zip(cols, (np.full(vv.shape, i), np.full(vv.shape, uf), vv, np.full(vv.shape, h), a)):
                cols[k].append(x)
    return _csv({k: (np.concatenate(a) if a else np.zeros(0)) for k, a in cols.items()})


# --------------------------------------------------------------------------- parsing
_MISSING = object()
_H_RE = re.compile(r"^\s*(?:([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*\*\s*)?h_max\s*$")


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _got(value: Any) -> str:
    if value is _MISSING:
        return "nothing (the key is missing)"
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({_kind(value)})"


class _Parser:
    """Validating reader of one scene document; every error names its dotted key."""

    def __init__(self, where: str, source: str | None) -> None:
        self.where = where
        self.source = source

    def error(self, key: str, expected: str, got: Any, fix: str, raw: bool = False) -> SceneError:
        g = got if raw else _got(got)
        return SceneError(f"scene {self.where}: {key}: expected {expected}, got {g}. Fix: {fix}", key=key,
                          path=self.source)

    def wrap(self, key: str, exc: Exception) -> SceneError:
        text = str(exc).replace("Add the missing names to params=... with a value",
                                "Add them to [surface] as params = {name = value}")
        return SceneError(f"scene {self.where}: {text}" if text.startswith(key) else
                          f"scene {self.where}: {key}: {text}", key=key, path=self.source)

    # ---------------------------------------------------------- primitives
    def keys(self, table: dict, prefix: str, allowed: tuple[str, ...]) -> None:
        for k in table:
            if k not in allowed:
                key = f"{prefix}.{k}" if prefix else k
                close = difflib.get_close_matches(str(k), allowed, n=1)
                fix = f"did you mean {close[0]!r}?" if close else f"remove it (allowed: {', '.join(allowed)})."
                raise self.error(key, f"one of the keys {list(allowed)}", k, fix, raw=False)

    def table(self, parent: dict, prefix: str, key: str, required: bool = True) -> dict | None:
        full = f"{prefix}.{key}" if prefix else key
        value = parent.get(key, _MISSING)
        if value is _MISSING:
            if required:
                raise self.error(full, "a table", value, f"add the [{full}] table.")
            return None
        if not isinstance(value, dict):
            raise self.error(full, "a table", value, f"write [{full}] with keys below it, or {key} = {{...}}.")
        return value

    def number(self, table: dict, prefix: str, key: str, default: Any = _MISSING, *, lo: float | None = None,
               hi: float | None = None, lo_open: bool = False, hi_open: bool = False, fix: str = "") -> float:
        full = f"{prefix}.{key}"
        value = table.get(key, _MISSING)
        if value is _MISSING and default is not _MISSING:
            return default
        return self.as_number(value, full, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, fix=fix)

    def as_number(self, value: Any, key: str, *, lo: float | None = None, hi: float | None = None,
                  lo_open: bool = False, hi_open: bool = False, fix: str = "") -> float:
        bounds = ""
        if lo is not None or hi is not None:
            left = "-inf" if lo is None else repr(lo)
            right = "inf" if hi is None else repr(hi)
            bounds = f" in {'(' if lo_open or lo is None else '['}{left}, {right}{')' if hi_open or hi is None else ']'}"
        expected = f"a finite number{bounds}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, expected, value, fix or f"write {key.rsplit('.', 1)[-1]} = <number>.")
        x = float(value)
        ok = math.isfinite(x)
        if ok and lo is not None:
            ok = x > lo if lo_open else x >= lo
        if ok and hi is not None:
            ok = x < hi if hi_open else x <= hi
        if not ok:
            raise self.error(key, expected, value, fix or "give a value in that range.")
        return x

    def integer(self, table: dict, prefix: str, key: str, default: int, lo: int = 2, hi: int = MAX_GRID) -> int:
        full = f"{prefix}.{key}"
        value = table.get(key, _MISSING)
        if value is _MISSING:
            return default
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.error(full, f"an integer in [{lo}, {hi}]", value, f"write {key} = {default}, say.")
        return int(value)

    def boolean(self, table: dict, prefix: str, key: str, default: bool) -> bool:
        value = table.get(key, _MISSING)
        if value is _MISSING:
            return default
        if not isinstance(value, bool):
            raise self.error(f"{prefix}.{key}", "a boolean (true or false)", value, f"write {key} = true or false.")
        return value

    def choice(self, table: dict, prefix: str, key: str, choices: tuple[str, ...], default: str) -> str:
        value = table.get(key, _MISSING)
        if value is _MISSING:
            return default
        if not isinstance(value, str) or value not in choices:
            close = difflib.get_close_matches(str(value), choices, n=1) if isinstance(value, str) else []
            fix = f"did you mean {close[0]!r}?" if close else f"write {key} = {choices[0]!r}."
            raise self.error(f"{prefix}.{key}", f"one of {list(choices)}", value, fix)
        return value

    def pair(self, value: Any, key: str) -> tuple[float, float]:
        if value is _MISSING or not isinstance(value, list) or len(value) != 2:
            raise self.error(key, "an array of two numbers [a, b] with a < b", value, f"write {key.rsplit('.', 1)[-1]} = [0, 1].")
        a = self.as_number(value[0], f"{key}[0]")
        b = self.as_number(value[1], f"{key}[1]")
        if not a < b:
            raise self.error(key, "a < b", value, "swap the bounds." if a > b else "give an interval of positive length.")
        return (a, b)

    def h_values(self, table: dict, prefix: str, h_max: float) -> tuple[HValue, ...]:
        key = f"{prefix}.h"
        value = table.get("h", _MISSING)
        if value is _MISSING:
            raise self.error(key, "a number, a list of numbers or strings such as \"0.99*h_max\"", value,
                             "add h = [0.0, 0.1].")
        items = value if isinstance(value, list) else [value]
        if not items:
            raise self.error(key, "at least one h value", value, "add h = [0.1], say.")
        out = []
        for i, x in enumerate(items):
            k = f"{key}[{i}]" if isinstance(value, list) else key
            if isinstance(x, str):
                m = _H_RE.match(x)
                if not m:
                    raise self.error(k, "a number, \"h_max\" or \"<fraction>*h_max\"", x, "write e.g. \"0.99*h_max\".")
                frac = float(m.group(1)) if m.group(1) else 1.0
                if not 0.0 <= frac <= 1.0:
                    raise self.error(k, "a fraction of h_max in [0, 1]", x, "0 <= h <= h_max: use a fraction <= 1.")
                hv = HValue(frac, True)
            else:
                hv = HValue(self.as_number(x, k, lo=0.0, fix="h >= 0: give a non-negative deformation."))
                if hv.value > h_max:
                    raise self.error(k, f"h <= h_max={h_max!r}", x,
                                     "reduce h, or write it as a fraction of h_max such as \"0.99*h_max\".")
            out.append(hv)
        return tuple(out)

    def expression(self, value: Any, key: str, var: str, params: tuple[str, ...]) -> str:
        import sympy as sp

        from ...symbolic.symbols import to_expr, u, v

        if value is _MISSING:
            example = "2 + cos(u)" if var == "u" else "cos(v)"
            raise self.error(key, f"an expression of {var} (a string)", value, f"add {key.rsplit('.', 1)[-1]} = \"{example}\".")
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise self.error(key, f"an expression of {var} (a string such as \"cos({var})\", or a number)", value,
                             "quote the expression.")
        text = value if isinstance(value, str) else repr(value)
        allowed = [u if var == "u" else v, *(sp.Symbol(n, real=True) for n in params)]
        try:
            to_expr(text, key, allowed=allowed)
        except GoursatError as exc:
            raise self.wrap(key, exc) from None
        return text

    # -------------------------------------------------------------- sections
    def surface(self, t: dict) -> SurfaceSpec:
        from ...symbolic.symbols import check_param_name

        self.keys(t, "surface", ("U1", "U2", "U3", "V1", "V2", "u_range", "v_range", "folds", "params", "pieces"))
        params: list[tuple[str, float]] = []
        ptab = self.table(t, "surface", "params", required=False) or {}
        for name in sorted(ptab):
            try:
                check_param_name(name)
            except GoursatError as exc:
                raise self.wrap(f"surface.params.{name}", exc) from None
            params.append((name, self.as_number(ptab[name], f"surface.params.{name}")))
        names = tuple(n for n, _ in params)
        if "pieces" in t:
            both = [k for k in ("U1", "U2", "U3", "u_range") if k in t]
            if both:
                raise self.error(f"surface.{both[0]}", "either [[surface.pieces]] or U1, U2, U3, u_range",
                                 f"both ({', '.join(both)} and pieces)", "keep only one of them.", raw=True)
            raw = t["pieces"]
            if not isinstance(raw, list) or not raw or not all(isinstance(p, dict) for p in raw):
                raise self.error("surface.pieces", "a non-empty array of tables [[surface.pieces]]", raw,
                                 "write one [[surface.pieces]] table per piece with U1, U2, U3, u_range.")
            pieces = []
            for k, p in enumerate(raw):
                pre = f"surface.pieces[{k}]"
                self.keys(p, pre, ("U1", "U2", "U3", "u_range"))
                pieces.append(self.piece(p, pre, names))
            for k in range(len(pieces) - 1):
                b, a = pieces[k].u_range[1], pieces[k + 1].u_range[0]
                if abs(a - b) > 1e-12 * max(1.0, abs(a), abs(b)):
                    raise self.error(f"surface.pieces[{k + 1}].u_range",
                                     f"a range starting where piece {k} ends (u = {b!r})", a,
                                     "make each piece start where the previous one ends.")
        else:
            pieces = [self.piece(t, "surface", names)]
        V1 = self.expression(t.get("V1", _MISSING), "surface.V1", "v", names)
        V2 = self.expression(t.get("V2", _MISSING), "surface.V2", "v", names)
        v_range = self.pair(t.get("v_range", _MISSING), "surface.v_range")
        a, b = pieces[0].u_range[0], pieces[-1].u_range[1]
        raw_folds = t.get("folds", [])
        if not isinstance(raw_folds, list):
            raw_folds = [raw_folds]
        folds = tuple(self.as_number(x, f"surface.folds[{i}]", lo=a, hi=b, lo_open=True, hi_open=True,
                                     fix="move the fold strictly inside u_range or drop it.")
                      for i, x in enumerate(raw_folds))
        for i in range(len(folds) - 1):
            if not folds[i + 1] > folds[i]:
                raise self.error(f"surface.folds[{i + 1}]", f"a position > {folds[i]!r} (strictly increasing)",
                                 folds[i + 1], "sort the folds and remove duplicates.")
        return SurfaceSpec(tuple(pieces), V1, V2, v_range, folds, tuple(params))

    def piece(self, t: dict, pre: str, names: tuple[str, ...]) -> PieceSpec:
        U1 = self.expression(t.get("U1", _MISSING), f"{pre}.U1", "u", names)
        U2 = self.expression(t.get("U2", _MISSING), f"{pre}.U2", "u", names)
        U3 = self.expression(t.get("U3", 0), f"{pre}.U3", "u", names)
        return PieceSpec(U1, U2, U3, self.pair(t.get("u_range", _MISSING), f"{pre}.u_range"))

    def banana(self, t: dict) -> BananaSpec:
        keys = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")
        self.keys(t, "banana", keys + ("fold",))
        half_pi = math.pi / 2
        vals = {}
        for k in ("R1", "b", "c", "d"):
            vals[k] = self.number(t, "banana", k, lo=0.0, lo_open=True, fix=f"{k} > 0: write e.g. {k} = 1.0.")
        vals["alpha1"] = self.number(t, "banana", "alpha1", lo=0.0, hi=half_pi, lo_open=True, hi_open=True)
        vals["alpha2"] = self.number(t, "banana", "alpha2", lo=0.0, hi=vals["alpha1"], lo_open=True,
                                     fix="0 < alpha2 <= alpha1: lower alpha2 (alpha2 = alpha1 gives two arcs).")
        vals["v0"] = self.number(t, "banana", "v0", lo=0.0, hi=half_pi, lo_open=True, hi_open=True)
        fold = t.get("fold", "none")
        if isinstance(fold, str):
            if fold not in BANANA_FOLDS:
                close = difflib.get_close_matches(fold, BANANA_FOLDS, n=1)
                raise self.error("banana.fold", f"one of {list(BANANA_FOLDS)} or a number", fold,
                                 f"did you mean {close[0]!r}?" if close else "write fold = \"jun1\", say.")
            if fold == "jun2" and not vals["alpha2"] < vals["alpha1"]:
                raise self.error("banana.fold", "\"jun2\" only with alpha2 < alpha1 (a middle arc)", fold,
                                 "use fold = \"jun1\", or lower alpha2.")
        else:
            fold = self.as_number(fold, "banana.fold", lo=0.0, lo_open=True,
                                  fix="write a u position > 0 or one of \"none\", \"jun1\", \"jun2\", \"tangent\".")
        return BananaSpec(**{k: vals[k] for k in keys}, fold=fold)

    def outputs(self, t: dict, spec: SurfaceSpec | BananaSpec, h_max: float) -> tuple[Output, ...]:
        if not t:
            raise self.error("outputs", f"at least one output among {list(OUTPUT_KINDS)}", "an empty table",
                             "add e.g. points = {h = [0.0, 0.1]}.", raw=True)
        self.keys(t, "outputs", tuple(OUTPUT_KINDS))
        out: list[Output] = []
        for kind, value in t.items():
            pre = f"outputs.{kind}"
            if kind == "figures":
                items = value if isinstance(value, list) else None
                if not items or not all(isinstance(x, str) for x in items):
                    raise self.error(pre, f"a non-empty array of names among {list(FIGURES)}", value,
                                     "write figures = [\"fig3\"].")
                for i, x in enumerate(items):
                    if x not in FIGURES:
                        raise self.error(f"{pre}[{i}]", f"one of {list(FIGURES)}", x, "write e.g. \"fig3\".")
                out.append(FiguresOutput(tuple(items)))
                continue
            if not isinstance(value, dict):
                raise self.error(pre, "a table", value, f"write {kind} = {{h = [0.1]}}.")
            out.append(self.output(kind, value, pre, spec, h_max))
        return tuple(out)

    def output(self, kind: str, t: dict, pre: str, spec: SurfaceSpec | BananaSpec, h_max: float) -> Output:
        if kind == "points":
            self.keys(t, pre, ("h", "nu", "nv", "v"))
            h = self.h_values(t, pre, h_max)
            nu = self.integer(t, pre, "nu", 32)
            vs = None
            if "v" in t:
                if "nv" in t:
                    raise self.error(f"{pre}.v", "either v = [...] or nv", "both", "keep only one of them.", raw=True)
                raw = t["v"] if isinstance(t["v"], list) else [t["v"]]
                if not raw:
                    raise self.error(f"{pre}.v", "at least one v value", t["v"], "write v = [0.0].")
                a, b = spec.v_range
                vs = tuple(self.as_number(x, f"{pre}.v[{i}]", lo=a, hi=b, fix="give v inside v_range.")
                           for i, x in enumerate(raw))
            return PointsOutput(h, nu, self.integer(t, pre, "nv", 32, lo=1), vs)
        if kind == "curvature":
            self.keys(t, pre, ("h", "nu", "nv"))
            return CurvatureOutput(self.h_values(t, pre, h_max), self.integer(t, pre, "nu", 32),
                                   self.integer(t, pre, "nv", 32))
        if kind == "energy":
            self.keys(t, pre, ("h", "rtol", "nu", "sigma", "B", "model"))
            return EnergyOutput(
                self.h_values(t, pre, h_max),
                rtol=self.number(t, pre, "rtol", 1e-8, lo=1e-14, hi=1e-1, fix="write rtol = 1e-8, say."),
                nu=self.number(t, pre, "nu", 0.3, lo=-1.0, hi=0.5, lo_open=True,
                               fix="nu is Poisson's ratio here, in (-1, 0.5]: write nu = 0.3."),
                sigma=self.number(t, pre, "sigma", 2 / math.sqrt(3), lo=0.0, lo_open=True,
                                  fix="sigma > 0: write sigma = 1.1547, say."),
                B=self.number(t, pre, "B", 1.0, lo=0.0, lo_open=True, fix="B > 0: write B = 1.0."),
                model=self.choice(t, pre, "model", ("paper", "koiter"), "paper"),
            )
        if kind == "fold_angles":
            self.keys(t, pre, ("h", "nv"))
            return FoldAnglesOutput(self.h_values(t, pre, h_max), self.integer(t, pre, "nv", 32, lo=1))
        # mesh
        self.keys(t, pre, ("h", "nu", "nv", "format", "mirror", "caps", "fields", "poisson"))
        o = MeshOutput(self.h_values(t, pre, h_max), self.integer(t, pre, "nu", 64), self.integer(t, pre, "nv", 64),
                       self.choice(t, pre, "format", MESH_FORMATS, "vtu"), self.boolean(t, pre, "mirror", False),
                       self.boolean(t, pre, "caps", False), self.boolean(t, pre, "fields", False),
                       self.number(t, pre, "poisson", 0.3, lo=-1.0, hi=0.5, lo_open=True, fix="write poisson = 0.3."))
        if o.fields and o.format not in MESH_FIELD_FORMATS:
            raise self.error(f"{pre}.fields", f"fields = true only with format in {list(MESH_FIELD_FORMATS)}",
                             f"format = {o.format!r}", "use format = \"vtu\", or drop fields.", raw=True)
        if o.caps and not o.mirror:
            raise self.error(f"{pre}.caps", "caps = true only with mirror = true", "mirror = false",
                             "add mirror = true (the caps close the mirrored shell).", raw=True)
        if o.caps and not isinstance(spec, BananaSpec):
            raise self.error(f"{pre}.caps", "caps = true only for a [banana] scene", "a [surface] scene",
                             "drop caps.", raw=True)
        return o

    # ---------------------------------------------------------------- whole
    def scene(self, doc: dict, default_name: str) -> Scene:
        self.keys(doc, "", ("scene", "surface", "banana", "outputs"))
        meta = self.table(doc, "", "scene", required=False) or {}
        self.keys(meta, "scene", ("name", "description"))
        name = meta.get("name", default_name)
        if not isinstance(name, str) or not name:
            raise self.error("scene.name", "a non-empty string", name, "write name = \"my_scene\".")
        description = meta.get("description", "")
        if not isinstance(description, str):
            raise self.error("scene.description", "a string", description, "quote the description.")
        if "surface" in doc and "banana" in doc:
            raise self.error("banana", "either [surface] or [banana]", "both", "keep only one of them.", raw=True)
        if "banana" in doc:
            spec: SurfaceSpec | BananaSpec = self.banana(self.table(doc, "", "banana"))
            from ...model.families.banana import banana_surface

            try:  # h_max only depends on V1, V2 and v_range: no kernel is loaded here
                h_max = banana_surface(spec.R1, spec.alpha1, spec.alpha2, spec.b, spec.c, spec.d, spec.v0).h_max
            except GoursatError as exc:
                raise self.wrap("banana", exc) from None
        else:
            if "surface" not in doc:
                raise self.error("surface", "a [surface] table (a user surface) or a [banana] table", _MISSING,
                                 "add [surface] with U1, U2, V1, V2, u_range, v_range, or [banana].")
            spec = self.surface(self.table(doc, "", "surface"))
            # every domain check of GoursatSurface (no kernel is generated here), and h_max
            h_max = _build_user_surface(spec, None, self.where, self.source).h_max
        outputs = self.outputs(self.table(doc, "", "outputs"), spec, h_max)
        return Scene(name=name, spec=spec, outputs=outputs, description=description, source=self.source)


def _read_toml(text: str, where: str, source: str | None) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # pragma: no cover - Python 3.10
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError:
            raise SceneError(f"scene {where}: expected Python >= 3.11 (tomllib) or the tomli package, got neither. "
                             "Fix: pip install tomli.", key=None, path=source) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene {where}: (toml): expected valid TOML, got a syntax error: {exc}. Fix: correct the "
                         "file at that line (strings in double quotes, arrays in [ ]).", key="(toml)",
                         path=source) from None


def parse_scene(text: str, name: str = "scene", source: str | None = None) -> Scene:
    """A validated :class:`Scene` from TOML text (``name`` is used when [scene] gives none)."""
    where = source or f"<{name}>"
    return _Parser(where, source).scene(_read_toml(text, where, source), name)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; every problem raises :class:`SceneError` naming the key."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(
            f"scene {p}: expected a readable UTF-8 TOML file, got {exc.__class__.__name__}: {exc}. Fix: check the "
            f"path, or use a built-in scene ({', '.join(list_builtin_scenes())}).", key=None, path=str(p)) from None
    return parse_scene(text, name=p.stem, source=str(p))


def _scenes_dir():  # noqa: ANN202
    from importlib.resources import files

    return files("goursat_sym.app.scene") / "builtin"


def list_builtin_scenes() -> tuple[str, ...]:
    """Names of the scenes shipped with the package (``src/goursat_sym/scenes/*.toml``)."""
    return tuple(sorted(f.name[:-5] for f in _scenes_dir().iterdir() if f.name.endswith(".toml")))


def builtin_scene(name: str) -> Scene:
    """A shipped scene by name, e.g. ``builtin_scene("fig3")``."""
    names = list_builtin_scenes()
    if name not in names:
        close = difflib.get_close_matches(str(name), names, n=1)
        raise SceneError(f"scene: expected a built-in scene among {list(names)}, got {name!r}. Fix: "
                         + (f"did you mean {close[0]!r}?" if close else "pick one of those, or load_scene(path)."),
                         key=None)
    text = (_scenes_dir() / f"{name}.toml").read_text(encoding="utf-8")
    return parse_scene(text, name=name, source=f"builtin:{name}")

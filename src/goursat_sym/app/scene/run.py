"""A scene and its run: the surface with only the kernel families its outputs need, and the files written.

:meth:`Scene.run` is all or nothing: every table is computed and every mesh and figure
rendered (into a staging folder inside the output folder) before the first file is put
in place, each atomically.  CSV files have a header line and ``%.17g`` numbers.
"""

from __future__ import annotations

import importlib.util
import io
import math
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ...atomic import staging_dir, write_atomic
from ...errors import GoursatError, KernelError, MemoryBudgetError, SceneError
from ...kernelspec import ALL_FAMILIES, SHAPE_FAMILIES, normalise_families
from ...model.families.family import Family
from ...model.families.registry import family_of
from ...model.surface import GoursatSurface, with_families
from .. import export, figures
from .. import view as shell_view
from ..design.problem import DesignProblem
from . import build, footprint
from .build import scene_error
from .members import FamilyTable
from .spec import (
    CurvatureOutput,
    EnergyOutput,
    FiguresOutput,
    FoldAnglesOutput,
    MemberSpec,
    MeshOutput,
    Output,
    PointsOutput,
    SurfaceSpec,
    ViewOutput,
)

__all__ = ["Scene"]


@dataclass(frozen=True)
class Scene:
    """A member of a family (a ``[surface]``, or a registered family's table) and the outputs to compute from it.

    Build one with :func:`~goursat_sym.app.scene.load_scene`, :func:`~goursat_sym.app.scene.parse_scene`
    or :func:`~goursat_sym.app.scene.builtin_scene` (they validate everything); direct
    construction trusts its arguments until the model is built.  ``design``: the problem of a
    ``[design]`` table (``goursat-sym optimize``; such a scene may have no outputs).  ``tables``:
    its ``[sweep]`` and ``[fit]`` tables, each with the scene's family (:class:`~.members.FamilyTable`).

    The application asks the scene's :attr:`family` (its parameters, quantities) about its
    :attr:`member` (a ``GoursatSurface``, or an object whose ``.surface`` is one) at :attr:`values`.
    """

    name: str
    spec: SurfaceSpec | MemberSpec
    outputs: tuple[Output, ...]
    description: str = ""
    source: str | None = field(default=None, compare=False)
    design: DesignProblem | None = None
    #: The member as the parser built and checked it: a ``[surface]``'s surface with every family, the
    #: family's member of its table (None: built on first use).  :meth:`surface` derives the others from it, so the
    #: model checks (and warns) once.
    built: Any = field(default=None, compare=False, repr=False)
    #: The family of the member (None: derived on first use).
    built_family: Family | None = field(default=None, compare=False, repr=False)
    tables: tuple[FamilyTable, ...] = field(default=(), compare=False)

    @property
    def where(self) -> str:
        """The scene file, or ``<name>``, for messages."""
        return self.source or f"<{self.name}>"

    @property
    def has_folds(self) -> bool:
        """Whether the surface has folds (a ``[surface]``: as declared; a family's member: as built)."""
        if isinstance(self.spec, SurfaceSpec):
            return self.spec.has_folds
        return bool(self.family.surface(self.member).folds)

    # ------------------------------------------------------------- family
    @cached_property
    def _member(self) -> Any:
        if isinstance(self.spec, SurfaceSpec):
            return self.spec.build(None, self.where, self.source)
        return build.family_member(self.spec, self.family, self.where, self.source)

    @property
    def member(self) -> Any:
        """The scene's member of its family, built once (a ``[surface]``'s surface has every kernel family)."""
        return self.built if self.built is not None else self._member

    @cached_property
    def _family(self) -> Family:
        if isinstance(self.spec, SurfaceSpec):
            return family_of(self.member)  # the family of its params
        return build.table_family(self.spec.table)

    @property
    def family(self) -> Family:
        """The scene's family (:class:`~goursat_sym.model.families.Family`): ask it for parameters, quantities."""
        return self.built_family if self.built_family is not None else self._family

    @property
    def values(self) -> dict[str, Any]:
        """The member's parameter values (a ``[surface]``'s params, the parameters of a family's table)."""
        return self.spec.values

    def table(self, kind: str) -> FamilyTable | None:
        """The scene's ``[sweep]`` or ``[fit]`` table (with its family), or None."""
        return next((t for t in self.tables if t.kind == kind), None)

    def output(self, kind: str) -> Output | None:
        """The output spec of ``kind``, or None."""
        return next((o for o in self.outputs if o.kind == kind), None)

    def families(self) -> tuple[str, ...]:
        """The kernel families the outputs need, in ``kernelspec.FAMILIES`` order (shape families always)."""
        wanted: set[str] = set(SHAPE_FAMILIES)
        for o in self.outputs:
            wanted.update(o.families(self.has_folds))
        return normalise_families(tuple(wanted))

    # ------------------------------------------------------------ surface
    @cached_property
    def _surface(self) -> GoursatSurface:
        if not isinstance(self.spec, SurfaceSpec):
            return self.family.surface(self.member)
        families = self.families()
        return self.member if families == ALL_FAMILIES else with_families(self.member, families)

    def surface(self, all_families: bool = False) -> GoursatSurface:
        """The GoursatSurface; its module has only :meth:`families` unless ``all_families``.

        A family's member returns the family's surface of it (a built-in family's is served by
        the committed ``generated/`` module: all families, nothing to generate).
        """
        if all_families and isinstance(self.spec, SurfaceSpec):
            return self.member
        return self._surface

    @property
    def mirrored(self) -> bool:
        """Whether the family closes the member's shell by its mirror image (a view's default ``mirror``)."""
        return self.family.closed_by_mirror(self.member)

    def design_problem(self) -> DesignProblem:
        """The ``[design]`` problem; :class:`~goursat_sym.errors.SceneError` (key ``design``) if the scene has none."""
        if self.design is None:
            raise scene_error(
                self.where,
                self.source,
                "design",
                "expected a [design] table (variables, bounds, "
                'objective), got none. Fix: add one (see the built-in scene "design").',
            )
        return self.design

    def h_values(self, o: Output) -> list[float]:
        """The deformations of output ``o`` on this surface; SceneError (``outputs.<kind>.h[i]``) outside [0, h_max]."""
        h_max = self.surface().h_max
        out = []
        for i, hv in enumerate(getattr(o, "h", ())):
            if hv.of_h_max and not math.isfinite(h_max):
                raise scene_error(
                    self.where,
                    self.source,
                    f"outputs.{o.kind}.h[{i}]",
                    f"expected h as a number, got {hv}, but h_max is infinite for this surface "
                    "(V1' = 0 on v_range: every h >= 0 is allowed), so a fraction of it is no number. "
                    "Fix: give h as a number, e.g. h = [0.0, 0.5].",
                )
            x = hv.resolve(h_max)
            if not (math.isfinite(x) and 0.0 <= x <= h_max):
                raise scene_error(
                    self.where,
                    self.source,
                    f"outputs.{o.kind}.h[{i}]",
                    f"expected 0 <= h <= h_max={h_max!r}, got {hv} = {x!r}. Fix: reduce h, or write "
                    'it as a fraction of h_max, e.g. "0.99*h_max".',
                )
            out.append(x)
        return out

    def check(self) -> None:
        """Build the surface (loading its kernels, for h_max) and check every output's h against h_max."""
        for o in self.outputs:
            self.h_values(o)

    # ---------------------------------------------------------------- run
    def run(self, outdir: str | Path) -> dict[str, tuple[Path, ...]]:
        """Compute every output and write it into ``outdir``; returns kind -> written paths.

        Files: ``points.csv``, ``curvature.csv``, ``energy.csv``, ``fold_angles.csv``,
        ``mesh_h<h>.<format>`` (by :func:`goursat_sym.app.export.write_mesh`, e.g.
        ``mesh_h0.26.vtu``, ``mesh_h0.999hmax.vtu``) and ``<figure>.png`` (by
        :func:`goursat_sym.app.figures.render_figures`).  All or nothing: everything is
        checked and computed first (meshes and figures into a staging folder inside
        ``outdir``), then each file is put in place atomically
        (:func:`goursat_sym.atomic.write_atomic`, :func:`os.replace`).
        """
        outdir = Path(outdir)
        if not self.outputs:
            raise scene_error(
                self.where,
                self.source,
                "outputs",
                "expected at least one output to compute, got none "
                "(a [design] scene). Fix: goursat-sym optimize SCENE, or add an [outputs] table.",
            )
        self._preflight()
        self.check()
        s = self.surface()
        footprint.check_memory(self.outputs, self.mirrored, len(s.folds), self.where)  # before anything is computed
        tables = {o.kind: (outdir / f"{o.kind}.csv", self._table(s, o)) for o in self.outputs if type(o) in _TABLES}
        mesh, figs, vw = self.output("mesh"), self.output("figures"), self.output("view")
        written: dict[str, tuple[Path, ...]] = {}
        staging = None
        created = not outdir.exists()
        ok = False
        try:
            staged: dict[str, list[tuple[Path, Path]]] = {}
            if isinstance(mesh, MeshOutput) or isinstance(figs, FiguresOutput) or isinstance(vw, ViewOutput):
                staging = staging_dir(outdir, ".scene-staging-")
            if isinstance(mesh, MeshOutput) and staging is not None:
                staged["mesh"] = self._meshes(s, mesh, staging, outdir)
            if isinstance(figs, FiguresOutput) and staging is not None:
                staged["figures"] = self._figures(figs, staging / "figures", outdir)
            if isinstance(vw, ViewOutput) and staging is not None:
                staged["view"] = self._view(vw, staging, outdir)
            for kind, (path, text) in tables.items():
                written[kind] = (write_atomic(path, text),)
            for kind, moves in staged.items():
                for tmp, final in moves:
                    os.replace(tmp, final)
                written[kind] = tuple(final for _, final in moves)
            ok = True
        finally:
            if staging is not None:
                shutil.rmtree(staging, ignore_errors=True)
                if not ok and created:
                    shutil.rmtree(outdir, ignore_errors=True)  # empty: it held only the staging folder
        return written

    def _preflight(self) -> None:
        """Refuse what cannot be produced (a missing optional dependency) before anything is computed."""
        needs = {"mesh": ("meshio", "export"), "figures": ("matplotlib", "plot"), "view": ("plotly", "view")}
        for kind, (package, extra) in needs.items():
            if self.output(kind) is not None and importlib.util.find_spec(package) is None:
                raise scene_error(
                    self.where,
                    self.source,
                    f"outputs.{kind}",
                    f"expected the {package} package, got none installed. Fix: pip install "
                    f"'goursat_sym[{extra}]', or remove outputs.{kind}.",
                )

    def _failed(self, kind: str, exc: GoursatError) -> SceneError:
        return scene_error(self.where, self.source, f"outputs.{kind}", str(exc))

    def _table(self, s: GoursatSurface, o: Output) -> str:
        hs = self.h_values(o)
        try:
            return _TABLES[type(o)](s, o, hs)
        except (SceneError, KernelError, MemoryBudgetError):
            raise
        except GoursatError as exc:
            raise self._failed(o.kind, exc) from exc

    def _meshes(self, s: GoursatSurface, mesh: MeshOutput, staging: Path, outdir: Path) -> list[tuple[Path, Path]]:
        moves = []
        for hv, h in zip(mesh.h, self.h_values(mesh)):
            name = f"mesh_h{hv.label}.{mesh.format}"
            try:
                export.write_mesh(
                    s,
                    staging / name,
                    h=h,
                    n_u=mesh.n_u,
                    n_v=mesh.n_v,
                    fmt=mesh.format,
                    mirror=mesh.mirror,
                    caps=mesh.caps,
                    fields=mesh.fields,
                    nu=mesh.nu,
                )
            except (SceneError, KernelError, MemoryBudgetError):
                raise
            except GoursatError as exc:
                raise self._failed("mesh", exc) from exc
            moves.append((staging / name, outdir / name))
        return moves

    def _view(self, o: ViewOutput, staging: Path, outdir: Path) -> list[tuple[Path, Path]]:
        shell = self.surface() if isinstance(self.spec, SurfaceSpec) else self.member  # a member draws itself
        try:
            shell_view.view(
                shell,
                h=self.h_values(o) or None,
                field=o.field,
                out=staging / "view.html",
                n_u=o.n_u,
                n_v=o.n_v,
                mirror=o.mirror,
                nu=o.nu,
                energy=o.energy,
            )
        except (SceneError, KernelError, MemoryBudgetError):
            raise
        except GoursatError as exc:
            raise self._failed("view", exc) from exc
        return [(staging / "view.html", outdir / "view.html")]

    def _figures(self, figs: FiguresOutput, fig_dir: Path, outdir: Path) -> list[tuple[Path, Path]]:
        try:
            figures.render_figures(figs.names, fig_dir, quiet=True)
        except GoursatError as exc:  # PlotError, OutputError
            raise self._failed("figures", exc) from exc
        return [(fig_dir / f"{n}.png", outdir / f"{n}.png") for n in figs.names]


# --------------------------------------------------------------------------- tables
def _csv(columns: dict[str, np.ndarray]) -> str:
    data = np.column_stack([np.asarray(c, dtype=float).ravel() for c in columns.values()])
    if data.shape[0] == 0:
        return ",".join(columns) + "\n"
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    return buf.getvalue()


def _grid(s: GoursatSurface, n_u: int, n_v: int, v: tuple[float, ...] | None) -> tuple[np.ndarray, np.ndarray]:
    (u0, u1), (v0, v1) = s.u_range, s.v_range  # type: ignore[misc]  # not None once built
    uu = np.linspace(u0, u1, n_u)
    vv = np.asarray(v, dtype=float) if v is not None else np.linspace(v0, v1, n_v)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    return U.ravel(), V.ravel()


def _stack(blocks: list[tuple[np.ndarray, ...]], names: tuple[str, ...]) -> str:
    """One CSV of the row blocks (one tuple of columns per h, or per fold and h)."""
    if not blocks:
        return _csv({k: np.zeros(0) for k in names})
    return _csv({k: np.concatenate([b[i] for b in blocks]) for i, k in enumerate(names)})


def _points_csv(s: GoursatSurface, o: PointsOutput, hs: list[float]) -> str:
    U, V = _grid(s, o.n_u, o.n_v, o.v)
    blocks: list[tuple[np.ndarray, ...]] = []
    for h in hs:
        P = s.points(U, V, h)
        blocks.append((np.full(U.shape, h), U, V, P[:, 0], P[:, 1], P[:, 2]))
    return _stack(blocks, ("h", "u", "v", "x", "y", "z"))


def _curvature_csv(s: GoursatSurface, o: CurvatureOutput, hs: list[float]) -> str:
    U, V = _grid(s, o.n_u, o.n_v, None)
    blocks: list[tuple[np.ndarray, ...]] = []
    for h in hs:
        c = s.curvatures(U, V, h)
        blocks.append((np.full(U.shape, h), U, V, c.K, c.H, c.k1, c.k2))
    return _stack(blocks, ("h", "u", "v", "K", "H", "k1", "k2"))


def _energy_csv(s: GoursatSurface, o: EnergyOutput, hs: list[float]) -> str:
    h = np.asarray(hs, dtype=float)
    Eb, eb = s.bending_energy(h, nu=o.nu, B=o.B, rtol=o.rtol, model=o.model, return_error=True)
    if s.folds:
        Ef, ef = s.fold_energy(h, sigma=o.sigma, B=o.B, rtol=o.rtol, return_error=True)
    else:
        Ef, ef = np.zeros_like(h), np.zeros_like(h)
    return _csv({"h": h, "E_b": Eb, "E_fold": Ef, "E_total": np.asarray(Eb) + Ef, "error": np.asarray(eb) + ef})


def _fold_angles_csv(s: GoursatSurface, o: FoldAnglesOutput, hs: list[float]) -> str:
    vv = np.linspace(*s.v_range, o.n_v)  # type: ignore[call-overload, misc]  # not None once built
    blocks: list[tuple[np.ndarray, ...]] = []
    for i, uf in enumerate(s.folds):
        for h in hs:
            blocks.append(
                (np.full(vv.shape, i), np.full(vv.shape, uf), vv, np.full(vv.shape, h), s.fold_angle(i, vv, h))
            )
    return _stack(blocks, ("fold", "u", "v", "h", "alpha"))


#: Output spec class -> the writer of its CSV table.
_TABLES: dict[type[Output], Callable[[GoursatSurface, Any, list[float]], str]] = {
    PointsOutput: _points_csv,
    CurvatureOutput: _curvature_csv,
    EnergyOutput: _energy_csv,
    FoldAnglesOutput: _fold_angles_csv,
}

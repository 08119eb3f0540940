"""User inputs: :class:`Piece` and :class:`GoursatSurface` (frozen, validated).

A Goursat surface is given by U1, U2, U3 (functions of u, possibly a list of
contiguous smooth pieces), V1, V2 (functions of v), the ranges, the fold
positions (where eps switches sign; eps = +1 on the first panel, or
``folds="tangent"``: where w changes sign, see :mod:`.rest_shape`) and the
values of free parameters.  :class:`GoursatSurface` is a facade: its
numerical methods delegate to a frozen
:class:`~goursat_sym.runtime.compiled.CompiledSurface` (kernels, profile
structure, h_max), built once on first use (:attr:`GoursatSurface.compiled`).

A surface whose kernel module an earlier process made is found from its input
text without SymPy (:mod:`.resolve`); its fields U1 ... V2 are then parsed
when first read, and only the families a call needs are derived and compiled
(:mod:`.loading`).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ..codegen.expression_set import ExpressionSet, inputs_hash
from ..constants import SIGMA
from ..errors import MissingParameterError
from ..kernelspec import ALL_FAMILIES, CHAINED_FAMILIES, normalise_families
from ..runtime import energy, fields, force, mesh_isometry, nodes
from ..runtime.compiled import CompiledSurface
from ..runtime.kernels import Kernels
from ..runtime.profile import ProfileStructure
from ..runtime.shape import ShapeEvaluator, shape_of
from . import gradients
from .domain import DomainFacts
from .lazyexpr import ExprField, raw_field
from .loading import SurfaceKernels, jet_kernels_module
from .piece import ExprLike, Piece
from .resolve import check_inputs

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["Piece", "GoursatSurface", "ExprLike", "verify_isometry", "with_families"]

#: The fields holding expressions (:class:`~.lazyexpr.ExprField`): checked as stored, unparsed.
_EXPR_FIELDS = ("U1", "U2", "U3", "V1", "V2")


@dataclass(frozen=True, eq=False)
class GoursatSurface:
    """A (folded) Goursat surface and its one-parameter isometric deformation.

    Parameters
    ----------
    U1, U2, U3 : sympy.Expr or str
        Profile functions of ``u`` (single smooth piece); or give ``pieces``.
    V1, V2 : sympy.Expr or str
        Meridian functions of ``v``.  V2' > 0 on ``v_range`` is required
        (replace V2 by -V2 otherwise).
    u_range, v_range : (float, float)
        Ranges of the coordinates.  ``u_range`` is implied by ``pieces``.
    folds : sequence of float, or "tangent"
        u positions where eps switches sign (eps = eps0 on the first panel).
        ``"tangent"``: the sign changes of w = U1 U2' - U2 U1' in u_range
        (:attr:`w_sign_changes`), so eps follows sign(w) and the rest surface
        is the entered profile, with no crease at rest; :attr:`folds` then
        holds the resolved positions and :attr:`fold_rule` is ``"tangent"``
        (kept, and recomputed, by :meth:`with_params` and :meth:`flipped`).
        Where w changes sign inside a panel with no fold there, the rest
        surface is the entered profile reflected past that point, and a
        :class:`~goursat_sym.errors.RestShapeWarning` names the u.
    params : mapping str -> float
        Values of the free symbols of the expressions.
    pieces : sequence of Piece
        Contiguous smooth pieces (alternative to U1, U2, U3, u_range).
    name : str, optional
        Name of the generated kernel module (built-in families only).
    eps0 : {1, -1}, optional
        The sign of eps on the first panel.  Default: +1, or with
        ``folds="tangent"`` sign(w) on the first panel (so that theta^eps(u, 0)
        follows the polar angle of (U1, U2)).  ``eps0=-1`` flips
        every eps: the deformed shell, and the rest state it bends from, are
        mirrored in the plane theta = theta(u0), so every energy is unchanged.
    families : sequence of str, optional
        Kernel families to generate (names of ``kernelspec.FAMILIES``); None
        (default): all.  The shape families are always included; calling one
        left out raises :class:`~goursat_sym.errors.KernelError`.  A scene
        (:mod:`goursat_sym.app.scene`) sets this to what its outputs need.

    Conventions: n = S_u x S_v / |S_u x S_v|; k1 = H + sqrt(H^2 - K) >= k2;
    theta(u0, h) = atan2(U2(u0), U1(u0)) at u0 = u_range[0] (so the rest
    state is S(u, v, 0) = V1 (U1, U2, 0) + (0, 0, V2) when U3 = 0 and
    eps = sign(w)); z(v_a, h) = V2(v_a) with v_a = 0 clipped to v_range;
    the U3 integral starts at u0.

    Reading U1, U2, U3, V1, V2 (or ``pieces[k].U1``) gives SymPy expressions, as
    always; a surface found by its text key parses them on that first read (the
    same parse, so the same expressions), so that a run that only computes
    never imports SymPy.  The dataclass stays frozen; a surface compares by
    identity (``eq=False``, as before), a :class:`Piece` by its fields (which
    parses them).

    Examples
    --------
    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))
    >>> round(s.h_max, 6)
    1.649132
    """

    U1: ExprLike | None = ExprField(None)
    U2: ExprLike | None = ExprField(None)
    U3: ExprLike = ExprField(0)
    V1: ExprLike | None = ExprField(None)
    V2: ExprLike | None = ExprField(None)
    u_range: tuple[float, float] | None = None
    v_range: tuple[float, float] | None = None
    folds: Sequence[float] | str = ()
    params: Mapping[str, float] = field(default_factory=dict)
    pieces: Sequence[Piece] | None = None
    name: str | None = None
    families: tuple[str, ...] | None = None
    eps0: int | None = None
    #: "tangent" when the folds were chosen as the sign changes of w (``folds="tangent"``), else None.
    fold_rule: str | None = field(default=None, init=False)
    #: Finds or makes the kernel module (set by the checks, :mod:`.resolve`).
    _kernel_source: SurfaceKernels = field(init=False, repr=False, compare=False)
    #: The sampled facts of the domain checks: sign changes of w, C1 breaks.
    _domain: DomainFacts = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Check the inputs in order, by the text route or the SymPy route (:mod:`.resolve`), and keep the result."""
        given = {f.name: raw_field(self, f.name) if f.name in _EXPR_FIELDS else getattr(self, f.name) for f in _INPUTS}
        checked = check_inputs(given, partial(getattr, self, "expression_set"))
        for name, value in checked.fields.items():  # a frozen dataclass normalises its own fields
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_kernel_source", checked.kernel_source)
        object.__setattr__(self, "_domain", checked.domain)

    # ------------------------------------------------------------ properties
    @property
    def _pieces(self) -> Sequence[Piece]:
        """The pieces, typed as the checks leave them (never None once built)."""
        return cast(Sequence[Piece], self.pieces)

    @property
    def _eps0(self) -> int:
        """eps0, typed as the checks leave it (never None once built)."""
        return cast(int, self.eps0)

    @property
    def param_names(self) -> tuple[str, ...]:
        """Parameter names in kernel order (sorted)."""
        return tuple(self.params)

    @property
    def param_values(self) -> np.ndarray:
        """Parameter values, shape (n_params,), in the order of :attr:`param_names`."""
        return np.array([self.params[n] for n in self.param_names], dtype=np.float64)

    @property
    def junctions(self) -> tuple[float, ...]:
        """u positions where one piece ends and the next begins."""
        return tuple(p.u_range[1] for p in self._pieces[:-1])

    def with_params(self, **values: float) -> GoursatSurface:
        """A copy with some parameter values changed (same kernel module).

        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="a + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)",
        ...                       u_range=(0, 1), v_range=(-1, 1), params={"a": 2})
        >>> s.with_params(a=3).params["a"]
        3.0
        """
        missing = sorted(set(values) - set(self.params))
        if missing:
            raise MissingParameterError(
                f"with_params: expected names among {sorted(self.params)}, got {missing}. Use an existing parameter.",
                field=f"params.{missing[0]}",
            )
        changed = dict(params={**self.params, **values}, U1=None, U2=None, U3=0, u_range=None, **self._meridian())
        if self.fold_rule != "tangent":
            return dataclasses.replace(self, **changed)
        new = dataclasses.replace(self, **changed, folds="tangent", eps0=None)  # folds, eps0 = sign(w) anew
        return new if self.eps0 == self._domain.w_sign0 else new.flipped()

    def flipped(self) -> GoursatSurface:
        """A copy with every eps flipped (``eps0 -> -eps0``): the mirror-image deformation, same energies.

        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)",
        ...                       u_range=(0, 1), v_range=(-1, 1))
        >>> s.flipped().eps0
        -1
        """
        keep: dict[str, Any] = {"folds": "tangent"} if self.fold_rule == "tangent" else {}
        return dataclasses.replace(
            self, eps0=-self._eps0, U1=None, U2=None, U3=0, u_range=None, **self._meridian(), **keep
        )

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle by the inputs (the text as typed, ranges, folds, params), not by the loaded kernels.

        The copy is built again from them, so another process finds the module from the text key
        in its own cache, without SymPy (a SymPy object given directly travels as itself).
        """
        inputs = dict(
            pieces=self.pieces,
            **self._meridian(),
            v_range=self.v_range,
            folds="tangent" if self.fold_rule == "tangent" else self.folds,
            params=dict(self.params),
            name=self.name,
            families=self.families,
            eps0=self.eps0,
        )
        return (_from_inputs, (inputs,))

    def __copy__(self) -> GoursatSurface:
        """A shallow copy sharing the checked inputs and the loaded module (what ``copy.copy`` always gave)."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        return new

    def _meridian(self) -> dict[str, Any]:
        """V1, V2 as stored (unparsed text stays unparsed in a copy)."""
        return {n: raw_field(self, n) for n in ("V1", "V2")}

    @property
    def w_sign_changes(self) -> tuple[float, ...]:
        """u positions inside u_range where w = U1 U2' - U2 U1' changes sign (what ``folds="tangent"`` uses).

        Found on the domain-check samples (2049 per piece), refined by Brent's method; a
        junction counts where the sign differs across it; a double zero of w does not count.

        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="3 + cos(u)", U2="sin(u)", V1="cos(v)", V2="1.5*sin(v)",
        ...                       u_range=(0, 6), v_range=(-1, 1), folds="tangent")
        >>> [round(x, 4) for x in s.w_sign_changes], s.folds == s.w_sign_changes, s.fold_rule, s.eps0
        ([1.9106, 4.3726], True, 'tangent', 1)
        """
        return self._domain.w_sign_changes

    @property
    def c1_breaks(self) -> tuple[tuple[float, float], ...]:
        """Junctions where the profile is only C0: (u, tangent angle jump in radians)."""
        return self._domain.c1_breaks

    # ------------------------------------------------------- symbolic layer
    @cached_property
    def expression_set(self) -> ExpressionSet:
        """The symbolic inputs of this surface's kernel module."""
        es = ExpressionSet(
            pieces=tuple((p.U1, p.U2, p.U3) for p in self._pieces),
            V1=self.V1,
            V2=self.V2,
            params=self.param_names,
            families=ALL_FAMILIES if self.families is None else self.families,
            name=self.name or "surface",
            text_key=self._kernel_source.text_key,
        )
        if self.name is None:  # one module per inputs hash and text key: the index checks the key in its header
            key = f"_{es.text_key[:16]}" if es.text_key else ""
            es = dataclasses.replace(es, name=f"surface_{inputs_hash(es)[:16]}{key}")
        return es

    def verify_isometry(self, simplify: bool = True) -> dict[str, sp.Expr]:
        """Prove symbolically that E, F, G do not depend on h and that M = 0, piece by piece.

        Returns the (zero) simplified differences; raises
        :class:`~goursat_sym.errors.IsometryError` with the non-zero ones.

        >>> import goursat_sym as gs
        >>> gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
        ...                   u_range=(0, 2), v_range=(-1, 1)).verify_isometry()
        {'E': 0, 'F': 0, 'G': 0, 'M': 0}
        """
        from ..symbolic import isometry

        return isometry.verify_isometry([(p.U1, p.U2, p.U3) for p in self._pieces], self.V1, self.V2)

    def own_gradient_kernels(self) -> tuple[str, ...]:
        """Derive and load this surface's own gradient kernels; returns the families derived.

        By default a gradient family is computed from the shared jet kernels
        (:mod:`goursat_sym.runtime.jet_chain`): nothing to derive, but warm it costs up to ~2x a
        kernel of the surface's own (docs/design-notes.md). Before a long optimisation on one
        surface, this trades SymPy and Numba seconds once for the faster warm gradients; the
        values agree to rounding (~1e-15 relative).

        >>> s = GoursatSurface(U1="a + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
        ...                    u_range=(0, 2), v_range=(-1, 1), params={"a": 2.0})
        >>> "bending_dp" in s.own_gradient_kernels()  # doctest: +SKIP
        True
        """
        kernels = self.compiled.kernels
        if kernels.provide is None:
            return ()
        for family in CHAINED_FAMILIES:
            kernels.provide(family)
        return CHAINED_FAMILIES

    @cached_property
    def compiled(self) -> CompiledSurface:
        """The frozen runtime object (kernels loaded, profile structure, h_max) that numeric code takes."""
        source = self._kernel_source
        return CompiledSurface.build(
            Kernels(source.module, provide=source.provide, allowed=self.families, shared=jet_kernels_module),
            piece_ranges=tuple(p.u_range for p in self._pieces),
            v_range=cast(tuple[float, float], self.v_range),
            folds=cast(tuple[float, ...], self.folds),
            eps0=self._eps0,
            params=dict(self.params),
        )

    @property
    def h_max(self) -> float:
        """sup of h keeping V2'^2 - h V1'^2 >= 0 on v_range (min of V2'^2 / V1'^2)."""
        return self.compiled.h_max

    @property
    def kernels(self) -> Kernels:
        """The compiled kernel module (generated and loaded on first use)."""
        return self.compiled.kernels

    @property
    def structure(self) -> ProfileStructure:
        """Breakpoints in u: junctions, folds, tangency points; eps and tau per interval."""
        return self.compiled.structure

    @property
    def shape(self) -> ShapeEvaluator:
        """Evaluator of theta, z and the points of the deformed surface."""
        return shape_of(self.compiled)

    def tangency_points(self) -> tuple[float, ...]:
        """u positions in u_range where w = U1 U2' - U2 U1' vanishes (sorted)."""
        return self.structure.tangency

    # ---------------------------------------------------------- numerics API
    def theta(self, u: Any, h: Any) -> np.ndarray:
        """theta^eps(u, h); numpy broadcasting of u and h."""
        return self.shape.theta(u, h)

    def z(self, v: Any, h: Any) -> np.ndarray:
        """z(v, h) = V2(v_a) + int_{v_a}^{v} sqrt(V2'^2 - h V1'^2)."""
        return self.shape.z(v, h)

    def points(self, u: Any, v: Any, h: Any) -> np.ndarray:
        """Points S(u, v, h), shape broadcast(u, v, h).shape + (3,)."""
        return self.shape.points(u, v, h)

    def mesh(
        self,
        h: float,
        n_u: int | None = None,
        n_v: int | None = None,
        *,
        u_nodes: Any = None,
        v_nodes: Any = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Triangle mesh of the surface at h: vertices (n_u*n_v, 3), triangles (2(n_u-1)(n_v-1), 3).

        Grid lines on every fold, junction and tangency point, the others spread
        by arc length (n_u, n_v default 64; see :meth:`mesh_nodes`); ``u_nodes`` /
        ``v_nodes`` give the nodes explicitly instead.
        """
        return self.shape.mesh(h, n_u, n_v, u_nodes, v_nodes)

    def mesh_nodes(
        self, n_u: int | None = None, n_v: int | None = None, *, u_nodes: Any = None, v_nodes: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The (u, v) nodes of :meth:`mesh`, see :func:`goursat_sym.runtime.nodes.mesh_nodes`.

        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
        ...                       u_range=(0, 2), v_range=(-1, 1), folds=(0.3137,))
        >>> uu, vv = s.mesh_nodes(16, 8)
        >>> 0.3137 in uu, uu.size, vv.size
        (True, 16, 8)
        """
        return nodes.mesh_nodes(self.compiled, n_u, n_v, u_nodes, v_nodes)

    def isometry_report(
        self,
        h: float,
        n_u: int | None = None,
        n_v: int | None = None,
        h0: float = 0.0,
        *,
        u_nodes: Any = None,
        v_nodes: Any = None,
    ) -> mesh_isometry.IsometryReport:
        """Relative edge-length and triangle-area changes of :meth:`mesh` from h0 to h (default 64 x 64).

        See :func:`goursat_sym.runtime.mesh_isometry.isometry_report`.
        """
        return mesh_isometry.isometry_report(self.compiled, h, n_u, n_v, h0, u_nodes, v_nodes)

    def first_form(self, u: Any, v: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(E, F, G), independent of h."""
        out = fields.evaluate(self.compiled, "forms", u, v, 0.0)
        return out[..., 0], out[..., 1], out[..., 2]

    def second_form(self, u: Any, v: Any, h: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(L, M, N) with n = S_u x S_v / |S_u x S_v|."""
        out = fields.evaluate(self.compiled, "forms", u, v, h)
        return out[..., 3], out[..., 4], out[..., 5]

    def area_element(self, u: Any, v: Any) -> np.ndarray:
        """sqrt(EG - F^2), independent of h."""
        return fields.evaluate(self.compiled, "forms", u, v, 0.0)[..., 6]

    def curvatures(self, u: Any, v: Any, h: Any) -> fields.Curvatures:
        """K, H, k1, k2 (k1 = H + sqrt(H^2 - K) >= k2, rounding-negative H^2 - K clamped to 0)."""
        out = fields.evaluate(self.compiled, "curvature", u, v, h)
        return fields.Curvatures(K=out[..., 0], H=out[..., 1], k1=out[..., 2], k2=out[..., 3])

    def normal(self, u: Any, v: Any, h: Any) -> np.ndarray:
        """Unit normal in Cartesian coordinates, shape (..., 3)."""
        return fields.normal(self.compiled, u, v, h)

    def fold_angle(self, i: int, v: Any, h: Any) -> np.ndarray:
        """Angle alpha_i(v, h) in [0, pi] between the one-sided normals at fold i."""
        return fields.fold_angle(self.compiled, i, v, h)

    # -------------------------------------------------------------- energies
    def bending_energy(
        self,
        h: Any,
        nu: float = 0.3,
        B: float = 1.0,
        rtol: float = 1e-8,
        model: str = "paper",
        return_error: bool = False,
        threads: int = 1,
        grad: bool = False,
        wrt: Any = None,
    ) -> Any:
        """Bending energy, see :func:`goursat_sym.runtime.energy.bending_energy`; ``grad=True``: see
        :meth:`total_energy`.
        """
        if grad:
            return self._gradient("bending", h, wrt, return_error, nu=nu, B=B, rtol=rtol, model=model)
        return energy.bending_energy(
            self.compiled, h, nu=nu, B=B, rtol=rtol, model=model, return_error=return_error, threads=threads
        )

    def fold_energy(
        self,
        h: Any,
        sigma: float = SIGMA,
        B: float = 1.0,
        rtol: float = 1e-8,
        per_fold: bool = False,
        return_error: bool = False,
        grad: bool = False,
        wrt: Any = None,
    ) -> Any:
        """Fold energy, see :func:`goursat_sym.runtime.energy.fold_energy`; ``grad=True``: see :meth:`total_energy`."""
        if grad:
            return self._gradient("fold", h, wrt, return_error or per_fold, sigma=sigma, B=B, rtol=rtol)
        return energy.fold_energy(
            self.compiled, h, sigma=sigma, B=B, rtol=rtol, per_fold=per_fold, return_error=return_error
        )

    def total_energy(
        self,
        h: Any,
        nu: float = 0.3,
        sigma: float = SIGMA,
        B: float = 1.0,
        rtol: float = 1e-8,
        model: str = "paper",
        return_error: bool = False,
        threads: int = 1,
        grad: bool = False,
        wrt: Any = None,
    ) -> Any:
        """Bending plus fold energies, see :func:`goursat_sym.runtime.energy.total_energy`.

        ``grad=True``: ``(E, dE_dh, dE_dp)``, dE_dh the actuation force, dE_dp a dict over
        :attr:`params` (or ``wrt``) of exact derivatives with their moving-boundary terms
        (:mod:`goursat_sym.model.gradients`).  Arrays of h give arrays.

        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="a + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
        ...                       u_range=(0, 2), v_range=(-1, 1), params={"a": 2.0})
        >>> E, dE_dh, dE_dp = s.total_energy(0.1, grad=True)
        >>> round(dE_dp["a"], 6)
        0.621234
        """
        if grad:
            return self._gradient("total", h, wrt, return_error, nu=nu, sigma=sigma, B=B, rtol=rtol, model=model)
        return energy.total_energy(
            self.compiled,
            h,
            nu=nu,
            sigma=sigma,
            B=B,
            rtol=rtol,
            model=model,
            return_error=return_error,
            threads=threads,
        )

    # ---------------------------------------------------------------- forces
    def actuation_force(
        self,
        h: Any,
        nu: float = 0.3,
        sigma: float = SIGMA,
        B: float = 1.0,
        rtol: float = 1e-8,
        model: str = "paper",
        return_error: bool = False,
    ) -> Any:
        """The actuation force dE_total/dh: the generalised force needed to hold the shell at h.

        The exact h-derivative of :meth:`total_energy` (bending plus folds), from
        kernels SymPy derives for it (no finite differences), integrated like the
        energies.  A positive force resists opening: E(h) = int_0^h F, so
        E(h2) - E(h1) is the work done between two deformations.  The kernel families it
        needs (``bending_dh``, and ``normal_dh`` with folds) are derived, written and
        compiled on the first call, never before.

        Parameters
        ----------
        h : float or array_like
            Deformation(s), 0 <= h < h_max.
        nu, sigma, B, model
            As for :meth:`total_energy`.
        rtol : float
            Relative accuracy of the force, 1e-14 <= rtol <= 1e-1.
        return_error : bool
            Also return the error estimate(s).

        Returns
        -------
        float or ndarray (shape of h), and the error estimate(s) if asked.
            At h = 0: 0, or +inf with a :class:`~goursat_sym.errors.DivergenceWarning`
            when w = U1 U2' - U2 U1' vanishes on u_range (E ~ sqrt(h) there).

        Raises
        ------
        DeformationError
            h < 0, h > h_max or not finite (as the energies), and h = h_max, where
            the force diverges like 1/(h_max - h).

        Examples
        --------
        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
        ...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))
        >>> F = s.actuation_force([0.0, 0.1, 0.5])      # 0 at h = 0: w has no zero on [0, 2]
        >>> [round(float(x), 9) for x in F]
        [0.0, 1.941752112, 0.916641689]
        """
        return force.total_force(
            self.compiled, h, nu=nu, sigma=sigma, B=B, rtol=rtol, model=model, return_error=return_error
        )

    def bending_force(
        self,
        h: Any,
        nu: float = 0.3,
        B: float = 1.0,
        rtol: float = 1e-8,
        model: str = "paper",
        return_error: bool = False,
    ) -> Any:
        """dE_b/dh, see :func:`goursat_sym.runtime.force.bending_force`."""
        return force.bending_force(self.compiled, h, nu=nu, B=B, rtol=rtol, model=model, return_error=return_error)

    def fold_force(
        self,
        h: Any,
        sigma: float = SIGMA,
        B: float = 1.0,
        rtol: float = 1e-8,
        per_fold: bool = False,
        return_error: bool = False,
    ) -> Any:
        """dE_fold/dh (per fold with ``per_fold=True``), see :func:`goursat_sym.runtime.force.fold_force`."""
        return force.fold_force(
            self.compiled, h, sigma=sigma, B=B, rtol=rtol, per_fold=per_fold, return_error=return_error
        )

    def _gradient(self, kind: str, h: Any, wrt: Any, return_error: bool, **options: Any) -> Any:
        return gradients.surface_gradient(self.compiled, self.fold_rule, kind, h, wrt, return_error, **options)


#: The fields ``__init__`` takes, in order.
_INPUTS = tuple(f for f in dataclasses.fields(GoursatSurface) if f.init)


def with_families(s: GoursatSurface, families: Sequence[str] | None) -> GoursatSurface:
    """A copy of the checked surface ``s`` allowed only ``families`` (None: all), without checking it again.

    The families decide what may be derived and called, not the module (the inputs hash
    leaves them out), so the copy shares the inputs, the domain facts and the loaded module
    of ``s``: its checks ran, and its warnings were given, once (a scene asks for both).
    """
    new = copy.copy(s)
    for name in _cached_names(type(s)):  # expression_set, compiled: they hold the families
        new.__dict__.pop(name, None)
    object.__setattr__(new, "families", None if families is None else normalise_families(tuple(families)))
    source = dataclasses.replace(s._kernel_source, expressions=partial(getattr, new, "expression_set"))
    object.__setattr__(new, "_kernel_source", source)
    return new


def _cached_names(cls: type) -> set[str]:
    return {n for k in cls.__mro__ for n, v in vars(k).items() if isinstance(v, cached_property)}


def _from_inputs(inputs: dict[str, Any]) -> GoursatSurface:
    """A surface from the inputs :meth:`GoursatSurface.__reduce__` kept (an unpickled surface)."""
    return GoursatSurface(**inputs)


#: ``gs.verify_isometry(s)``: the same proof as :meth:`GoursatSurface.verify_isometry`.
verify_isometry = GoursatSurface.verify_isometry

"""The banana-shaped seedpod family (section 3 of the paper): geometry.

Three circular arcs in the z = 0 plane (C1, its mirror image C1r, C2; see
:mod:`.banana_geometry`, which builds the expressions), V1 = c cos v,
V2 = d sin v on [-v0, v0].  R1, a1, a2, b, c, d are runtime parameters of one
generated module (``generated/banana.py``); for a1 = a2 the middle arc is
empty and the two-arc module ``banana_circle`` serves.  A banana surface is
found from the text key of its module (no SymPy): its fields U1 ... V2 are
built when first read.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from ...constants import FOLD_KINDS, SIGMA
from ...errors import DeformationError, DomainError, GoursatError, RangeError, RestShapeWarning
from ...kernelspec import FAMILIES, JET_FAMILIES
from ...runtime.roots import brentq
from ..gradients import energy_gradient, select_variables
from ..surface import GoursatSurface, Piece
from .banana_checks import checked_parameters, scalar
from .banana_geometry import PARAMS, banana_arcs, lazy_fields
from .banana_motion import banana_motion
from .banana_section import lambda_of, opening_area, vertical_deformation, volume

if TYPE_CHECKING:
    from ...codegen.expression_set import ExpressionSet

__all__ = [
    "PARAMS",
    "Banana",
    "banana",
    "banana_arcs",
    "banana_surface",
    "builtin_expression_sets",
    "junctions",
    "lambda_of",
]


def junctions(R1v: float, alpha1: float, alpha2: float) -> tuple[float, float, float]:
    """(u_jun1, u_jun2, u_cl0) for the given R1, alpha1, alpha2."""
    R2 = (2 * math.sin(alpha1) / math.sin(alpha2) - 1) * R1v
    uj1 = R1v * alpha1
    uj2 = uj1 + R1v * (alpha1 - alpha2)
    return uj1, uj2, uj2 + R2 * (math.pi - alpha2)


def banana_surface(
    R1: float,
    alpha1: float,
    alpha2: float,
    b: float,
    c: float,
    d: float,
    v0: float,
    folds: tuple[float, ...] = (),
    u_end: float | None = None,
) -> GoursatSurface:
    """The banana GoursatSurface on u in [0, u_end], v in [-v0, v0] (u_end defaults to u_cl0).

    ``u_end`` beyond u_cl0 continues the circle C2 below the x axis (ERRATA 12:
    where eps does not follow sign(w), the section closes elsewhere).

    No :class:`~goursat_sym.errors.RestShapeWarning`: without a fold at the
    sign change of w on C2 (every fold option but "tangent") the rest section
    is the three-arc profile reflected past that point (tau = eps sign(w) =
    -1 on part of it, see ``structure.tau``); that is the paper's model of
    those fold options, and of the helper surfaces :class:`Banana` builds.

    Examples
    --------
    >>> s = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    >>> len(s.pieces), s.name
    (3, 'banana')
    """
    R1, alpha1, alpha2, b, c, d, v0 = checked_parameters(R1, alpha1, alpha2, b, c, d, v0)
    uj1, uj2, ucl = junctions(R1, alpha1, alpha2)
    if u_end is not None:
        if not u_end > uj2:
            raise RangeError(
                f"banana u_end: expected u_end > u_jun2={uj2!r}, got {u_end!r}. Give a longer profile.", field="u_end"
            )
        ucl = float(u_end)
    params = dict(R1=R1, alpha1=alpha1, alpha2=alpha2, b=b, c=c, d=d)
    spans: tuple[tuple[float, float], ...]
    if uj2 > uj1:
        spans = ((0.0, uj1), (uj1, uj2), (uj2, ucl))
        name = "banana"
    else:
        spans = ((0.0, uj1), (uj1, ucl))
        name = "banana_circle"
    fields, V1, V2 = lazy_fields(name)
    pieces = [Piece(U1=x, U2=y, U3=z, u_range=span) for (x, y, z), span in zip(fields, spans)]
    with warnings.catch_warnings(), _fields({"folds": "folds"}):
        warnings.simplefilter("ignore", RestShapeWarning)
        return GoursatSurface(
            pieces=pieces,
            V1=V1,
            V2=V2,
            v_range=(-v0, v0),
            folds=tuple(folds),
            params=params,
            name=name,
        )


@contextmanager
def _fields(kept: dict[str, str]) -> Iterator[None]:
    """Errors of an inner surface in the caller's words: a ``field`` in ``kept`` renamed, any other one None.

    The pieces, meridian and ranges of the banana's surface are built from its parameters, so a refusal of
    one of them (a domain check at extreme values) concerns the parameters together, not a field of theirs.
    """
    try:
        yield
    except GoursatError as exc:
        exc.field = kept.get(exc.field) if exc.field is not None else None
        raise


#: The families written to ``generated/``: every family, the gradient families included, so that a fresh
#: install derives nothing for the banana's gradients and runs its own (SIMD) kernels for them (a surface
#: without them computes its gradient families from the shared jet kernels, :mod:`goursat_sym.runtime.jet_chain`).
SHIPPED_FAMILIES: tuple[str, ...] = tuple(f for f in FAMILIES if f not in JET_FAMILIES)


def builtin_expression_sets() -> list[ExpressionSet]:
    """The expression sets written to ``generated/`` by scripts/generate_kernels.py."""
    three = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94).expression_set
    two = banana_surface(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94).expression_set
    return [replace(es, families=SHIPPED_FAMILIES) for es in (three, two)]


# --------------------------------------------------------------------------
# The shell object of section 3
# --------------------------------------------------------------------------


def first_return(s: GoursatSurface, h: float, n: int) -> float | None:
    """First u in (u0, u1] with sin theta(u, h) = 0 (scan of n points, then Brent's method), or None."""
    uu = np.linspace(*s.u_range, n + 1)[1:]  # type: ignore[call-overload, misc]  # not None once built
    sn = np.sin(s.theta(uu, h))
    idx = np.nonzero(np.sign(sn[:-1]) * np.sign(sn[1:]) <= 0)[0]
    if idx.size == 0:
        return None
    i = int(idx[0])
    if sn[i + 1] == 0.0:
        return float(uu[i + 1])
    at = s.shape.theta_at  # the scan above checked h; Brent's method stays inside the bracket
    return float(brentq(lambda x: math.sin(at(x, h)), uu[i], uu[i + 1], xtol=1e-15, rtol=8.9e-16))


class Banana:
    """The banana-shaped seedpod shell: a three-arc GoursatSurface plus the paper's section-3 quantities.

    Parameters
    ----------
    R1, alpha1, alpha2, b, c, d, v0 : float
        0 < alpha2 <= alpha1 < pi/2; R1, b, c, d > 0; 0 < v0 < pi/2.
    fold : {"none", "jun1", "jun2", "tangent"} or float
        "none": eps = 1 (the Goursat surface); "jun1"/"jun2": eps switches at
        u_jun,1 / u_jun,2; "tangent": eps switches exactly where w changes
        sign (no apparent fold at rest); a number: a fold at that u.

    Examples
    --------
    >>> sh = Banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94, fold="jun1")
    >>> round(sh.h_max, 4), round(sh.lambda_max, 5)
    (0.5334, 0.87435)
    """

    def __init__(
        self,
        R1: float,
        alpha1: float,
        alpha2: float,
        b: float,
        c: float,
        d: float,
        v0: float,
        fold: str | float = "none",
    ) -> None:
        self.R1, self.alpha1, self.alpha2, self.b, self.c, self.d, self.v0 = checked_parameters(
            R1, alpha1, alpha2, b, c, d, v0
        )
        self.u_jun1, self.u_jun2, self.u_arc_end = junctions(self.R1, self.alpha1, self.alpha2)
        args = (self.R1, self.alpha1, self.alpha2, self.b, self.c, self.d, self.v0)
        self.fold = fold
        with _fields({"fold": "fold", "folds": "fold", "u_end": "fold"}):  # the folds and u_cl0 follow the fold
            folds = self._fold_positions()
            self.u_cl0, closed = self._closing_point(args, folds)
            self.surface = closed if closed is not None else banana_surface(*args, folds=folds, u_end=self.u_cl0)
        self.h_max = self.surface.h_max

    def _helper(self) -> GoursatSurface:
        """The three-arc surface on [0, C2's end] without folds (its tangency points)."""
        return banana_surface(self.R1, self.alpha1, self.alpha2, self.b, self.c, self.d, self.v0)

    @cached_property
    def tangency(self) -> tuple[float, ...]:
        """The zeros of w on the three-arc profile [0, C2's end] (sorted): the tangency points.

        Found when the shell is built with ``fold="tangent"`` (its folds are among them), else on
        first use (a shell with other folds does not need them).
        """
        return self._helper().tangency_points()

    @cached_property
    def lambda_max(self) -> float:
        """lambda(h_max) = z(v0, h_max) / z(v0, 0), the smallest vertical deformation (computed on first use)."""
        return lambda_of(self.v0, self.c, self.d, self.h_max)

    def _fold_positions(self) -> tuple[float, ...]:
        """The fold positions ``fold`` names."""
        f = self.fold
        if isinstance(f, str):
            if f not in FOLD_KINDS:
                raise RangeError(
                    f"banana fold: expected one of {FOLD_KINDS} or a number, got {f!r}. Pick one of those.",
                    field="fold",
                )
            if f == "none":
                return ()
            if f == "jun1":
                return (self.u_jun1,)
            if f == "jun2":
                if self.u_jun2 <= self.u_jun1:
                    raise RangeError(
                        "banana fold='jun2': expected alpha2 < alpha1 (a C1r arc), "
                        f"got alpha1 = alpha2 = {self.alpha1!r}, "
                        "where u_jun2 = u_jun1. Use fold='jun1'.",
                        field="fold",
                    )
                return (self.u_jun2,)
            base = self._helper()  # "tangent": the tangency points where w changes sign
            self.tangency = base.tangency_points()  # the cached property's value, found here
            return tuple(z for z in self.tangency if self._w_changes_sign(base, z))
        try:
            x = float(f)
        except (TypeError, ValueError):
            raise RangeError(
                f"banana fold: expected one of {FOLD_KINDS} or a number, got {f!r}. Pick one of those.", field="fold"
            ) from None
        return (x,)

    def _closing_point(
        self, args: tuple[float, float, float, float, float, float, float], folds: tuple[float, ...]
    ) -> tuple[float, GoursatSurface | None]:
        """(u_cl,0, the surface on [0, u_cl,0] if it was built here, else None).

        u_cl,0 is the first u > 0 where the rest section returns to y = 0, sin theta^eps(u, 0) = 0
        (ERRATA 12). It is the end of C2 when eps follows sign(w) (tangent folds); otherwise
        the profile is continued around C2 and the root found with brentq.  With tangent folds the
        surface ending at C2's end is built first and checked: when the section closes there, it is
        the shell's surface (one surface fewer to build than continuing C2 first).
        """
        inside = all(f < self.u_arc_end for f in folds)
        tangent = self.fold == "tangent"
        if inside and tangent:
            at_end = banana_surface(*args, folds=folds, u_end=self.u_arc_end)
            if self._closes_at_end(at_end):
                return self.u_arc_end, at_end
        R2 = (2 * math.sin(self.alpha1) / math.sin(self.alpha2) - 1) * self.R1
        ext = banana_surface(*args, folds=folds, u_end=self.u_arc_end + 0.999 * math.pi * R2)
        if inside and not tangent and self._closes_at_end(ext):  # a tangent shell was checked above
            return self.u_arc_end, None
        u_cl = first_return(ext, 0.0, 8192)
        if u_cl is None:
            raise RangeError(
                f"banana fold={self.fold!r}: expected the rest section to return to y = 0, got none before "
                f"u={ext.u_range[1]:.6g}. Choose another fold position.",  # type: ignore[index]  # not None once built
                field="fold",
            )
        return u_cl, None

    def _closes_at_end(self, s: GoursatSurface) -> bool:
        """Whether the rest section of ``s`` is at y = 0 at C2's end and nowhere before (|sin theta| vs 1e-12)."""
        if abs(math.sin(s.shape.theta_at(self.u_arc_end, 0.0))) >= 1e-12:  # C2's end: inside u_range
            return False
        first = np.linspace(0.0, self.u_arc_end, 2049)[1:-1]
        return bool(np.all(np.abs(np.sin(s.theta(first, 0.0))) > 1e-12))

    @staticmethod
    def _w_changes_sign(s: GoursatSurface, z: float) -> bool:

        d = 1e-7 * (s.u_range[1] - s.u_range[0])  # type: ignore[index]  # not None once built
        x = np.array([z - d, z + d])
        w = s.kernels("profile", s.param_values, x, pid=s.compiled.piece_index(x))[:, 4]
        return bool(w[0] * w[1] < 0)

    @property
    def folds(self) -> tuple[float, ...]:
        return self.surface.folds  # type: ignore[return-value]  # after init: the resolved positions

    def rest_fold_angles(self, v: float = 0.0) -> tuple[float, ...]:
        """Rest dihedral angle alpha_i(v, 0) of each fold (0 exactly on a tangency line)."""
        v = scalar(v, "rest_fold_angles v", DomainError, "Pass one v (call it once per v).")
        return tuple(float(self.surface.fold_angle(i, v, 0.0)) for i in range(len(self.folds)))

    def vertical_deformation(self, h: Any, grad: bool = False) -> Any:
        """lambda(h) = z(v0, h) / z(v0, 0); ``grad=True``: ``(lambda, dlambda_dh, dlambda_dp)``
        (:mod:`.banana_section`).

        dlambda_dp is a dict over VARIABLES (R1, alpha1, alpha2, b entries 0: lambda reads the meridian only).
        """
        return vertical_deformation(self, h, grad=grad)

    def volume(self, grad: bool = False) -> Any:
        """Inner volume of the closed rest shell (contour mirrored y -> -y, planar caps at z = +-d sin v0).

        The rest section at height z = d sin v is the rest contour (x, y)(u, 0, 0)
        scaled by cos v, so Vol = A0 c^2 d int_{-v0}^{v0} cos^3 v dv, with A0 the
        area inside the mirrored contour, int (x y' - y x') du over [0, u_cl0]
        (Green; the closing segment lies on the x axis).  ``grad=True``:
        ``(Vol, dVol_dp)``, dVol_dp a dict over VARIABLES (no h entry: h-free).
        """
        return volume(self, grad=grad)

    # ------------------------------------------------------------ opening
    def opening_area(self, h: Any, normalised: bool = False, grad: bool = False) -> Any:
        """Delta S(h) = int_{-v0}^{v0} y(u_cl0, v, h) z'(v, h) dv; divided by Vol^(2/3) if ``normalised``.

        Positive: a gap (opening); negative: overlap.  ``grad=True``: ``(value, d_dh, d_dp)``, d_dp a dict
        over VARIABLES; arrays of h give arrays (:mod:`.banana_section`).
        """
        return opening_area(self, h, normalised=normalised, grad=grad)

    # ---------------------------------------------------------- closure
    def deformation_for(self, lam: float) -> float:
        """h with lambda(h) = lam (Brent's method); lambda_max <= lam <= 1 (one number: call it once per lambda)."""
        lam = scalar(lam, "lambda", RangeError, f"Pass one lambda in [lambda_max={self.lambda_max:.6g}, 1].")
        if not (self.lambda_max <= lam <= 1.0):
            raise RangeError(
                f"lambda: expected lambda_max={self.lambda_max:.6g} <= lambda <= 1, got {lam!r}. "
                "Vertical deformations beyond lambda_max make the shell's ends imaginary."
            )
        if lam == 1.0:
            return 0.0
        if lam == self.lambda_max:
            return self.h_max
        return float(
            brentq(lambda x: lambda_of(self.v0, self.c, self.d, x) - lam, 0.0, self.h_max, xtol=1e-15, rtol=8.9e-16)
        )

    def seal(self, lam: float) -> tuple[float, float]:
        """(u_c, h_lambda) of eq. 2.2: the aperture u_c that closes the shell at vertical deformation lam.

        h_lambda solves lambda(h) = lam; u_c is the first u in (0, u_cl0] where
        the deformed section returns to the plane y = 0, sin theta(u, h_lambda) = 0
        (ERRATA 12; for U3 = 0, y = V1 f sin theta vanishes there for every v).
        """

        hl = self.deformation_for(lam)
        uc = first_return(self.surface, hl, 2048)
        if uc is None:
            sn = math.sin(float(self.surface.theta(self.u_cl0, hl)))
            raise RangeError(
                f"seal: expected the section to return to y = 0 before u_cl0={self.u_cl0:.6g} at h={hl:.6g}, got "
                f"sin(theta(u_cl0)) = {sn:.3g} (the shell opens there). Choose a fold that closes, or another lambda."
            )
        return uc, hl

    # ----------------------------------------------------------- traces
    def trace(self, h: float, n: int = 400, mirror: bool = True, v: float = 0.0) -> tuple[Any, Any]:
        """The horizontal section at v (z = z(v, h)): (x, y) arrays, the mirror half y -> -y appended.

        Shape (n,) each, or (2 n,) with the mirror (traversed back, so the curve is continuous).
        """
        h = scalar(h, "trace h", DeformationError, "Pass one h (call it once per h).")
        v = scalar(v, "trace v", DomainError, "Pass one v (call it once per section).")
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 2:
            raise DomainError(f"trace n: expected an integer >= 2, got {n!r}. Pass e.g. n=400.")
        uu = np.linspace(*self.surface.u_range, int(n))  # type: ignore[call-overload, misc]  # not None once built
        p = self.surface.points(uu, v, h)
        x, y = p[:, 0], p[:, 1]
        if mirror:
            x, y = np.concatenate([x, x[::-1]]), np.concatenate([y, -y[::-1]])
        return x, y

    def mirror_planes(self) -> tuple[float, ...]:
        """Polar angles gamma_i = theta(u_fold,i, 0) of the mirror planes (vertical planes through the z axis)."""
        return tuple(float(self.surface.theta(f, 0.0)) for f in self.folds)

    # ---------------------------------------------------------- saddle
    def saddle_curvatures(self, h: Any) -> tuple[Any, Any]:
        """(meridional, longitudinal) normal curvatures L/E, N/G at the saddle point (u, v) = (0, 0).

        F = 0 there (V1'(0) = 0), so these are the principal curvatures and their
        product is K, which the isometry conserves.
        """
        E, _, G = self.surface.first_form(0.0, 0.0)
        L, _, N = self.surface.second_form(0.0, 0.0, h)
        return np.asarray(L / E), np.asarray(N / G)

    # ------------------------------------------------------------ energy
    def total_energy(
        self,
        h: Any,
        nu: float = 0.3,
        sigma: float = SIGMA,
        B: float = 1.0,
        rtol: float = 1e-8,
        model: str = "paper",
        grad: bool = False,
        wrt: Any = None,
    ) -> Any:
        """Total energy of the shell; ``grad=True``: ``(E, dE_dh, dE_dp)``, dE_dp over ``banana_motion.VARIABLES``.

        The derivatives move the junctions, the closing point u_cl0, the folds and
        the v ends with the variables (:mod:`.banana_motion`).

        >>> sh = Banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold="tangent")
        >>> E, dE_dh, dE_dp = sh.total_energy(0.1, grad=True)
        >>> list(dE_dp)
        ['R1', 'alpha1', 'alpha2', 'b', 'c', 'd', 'v0']
        """
        if not grad:
            return self.surface.total_energy(h, nu=nu, sigma=sigma, B=B, rtol=rtol, model=model)
        motion = select_variables(banana_motion(self), wrt, "banana total_energy")
        return energy_gradient(
            self.surface.compiled, motion, "total", h, nu=nu, sigma=sigma, B=B, rtol=rtol, model=model
        )

    # ------------------------------------------------------------ forces
    def actuation_force(self, h: Any, **options: Any) -> Any:
        """dE_total/dh of the shell: :meth:`GoursatSurface.actuation_force` of ``surface`` (same options).

        >>> sh = Banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold="tangent")
        >>> round(float(sh.actuation_force(0.1)), 6)
        10.352395
        """
        return self.surface.actuation_force(h, **options)


def banana(
    R1: float, alpha1: float, alpha2: float, b: float, c: float, d: float, v0: float, fold: str | float = "none"
) -> Banana:
    """The banana seedpod shell (see :class:`Banana`)."""
    return Banana(R1, alpha1, alpha2, b, c, d, v0, fold=fold)

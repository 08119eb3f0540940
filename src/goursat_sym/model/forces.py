"""The actuation force on the facade: ``GoursatSurface.actuation_force`` and its parts.

A mixin of :class:`~goursat_sym.model.surface.GoursatSurface` (kept here so that the
facade stays one screenful per concept); every method delegates to
:mod:`goursat_sym.runtime.force` with the surface's ``compiled`` object.  The
kernel families it needs (``bending_dh``, and ``normal_dh`` with folds) are
derived, written and compiled on the first call, never before.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..constants import SIGMA
from ..runtime import force

if TYPE_CHECKING:
    from ..runtime.compiled import CompiledSurface

__all__ = ["ActuationForces"]


class ActuationForces:
    """dE/dh of the energies of a surface (needs ``self.compiled``)."""

    compiled: CompiledSurface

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

        The exact h-derivative of :meth:`~goursat_sym.model.surface.GoursatSurface.total_energy` (bending plus folds), from
        kernels SymPy derives for it (no finite differences), integrated like the
        energies.  A positive force resists opening: E(h) = int_0^h F, so
        E(h2) - E(h1) is the work done between two deformations.

        Parameters
        ----------
        h : float or array_like
            Deformation(s), 0 <= h < h_max.
        nu, sigma, B, model
            As for :meth:`~goursat_sym.model.surface.GoursatSurface.total_energy`.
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

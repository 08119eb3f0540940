"""The compiled surface: everything numeric code needs, frozen, without SymPy or the model.

A :class:`CompiledSurface` is built once from a loaded kernel module and the
surface's numbers (ranges, piece ranges, folds, eps0, parameter values) by
:meth:`CompiledSurface.build`; it carries the profile structure (breakpoints,
eps and tau per interval, rest-angle knots) and h_max.  Shape, fields and
energies take it as their first argument.  ``memo`` holds per-surface caches
of derived numerics (the shape evaluator's integrals); it is excluded from
equality and never changes the inputs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np

from .kernels import Kernels
from .meridian import h_max as _h_max
from .profile import PieceRanges, ProfileStructure, junctions_of, piece_index

__all__ = ["CompiledSurface"]


@dataclass(frozen=True, eq=False)
class CompiledSurface:
    """A surface ready for numerics.

    Attributes
    ----------
    name : str
        Name of the generated module (``surface_<hash>`` or a built-in).
    u_range, v_range : (float, float)
    piece_ranges : tuple of (float, float)
        u range of each smooth piece, contiguous.
    folds : tuple of float
        Fold positions (eps switches sign there).
    eps0 : {1, -1}
        eps on the first panel.
    param_names : tuple of str
        Parameter names in kernel order.
    param_values : ndarray, shape (n_params,)
        Their values (read-only).
    kernels : Kernels
        The loaded generated module.
    has_u3 : bool
        Whether some piece has U3 != 0.
    structure : ProfileStructure
        Breakpoints and signs along u.
    h_max : float
        sup of h keeping V2'^2 - h V1'^2 >= 0 on v_range.
    """

    name: str
    v_range: tuple[float, float]
    piece_ranges: PieceRanges
    folds: tuple[float, ...]
    eps0: int
    param_names: tuple[str, ...]
    param_values: np.ndarray
    kernels: Kernels
    has_u3: bool
    structure: ProfileStructure
    h_max: float
    memo: dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def build(
        cls,
        module: ModuleType | Kernels,
        *,
        piece_ranges: PieceRanges,
        v_range: tuple[float, float],
        folds: tuple[float, ...],
        eps0: int,
        params: dict[str, float],
        provide: Callable[..., None] | None = None,
        families: tuple[str, ...] | None = None,
    ) -> CompiledSurface:
        """Compute the profile structure and h_max of a surface whose kernels are ``module``.

        ``module`` is a loaded kernel module (or a :class:`Kernels` built on one);
        ``provide`` and ``families`` are those of :class:`Kernels`.
        """
        kernels = module if isinstance(module, Kernels) else Kernels(module, provide=provide, allowed=families)
        module = kernels.module
        names = tuple(module.PARAMS)
        values = np.array([params[n] for n in names], dtype=np.float64)
        values.setflags(write=False)
        structure = ProfileStructure.build(kernels, values, piece_ranges, folds, eps0)
        hm = _h_max(kernels, values, v_range)
        return cls(
            name=str(getattr(module, "__name__", "surface")).rsplit(".", 1)[-1],
            v_range=v_range,
            piece_ranges=piece_ranges,
            folds=folds,
            eps0=eps0,
            param_names=names,
            param_values=values,
            kernels=kernels,
            has_u3=not all(module.U3_ZERO),
            structure=structure,
            h_max=hm if math.isfinite(hm) else math.inf,
        )

    @property
    def u_range(self) -> tuple[float, float]:
        """From the first piece's start to the last piece's end."""
        return (self.piece_ranges[0][0], self.piece_ranges[-1][1])

    @property
    def junctions(self) -> tuple[float, ...]:
        """u positions where one piece ends and the next begins."""
        return junctions_of(self.piece_ranges)

    def piece_index(self, uu: np.ndarray, side: str = "right") -> np.ndarray:
        """Index of the piece containing each u (junctions go to the piece on ``side``)."""
        return piece_index(self.junctions, uu, side)

    def run(self, family: str, *args: np.ndarray, pid: np.ndarray | None = None) -> np.ndarray:
        """The driver of ``family`` at this surface's parameter values."""
        return self.kernels(family, self.param_values, *args, pid=pid)

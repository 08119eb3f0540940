"""Any :class:`~goursat_sym.model.surface.GoursatSurface` with ``params`` as a :class:`~.family.Family`.

The parameters are the surface's ``params`` (defaults: its values; no bounds: the surface's
own checks refuse what does not build); a member is ``surface.with_params(**values)`` (one
kernel module serves them all).  Quantities: the energies (``total``, ``bending``, ``fold``,
with exact gradients over the parameters), the actuation force (``force``, dE/dh), ``h_max``,
the mesh isometry error (``isometry``: the largest relative edge-length and area changes of a
64 x 64 mesh between h = 0 and h) and the fold angles at the middle of v_range
(``fold_angles``); ``energy`` is another name of ``total``.  A user adds their own with
:meth:`~.family.Family.with_quantity` and :func:`~.family.user_quantity`.

>>> import goursat_sym as gs
>>> s = gs.GoursatSurface(U1="1.2 + c*cos(u)", U2="sin(u)", V1="cos(v)", V2="1.5*sin(v)",
...                       u_range=(0, 1), v_range=(-1, 1), params={"c": 0.5})
>>> fam = surface_family(s)
>>> fam.parameter_names, fam.values({"c": 0.4})
(('c',), {'c': 0.4})
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from ...runtime.meridian import h_max_gradient
from ...runtime.motion import Motion
from ..gradients import surface_motion
from ..surface import GoursatSurface
from .family import Family, Gradient, Options, Parameter, Quantity

__all__ = ["SurfaceFamily", "surface_family", "ALIASES", "energy_options", "h_only_gradient"]

#: Other names of the quantities: ``energy`` is the total energy (the name a design objective uses).
ALIASES: Mapping[str, str] = MappingProxyType({"energy": "total"})


def _energy(kind: str) -> tuple[Any, Any]:
    def value(s: GoursatSurface, h: float | None, o: Options) -> tuple[float, ...]:
        if kind == "bending":
            return (float(s.bending_energy(h, nu=o.nu, B=o.B, rtol=o.rtol, model=o.model)),)
        if kind == "fold":
            return (float(s.fold_energy(h, sigma=o.sigma, B=o.B, rtol=o.rtol)),)
        return (float(s.total_energy(h, **o.energy())),)

    def gradient(s: GoursatSurface, h: float | None, o: Options, wrt: tuple[str, ...]) -> Gradient:
        if not wrt:
            return h_only_gradient(s, kind, h, o)
        E, dE_dh, dE_dp = getattr(s, f"{kind}_energy")(h, grad=True, wrt=wrt, **energy_options(kind, o))
        return float(E), float(dE_dh), {k: float(x) for k, x in dE_dp.items()}

    return value, gradient


def energy_options(kind: str, o: Options) -> dict[str, Any]:
    """The keyword arguments of the ``kind`` energy ("bending", "fold", "total") and of its force."""
    opts = o.energy()
    if kind == "bending":
        opts.pop("sigma")
    elif kind == "fold":
        opts = {k: opts[k] for k in ("sigma", "B", "rtol")}
    return opts


def h_only_gradient(s: GoursatSurface, kind: str, h: float | None, o: Options) -> Gradient:
    """(E, dE/dh, {}) of the ``kind`` energy where only h varies: the value and the force, no sensitivity kernels."""
    opts = energy_options(kind, o)
    forces: dict[str, Callable[..., Any]] = {
        "bending": s.bending_force,
        "fold": s.fold_force,
        "total": s.actuation_force,
    }
    energies: dict[str, Callable[..., Any]] = {
        "bending": s.bending_energy,
        "fold": s.fold_energy,
        "total": s.total_energy,
    }
    force, energy = forces[kind], energies[kind]
    return float(energy(h, **opts)), float(force(h, **opts)), {}


def _h_max_gradient(s: GoursatSurface, h: float | None, o: Options, wrt: tuple[str, ...]) -> Gradient:
    """h_max with its exact gradient: the envelope theorem at the minimiser of V2'^2 / V1'^2 over v_range."""
    c = s.compiled
    hm, _, g = h_max_gradient(c.kernels, c.param_values, c.v_range)
    d = dict(zip(c.param_names, (float(x) for x in g)))
    return float(s.h_max), 0.0, {p: d[p] for p in wrt}


def _isometry(s: GoursatSurface, h: float | None, o: Options) -> tuple[float, ...]:
    r = s.isometry_report(h)  # type: ignore[arg-type]  # needs_h: h is a number
    return float(r.max_edge), float(r.max_area)


def _quantities(s: GoursatSurface) -> dict[str, Quantity]:
    qs = [
        Quantity(n, (col,), *_energy(n), doc=doc)
        for n, col, doc in (
            ("bending", "E_b", "bending energy"),
            ("fold", "E_fold", "fold energy"),
            ("total", "W", "total energy, bending plus folds"),
        )
    ]
    v_mid = 0.5 * (s.v_range[0] + s.v_range[1])  # type: ignore[index]  # not None once built
    qs += [
        Quantity(
            "force",
            ("dE_dh",),
            lambda m, h, o: (float(m.actuation_force(h, **o.energy())),),
            doc="actuation force dE_total/dh",
        ),
        Quantity(
            "h_max",
            ("h_max",),
            lambda m, h, o: (float(m.h_max),),
            _h_max_gradient,
            needs_h=False,
            doc="largest deformation: V2'^2 - h V1'^2 >= 0 on v_range (its gradient: at the minimiser)",
        ),
        Quantity(
            "isometry",
            ("max_edge", "max_area"),
            _isometry,
            doc="largest relative edge-length and triangle-area changes of a 64 x 64 mesh from h = 0",
        ),
        Quantity(
            "fold_angles",
            tuple(f"alpha_{i}" for i in range(len(s.folds))),
            lambda m, h, o: tuple(float(m.fold_angle(i, v_mid, h)) for i in range(len(m.folds))),
            doc=f"angle between the one-sided normals at each fold, at v = {v_mid:g}",
        ),
    ]
    return {q.name: q for q in qs}


@dataclass(frozen=True)
class SurfaceFamily(Family):
    """The family of ``base.with_params(**values)``: see the module docstring."""

    base: GoursatSurface | None = None

    def build(self, values: Mapping[str, Any]) -> GoursatSurface:
        assert self.base is not None
        v = self.values(values)
        same = all(v[k] == self.base.params[k] for k in v)
        return self.base if same else self.base.with_params(**v)  # type: ignore[arg-type]  # numbers only

    def expression_sets(self) -> tuple[Any, ...]:
        assert self.base is not None
        return (self.base.expression_set,)

    def motion(self, member: GoursatSurface) -> Motion:
        """The member's params are the variables; its ranges and numeric folds stay put, tangent folds follow w."""
        return surface_motion(member.compiled, member.fold_rule)


def surface_family(s: GoursatSurface) -> SurfaceFamily:
    """The family of a parametric surface (its ``params`` the parameters, their values the defaults)."""
    params = tuple(
        Parameter(k, default=float(x), doc=f"parameter of {s.name or 'the surface'}") for k, x in s.params.items()
    )
    return SurfaceFamily(s.name or "surface", params, _quantities(s), ALIASES, base=s)

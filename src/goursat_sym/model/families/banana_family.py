"""The banana seedpod as a :class:`~.family.Family`: its seven shape parameters, its fold, its quantities.

Members are :class:`~.banana.Banana` shells.  The quantities are the energies (bending, fold,
total, the actuation force) and the banana's own section quantities: the normalised opening
(``opening``: Delta S / Vol^(2/3)), the opening area itself (``opening_area``: Delta S), the
vertical deformation (``lambda``), the rest volume, the saddle curvatures and h_max (the closed form
d^2 cos^2 v0 / (c^2 sin^2 v0), :func:`h_max_of`); every one-column quantity but the force has its
exact gradient over R1, alpha1, alpha2, b, c, d, v0 (moving junctions, closing point and v ends
included, :mod:`.banana_motion`).  ``energy`` is another name of ``total``, ``opening_normalised`` of
``opening``; alpha2 < alpha1 is an :class:`~.family.Order` (the gradients are refused at alpha1 = alpha2).

>>> fam = banana_family()
>>> fam.parameter_names
('R1', 'alpha1', 'alpha2', 'b', 'c', 'd', 'v0', 'fold')
>>> sorted(fam.quantities)[:4]
['bending', 'fold', 'force', 'h_max']
>>> fam.quantity("energy").name, fam.quantity("opening_normalised").name
('total', 'opening')
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from ...constants import BANANA_DEFAULTS, FIG4_DEFAULTS, FOLD_KINDS  # noqa: F401  (the doctest's names)
from ...errors import KernelError
from ...runtime.motion import Motion
from ..gradients import energy_gradient, select_variables
from ..surface import GoursatSurface
from .banana import Banana, builtin_expression_sets
from .banana_geometry import ARCS
from .banana_motion import VARIABLES, banana_motion
from .family import Family, Gradient, Options, Order, Parameter, Quantity
from .surface_family import h_only_gradient

__all__ = ["BananaFamily", "banana_family", "BANANA_PARAMETERS", "SURFACE_NAMES", "ALIASES", "ORDERS", "h_max_of"]

#: Other names of the quantities (the design's vocabulary): ``energy`` the total, ``opening_normalised`` the opening.
ALIASES: Mapping[str, str] = MappingProxyType({"energy": "total", "opening_normalised": "opening"})
#: alpha2 < alpha1: at alpha1 = alpha2 the middle arc vanishes and the gradients are refused.
ORDERS = (Order("alpha", "alpha2", "alpha1", "the gradients are refused at alpha1 = alpha2, a two-arc shell"),)

_HALF_PI = math.pi / 2


def _parameters(defaults: Mapping[str, Any]) -> tuple[Parameter, ...]:
    length = "a length of the rest shape (> 0)"
    spec = [
        ("R1", 0.0, math.inf, "radius of the circles C1, C1r"),
        ("alpha1", 0.0, _HALF_PI, "angle of C1"),
        ("alpha2", 0.0, _HALF_PI, "angle of C2 (alpha2 <= alpha1)"),
        ("b", 0.0, math.inf, "ellipticity"),
        ("c", 0.0, math.inf, length),
        ("d", 0.0, math.inf, length),
        ("v0", 0.0, _HALF_PI, "meridian half-angle"),
    ]
    out = [Parameter(n, default=defaults.get(n), lower=lo, upper=hi, doc=doc) for n, lo, hi, doc in spec]
    out.append(
        Parameter(
            "fold",
            default=defaults.get("fold", "none"),
            choices=FOLD_KINDS,
            differentiable=False,
            doc="where eps switches: none, jun1, jun2, tangent, or a u",
        )
    )
    return tuple(out)


#: The banana's parameter names, in the order of :class:`~.banana.Banana`'s arguments.
BANANA_PARAMETERS = (*VARIABLES, "fold")
#: The names of the banana's built-in modules, which :func:`~.banana.banana_surface` gives its surfaces.
SURFACE_NAMES = tuple(ARCS)


def h_max_of(c: float, d: float, v0: float) -> float:
    """h_max = d^2 cos^2 v0 / (c^2 sin^2 v0) of the banana (where sqrt(d^2 cos^2 v - h c^2 sin^2 v) vanishes at v0).

    >>> round(h_max_of(10.0, 10.0, 0.94), 6)
    0.533389
    """
    return (d * math.cos(v0)) ** 2 / (c * math.sin(v0)) ** 2


def _h_max(sh: Banana, h: float | None, o: Options) -> tuple[float, ...]:
    """The closed form, checked against the model's h_max (the minimum of V2'^2 / V1'^2 over the kernels)."""
    hm = h_max_of(sh.c, sh.d, sh.v0)
    if not math.isclose(sh.h_max, hm, rel_tol=1e-12):
        raise KernelError(
            f"banana h_max: expected the model's h_max to be d^2 cos^2 v0 / (c^2 sin^2 v0) = {hm!r}, "
            f"got sh.h_max = {sh.h_max!r}. Fix: report this; the closed form and its gradient assume it."
        )
    return (hm,)


def _h_max_gradient(sh: Banana, h: float | None, o: Options, wrt: tuple[str, ...]) -> Gradient:
    (hm,) = _h_max(sh, h, o)
    d = dict.fromkeys(VARIABLES, 0.0)
    d.update(c=-2.0 * hm / sh.c, d=2.0 * hm / sh.d, v0=-2.0 * hm / (math.sin(sh.v0) * math.cos(sh.v0)))
    return hm, 0.0, {p: d[p] for p in wrt}


def _energy(kind: str) -> tuple[Any, Any]:
    def value(sh: Banana, h: float | None, o: Options) -> tuple[float, ...]:
        s = sh.surface
        if kind == "bending":
            return (float(s.bending_energy(h, nu=o.nu, B=o.B, rtol=o.rtol, model=o.model)),)
        if kind == "fold":
            return (float(s.fold_energy(h, sigma=o.sigma, B=o.B, rtol=o.rtol)),)
        return (float(s.total_energy(h, **o.energy())),)

    def gradient(sh: Banana, h: float | None, o: Options, wrt: tuple[str, ...]) -> Gradient:
        if not wrt:  # only h varies: the value and the actuation force, no sensitivity kernels
            return h_only_gradient(sh.surface, kind, h, o)
        motion = select_variables(banana_motion(sh), wrt, f"banana {kind} energy")
        return energy_gradient(sh.surface.compiled, motion, kind, h, **o.energy())

    return value, gradient


def _section(name: str) -> tuple[Any, Any]:
    def call(sh: Banana, h: float | None, grad: bool) -> Any:
        if name in ("opening", "opening_area"):
            return sh.opening_area(h, normalised=name == "opening", grad=grad)
        if name == "lambda":
            return sh.vertical_deformation(h, grad=grad)
        return sh.volume(grad=grad)

    def value(sh: Banana, h: float | None, o: Options) -> tuple[float, ...]:
        return (float(call(sh, h, False)),)

    def gradient(sh: Banana, h: float | None, o: Options, wrt: tuple[str, ...]) -> Gradient:
        out = call(sh, h, True)
        v, dh, dp = (out[0], 0.0, out[1]) if name == "volume" else out
        return float(v), float(dh), {p: float(dp[p]) for p in wrt}

    return value, gradient


def _saddle(sh: Banana, h: float | None, o: Options) -> tuple[float, ...]:
    k_meridional, k_longitudinal = sh.saddle_curvatures(h)
    return float(k_meridional), float(k_longitudinal)


def _quantities() -> dict[str, Quantity]:
    qs = [
        Quantity(n, (col,), *_energy(n), doc=doc)
        for n, col, doc in (
            ("bending", "E_b", "bending energy"),
            ("fold", "E_fold", "fold energy"),
            ("total", "W", "total energy, bending plus folds"),
        )
    ]
    qs += [
        Quantity(n, (col,), *_section(n), needs_h=n != "volume", doc=doc)
        for n, col, doc in (
            ("opening", "dS_bar", "normalised opening Delta S / Vol^(2/3) (> 0: a gap)"),
            ("opening_area", "dS", "opening area Delta S (> 0: a gap)"),
            ("lambda", "lambda", "vertical deformation z(v0, h) / z(v0, 0)"),
            ("volume", "volume", "inner volume of the closed rest shell"),
        )
    ]
    qs += [
        Quantity("saddle", ("k_meridional", "k_longitudinal"), _saddle, doc="curvatures at the saddle point"),
        Quantity(
            "force",
            ("dE_dh",),
            lambda sh, h, o: (float(sh.actuation_force(h, **o.energy())),),
            doc="actuation force dE_total/dh",
        ),
        Quantity(
            "h_max", ("h_max",), _h_max, _h_max_gradient, needs_h=False, doc="largest deformation d^2 / (c^2 tan^2 v0)"
        ),
    ]
    return {q.name: q for q in qs}


@dataclass(frozen=True)
class BananaFamily(Family):
    """The banana seedpod family; ``defaults`` give the parameters a caller may leave out."""

    def build(self, values: Mapping[str, Any]) -> Banana:
        v = self.values(values)
        return Banana(*(v[n] for n in VARIABLES), fold=v["fold"])  # type: ignore[misc, arg-type]  # the 7 numbers

    def expression_sets(self) -> tuple[Any, ...]:
        return tuple(builtin_expression_sets())

    def owns(self, x: Any) -> bool:
        """A :class:`~.banana.Banana`, or a surface of the banana's built-in modules (``gs.banana(...).surface``)."""
        return isinstance(x, Banana) or (isinstance(x, GoursatSurface) and x.name in SURFACE_NAMES)

    def closed_by_mirror(self, member: Any) -> bool:
        """Always: a Banana's rest section starts on the x axis (u = 0) and returns to it at u_cl0, and
        z = d sin v does not depend on u, so its mirror image and two planar caps close it (the shell whose
        :meth:`~.banana.Banana.volume` is measured); a bare surface of the banana's modules is drawn alike."""
        return True

    def describe(self, member: Any) -> str:
        """A :class:`~.banana.Banana` by its seven shape parameters and its fold; a bare surface by its params.

        >>> banana_family().describe(Banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94, fold="jun1"))
        "banana R1=1, alpha1=0.7752, alpha2=0.7752, b=1, c=10, d=10, v0=0.94, fold='jun1'"
        """
        if isinstance(member, Banana):
            return "banana " + ", ".join(f"{p}={getattr(member, p):.6g}" for p in VARIABLES) + f", fold={member.fold!r}"
        return super().describe(member)

    def motion(self, member: Banana) -> Motion:
        """R1, alpha1, alpha2, b, c, d, v0: junctions, the closing point, folds and v ends move
        (:mod:`.banana_motion`).
        """
        return banana_motion(member)


def banana_family(defaults: Mapping[str, Any] | None = None) -> BananaFamily:
    """The banana family; ``defaults`` over those of the Fig. 4 family of sweeps (where R1, b and d have none).

    >>> banana_family({"R1": 1.0, "b": 1.0, "d": 10.0}).values({})["fold"]
    'tangent'
    >>> banana_family(BANANA_DEFAULTS).values({})["alpha2"]   # the Fig. 3 shell of scenes
    0.7752
    """
    return BananaFamily("banana", _parameters({**FIG4_DEFAULTS, **(defaults or {})}), _quantities(), ALIASES, ORDERS)

"""The unknowns of a fit and the family member at a vector of them.

The vector z is (the fitted parameters, in ``wrt`` order; h if fitted; the rotation vector and the translation
if ``rigid``).  :class:`Problem` checks the request (names, start values, h, counts) and gives the member,
its compiled surface, its motion over the fitted parameters and the rigid motion at any z; members are
kept for the last few parameter vectors (the least-squares solver asks for the residuals and the Jacobian
at the same z).  Bounds: the family's (open) parameter bounds pulled in by a relative 1e-12, h in
[0, (1 - 1e-9) h_max] (h_max of the start member; a member whose h_max falls below a trial h is evaluated at
that bound instead).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...errors import FitError, GoursatError
from ...model.families import Family
from ...runtime.motion import Motion
from .rigid import RIGID_NAMES, rotation

__all__ = ["Problem", "State", "empty_motion", "H_MARGIN"]

#: h stays below (1 - H_MARGIN) h_max: at h_max dS/dh is infinite (z_h ~ (h_max - h)^(-1/2) at the v ends).
H_MARGIN = 1e-9
_KEEP = 6


def empty_motion(compiled: Any) -> Motion:
    """A motion with no variables (only h varies)."""
    n = len(compiled.param_names)
    return Motion(
        (),
        np.zeros((0, n)),
        np.zeros((0, len(compiled.junctions))),
        np.zeros((0, 2)),
        np.zeros((0, 2)),
        np.zeros((0, len(compiled.folds))),
    )


@dataclass(frozen=True)
class State:
    """A member at z: the member, its GoursatSurface and compiled surface, h, the motion, the rigid motion."""

    member: Any
    surface: Any
    compiled: Any
    h: float
    motion: Motion
    omega: np.ndarray
    translation: np.ndarray

    @property
    def Q(self) -> np.ndarray:
        return rotation(self.omega)


@dataclass
class Problem:
    """A family, the fixed and fitted values, and what is fitted (see the module docstring)."""

    family: Family
    values: dict[str, Any]
    params: tuple[str, ...]
    fit_h: bool
    h0: float
    rigid: bool
    omega0: np.ndarray
    translation0: np.ndarray
    h_max: float = math.inf
    _members: OrderedDict = field(default_factory=OrderedDict, repr=False)

    @classmethod
    def make(
        cls, family: Family, wrt: Sequence[str] | str | None, start: Mapping[str, Any] | None, rigid: bool
    ) -> Problem:
        """Check the request and build the start member (typed errors: FitError, the family's own)."""
        start = dict(start or {})
        h0 = start.pop("h", None)
        omega0 = _vector(start.pop("rotation", (0.0, 0.0, 0.0)), "start rotation")
        b0 = _vector(start.pop("translation", (0.0, 0.0, 0.0)), "start translation")
        values = family.values(start, " (fit start)")
        names = _wrt(family, wrt, bool(rigid))
        params = tuple(n for n in names if n != "h")
        member = family.build(values)
        surface = family.surface(member)
        h_max = float(surface.h_max)
        if h0 is None:
            h0 = 0.25 * h_max if math.isfinite(h_max) else 0.25
        h0 = _h_start(h0, h_max)
        p = cls(family, values, params, "h" in names, h0, bool(rigid), omega0, b0, h_max)
        p._members[p._key(values)] = member
        return p

    # ------------------------------------------------------------------ the vector
    @property
    def names(self) -> tuple[str, ...]:
        """The unknowns, in vector order."""
        return self.params + (("h",) if self.fit_h else ()) + (RIGID_NAMES if self.rigid else ())

    @property
    def x0(self) -> np.ndarray:
        z = [float(self.values[p]) for p in self.params] + ([self.h0] if self.fit_h else [])
        if self.rigid:
            z += list(self.omega0) + list(self.translation0)
        return np.array(z, dtype=float)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = [], []
        for name in self.params:
            par = self.family.parameter(name)
            lo.append(_inside(par.lower, +1))
            hi.append(_inside(par.upper, -1))
        if self.fit_h:
            lo.append(0.0)
            hi.append((1 - H_MARGIN) * self.h_max if math.isfinite(self.h_max) else math.inf)
        if self.rigid:
            lo += [-math.inf] * 6
            hi += [math.inf] * 6
        return np.array(lo), np.array(hi)

    def split(self, z: np.ndarray) -> tuple[dict[str, Any], float, np.ndarray, np.ndarray]:
        """(values, h, rotation vector, translation) at z."""
        k = len(self.params)
        values = {**self.values, **{p: float(z[i]) for i, p in enumerate(self.params)}}
        h = float(z[k]) if self.fit_h else self.h0
        k += int(self.fit_h)
        if self.rigid:
            return values, h, np.array(z[k : k + 3], dtype=float), np.array(z[k + 3 : k + 6], dtype=float)
        return values, h, np.zeros(3), np.zeros(3)

    # ------------------------------------------------------------------ members
    def _key(self, values: Mapping[str, Any]) -> tuple[Any, ...]:
        return tuple(values[p] for p in self.family.parameter_names)

    def member(self, values: Mapping[str, Any]) -> Any:
        key = self._key(values)
        if key in self._members:
            self._members.move_to_end(key)
            return self._members[key]
        try:
            m = self.family.build(values)
        except GoursatError as exc:
            raise FitError(
                f"fit: expected the family {self.family.name} to build a member at "
                f"{ {p: values[p] for p in self.params} }, got {type(exc).__name__}: {exc} Start closer "
                "to the points' shape, or fix the parameters that leave the family's range."
            ) from exc
        self._members[key] = m
        if len(self._members) > _KEEP:
            self._members.popitem(last=False)
        return m

    def state(self, z: np.ndarray) -> State:
        values, h, omega, b = self.split(z)
        member = self.member(values)
        surface = self.family.surface(member)
        compiled = surface.compiled
        if h >= surface.h_max:
            h = (1 - H_MARGIN) * float(surface.h_max)
        motion = self.family.motion(member).select(self.params) if self.params else empty_motion(compiled)
        return State(member, surface, compiled, h, motion, omega, b)

    def fitted_values(self, z: np.ndarray) -> dict[str, Any]:
        """Every parameter's value and h at z."""
        values, h, _, _ = self.split(z)
        return {**values, "h": h}


def _inside(bound: float, direction: int) -> float:
    """An open bound as a closed one, pulled inside by a relative 1e-12."""
    if not math.isfinite(bound):
        return bound
    return bound + direction * 1e-12 * max(1.0, abs(bound))


def _vector(x: Any, what: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        arr = np.array([])
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise FitError(f"{what}: expected three finite numbers, got {x!r}. Give e.g. (0.0, 0.0, 0.0).")
    return arr


def _wrt(family: Family, wrt: Sequence[str] | str | None, rigid: bool) -> tuple[str, ...]:
    """The fitted names (``()`` with a rigid motion: only the motion is fitted, a registration)."""
    free = family.differentiable
    if wrt is None:
        return (*free, "h")
    names = (wrt,) if isinstance(wrt, str) else tuple(wrt)
    bad = [n for n in names if not isinstance(n, str) or (n != "h" and n not in free)]
    if bad or (not names and not rigid) or len(set(names)) != len(names):
        raise FitError(
            f"fit wrt: expected distinct names among {[*free, 'h']}, got {list(names)!r}"
            f"{' (not fittable: ' + ', '.join(map(repr, bad)) + ')' if bad else ''}. Fit the family's "
            "differentiable parameters and h (wrt=() with rigid=True fits the rigid motion alone); give the "
            "others in start=."
        )
    return names


def _h_start(h0: Any, h_max: float) -> float:
    ok = isinstance(h0, (int, float, np.floating, np.integer)) and not isinstance(h0, bool)
    h = float(h0) if ok else math.nan
    if not (math.isfinite(h) and 0.0 <= h < h_max):
        raise FitError(
            f"start h: expected a number with 0 <= h < h_max={h_max!r}, got {h0!r}. Start inside the "
            f"deformation range, e.g. h = {0.25 * h_max if math.isfinite(h_max) else 0.25!r}."
        )
    return h

"""Random valid calls of every public numeric function, classified: a result is never a silent NaN.

Used by ``tests/test_properties.py`` (a bounded number of Hypothesis-drawn
seeds) and by ``scripts/error_report.py`` (many seeds, reported in
docs/errors.md).  A call's outcome is ``"finite"``, ``"typed:<Error>"`` (a
:class:`goursat_sym.errors.GoursatError` whose message gives the location),
``"inf"`` (an infinite value where the quantity truly diverges: the bending energy
and the longitudinal curvature at h = h_max, documented), ``"nan"`` (a NaN returned:
a bug) or ``"untyped:<Error>"`` (any other exception: a bug).  Inputs are drawn from the valid domain with a bias
toward its edges: range ends, folds, junctions, tangency points, 1e-12 off
them, h = 0, 1e-300, h_max (1 - 1e-12) and h_max itself.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

import goursat_sym as gs
from goursat_sym.errors import GoursatError, RestShapeWarning
from goursat_sym.model.families.banana import Banana

#: A parametrised smooth profile family: random coefficients give random user surfaces (one module).
RANDOM_FAMILY = dict(
    U1="a*(c0 + r*cos(u) + p*cos(2*u))",
    U2="a*(r*sin(u) + q*sin(2*u))",
    U3="t*u",
    V1="cos(v) + m*v**2",
    V2="a*(k*sin(v) + w*v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    params=dict(a=1.0, c0=2.0, r=1.0, p=0.0, q=0.0, t=0.0, m=0.0, k=2.0, w=0.0),
)


def random_family() -> gs.GoursatSurface:
    return gs.GoursatSurface(**RANDOM_FAMILY)


def draw_profile(base: gs.GoursatSurface, rng: np.random.Generator, fold_grid: int = 32) -> gs.GoursatSurface | None:
    """A random member of :data:`RANDOM_FAMILY` with 0-2 folds on grid lines u = k (b - a) / fold_grid.

    None when the draw is not a valid surface (the constructor's typed check refused it).
    """
    vals = dict(
        c0=rng.uniform(1.6, 3.0),
        r=rng.uniform(0.3, 1.2),
        p=rng.uniform(-0.15, 0.15),
        q=rng.uniform(-0.15, 0.15),
        t=rng.uniform(0.0, 0.3),
        m=rng.uniform(-0.2, 0.2),
        k=rng.uniform(1.0, 3.0),
        w=rng.uniform(0.0, 0.5),
    )
    nf = int(rng.integers(0, 3))
    ks = sorted(set(int(x) for x in rng.integers(1, fold_grid, nf)))
    a, b = base.u_range
    folds = tuple(a + k * (b - a) / fold_grid for k in ks)
    try:
        import dataclasses

        with warnings.catch_warnings():  # a random profile may turn back inside a panel: its rest shape is reflected
            warnings.simplefilter("ignore", RestShapeWarning)
            return dataclasses.replace(base.with_params(**vals), folds=folds, U1=None, U2=None, U3=0, u_range=None)
    except GoursatError:
        return None


def _specials(lo: float, hi: float, marks: tuple[float, ...]) -> np.ndarray:
    pts = [lo, hi, *marks]
    off = [x + d for x in marks for d in (-1e-12 * (hi - lo), 1e-12 * (hi - lo))]
    return np.clip(np.array(pts + off), lo, hi)


def draw_point(s: gs.GoursatSurface, rng: np.random.Generator, n: int = 6) -> tuple[np.ndarray, np.ndarray, float]:
    """Arrays u, v (length n) and one h from the valid domain, edges favoured."""
    a, b = s.u_range
    c, d = s.v_range
    us = _specials(a, b, (*s.folds, *s.junctions, *s.tangency_points()))
    vs = _specials(c, d, (0.0,) if c < 0 < d else ())
    u = np.where(rng.random(n) < 0.4, rng.choice(us, n), rng.uniform(a, b, n))
    v = np.where(rng.random(n) < 0.4, rng.choice(vs, n), rng.uniform(c, d, n))
    hm = s.h_max
    hs = [0.0, 1e-300, 1e-12, hm * (1 - 1e-12), hm]
    h = float(rng.choice(hs)) if rng.random() < 0.4 else float(hm * rng.random() ** 2)
    return u, v, h


def surface_calls(s: gs.GoursatSurface, rng: np.random.Generator) -> list[tuple[str, Callable[[], Any]]]:
    """One random valid call of each public numeric method of a surface."""
    u, v, h = draw_point(s, rng)
    calls: list[tuple[str, Callable[[], Any]]] = [
        ("theta", lambda: s.theta(u, h)),
        ("z", lambda: s.z(v, h)),
        ("points", lambda: s.points(u, v, h)),
        ("first_form", lambda: s.first_form(u, v)),
        ("second_form", lambda: s.second_form(u, v, h)),
        ("area_element", lambda: s.area_element(u, v)),
        ("curvatures", lambda: (lambda c: (c.K, c.H, c.k1, c.k2))(s.curvatures(u, v, h))),
        ("normal", lambda: s.normal(u, v, h)),
        ("mesh", lambda: s.mesh(h, 9, 7)[0]),
        ("bending_energy", lambda: s.bending_energy(h, rtol=1e-6, return_error=True)),
        ("h_max", lambda: s.h_max),
    ]
    if s.folds:
        i = int(rng.integers(0, len(s.folds)))
        calls += [
            ("fold_angle", lambda: s.fold_angle(i, v, h)),
            ("fold_energy", lambda: s.fold_energy(h, rtol=1e-6, return_error=True)),
            ("total_energy", lambda: s.total_energy(h, rtol=1e-6)),
        ]
    return calls


def banana_calls(bn: Banana, rng: np.random.Generator) -> list[tuple[str, Callable[[], Any]]]:
    """One random valid call of each public numeric method of a banana."""
    hm = bn.surface.h_max
    h = float(rng.choice([0.0, 1e-12, hm])) if rng.random() < 0.4 else float(hm * rng.random())
    lam = float(rng.uniform(bn.vertical_deformation(hm), 1.0))  # lambda_max <= lambda <= 1
    return [
        ("banana.volume", bn.volume),
        ("banana.opening_area", lambda: bn.opening_area(h, normalised=True)),
        ("banana.vertical_deformation", lambda: bn.vertical_deformation(h)),
        ("banana.saddle_curvatures", lambda: bn.saddle_curvatures(h)),
        ("banana.trace", lambda: bn.trace(h, n=50)),
        ("banana.rest_fold_angles", bn.rest_fold_angles),
        ("banana.deformation_for", lambda: bn.deformation_for(lam)),
    ]


def _values(x: Any) -> list[np.ndarray]:
    if isinstance(x, (tuple, list)):
        return [a for y in x for a in _values(y)]
    if hasattr(x, "_fields") or hasattr(x, "__dataclass_fields__"):
        return _values(tuple(vars(x).values()) if hasattr(x, "__dict__") else tuple(x))
    return [np.asarray(x, dtype=float)]


def classify(fn: Callable[[], Any]) -> tuple[str, str]:
    """(outcome, message) of one call; see the module docstring."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # AccuracyWarning near h_max is reported, not an error
            res = fn()
    except GoursatError as exc:
        return f"typed:{type(exc).__name__}", str(exc)
    except Exception as exc:  # that is the bug being looked for
        return f"untyped:{type(exc).__name__}", str(exc)
    vals = _values(res)
    if any(np.isnan(a).any() for a in vals):
        return "nan", repr(res)[:300]
    if not all(np.isfinite(a).all() for a in vals):
        return "inf", repr(res)[:300]
    return "finite", ""

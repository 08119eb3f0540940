"""The cubature's two tiers of bookkeeping give the same cells, nodes and values bit for bit.

:mod:`goursat_sym.runtime.cubature` runs a process's first ``HOT_PASSES``
refinement passes with its NumPy functions (mark, split, evaluate) and the
rest with the compiled :mod:`goursat_sym.runtime.cubature_cells`.  Here both
tiers run on the same inputs in the same process (``HOT_PASSES`` set to 0 or
to never) and every array must be equal, element for element: random cell
sets and estimates (ties, zeros, every ``most`` cap), the adaptive loops on
closed forms, and the energies of the shared surfaces.  No result is
compared against a stored number.
"""

from __future__ import annotations

import numpy as np
import pytest

from goursat_sym.runtime import cubature
from goursat_sym.runtime.cubature import Cells, adapt, adapt_many, evaluate_tensor

NEVER = 10**18


def _tier(monkeypatch: pytest.MonkeyPatch, compiled: bool) -> None:
    monkeypatch.setattr(cubature, "HOT_PASSES", 0 if compiled else NEVER)


class Recorder:
    """A smooth integrand on the tensor grid (m components, or 1-D for m = 0) that records its nodes."""

    def __init__(self, m: int = 0) -> None:
        self.m, self.calls = m, []

    def __call__(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        self.calls.append((u.copy(), v.copy()))
        f = (np.sin(3 * u)[:, None] * np.exp(-v)[None, :] + np.cos(u[:, None] * v[None, :])).reshape(-1)
        if self.m == 0:
            return f
        return np.stack([f * (k + 1) + k * np.sqrt(1 + u.repeat(len(v))) for k in range(self.m)], axis=1)


def _bits(x: np.ndarray) -> np.ndarray:
    """The bit patterns of float64 values (so -0.0 differs from 0.0 and a NaN equals itself)."""
    return np.ascontiguousarray(x, dtype=np.float64).view(np.int64)


def _same(x: np.ndarray, y: np.ndarray) -> bool:
    return x.shape == y.shape and np.array_equal(_bits(x), _bits(y))


def _same_cells(a: Cells, b: Cells) -> None:
    for x, y in ((a.box, b.box), (a.q, b.q), (a.eu, b.eu), (a.ev, b.ev)):
        assert _same(x, y)


def _same_calls(a: Recorder, b: Recorder) -> None:
    assert len(a.calls) == len(b.calls)
    for (ua, va), (ub, vb) in zip(a.calls, b.calls):
        assert _same(ua, ub) and _same(va, vb)


def _random_cells(rng: np.random.Generator, n: int, m: int) -> Cells:
    """n distinct boxes on a coarse dyadic grid (shared ends: blocks of many shapes), random values and estimates
    drawn from a few levels (ties) with zeros."""
    grid = np.linspace(-1.0, 1.0, 9)
    boxes: set[tuple[float, ...]] = set()
    while len(boxes) < n:
        i, j = np.sort(rng.choice(9, 2, replace=False))
        k, m_ = np.sort(rng.choice(9, 2, replace=False))
        boxes.add((grid[i], grid[j], grid[k], grid[m_]))
    box = np.array(sorted(boxes))
    rng.shuffle(box)
    shape = (n,) if m == 0 else (n, m)
    levels = np.array([0.0, 1e-9, 3e-6, 3e-6, 0.25, 1.0])
    return Cells(box, rng.normal(size=shape), rng.choice(levels, shape), rng.choice(levels, shape))


@pytest.mark.parametrize("m", [0, 3])
def test_a_pass_is_the_same_in_both_tiers_on_random_cells(monkeypatch: pytest.MonkeyPatch, m: int) -> None:
    rng = np.random.default_rng(24 + m)
    for trial in range(60):
        cells = _random_cells(rng, int(rng.integers(1, 40)), m)
        eu, ev = (cells.eu, cells.ev) if m == 0 else (cells.eu.sum(axis=1), cells.ev.sum(axis=1))
        total = float(eu.sum() + ev.sum())
        target = float(rng.choice([0.0, 1e-12, 0.3 * total, 0.9 * total, 2 * total]))
        most = int(rng.choice([1, 2, 5, 10**6]))
        out = {}
        for compiled in (False, True):
            _tier(monkeypatch, compiled)
            fn = Recorder(m)
            out[compiled] = cubature._refined(fn, cells, eu, ev, target, most), fn
        (a, na), fa = out[False]
        (b, nb), fb = out[True]
        assert na == nb > 0, trial
        _same_cells(a, b)
        _same_calls(fa, fb)


def test_non_finite_estimates_and_targets_mark_the_same_cells(monkeypatch: pytest.MonkeyPatch) -> None:
    """inf and NaN estimates (an overflowed cell) and targets: NumPy's order (NaN last) in both tiers."""
    rng = np.random.default_rng(7)
    for trial in range(100):
        n = int(rng.integers(1, 20))
        box = np.column_stack([np.arange(n), np.arange(n) + 1.0, np.zeros(n), np.ones(n)])
        eu, ev = rng.random(n), rng.random(n)
        for e in (eu, ev):
            e[rng.integers(n, size=int(rng.integers(0, 3)))] = rng.choice([np.inf, np.nan, 0.0])
        cells = Cells(box, rng.random(n), eu, ev)
        target, most = float(rng.choice([0.0, 0.5, np.inf, np.nan])), int(rng.choice([1, 3, 10**6]))
        out = []
        for compiled in (False, True):
            _tier(monkeypatch, compiled)
            with np.errstate(all="ignore"):
                out.append(cubature._refined(Recorder(), cells, eu, ev, target, most))
        (a, na), (b, nb) = out
        assert na == nb, trial
        _same_cells(a, b)


def test_the_tensor_mesh_is_the_same_in_both_tiers(monkeypatch: pytest.MonkeyPatch) -> None:
    ub, vb = np.array([-1.0, -0.3, 0.2, 1.5]), np.array([0.0, 0.7, 0.71, 2.0])
    for m in (0, 1, 2):
        got = []
        for compiled in (False, True):
            _tier(monkeypatch, compiled)
            fn = Recorder(m)
            got.append((evaluate_tensor(fn, ub, vb), fn))
        ((a, na), fa), ((b, nb), fb) = got
        assert na == nb == 225 * 9
        _same_cells(a, b)
        _same_calls(fa, fb)


def _cone(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.hypot(u[:, None] - 0.1, v[None, :] - 0.2).reshape(-1)


def _layer(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return (np.sqrt(u * u + 1e-6)[:, None] * np.exp(v)[None, :] + np.abs(v[None, :] - 0.3) ** 1.5).reshape(-1)


@pytest.mark.parametrize("fn, ub, vb", [(_cone, (-1.0, 1.0), (-1.0, 1.0)), (_layer, (-1.0, 0.0, 1.0), (0.0, 2.0))])
def test_adapt_is_the_same_in_both_tiers(monkeypatch: pytest.MonkeyPatch, fn, ub, vb) -> None:
    for rtol, budget in ((1e-6, 4_000_000), (1e-11, 4_000_000), (1e-13, 12_000)):
        r = {}
        for compiled in (False, True):
            _tier(monkeypatch, compiled)
            r[compiled] = adapt(fn, np.array(ub), np.array(vb), rtol, budget, 60)
        a, b = r[False], r[True]
        assert (a.value, a.error, a.nodes, a.status) == (b.value, b.error, b.nodes, b.status)
        _same_cells(a.cells, b.cells)
    assert a.status == "budget"  # the last rung ran out of nodes: the cap on marked estimates was used


def test_adapt_many_is_the_same_in_both_tiers(monkeypatch: pytest.MonkeyPatch) -> None:
    def fn(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.stack([_cone(u, v), _layer(u, v), np.multiply.outer(u, v * v).reshape(-1)], axis=1)

    for rtol in (1e-6, 1e-10):
        r = {}
        for compiled in (False, True):
            _tier(monkeypatch, compiled)
            r[compiled] = adapt_many(fn, np.array([-1.0, 0.0, 1.0]), np.array([-1.0, 1.0]), rtol, 4_000_000, 60)
        (a, qa, ea), (b, qb, eb) = r[False], r[True]
        assert (a.value, a.nodes, a.status) == (b.value, b.nodes, b.status)
        assert _same(qa, qb) and _same(ea, eb)
        _same_cells(a.cells, b.cells)


def test_the_compiled_tier_takes_over_after_hot_passes(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    refine = cubature.cubature_cells.refine
    monkeypatch.setattr(cubature.cubature_cells, "refine", lambda *a: calls.append(1) or refine(*a))
    monkeypatch.setattr(cubature, "HOT_PASSES", 3)
    monkeypatch.setattr(cubature, "_passes", [0])
    r = adapt(_cone, np.array([-1.0, 1.0]), np.array([-1.0, 1.0]), 1e-10, 4_000_000, 60)
    passes = cubature._passes[0]
    assert r.status == "ok" and passes > 3 and len(calls) == passes - 3


@pytest.mark.slow
def test_energies_are_the_same_in_both_tiers(monkeypatch: pytest.MonkeyPatch, banana, fold_u3) -> None:
    for s, hs in ((banana, (1e-4, 0.1, 0.99 * banana.h_max)), (fold_u3, (1e-3, 0.5))):
        for h in hs:
            for rtol in (1e-4, 1e-8, 1e-11):
                got = []
                for compiled in (False, True):
                    _tier(monkeypatch, compiled)
                    got.append(
                        (
                            s.total_energy(h, rtol=rtol, return_error=True),
                            s.bending_energy(h, rtol=rtol, model="koiter"),
                            s.actuation_force(h, rtol=rtol),
                        )
                    )
                assert got[0] == got[1], (h, rtol)
    got = []
    for compiled in (False, True):
        _tier(monkeypatch, compiled)
        E, dh, dp = fold_u3.total_energy(0.3, rtol=1e-8, grad=True)
        got.append((E, dh, sorted(dp.items())))
    assert got[0] == got[1]

"""Answers kept between surfaces: the bounded memo, and what a family's members ask only once.

A :class:`~goursat_sym.model.families.banana.Banana` builds a helper surface (its tangency points)
and then its shell with the same functions and values: the domain samples, the tangency points and
h_max are computed for the first and found for the second.  Kept answers are bit for bit the ones a
fresh computation gives, and other numbers are computed again.
"""

from __future__ import annotations

import threading
from collections import Counter
from types import ModuleType

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import ExpressionError
from goursat_sym.memo import LRU, PerOwner
from goursat_sym.model import domain, resolve
from goursat_sym.model.families.banana import Banana
from goursat_sym.runtime import meridian, profile
from goursat_sym.runtime.compiled import CompiledSurface

ARGS = (0.96, 0.54, 0.37, 1.0, 10.0, 10.0 / 0.96**2, 0.94)


def test_lru_keeps_the_most_recent_and_stores_no_failure() -> None:
    m: LRU[int] = LRU(2)
    made = Counter[str]()

    def make(k: str, v: int):
        def f() -> int:
            made[k] += 1
            return v

        return f

    assert m.get_or("a", make("a", 1)) == 1 and m.get_or("b", make("b", 2)) == 2
    assert m.get_or("a", make("a", 9)) == 1  # kept, and now the most recent
    m.get_or("c", make("c", 3))  # drops b, the least recently used
    assert "a" in m and "c" in m and "b" not in m and len(m) == 2
    assert made == Counter(a=1, b=1, c=1)

    def boom() -> int:
        raise ArithmeticError("no")

    with pytest.raises(ArithmeticError):
        m.get_or("d", boom)
    assert "d" not in m and len(m) == 2
    m.clear()
    assert len(m) == 0
    for bad in (0, -1, 1.5, True):
        for memo in (LRU, PerOwner):
            with pytest.raises(ValueError, match="expected an integer >= 1"):
                memo(bad)  # type: ignore[arg-type]


def test_lru_shared_between_threads_stays_bounded_and_consistent() -> None:
    m: LRU[int] = LRU(8)

    def work(t: int) -> None:
        for i in range(2000):
            k = (t * 7 + i) % 20
            assert m.get_or(k, lambda k=k: k * k) == k * k

    threads = [threading.Thread(target=work, args=(t,)) for t in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(m) == 8


def test_per_owner_memos_are_separate_and_go_with_their_owner() -> None:
    memo: PerOwner[str] = PerOwner(4)
    a, b = ModuleType("a"), ModuleType("b")
    assert memo.of(a).get_or(1, lambda: "a") == "a" and memo.of(b).get_or(1, lambda: "b") == "b"
    assert memo.of(a) is memo.of(a) and memo.of(a).get_or(1, lambda: "?") == "a"
    del a
    import gc

    gc.collect()
    assert len(memo._lrus) == 1  # only b's


@pytest.fixture
def counted(monkeypatch: pytest.MonkeyPatch) -> Counter[str]:
    """Counts of the computations behind the kept answers, with every memo emptied first."""
    calls: Counter[str] = Counter()
    resolve._DOMAIN.clear()
    monkeypatch.setattr(profile, "_TANGENCY", PerOwner(256))
    monkeypatch.setattr(profile, "_KNOTS", PerOwner(256))
    monkeypatch.setattr(meridian, "_MINIMA", PerOwner(256))
    for mod, name, label in (
        (resolve, "check_domain", "domain"),
        (profile, "_tangency_points", "tangency"),
        (profile, "_knot_samples", "knots"),
        (meridian, "_search", "h_max"),
    ):
        fn = getattr(mod, name)

        def wrapped(*a, _fn=fn, _label=label, **k):
            calls[_label] += 1
            return _fn(*a, **k)

        monkeypatch.setattr(mod, name, wrapped)
    yield calls
    resolve._DOMAIN.clear()


def test_a_banana_samples_its_domain_and_finds_its_tangency_points_once(counted: Counter[str]) -> None:
    sh = Banana(*ARGS, fold="tangent")
    assert sh.surface.u_range[1] == sh.u_arc_end  # the shell ends at C2's end: helper and shell, same pieces
    assert set(sh.folds) <= set(sh.tangency)  # and the same breaks: the knots are the helper's
    assert counted == Counter(domain=1, tangency=1, knots=1, h_max=1)
    Banana(*ARGS[:-1], 0.9, fold="tangent")  # another v0: the profile's answers are kept, the meridian's not
    assert counted == Counter(domain=2, tangency=1, knots=1, h_max=2)
    Banana(1.01 * ARGS[0], *ARGS[1:], fold="tangent")  # another R1: everything again, once
    assert counted == Counter(domain=3, tangency=2, knots=2, h_max=3)
    jun1 = Banana(*ARGS, fold="jun1")  # the first helper again (kept), then two shells of other u ranges
    assert jun1.surface.u_range[1] < jun1.u_arc_end  # its section closes before C2's end: found on a longer one
    assert counted == Counter(domain=5, tangency=4, knots=4, h_max=3)


def test_kept_answers_are_the_bits_of_a_fresh_computation(counted: Counter[str]) -> None:
    first = Banana(*ARGS, fold="tangent")
    kept = first.surface
    resolve._DOMAIN.clear()
    profile._TANGENCY = PerOwner(256)
    profile._KNOTS = PerOwner(256)
    meridian._MINIMA = PerOwner(256)
    fresh = Banana(*ARGS, fold="tangent").surface
    assert counted == Counter(domain=2, tangency=2, knots=2, h_max=2)
    assert kept.folds == fresh.folds and kept.tangency_points() == fresh.tangency_points()
    assert kept.h_max == fresh.h_max and kept.eps0 == fresh.eps0
    for name in ("breaks", "eps", "tau", "knots", "knot_theta", "knot_U", "knot_tau"):
        np.testing.assert_array_equal(getattr(kept.structure, name), getattr(fresh.structure, name), err_msg=name)
    assert not kept.structure.knots.flags.writeable  # shared between the structures built on them
    assert first.total_energy(0.01) == Banana(*ARGS, fold="tangent").total_energy(0.01)


def test_a_compiled_surface_built_again_finds_the_kept_tangency_points(counted: Counter[str]) -> None:
    s = gs.banana(*ARGS, fold="jun1").surface
    c = s.compiled
    before = counted.copy()
    again = CompiledSurface.build(
        c.kernels.module,
        piece_ranges=c.piece_ranges,
        v_range=c.v_range,
        folds=(),
        eps0=1,
        params=dict(zip(c.param_names, c.param_values)),
    )
    assert counted == before  # the same module, numbers and breaks (no fold): nothing computed
    assert again.structure.tangency == c.structure.tangency and again.h_max == c.h_max
    other = CompiledSurface.build(
        c.kernels.module,
        piece_ranges=c.piece_ranges,
        v_range=(-0.5, 0.5),
        folds=(),
        eps0=1,
        params=dict(zip(c.param_names, c.param_values)),
    )
    assert counted - before == Counter(h_max=1) and other.h_max > c.h_max  # a narrower v range: a larger h_max


def test_a_surface_given_as_sympy_objects_is_sampled_each_time(counted: Counter[str]) -> None:
    import sympy as sp

    u, v = sp.symbols("u v", real=True)
    kw = dict(U1=2 + sp.cos(u), U2=sp.sin(u), V1=sp.cos(v), V2=sp.sin(v), u_range=(0, 1), v_range=(-1, 1))
    gs.GoursatSurface(**kw)
    gs.GoursatSurface(**kw)
    assert counted["domain"] == 2  # no text names them: nothing kept


def test_a_domain_check_that_refuses_is_not_kept(counted: Counter[str]) -> None:
    bad = dict(U1="sqrt(u - 1) + 2", U2="sin(u)", V1="cos(v)", V2="sin(v)", u_range=(0, 2), v_range=(-1, 1))
    for _ in range(2):
        with pytest.raises(ExpressionError, match=r"piece 0 U1: expected real finite values .* got nan at u=0\.0"):
            gs.GoursatSurface(**bad)
    assert counted["domain"] == 2


def test_real_samples_check_the_imaginary_part_of_complex_values() -> None:
    shape = (3,)
    real, bad = domain._real_samples(np.array([1.0, 2.0, 3.0]), shape)
    assert bad is None and real.dtype == np.float64
    real, bad = domain._real_samples(2, shape)  # a constant expression lambdifies to a number
    assert bad is None and real.tolist() == [2.0, 2.0, 2.0]
    _, bad = domain._real_samples(np.array([1.0, 2.0 + 1e-3j, 3.0]), shape)
    assert bad == (1, 2.0 + 1e-3j)
    _, bad = domain._real_samples(np.array([1.0, np.inf, np.nan]), shape)
    assert bad == (1, np.inf)
    _, bad = domain._real_samples(np.array([1, 1j, 2], dtype=object), shape)
    assert bad == (1, 1j)

"""Mixed bad inputs on every public numeric function: a NaN-free result or a GoursatError, never anything else.

The calls come from :mod:`bad_input_fuzz` (seeded); a failure prints the counts
and the first offending calls with their exception or value.
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_fuzz import MUST_FAIL, Call, Fuzzer, classify

from goursat_sym.errors import DomainError


@pytest.fixture(scope="module")
def fuzzer() -> Fuzzer:
    return Fuzzer.default()


def _check(fz: Fuzzer, n: int, seed: int) -> None:
    rep = fz.run(n, seed=seed)
    assert not rep.bad, rep.summary()
    # the draw reaches both sides: typed refusals and computed (finite) results
    assert rep.counts["typed"] > n // 4 and rep.counts["ok"] > n // 20, rep.summary()


def test_fuzz_fast(fuzzer: Fuzzer) -> None:
    _check(fuzzer, 300, seed=0)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_fuzz_slow(fuzzer: Fuzzer, seed: int) -> None:
    _check(fuzzer, 3000, seed=seed)


def test_classify_flags_what_it_must() -> None:
    """The classifier itself: untyped exceptions, NaN, undocumented inf and silently accepted values are bugs."""

    def boom() -> None:
        raise ValueError("x")

    assert classify(Call("c", boom, "m"))[0] == "untyped:ValueError"
    assert classify(Call("c", lambda: np.array([1.0, np.nan]), "m"))[0] == "nan"
    assert classify(Call("c", lambda: {"a": (1.0, np.inf)}, "m", h=0.5, h_max=1.0))[0] == "bad-inf"
    assert classify(Call("c", lambda: np.inf, "m", h=1.0, h_max=1.0))[0] == "inf"
    assert classify(Call("c", lambda: np.inf, "actuation_force", h=0, h_max=1.0))[0] == "inf"
    assert classify(Call("c", lambda: 1.0, "m", must_fail=("u=complex",)))[0] == "accepted-bad"
    assert classify(Call("c", lambda: (_ for _ in ()).throw(DomainError("u")), "m"))[0] == "typed:DomainError"
    assert {"complex", "str", "None", "bool", "nan"} <= MUST_FAIL

"""The typing memo of built-in scalar operations: the same types and signatures as Numba alone, and only those calls."""

from __future__ import annotations

import math
import operator

import numba
import numpy as np
import pytest
from numba.core import types
from numba.core.registry import cpu_target
from numba.core.types import functions

from goursat_sym.runtime import jitcache, typing_memo

SOURCE = """
def kernel(x, y, n):
    a = x * y + 2.0 * x - y / 3.0
    b = math.sqrt(abs(a)) + math.cos(x) * math.sin(y)
    c = 0
    for i in range(n):
        c += i * 2
    if a > b or (x < 0.0 and not y >= 1.0):
        b = -b
    return max(a, b) ** 2 + c, x >= y
"""


def _compiled() -> tuple[numba.core.dispatcher.Dispatcher, dict[str, str], list[str]]:
    """A new dispatcher of SOURCE (a new function object each time), compiled; its typemap and call types."""
    ns: dict[str, object] = {"math": math}
    exec(SOURCE, ns)  # the test's own source
    disp = numba.njit(ns["kernel"])
    disp(1.5, 0.25, 4)
    cres = next(iter(disp.overloads.values()))
    typemap = {k: str(v) for k, v in cres.type_annotation.typemap.items()}
    calltypes = sorted(f"{e}: {s}" for e, s in cres.type_annotation.calltypes.items())
    return disp, typemap, calltypes


def test_types_and_call_signatures_are_numbas_own(monkeypatch: pytest.MonkeyPatch) -> None:
    """The same function compiled with Numba's typing alone and through the memo: equal typemaps, call types, values."""
    jitcache.install()
    assert typing_memo.installed()
    with monkeypatch.context() as m:
        m.setattr(functions.BaseFunction, "get_call_type", typing_memo._ORIGINAL)
        plain, plain_types, plain_calls = _compiled()
    monkeypatch.setattr(typing_memo, "_MEMO", {})  # an empty memo: this compile fills it
    memo, memo_types, memo_calls = _compiled()
    kept = dict(typing_memo._MEMO)
    assert any(f.typing_key is operator.mul and a == (types.float64, types.float64) for f, _, a in kept)
    original, asked = typing_memo._ORIGINAL, []

    def numba_typing(fnty, context, args, kws):
        if typing_memo._memoisable(fnty, tuple(args), kws):
            asked.append(args)
        return original(fnty, context, args, kws)

    monkeypatch.setattr(typing_memo, "_ORIGINAL", numba_typing)
    _, again_types, again_calls = _compiled()  # every scalar call is answered by the memo
    assert asked == [] and typing_memo._MEMO == kept
    assert plain_types == memo_types == again_types
    assert plain_calls == memo_calls == again_calls and len(plain_calls) > 10
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-2, 2, (20, 2)):
        assert plain(x, y, 5) == memo(x, y, 5)


def test_only_builtin_calls_of_plain_scalars_are_kept() -> None:
    ctx = cpu_target.typing_context
    ctx.refresh()
    mul, sqrt = ctx.resolve_value_type(operator.mul), ctx.resolve_value_type(math.sqrt)
    f8, i8 = types.float64, types.int64
    assert typing_memo._memoisable(mul, (f8, f8), {})
    assert typing_memo._memoisable(mul, (i8, f8), {})
    assert typing_memo._memoisable(sqrt, (f8,), {})
    assert not typing_memo._memoisable(mul, (f8, types.IntegerLiteral(2)), {})  # a literal: Numba may prefer it
    assert not typing_memo._memoisable(mul, (types.float64[:], f8), {})  # an array
    assert not typing_memo._memoisable(sqrt, (f8,), {"x": f8})  # keywords
    assert not typing_memo._memoisable(ctx.resolve_value_type(np.sqrt), (f8,), {})  # a NumPy function


def test_install_is_idempotent() -> None:
    jitcache.install()
    wrapper = functions.BaseFunction.get_call_type
    typing_memo.install()
    jitcache.install()
    assert functions.BaseFunction.get_call_type is wrapper is typing_memo._get_call_type

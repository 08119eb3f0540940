"""runtime.vecmath: the vectorisable sin/cos, against mpmath (the guarantee) and libm; its asm is packed."""

from __future__ import annotations

import functools
import math
import re
from fractions import Fraction

import mpmath
import numba
import numpy as np
import pytest

from goursat_sym.runtime import vecmath
from goursat_sym.runtime.vecmath import XMAX, cos, needs_libm, sin, sincos

#: Largest quadrant index n = round(x 2/pi) of the fast path.
N_MAX = 2**20 - 1


@numba.njit(error_model="numpy")
def _sincos_array(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = np.empty_like(x)
    c = np.empty_like(x)
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])
    return s, c


@numba.njit(error_model="numpy")
def _sin_cos_array(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = np.empty_like(x)
    c = np.empty_like(x)
    for i in range(x.shape[0]):
        s[i] = sin(x[i])
        c[i] = cos(x[i])
    return s, c


@numba.njit(error_model="numpy")
def _libm_array(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = np.empty_like(x)
    c = np.empty_like(x)
    for i in range(x.shape[0]):
        s[i] = math.sin(x[i])
        c[i] = math.cos(x[i])
    return s, c


@numba.njit(error_model="numpy")
def _any_needs_libm(x: np.ndarray) -> bool:
    flag = False
    for i in range(x.shape[0]):
        flag |= needs_libm(x[i])
    return flag


@numba.njit(error_model="numpy")
def _sum_sin_flagged(x: np.ndarray, out: np.ndarray) -> bool:
    """The kernels' pattern: evaluate and OR the flag in the same loop."""
    flag = False
    for i in range(x.shape[0]):
        s, c = sincos(x[i])
        out[i] = s * c
        flag |= needs_libm(x[i])
    return flag


# --- hard arguments (computed here with integers and mpmath, independently of the code under test) ---

_PREC = 128


@functools.cache
def _pio2_scaled() -> int:
    """floor(pi/2 * 2**_PREC)."""
    with mpmath.workprec(_PREC + 64):
        return int(mpmath.floor(mpmath.pi / 2 * 2**_PREC))


def _nearest_multiples(n_max: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For n = 1..n_max: n, the double x nearest n pi/2, and |x - n pi/2| (to n 2**-128), in integers."""
    pio2 = _pio2_scaled()
    xs, ds = [], []
    n_lo, e = 1, 0  # e = floor(log2(n pi/2)) on the binade n_lo..n_hi, where ulp(x) = 2**(e - 52)
    while n_lo <= n_max:
        n_hi = min(n_max, ((1 << (_PREC + e + 1)) - 1) // pio2)
        shift = _PREC - 52 + e
        half, mask = 1 << (shift - 1), (1 << shift) - 1
        v = [n * pio2 + half for n in range(n_lo, n_hi + 1)]
        xs.append(np.ldexp(np.array([vi >> shift for vi in v], dtype=np.float64), e - 52))
        ds.append(np.array([float((vi & mask) - half) for vi in v]))
        n_lo, e = n_hi + 1, e + 1
    return np.arange(1.0, n_max + 1), np.concatenate(xs), np.ldexp(np.abs(np.concatenate(ds)), -_PREC)


def _hard_arguments() -> np.ndarray:
    """Doubles nearest n pi/2 (smallest reduced arguments), quadrant boundaries, tiny x, XMAX."""
    n, x, d = _nearest_multiples(int(XMAX * 2 / math.pi))
    rng = np.random.default_rng(14)
    picks = [x[np.argsort(d)[:300]], x[np.argsort(d / n)[:300]], x[:400], rng.choice(x, 400, replace=False)]
    near_n_pio2 = np.concatenate(picks)
    with mpmath.workprec(200):  # doubles nearest (2k+1) pi/4: |y| ~ pi/4, where the quadrant switches
        ks = np.concatenate([np.arange(0, 200), rng.integers(0, N_MAX, 200)])
        near_pio4 = np.array([float((2 * int(k) + 1) * mpmath.pi / 4) for k in ks])
    tiny = np.array([5e-324, 2.2250738585072014e-308, 1e-300, 1e-20, 1e-8, 1.4901161193847656e-08, 1e-5])
    limit = np.array([XMAX, np.nextafter(XMAX, 0.0), 0.5 * XMAX])
    base = np.concatenate([near_n_pio2, near_pio4, tiny, limit])
    neighbours = np.concatenate([base, np.nextafter(base, np.inf), np.nextafter(base, -np.inf)])
    rand = np.concatenate([rng.uniform(-10, 10, 400), np.exp(rng.uniform(-20, math.log(XMAX), 400))])
    out = np.concatenate([neighbours, rand])
    out = out[np.abs(out) <= XMAX]
    return np.concatenate([out, -out, [0.0, -0.0]])


def _ulp_errors(x: np.ndarray, y: np.ndarray, func) -> np.ndarray:
    """|y - true| / spacing(|true|), true = func(x) at mp.dps = 40."""
    out = np.empty(x.shape[0])
    with mpmath.workdps(40):
        for i, (xi, yi) in enumerate(zip(x.tolist(), y.tolist())):
            true = func(mpmath.mpf(xi))
            spacing = np.spacing(abs(float(true)))
            out[i] = float(abs(mpmath.mpf(yi) - true) / mpmath.mpf(float(spacing)))
    return out


def test_hard_arguments_reach_the_smallest_reduced_arguments() -> None:
    """The scan finds the known extreme (29 pi/2 - 45.553093477052 = 2**-60.49) and covers n up to XMAX 2/pi."""
    n, x, d = _nearest_multiples(64)
    assert x[28] == 45.553093477052 and math.log2(d[28]) == pytest.approx(-60.487, abs=1e-3)
    assert int(XMAX * 2 / math.pi) == N_MAX


def test_within_one_ulp_of_mpmath_on_hard_arguments() -> None:
    x = _hard_arguments()
    assert x.size > 3000
    s, c = _sincos_array(x)
    es = _ulp_errors(x, s, mpmath.sin)
    ec = _ulp_errors(x, c, mpmath.cos)
    worst = {"sin": (es.max(), x[es.argmax()]), "cos": (ec.max(), x[ec.argmax()])}
    assert es.max() <= 1.0 and ec.max() <= 1.0, worst


def test_zero_tiny_and_signed_zero_are_exact() -> None:
    for x in (0.0, -0.0, 5e-324, -5e-324, 1e-300, -1e-300, 1e-20):
        s, c = sincos(x)
        assert s == x and math.copysign(1.0, s) == math.copysign(1.0, x) and c == 1.0
    assert math.copysign(1.0, sin(-0.0)) == -1.0 and cos(-0.0) == 1.0
    s, c = sincos(1e-8)  # sin(1e-8) = 1e-8 - 1.7e-25: rounds to 1e-8; cos = 1 - 5e-17: rounds to 1
    assert (s, c) == (1e-8, 1.0)


def test_sin_cos_equal_sincos() -> None:
    x = np.random.default_rng(1).uniform(-100.0, 100.0, 10_000)
    for a, b in zip(_sincos_array(x), _sin_cos_array(x)):
        np.testing.assert_array_equal(a, b)


def test_reduction_constants_meet_the_exactness_premises() -> None:
    """pi/2 = P1 + P2 + P3 + P3T to 2**-150; n P_k is exact for |n| <= N_MAX (significand bits + 20 <= 52)."""
    parts = [vecmath._P1, vecmath._P2, vecmath._P3, vecmath._P3T]
    with mpmath.workprec(400):
        assert abs(sum(mpmath.mpf(p) for p in parts) - mpmath.pi / 2) < mpmath.mpf(2) ** -150
    for p in parts[:3]:
        mantissa = Fraction(p).numerator  # odd: its bit length is the significand's
        assert mantissa % 2 == 1 and mantissa.bit_length() + N_MAX.bit_length() <= 52, p
    assert vecmath._INV_PIO2 == float(2 / mpmath.pi)
    assert float((XMAX * vecmath._INV_PIO2 + vecmath._SHIFT) - vecmath._SHIFT) == N_MAX


def test_needs_libm_flags_exactly_the_out_of_range_arguments() -> None:
    for x in (0.0, -0.0, 1.0, XMAX, -XMAX, np.nextafter(XMAX, 0.0), 5e-324):
        assert needs_libm(x) is False, x
    for x in (np.nextafter(XMAX, np.inf), -np.nextafter(XMAX, np.inf), 1e7, 1e300, math.inf, -math.inf, math.nan):
        assert needs_libm(x) is True, x
    ok = np.linspace(-XMAX, XMAX, 1001)
    assert not _any_needs_libm(ok)
    for bad in (math.nan, math.inf, -2.0 * XMAX):
        assert _any_needs_libm(np.concatenate([ok, [bad], ok]))


def test_out_of_range_gives_nan_not_a_wrong_number() -> None:
    x = np.array([np.nextafter(XMAX, np.inf), 2e6, -1e15, 1e300, math.inf, -math.inf, math.nan])
    s, c = _sincos_array(x)
    assert np.isnan(s).all() and np.isnan(c).all()
    out = np.empty(3)
    assert _sum_sin_flagged(np.array([0.5, 1e7, 0.25]), out)
    assert np.isnan(out[1]) and out[0] == pytest.approx(math.sin(0.5) * math.cos(0.5), rel=1e-15)


def test_pythagoras_and_symmetry() -> None:
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.uniform(-10, 10, 50_000), np.exp(rng.uniform(-30, math.log(XMAX), 50_000))])
    x *= rng.choice([-1.0, 1.0], x.size)
    s, c = _sincos_array(x)
    sl, cl = s.astype(np.longdouble), c.astype(np.longdouble)
    assert np.abs(sl * sl + cl * cl - 1).max() <= 2 * np.spacing(1.0)
    sm, cm = _sincos_array(-x)
    np.testing.assert_array_equal(sm, -s)
    np.testing.assert_array_equal(cm, c)
    assert (np.signbit(sm) != np.signbit(s)).all()  # exact oddness, signed zeros included


def _has_avx2() -> bool:
    import llvmlite.binding as llvm

    return bool(llvm.get_host_cpu_features().get("avx2", False))


@pytest.mark.parametrize("kernel", [_sincos_array, _any_needs_libm, _sum_sin_flagged], ids=lambda f: f.__name__)
def test_loops_vectorise_without_branches_or_libm(kernel) -> None:
    if not _has_avx2():
        pytest.skip("the host CPU has no AVX2: no 256-bit packed doubles to look for")
    x = np.linspace(0.0, 1.0, 64)
    args = (x, np.empty_like(x)) if kernel is _sum_sin_flagged else (x,)
    kernel(*args)
    sig = kernel.signatures[0]
    asm, ir = kernel.inspect_asm(sig), kernel.inspect_llvm(sig)
    packed = re.findall(r"\bv(?:mul|add|sub|cmp\w*)pd\s+[^\n]*%[yz]mm", asm)
    assert len(packed) >= (4 if kernel is _any_needs_libm else 30), asm[-3000:]
    assert re.search(r"<(4|8) x double>", ir)
    assert not re.search(r"@(llvm\.)?(sin|cos)(\.f64)?\(", ir)  # no scalar libm call left


@pytest.mark.slow
def test_within_two_ulp_of_libm_on_ten_million_points() -> None:
    """libm is not exact (the mpmath test is the guarantee): <= 2 ulp of libm's value, mostly 0."""
    rng = np.random.default_rng(3)
    half = 5_000_000
    x = np.concatenate(
        [
            rng.uniform(-10, 10, half),
            np.exp(rng.uniform(math.log(1e-8), math.log(XMAX), half)) * rng.choice([-1.0, 1.0], half),
        ]
    )
    x[-1] = XMAX
    s, c = _sincos_array(x)
    ls, lc = _libm_array(x)
    hist = {}
    for name, y, ref in (("sin", s, ls), ("cos", c, lc)):
        ulps = np.abs(y - ref) / np.spacing(np.abs(ref))
        hist[name] = [
            int((ulps == 0).sum()),
            int(((ulps > 0) & (ulps <= 1)).sum()),
            int(((ulps > 1) & (ulps <= 2)).sum()),
            int((ulps > 2).sum()),
        ]
        assert ulps.max() <= 2.0, (name, ulps.max(), x[ulps.argmax()])
    print("ulp histogram vs libm [0, (0, 1], (1, 2], > 2]:", hist)

"""Drivers run by the interpreter (runtime/interpreted.py): the compiled drivers' values, and only small cold calls.

The twin of a driver runs its operations in the same order on IEEE doubles; on every pointwise
family of a three-piece banana with a fold and of a user surface with U3, at random points of every
piece, junctions and folds from both sides, the twin's values agree with the compiled driver's to
4 units in the last place (both call the same C library; the compiled code has no ``fastmath``).
The policy: a cold driver answers small calls without compiling, a large call or a spent budget
compiles, an arithmetic error or a non-finite value reruns the compiled driver, and
``GOURSAT_SYM_INTERPRET=0`` or machine code saved in the cache keeps the compiled path.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.kernelspec import FAMILIES
from goursat_sym.runtime import interpreted, jitcache
from goursat_sym.runtime.locate import locator

POINTWISE = ["profile", "theta", "meridian", "curvature", "forms", "normal", "curvature_rest", "forms_rest"]
SLOW_FAMILIES = ["normal_rest", "bending", "normal_delta", "fold", "bending_dh", "normal_dh", "theta_dh", "meridian_dh"]


def _inputs(s: gs.GoursatSurface, rng: np.random.Generator, n: int = 64) -> dict[str, np.ndarray]:
    cs = s.compiled
    (a, b), (c, d) = cs.u_range, cs.v_range
    lines = np.array([*cs.junctions, *s.folds], dtype=float)
    u = np.concatenate([rng.uniform(a, b, n), lines, np.nextafter(lines, -np.inf), [a, b]])
    m = u.size
    return {
        "u": u,
        "v": np.concatenate([rng.uniform(c, d, m - 2), [c, d]]),
        "h": rng.uniform(0.0, cs.h_max, m) * np.where(np.arange(m) % 7 == 0, 1e-12, 1.0),
    }


def _call(s: gs.GoursatSurface, family: str, x: dict[str, np.ndarray], fn) -> np.ndarray:
    """``fn`` (the compiled driver or its twin) on the points x, the pieces and signs located by the driver."""
    cs = s.compiled
    fam = FAMILIES[family]
    args = [x[a] if a in x else np.zeros(1) for a in fam.args]  # eps / tau: read from the locator
    pre, loc = [], ()
    if fam.axis != "v":
        pre = [cs.piece_index(x["u"]).astype(np.int64)]
        loc = (np.empty(0), np.empty(0, dtype=np.int64))
        if fam.axis == "uv":
            signs = cs.structure.tau if family.endswith("_rest") else cs.structure.eps
            loc = locator(cs.junctions, cs.structure.breaks, signs)
    out = np.full((len(cs.kernels.outputs(family)), x["u"].size), np.nan)
    params = np.ascontiguousarray(cs.param_values, dtype=np.float64)
    fn(*pre, *args, params, out, 0, out.shape[1], *loc)
    return out


def _agree(s: gs.GoursatSurface, family: str) -> None:
    driver = s.compiled.kernels.driver(family, exact=FAMILIES[family].vectorised)
    x = _inputs(s, np.random.default_rng(7))
    if family.endswith("_rest"):
        x["h"] = np.zeros(1)
    want = _call(s, family, x, driver)
    with np.errstate(all="ignore"):
        got = _call(s, family, x, interpreted.twin(driver))
    finite = np.isfinite(want)
    assert finite.mean() > 0.9, f"{family}: the points should mostly be regular"
    np.testing.assert_array_max_ulp(got[finite], want[finite], maxulp=4)


@pytest.mark.parametrize("family", [*POINTWISE, *(pytest.param(f, marks=pytest.mark.slow) for f in SLOW_FAMILIES)])
def test_the_twin_computes_the_compiled_drivers_values(banana: gs.GoursatSurface, family: str) -> None:
    _agree(banana, family)


@pytest.mark.parametrize("family", ["theta", "curvature", pytest.param("fold", marks=pytest.mark.slow)])
def test_the_twin_of_a_user_surface_with_u3(fold_u3: gs.GoursatSurface, family: str) -> None:
    _agree(fold_u3, family)


# --------------------------------------------------------------------------- the policy, on a driver of our own


def _reciprocal(x, out, lo, hi):  # a driver's contract: write out[:, lo:hi], return a status
    for i in range(lo, hi):
        out[0, i] = 1.0 / x[i]
    return 0


def _fresh() -> numba.core.dispatcher.Dispatcher:
    """A new dispatcher (never compiled, no cache) of the same function."""
    return numba.njit(error_model="numpy")(_reciprocal)  # as the generated drivers are compiled


@pytest.fixture(autouse=True)
def _enabled(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("GOURSAT_SYM_INTERPRET", raising=False)


def test_a_small_cold_call_is_answered_without_compiling() -> None:
    fn, x = _fresh(), np.array([2.0, 4.0, -0.5])
    out = np.empty((1, 3))
    assert interpreted.run(fn, "reciprocal", 3, (x, out, 0, 3), out, 0, 3) == 0
    assert out[0].tolist() == [0.5, 0.25, -2.0]
    assert not fn.signatures  # nothing compiled
    assert interpreted.BUDGET.spent(fn) == 3 * (1000 + interpreted.POINT_OPS)  # no OPS table: 1000 per point


def test_a_large_call_compiles() -> None:
    fn = _fresh()
    n = interpreted.CALL_OPS // (1000 + interpreted.POINT_OPS) + 1
    x, out = np.full(n, 4.0), np.empty((1, n))
    interpreted.run(fn, "reciprocal", n, (x, out, 0, n), out, 0, n)
    assert fn.signatures and (out == 0.25).all() and interpreted.BUDGET.spent(fn) == 0


def test_the_budget_is_spent_then_the_driver_compiles(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(interpreted, "BUDGET_OPS", 5 * (1000 + interpreted.POINT_OPS))
    fn, x, out = _fresh(), np.array([8.0]), np.empty((1, 1))
    for k in range(8):
        out[0, 0] = 0.0
        interpreted.run(fn, "reciprocal", 1, (x, out, 0, 1), out, 0, 1)
        assert out[0, 0] == 0.125
        assert bool(fn.signatures) == (k >= 5), k  # five interpreted calls, then compiled
    assert interpreted.BUDGET.spent(fn) <= interpreted.BUDGET_OPS


@pytest.mark.parametrize("x", [0.0, 1e-320], ids=["division by zero", "overflow to inf"])
def test_a_non_finite_result_is_the_compiled_drivers(x: float) -> None:
    fn, out = _fresh(), np.zeros((1, 2))
    interpreted.run(fn, "reciprocal", 2, (np.array([1.0, x]), out, 0, 2), out, 0, 2)
    assert fn.signatures  # the twin raised (1 / 0) or wrote inf (1 / 1e-320): the compiled driver ran
    assert out[0, 0] == 1.0 and out[0, 1] == np.inf


def test_switched_off_every_call_compiles(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GOURSAT_SYM_INTERPRET", "0")
    fn, out = _fresh(), np.empty((1, 1))
    interpreted.run(fn, "reciprocal", 1, (np.array([2.0]), out, 0, 1), out, 0, 1)
    assert fn.signatures and out[0, 0] == 0.5


def test_saved_machine_code_is_loaded_not_interpreted(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(interpreted, "has_saved", lambda d: True)
    fn, out = _fresh(), np.empty((1, 1))
    interpreted.run(fn, "reciprocal", 1, (np.array([2.0]), out, 0, 1), out, 0, 1)
    assert fn.signatures and out[0, 0] == 0.5


def test_has_saved_reads_numbas_index(fold_u3: gs.GoursatSurface) -> None:
    profile = fold_u3.compiled.kernels.driver("profile")
    _call(fold_u3, "profile", {"u": np.array([0.5])}, profile)
    assert jitcache.has_saved(profile)  # compiled with cache=True: its index is in the kernel cache
    assert not jitcache.has_saved(_fresh())  # no cache
    assert not jitcache.has_saved(len)  # not a dispatcher


def test_a_plain_function_is_called_as_it_is() -> None:
    calls = []

    def driver(x, out, lo, hi):
        calls.append(hi - lo)
        out[0, lo:hi] = x[lo:hi]
        return 0

    out = np.empty((1, 2))
    assert interpreted.run(driver, "reciprocal", 2, (np.array([1.0, 2.0]), out, 0, 2), out, 0, 2) == 0
    assert calls == [2] and out[0].tolist() == [1.0, 2.0]


def test_a_cold_surface_answers_small_calls_and_compiles_for_large_ones(
    tmp_path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A new surface in an empty cache: its closed-form profile by the interpreter, then compiled for 10^4 points.

    Only the compiling call opens a progress stage (a timer thread: more than an interpreted call costs).
    """
    import goursat_sym.runtime.kernels as kernels_module

    stages: list[str] = []
    real_stage = kernels_module.stage
    monkeypatch.setattr(kernels_module, "stage", lambda what: stages.append(what) or real_stage(what))
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    c = 2.0 + float(np.random.default_rng().integers(1, 10**6)) / 2**20  # a module no run has compiled
    s = gs.GoursatSurface(
        U1=f"{c!r} + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1)
    )
    k = s.compiled.kernels
    u = np.array([0.25, 1.5])
    got = k("profile", s.compiled.param_values, u, pid=np.zeros(2, dtype=np.int64))
    np.testing.assert_allclose(got[:, :2], np.stack([c + np.cos(u), np.sin(u)], axis=1), rtol=1e-15)
    assert not k.driver("profile").signatures and interpreted.BUDGET.spent(k.driver("profile")) > 0
    at = k.at_point("profile", s.compiled.param_values, pid=0)  # a root finder's evaluations
    assert [at(x)[0] for x in u] == got[:, 0].tolist() and not k.driver("profile").signatures
    assert not [w for w in stages if "profile" in w]
    big = np.linspace(0.0, 2.0, 20_000)
    got = k("profile", s.compiled.param_values, big, pid=np.zeros(big.size, dtype=np.int64))
    np.testing.assert_allclose(got[:, 0], c + np.cos(big), rtol=1e-15)
    assert k.driver("profile").signatures and len([w for w in stages if "profile" in w]) == 1

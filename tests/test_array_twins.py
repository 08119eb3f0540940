"""Array twins of the grid drivers (codegen/arrays.py, interpreted.run_arrays): the drivers' values, bit for bit.

An array twin computes a grid driver's statements on NumPy arrays (u nodes along axis 0, v nodes
along axis 1), with the C library's transcendental functions and the vectorised sin/cos ported
operation for operation, so on one machine it writes what the driver writes.  The reference here is
the driver's own Python function run node by node (:func:`interpreted.twin`: the compiled driver's
operations, the same C library), on every grid family of the banana, of the shared jet kernels and
of user surfaces with a fold, U3 != 0 and transcendental V and parameters.  The policy: a cold driver
answers through its twin, a spent budget, a non-finite value, an arithmetic error,
``GOURSAT_SYM_INTERPRET=0`` or :func:`interpreted.compiled_calls` run the compiled driver.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numba
import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import RestShapeWarning
from goursat_sym.kernelspec import GRID_FAMILIES
from goursat_sym.model.loading import jet_kernels_module
from goursat_sym.runtime import interpreted
from goursat_sym.runtime.jet_chain import _contract_arrays, _contract_grid
from goursat_sym.runtime.vecmath import XMAX, sincos, sincos_arrays

#: Transcendental V and parameters (libm on the v arrays), a general power (pow), U3 != 0, a fold.
WILD = dict(
    U1="a + cos(u)",
    U2="sin(u)",
    U3="0.2*u",
    V1="exp(v/3)*cos(v)",
    V2="2*sin(v) + v**3/7",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.1,),
    params={"a": 2.5},
)


#: The grammar's other functions: tanh, atan, Max (a step in its derivative), cbrt (a general power),
#: asinh and Abs (sign in its derivative: np.where and copysign in the twin).
GRAMMAR = dict(
    U1="2 + cos(u) + 0.1*tanh(u) + 0.01*Max(u, 1)",
    U2="sin(u) + 0.05*atan(u)",
    U3="0.1*cbrt(u + 1)",
    V1="cos(v)*exp(-v**2/9)",
    V2="2*sin(v) + 0.1*asinh(v) + 0.01*Abs(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.1,),
)


@pytest.fixture(autouse=True)
def _enabled(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("GOURSAT_SYM_INTERPRET", raising=False)


@pytest.fixture(scope="module")
def wild() -> gs.GoursatSurface:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RestShapeWarning)
        return gs.GoursatSurface(**WILD)


def _bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64).view(np.int64)


def _grid_inputs(s: gs.GoursatSurface, nu: int = 7, nv: int = 5) -> tuple[np.ndarray, ...]:
    cs = s.compiled
    (a, b), (c, d) = cs.u_range, cs.v_range
    u = np.linspace(a + 0.01, b - 0.01, nu)
    v = np.linspace(c + 0.02, d - 0.02, nv)
    pid = cs.piece_index(u).astype(np.int64)
    k = np.searchsorted(cs.structure.breaks, u, side="right") - 1
    eps = np.asarray(cs.structure.eps, dtype=float)[np.clip(k, 0, len(cs.structure.eps) - 1)]
    return pid, u, v, eps


def _module_grid_families(s: gs.GoursatSurface) -> list[str]:
    k = s.compiled.kernels
    return [f for f in GRID_FAMILIES if f in k.families and not k._chains(f)]


def _compare_module(s: gs.GoursatSurface, family: str, h: float) -> None:
    cs = s.compiled
    k = cs.kernels
    driver = k._driver(family, "_grid")
    twin = getattr(k.module, family + "_grid_np")
    pid, u, v, eps = _grid_inputs(s)
    params = np.ascontiguousarray(cs.param_values, dtype=np.float64)
    n_out = len(k.outputs(family))
    want = np.full((n_out, u.size * v.size), np.nan)
    got = np.full_like(want, -1.0)
    with np.errstate(all="ignore"):
        status = interpreted.twin(driver)(pid, u, v, h, eps, params, want, 0, u.size)
        assert twin(pid, u, v, h, eps, params, got.reshape(n_out, u.size, v.size)) == 0
    assert not status & 1, "the arguments are in the vectorised sin/cos range"
    assert np.isfinite(want).all()
    assert (_bits(got) == _bits(want)).all(), f"{family}: {np.abs(got - want).max()}"


@pytest.mark.parametrize("family", ["bending", "bending_dh", "bending_dp", "koiter_dp"])
def test_the_banana_grid_twins_are_the_drivers_bit_for_bit(banana: gs.GoursatSurface, family: str) -> None:
    _compare_module(banana, family, 0.2)


@pytest.mark.parametrize("h", [0.0, 0.3])
def test_a_user_surfaces_grid_twin_is_its_driver_bit_for_bit(wild: gs.GoursatSurface, h: float) -> None:
    assert "bending" in _module_grid_families(wild)
    _compare_module(wild, "bending", h)


def test_the_grammars_functions_have_twins_with_the_drivers_bits() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RestShapeWarning)
        s = gs.GoursatSurface(**GRAMMAR)
    _compare_module(s, "bending", 0.3)
    source = Path(s.compiled.kernels.module.bending_grid_np.__code__.co_filename).read_text()
    assert all(f in source for f in ("np.where", "libm.pow", "libm.tanh", "libm.atan", "np.copysign"))


@pytest.mark.parametrize("family", [f for f in GRID_FAMILIES if f.endswith(("_dp", "_dh"))])
@pytest.mark.parametrize("tag", ["z", "g"])
def test_the_shared_grid_twins_are_the_drivers_bit_for_bit(family: str, tag: str) -> None:
    mod = jet_kernels_module()
    if not hasattr(mod, f"{family}_grid_{tag}"):
        pytest.skip(f"{family} has no shared grid driver")
    jets = mod.JETS[family]
    n_u = sum(j.startswith("U") for j in jets)
    rng = np.random.default_rng(3)
    nu, nv = 6, 5
    uj = 0.5 + rng.random((n_u, nu))
    vj = 0.5 + rng.random((len(jets) - n_u, nv))
    eps = np.where(np.arange(nu) % 2 == 0, 1.0, -1.0)
    rows = np.array([0, 2, 3, 5])
    want = np.full((int(mod.COLUMNS[family]), nu * nv), np.nan)
    got = want.copy()
    with np.errstate(all="ignore"):
        interpreted.twin(getattr(mod, f"{family}_grid_{tag}"))(rows, uj, vj, eps, 0.25, want)
        getattr(mod, f"{family}_grid_{tag}_np")(rows, uj, vj, eps, 0.25, got.reshape(got.shape[0], nu, nv))
    written = want.reshape(want.shape[0], nu, nv)[:, rows]
    assert np.isfinite(written).all()
    assert np.isnan(got.reshape(got.shape[0], nu, nv)[:, [1, 4]]).all()  # rows not asked for are not written
    assert (_bits(got) == _bits(want)).all()


def test_the_contraction_on_arrays_is_the_compiled_loops() -> None:
    """The same sums in the same order; a zero sensitivity leaves out an infinite partial."""
    rng = np.random.default_rng(5)
    n_p, n_out, nl, nu, nv = 3, 2, 5, 4, 3
    d = rng.standard_normal((n_out * nl, nu * nv))
    d[1, :] = np.inf  # a partial that is infinite where its sensitivity is 0
    su = rng.standard_normal((n_p, 3, nu))
    sv = rng.standard_normal((n_p, 2, nv))
    su[:, 1] = 0.0
    su[0, 2, 1] = 0.0
    args = (d, su, sv, np.array([0, 1, 2]), np.array([3, 4]), nl, n_out, nv)
    want, got = np.empty((n_p * n_out, nu * nv)), np.empty((n_p * n_out, nu * nv))
    interpreted.twin(_contract_grid)(*args, want)
    _contract_arrays(*args, got)
    assert np.isfinite(want).all() and (got == want).all()


def test_sincos_on_arrays_is_the_scalar_sincos_bit_for_bit() -> None:
    x = np.concatenate([np.linspace(-50.0, 50.0, 1001), [0.0, -0.0, 1e-300, XMAX, -XMAX, 413441.44719405076]])
    s, c = sincos_arrays(x)
    want = np.array([interpreted.twin(sincos)(float(t)) for t in x])
    assert (_bits(s) == _bits(want[:, 0])).all() and (_bits(c) == _bits(want[:, 1])).all()
    s, c = sincos_arrays(np.array([2 * XMAX, np.inf, np.nan]))
    assert np.isnan(s).all() and np.isnan(c).all()  # out of range: NaN, and the caller computes compiled


# --------------------------------------------------------------------------- the policy


def _fresh() -> numba.core.dispatcher.Dispatcher:
    return numba.njit(error_model="numpy")(lambda out: 0)  # never compiled, no cache


def _fill(value: float, out: np.ndarray):
    def block(lo: int, hi: int) -> None:
        out[lo:hi] = value

    return block


def test_a_cold_driver_is_answered_by_its_twin_in_blocks() -> None:
    fn, out, seen = _fresh(), np.zeros((10, 4096)), []

    def block(lo: int, hi: int) -> None:
        seen.append((lo, hi))
        out[lo:hi] = 2.0

    assert interpreted.run_arrays(fn, 7, 10, 4096, block, lambda: out)
    assert seen == [(0, 2), (2, 4), (4, 6), (6, 8), (8, 10)]  # ARRAY_BLOCK = 8192 nodes per block
    assert (out == 2.0).all() and not fn.signatures
    assert interpreted.ARRAY_BUDGET.spent(fn) == 7 * (10 * 4096 + 5 * interpreted.ARRAY_CALL_NODES)


def test_the_array_budget_is_spent_then_the_caller_compiles(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(interpreted, "ARRAY_BUDGET_OPS", 3 * (100 + interpreted.ARRAY_CALL_NODES))
    fn, out = _fresh(), np.zeros((1, 100))
    taken = [interpreted.run_arrays(fn, 1, 1, 100, _fill(1.0, out), lambda: out) for _ in range(5)]
    assert taken == [True, True, True, False, False]


@pytest.mark.parametrize("value", [np.inf, np.nan])
def test_a_non_finite_value_is_left_to_the_compiled_driver(value: float) -> None:
    out = np.zeros((1, 8))
    assert not interpreted.run_arrays(_fresh(), 1, 1, 8, _fill(value, out), lambda: out)


def test_an_arithmetic_error_is_left_to_the_compiled_driver() -> None:
    def block(lo: int, hi: int) -> None:
        raise ValueError("math domain error")  # what libm_arrays.log(0.0) raises

    assert not interpreted.run_arrays(_fresh(), 1, 1, 8, block, lambda: np.zeros(1))


def test_no_twin_saved_code_switched_off_or_warming_compile(monkeypatch: pytest.MonkeyPatch) -> None:
    out = np.zeros((1, 8))
    assert not interpreted.run_arrays(_fresh(), 1, 1, 8, None, lambda: out)  # a module without twins
    with interpreted.compiled_calls():
        assert not interpreted.run_arrays(_fresh(), 1, 1, 8, _fill(1.0, out), lambda: out)
    monkeypatch.setenv("GOURSAT_SYM_INTERPRET", "0")
    assert not interpreted.run_arrays(_fresh(), 1, 1, 8, _fill(1.0, out), lambda: out)
    monkeypatch.delenv("GOURSAT_SYM_INTERPRET")
    monkeypatch.setattr(interpreted, "has_saved", lambda d: True)
    assert not interpreted.run_arrays(_fresh(), 1, 1, 8, _fill(1.0, out), lambda: out)


def test_a_new_surfaces_energy_grid_is_answered_without_compiling(tmp_path: Path, monkeypatch) -> None:
    """Kernels.grid on a surface no process has compiled: its twin's values, no machine code, no progress stage."""
    import goursat_sym.runtime.kernels as kernels_module

    stages: list[str] = []
    monkeypatch.setattr(kernels_module, "stage", lambda what: stages.append(what))
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    c = 2.0 + float(np.random.default_rng().integers(1, 10**6)) / 2**20  # a module no run has compiled
    s = gs.GoursatSurface(
        U1=f"{c!r} + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1)
    )
    cs = s.compiled
    pid, u, v, eps = _grid_inputs(s, 40, 30)
    got = cs.kernels.grid("bending", cs.param_values, pid, u, v, 0.3, eps)
    driver = cs.kernels._driver("bending", "_grid")
    assert not driver.signatures and interpreted.ARRAY_BUDGET.spent(driver) > 0 and not stages
    want = np.empty((got.shape[1], got.shape[0]))
    with np.errstate(all="ignore"):
        interpreted.twin(driver)(pid, u, v, 0.3, eps, np.asarray(cs.param_values, dtype=float), want, 0, u.size)
    assert (_bits(got.T) == _bits(want)).all()


@pytest.mark.slow
def test_a_new_surfaces_first_gradient_compiles_no_grid_driver_and_agrees_with_the_compiled(tmp_path: Path) -> None:
    """From launch, in an empty cache: the first energy and gradient compile no grid driver, and the
    compiled drivers (then forced, :func:`interpreted.compiled_calls`) give the same numbers bit for bit."""
    code = textwrap.dedent(
        """
        import json, warnings
        from numba.core import event
        import goursat_sym as gs
        from goursat_sym.runtime.interpreted import compiled_calls
        compiled = []
        class Listen(event.Listener):
            def on_start(self, ev): compiled.append(ev.data["dispatcher"].py_func.__name__)
            def on_end(self, ev): pass
        event.register("numba:compile", Listen())
        warnings.simplefilter("ignore")
        s = gs.GoursatSurface(U1="2.25 + cos(a*u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
                              u_range=(0, 2), v_range=(-1, 1), params={"a": 1.0})
        e, dh, g = s.total_energy(0.3, grad=True)
        cold = sorted(set(compiled))
        with compiled_calls():
            e2, dh2, g2 = s.total_energy(0.3, grad=True)
        print(json.dumps([cold, sorted(set(compiled)), [e, dh, g["a"]], [e2, dh2, g2["a"]]]))
        """
    )
    env = {**os.environ, "GOURSAT_SYM_CACHE": str(tmp_path)}
    env.pop("GOURSAT_SYM_INTERPRET", None)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    import json

    cold, after, twin_values, compiled_values = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not [n for n in cold if "grid" in n], cold
    assert {"bending_grid", "bending_dp_grid_z"} <= set(after)
    assert twin_values == compiled_values


def test_a_sweeps_tasks_and_warm_up_run_compiled(monkeypatch: pytest.MonkeyPatch) -> None:
    """A sweep is many calls of the same kernels: no twins in its tasks or its warm-up (the next process loads them)."""
    from goursat_sym.app.sweep import executors, warm

    seen: list[bool] = []
    monkeypatch.setattr(executors, "_run_task", lambda payload, task: seen.append(interpreted.enabled()) or [])
    assert interpreted.enabled()
    executors.run_task(None, [])  # type: ignore[arg-type]  # the task runner only
    monkeypatch.setattr(warm, "value_at", lambda *a: seen.append(interpreted.enabled()))
    shell = dict(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94)
    warm.warm_here(gs.family_of("banana"), "total", gs.Options(), [(shell, [(0, None, None)])])
    assert seen == [False, False] and interpreted.enabled()


def test_the_twins_work_is_counted_across_processes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each process adds its twins' work to a tally beside the driver's index; a later one has the rest."""
    fn = _fresh()
    tally = tmp_path / "numba" / "driver.nbi.arrays"  # its folder is made by the first write
    monkeypatch.setattr(interpreted, "tally_path", lambda d, kind: str(tally) if d is fn else None)
    monkeypatch.setattr(interpreted, "ARRAY_BUDGET_OPS", 5 * (100 + interpreted.ARRAY_CALL_NODES))
    first = interpreted.Budget(lambda: (None, interpreted.ARRAY_BUDGET_OPS), tally="arrays")
    assert [first.take(fn, 100 + interpreted.ARRAY_CALL_NODES) for _ in range(3)] == [True] * 3
    first.save()  # what the process does when it exits
    first.save()  # twice: the same number
    assert int(tally.read_text()) == 3 * (100 + interpreted.ARRAY_CALL_NODES)
    second = interpreted.Budget(lambda: (None, interpreted.ARRAY_BUDGET_OPS), tally="arrays")  # a later process
    assert [second.take(fn, 100 + interpreted.ARRAY_CALL_NODES) for _ in range(3)] == [True, True, False]
    second.save()
    assert int(tally.read_text()) == 5 * (100 + interpreted.ARRAY_CALL_NODES)
    tally.write_text("garbage")  # an unreadable tally is no work done (never an error)
    third = interpreted.Budget(lambda: (None, interpreted.ARRAY_BUDGET_OPS), tally="arrays")
    assert third.take(fn, 100 + interpreted.ARRAY_CALL_NODES)


def test_a_tally_beside_numbas_index(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from goursat_sym.runtime import jitcache

    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    s = gs.GoursatSurface(U1="2.75 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1))
    driver = s.compiled.kernels._driver("bending", "_grid")
    path = jitcache.tally_path(driver, "arrays")
    assert path is not None and path.endswith(".nbi.arrays") and path.startswith(str(tmp_path))
    jitcache.write_tally(path, 1234)
    assert jitcache.read_tally(path) == 1234 and oct(os.stat(path).st_mode & 0o777) == "0o600"
    assert jitcache.read_tally(path + ".missing") == 0 and jitcache.tally_path(_fresh(), "arrays") is None


def test_every_libm_name_the_array_printer_writes_is_a_libm_arrays_function() -> None:
    from goursat_sym.codegen.printer import _LIBM_NAMES
    from goursat_sym.runtime import libm_arrays

    assert set(_LIBM_NAMES) == set(libm_arrays.__all__)
    assert all(callable(getattr(libm_arrays, n)) for n in _LIBM_NAMES)

"""The gradient families from the shared jet kernels: values, the chain rule, what a surface generates."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import ModuleType

import numba
import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.codegen.emit import generate
from goursat_sym.codegen.expression_set import chain_inputs_hash, inputs_hash
from goursat_sym.codegen.store import file_status, generated_dir
from goursat_sym.errors import StaleKernelWarning
from goursat_sym.kernelspec import CHAINED_FAMILIES, FAMILIES, JET_FAMILIES
from goursat_sym.model import loading
from goursat_sym.runtime import loader
from goursat_sym.runtime.kernels import Kernels

#: Two parameters in U1, one in U3 and one in V2: every kind of jet sensitivity.
PARAMS = dict(
    U1="a + cos(b*u)",
    U2="sin(u)",
    U3="c*u",
    V1="cos(v)",
    V2="2*sin(d*v)",
    params={"a": 2.0, "b": 1.1, "c": 0.3, "d": 0.9},
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
)


@pytest.fixture(scope="module")
def surface() -> gs.GoursatSurface:
    return gs.GoursatSurface(**PARAMS)


def _points(s: gs.GoursatSurface, n: int = 40) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(3)
    u = rng.uniform(0.05, 1.95, n)
    return {
        "u": u,
        "v": rng.uniform(-0.95, 0.95, n),
        "h": np.array([0.3]),
        "eps": np.where(u < 1.0, 1.0, -1.0),
        "pid": s.compiled.piece_index(u),
    }


def _rows(k: Kernels, family: str, params: np.ndarray, x: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    fam = FAMILIES[family]
    kw = {} if fam.axis == "v" else {"pid": x["pid"]}
    rows, _ = k.rows(family, params, *(x[a] for a in fam.args), **kw)
    return dict(zip(k.outputs(family), rows))


def _interpreted(path: Path, sha: str, family: str) -> ModuleType:
    """The generated module at ``path`` run by the Python interpreter: ``numba.njit`` is off while it is imported.

    A reference computed from the same source without Numba's compiler (and without the minute it takes to
    compile a surface's gradient families); the runtime's own compiled helpers are called as they are.
    """
    with pytest.MonkeyPatch.context() as m:
        m.setattr(numba.config, "DISABLE_JIT", True)
        mod = loader.import_family_module(path, sha, family)
    assert not hasattr(getattr(mod, family), "overloads")  # a Python function, not a dispatcher
    return mod


def _richardson(f, x0: float, step: float) -> np.ndarray:
    """Central difference with one Richardson step: error O(step^4)."""
    d1 = (f(x0 + step) - f(x0 - step)) / (2 * step)
    d2 = (f(x0 + step / 2) - f(x0 - step / 2)) / step
    return (4 * d2 - d1) / 3


@pytest.mark.parametrize("family", [f for f in CHAINED_FAMILIES if FAMILIES[f].wrt == "params"])
def test_parameter_sensitivities_match_differences_of_their_base(surface: gs.GoursatSurface, family: str) -> None:
    """d out/dp by the chain rule through the jets = Richardson differences of the base family in p."""
    cs, x = surface.compiled, _points(surface)
    base = FAMILIES[family].base
    for i, p in enumerate(cs.kernels.module.PARAMS):
        got = _rows(cs.kernels, family, cs.param_values, x)

        def at(value: float, i: int = i) -> np.ndarray:
            q = np.array(cs.param_values)
            q[i] = value
            rows = _rows(cs.kernels, base, q, x)
            return np.array([rows[o] for o in FAMILIES[family].outputs])

        want = _richardson(at, float(cs.param_values[i]), 1e-3)
        have = np.array([got[f"{o}__{p}"] for o in FAMILIES[family].outputs])
        scale = max(np.abs(want).max(), np.abs(at(float(cs.param_values[i]))).max())  # differences' noise ~ 1e-13
        assert np.abs(have - want).max() <= 1e-7 * scale, (family, p)


@pytest.mark.parametrize(("family", "arg"), [("bending_dh", "h"), ("theta_dh", "h"), ("meridian_dh", "h")])
def test_h_derivatives_match_differences(surface: gs.GoursatSurface, family: str, arg: str) -> None:
    cs, x = surface.compiled, _points(surface)
    base = FAMILIES[family].base or "bending"
    names = [o.removeprefix("d_").removesuffix("__h") for o in FAMILIES[family].outputs]
    got = _rows(cs.kernels, family, cs.param_values, x)

    def at(h: float) -> np.ndarray:
        rows = _rows(cs.kernels, base, cs.param_values, {**x, "h": np.array([h])})
        return np.array([rows[n] for n in names])

    want = _richardson(at, 0.3, 1e-3)
    have = np.array([got[o] for o in FAMILIES[family].outputs])
    assert np.abs(have - want).max() <= 1e-7 * (np.abs(want).max() + 1e-12)


def test_u_derivative_of_the_profile_matches_differences(surface: gs.GoursatSurface) -> None:
    cs, x = surface.compiled, _points(surface)
    got = _rows(cs.kernels, "profile_du", cs.param_values, x)

    def at(du: float) -> np.ndarray:
        rows = _rows(cs.kernels, "profile", cs.param_values, {**x, "u": x["u"] + du})
        return np.array([rows[o] for o in ("w", "P", "c2")])

    want = _richardson(at, 0.0, 1e-4)
    have = np.array([got[f"{o}__u"] for o in ("w", "P", "c2")])
    assert np.abs(have - want).max() <= 1e-7 * np.abs(want).max()


def test_grid_equals_pointwise(surface: gs.GoursatSurface) -> None:
    """The tensor-grid path (jets once per u and per v node) gives the pointwise values at every node."""
    cs = surface.compiled
    u, v = np.linspace(0.05, 1.95, 6), np.linspace(-0.9, 0.9, 5)
    pid, eps = cs.piece_index(u), np.where(u < 1.0, 1.0, -1.0)
    uu, vv = np.repeat(u, v.size), np.tile(v, u.size)
    for family in ("bending_dp", "bending_dh"):
        grid = cs.kernels.grid(family, cs.param_values, pid, u, v, 0.3, eps)
        point = cs.kernels(family, cs.param_values, uu, vv, 0.3, np.repeat(eps, v.size), pid=np.repeat(pid, v.size))
        np.testing.assert_allclose(grid, point, rtol=1e-13, atol=0.0)


def test_a_new_surface_generates_only_its_jet_families(tmp_path: Path) -> None:
    """A gradient on a surface never seen derives no density: its family files are the four jet families."""
    s = gs.GoursatSurface(**{**PARAMS, "U2": "sin(u) + 0.01*a*u"})
    E, dE_dh, grad = s.total_energy(0.2, grad=True)
    assert np.isfinite(E) and np.isfinite(dE_dh) and set(grad) == set(PARAMS["params"])
    main = Path(s.compiled.kernels.module.__file__ or "")
    files = {p.stem for p in (main.parent / f"{main.stem}_families").glob("*.py")}
    gradient_files = files - {"forms", "forms_rest", "bending", "normal_delta", "curvature", "normal"}
    assert gradient_files <= set(JET_FAMILIES), gradient_files
    assert gradient_files, files


def test_the_shipped_jet_kernels_are_current_and_the_banana_ships_its_gradient_families() -> None:
    assert file_status(generated_dir() / "jet_kernels.py", chain_inputs_hash()) == "ok"
    for name in ("banana", "banana_circle"):
        text = (generated_dir() / f"{name}.py").read_text(encoding="utf-8")
        families = text.split("FAMILIES = (", 1)[1].split(")", 1)[0]
        for f in CHAINED_FAMILIES:
            assert f'"{f}"' in families, (name, f)


@pytest.mark.slow
def test_a_banana_gradient_in_a_fresh_cache_derives_nothing(tmp_path: Path) -> None:
    """The banana's gradient kernels are its own, shipped: a fresh cache gets no module and no family file."""
    import subprocess
    import sys

    code = (
        "import goursat_sym as gs\n"
        "b = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)\n"
        "E, dE, g = b.total_energy(0.2, grad=True)\n"
        "import sys; print('sympy' in sys.modules, len(g))\n"
    )
    env = {**__import__("os").environ, "GOURSAT_SYM_CACHE": str(tmp_path / "cache")}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.split() == ["False", "7"]
    assert not list((tmp_path / "cache").rglob("*.py"))


def test_a_damaged_shipped_module_warns_and_a_cache_copy_serves(tmp_path: Path, monkeypatch) -> None:
    shipped = tmp_path / "generated"
    shipped.mkdir()
    good = (generated_dir() / "jet_kernels.py").read_bytes()
    (shipped / "jet_kernels.py").write_bytes(good.replace(b"Do not edit.", b"Edited!!!!!!", 1))
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    copy = cache / f"jet_kernels_{chain_inputs_hash()[:16]}.py"
    copy.write_bytes(good)
    copy.chmod(0o600)
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(cache))
    monkeypatch.setattr(loading, "generated_dir", lambda: shipped)
    monkeypatch.setattr(loader, "_LOADED", {})
    with pytest.warns(StaleKernelWarning, match="corrupt"):
        mod = loading.jet_kernels_module()
    assert Path(mod.__file__ or "") == copy
    assert tuple(mod.FAMILIES) == CHAINED_FAMILIES


def test_read_only_arrays_compile_no_second_signature(
    surface: gs.GoursatSurface, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("GOURSAT_SYM_INTERPRET", "0")  # compiled on the first call (not its Python twin)
    cs = surface.compiled
    u = np.linspace(0.1, 1.9, 5)
    frozen = u.copy()
    frozen.setflags(write=False)
    pid = cs.piece_index(u)
    cs.kernels.rows("jets_u", cs.param_values, u, pid=pid)
    cs.kernels.rows("jets_u", np.array(cs.param_values), frozen, pid=pid)
    assert len(cs.kernels.driver("jets_u").signatures) == 1


def _assert_rows_equal(got: dict[str, np.ndarray], want: dict[str, np.ndarray], family: str) -> None:
    scale = max(np.abs(w).max() for w in want.values())  # a column of rounding noise around 0 has no digits
    for name, w in want.items():
        np.testing.assert_allclose(got[name], w, rtol=1e-12, atol=1e-13 * scale + 1e-15, err_msg=family)


@pytest.mark.slow
def test_chained_families_equal_kernels_generated_for_the_surface(tmp_path: Path) -> None:
    """Every chained family equals the same family generated into the surface's own module (old route), U3 = 0.

    The U3 = c u variant is compared the same way, with the surface's own kernels compiled, in
    :func:`test_own_gradient_kernels_replace_the_shared_ones_with_equal_values`.
    """
    s = gs.GoursatSurface(**{**PARAMS, "U3": "0"})
    cs, x = s.compiled, _points(s)
    es = replace(s.expression_set, families=CHAINED_FAMILIES, name="reference")
    path = generate(es, tmp_path)
    ref = Kernels(_interpreted(path, inputs_hash(es), "bending_dp"))
    for family in CHAINED_FAMILIES:
        assert cs.kernels.outputs(family) == ref.outputs(family)
        _assert_rows_equal(
            _rows(cs.kernels, family, cs.param_values, x), _rows(ref, family, cs.param_values, x), family
        )


@pytest.mark.slow
def test_own_gradient_kernels_replace_the_shared_ones_with_equal_values() -> None:
    """The surface's own gradient kernels (U3 = c u, U2 with a parameter too) give the shared route's rows and
    energies: every chained family at 40 points, then the total energy and its gradient."""
    s = gs.GoursatSurface(**{**PARAMS, "U2": "sin(u) + 0.02*b*u"})
    cs, x = s.compiled, _points(s)
    mod = cs.kernels.module
    assert all(getattr(mod, f, None) is None for f in CHAINED_FAMILIES)  # the shared route serves them
    chained = {f: _rows(cs.kernels, f, cs.param_values, x) for f in CHAINED_FAMILIES}
    shared = s.total_energy(0.3, grad=True)
    assert s.own_gradient_kernels() == CHAINED_FAMILIES
    assert all(getattr(mod, f, None) is not None for f in CHAINED_FAMILIES)  # the surface's own now serve
    for family in CHAINED_FAMILIES:
        assert cs.kernels.outputs(family) == tuple(chained[family])
        _assert_rows_equal(_rows(cs.kernels, family, cs.param_values, x), chained[family], family)
    own = s.total_energy(0.3, grad=True)
    assert own[0] == shared[0]
    assert abs(own[1] - shared[1]) <= 1e-12 * abs(shared[1])
    for p, g in shared[2].items():
        assert abs(own[2][p] - g) <= 1e-11 * max(abs(x) for x in shared[2].values()), p

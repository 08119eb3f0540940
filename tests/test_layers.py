"""Unit tests of the layer modules: kernel spec, loader, compiled surface, old argument names, store."""

from __future__ import annotations

import math
import uuid
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import goursat_sym as gs
from goursat_sym import codegen, kernelfile
from goursat_sym.codegen import store
from goursat_sym.errors import GoursatError, KernelError, StaleKernelError
from goursat_sym.kernelspec import ALL_FAMILIES, FAMILIES, GRADIENT_FAMILIES, SHAPE_FAMILIES, normalise_families
from goursat_sym.runtime.compiled import CompiledSurface
from goursat_sym.runtime.loader import import_kernel_module, loaded_module
from goursat_sym.symbolic.symbols import u, v

#: The README's banana (two circular arcs, fold on the junction).
README_BANANA = dict(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")


# --------------------------------------------------------------------------- kernelspec
def test_normalise_families_orders_and_adds_the_shape_families() -> None:
    assert normalise_families(["bending", "curvature"]) == (*SHAPE_FAMILIES, "curvature", "bending")
    assert normalise_families({"normal_delta"}) == (*SHAPE_FAMILIES, "normal_delta")
    assert normalise_families(()) == SHAPE_FAMILIES
    assert normalise_families(list(reversed(ALL_FAMILIES))) == ALL_FAMILIES
    assert ALL_FAMILIES + GRADIENT_FAMILIES == tuple(FAMILIES)  # a full model has no gradient family
    assert normalise_families(["bending_dh"]) == (*SHAPE_FAMILIES, "bending_dh")


@pytest.mark.parametrize(
    ("families", "fragment"),
    [
        ("curvature", "expected a sequence of family names"),  # a bare string is not a sequence of names
        (None, "expected a sequence of family names"),
        (3, "got 3"),
        (("curvatur",), "got unknown [\"'curvatur'\"]"),
        (("curvature", 7, "normals"), "got unknown [\"'normals'\", '7']"),
    ],
)
def test_normalise_families_errors(families: object, fragment: str) -> None:
    with pytest.raises(KernelError) as info:
        normalise_families(families)
    msg = str(info.value)
    assert fragment in msg and "expected" in msg and "got" in msg
    assert "'curvature_rest'" in msg  # names the valid families


# --------------------------------------------------------------------------- runtime.loader
def _fake_module(tmp_path: Path, sha: str) -> Path:
    """A minimal module the loader accepts: a header with its file hash, then the body."""
    path = tmp_path / f"fake_{sha[:8]}.py"
    text = f'# file-sha256: {kernelfile.PLACEHOLDER}\n# end-of-header\nINPUTS_SHA256 = "{sha}"\nVALUE = 42\n'
    path.write_text(kernelfile.seal(text), encoding="utf-8")
    return path


def test_import_kernel_module_refuses_a_file_that_does_not_match_its_hash(tmp_path: Path) -> None:
    sha = _sha()
    path = _fake_module(tmp_path, sha)
    path.write_text(path.read_text().replace("VALUE = 42", "VALUE = 43"), encoding="utf-8")
    with pytest.raises(KernelError, match="file-sha256"):
        import_kernel_module(path, sha)
    assert loaded_module(sha) is None


def _sha() -> str:
    """A fresh 64-hex-digit hash nobody loaded in this process."""
    return (uuid.uuid4().hex * 2)[:64]


def test_import_kernel_module_rejects_another_inputs_hash(tmp_path: Path) -> None:
    written, asked = _sha(), _sha()
    path = _fake_module(tmp_path, written)
    with pytest.raises(StaleKernelError, match=f"expected inputs hash {asked}, got another"):
        import_kernel_module(path, asked)
    assert loaded_module(asked) is None  # the rejected module is not remembered


def test_import_kernel_module_returns_the_same_module_twice(tmp_path: Path) -> None:
    sha = _sha()
    path = _fake_module(tmp_path, sha)
    assert loaded_module(sha) is None
    first = import_kernel_module(path, sha)
    assert first.VALUE == 42 and first.INPUTS_SHA256 == sha
    path.write_text('INPUTS_SHA256 = "other"\n', encoding="utf-8")  # not read again: imported once per process
    assert import_kernel_module(path, sha) is first
    assert loaded_module(sha) is first


# --------------------------------------------------------------------------- runtime.compiled
@pytest.fixture(scope="module")
def readme_banana() -> gs.GoursatSurface:
    return gs.banana(**README_BANANA).surface


def test_compiled_surface_of_the_readme_banana(readme_banana: gs.GoursatSurface) -> None:
    c = readme_banana.compiled
    assert isinstance(c, CompiledSurface) and readme_banana.compiled is c  # built once
    assert c.name.startswith("banana_circle")
    assert c.junctions == readme_banana.junctions == (0.7752,)
    assert c.piece_ranges == ((0.0, 0.7752), (0.7752, math.pi))
    assert c.u_range == (0.0, math.pi) and c.folds == (0.7752,) and c.eps0 == 1 and not c.has_u3
    assert c.param_names == ("R1", "alpha1", "alpha2", "b", "c", "d")
    np.testing.assert_array_equal(c.param_values, [1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0])


def test_piece_index_at_a_junction_goes_right(readme_banana: gs.GoursatSurface) -> None:
    c = readme_banana.compiled
    j = c.junctions[0]
    uu = np.array([0.0, np.nextafter(j, 0.0), j, np.nextafter(j, 4.0), math.pi])
    np.testing.assert_array_equal(c.piece_index(uu), [0, 0, 1, 1, 1])
    np.testing.assert_array_equal(c.piece_index(np.array([j]), side="left"), [0])


def test_param_values_are_read_only(readme_banana: gs.GoursatSurface) -> None:
    c = readme_banana.compiled
    assert not c.param_values.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        c.param_values[0] = 2.0
    with pytest.raises(AttributeError):
        c.h_max = 1.0  # type: ignore[misc]  # frozen


def test_h_max_equals_the_goursat_surface_and_the_closed_form(readme_banana: gs.GoursatSurface) -> None:
    c = readme_banana.compiled
    again = CompiledSurface.build(
        c.kernels.module,
        piece_ranges=c.piece_ranges,
        v_range=c.v_range,
        folds=c.folds,
        eps0=c.eps0,
        params=dict(zip(c.param_names, c.param_values)),
    )
    assert again.h_max == c.h_max == readme_banana.h_max
    d, cc, v0 = 10.0, 10.0, 0.94  # h_max = d^2 / (c^2 tan^2 v0) = 0.53339 (README)
    assert abs(c.h_max - d**2 / (cc**2 * math.tan(v0) ** 2)) < 1e-14
    assert round(c.h_max, 5) == 0.53339


# --------------------------------------------------------------------------- old argument names
@pytest.mark.parametrize("old", ["nu", "nv"])
def test_an_old_grid_count_name_is_an_ordinary_type_error(readme_banana: gs.GoursatSurface, old: str) -> None:
    """``mesh(nu=8)``: Python's own error for an unknown keyword (``nu`` is Poisson's ratio, grids are n_u, n_v)."""
    with pytest.raises(TypeError, match=f"unexpected keyword argument '{old}'") as info:
        readme_banana.mesh(0.1, **{old: 8})
    assert not isinstance(info.value, GoursatError)


# --------------------------------------------------------------------------- codegen.store
def _expression_set(name: str) -> codegen.ExpressionSet:
    return codegen.ExpressionSet(
        pieces=((2 + sp.cos(u), sp.sin(u), sp.Integer(0)),),
        V1=sp.cos(v),
        V2=sp.sin(v),
        params=(),
        families=SHAPE_FAMILIES,
        name=name,
    )


def test_module_path_names(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    es = _expression_set("layers_names")
    sha = codegen.inputs_hash(es)
    assert store.cache_dir() == tmp_path
    assert store.module_path(es, builtin=False) == tmp_path / "layers_names.py"
    assert store.module_path(es, builtin=True) == tmp_path / f"layers_names_{sha[:16]}.py"


def test_cache_dir_falls_back_to_xdg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("GOURSAT_SYM_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert store.cache_dir() == tmp_path / "goursat_sym"


@pytest.mark.slow
def test_ensure_module_generates_on_a_miss_and_reuses_on_a_hit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cache = tmp_path / "cache"
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(cache))
    es = _expression_set(f"layers_{uuid.uuid4().hex[:8]}")
    path = store.ensure_module(es)
    assert path == cache / f"{es.name}.py" and path.is_file()
    assert store.module_status(path, es) == "ok"
    assert f"# inputs-sha256: {codegen.inputs_hash(es)}" in path.read_text(encoding="utf-8")
    stat = path.stat()

    def no_generation(*args: object, **kwargs: object) -> Path:
        raise AssertionError("ensure_module regenerated a module that was ok")

    monkeypatch.setattr(store, "generate", no_generation)
    assert store.ensure_module(es) == path
    assert path.stat().st_mtime_ns == stat.st_mtime_ns
    assert sorted(p.name for p in cache.iterdir() if p.suffix == ".py") == [path.name]


# --------------------------------------------------------------------------- the surface's own state
def test_what_the_checks_find_is_declared_on_the_surface(readme_banana: gs.GoursatSurface) -> None:
    """The kernel source and the domain facts are fields (not shown, not compared), set by the checks."""
    import dataclasses

    from goursat_sym.model.domain import DomainFacts
    from goursat_sym.model.loading import SurfaceKernels

    declared = {f.name: f for f in dataclasses.fields(gs.GoursatSurface)}
    for name in ("_kernel_source", "_domain"):
        assert not (declared[name].init or declared[name].repr or declared[name].compare), name
    assert isinstance(readme_banana._kernel_source, SurfaceKernels)
    assert isinstance(readme_banana._domain, DomainFacts)
    assert readme_banana._kernel_source.expressions() is readme_banana.expression_set

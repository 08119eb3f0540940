"""The kernel store and loader: a module runs only if its file hash and inputs hash match, once per process."""

from __future__ import annotations

import uuid
from pathlib import Path

import pytest
import sympy as sp

from goursat_sym import codegen, kernelfile
from goursat_sym.codegen import store
from goursat_sym.errors import KernelError, StaleKernelError
from goursat_sym.kernelspec import SHAPE_FAMILIES
from goursat_sym.runtime.loader import import_kernel_module, loaded_module
from goursat_sym.symbolic.symbols import u, v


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
    es = _expression_set("store_names")
    sha = codegen.inputs_hash(es)
    assert store.cache_dir() == tmp_path
    assert store.module_path(es, builtin=False) == tmp_path / "store_names.py"
    assert store.module_path(es, builtin=True) == tmp_path / f"store_names_{sha[:16]}.py"


def test_cache_dir_falls_back_to_xdg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("GOURSAT_SYM_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert store.cache_dir() == tmp_path / "goursat_sym"


@pytest.mark.slow
def test_ensure_module_generates_on_a_miss_and_reuses_on_a_hit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cache = tmp_path / "cache"
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(cache))
    es = _expression_set(f"store_{uuid.uuid4().hex[:8]}")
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

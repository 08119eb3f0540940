"""The vectorised loops live in family files of their own, derived on the first call large enough to use them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import goursat_sym as gs
from goursat_sym.codegen.emit import module_source
from goursat_sym.runtime import kernels as kernels_mod

SURFACE = dict(
    U1="2.1 + cos(u)",
    U2="sin(u)",
    U3="0.2*u",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
)


def _family_files(s: gs.GoursatSurface) -> set[str]:
    main = Path(s.compiled.kernels.module.__file__ or "")
    return {p.stem for p in (main.parent / f"{main.stem}_families").glob("*.py")}


def test_small_calls_derive_no_simd_loop_and_a_large_one_does(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    s = gs.GoursatSurface(**SURFACE)
    u = np.linspace(0.05, 1.95, 7)
    small = s.curvatures(u, 0.3, 0.4)
    assert "curvature" in _family_files(s)
    assert "curvature_simd" not in _family_files(s)
    n = kernels_mod._VECTOR_MIN
    uu = np.resize(u, n)
    large = s.curvatures(uu, 0.3, 0.4)
    assert "curvature_simd" in _family_files(s)
    for a, b in zip(small, large):
        np.testing.assert_allclose(np.asarray(b)[: u.size], np.asarray(a), rtol=1e-13, atol=1e-15)


def test_a_libm_part_holds_no_vectorised_loop_and_a_simd_part_nothing_else() -> None:
    s = gs.GoursatSurface(**SURFACE)
    from dataclasses import replace

    es = replace(s.expression_set, families=("curvature",))
    libm, simd, full = (module_source(es, part) for part in ("libm", "simd", "all"))
    assert "def curvature_exact(" in libm and "def curvature(" not in libm and "big |= needs_libm(" not in libm
    assert "big |= needs_libm(" in simd and "def curvature(" in simd
    assert "def curvature_exact(" not in simd and "def _curvature_0(" not in simd
    assert "def curvature(" in full and "def curvature_exact(" in full

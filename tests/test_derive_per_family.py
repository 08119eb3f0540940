"""Per-family derivation: the shape families derive no geometry; every family's expressions are unchanged."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
import sympy as sp

from goursat_sym.kernelspec import ALL_FAMILIES
from goursat_sym.symbolic import derive, expressions

_SHAPE_ONLY = textwrap.dedent("""
    import sympy as sp
    from goursat_sym.codegen import ExpressionSet
    from goursat_sym.codegen.emit import module_source
    from goursat_sym.symbolic import derive, expressions
    from goursat_sym.symbolic.symbols import u, v
    es = ExpressionSet(pieces=((2 + sp.cos(u), sp.sin(u), u / 3),), V1=sp.cos(v), V2=2 * sp.sin(v), params=(),
                       families=("profile", "theta", "meridian"), name="shape")
    text = module_source(es)
    assert "def theta(" in text and "def _curvature_" not in text
    assert derive.jet_geometry.cache_info().currsize == 0, "the shape families derived the geometry"
    assert expressions._group.cache_info().currsize == 3  # profile, theta, meridian
""")


def test_shape_families_derive_no_geometry() -> None:
    res = subprocess.run([sys.executable, "-c", _SHAPE_ONLY], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]


def _reference_sqrt_max0(a: sp.Expr) -> sp.Expr:
    """What the curvatures and bending densities were built with before: an evaluated Max."""
    return sp.sqrt(sp.Max(a, 0))


@pytest.mark.slow
@pytest.mark.parametrize("u3_zero", [True, False])
def test_unevaluated_max_gives_the_same_expressions(u3_zero: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """The jet expressions do not depend on the surface: these cases are all there are."""
    fast = {f: expressions.family_expressions(f, u3_zero) for f in ALL_FAMILIES}
    expressions._group.cache_clear()
    monkeypatch.setattr(expressions, "_sqrt_max0", _reference_sqrt_max0)
    try:
        for family in ("curvature", "curvature_rest", "bending"):
            ref = expressions.family_expressions(family, u3_zero)
            assert [sp.srepr(e) for e in ref] == [sp.srepr(e) for e in fast[family]], family
    finally:
        expressions._group.cache_clear()
    assert derive.jet_geometry.cache_info().currsize > 0


_ORDER = textwrap.dedent("""
    import sys, dataclasses, sympy as sp
    from goursat_sym.codegen import ExpressionSet
    from goursat_sym.codegen.emit import module_source
    from goursat_sym.symbolic.symbols import u, v
    a = sp.Symbol("a", real=True)
    es = ExpressionSet(pieces=((a + sp.cos(u), sp.sin(u), u / 7),), V1=sp.cos(v) + 3, V2=2 * sp.sin(v),
                       params=("a",), name="order")
    order = sys.argv[1].split(",")
    texts = {f: module_source(dataclasses.replace(es, families=(f,))) for f in order}
    sys.stdout.write("\\n".join(texts[f] for f in sorted(texts)))
""")


@pytest.mark.slow
def test_the_text_of_a_family_does_not_depend_on_the_order_of_derivation() -> None:
    fams = ",".join(ALL_FAMILIES)
    back = ",".join(reversed(ALL_FAMILIES))
    outs = [
        subprocess.run(
            [sys.executable, "-c", _ORDER, order], capture_output=True, text=True, check=True, timeout=600
        ).stdout
        for order in (fams, back)
    ]
    assert outs[0] == outs[1] and outs[0].count("# end-of-header") == len(ALL_FAMILIES)

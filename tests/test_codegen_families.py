"""Every kernel family emits valid Python, whatever the surface: no parameters, one, U3 = 0.

A sensitivity family of a surface without parameters has no outputs; before this
was handled its module read ``return (,)`` (a SyntaxError on import), and
``total_energy(h, grad=True)`` failed on every parameter-free surface.
"""

from __future__ import annotations

import ast
import dataclasses

import pytest

import goursat_sym as gs
from goursat_sym.codegen.emit import module_source
from goursat_sym.kernelspec import FAMILIES, GRADIENT_FAMILIES

#: A profile of straight lines (cheap to derive), a fold, U3 != 0.
_LINE = dict(
    U1="2 + u", U2="1 + u", U3="u/3", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1), folds=(1.0,)
)
SURFACES = {
    "no-params": _LINE,
    "one-param": {**_LINE, "U1": "a + u", "params": {"a": 2.0}},
    "U3-zero": {**_LINE, "U1": "a + u", "U3": 0, "params": {"a": 2.0}},
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(SURFACES))
def test_every_family_is_valid_python(case: str) -> None:
    s = gs.GoursatSurface(**SURFACES[case])
    es = s.expression_set
    for family in FAMILIES:
        src = module_source(dataclasses.replace(es, families=(family,)))
        tree = ast.parse(src)  # raises SyntaxError on e.g. "return (,)"
        compile(tree, f"<{family}>", "exec")
        names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert family in names, (case, family)


def test_a_surface_without_parameters_has_an_empty_parameter_gradient(
    fold_u3: gs.GoursatSurface, plain: gs.GoursatSurface
) -> None:
    """The README surface (a fold, U3 != 0): (E, dE_dh, {})."""
    h = 0.3
    E, dE_dh, dE_dp = fold_u3.total_energy(h, rtol=1e-11, grad=True)
    assert dE_dp == {}
    assert E == pytest.approx(float(fold_u3.total_energy(h, rtol=1e-11)), rel=1e-10)

    # dE/dh against a Richardson-extrapolated central difference of the energy itself
    def cd(d: float) -> float:
        return (float(fold_u3.total_energy(h + d, rtol=1e-13)) - float(fold_u3.total_energy(h - d, rtol=1e-13))) / (
            2 * d
        )

    ref = (4 * cd(1e-3) - cd(2e-3)) / 3
    assert dE_dh == pytest.approx(ref, rel=1e-7)
    E2, dh2, dp2 = plain.bending_energy([0.1, h], grad=True)
    assert dp2 == {} and E2.shape == dh2.shape == (2,)


def test_sensitivity_families_of_a_parameter_free_surface_derive_nothing() -> None:
    """Their drivers exist (same signatures) and report status 0; no SymPy derivation is spent on them."""
    s = gs.GoursatSurface(**SURFACES["no-params"])
    es = s.expression_set
    for family in GRADIENT_FAMILIES:
        if family.endswith("_dp"):
            src = module_source(dataclasses.replace(es, families=(family,)))
            assert "no outputs (the surface has no parameters)" in src, family
            assert "return (,)" not in src

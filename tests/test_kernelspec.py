"""Kernel families by name: normalised to the canonical order with the shape families, unknown names refused."""

from __future__ import annotations

import pytest

from goursat_sym.errors import KernelError
from goursat_sym.kernelspec import ALL_FAMILIES, FAMILIES, GRADIENT_FAMILIES, SHAPE_FAMILIES, normalise_families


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

"""CompiledSurface, the runtime's frozen view of a surface: structure, piece lookup, read-only values, h_max."""

from __future__ import annotations

import math

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.runtime.compiled import CompiledSurface

#: The README's banana (two circular arcs, fold on the junction).
README_BANANA = dict(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")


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


@pytest.mark.parametrize("which", ["banana", "spiral"])
def test_rest_angle_knots_hold_the_profile_there(which: str, readme_banana: gs.GoursatSurface) -> None:
    """The knots' U (computed with the first samples and each refinement, in few calls) are the profile's U
    at the knots, bit for bit, and consecutive knots are less than pi/4 apart in polar angle.

    The spiral turns 20 rad in one interval: its 16 first knot intervals are split (into 64).
    """
    s = readme_banana
    if which == "spiral":
        s = gs.GoursatSurface(U1="cos(u)", U2="sin(u)", V1="2 + cos(v)", V2="sin(v)", u_range=(0, 20), v_range=(-1, 1))
    c = s.compiled
    st = c.structure
    U = c.kernels("profile", c.param_values, st.knots, pid=c.piece_index(st.knots))[:, :2]
    np.testing.assert_array_equal(st.knot_U, U)
    turn = np.abs(np.diff(np.unwrap(np.arctan2(U[:, 1], U[:, 0]))))
    assert turn.max() < math.pi / 4
    if which == "spiral":
        assert len(st.knots) == 65 and st.knot_theta[-1] == pytest.approx(20.0, abs=1e-12)

"""The grammar's non-smooth functions (Abs, sign, Max, Min) generate kernels: their derivatives print as
their values off the kink (DiracDelta as 0, Heaviside as a step), so a surface written with them equals
the smooth surface it coincides with on its range."""

from __future__ import annotations

import numpy as np
import pytest

import goursat_sym as gs

_REST = dict(U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 1), v_range=(-1, 1))


@pytest.mark.slow
@pytest.mark.parametrize(
    "U1", ["2 + Abs(cos(u))", "2 + Max(cos(u), 1/2)", "2 + sign(u + 1)*cos(u)", "2 + Min(cos(u), 3)"]
)
def test_a_non_smooth_function_off_its_kink_is_the_smooth_surface(U1: str) -> None:
    smooth = gs.GoursatSurface(U1="2 + cos(u)", **_REST)
    s = gs.GoursatSurface(U1=U1, **_REST)
    u, v = np.linspace(0.01, 0.99, 7), np.linspace(-0.9, 0.9, 7)
    np.testing.assert_allclose(s.points(u, v, 0.3), smooth.points(u, v, 0.3), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(s.curvatures(u, v, 0.3).k1, smooth.curvatures(u, v, 0.3).k1, rtol=1e-13)
    assert s.verify_isometry() == {"E": 0, "F": 0, "G": 0, "M": 0}

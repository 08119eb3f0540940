"""Shared surfaces (one kernel module each, compiled once per test session)."""

from __future__ import annotations

import pytest

import goursat_sym as gs
from goursat_sym.errors import RestShapeWarning
from goursat_sym.model.families import banana_surface

#: Torus-like profile with U3 != 0 and one fold (no tangency point on [0, 2]).
FOLD_U3 = dict(
    U1="2 + cos(u)",
    U2="sin(u)",
    U3="0.3*u",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
)
#: Circle offset from the axis: w = 1 + 1.5 cos(u) vanishes at u* = acos(-2/3) ~ 2.3005.
TANGENT = dict(U1="1.5 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 3.0), v_range=(-1.0, 1.0))


@pytest.fixture(scope="session")
def fold_u3() -> gs.GoursatSurface:
    return gs.GoursatSurface(**FOLD_U3)


@pytest.fixture(scope="session")
def plain() -> gs.GoursatSurface:
    """Same profile, U3 = 0, no fold."""
    kw = dict(FOLD_U3, U3=0, folds=())
    return gs.GoursatSurface(**kw)


@pytest.fixture(scope="session")
def tangent() -> gs.GoursatSurface:
    """No fold at the tangency point on purpose (the sqrt(h) layer of an unfolded zero of w)."""
    with pytest.warns(RestShapeWarning, match="2.300523983"):
        return gs.GoursatSurface(**TANGENT)


@pytest.fixture(scope="session")
def banana() -> gs.GoursatSurface:
    """Three-arc banana (Fig. 3 parameters with alpha2 = 0.5), fold at the second tangency point."""
    s = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    return banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, folds=(s.tangency_points()[1],))

"""Bad input: a typed error (ValueError/TypeError subclass) that says expected, got, and what to do."""

from __future__ import annotations

import math

import pytest

import goursat_sym as gs
from goursat_sym import errors as E

BASE = dict(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 2.0), v_range=(-1.0, 1.0))

CONSTRUCTION = [
    ("unparsable", dict(U1="2 + cos(u"), E.ExpressionError, "parse"),
    ("unknown symbol", dict(U2="a*sin(u)"), E.UnknownSymbolError, "params"),
    ("v in U", dict(U1="2 + cos(u) + v"), E.UnknownSymbolError, "function of u"),
    ("unknown in V", dict(V1="k*cos(v)"), E.UnknownSymbolError, "params"),
    ("complex constant", dict(U1="2 + I*u"), E.ExpressionError, "real"),
    ("complex on domain", dict(U1="sqrt(u - 1) + 2"), E.ExpressionError, "real finite"),
    ("reversed u", dict(u_range=(2.0, 0.0)), E.RangeError, "Swap"),
    ("empty v", dict(v_range=(1.0, 1.0)), E.RangeError, "positive length"),
    ("nan range", dict(u_range=(0.0, math.nan)), E.RangeError, "finite"),
    ("P = 0", dict(U1="u - 1", U2="0*u + (u - 1)"), E.DegenerateSurfaceError, "U1^2 + U2^2 > 0"),
    ("V1 + U3 = 0", dict(U3="-0.7"), E.DegenerateSurfaceError, "V1 + U3"),
    ("V2 decreasing", dict(V2="-2*sin(v)"), E.DegenerateSurfaceError, "-V2"),
    ("singular profile", dict(U1="2 + (u - 1)**2", U2="(u - 1)**2"), E.DegenerateSurfaceError, "regular"),
    ("fold outside", dict(folds=(2.5,)), E.FoldError, "inside"),
    ("fold at end", dict(folds=(0.0,)), E.FoldError, "strictly inside"),
    ("folds duplicated", dict(folds=(1.0, 1.0)), E.FoldError, "increasing"),
    ("bad param value", dict(U1="a + cos(u)", params={"a": "x"}), E.ParameterValueError, "real number"),
    ("nan param", dict(U1="a + cos(u)", params={"a": math.nan}), E.ParameterValueError, "finite"),
    ("reserved param", dict(U1="h + cos(u)", params={"h": 1.0}), E.ExpressionError, "Rename"),
    ("bool expression", dict(U2=True), E.ExpressionError, "expected a SymPy expression"),
]


@pytest.mark.parametrize("label, change, exc, fragment", CONSTRUCTION, ids=[c[0] for c in CONSTRUCTION])
def test_construction_errors(label: str, change: dict, exc: type, fragment: str) -> None:
    with pytest.raises(exc) as info:
        gs.GoursatSurface(**{**BASE, **change})
    msg = str(info.value)
    assert isinstance(info.value, (ValueError, TypeError)) and isinstance(info.value, E.GoursatError)
    assert "expected" in msg and "got" in msg and fragment in msg, msg


def test_piece_errors() -> None:
    P = gs.Piece
    with pytest.raises(E.PieceError, match="gap"):
        gs.GoursatSurface(
            pieces=[P("2+cos(u)", "sin(u)", u_range=(0, 1)), P("2+cos(u)", "sin(u)", u_range=(1.1, 2))],
            V1="cos(v)",
            V2="sin(v)",
            v_range=(-1, 1),
        )
    with pytest.raises(E.PieceError, match="overlap"):
        gs.GoursatSurface(
            pieces=[P("2+cos(u)", "sin(u)", u_range=(0, 1)), P("2+cos(u)", "sin(u)", u_range=(0.9, 2))],
            V1="cos(v)",
            V2="sin(v)",
            v_range=(-1, 1),
        )
    with pytest.raises(E.PieceError, match="jump"):
        gs.GoursatSurface(
            pieces=[P("2+cos(u)", "sin(u)", u_range=(0, 1)), P("3+cos(u)", "sin(u)", u_range=(1, 2))],
            V1="cos(v)",
            V2="sin(v)",
            v_range=(-1, 1),
        )
    with pytest.raises(E.PieceError, match="either pieces"):
        gs.GoursatSurface(
            U1="u", U2="1", pieces=[P("2+cos(u)", "sin(u)", u_range=(0, 1))], V1="cos(v)", V2="sin(v)", v_range=(-1, 1)
        )


def test_c1_breaks_are_reported() -> None:
    P = gs.Piece
    s = gs.GoursatSurface(
        pieces=[P("2 + u", "0*u + 1", u_range=(0, 1)), P("3", "u", u_range=(1, 2))],
        V1="cos(v) + 2",
        V2="sin(v)",
        v_range=(-1, 1),
    )
    ((u_break, angle),) = s.c1_breaks
    assert u_break == 1.0 and abs(angle - math.pi / 2) < 1e-12


@pytest.mark.parametrize(
    "call, exc, fragment",
    [
        (lambda s: s.points(0.5, 0.1, -0.1), E.DeformationError, "h >= 0"),
        (lambda s: s.points(0.5, 0.1, s.h_max * 1.01), E.DeformationError, "h_max"),
        (lambda s: s.points(0.5, 0.1, math.nan), E.DeformationError, "finite"),
        (lambda s: s.points(0.5, 0.1, math.inf), E.DeformationError, "finite"),
        (lambda s: s.points(math.nan, 0.1, 0.1), E.DomainError, "finite"),
        (lambda s: s.points(2.5, 0.1, 0.1), E.DomainError, "u_range"),
        (lambda s: s.curvatures(0.5, -1.5, 0.1), E.DomainError, "v_range"),
        (lambda s: s.points("x", 0.1, 0.1), E.DomainError, "real numbers"),
        (lambda s: s.mesh(0.1, 1, 5), E.DomainError, "n_u"),
        (lambda s: s.fold_angle(3, 0.0, 0.1), E.FoldError, "fold index"),
        (lambda s: s.with_params(zz=1.0), E.MissingParameterError, "existing parameter"),
    ],
)
def test_evaluation_errors(plain: gs.GoursatSurface, call, exc: type, fragment: str) -> None:
    with pytest.raises(exc) as info:
        call(plain)
    msg = str(info.value)
    assert "expected" in msg and "got" in msg and fragment in msg, msg


def test_nan_parameter_is_a_parameter_value_error() -> None:
    with pytest.raises(E.ParameterValueError, match=r"params\['a'\]: expected a finite number, got nan"):
        gs.GoursatSurface(
            U1="a + cos(u)",
            U2="sin(u)",
            V1="cos(v)",
            V2="sin(v)",
            u_range=(0, 1),
            v_range=(-1, 1),
            params={"a": math.nan},
        )
    assert not issubclass(E.ParameterValueError, E.MissingParameterError)


# --------------------------------------------------------------------------- old argument names
@pytest.fixture(scope="module")
def readme_banana() -> gs.GoursatSurface:
    """The README's banana (two circular arcs, fold on the junction)."""
    return gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1").surface


@pytest.mark.parametrize("old", ["nu", "nv"])
def test_an_old_grid_count_name_is_an_ordinary_type_error(readme_banana: gs.GoursatSurface, old: str) -> None:
    """``mesh(nu=8)``: Python's own error for an unknown keyword (``nu`` is Poisson's ratio, grids are n_u, n_v)."""
    with pytest.raises(TypeError, match=f"unexpected keyword argument '{old}'") as info:
        readme_banana.mesh(0.1, **{old: 8})
    assert not isinstance(info.value, E.GoursatError)

"""Families: parameters with defaults and bounds, members, quantities with exact gradients; a new family in a few
lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import ParameterValueError, RangeError
from goursat_sym.model.families import Family, Parameter, Quantity, banana_family, family_of, surface_family

#: A parametric surface (a user's own, one parameter).
USER = dict(
    U1="1.2 + c*cos(u)",
    U2="sin(u)*(1 + 0.2*cos(u))",
    V1="cos(v)",
    V2="1.5*sin(v)",
    u_range=(0, 1.5),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"c": 0.5},
)


@pytest.fixture(scope="module")
def user() -> gs.GoursatSurface:
    return gs.GoursatSurface(**USER)


def test_parameters_check_names_values_and_bounds() -> None:
    fam = banana_family()
    with pytest.raises(ParameterValueError, match=r"\['R1', 'b', 'd'\] \(no default\)"):
        fam.values({})
    with pytest.raises(ParameterValueError, match="Did you mean 'alpha2'"):
        fam.values({"R1": 1.0, "b": 1.0, "d": 10.0, "alpha": 0.5})
    with pytest.raises(RangeError, match=r"alpha1: expected a finite number in \(0, 1.5708\)"):
        fam.values({"R1": 1.0, "b": 1.0, "d": 10.0, "alpha1": 2.0})
    with pytest.raises(ParameterValueError, match="R1: expected a finite number > 0"):
        fam.values({"R1": "big", "b": 1.0, "d": 10.0})
    with pytest.raises(RangeError, match="Did you mean 'tangent'"):
        fam.values({"R1": 1.0, "b": 1.0, "d": 10.0, "fold": "tangnet"})
    v = fam.values({"R1": 1.0, "b": 0.5, "d": 20})
    assert v == {
        "R1": 1.0,
        "alpha1": 0.54,
        "alpha2": 0.37,
        "b": 0.5,
        "c": 10.0,
        "d": 20.0,
        "v0": 0.94,
        "fold": "tangent",
    }
    assert fam.differentiable == ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")


def test_family_of_names_surfaces_and_families(user: gs.GoursatSurface) -> None:
    assert family_of("banana").name == "banana"
    fam = family_of(user)
    assert fam.parameter_names == ("c",) and fam.values({}) == {"c": 0.5}
    assert family_of(fam) is fam
    with pytest.raises(ParameterValueError, match="Did you mean 'banana'"):
        family_of("bananna")


def test_a_user_surface_member_is_with_params_and_its_energy_gradient_is_exact(user: gs.GoursatSurface) -> None:
    fam = surface_family(user)
    h = 0.3
    m = fam.build({"c": 0.4})
    ref = user.with_params(c=0.4)
    assert fam.evaluate(m, "total", h) == (float(ref.total_energy(h)),)  # the same calls: bit for bit
    opts = gs.Options(rtol=1e-12)
    E, dE_dh, dE_dp = fam.gradient(m, "total", h, opts)
    assert E == pytest.approx(float(ref.total_energy(h, rtol=1e-12)), rel=1e-12)

    def energy(c: float) -> float:
        return float(user.with_params(c=c).total_energy(h, rtol=1e-13))

    d = 1e-4
    cd = [(energy(0.4 + k * d) - energy(0.4 - k * d)) / (2 * k * d) for k in (1, 2)]
    assert dE_dp["c"] == pytest.approx((4 * cd[0] - cd[1]) / 3, rel=1e-7)  # Richardson, independent of the kernels
    assert dE_dh == pytest.approx(float(ref.actuation_force(h, rtol=1e-12)), rel=1e-10)
    assert fam.gradient(m, "total", h, opts, wrt=())[2] == {}
    assert fam.evaluate(m, "h_max", None) == (ref.h_max,)
    (a,) = fam.evaluate(m, "fold_angles", h)
    assert a == pytest.approx(float(ref.fold_angle(0, 0.0, h)), rel=1e-14)


@pytest.mark.slow
def test_banana_members_and_gradients_are_the_shells() -> None:
    fam = banana_family()
    point = {"R1": 1.0, "alpha1": 0.7752, "alpha2": 0.5, "b": 1.0, "d": 10.0, "fold": "tangent"}
    sh = fam.build(point)
    ref = gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94, fold="tangent")
    h = 0.26
    assert fam.evaluate(sh, "opening", h) == (ref.opening_area(h, normalised=True),)
    assert fam.evaluate(sh, "volume", h) == (ref.volume(),)
    v, dh, dp = fam.gradient(sh, "opening", h, wrt=("alpha1", "d"))
    S, dS_dh, dS_dp = ref.opening_area(h, normalised=True, grad=True)
    assert (v, dh) == (S, dS_dh) and dp == {"alpha1": dS_dp["alpha1"], "d": dS_dp["d"]}
    Vol, dV = ref.volume(grad=True)
    assert fam.gradient(sh, "volume", None) == (Vol, 0.0, dV)
    E, dE_dh, dE_dp = fam.gradient(sh, "total", h, wrt=("v0",))
    assert (E, dE_dh, dE_dp["v0"]) == pytest.approx(
        ref.total_energy(h, grad=True, wrt=("v0",))[:2] + (ref.total_energy(h, grad=True)[2]["v0"],), rel=1e-12
    )


def test_a_quantity_without_gradient_and_an_unknown_one_say_so(user: gs.GoursatSurface) -> None:
    fam = surface_family(user)
    with pytest.raises(ParameterValueError, match="with an exact gradient"):
        fam.gradient(user, "isometry", 0.1)
    with pytest.raises(ParameterValueError, match="Did you mean 'total'"):
        fam.quantity("totl")


def test_a_user_quantity_with_its_gradient(user: gs.GoursatSurface) -> None:
    def height(s: gs.GoursatSurface, h: float) -> float:
        """z of the top edge at the middle of the profile."""
        return float(s.points(1.0, 1.0, h)[2])

    fam = surface_family(user).with_quantity(gs.user_quantity("height", height))
    assert fam.evaluate(user, "height", 0.2) == (float(user.z(1.0, 0.2)),)
    assert fam.evaluate(user, height, 0.2) == fam.evaluate(user, "height", 0.2)  # a callable directly


# --- a new family in a few lines (docs/architecture.md shows the same) ---------------------------------------
@dataclass(frozen=True)
class Torus(Family):
    """Tori of tube radius r about a circle of radius 2 (one parameter, one quantity of its own)."""

    def build(self, values):
        r = self.values(values)["r"]
        return gs.GoursatSurface(
            U1=f"2 + {r!r}*cos(u)", U2=f"{r!r}*sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 1), v_range=(-1, 1)
        )


TORUS = Torus(
    "torus",
    (Parameter("r", default=0.5, lower=0.0, upper=2.0),),
    {
        "outer": Quantity("outer", ("x_max",), lambda s, h, o: (float(s.points(0.0, 0.0, h)[0]),)),
    },
)


def test_a_new_family_in_a_few_lines() -> None:
    gs.register_family("torus", lambda: TORUS)
    fam = family_of("torus")
    s = fam.build({"r": 0.25})
    assert fam.evaluate(s, "outer", 0.0) == pytest.approx((2.25,), rel=1e-14)  # U1(0) = 2 + r at rest, V1(0) = 1
    with pytest.raises(RangeError, match="r: expected a finite number in"):
        fam.build({"r": 3.0})
    assert math.isclose(fam.h_max(s), 4 / math.tan(1.0) ** 2, rel_tol=1e-12)  # V2'^2 / V1'^2 at v = 1
    assert np.isfinite(fam.evaluate(s, "outer", 0.5)[0])

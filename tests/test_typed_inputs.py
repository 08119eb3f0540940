"""Bad input gets a typed error, never a bare Python error or a silent wrong number.

Empty arrays give empty results of the broadcast shape without running a kernel;
shapes that do not broadcast, complex numbers, strings, None and bools are typed
errors; huge ranges and overflowing banana parameters are RangeErrors; V2' = 0
at a v end is a DegenerateSurfaceError; the normal and the exported fields are
finite at h = h_max; a surface with h_max = inf gets a finite default h grid.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym import errors as E
from goursat_sym.app import plots
from goursat_sym.app.meshing import mesh_fields
from goursat_sym.model.families.banana import Banana
from goursat_sym.model.piece import MAX_BOUND, check_range
from goursat_sym.runtime.kernels import Kernels
from goursat_sym.runtime.roots import brentq

#: The README surface (tests/conftest.py FOLD_U3; test modules do not import conftest, which is two modules here).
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
README_BANANA = dict(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")


@pytest.fixture(scope="module")
def shell() -> Banana:
    return gs.banana(**README_BANANA)


# ------------------------------------------------------------------ empty input
def _no_kernels(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("a kernel ran for an empty input")

    monkeypatch.setattr(Kernels, "__call__", refuse)
    monkeypatch.setattr(Kernels, "rows", refuse)


@pytest.mark.parametrize(
    "u, v, h",
    [
        (np.array([]), 0.3, 0.5),
        (0.5, 0.3, np.array([])),
        (np.zeros((0, 2)), 0.3, 0.5),
        (np.zeros((4, 0)), np.zeros((1, 1)), 0.0),
        (np.zeros((0, 1)), np.array([0.1, 0.2, 0.3]), np.zeros((0, 3))),
    ],
)
def test_empty_input_gives_empty_output_of_the_broadcast_shape(
    fold_u3: gs.GoursatSurface, monkeypatch: pytest.MonkeyPatch, u: Any, v: Any, h: Any
) -> None:
    """Before: a bare AssertionError (points, theta, z, normal)."""
    s = fold_u3
    s.points(0.5, 0.3, 0.5), s.normal(0.5, 0.3, 0.5)  # built and warm before kernels are refused
    _no_kernels(monkeypatch)
    calls = {  # name: (result as a tuple of arrays, the arguments it broadcasts, trailing shape)
        "points": (lambda: (s.points(u, v, h),), (u, v, h), (3,)),
        "normal": (lambda: (s.normal(u, v, h),), (u, v, h), (3,)),
        "curvatures": (lambda: tuple(s.curvatures(u, v, h)), (u, v, h), ()),
        "second_form": (lambda: s.second_form(u, v, h), (u, v, h), ()),
        "first_form": (lambda: s.first_form(u, v), (u, v), ()),
        "area_element": (lambda: (s.area_element(u, v),), (u, v), ()),
        "theta": (lambda: (s.theta(u, h),), (u, h), ()),
        "z": (lambda: (s.z(v, h),), (v, h), ()),
        "fold_angle": (lambda: (s.fold_angle(0, v, h),), (v, h), ()),
    }
    tested = 0
    for name, (call, args, tail) in calls.items():
        shape = np.broadcast_shapes(*(np.shape(a) for a in args))
        if math.prod(shape):
            continue  # not empty: kernels run
        out = call()
        assert all(x.shape == shape + tail for x in out), name
        tested += 1
    assert tested >= 4


def test_empty_input_is_still_checked(fold_u3: gs.GoursatSurface) -> None:
    """Emptiness does not skip the checks: a bad companion argument or a mismatch still raises."""
    with pytest.raises(E.DeformationError, match="finite"):
        fold_u3.points(np.array([]), 0.3, math.nan)
    with pytest.raises(E.DomainError, match=r"u \(0,\), v \(2,\)"):
        fold_u3.points(np.array([]), [0.1, 0.2], 0.5)


# ------------------------------------------------------------ shapes and dtypes
@pytest.mark.parametrize(
    "call",
    [
        lambda s: s.points([0.1, 0.2], [0.1, 0.2, 0.3], 0.5),
        lambda s: s.normal([0.1, 0.2], 0.3, [0.1, 0.2, 0.3]),
        lambda s: s.theta([0.1, 0.2], [0.1, 0.2, 0.3]),
        lambda s: s.curvatures([0.1, 0.2], [0.1, 0.2, 0.3], 0.5),
        lambda s: s.fold_angle(0, [0.1, 0.2], [0.1, 0.2, 0.3]),
    ],
)
def test_broadcast_mismatch_is_a_domain_error_naming_the_shapes(fold_u3: gs.GoursatSurface, call: Any) -> None:
    with pytest.raises(E.DomainError, match=r"broadcast.*\(2,\).*\(3,\)"):
        call(fold_u3)


@pytest.mark.parametrize(
    "bad, what",
    [
        (0.5 + 1j, "complex"),
        (complex(0.5, 0.0), "complex"),
        (np.array([0.5 + 0j]), "complex128"),
        ("0.5", "str"),
        (np.array(["0.5"]), "<U3"),
        (None, "NoneType"),
        ([0.5, None], r"list \[0.5, None\]"),
        ([0.5, "a"], "list"),
        (True, "bool"),
        (np.array([True]), "bool"),
        (10**400, "int"),
        ([[0.5], [0.5, 0.6]], "list"),
    ],
)
def test_non_real_coordinates_are_refused_never_cast(fold_u3: gs.GoursatSurface, bad: Any, what: str) -> None:
    """Before: a complex array lost its imaginary part (a result, a NumPy warning), '0.5' and True were numbers."""
    for call in (
        lambda: fold_u3.points(bad, 0.3, 0.5),
        lambda: fold_u3.curvatures(bad, 0.3, 0.5),
        lambda: fold_u3.theta(bad, 0.5),
        lambda: fold_u3.z(bad, 0.5),
    ):
        with pytest.raises(E.DomainError, match=f"expected real numbers.*{what}") as exc:
            call()
        assert isinstance(exc.value, ValueError)
    with pytest.raises(E.DeformationError, match="expected real numbers"):
        fold_u3.points(0.5, 0.3, bad)


def test_complex_message_says_it_is_not_cut(fold_u3: gs.GoursatSurface) -> None:
    with pytest.raises(E.DomainError, match=r"not cut to its real part \(np.real"):
        fold_u3.normal(np.array([0.5 + 1e-3j]), 0.3, 0.5)


def test_object_and_integer_arrays_of_reals_are_numbers(fold_u3: gs.GoursatSurface) -> None:
    ref = fold_u3.points(np.array([0.0, 1.0]), 0.3, 0.5)
    assert np.allclose(fold_u3.points(np.array([0, 1], dtype=object), 0.3, 0.5), ref, rtol=1e-14, atol=1e-14)
    assert np.allclose(fold_u3.points(np.array([0, 1]), 0.3, 0.5), ref, rtol=1e-14, atol=1e-14)
    assert np.allclose(fold_u3.points(np.array(0.0), 0.3, 0.5), ref[0], rtol=1e-14, atol=1e-14)


def test_scalar_only_arguments(fold_u3: gs.GoursatSurface, shell: Banana) -> None:
    with pytest.raises(E.DeformationError, match=r"mesh h: expected one number, got an array of shape \(2,\)"):
        fold_u3.mesh(np.array([0.1, 0.2]), 4, 4)
    with pytest.raises(E.DeformationError, match="isometry_report h0"):
        fold_u3.isometry_report(0.1, 4, 4, h0=np.array([0.0, 0.1]))
    with pytest.raises(E.DeformationError, match="trace h: expected one finite real number"):
        shell.trace(np.array([0.1, 0.2]))
    with pytest.raises(E.DomainError, match="trace n"):
        shell.trace(0.1, n="many")
    with pytest.raises(E.DomainError, match="rest_fold_angles v"):
        shell.rest_fold_angles(np.array([0.0, 0.1]))
    for lam in (np.array([0.95, 0.96]), "0.95", None, 0.9 + 0j, math.nan):
        with pytest.raises(E.RangeError, match="lambda: expected one finite real number"):
            shell.seal(lam)
    with pytest.raises(E.FoldError, match="fold index"):
        fold_u3.fold_angle(True, 0.0, 0.1)


@pytest.mark.parametrize(
    "kw, match",
    [(dict(B=True), "B: expected a finite real number"), (dict(sigma=None), "sigma: expected a finite real number")],
)
def test_material_arguments_refuse_bool_and_none(fold_u3: gs.GoursatSurface, kw: dict, match: str) -> None:
    with pytest.raises(E.EnergyError, match=match):
        fold_u3.fold_energy(0.1, **kw)


def test_wrt_that_is_not_a_name(fold_u3: gs.GoursatSurface) -> None:
    with pytest.raises(E.GradientError, match="not free: 3"):
        fold_u3.total_energy(0.1, grad=True, wrt=3)


def test_grad_on_a_surface_without_params(fold_u3: gs.GoursatSurface) -> None:
    """Before: a KernelError (a zero-column sensitivity family printed as ``return (,)``)."""
    E_, dE_dh, dE_dp = fold_u3.total_energy(0.1, grad=True, rtol=1e-9)
    assert dE_dp == {}
    assert E_ == pytest.approx(fold_u3.total_energy(0.1, rtol=1e-9), rel=1e-8)
    assert dE_dh == pytest.approx(fold_u3.actuation_force(0.1, rtol=1e-9), rel=1e-8)


# ------------------------------------------------------------------- ranges
def test_range_bounds() -> None:
    assert check_range((0.0, MAX_BOUND), "u_range") == (0.0, MAX_BOUND)
    for bad in ((0.0, 1.1 * MAX_BOUND), (-1e308, 1e308), (0, 10**400), (0.0, np.complex128(1.0))):
        with pytest.raises(E.RangeError):
            check_range(bad, "u_range")


def test_huge_u_range_is_a_range_error() -> None:
    """Before: a ZeroDivisionError in Brent's method during the domain checks."""
    with pytest.raises(E.RangeError, match=r"u_range: expected bounds within \+-1e\+150"):
        gs.GoursatSurface(**{**FOLD_U3, "u_range": (0, 1e308)})


def test_brentq_bisects_where_the_interpolation_divides_by_zero() -> None:
    """On a bracket of width 1e200 the slopes' product underflows to 0 (a ZeroDivisionError before); C bisects there."""
    x = brentq(lambda t: (t / 1e200) ** 3 - 0.1, 0.0, 1e200, xtol=1e-15)
    assert x / 1e200 == pytest.approx(0.1 ** (1 / 3), rel=1e-15)


# ------------------------------------------------------------------- banana
@pytest.mark.parametrize("name", ["R1", "alpha1", "d", "v0"])
@pytest.mark.parametrize("bad", ["x", "1.0", None, [1.0], True, 1.0 + 1j, np.array([1.0, 2.0])])
def test_banana_parameter_that_is_not_a_number(name: str, bad: Any) -> None:
    with pytest.raises(E.ParameterValueError, match=f"banana {name}: expected a real number"):
        gs.banana(**{**README_BANANA, name: bad})


@pytest.mark.parametrize("kw", [dict(d=1e308), dict(c=1e-308), dict(c=1e200), dict(R1=1e100, c=1e50), dict(v0=1e-120)])
def test_banana_overflowing_scales_are_range_errors(kw: dict) -> None:
    """Before: d = 1e308 gave h_max = inf and lambda_max = nan; c = 1e200 an OverflowError."""
    with pytest.raises(E.RangeError, match="between 1e-100 and 1e100"):
        gs.banana(**{**README_BANANA, **kw})


def test_banana_lambda_max_depends_on_v0_only() -> None:
    """lambda(h) depends on h c^2 / d^2 alone and h_max = d^2 / (c^2 tan^2 v0): lambda_max is the same for any c, d."""
    ref = gs.banana(**README_BANANA).lambda_max
    for kw in (dict(d=1e20), dict(c=1e-15, d=1e15)):
        assert gs.banana(**{**README_BANANA, **kw}).lambda_max == pytest.approx(ref, rel=1e-12)


def test_banana_section_methods_take_arrays_of_h(shell: Banana) -> None:
    """Before: a TypeError ("only 0-dimensional arrays ...") for opening_area and vertical_deformation."""
    from scipy.integrate import quad

    hs = np.array([[0.0, 0.1], [0.26, 0.5]])
    lam = shell.vertical_deformation(hs)
    assert lam.shape == (2, 2)
    c, d, v0 = shell.c, shell.d, shell.v0
    for h, got in zip(hs.ravel(), lam.ravel()):
        ref = quad(
            lambda t, h=h: math.sqrt(max(d * d * math.cos(t) ** 2 - h * c * c * math.sin(t) ** 2, 0.0)),
            0,
            v0,
            epsabs=0,
            epsrel=1e-13,
        )[0] / (d * math.sin(v0))
        assert got == pytest.approx(ref, rel=1e-12)
    dS = shell.opening_area(hs[1], normalised=True)
    assert dS.shape == (2,)
    assert dS[0] == pytest.approx(shell.opening_area(0.26, normalised=True), rel=1e-14)
    assert isinstance(shell.opening_area(0.26), float) and isinstance(shell.vertical_deformation(0.26), float)
    assert shell.opening_area(np.array([])).shape == (0,)


# ------------------------------------------------------------ V2' = 0 at a v end
@pytest.mark.parametrize(
    "V2, v_range, end",
    [("sin(v)", (-math.pi / 2, math.pi / 2), "v_range[0]"), ("2*sin(v)", (-1.0, math.pi / 2), "v_range[1]")],
)
def test_v2_slope_zero_at_a_v_end(V2: str, v_range: tuple[float, float], end: str) -> None:
    """Before: accepted, with h_max = 1.5e-32 (rounding of cos(pi/2))."""
    with pytest.raises(E.DegenerateSurfaceError, match=rf"zero to rounding.*at the v end v=.*\({re.escape(end)}\)"):
        gs.GoursatSurface(**{**FOLD_U3, "V2": V2, "v_range": v_range})


def test_v2_slope_small_but_real_is_accepted() -> None:
    s = gs.GoursatSurface(**{**FOLD_U3, "U3": 0, "V2": "sin(v)", "v_range": (-1.0, math.pi / 2 - 1e-3)})
    assert s.h_max == pytest.approx(math.tan(1e-3) ** 2, rel=1e-9)  # V2'^2 / V1'^2 = cot^2 v at the end


# ------------------------------------------------------------ the edge h = h_max
def test_normal_at_h_max_on_the_v_ends_is_the_vertical_limit(shell: Banana) -> None:
    """At h_max the kernel's sqrt(V2'^2 - h V1'^2) rounds to sqrt(-7e-15) at v = +-v0: the export normal was NaN."""
    s = shell.surface
    hm = s.h_max
    uu = np.linspace(*s.u_range, 7)
    for v_end in s.v_range:
        vv = np.full(uu.shape, v_end)
        n = s.normal(uu, vv, hm)
        near = s.normal(uu, vv, hm * (1 - 1e-12))
        assert np.all(np.isfinite(n)) and np.max(np.abs(n - near)) < 1e-5  # the limit h -> h_max
        sign = np.sign(n[:, 2])
        assert np.allclose(n, np.stack([0 * sign, 0 * sign, sign], axis=1), atol=1e-15)
        assert np.allclose(s.shape.unit_normal(hm, uu, vv), n, atol=1e-15)  # the export path agrees


def test_exported_fields_at_h_max_have_no_nan(shell: Banana) -> None:
    F = mesh_fields(shell, shell.h_max, 16, 12, mirror=True, caps=True)
    assert not any(np.isnan(x).any() for x in F.values())
    assert np.allclose(np.linalg.norm(F["normal"], axis=1), 1.0)


# ------------------------------------------------------------- h_max = inf
def test_default_h_grid_is_finite_where_h_max_is_infinite() -> None:
    s = gs.GoursatSurface(**{**FOLD_U3, "U3": 0, "V1": "1"})
    assert s.h_max == math.inf
    hs = plots.default_h_grid(s)
    assert hs.size == 50 and np.all(np.isfinite(hs)) and hs[-1] == plots.DEFAULT_H_SPAN
    fin = gs.GoursatSurface(**FOLD_U3)
    assert plots.default_h_grid(fin)[-1] == pytest.approx(0.99 * fin.h_max, rel=1e-15)


def test_a_cast_overflow_is_a_typed_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """An array that cannot become float64 gets the caller's typed error, naming the input."""
    from goursat_sym.runtime import validate

    class Overflowing:
        def astype(self, dtype: Any, copy: bool = True) -> Any:
            raise OverflowError("too large")

    monkeypatch.setattr(validate, "real_dtype", lambda x: Overflowing())
    with pytest.raises(E.DomainError, match=r"u: expected numbers within the float range, got int 7\. Pass floats\."):
        validate.as_real_array(7, "u")

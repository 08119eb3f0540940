"""Fitting a family to measured points: exact shape derivatives, recovery of known parameters
and h, clouds with and without a rigid motion and noise, scans from files, the CLI, the typed errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app.fit import FitResult, fit, read_scan
from goursat_sym.app.fit.rigid import d_rotate, d_rotate_back, rotation
from goursat_sym.errors import FitError, GradientError
from goursat_sym.model.families import Family, Parameter, family_of
from goursat_sym.runtime.motion import Motion
from goursat_sym.runtime.shape_gradient import shape_sensitivity, tangents

#: A one-parameter surface (no fold, no zero of w on u_range).
SHELL = dict(
    U1="1.2 + c*cos(u)",
    U2="sin(u)*(1 + 0.2*cos(u))",
    V1="cos(v)",
    V2="1.5*sin(v)",
    u_range=(0, 1.5),
    v_range=(-1, 1),
    params={"c": 0.3},
)
TRUTH = {"c": 0.37, "h": 0.41}
START = {"c": 0.5, "h": 0.3}
OMEGA, SHIFT = np.array([0.05, -0.08, 0.1]), np.array([0.1, -0.05, 0.2])


@pytest.fixture(scope="module")
def shell() -> gs.GoursatSurface:
    return gs.GoursatSurface(**SHELL)


def _uv(n: int, seed: int = 0, s: dict = SHELL) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(*s["u_range"], n), rng.uniform(*s["v_range"], n)


def _target(shell: gs.GoursatSurface, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return shell.with_params(c=TRUTH["c"]).points(u, v, TRUTH["h"])


def _richardson(f, x: float, d: float) -> np.ndarray:
    D = lambda e: (f(x + e) - f(x - e)) / (2 * e)  # noqa: E731
    return (4 * D(d / 2) - D(d)) / 3


# ------------------------------------------------------------------ exact shape derivatives
def _check_sensitivity(s: gs.GoursatSurface, u: np.ndarray, v: np.ndarray, h: float, tol: float = 1e-8) -> None:
    fam = family_of(s)
    d_h, d_x = shape_sensitivity(s.compiled, fam.motion(s), u, v, h)
    ref = _richardson(lambda x: s.points(u, v, x), h, 1e-3)
    assert np.max(np.abs(d_h - ref)) <= tol * np.max(np.abs(ref))
    for k, p in enumerate(fam.motion(s).names):
        ref = _richardson(lambda x, p=p: s.with_params(**{p: x}).points(u, v, h), s.params[p], 1e-3)
        assert np.max(np.abs(d_x[k] - ref)) <= tol * max(np.max(np.abs(ref)), 1.0), p


def test_shape_derivatives_in_c_and_h_match_differences(shell: gs.GoursatSurface) -> None:
    u, v = _uv(40)
    _check_sensitivity(shell, u, v, 0.3)


def test_tangents_match_differences(shell: gs.GoursatSurface) -> None:
    u, v = _uv(40, 1)
    T = tangents(shell.compiled, u, v, 0.3)
    assert np.max(np.abs(T.S - shell.points(u, v, 0.3))) == 0.0
    assert np.max(np.abs(T.S_u - _richardson(lambda x: shell.points(x, v, 0.3), u, 1e-4))) < 1e-9
    assert np.max(np.abs(T.S_v - _richardson(lambda x: shell.points(u, x, 0.3), v, 1e-4))) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize(
    "kw",
    [
        dict(
            U1="a + cos(u)",
            U2="b*sin(u)",
            V1="cos(v)",
            V2="2*sin(v)",
            u_range=(0, 2),
            v_range=(-1, 1),
            folds=(1.0,),
            params={"a": 2.0, "b": 1.0},
        ),  # a fold, two parameters
        dict(
            U1="a + cos(u)",
            U2="sin(u)",
            V1="cos(k*v)",
            V2="2*sin(v)",
            u_range=(0, 2),
            v_range=(0.2, 1),
            params={"a": 2.0, "k": 1.1},
        ),  # z anchored at v_range[0]
        dict(
            U1="a + cos(u)",
            U2="sin(u)",
            V1="cos(v)",
            V2="2*sin(v)",
            u_range=(0, 3),
            v_range=(-1, 1),
            folds="tangent",
            params={"a": 2.0},
        ),  # a fold that moves with a
    ],
    ids=["fold", "anchor", "tangent-fold"],
)
def test_shape_derivatives_on_other_surfaces(kw: dict) -> None:
    s = gs.GoursatSurface(**kw)
    u, v = _uv(30, 2, kw)
    _check_sensitivity(s, u, v, 0.2)


@pytest.mark.slow
def test_shape_derivative_in_h_with_U3(fold_u3: gs.GoursatSurface) -> None:
    u, v = _uv(30, 3, dict(u_range=(0, 2), v_range=(-1, 1)))
    _check_sensitivity(fold_u3, u, v, 0.5)


#: Parameters in U1 and U3 (U3 != 0), a fold: dS/dp needs U3_p, f_u,p and the turn of Gamma with theta_p.
U3P = dict(
    U1="2 + a*cos(u)",
    U2="sin(u)",
    U3="b*u",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0, 2),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"a": 1.0, "b": 0.3},
)
U3P_TRUTH, U3P_START = {"a": 1.1, "b": 0.35, "h": 0.45}, {"a": 1.0, "b": 0.3, "h": 0.3}


@pytest.fixture(scope="module")
def u3p() -> gs.GoursatSurface:
    return gs.GoursatSurface(**U3P)


@pytest.mark.parametrize("h", [0.0, 0.5])
def test_shape_derivatives_in_params_with_U3(u3p: gs.GoursatSurface, h: float) -> None:
    u, v = _uv(30, 16, U3P)
    if h > 0:
        _check_sensitivity(u3p, u, v, h, tol=1e-9)
        return
    _, d_x = shape_sensitivity(u3p.compiled, family_of(u3p).motion(u3p), u, v, h)  # h = 0: no h difference
    for k, p in enumerate(("a", "b")):
        ref = _richardson(lambda x, p=p: u3p.with_params(**{p: x}).points(u, v, h), u3p.params[p], 1e-3)
        assert np.max(np.abs(d_x[k] - ref)) <= 1e-9 * np.max(np.abs(ref)), p


def test_U3_term_follows_a_moving_fold_and_lower_end() -> None:
    """The Leibniz terms of int_{u0}^{u} U3 Gamma: U3 Gamma jumps at the fold (eps flips) and is not 0 at u0."""
    kw = {**U3P, "u_range": (0.2, 2.0)}
    s = gs.GoursatSurface(**kw)
    u, v = _uv(30, 17, kw)
    motion = Motion(
        ("fold", "u0"),
        np.zeros((2, 2)),
        np.zeros((2, 0)),
        np.array([[0.0, 0.0], [1.0, 0.0]]),
        np.zeros((2, 2)),
        np.array([[1.0], [0.0]]),
    )
    _, d_x = shape_sensitivity(s.compiled, motion, u, v, 0.5)
    for k, rebuilt in enumerate((lambda x: {"folds": (x,)}, lambda x: {"u_range": (x, 2.0)})):
        ref = _richardson(
            lambda x, r=rebuilt: gs.GoursatSurface(**{**kw, **r(x)}).points(u, v, 0.5), (1.0, 0.2)[k], 1e-3
        )
        assert np.max(np.abs(d_x[k] - ref)) <= 1e-9 * np.max(np.abs(ref)), motion.names[k]


@pytest.mark.slow
@pytest.mark.parametrize("fold", ["jun1", "tangent"])
def test_banana_shape_derivatives_follow_its_motion(fold: str) -> None:
    fam = family_of("banana")
    vals = dict(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94, fold=fold)
    sh = fam.build(vals)
    s = sh.surface
    rng = np.random.default_rng(4)
    u, v, h = rng.uniform(0, 0.9 * s.u_range[1], 30), rng.uniform(-0.8, 0.8, 30), 0.26
    motion = fam.motion(sh)
    d_h, d_x = shape_sensitivity(s.compiled, motion, u, v, h)
    ref = _richardson(lambda x: s.points(u, v, x), h, 1e-3)
    assert np.max(np.abs(d_h - ref)) <= 1e-8 * np.max(np.abs(ref))
    for k, p in enumerate(motion.names):
        ref = _richardson(lambda x, p=p: fam.build({**vals, p: x}).surface.points(u, v, h), vals[p], 1e-4)
        assert np.max(np.abs(d_x[k] - ref)) <= 1e-8 * max(np.max(np.abs(ref)), 1.0), p
    assert np.max(np.abs(d_x[motion.names.index("v0")])) == 0.0  # v0 only moves the v ends


def test_rigid_motion_derivatives_match_differences() -> None:
    rng = np.random.default_rng(5)
    a, w = rng.standard_normal((7, 3)), np.array([0.3, -0.2, 0.5])
    for fn, exact in ((lambda w: a @ rotation(w).T, d_rotate(w, a)), (lambda w: a @ rotation(w), d_rotate_back(w, a))):
        ref = np.stack(
            [_richardson(lambda x, k=k, fn=fn: fn(w + x * np.eye(3)[k]), 0.0, 1e-3) for k in range(3)], axis=-1
        )
        assert np.max(np.abs(exact - ref)) < 1e-10
    Q = rotation(w)
    assert np.max(np.abs(Q @ Q.T - np.eye(3))) < 1e-15 and abs(np.linalg.det(Q) - 1) < 1e-15


# ------------------------------------------------------------------ recovery
def test_points_with_uv_recover_c_and_h_to_1e8(shell: gs.GoursatSurface) -> None:
    u, v = _uv(30)
    r = fit(shell, _target(shell, u, v), uv=(u, v), wrt=("c", "h"), start=START)
    assert isinstance(r, FitResult) and r.fitted == ("c", "h")
    assert abs(r.values["c"] - TRUTH["c"]) < 1e-8 and abs(r.values["h"] - TRUTH["h"]) < 1e-8
    assert r.rms < 1e-12 and r.residuals.shape == (30, 3)
    assert np.allclose(r.member.points(u, v, r.values["h"]), _target(shell, u, v), atol=1e-10)


def test_a_small_cloud_recovers_c_and_h(shell: gs.GoursatSurface) -> None:
    u, v = _uv(100, 6)
    r = fit(shell, _target(shell, u, v), start=START)
    assert abs(r.values["c"] - TRUTH["c"]) < 1e-8 and abs(r.values["h"] - TRUTH["h"]) < 1e-8
    assert r.residuals.shape == (100,) and np.max(r.distances) < 1e-12


@pytest.mark.slow
def test_a_2000_point_cloud_recovers_c_and_h_to_1e5(shell: gs.GoursatSurface) -> None:
    u, v = _uv(2000, 7)
    r = fit(shell, _target(shell, u, v), start=START)
    assert abs(r.values["c"] - TRUTH["c"]) < 1e-5 and abs(r.values["h"] - TRUTH["h"]) < 1e-5
    # the foot points are the points' own coordinates (each is on the surface, and nearest to itself)
    assert np.max(np.abs(r.uv[0] - u)) < 1e-7 and np.max(np.abs(r.uv[1] - v)) < 1e-7


@pytest.mark.slow
def test_a_moved_cloud_recovers_the_shape_and_the_motion(shell: gs.GoursatSurface) -> None:
    u, v = _uv(2000, 8)
    X = _target(shell, u, v) @ rotation(OMEGA).T + SHIFT
    r = fit(shell, X, start=START, rigid=True)
    assert abs(r.values["c"] - TRUTH["c"]) < 1e-5 and abs(r.values["h"] - TRUTH["h"]) < 1e-5
    assert np.max(np.abs(r.rigid.rotation - OMEGA)) < 1e-5 and np.max(np.abs(r.rigid.translation - SHIFT)) < 1e-5
    assert np.max(np.abs(r.rigid.apply(r.member.points(u, v, r.values["h"])) - X)) < 1e-8


@pytest.mark.slow
def test_with_1e4_noise_the_standard_errors_cover_the_truth(shell: gs.GoursatSurface) -> None:
    u, v = _uv(2000, 9)
    rng = np.random.default_rng(10)
    X = _target(shell, u, v) @ rotation(OMEGA).T + SHIFT + 1e-4 * rng.standard_normal((2000, 3))
    r = fit(shell, X, start=START, rigid=True)
    truth = {**TRUTH, **dict(zip(("rot_x", "rot_y", "rot_z"), OMEGA)), **dict(zip(("t_x", "t_y", "t_z"), SHIFT))}
    for n in r.fitted:
        assert abs(r.value(n) - truth[n]) <= 3 * r.stderr[n], (n, r.value(n), truth[n], r.stderr[n])
        assert 1e-6 < r.stderr[n] < 1e-3  # noise 1e-4 on 2000 points: ~1e-4 / sqrt(2000) times O(1)
    assert r.rms == pytest.approx(1e-4, rel=0.1)  # the normal component of the noise


def test_points_with_uv_recover_the_params_of_a_surface_with_U3(u3p: gs.GoursatSurface) -> None:
    u, v = _uv(30, 18, U3P)
    X = u3p.with_params(a=U3P_TRUTH["a"], b=U3P_TRUTH["b"]).points(u, v, U3P_TRUTH["h"])
    r = fit(u3p, X, uv=(u, v), start=U3P_START)
    assert r.fitted == ("a", "b", "h") and r.rms < 1e-12
    for n, x in U3P_TRUTH.items():
        assert abs(r.values[n] - x) < 1e-8, n


@pytest.mark.slow
def test_a_cloud_recovers_the_params_of_a_surface_with_U3(u3p: gs.GoursatSurface) -> None:
    u, v = _uv(1000, 19, U3P)
    X = u3p.with_params(a=U3P_TRUTH["a"], b=U3P_TRUTH["b"]).points(u, v, U3P_TRUTH["h"])
    r = fit(u3p, X, start=U3P_START)
    for n, x in U3P_TRUTH.items():
        assert abs(r.values[n] - x) < 1e-5, n
    assert np.max(r.distances) < 1e-8


@pytest.mark.slow
def test_a_cloud_on_a_folded_surface_settles_on_the_crease() -> None:
    s = gs.GoursatSurface(**{**SHELL, "folds": (0.7,)})
    u, v = _uv(400, 11)
    u[:20] = 0.7  # points on the fold line: their foot points sit on the crease
    X = s.with_params(c=TRUTH["c"]).points(u, v, TRUTH["h"])
    r = fit(s, X, start=START)
    assert abs(r.values["c"] - TRUTH["c"]) < 1e-8 and abs(r.values["h"] - TRUTH["h"]) < 1e-8


@pytest.mark.slow
def test_banana_points_with_uv_recover_alpha2_b_and_h() -> None:
    fam = family_of("banana")
    base = dict(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94, fold="tangent")
    truth = {"alpha2": 0.52, "b": 1.05, "h": 0.2}
    sh = fam.build({**base, "alpha2": truth["alpha2"], "b": truth["b"]})
    rng = np.random.default_rng(12)
    u, v = rng.uniform(0, 0.9 * sh.surface.u_range[1], 40), rng.uniform(-0.9, 0.9, 40)
    X = sh.surface.points(u, v, truth["h"])
    r = fit(fam, X, uv=(u, v), wrt=("alpha2", "b", "h"), start={**base, "h": 0.25})
    for n, x in truth.items():
        assert abs(r.values[n] - x) < 1e-8, n
    with pytest.raises(FitError, match="v0 cannot be determined") as exc:  # v0 moves the v ends, not the points
        fit(fam, X, uv=(u, v), wrt=("v0", "h"), start={**base, "h": 0.25})
    assert exc.value.undetermined == ("v0",)


# ------------------------------------------------------------------ files and the CLI
@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["ply", "stl", "obj"])
def test_a_cloud_read_from_an_exported_mesh(shell: gs.GoursatSurface, tmp_path: Path, fmt: str) -> None:
    from goursat_sym.app.export import write_mesh

    path = write_mesh(shell.with_params(c=TRUTH["c"]), tmp_path / f"scan.{fmt}", h=TRUTH["h"], n_u=30, n_v=30)
    scan = read_scan(path)
    assert scan.points.shape == (900, 3) and scan.triangles is not None and scan.triangles.max() == 899
    r = fit(shell, path, start=START)
    tol = 1e-5 if fmt == "stl" else 1e-8  # STL stores float32 coordinates
    assert abs(r.values["c"] - TRUTH["c"]) < tol and abs(r.values["h"] - TRUTH["h"]) < tol


def test_csv_points_with_and_without_a_header(tmp_path: Path) -> None:
    pts = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.5]])
    (tmp_path / "a.csv").write_text("z,x,y,w\n2,0,1,9\n5.5,3,4,9\n")
    (tmp_path / "b.txt").write_text("# a comment\n0 1 2\n3 4 5.5\n")
    for name in ("a.csv", "b.txt"):
        assert np.array_equal(read_scan(tmp_path / name).points, pts)
    (tmp_path / "c.csv").write_text("a,b\n1,2\n")
    with pytest.raises(FitError, match="header naming the columns x, y, z"):
        read_scan(tmp_path / "c.csv")


@pytest.mark.slow
def test_cli_fit_writes_the_fitted_scene_and_the_residual_mesh(
    shell: gs.GoursatSurface, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import meshio

    from goursat_sym.app.cli import main
    from goursat_sym.app.scene import load_scene

    scene = tmp_path / "shell.toml"
    scene.write_text(
        '[scene]\nname = "shell"\n[surface]\nU1 = "1.2 + c*cos(u)"\nU2 = "sin(u)*(1 + 0.2*cos(u))"\n'
        'V1 = "cos(v)"\nV2 = "1.5*sin(v)"\nu_range = [0.0, 1.5]\nv_range = [-1.0, 1.0]\n'
        "params = {c = 0.5}\n[outputs]\npoints = {h = [0.3], n_u = 4, n_v = 4}\n"
    )
    u, v = _uv(500, 13)
    X = _target(shell, u, v) + np.array([0.0, 0.0, 0.05])
    lines = "x,y,z\n" + "\n".join(",".join(repr(float(c)) for c in p) for p in X)
    (tmp_path / "scan.csv").write_text(lines)
    code = main(
        [
            "fit",
            str(scene),
            "--points",
            str(tmp_path / "scan.csv"),
            "--rigid",
            "--h",
            "0.3",
            "--out",
            str(tmp_path / "out"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "t_z" in out and "shell_fit.toml" in out
    fitted = load_scene(tmp_path / "out" / "shell_fit.toml")
    s = fitted.surface()
    assert abs(s.params["c"] - TRUTH["c"]) < 1e-8
    assert abs(fitted.outputs[0].h[0].value - TRUTH["h"]) < 1e-8
    m = meshio.read(tmp_path / "out" / "shell_residuals.vtu")
    assert len(m.points) == 500 and np.max(np.abs(m.point_data["distance"])) < 1e-10
    assert np.max(np.abs(m.point_data["u"] - u)) < 1e-6


# ------------------------------------------------------------------ typed errors
def test_too_few_points(shell: gs.GoursatSurface) -> None:
    with pytest.raises(FitError, match="at least 10 points of a cloud"):
        fit(shell, np.zeros((5, 3)))
    with pytest.raises(FitError, match=r"more residuals than unknowns.*got 2"):
        fit(shell, np.zeros((2, 3)), uv=([0.1, 0.2], [0.0, 0.0]), rigid=True)


def test_nan_and_malformed_points(shell: gs.GoursatSurface) -> None:
    X = np.zeros((20, 3))
    X[7, 1] = np.nan
    with pytest.raises(FitError, match="1 point.* with NaN or inf, the first at row 7"):
        fit(shell, X)
    with pytest.raises(FitError, match=r"shape \(n, 3\)"):
        fit(shell, np.zeros((20, 2)))
    with pytest.raises(FitError, match="expected an existing file"):
        fit(shell, "missing.ply")


def test_a_far_cloud_says_how_far(shell: gs.GoursatSurface) -> None:
    u, v = _uv(50, 14)
    with pytest.raises(
        FitError,
        match=r"median distance at most 0.1 of its size 2.\d+\), got a median distance "
        r"\d+\.\d+ \(\d\.\d+ of the size\) and a largest one",
    ):
        fit(shell, shell.points(u, v, 0.3) + np.array([10.0, 0.0, 0.0]), start={"h": 0.3})


def test_h_outside_its_range(shell: gs.GoursatSurface) -> None:
    u, v = _uv(20)
    for h in (-0.1, 2.0, math.nan):
        with pytest.raises(FitError, match=r"start h: expected a number with 0 <= h < h_max=0.92"):
            fit(shell, shell.points(u, v, 0.3), uv=(u, v), start={"h": h})


def test_undetermined_unknowns_are_named(shell: gs.GoursatSurface) -> None:
    u, v = np.full(4, 0.5), np.full(4, 0.1)  # four copies of one point: no rotation can be told from a shift
    with pytest.raises(FitError, match="rank-deficient Jacobian at the start") as exc:
        fit(shell, shell.points(u, v, 0.3), uv=(u, v), wrt=("h",), rigid=True, start={"h": 0.2})
    assert {"rot_x", "rot_y", "rot_z"} <= set(exc.value.undetermined)


@pytest.mark.slow
def test_two_parameters_the_points_cannot_tell_apart() -> None:
    s = gs.GoursatSurface(**{**SHELL, "U1": "1.2 + (c + k)*cos(u)", "params": {"c": 0.3, "k": 0.1}})
    u, v = _uv(30, 15)
    with pytest.raises(FitError, match=r"c, k cannot be determined \(they cannot see the change dc - dk\)") as exc:
        fit(s, s.points(u, v, 0.3), uv=(u, v))
    assert set(exc.value.undetermined) == {"c", "k"}


def test_bad_wrt_uv_and_start(shell: gs.GoursatSurface) -> None:
    u, v = _uv(20)
    X = shell.points(u, v, 0.3)
    with pytest.raises(FitError, match="not fittable: 'nu'"):
        fit(shell, X, uv=(u, v), wrt=("c", "nu"))
    with pytest.raises(FitError, match=r"uv v: expected finite values in v_range \[-1.0, 1.0\], got 3.0 at point 4"):
        fit(shell, X, uv=(u, np.where(np.arange(20) == 4, 3.0, v)))
    with pytest.raises(FitError, match="start rotation: expected three finite numbers"):
        fit(shell, X, rigid=True, start={"rotation": (0.0, 1.0)})


@pytest.mark.slow
def test_parameters_of_a_surface_with_U3_are_no_longer_refused() -> None:
    """Formerly a GradientError ("expected a surface with U3 = 0"): c enters U1 and U3."""
    s = gs.GoursatSurface(**{**SHELL, "U3": "0.1*c"})
    _check_sensitivity(s, *_uv(20), 0.3, tol=1e-9)


def test_a_family_without_a_motion_fits_h_only() -> None:
    class Plain(Family):
        def build(self, values):
            return gs.GoursatSurface(**{**SHELL, "params": {"c": self.values(values)["c"]}})

    fam = Plain("plain", (Parameter("c", default=0.3),))
    with pytest.raises(GradientError, match="plain: expected a family that states how its members move"):
        fam.motion(fam.build({}))
    s = fam.build({})
    u, v = _uv(20)
    r = fit(fam, s.points(u, v, 0.41), uv=(u, v), wrt=("h",), start={"h": 0.3})
    assert abs(r.values["h"] - 0.41) < 1e-8 and r.values["c"] == 0.3


def test_fits_and_scans_over_the_memory_budget_are_refused(
    shell: gs.GoursatSurface, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from goursat_sym.errors import MemoryBudgetError

    monkeypatch.setenv("GOURSAT_SYM_MEMORY_BUDGET", "1M")
    with pytest.raises(MemoryBudgetError, match=r"fit: .* for 2,000 points x 2 unknowns"):
        fit(shell, np.zeros((2000, 3)))
    (tmp_path / "big.csv").write_text("0,0,0\n" * 200_000)
    with pytest.raises(MemoryBudgetError, match=r"reading big.csv \(1,200,000 bytes\)"):
        read_scan(tmp_path / "big.csv")

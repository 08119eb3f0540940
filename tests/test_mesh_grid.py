"""Mesh nodes follow the creases (runtime/nodes.py): exact grid lines, arc-length spreading, explicit nodes,
second-order mesh isometry, and the isometry report (API and ``goursat-sym verify --mesh``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

import goursat_sym as gs
from goursat_sym.app.cli import main
from goursat_sym.app.meshing import build_mesh, grid_fields, mesh_arrays
from goursat_sym.errors import DomainError
from goursat_sym.model.families.banana import Banana
from goursat_sym.runtime.mesh_isometry import IsometryReport
from goursat_sym.runtime.nodes import mesh_nodes, required_u_lines

README = dict(U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1))
BANANA = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
FOLD_OPTIONS = ("none", "jun1", "jun2", "tangent", 1.2345)


@pytest.fixture(scope="module")
def readme() -> gs.GoursatSurface:
    return gs.GoursatSurface(**README, folds=(1.0,))


@pytest.fixture(scope="module")
def awkward() -> gs.GoursatSurface:
    return gs.GoursatSurface(**README, folds=(0.3137, 1.4142))


@pytest.fixture(scope="module")
def piecewise() -> gs.GoursatSurface:
    """A circle arc then a straight segment (C1 at u = 1 only approximately: a C1 break), two folds."""
    return gs.GoursatSurface(
        pieces=[
            gs.Piece(U1="2 + cos(u)", U2="sin(u)", u_range=(0, 1)),
            gs.Piece(U1="2 + cos(1) - 0.8*sin(1)*(u - 1)", U2="sin(1) + 1.3*(u - 1)", u_range=(1, 1.7)),
        ],
        V1="cos(v)",
        V2="2*sin(v)",
        v_range=(-1, 1),
        folds=(0.55, 1.31),
    )


def _bananas() -> dict[str, Banana]:
    return {str(f): gs.banana(*BANANA, fold=f) for f in FOLD_OPTIONS}


@pytest.fixture(scope="module")
def bananas() -> dict[str, Banana]:
    return _bananas()


def _order(s: gs.GoursatSurface, h: float, ns: tuple[int, ...]) -> tuple[float, np.ndarray]:
    errs = np.array([s.isometry_report(h, n, n).max_edge for n in ns])
    return -float(np.polyfit(np.log(ns), np.log(errs), 1)[0]), errs


# ------------------------------------------------------------------ grid lines
def _lines(s: gs.GoursatSurface) -> list[float]:
    return [*s.folds, *s.junctions, *s.tangency_points()]


@pytest.mark.parametrize("n", [4, 5, 17, 64])
def test_folds_are_exact_grid_lines(awkward, n):
    uu, vv = awkward.mesh_nodes(n, 9)
    assert uu.size == n and vv.size == 9
    for f in (0.3137, 1.4142):
        assert np.count_nonzero(uu == f) == 1  # bitwise: the fold value itself
    assert uu[0] == 0.0 and uu[-1] == 2.0 and vv[0] == -1.0 and vv[-1] == 1.0
    assert np.all(np.diff(uu) > 0) and np.all(np.diff(vv) > 0)


def test_piece_junction_and_folds_are_grid_lines(piecewise):
    assert piecewise.c1_breaks  # the junction is a C1 break
    np.testing.assert_array_equal(required_u_lines(piecewise.compiled), [0.55, 1.0, 1.31])
    for n in (5, 16, 33):
        uu, _ = piecewise.mesh_nodes(n, 5)
        assert all(x in uu for x in (0.55, 1.0, 1.31))


@pytest.mark.parametrize("fold", [str(f) for f in FOLD_OPTIONS])
def test_banana_lines_are_grid_lines(bananas, fold):
    s = bananas[fold].surface
    assert len(_lines(s)) >= 3
    for n in (16, 64):
        uu, _ = s.mesh_nodes(n, 8)
        for x in (*s.folds, *s.junctions):
            assert x in uu, (fold, x)
        for x in s.tangency_points():  # a tangency point on a junction or fold is that line
            assert np.min(np.abs(uu - x)) <= 1e-12 * (s.u_range[1] - s.u_range[0]), (fold, x)


def test_too_few_u_points_names_the_minimum(awkward, piecewise):
    with pytest.raises(DomainError, match=r"at least 4 grid points along u .* got 3\. Pass n_u >= 4"):
        awkward.mesh(0.1, 3, 8)
    with pytest.raises(DomainError, match=r"at least 5 .*0\.55, 1\.0, 1\.31.* got 4"):
        piecewise.mesh_nodes(4, 8)
    assert piecewise.mesh_nodes(5, 2)[0].size == 5
    with pytest.raises(DomainError, match="n_v: expected an integer >= 2"):
        piecewise.mesh_nodes(8, 1)


# ------------------------------------------------------------ arc-length spread
def test_nodes_spread_by_arc_length(awkward):
    """|U'| = 1 on this profile, so u cells are equal inside each segment; v by sqrt(V1'^2 P_typ + V2'^2)."""
    uu, vv = awkward.mesh_nodes(40, 33)
    du = np.diff(uu)
    cuts = [0, *(int(np.nonzero(uu == f)[0][0]) for f in (0.3137, 1.4142)), uu.size - 1]
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        seg = du[lo:hi]
        np.testing.assert_allclose(seg, seg.mean(), rtol=1e-12)
    assert du.max() <= 1.2 * 2.0 / 39  # near-uniform overall: the longest cell close to range / cells
    # P = 5 + 4 cos u, arc-length mean on (0, 2): 5 + 2 sin 2
    P_typ = 5.0 + 2.0 * math.sin(2.0)
    arc = [
        quad(lambda v: math.sqrt(math.sin(v) ** 2 * P_typ + 4.0 * math.cos(v) ** 2), a, b, epsabs=0, epsrel=1e-12)[0]
        for a, b in zip(vv[:-1], vv[1:])
    ]
    np.testing.assert_allclose(arc, np.mean(arc), rtol=1e-5)


# -------------------------------------------------------------- explicit nodes
def test_explicit_nodes_replace_the_counts(awkward):
    u_nodes = np.array([0.0, 0.1, 0.3137, 0.9, 1.4142, 2.0])
    v_nodes = np.array([-1.0, -0.2, 0.5, 1.0])
    V, T = awkward.mesh(0.3, u_nodes=u_nodes, v_nodes=v_nodes)
    assert V.shape == (24, 3) and T.shape == (2 * 5 * 3, 3)
    U, W = np.meshgrid(u_nodes, v_nodes, indexing="ij")
    np.testing.assert_array_equal(V, awkward.points(U.ravel(), W.ravel(), 0.3))  # row i * n_v + j
    np.testing.assert_array_equal(T[0], [0, 4, 5])  # (i, j), (i + 1, j), (i + 1, j + 1): S_u x S_v
    # counts that agree with the nodes are accepted; nodes within 1e-12 of a fold are snapped onto it
    near = u_nodes.copy()
    near[2] += 1e-14
    uu, vv = awkward.mesh_nodes(6, None, u_nodes=near, v_nodes=v_nodes)
    assert uu[2] == 0.3137 and vv.size == 4


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(u_nodes=[0.0, 0.3137, 1.0, 2.0]), r"u_nodes: expected every fold.*got none at \[1\.4142\]"),
        (dict(u_nodes=[0.1, 0.3137, 1.4142, 2.0]), r"u_nodes: expected nodes from u_range\[0\] = 0\.0"),
        (dict(u_nodes=[0.0, 1.4142, 0.3137, 2.0]), "strictly increasing"),
        (dict(u_nodes=[[0.0, 2.0]]), "strictly increasing 1-D array"),
        (dict(v_nodes=[-1.0, np.nan, 1.0]), "v_nodes: expected a strictly increasing"),
        (dict(v_nodes=[-1.0, 0.5]), r"v_range\[1\] = 1\.0"),
        (dict(n_u=5, u_nodes=[0.0, 0.3137, 1.4142, 2.0]), r"n_u=5 and 4 nodes\. Drop n_u"),
    ],
)
def test_explicit_nodes_errors(awkward, kwargs, match):
    with pytest.raises(DomainError, match=match):
        awkward.mesh(0.2, **kwargs)


def test_app_meshing_uses_the_same_nodes(awkward):
    h, n_u, n_v = 0.4, 21, 11
    uu, vv = awkward.mesh_nodes(n_u, n_v)
    V, _ = mesh_arrays(awkward, h, n_u, n_v)
    V0, _ = awkward.mesh(h, n_u, n_v)
    np.testing.assert_array_equal(V, V0)
    U, W = np.meshgrid(uu, vv, indexing="ij")
    f = grid_fields(awkward, h, n_u, n_v, 0.3)
    np.testing.assert_array_equal(f["K"], awkward.curvatures(U.ravel(), W.ravel(), h).K)
    nodes = dict(u_nodes=np.array([0.0, 0.3137, 1.4142, 2.0]), v_nodes=np.linspace(-1, 1, 3))
    V1, T1, src = build_mesh(awkward, h, **nodes)
    assert V1.shape == (12, 3) and T1.shape == (12, 3) and np.array_equal(src, np.arange(12))
    assert grid_fields(awkward, h, nu=0.3, **nodes)["H"].shape == (12,)


# ------------------------------------------------------------------ isometry
def test_readme_mesh_no_longer_cuts_the_crease(readme):
    """A uniform 64 x 64 grid put one strip across u = 1 (edges changed by 3.3 %); now 4e-5."""
    r = readme.isometry_report(0.5, 64, 64)
    assert r.max_edge < 1e-4 and r.max_area < 1e-4, r
    # the old uniform grid (no line on u = 1), built from points(): explicit nodes must contain the fold
    U, W = np.meshgrid(np.linspace(0.0, 2.0, 64), np.linspace(-1.0, 1.0, 64), indexing="ij")
    X0, X1 = (readme.points(U, W, h) for h in (0.0, 0.5))
    across = [np.linalg.norm(X[1:] - X[:-1], axis=-1) for X in (X0, X1)]  # u edges, one strip crosses u = 1
    assert np.max(np.abs(across[1] / across[0] - 1)) > 0.03
    with pytest.raises(DomainError, match=r"got none at \[1\.0\]"):
        readme.mesh(0.5, u_nodes=U[:, 0], v_nodes=W[0])
    fixed = readme.isometry_report(0.5, u_nodes=np.sort(np.append(U[:, 0], 1.0)), v_nodes=W[0])
    assert fixed.max_edge < 1e-4  # any nodes with the fold on them will do


@pytest.mark.parametrize("name", ["readme", "awkward", "piecewise"])
def test_edge_change_is_second_order(request, name):
    s = request.getfixturevalue(name)
    order, errs = _order(s, 0.5, (16, 32, 64, 128))
    assert order >= 1.9, (name, errs)
    assert np.all(np.diff(errs) < 0)


@pytest.mark.parametrize("fold", [str(f) for f in FOLD_OPTIONS])
def test_banana_edge_change_is_second_order(bananas, fold):
    """Half of h_max; 16 points are pre-asymptotic at the junction corner (local rate 1.6-1.8), so from 32."""
    sh = bananas[fold]
    order, errs = _order(sh.surface, 0.5 * sh.h_max, (32, 64, 128, 256))
    assert order >= 1.9, (fold, errs)
    assert errs[-1] < 2e-4


# ---------------------------------------------------------------- the report
def test_isometry_report_against_trimesh(awkward):
    trimesh = pytest.importorskip("trimesh")
    h, h0, n_u, n_v = 0.6, 0.1, 24, 17
    r = awkward.isometry_report(h, n_u, n_v, h0=h0)
    assert isinstance(r, IsometryReport)
    V0, T = awkward.mesh(h0, n_u, n_v)
    V1, _ = awkward.mesh(h, n_u, n_v)
    m0, m1 = trimesh.Trimesh(V0, T, process=False), trimesh.Trimesh(V1, T, process=False)
    np.testing.assert_array_equal(m0.edges_unique, m1.edges_unique)
    de = np.abs(m1.edges_unique_length / m0.edges_unique_length - 1)
    da = np.abs(m1.area_faces / m0.area_faces - 1)
    assert (r.n_edges, r.n_triangles) == (len(m0.edges_unique), len(T)) == (3 * 23 * 16 + 23 + 16, 2 * 23 * 16)
    assert (r.n_u, r.n_v, r.h0, r.h) == (n_u, n_v, h0, h)
    np.testing.assert_allclose(
        [r.max_edge, r.mean_edge, r.max_area, r.mean_area], [de.max(), de.mean(), da.max(), da.mean()], rtol=1e-8
    )
    assert 0 < r.mean_edge < r.max_edge < 1e-2
    text = str(r)
    assert f"{r.max_edge:.3e}" in text and f"{r.mean_area:.3e}" in text and "24 x 17" in text
    with pytest.raises(AttributeError):
        r.h = 0.0  # type: ignore[misc]
    assert awkward.isometry_report(0.3, 8, 8, h0=0.3).max_edge == 0.0


def test_cli_verify_mesh(capsys):
    assert main(["verify", "--mesh", "--h", "0.5", "--n-u", "32", "--n-v", "16"]) == 0
    out = capsys.readouterr().out
    assert "h0 = 0 -> h = 0.5 (32 x 16 grid" in out and "edge length change" in out
    max_edge = float(out.split("edge length change")[1].split()[1])
    assert 0 < max_edge < 1e-3
    assert main(["verify", "--mesh", "--n-u", "2"]) == 1
    assert "at least 3 grid points" in capsys.readouterr().err


@pytest.mark.parametrize("h", [0.0, 0.3])
def test_mesh_vertices_are_the_points_of_the_grid(fold_u3, h):
    """The mesh evaluates u and v functions once per node line; its vertices are points() on the grid."""
    V, _ = fold_u3.mesh(h=h, n_u=90, n_v=70)  # 6300 vertices: points() takes the vectorised drivers there
    U, W = mesh_nodes(fold_u3.compiled, 90, 70, None, None)
    want = fold_u3.points(U[:, None], W[None, :], h).reshape(-1, 3)
    np.testing.assert_allclose(V, want, rtol=0, atol=1e-14 * np.abs(want).max())

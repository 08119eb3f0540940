"""Curvature fields agree with the triangles of the file they are written to.

The discrete mean curvature of a written mesh is computed from the file alone
(meshio read-back, numpy): the cotangent Laplace-Beltrami operator with mixed
Voronoi areas (Meyer, Desbrun, Schroeder, Barr 2003),
Delta x_i = 1 / (2 A_mixed) sum_j (cot a_ij + cot b_ij) (x_j - x_i), equals 2 H n
(H = (k1 + k2) / 2 with the second form L = S_uu . n, the package's convention),
so H_disc = Delta x . n / 2 with n the area-weighted vertex normal of the file's
own triangles.  At interior vertices away from folds, junctions and tangency
lines, H_disc / H must be ~ +1, not -1.
"""

from __future__ import annotations

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app.export import NORMAL_FIELD, mesh_arrays, mesh_fields, write_mesh
from goursat_sym.app.meshing import orientation

meshio = pytest.importorskip("meshio")

README = dict(
    U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1), folds=(1.0,)
)
BANANA = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)


def discrete_mean_curvature(X: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H_disc, n): cotangent mean curvature and area-weighted vertex normals of the mesh (X, T)."""
    lap = np.zeros_like(X)
    area = np.zeros(len(X))
    normal = np.zeros_like(X)
    P = [X[T[:, k]] for k in range(3)]
    cross = np.cross(P[1] - P[0], P[2] - P[0])
    dbl = np.linalg.norm(cross, axis=1)  # twice the triangle area
    np.add.at(normal, T.ravel(), np.repeat(cross, 3, axis=0))
    cot = []
    for k in range(3):  # angle at corner k, between the edges to the other two corners
        a, b = P[(k + 1) % 3] - P[k], P[(k + 2) % 3] - P[k]
        cot.append(np.einsum("ij,ij->i", a, b) / dbl)
    obtuse = [c < 0 for c in cot]
    any_obtuse = obtuse[0] | obtuse[1] | obtuse[2]
    for k in range(3):
        i, j, q = T[:, k], T[:, (k + 1) % 3], T[:, (k + 2) % 3]
        # edge (j, q) is opposite corner k
        w = cot[k][:, None] * (X[q] - X[j])
        np.add.at(lap, j, w)
        np.add.at(lap, q, -w)
        # mixed area of corner k: Voronoi when no angle is obtuse, else A/2 (obtuse here) or A/4
        e_ij, e_iq = np.sum((X[j] - X[i]) ** 2, axis=1), np.sum((X[q] - X[i]) ** 2, axis=1)
        vor = (e_ij * cot[(k + 2) % 3] + e_iq * cot[(k + 1) % 3]) / 8.0
        A = 0.5 * dbl
        np.add.at(area, i, np.where(~any_obtuse, vor, np.where(obtuse[k], A / 2, A / 4)))
    n = normal / np.linalg.norm(normal, axis=1)[:, None]
    delta = lap / (2.0 * area[:, None])
    return 0.5 * np.einsum("ij,ij->i", delta, n), n


def _interior(s: gs.GoursatSurface, n_u: int, n_v: int) -> np.ndarray:
    """Grid indices i * n_v + j two or more lines away from the u ends, v ends and every required line."""
    uu, _ = s.mesh_nodes(n_u, n_v)
    lines = [*s.folds, *s.junctions, *s.tangency_points()]
    near = np.zeros(n_u, dtype=bool)
    near[:2] = near[-2:] = True
    for x in lines:
        k = int(np.argmin(np.abs(uu - x)))
        near[max(k - 2, 0) : k + 3] = True
    i, j = np.meshgrid(np.nonzero(~near)[0], np.arange(2, n_v - 2), indexing="ij")
    return (i * n_v + j).ravel()


def _ratios(path, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    m = meshio.read(path)
    X, T = np.asarray(m.points), np.asarray(m.cells_dict["triangle"], dtype=np.int64)
    H_disc, n_tri = discrete_mean_curvature(X, T)
    H = np.asarray(m.point_data["H"])
    big = np.abs(H[idx]) > 0.2 * np.max(np.abs(H[idx]))
    k = idx[big]
    return H_disc[k] / H[k], np.einsum("ij,ij->i", np.asarray(m.point_data[NORMAL_FIELD])[k], n_tri[k]), H[k]


@pytest.mark.parametrize("fmt", ["vtu", "vtk"])
@pytest.mark.parametrize("h", [0.0, 0.5])
def test_readme_surface_H_follows_the_triangles(tmp_path, fmt, h):
    s = gs.GoursatSurface(**README)
    n_u = n_v = 64
    p = write_mesh(s, tmp_path / f"r.{fmt}", h, n_u=n_u, n_v=n_v)
    ratio, n_dot, _ = _ratios(p, _interior(s, n_u, n_v))
    assert ratio.size > 500
    assert np.median(ratio) > 0.9 and np.quantile(ratio, 0.02) > 0.5, np.quantile(ratio, [0.02, 0.5, 0.98])
    assert np.min(n_dot) > 0.99  # the normal field is the one the triangles face


@pytest.mark.parametrize("h_frac", [0.0, 0.5])
def test_banana_mirror_caps_H_follows_the_triangles(tmp_path, h_frac):
    """The banana's rest section runs clockwise: build_mesh flips every triangle, so the fields flip too."""
    sh = gs.banana(*BANANA, fold="jun2")
    s, n_u, n_v = sh.surface, 96, 64
    h = h_frac * sh.h_max
    uu, vv = s.mesh_nodes(n_u, n_v)
    assert orientation(s, uu, vv) == -1
    p = write_mesh(s, tmp_path / "b.vtu", h, n_u=n_u, n_v=n_v, mirror=True, caps=True)
    idx = _interior(s, n_u, n_v)
    n0 = n_u * n_v
    V, _ = mesh_arrays(s, h, n_u, n_v, mirror=True, caps=True)
    mirror_idx = n0 + idx - n_v  # the mirror copy of grid vertex k (row 0, the welded seam, has none)
    np.testing.assert_allclose(V[mirror_idx], V[idx] * [1.0, -1.0, 1.0], rtol=0, atol=1e-12)
    for sel in (idx, mirror_idx):
        ratio, n_dot, _ = _ratios(p, sel)
        assert ratio.size > 500
        assert np.median(ratio) > 0.9 and np.quantile(ratio, 0.02) > 0.5, np.quantile(ratio, [0.02, 0.5, 0.98])
        assert np.min(n_dot) > 0.99
    m = meshio.read(p)
    assert np.all(m.point_data["k1"] >= m.point_data["k2"])
    np.testing.assert_array_equal(m.point_data[NORMAL_FIELD][-2:], [[0, 0, -1], [0, 0, 1]])  # cap centres
    # mesh_fields gives the file's fields
    f = mesh_fields(s, h, n_u, n_v, mirror=True, caps=True)
    for name in ("H", "k1", "k2", NORMAL_FIELD):
        np.testing.assert_allclose(f[name], m.point_data[name], rtol=0, atol=1e-12)
    # against the parametrisation's convention (n = S_u x S_v): H, k1, k2 -> -H, -k2, -k1
    U, W = np.meshgrid(uu, vv, indexing="ij")
    c = s.curvatures(U.ravel(), W.ravel(), h)
    np.testing.assert_allclose(f["H"][:n0], -c.H, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(f["k1"][:n0], -c.k2, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(f["k2"][:n0], -c.k1, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(f[NORMAL_FIELD][:n0], -s.normal(U.ravel(), W.ravel(), h), rtol=0, atol=1e-12)


def test_unflipped_fields_keep_the_parametrisation_sign():
    s = gs.GoursatSurface(**README)
    uu, vv = s.mesh_nodes(16, 12)
    assert orientation(s, uu, vv) == 1
    f = mesh_fields(s, 0.3, 16, 12)
    U, W = np.meshgrid(uu, vv, indexing="ij")
    c = s.curvatures(U.ravel(), W.ravel(), 0.3)
    np.testing.assert_array_equal(f["H"], c.H)
    np.testing.assert_array_equal(f["k1"], c.k1)
    np.testing.assert_allclose(f[NORMAL_FIELD], s.normal(U.ravel(), W.ravel(), 0.3), rtol=0, atol=1e-14)

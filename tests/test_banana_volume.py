"""Banana.volume() against an independent closed triangle mesh of the rest shell, and its scaling law.

The closed rest shell is the rest surface S(u, v, 0) (y >= 0), its mirror image
y -> -y and planar caps at z = +-d sin v0.  The mesh is built from
``surface.mesh(0, n_u, n_v)`` only; its volume (trimesh, divergence theorem) is
compared with the Green-formula volume() after Richardson extrapolation of two
grids (the mesh error is O(1/n^2) in both directions).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.model.families.banana import Banana

trimesh = pytest.importorskip("trimesh")

CIRCLE = ((1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94), "jun1")
THREE_ARC = ((1.0, 0.54, 0.37, 0.5, 10.0, 10.0, 0.94), "tangent")


def closed_rest_mesh(sh: Banana, n_u: int, n_v: int):
    """Watertight, consistently oriented mesh of the closed rest shell of ``sh``."""
    V, T = sh.surface.mesh(0.0, n_u, n_v)
    V = np.array(V, dtype=float)
    n = n_u * n_v
    # Seam: the columns u = 0 (i = 0) and u = u_cl0 (i = n_u - 1) lie on the x axis at rest.
    seam = np.zeros(n, dtype=bool)
    seam[:n_v] = True
    seam[(n_u - 1) * n_v :] = True
    scale = float(np.max(np.abs(V)))
    assert np.max(np.abs(V[seam, 1])) < 1e-12 * scale, "rest seam (u = 0, u_cl0) is not on y = 0"
    assert np.min(V[~seam, 1]) > 0.0, "rest surface leaves the half space y > 0"
    V[seam, 1] = 0.0
    M = V.copy()
    M[:, 1] *= -1.0
    # Mirror copy: seam vertices shared (welded), the others offset by n; orientation reversed.
    mirror = np.where(seam, np.arange(n), np.arange(n) + n)
    faces = [T, mirror[T][:, ::-1]]
    # Caps: fans from a centre vertex on the x axis. On the side mesh the top ring (j = n_v - 1)
    # is traversed i + 1 -> i and the bottom ring (j = 0) i -> i + 1; the caps run the other way.
    i = np.arange(n_u - 1)
    top, bot = i * n_v + n_v - 1, i * n_v
    ctop, cbot = 2 * n, 2 * n + 1
    centres = np.array([[V[top, 0].mean(), 0.0, V[n_v - 1, 2]], [V[bot, 0].mean(), 0.0, V[0, 2]]])
    k = n_u - 1
    faces += [
        np.stack([np.full(k, ctop), top, top + n_v], axis=1),
        np.stack([np.full(k, ctop), mirror[top + n_v], mirror[top]], axis=1),
        np.stack([np.full(k, cbot), bot + n_v, bot], axis=1),
        np.stack([np.full(k, cbot), mirror[bot], mirror[bot + n_v]], axis=1),
    ]
    mesh = trimesh.Trimesh(np.vstack([V, M, centres]), np.vstack(faces), process=True)
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    return mesh


# 100/200 already has the fine grid within 1e-4 (6e-5) and the extrapolation 10x better; 200/400 in full runs.
@pytest.mark.parametrize("n", [100, pytest.param(200, marks=pytest.mark.slow)], ids=lambda n: f"n{n}")
@pytest.mark.parametrize(("args", "fold"), [CIRCLE, THREE_ARC], ids=["circle-jun1", "three-arc-tangent"])
def test_volume_matches_closed_mesh(args: tuple[float, ...], fold: str, n: int) -> None:
    sh = gs.banana(*args, fold=fold)
    ref = sh.volume()
    assert ref > 0
    # Caps at z = +-d sin v0.
    d, v0 = args[5], args[6]
    z = sh.surface.points(0.0, np.array([-v0, v0]), 0.0)[:, 2]
    np.testing.assert_allclose(z, [-d * math.sin(v0), d * math.sin(v0)], rtol=1e-14)
    coarse = abs(closed_rest_mesh(sh, n, n).volume)
    fine = abs(closed_rest_mesh(sh, 2 * n, 2 * n).volume)
    extrap = (4.0 * fine - coarse) / 3.0
    assert abs(fine / ref - 1) < 1e-4
    assert abs(extrap / ref - 1) < 1e-4
    # The extrapolation does improve on the fine grid (O(1/n^2) error).
    assert abs(extrap - ref) < 0.1 * abs(fine - ref)


def test_circle_volume_exact() -> None:
    (R1, _, _, _, c, d, v0), fold = CIRCLE
    sh = gs.banana(*CIRCLE[0], fold=fold)
    exact = math.pi * R1**2 * c**2 * d * (2 * math.sin(v0) - (2.0 / 3.0) * math.sin(v0) ** 3)
    assert sh.volume() == pytest.approx(exact, rel=1e-12)


@pytest.mark.parametrize(
    "params",
    [
        (2.0, 0.6, 0.4, 0.7, 3.0, 5.0, 0.8),
        (0.5, 1.2, 0.3, 2.0, 0.7, 1.5, 1.3),
        (1.3, 0.7752, 0.7752, 1.4, 2.0, 0.3, 0.5),
        (1.0, 0.54, 0.37, 0.5, 10.0, 10.0, 0.94),
    ],
)
def test_volume_scaling_law(params: tuple[float, ...]) -> None:
    R1, a1, a2, b, c, d, v0 = params
    vol = gs.banana(R1, a1, a2, b, c, d, v0, fold="tangent").volume()
    unit = gs.banana(1.0, a1, a2, 1.0, 1.0, 1.0, v0, fold="tangent").volume()
    assert vol == pytest.approx(R1**2 * b * c**2 * d * unit, rel=1e-12)

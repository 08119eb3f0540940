"""Mesh export (meshio round trips, fields, watertight banana) and plots."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app.export import FIELD_NAMES, FORMATS, NORMAL_FIELD, mesh_arrays, mesh_fields, write_mesh
from goursat_sym.errors import GoursatError, MeshExportError
from goursat_sym.model.families.banana import Banana

meshio = pytest.importorskip("meshio")
trimesh = pytest.importorskip("trimesh")

BANANA_ARGS = (1.0, 0.54, 0.37, 0.5, 10.0, 10.0, 0.94)


@pytest.fixture(scope="module")
def shell() -> Banana:
    return gs.banana(*BANANA_ARGS, fold="tangent")


def _tmp_files(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if ".tmp" in p.name]


# ---------------------------------------------------------------- round trips
@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("mirror,caps", [(False, False), (True, True)])
def test_round_trip(shell, tmp_path, fmt, mirror, caps):
    s = shell.surface
    V, T = mesh_arrays(s, 0.1, 24, 12, mirror=mirror, caps=caps)
    p = write_mesh(s, tmp_path / f"shell.{fmt}", 0.1, n_u=24, n_v=12, mirror=mirror, caps=caps)
    assert p == tmp_path / f"shell.{fmt}"
    m = meshio.read(p)
    assert len(m.points) == len(V)
    assert len(m.cells_dict["triangle"]) == len(T)
    expected = {*FIELD_NAMES, NORMAL_FIELD} if fmt in ("vtu", "vtk") else set()
    assert set(m.point_data) == expected
    if expected:
        n = np.asarray(m.point_data[NORMAL_FIELD])
        assert n.shape == (len(V), 3)
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-12)
    assert _tmp_files(tmp_path) == []


def test_explicit_format_overrides_suffix(shell, tmp_path):
    p = write_mesh(shell.surface, tmp_path / "shell.dat", 0.0, n_u=8, n_v=5, fmt="VTU")
    assert len(meshio.read(p, file_format="vtu").points) == 40


def test_plain_grid_layout(plain, tmp_path):
    V, T = mesh_arrays(plain, 0.2, 9, 7)
    V0, T0 = plain.mesh(0.2, 9, 7)
    np.testing.assert_array_equal(V, V0)
    assert T.shape == T0.shape
    assert {tuple(sorted(t)) for t in T} == {tuple(sorted(t)) for t in T0}


# ---------------------------------------------------------------- fields
def test_vtu_fields_isometry(shell, tmp_path):
    s, nu, nv, h = shell.surface, 40, 24, 0.2
    p = write_mesh(s, tmp_path / "f.vtu", h, n_u=nu, n_v=nv, mirror=True, caps=True)
    m = meshio.read(p)
    for name in FIELD_NAMES:
        assert np.all(np.isfinite(m.point_data[name])), name
    K_file = np.asarray(m.point_data["K"])
    # layout: the (u, v) grid, then the mirror images of rows 1 .. nu-1 (row 0 is the welded
    # seam; the u_cl0 end is open at h > 0), then the two cap centres
    V, _ = mesh_arrays(s, h, nu, nv, mirror=True, caps=True)
    assert len(V) == len(K_file) == 2 * nu * nv - nv + 2
    uu, vv = s.mesh_nodes(nu, nv)
    assert all(x in uu for x in (*s.folds, *s.junctions))  # grid lines on the crease and the junctions
    U, Vg = np.meshgrid(uu, vv, indexing="ij")
    c0 = s.curvatures(U.ravel(), Vg.ravel(), 0.0)
    ch = s.curvatures(U.ravel(), Vg.ravel(), h)
    K_rest = np.concatenate([c0.K, c0.K[nv:], [0.0, 0.0]])
    scale = np.max(np.abs(K_rest))
    assert np.max(np.abs(K_file - K_rest)) <= 1e-12 * scale  # isometry: K(h) = K(0) in the file
    d1, d2 = ch.k1 - c0.k1, ch.k2 - c0.k2
    dens = d1**2 + 0.6 * d1 * d2 + d2**2
    assert dens.max() > 0
    dens_all = np.concatenate([dens, dens[nv:], [0.0, 0.0]])
    np.testing.assert_allclose(m.point_data["bending_density"], dens_all, rtol=1e-12, atol=1e-14 * dens.max())
    # this banana's rest section runs clockwise: the triangles are flipped, so are H, k1, k2 (k1 <-> k2)
    for name, other in (("H", "H"), ("k1", "k2"), ("k2", "k1")):
        ref = -np.concatenate([getattr(ch, other), getattr(ch, other)[nv:], [0.0, 0.0]])
        np.testing.assert_allclose(m.point_data[name], ref, rtol=1e-12, atol=1e-14)
    assert np.all(m.point_data["k1"] >= m.point_data["k2"])
    n_ref = -s.normal(U.ravel(), Vg.ravel(), h)
    n_mirror = n_ref[nv:] * np.array([1.0, -1.0, 1.0])
    n_all = np.concatenate([n_ref, n_mirror, [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]])
    np.testing.assert_allclose(m.point_data[NORMAL_FIELD], n_all, rtol=0, atol=1e-12)
    # mesh_fields gives the same arrays without a file
    f = mesh_fields(s, h, nu, nv, mirror=True, caps=True)
    np.testing.assert_allclose(f["K"], K_file, rtol=0, atol=1e-14 * scale)


def test_rest_bending_density_vanishes(shell):
    f = mesh_fields(shell.surface, 0.0, 16, 8, nu=0.4)
    assert np.all(f["bending_density"] == 0.0)


# ---------------------------------------------------------------- watertight banana
@pytest.mark.parametrize("fmt", ["stl", "ply"])
def test_banana_rest_watertight(shell, tmp_path, fmt):
    p = write_mesh(shell.surface, tmp_path / f"closed.{fmt}", 0.0, n_u=128, n_v=128, mirror=True, caps=True)
    tm = trimesh.load(p)
    assert tm.is_watertight
    assert tm.is_winding_consistent
    vol = shell.volume()
    assert tm.volume > 0  # outward orientation
    assert abs(tm.volume / vol - 1) < 1e-3
    # seams welded: 2 nu nv - 2 nv + 2 cap centres
    assert len(tm.vertices) == 2 * 128 * 128 - 2 * 128 + 2


def test_banana_rest_orientation_outward(shell):
    V, T = mesh_arrays(shell.surface, 0.0, 48, 24, mirror=True, caps=True)
    tm = trimesh.Trimesh(V, T, process=False)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    # caps: every fan triangle faces -z (bottom) or +z (top), none flipped
    nz = tm.face_normals[-2 * (2 * 48 - 2) :, 2]
    assert np.all(np.abs(np.abs(nz) - 1) < 1e-12)
    assert np.sum(nz > 0) == np.sum(nz < 0) == 2 * 48 - 2


@pytest.mark.parametrize("h", [0.05, 0.2])
def test_banana_deformed_exported(shell, tmp_path, h):
    """At h > 0 the shell opens (h = 0.05) or overlaps (h = 0.2): the seam at u_cl0 stays open."""
    nu, nv = 64, 32
    p = write_mesh(shell.surface, tmp_path / "open.ply", h, n_u=nu, n_v=nv, mirror=True, caps=True)
    tm = trimesh.load(p)
    assert len(tm.vertices) == 2 * nu * nv - nv + 2  # only the u = 0 seam is welded
    assert len(tm.faces) == 4 * (nu - 1) * (nv - 1) + 2 * (2 * nu - 1)
    assert tm.is_winding_consistent
    assert not tm.is_watertight
    assert np.isfinite(tm.volume)


# ---------------------------------------------------------------- errors
def test_unknown_format(shell, tmp_path):
    with pytest.raises(MeshExportError) as ei:
        write_mesh(shell.surface, tmp_path / "x.foo", 0.0, n_u=8, n_v=4)
    msg = str(ei.value)
    assert "\n" not in msg and "'.foo'" in msg and "vtu, vtk, ply, obj, stl" in msg
    with pytest.raises(MeshExportError, match=r"vtu, vtk, ply, obj, stl, got 'gltf'"):
        write_mesh(shell.surface, tmp_path / "x.vtu", 0.0, n_u=4, n_v=4, fmt="gltf")
    assert isinstance(ei.value, GoursatError) and isinstance(ei.value, ValueError)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_destination(shell, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(MeshExportError, match="writable folder"):
        write_mesh(shell.surface, blocker / "x.vtu", 0.0, n_u=8, n_v=4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root ignores directory permissions")
def test_read_only_directory(shell, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(MeshExportError, match="writable folder"):
            write_mesh(shell.surface, ro / "x.stl", 0.0, n_u=8, n_v=4)
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


def test_failed_write_leaves_nothing(shell, tmp_path, monkeypatch):
    target = tmp_path / "keep.vtu"
    target.write_bytes(b"old")

    def broken(filename, mesh, file_format=None, **kw):
        Path(filename).write_bytes(b"half")
        raise RuntimeError("disk full")

    monkeypatch.setattr(meshio, "write", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        write_mesh(shell.surface, target, 0.0, n_u=8, n_v=4)
    assert target.read_bytes() == b"old"
    assert _tmp_files(tmp_path) == []


def test_mirror_and_caps_errors(shell, plain):
    off_axis = gs.GoursatSurface(
        U1="2 + cos(u)", U2="sin(u) + 0.5", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 2.0), v_range=(-1.0, 1.0)
    )
    with pytest.raises(MeshExportError, match="mirror: expected the rest contour"):
        mesh_arrays(off_axis, 0.0, 8, 4, mirror=True)
    with pytest.raises(MeshExportError, match="caps: expected mirror=True"):
        mesh_arrays(shell.surface, 0.0, 8, 4, caps=True)
    with pytest.raises(MeshExportError, match="caps: expected a shell closed by its mirror image and planar caps"):
        mesh_arrays(plain, 0.0, 8, 4, mirror=True, caps=True)
    with pytest.raises(gs.errors.DomainError):
        mesh_arrays(plain, 0.0, 1, 4)
    with pytest.raises(MeshExportError, match="Poisson"):
        mesh_fields(plain, 0.1, 4, 4, nu=0.7)


# ---------------------------------------------------------------- plots
@pytest.mark.slow
def test_plots_png(shell, tmp_path):
    from goursat_sym.app.plots import plot_energy, plot_shell, plot_traces, save_figure
    from goursat_sym.errors import PlotError

    s = shell.surface
    figs = {
        "shell_K": plot_shell(s, 0.1, "K", n_u=16, n_v=10),
        "shell_bending": plot_shell(s, 0.1, "bending", n_u=16, n_v=10, mirror=True),
        "energy": plot_energy(s, [0.0, 0.05, 0.1]),
        "traces": plot_traces(shell, [0.0, 0.1, 0.2]),
        "traces_surface": plot_traces(s, [0.0, 0.1]),
    }
    for name, fig in figs.items():
        p = save_figure(fig, tmp_path / f"{name}.png")
        assert p.stat().st_size > 10_000, name
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert _tmp_files(tmp_path) == []
    with pytest.raises(PlotError, match="field"):
        plot_shell(s, 0.1, "curl", n_u=4, n_v=4)
    with pytest.raises(PlotError, match="figure format"):
        save_figure(figs["energy"], tmp_path / "x.unknown")

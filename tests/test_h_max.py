"""h = h_max is a value users pass: finite results or +inf with a warning, never NaN.

At h = h_max, z'(v) = sqrt(V2'^2 - h V1'^2) vanishes at the v where V2'^2 / V1'^2 is
smallest (the v ends here). The bending energy is +inf there (it grows like
log(1/delta) at h = h_max (1 - delta)), the fold energy is finite, curvatures are
finite except the ones that truly diverge (+-inf, never NaN), and mesh export with
fields writes a file.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import DivergenceWarning


@pytest.fixture(scope="module")
def readme() -> gs.GoursatSurface:
    return gs.GoursatSurface(
        U1="2 + cos(u)",
        U2="sin(u)",
        U3="0.3*u",
        V1="cos(v)",
        V2="2*sin(v)",
        u_range=(0, 2),
        v_range=(-1, 1),
        folds=(1.0,),
    )


def test_energy_array_up_to_h_max(readme: gs.GoursatSurface) -> None:
    hs = np.linspace(0, readme.h_max, 4)
    with pytest.warns(DivergenceWarning) as rec:
        E = readme.total_energy(hs, rtol=1e-8)
    msg = str(rec[0].message)
    assert repr(readme.h_max) in msg and "log(1/delta)" in msg
    assert E[-1] == math.inf and np.all(np.isfinite(E[:-1]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning for the finite entries alone
        alone = [readme.total_energy(float(h), rtol=1e-8) for h in hs[:-1]]
    assert list(E[:-1]) == alone  # bit for bit
    f = readme.fold_energy(readme.h_max)
    assert math.isfinite(f) and f > 0
    assert abs(f / readme.fold_energy(readme.h_max * (1 - 1e-10)) - 1) < 1e-6
    with pytest.warns(DivergenceWarning):
        e, err = readme.bending_energy(readme.h_max, return_error=True)
    assert e == math.inf and err == 0.0


def test_bending_energy_grows_like_log_near_h_max(readme: gs.GoursatSurface) -> None:
    """Increments per decade of delta approach a constant (E_b ~ a log(1/delta) + b)."""
    ds = 10.0 ** -np.arange(3, 8)
    E = readme.bending_energy(readme.h_max * (1 - ds), rtol=1e-8)
    inc = np.diff(E)
    assert np.all(inc > 0)
    assert abs(inc[-1] / inc[-2] - 1) < 0.02


def test_curvatures_at_h_max_finite_or_signed_inf(readme: gs.GoursatSurface) -> None:
    hm = readme.h_max
    u = np.array([0.1, 0.5, 0.99, 1.0, 1.5, 2.0])
    for v_end in (-1.0, 1.0):
        c = readme.curvatures(u, v_end, hm)
        near = readme.curvatures(u, v_end, hm * (1 - 1e-9))
        for x in c:
            assert not np.isnan(x).any()
        # K is h-invariant: exactly its rest value
        assert np.allclose(c.K, readme.curvatures(u, v_end, 0.0).K, rtol=1e-12, atol=0)
        assert np.all(np.isinf(c.H)) and np.all(np.sign(c.H) == np.sign(near.H))
        # one principal curvature diverges with H, the other tends to 0 (k1 k2 = K)
        up = c.H > 0
        assert np.all(c.k1[up] == np.inf) and np.all(c.k2[up] == 0.0)
        assert np.all(c.k2[~up] == -np.inf) and np.all(c.k1[~up] == 0.0)
        assert np.all(np.abs(np.where(up, near.k2, near.k1)) < 1e-3)
        L, M, N = readme.second_form(u, v_end, hm)
        assert np.all(L == 0.0) and np.all(M == 0.0) and np.all(np.isinf(N))
        n = readme.normal(u, v_end, hm)
        assert np.allclose(np.abs(n[:, 2]), 1.0) and np.allclose(n[:, :2], 0.0)
        near_n = readme.normal(u, v_end, hm * (1 - 1e-12))
        assert np.allclose(n, near_n, atol=1e-5)  # the limit from inside
        assert np.all(np.isfinite(readme.fold_angle(0, v_end, hm)))
    inside = readme.curvatures(u, 0.3, hm)
    assert all(np.all(np.isfinite(x)) for x in inside)


def test_mesh_export_with_fields_at_h_max(readme: gs.GoursatSurface, tmp_path: Path) -> None:
    meshio = pytest.importorskip("meshio")
    from goursat_sym.app.export import write_mesh

    p = write_mesh(readme, tmp_path / "hmax.vtu", readme.h_max, n_u=9, n_v=7)
    m = meshio.read(p)
    assert len(m.points) == 63
    for name, vals in m.point_data.items():
        assert not np.isnan(vals).any(), name
    rows = np.isclose(np.abs(m.points[:, 2]), abs(float(readme.z(1.0, readme.h_max))))
    assert np.all(np.isinf(m.point_data["H"][rows])) and np.all(np.isfinite(m.point_data["K"]))


def test_cli_mesh_at_h_max_writes_a_file(tmp_path: Path) -> None:
    from goursat_sym.app.cli import main

    s = gs.GoursatSurface(
        U1="2 + cos(u)",
        U2="sin(u)",
        U3="0.3*u",
        V1="cos(v)",
        V2="2*sin(v)",
        u_range=(0, 2),
        v_range=(-1, 1),
        folds=(1.0,),
    )
    out = tmp_path / "q.vtu"
    assert main(["mesh", "--h", repr(s.h_max), "--n-u", "8", "--n-v", "6", "--out", str(out)]) == 0
    assert out.stat().st_size > 0


def test_banana_normals_and_fold_angles_at_h_max() -> None:
    """The banana's normal kernel gives (nan, nan, +-1) at v = +-v0, h = h_max: the limit is +-e_z."""
    s = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold="tangent").surface
    u = np.array([0.3, 1.0504, 1.166013])
    for v_end in (-0.94, 0.94):
        n = s.normal(u, v_end, s.h_max)
        assert not np.isnan(n).any() and np.allclose(np.abs(n[:, 2]), 1.0)
        assert np.allclose(n, s.normal(u, v_end, s.h_max * (1 - 1e-12)), atol=1e-5)
        assert np.all(np.isfinite(s.fold_angle(0, v_end, s.h_max)))

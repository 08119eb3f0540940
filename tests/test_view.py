"""The interactive view: one self-contained HTML file, frames, sizes, bad input (no browser here)."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app.cli import main
from goursat_sym.app.meshing import mesh_arrays, mesh_fields
from goursat_sym.app.view import DEFAULT_FRAMES, MAX_VERTEX_FRAMES, ShellView, view
from goursat_sym.app.view.frames import ENERGY_RTOL
from goursat_sym.app.view.mirror import mirror_arrays
from goursat_sym.app.view.page import MIRROR_JS
from goursat_sym.errors import (
    DeformationError,
    DomainError,
    ExtraNotInstalledError,
    OutputError,
    ViewError,
)
from goursat_sym.model.families.banana import Banana

plotly = pytest.importorskip("plotly")

#: The README's banana (two arcs, a fold on the junction).
README_BANANA = dict(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")
#: The size bound: 24 frames of a 64 x 64 grid, mirrored or not, in <= 5 MB, plotly.js (its gl3d bundle,
#: 1.75 MB) included.
DATA_BOUND = 5_000_000


def _plotly_js_size() -> int:
    from plotly.offline import get_plotlyjs, get_plotlyjs_version

    from goursat_sym.app.view.page import GL3D, GL3D_VERSION

    if get_plotlyjs_version() == GL3D_VERSION:
        return len(GL3D.read_bytes())
    return len(get_plotlyjs().encode("utf-8"))


@pytest.fixture(scope="module")
def shell() -> Banana:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gs.errors.RestShapeWarning)
        return gs.banana(**README_BANANA)


@pytest.fixture(scope="module")
def default_views(shell, tmp_path_factory) -> dict[bool, ShellView]:
    """The default view (24 frames, 64 x 64) with and without the mirror image, built once."""
    out = tmp_path_factory.mktemp("view")
    return {m: view(shell, out=out / f"shell_{m}.html", mirror=m) for m in (True, False)}


_PAGE_FIGURE = re.compile(r'<script type="application/json" id="goursat-view-figure">(.*?)</script>', re.S)
_FLIP = np.array([1.0, -1.0, 1.0])


def _page_json(path: Path) -> dict:
    """The figure the page holds: the JSON of its application/json element, parsed."""
    (found,) = _PAGE_FIGURE.findall(path.read_text(encoding="utf-8"))
    return json.loads(found)


def _decode(a) -> np.ndarray:
    """A plotly typed-array spec {dtype, bdata} (base64, little-endian) or a plain list, as an array."""
    if isinstance(a, dict):
        return np.frombuffer(base64.b64decode(a["bdata"]), dtype=np.dtype(a["dtype"]).newbyteorder("<"))
    return np.asarray([np.nan if x is None else x for x in a])


def _previous_mirror(V: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How the view drew the mirror before the page computed it: the image y -> -y, triangles reversed."""
    return np.concatenate([V, V * _FLIP]), np.concatenate([T, T[:, ::-1] + V.shape[0]])


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp" in p.name)


# ------------------------------------------------------------------ the file
@pytest.mark.parametrize("mirror", [True, False])
def test_default_view_is_one_small_self_contained_file(default_views, mirror) -> None:
    sv = default_views[mirror]
    text = sv.path.read_text(encoding="utf-8")
    js = _plotly_js_size()
    data = sv.size - js
    print(
        f"\nview 24 frames 64 x 64 mirror={mirror}: {sv.size / 1e6:.2f} MB (data {data / 1e6:.2f} MB, "
        f"plotly.js {js / 1e6:.2f} MB), {sv.seconds:.2f} s"
    )
    # the whole file, plotly.js included: the page computes the mirror image, the file holds each vertex once
    from plotly.offline import get_plotlyjs_version

    from goursat_sym.app.view.page import GL3D_VERSION

    assert get_plotlyjs_version() == GL3D_VERSION, "the installed plotly inlines another plotly.js: see pyproject's pin"
    assert 0 < data and sv.size <= DATA_BOUND
    # plotly.js is inlined; nothing is fetched (no script or stylesheet from the network, no MathJax).
    assert "<script src=" not in text and "<link " not in text
    assert "Plotly.newPlot" in text and text.count("<script") == 5  # config, plotly.js, mirror.js, figure, run
    # float data as base64 typed arrays, with "/" unescaped inside them
    assert '"dtype":"f4"' in text and '"dtype":"u2"' in text
    bdata = re.findall(r'"bdata":"([^"]*)"', text)
    assert len(bdata) > 4 * DEFAULT_FRAMES and not any("\\" in b for b in bdata)


def test_frames_share_one_triangulation(default_views, shell) -> None:
    fig = default_views[True].figure
    s = shell.surface
    n = 2 * 64 * 64
    mesh = fig.data[0]
    assert mesh.type == "mesh3d" and len(mesh.x) == n and len(mesh.i) == 2 * 2 * 63 * 63
    assert mesh.i.dtype == np.uint16 and mesh.x.dtype == np.float32
    assert len(fig.frames) == DEFAULT_FRAMES
    hs = np.linspace(0.0, 0.99 * s.h_max, DEFAULT_FRAMES)
    for frame in fig.frames:
        m = frame.data[0]
        assert m.i is None and m.j is None and m.k is None  # given once, in the base figure
        assert m.x.dtype == np.float32 and len(m.x) == n and len(m.intensity) == n
    assert [fr.traces for fr in fig.frames] == [fig.frames[0].traces] * DEFAULT_FRAMES
    # frame k is the grid at h_k and its mirror image y -> -y
    k = DEFAULT_FRAMES - 1
    V, _ = mesh_arrays(s, hs[k], 64, 64, False, False)
    m = fig.frames[k].data[0]
    got = np.stack([m.x, m.y, m.z], axis=1)
    np.testing.assert_array_equal(got[: n // 2], V.astype(np.float32))
    np.testing.assert_array_equal(got[n // 2 :], (V * [1.0, -1.0, 1.0]).astype(np.float32))
    np.testing.assert_allclose(
        m.intensity[: n // 2], mesh_fields(s, hs[k], 64, 64, False, False, 0.3)["H"], rtol=1e-6, atol=1e-7
    )
    # the mirror triangles are the originals reversed, shifted past the original vertices
    i, j, kk = (np.asarray(a, dtype=np.int64) for a in (mesh.i, mesh.j, mesh.k))
    half = i.size // 2
    np.testing.assert_array_equal(i[half:], kk[:half] + n // 2)
    np.testing.assert_array_equal(j[half:], j[:half] + n // 2)
    # the vertices move
    x0, x1 = np.asarray(fig.frames[0].data[0].x), np.asarray(fig.frames[k].data[0].x)
    assert float(np.max(np.abs(x1 - x0))) > 0.1


def test_html_bdata_decodes_to_the_frame_arrays(default_views) -> None:
    """The base64 strings in the file (slashes unescaped) are the float32 bytes of the frames."""
    sv = default_views[False]
    text = sv.path.read_text(encoding="utf-8")
    want = np.asarray(sv.figure.frames[5].data[0].y, dtype=np.float32)
    blob = base64.b64encode(want.tobytes()).decode("ascii")
    assert f'"bdata":"{blob}"' in text


def test_page_holds_one_half_and_the_mirror_rule_gives_the_previous_mesh(default_views, shell) -> None:
    """The page's JSON, decoded here, plus the mirror rule applied here, is the mesh the view drew before."""
    s, n = shell.surface, 64 * 64
    page = _page_json(default_views[True].path)
    assert page["mirror"] == [0, 1] and page["config"]["displaylogo"] is False
    base = page["data"][0]
    T = np.stack([_decode(base[c]).astype(np.int64) for c in "ijk"], axis=1)
    assert T.shape == (2 * 63 * 63, 3) and base["i"]["dtype"] == "u2"
    hs = np.linspace(0.0, 0.99 * s.h_max, DEFAULT_FRAMES)
    lo, hi = default_views[True].figure.data[0].cmin, default_views[True].figure.data[0].cmax
    for k in (0, 9, DEFAULT_FRAMES - 1):
        mesh = page["frames"][k]["data"][0]
        V = np.stack([_decode(mesh[c]) for c in "xyz"], axis=1)
        assert V.dtype == np.float32 and V.shape == (n, 3)  # one half: each vertex once
        V0, T0 = mesh_arrays(s, hs[k], 64, 64, False, False)
        want_V, want_T = _previous_mirror(V0.astype(np.float32), T0)
        got_V, got_T = _previous_mirror(V, T)
        np.testing.assert_array_equal(got_V, want_V)
        np.testing.assert_array_equal(got_T, want_T)
        want_c = np.clip(mesh_fields(s, hs[k], 64, 64, False, False, 0.3)["H"], lo, hi)
        np.testing.assert_allclose(_decode(mesh["intensity"]), want_c, rtol=1e-6, atol=1e-7)
        # the fold line of the half; the page appends a gap and its image
        fold = np.stack([_decode(page["frames"][k]["data"][1][c]) for c in "xyz"], axis=1)
        P = s.points(s.folds[0], np.linspace(*s.v_range, 64), hs[k])
        np.testing.assert_allclose(fold, P, rtol=1e-6, atol=1e-6)
    # the base traces start at frame 0
    np.testing.assert_array_equal(_decode(base["y"]), _decode(page["frames"][0]["data"][0]["y"]))
    # every coordinate the page stores for the shell: x, y, z of n vertices per frame and the base
    stored = sum(_decode(tr[c]).size for tr in [base] + [f["data"][0] for f in page["frames"]] for c in "xyz")
    assert stored == 3 * n * (DEFAULT_FRAMES + 1)
    # the drawn figure is the same rule, applied in Python
    drawn = default_views[True].figure.frames[5].data[0]
    V5 = np.stack([_decode(page["frames"][5]["data"][0][c]) for c in "xyz"], axis=1)
    np.testing.assert_array_equal(np.stack([drawn.x, drawn.y, drawn.z], axis=1), _previous_mirror(V5, T)[0])


def test_unmirrored_page_and_the_script_once(default_views) -> None:
    page = _page_json(default_views[False].path)
    assert page["mirror"] == [] and _decode(page["data"][0]["x"]).size == 64 * 64
    script = MIRROR_JS.read_text(encoding="utf-8")
    for sv in default_views.values():
        text = sv.path.read_text(encoding="utf-8")
        assert text.count(script) == 1 and text.count("var goursatView") == 1
    assert default_views[False].figure is default_views[False].page  # nothing to complete
    assert len(default_views[True].page.data[0].x) == 64 * 64 and default_views[True].mirrored == (0, 1)


def test_mirror_rule_refuses_other_traces() -> None:
    with pytest.raises(ViewError, match="mirror: expected a trace of type mesh3d or scatter3d, got 'scatter'"):
        mirror_arrays("scatter", {"x": [0.0]})
    out = mirror_arrays("scatter3d", {"x": [1.0, 2.0], "y": [3.0, 4.0]})
    np.testing.assert_array_equal(out["y"], [3.0, 4.0, np.nan, -3.0, -4.0])
    assert set(out) == {"x", "y"}


def _node() -> str:
    node = shutil.which("node") or shutil.which("nodejs")
    if node is None:
        pytest.skip("node is not installed: the page's script is checked in the browser test only")
    return node


#: Runs js/mirror.js on a page's figure with a stand-in Plotly; prints what Plotly.newPlot and addFrames got.
_NODE_HARNESS = r"""
const fs = require("fs"), vm = require("vm");
const [script, figure] = process.argv.slice(2);
const got = {};
globalThis.Plotly = {
  newPlot(id, data, layout, config) { Object.assign(got, {id, data, layout, config}); return Promise.resolve(); },
  addFrames(id, frames) { got.frames = frames; return Promise.resolve(); },
};
vm.runInThisContext(fs.readFileSync(script, "utf8"));
goursatView("goursat-view", JSON.parse(fs.readFileSync(figure, "utf8"))).then(() =>
  process.stdout.write(JSON.stringify(got, (k, v) => (ArrayBuffer.isView(v) ? Array.from(v) : v))));
"""


@pytest.mark.slow
def test_mirror_script_is_valid_javascript() -> None:
    done = subprocess.run([_node(), "--check", str(MIRROR_JS)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


@pytest.mark.slow
def test_mirror_script_draws_the_previous_mesh_in_every_frame(shell, tmp_path) -> None:
    """The page's script (run by node, Plotly stubbed) hands plotly the mirrored mesh, in the base and each frame."""
    s, hs = shell.surface, [0.0, 0.3 * shell.surface.h_max]
    sv = view(shell, hs, out=tmp_path / "v.html", n_u=7, n_v=5, energy=False)
    (tmp_path / "figure.json").write_text(json.dumps(_page_json(sv.path)), encoding="utf-8")
    (tmp_path / "harness.js").write_text(_NODE_HARNESS, encoding="utf-8")
    done = subprocess.run(
        [_node(), str(tmp_path / "harness.js"), str(MIRROR_JS), str(tmp_path / "figure.json")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout)
    assert got["id"] == "goursat-view" and len(got["frames"]) == 2 and got["config"]["responsive"] is True
    vv = np.linspace(*s.v_range, 5)
    for k, h in enumerate(hs):
        V0, T0 = mesh_arrays(s, h, 7, 5, False, False)
        want_V, want_T = _previous_mirror(V0.astype(np.float32), T0)
        mesh, fold = got["frames"][k]["data"]
        np.testing.assert_array_equal(np.stack([mesh[c] for c in "xyz"], axis=1), want_V)
        assert len(mesh["intensity"]) == 70 and mesh["intensity"][:35] == mesh["intensity"][35:]
        drawn = sv.figure.frames[k].data[0]  # the Python rule: the same arrays
        np.testing.assert_array_equal(np.stack([drawn.x, drawn.y, drawn.z], axis=1), want_V)
        P = s.points(s.folds[0], vv, h)
        line = np.array([[np.nan if x is None else x for x in fold[c]] for c in "xyz"]).T
        np.testing.assert_allclose(line, np.concatenate([P, np.full((1, 3), np.nan), P * _FLIP]), rtol=1e-6, atol=1e-6)
    base = got["data"][0]
    np.testing.assert_array_equal(np.stack([base[c] for c in "ijk"], axis=1), want_T)
    np.testing.assert_array_equal(
        np.stack([base[c] for c in "xyz"], axis=1), np.stack([got["frames"][0]["data"][0][c] for c in "xyz"], axis=1)
    )


def test_colour_scale_fixed_over_frames(default_views, shell) -> None:
    fig = default_views[True].figure
    mesh = fig.data[0]
    s = shell.surface
    vals = np.concatenate(
        [mesh_fields(s, h, 64, 64, False, False, 0.3)["H"] for h in np.linspace(0.0, 0.99 * s.h_max, DEFAULT_FRAMES)]
    )
    assert mesh.cmin == pytest.approx(float(vals.min()), rel=1e-12)
    assert mesh.cmax == pytest.approx(float(vals.max()), rel=1e-12)
    for frame in fig.frames:
        assert frame.data[0].cmin is None  # one scale, set once
        inten = np.asarray(frame.data[0].intensity, dtype=np.float64)
        assert np.all(inten >= np.float32(mesh.cmin) - 1e-6) and np.all(inten <= np.float32(mesh.cmax) + 1e-6)


def test_folds_and_energy_marker_follow_the_frames(default_views, shell) -> None:
    fig = default_views[True].figure
    s = shell.surface
    hs = np.linspace(0.0, 0.99 * s.h_max, DEFAULT_FRAMES)
    names = [t.name for t in fig.data]
    assert names == ["shell", "folds", "bending", "fold", "total", "at h"]
    assert fig.frames[0].traces == (0, 1, 5)
    k = 17
    folds, marker = fig.frames[k].data[1], fig.frames[k].data[2]
    # the fold line u = u_fold and its mirror image, NaN between them
    P = s.points(s.folds[0], np.linspace(*s.v_range, 64), hs[k])
    xyz = np.stack([folds.x, folds.y, folds.z], axis=1)
    assert xyz.shape == (2 * 64 + 1, 3) and np.all(np.isnan(xyz[64]))
    np.testing.assert_allclose(xyz[:64], P, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(xyz[65:], P * [1, -1, 1], rtol=1e-6, atol=1e-6)
    eb = float(s.bending_energy(hs[k], rtol=ENERGY_RTOL))
    ef = float(s.fold_energy(hs[k], rtol=ENERGY_RTOL))
    assert list(marker.x) == [pytest.approx(hs[k])] * 3
    np.testing.assert_allclose(marker.y, [eb, ef, eb + ef], rtol=1e-9)
    assert eb > 0 and ef > 0
    # the title names the parameters and h_max
    title = fig.layout.title.text
    assert "R1=1" in title and "alpha1=0.7752" in title and "fold='jun1'" in title
    assert f"h_max = {s.h_max:.6g}" in title


def test_h_max_frame_is_finite_and_clipped(plain, tmp_path) -> None:
    """At h = h_max the bending density is +inf at the v ends: clipped to cmax; the energy point is left out."""
    hs = [0.0, 0.5 * plain.h_max, plain.h_max]
    sv = view(plain, hs, field="bending_density", out=tmp_path / "v.html", n_u=12, n_v=9)
    fig = sv.figure
    assert fig.layout.title.text.startswith("surface U1=")
    last = np.asarray(fig.frames[2].data[0].intensity, dtype=np.float64)
    every = np.concatenate([mesh_fields(plain, h, 12, 9, False, False, 0.3)["bending_density"] for h in hs])
    dens = every[-12 * 9 :]
    assert np.isinf(dens).any() and np.all(np.isfinite(last))
    assert fig.data[0].cmax == pytest.approx(float(np.max(every[np.isfinite(every)])))
    assert fig.data[0].cmin == pytest.approx(0.0, abs=1e-12)  # h = 0: no change of curvature
    np.testing.assert_array_equal(last[np.isinf(dens)], np.float32(fig.data[0].cmax))
    marker = fig.frames[2].data[-1]
    assert marker.y[0] is None  # bending energy +inf: no marker drawn
    text = sv.path.read_text(encoding="utf-8")
    figure_json = text.split('id="goursat-view-figure">', 1)[1].split("</script>", 1)[0]
    assert "Infinity" not in figure_json and "NaN" not in figure_json


def test_no_folds_no_energy(plain, tmp_path) -> None:
    sv = view(plain, [0.0, 0.3], field="K", out=tmp_path / "v.html", n_u=8, n_v=6, energy=False)
    assert [t.type for t in sv.figure.data] == ["mesh3d"]
    assert sv.figure.frames[0].traces == (0,)
    assert len(sv.figure.data[0].x) == 48  # a plain surface is not mirrored by default


# ------------------------------------------------------------ the entry points
def test_entry_points_and_shell_view(shell, plain, banana, tmp_path) -> None:
    assert gs.view is view
    assert not hasattr(shell, "view") and not hasattr(plain, "view")  # one spelling: gs.view(shell, ...)
    a = gs.view(shell, [0.1], out=tmp_path / "a.html", n_u=6, n_v=5, energy=False)
    b = gs.view(shell.surface, 0.1, out=tmp_path / "b.html", n_u=6, n_v=5, energy=False)
    c = gs.view(plain, 0.1, out=tmp_path / "c.html", n_u=6, n_v=5, energy=False)
    d = gs.view(banana, 0.1, out=tmp_path / "d.html", n_u=6, n_v=5, mirror=False, energy=False)
    assert isinstance(a, ShellView) and a.path == tmp_path / "a.html"
    assert [len(x.figure.data[0].x) for x in (a, b, c, d)] == [60, 60, 30, 30]  # mirror: Banana yes, plain no
    assert Path(a) == a.path and str(a) == str(a.path) and "<html>" in open(a, encoding="utf-8").read(100)
    html = a._repr_html_()
    assert (
        html.startswith('<iframe srcdoc="&lt;!doctype html&gt;') and "Plotly.newPlot" in html and "<script" not in html
    )
    assert _leftovers(tmp_path) == []


def test_cli_view(tmp_path, capsys) -> None:
    out = tmp_path / "cli.html"
    assert main(["view", "--h", "0", "0.2", "--n-u", "8", "--n-v", "6", "--field", "K", "--out", str(out)]) == 0
    line = capsys.readouterr().out
    assert f"wrote {out}" in line and "2 frames" in line and out.stat().st_size > 1_000_000  # plotly.js inlined
    assert main(["view", "--field", "curvature", "--out", str(tmp_path / "x.html")]) == 1
    assert "ViewError: field: expected one of K, H, k1, k2, bending_density" in capsys.readouterr().err
    assert main(["view", "--h", "9", "--out", str(tmp_path / "x.html")]) == 1
    assert "DeformationError: h: expected every h in [0, h_max]" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("kwargs", "exc", "fragment"),
    [
        (dict(field="curvature"), ViewError, "field: expected one of K, H, k1, k2, bending_density, got 'curvature'"),
        (dict(h=-0.1), DeformationError, "got -0.1 (index 0 of 1)"),
        (dict(h=[0.0, 2.0]), DeformationError, "expected every h in [0, h_max] = [0, 1.649"),
        (dict(h=[0.1, float("nan")]), DeformationError, "got nan (index 1 of 2)"),
        (dict(h=[]), ViewError, "expected a non-empty 1-D sequence of h values, got shape (0,)"),
        (dict(h="abc"), DeformationError, "expected a number or a sequence of numbers, got 'abc'"),
        (dict(nu=0.7), ViewError, "nu: expected Poisson's ratio in (-1, 0.5], got 0.7"),
        (dict(n_u=1), DomainError, "mesh n_u: expected an integer >= 2, got 1"),
        (
            dict(n_u=501, n_v=500, h=[0.0, 0.1, 0.2, 0.3]),
            ViewError,
            f"expected at most {MAX_VERTEX_FRAMES:,} vertex-frames (vertices drawn x frames) "
            "for a browser, got 501 x 500 x "
            "4 frames = 1,002,000",
        ),
    ],
)
def test_bad_input(plain, tmp_path, kwargs, exc, fragment) -> None:
    out = tmp_path / "v.html"
    kw = dict(out=out, n_u=8, n_v=6, energy=False) | kwargs
    t0 = time.perf_counter()
    with pytest.raises(exc) as info:
        view(plain, **kw)
    assert fragment in str(info.value), str(info.value)
    assert "expected" in str(info.value) and "got" in str(info.value)
    assert time.perf_counter() - t0 < 2.0  # checked before any frame is computed
    assert not out.exists() and _leftovers(tmp_path) == []


def test_bad_surface(tmp_path) -> None:
    with pytest.raises(
        ViewError,
        match=r"expected a gs.GoursatSurface or a family's member \(an object whose .surface is one\), got str",
    ):
        view("banana", out=tmp_path / "v.html")


def test_mirrored_grid_bound_counts_the_mirror(shell, tmp_path) -> None:
    with pytest.raises(ViewError, match=r"got 101 x 100 x 2 \(mirror\) x 50 frames = 1,010,000"):
        view(shell, np.linspace(0, 0.1, 50), out=tmp_path / "v.html", n_u=101, n_v=100)


def test_unwritable_output(plain, tmp_path) -> None:
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder", encoding="utf-8")
    with pytest.raises(OutputError, match="expected a folder that can be created"):
        view(plain, [0.0], out=blocker / "v.html", n_u=6, n_v=5, energy=False)
    assert blocker.read_text(encoding="utf-8") == "not a folder" and _leftovers(tmp_path) == []


def test_without_plotly_names_the_extra(plain, tmp_path, monkeypatch) -> None:
    for name in [m for m in sys.modules if m == "plotly" or m.startswith("plotly.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "plotly", None)  # import plotly -> ImportError
    with pytest.raises(ExtraNotInstalledError) as info:
        view(plain, [0.0], out=tmp_path / "v.html", n_u=6, n_v=5)
    assert isinstance(info.value, ImportError)
    assert "pip install 'goursat_sym[view]'" in str(info.value) and "expected plotly" in str(info.value)
    assert not (tmp_path / "v.html").exists()


def test_old_plotly_is_refused(plain, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(plotly, "__version__", "5.24.1")
    with pytest.raises(ExtraNotInstalledError, match=r"expected plotly >= 6 .* got plotly 5\.24\.1"):
        view(plain, [0.0], out=tmp_path / "v.html", n_u=6, n_v=5)

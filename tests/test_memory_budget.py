"""The memory budget: size-proportional requests refuse early, points run in chunks.

Every probe sets a small budget through GOURSAT_SYM_MEMORY_BUDGET (or asks for sizes no machine holds), so
nothing here allocates much; the peak of points on 10^6 points is measured in a child process (slow).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app import large_files
from goursat_sym.app.cli import main
from goursat_sym.app.export import export_bytes, file_bytes, write_mesh
from goursat_sym.app.meshing import build_mesh, grid_fields, mesh_bytes
from goursat_sym.app.scene import parse_scene
from goursat_sym.app.scene.footprint import CSV_VALUE_BYTES
from goursat_sym.errors import DomainError, GoursatError, MemoryBudgetError
from goursat_sym.runtime import budget, chunks, nodes
from goursat_sym.runtime.budget import ENV

ROOT = Path(__file__).resolve().parents[1]

SCENE = """[scene]
name = "big"
[surface]
U1 = "2 + cos(u)"
U2 = "sin(u)"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0.0, 2.0]
v_range = [-1.0, 1.0]
[outputs]
%s
"""


@pytest.fixture
def small_budget(monkeypatch: pytest.MonkeyPatch):
    """A 64 MiB budget (and a way to set another)."""
    monkeypatch.setenv(ENV, "64M")
    return lambda value: monkeypatch.setenv(ENV, str(value))


def _refuses_fast(call, *fragments: str) -> str:
    t = time.perf_counter()
    with pytest.raises(MemoryBudgetError) as info:
        call()
    assert time.perf_counter() - t < 1.0
    text = str(info.value)
    for f in ("expected", "got an estimated", "memory budget", ENV, *fragments):
        assert f in text, text
    return text


# ------------------------------------------------------------------ the budget itself
@pytest.mark.parametrize(
    "text,value",
    [
        ("4096", 4096),
        ("512M", 2**29),
        ("1.5G", 3 * 2**29),
        ("2GiB", 2**31),
        ("64 mb", 2**26),
        ("1t", 2**40),
        ("3k", 3072),
    ],
)
def test_sizes_parse_with_binary_suffixes(text: str, value: int) -> None:
    assert budget.parse_size(text) == value


@pytest.mark.parametrize("text", ["lots", "-1G", "0", "1X", ""])
def test_a_malformed_variable_is_a_typed_error(text: str) -> None:
    with pytest.raises(MemoryBudgetError, match=f"{ENV}: expected a positive number of bytes"):
        budget.parse_size(text)


def test_budget_is_a_quarter_of_the_available_memory_or_the_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV, raising=False)
    monkeypatch.setattr(budget, "available_memory", lambda: 8 * 2**30)
    assert budget.budget() == (2 * 2**30, "1/4 of the 8 GiB available")
    monkeypatch.setattr(budget, "available_memory", lambda: None)
    assert budget.budget()[0] == budget.FALLBACK == 2 * 2**30
    monkeypatch.setenv(ENV, "3G")
    assert budget.budget() == (3 * 2**30, f"{ENV}=3G")


def test_available_memory_reads_meminfo() -> None:
    avail = budget.available_memory()
    meminfo = Path("/proc/meminfo")
    if not meminfo.exists():
        pytest.skip("no /proc/meminfo")
    kib = next(int(x.split()[1]) for x in meminfo.read_text().splitlines() if x.startswith("MemAvailable:"))
    assert avail is not None and abs(avail - kib * 1024) < 0.2 * kib * 1024  # it changes between the two reads


def test_the_error_is_a_memory_error_and_a_goursat_error(small_budget) -> None:
    with pytest.raises(MemoryError):
        budget.check("x", 2**40, "a lot", "Ask for less")
    assert issubclass(MemoryBudgetError, GoursatError)


def test_small_requests_skip_the_system_call_unless_the_variable_is_set(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV, raising=False)
    monkeypatch.setattr(budget, "available_memory", lambda: 0)  # nothing available: every checked request fails
    budget.check("x", budget.ALWAYS_ALLOWED, "small", "fix")
    with pytest.raises(MemoryBudgetError):
        budget.check("x", budget.ALWAYS_ALLOWED + 1, "larger", "fix")
    monkeypatch.setenv(ENV, "1K")
    with pytest.raises(MemoryBudgetError):
        budget.check("x", 2048, "small", "fix")


# ------------------------------------------------------------------ huge requests refuse fast
def test_mesh_20000_squared_refuses_naming_the_size(plain, small_budget) -> None:
    text = _refuses_fast(
        lambda: plain.mesh(0.1, n_u=20000, n_v=20000), "20,000 x 20,000", "GiB", "64 MiB", "Pass smaller n_u, n_v"
    )
    est = 20000 * 20000 * budget.MESH_NODE_BYTES
    assert f"{est / 2**30:.3g} GiB" in text


@pytest.mark.parametrize("call", ["mesh", "mesh_nodes", "isometry_report"])
def test_a_count_of_1e9_fails_fast_with_any_budget(plain, monkeypatch: pytest.MonkeyPatch, call: str) -> None:
    monkeypatch.setenv(ENV, "4G")  # the estimate stops it before any array or loop of 10^9 nodes
    fn = {
        "mesh": lambda: plain.mesh(0.1, n_u=10**9),
        "mesh_nodes": lambda: plain.mesh_nodes(10**9, 64),
        "isometry_report": lambda: plain.isometry_report(0.1, n_u=10**9),
    }[call]
    _refuses_fast(fn, "1,000,000,0")


@pytest.mark.parametrize("n_u", [-5, 0, 1, 2.5, True, "64"])
def test_bad_counts_keep_their_domain_errors(plain, small_budget, tmp_path, n_u) -> None:
    with pytest.raises(DomainError, match=r"mesh n_u: expected an integer >= 2, got"):
        plain.mesh(0.1, n_u=n_u)
    with pytest.raises(DomainError, match=r"mesh n_u: expected an integer >= 2, got"):
        write_mesh(plain, tmp_path / "never.vtu", 0.1, n_u=n_u)
    assert not (tmp_path / "never.vtu").exists()


def test_points_on_1e7_broadcast_points_refuse_without_allocating(plain, small_budget) -> None:
    u, v = np.linspace(0.0, 2.0, 10**4)[:, None], np.linspace(-1.0, 1.0, 10**3)
    _refuses_fast(lambda: plain.points(u, v, 0.1), "10,000,000 points x 3 outputs", "slices")
    for call in (
        lambda: plain.theta(u, np.full((1, 10**3), 0.1)),
        lambda: plain.z(v, u * 0.0),
        lambda: plain.normal(u, v, 0.1),
        lambda: plain.curvatures(u, v, 0.1),
        lambda: plain.first_form(u, v),
    ):
        _refuses_fast(call, "10,000,000 points")


def test_fold_angle_refuses(fold_u3, small_budget) -> None:
    _refuses_fast(lambda: fold_u3.fold_angle(0, np.linspace(-1, 1, 10**4)[:, None], np.zeros((1, 10**3))), "fold_angle")


def test_exports_views_and_meshes_of_the_app_refuse(plain, banana, small_budget, tmp_path) -> None:
    _refuses_fast(
        lambda: write_mesh(plain, tmp_path / "m.vtu", 0.1, n_u=3000, n_v=3000),
        "mesh export",
        "3,000 x 3,000 grid written as vtu with point fields",
    )
    _refuses_fast(lambda: build_mesh(banana, 0.1, 1000, 1000, mirror=True), "with its mirror image")
    _refuses_fast(lambda: grid_fields(plain, 0.1, 1000, 1000), "mesh fields")
    _refuses_fast(
        lambda: gs.view(plain, [0.0, 0.1], n_u=500, n_v=500, out=tmp_path / "v.html"),
        "view",
        "500 x 500 vertices x 2 frames",
    )
    assert sorted(os.listdir(tmp_path)) == []


def test_a_scene_mesh_within_the_parser_cap_refuses_before_computing(small_budget, tmp_path) -> None:
    scene = parse_scene(SCENE % "mesh = {h = [0.1], n_u = 10000, n_v = 10000}")
    scene.check()  # builds the surface (a first compile is not what is timed)
    text = _refuses_fast(lambda: scene.run(tmp_path / "out"), "outputs.mesh", "10,000 x 10,000 mesh")
    assert text.startswith("scene <big>: outputs.mesh: expected")
    assert not (tmp_path / "out").exists()
    scene = parse_scene(SCENE % "points = {h = [0.0, 0.1], n_u = 10000, n_v = 1000}")
    scene.check()
    _refuses_fast(lambda: scene.run(tmp_path / "out"), "outputs.points", "20,000,000 rows x 6 columns")


def test_cli_mesh_refuses_in_one_line(small_budget, tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.vtu"
    assert main(["mesh", "shape_only", "--n-u", "100000", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("goursat-sym mesh: MemoryBudgetError: mesh export: expected"), err
    assert "warning" not in err[0] and not out.exists()


# ------------------------------------------------------------------ just under the budget
def test_a_mesh_just_under_the_budget_works_and_one_more_row_does_not(plain, small_budget) -> None:
    est = 40 * 30 * budget.MESH_NODE_BYTES + budget.transient(40 * 30)
    small_budget(est)
    V, T = plain.mesh(0.1, 40, 30)
    assert V.shape == (1200, 3) and T.shape == (2 * 39 * 29, 3)
    with pytest.raises(MemoryBudgetError):
        plain.mesh(0.1, 41, 30)


def test_an_export_just_under_the_budget_is_written(plain, small_budget, tmp_path) -> None:
    small_budget(export_bytes(24 * 16, "vtu", fields=True))
    assert write_mesh(plain, tmp_path / "m.vtu", 0.1, 24, 16).stat().st_size > 0
    with pytest.raises(MemoryBudgetError):
        write_mesh(plain, tmp_path / "n.vtu", 0.1, 25, 16)
    assert not (tmp_path / "n.vtu").exists()


def test_estimates_grow_with_what_is_asked() -> None:
    n = 10**6
    assert mesh_bytes(n) < mesh_bytes(n, mirror=True) < mesh_bytes(n, mirror=True, fields=True)
    assert export_bytes(n, "ply") < export_bytes(n, "vtu") < export_bytes(n, "vtu", fields=True)
    assert export_bytes(n, "vtu", fields=True) < export_bytes(n, "vtu", mirror=True, fields=True)
    assert budget.TRANSIENT_POINTS == 2 * chunks.CHUNK  # the largest chunk of a call has < 2 CHUNK points


# ------------------------------------------------------------------ chunks
def test_spans_cover_every_point_in_chunks_of_at_least_the_size() -> None:
    for n in (0, 1, 99, 100, 101, 199, 200, 1234):
        s = chunks.spans(n, 100)
        assert [lo for lo, _ in s[1:]] == [hi for _, hi in s[:-1]]
        assert (s[0][0], s[-1][1]) == (0, n) if n else s == []
        assert all(hi - lo >= 100 for lo, hi in s) or len(s) == 1
        assert all(hi - lo < 200 for lo, hi in s)


def test_gather_takes_broadcast_values_without_expanding_them() -> None:
    a = np.arange(12.0).reshape(3, 4)
    col, row = np.arange(3.0)[:, None], np.arange(4.0)[None, :]
    full = (a + col * 0).reshape(-1)
    for sel in (slice(2, 9), np.array([0, 5, 11])):
        np.testing.assert_array_equal(chunks.gather(a, (3, 4), sel), full[sel])
        np.testing.assert_array_equal(chunks.gather(col, (3, 4), sel), np.broadcast_to(col, (3, 4)).reshape(-1)[sel])
        np.testing.assert_array_equal(chunks.gather(row, (3, 4), sel), np.broadcast_to(row, (3, 4)).reshape(-1)[sel])
    assert chunks.gather(np.array(2.5), (3, 4), slice(0, 5)).tolist() == [2.5] * 5


@pytest.mark.parametrize("size,n,m", [(4096, 20_000, (140, 150)), (1000, 3_500, (50, 60))])
def test_chunked_results_equal_one_call(
    fold_u3, monkeypatch: pytest.MonkeyPatch, size: int, n: int, m: tuple[int, int]
) -> None:
    """Bit for bit: chunks of >= 4096 points run the vectorised kernels when one call does (>= 4096 points),
    and the point-by-point ones when it does not (fewer than 4096, second case)."""
    s = fold_u3
    rng = np.random.default_rng(3)
    u, v = rng.uniform(0.0, 2.0, n), rng.uniform(-1.0, 1.0, n)
    h = rng.choice([0.0, 0.2, 0.5], n)
    calls = {
        "points": lambda: s.points(u, v, 0.5),
        "points h": lambda: s.points(u, v, h),
        "points grid": lambda: s.points(u[: m[0], None], v[None, : m[1]], 0.3),
        "theta": lambda: s.theta(u, h),
        "z": lambda: s.z(v, 0.4),
        "normal": lambda: s.normal(u, v, 0.5),
        "fold_angle": lambda: s.fold_angle(0, v, 0.5),
        "unit_normal": lambda: s.shape.unit_normal(0.3, u, v),
        "mesh": lambda: s.mesh(0.3, *m)[0],
    }
    monkeypatch.setattr(chunks, "CHUNK", 2**40)
    whole = {k: f() for k, f in calls.items()}
    monkeypatch.setattr(chunks, "CHUNK", size)
    for k, f in calls.items():
        np.testing.assert_array_equal(f(), whole[k], err_msg=k)


def test_chunked_points_agree_with_the_closed_form_rest_shape(plain) -> None:
    """At h = 0 (U3 = 0, eps = sign(w) = +1): S = (V1 U1, V1 U2, V2), an independent computation."""
    u = np.linspace(0.0, 2.0, 3 * chunks.CHUNK + 17)
    v = np.linspace(-1.0, 1.0, u.size)
    P = plain.points(u, v, 0.0)
    np.testing.assert_allclose(
        P, np.stack([np.cos(v) * (2 + np.cos(u)), np.cos(v) * np.sin(u), 2 * np.sin(v)], 1), rtol=0, atol=1e-13
    )


def test_empty_inputs_give_empty_results(plain) -> None:
    assert plain.points([], 0.1, 0.1).shape == (0, 3)
    assert plain.theta(np.zeros((0, 4)), 0.1).shape == (0, 4)


def test_allot_matches_the_one_at_a_time_greedy_rule() -> None:
    def greedy(lengths: np.ndarray, cells: int) -> np.ndarray:
        c = np.ones(lengths.size, dtype=np.int64)
        for _ in range(cells - lengths.size):
            c[int(np.argmax(lengths / c))] += 1
        return c

    rng = np.random.default_rng(5)
    for _ in range(300):
        k = int(rng.integers(1, 7))
        lengths = rng.uniform(0.01, 3.0, k) if rng.random() < 0.5 else np.round(rng.uniform(0.1, 3.0, k), 1)
        cells = int(rng.integers(k, 400))
        np.testing.assert_array_equal(nodes._allot(lengths, cells), greedy(lengths, cells))
    t = time.perf_counter()
    assert nodes._allot(np.array([1.0, 2.0, 0.5]), 10**8).sum() == 10**8  # no loop over the cells
    assert time.perf_counter() - t < 0.1


# ------------------------------------------------------------------ the CLI's large-file warning
def test_cli_mesh_warns_in_one_line_above_the_threshold(
    monkeypatch: pytest.MonkeyPatch, tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "m.ply"
    argv = ["mesh", "shape_only", "--n-u", "16", "--n-v", "8", "--out", str(out)]
    assert main(argv) == 0 and capsys.readouterr().err == ""
    monkeypatch.setattr(large_files, "LARGE_FILE_BYTES", 1000)
    assert main(argv) == 0
    err = capsys.readouterr().err.strip().splitlines()
    size = budget.format_bytes(file_bytes(16 * 8, "ply", fields=True))
    assert err == [
        f"goursat-sym mesh: warning: {out} will be about {size} (more than 1000 B); writing it. "
        "Pass smaller --n-u, --n-v (or a format without point data: ply, stl)."
    ]
    assert out.stat().st_size > 0


def test_cli_run_warns_for_a_large_table(
    monkeypatch: pytest.MonkeyPatch, tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "s.toml").write_text(SCENE % "points = {h = [0.1], n_u = 8, n_v = 8}")
    monkeypatch.setattr(large_files, "LARGE_FILE_BYTES", 64 * 6 * 19)
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        f"goursat-sym run: warning: {tmp_path / 'out' / 'points.csv'} will be about 7.5 KiB"
    ), err
    written = (tmp_path / "out" / "points.csv").stat().st_size
    assert abs(written - 64 * 6 * CSV_VALUE_BYTES) < 0.25 * written


@pytest.mark.parametrize("fmt", ["vtu", "vtk", "ply", "obj", "stl"])
def test_file_size_estimates_are_within_a_quarter(banana, tmp_path, fmt: str) -> None:
    for mirror in (False, True):
        p = write_mesh(banana, tmp_path / f"m.{fmt}", 0.1, 120, 90, mirror=mirror)
        est = file_bytes(120 * 90, fmt, mirror, fields=True)
        assert abs(est - p.stat().st_size) < 0.25 * p.stat().st_size, (mirror, est, p.stat().st_size)


# ------------------------------------------------------------------ the peak of points on 10^6 points
_PEAK = textwrap.dedent("""
    import gc, json, resource, sys
    from pathlib import Path
    import numpy as np
    import goursat_sym as gs
    from goursat_sym.runtime.chunks import map_points

    def hwm():
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)",
                          u_range=(0.0, 2.0), v_range=(-1.0, 1.0), folds=(1.0,))
    n = int(sys.argv[1])
    u, v = np.linspace(0.0, 2.0, n), np.linspace(-1.0, 1.0, n)
    s.points(u[:100_000], v[:100_000], 0.3)  # compile, load, the theta and U3 integrals at h = 0.3
    gc.collect()
    try:
        Path("/proc/self/clear_refs").write_text("5")  # the high-water mark back to the current RSS
    except OSError:
        pass
    base = hwm()
    P = s.points(u, v, 0.3)
    print(json.dumps({"peak": hwm() - base, "result": P.nbytes}))
""")


@pytest.mark.slow
def test_points_on_1e6_points_peak_below_3_5_times_the_result() -> None:
    """61 chunks of CHUNK points: a peak that grows with n (22-27x, unchunked) fails here as it does at 10^7."""
    n = 10**6
    env = dict(os.environ, MALLOC_MMAP_THRESHOLD_="65536")  # freed arrays return their pages: live arrays only
    env.pop(ENV, None)
    out = subprocess.run(
        [sys.executable, "-c", _PEAK, str(n)], capture_output=True, text=True, env=env, timeout=900, check=True
    )
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["result"] == n * 3 * 8
    # measured here: 2.0x at 10^6, 1.7x at 10^7 (the result, the checked copies of u and v, one chunk's
    # temporaries); 22-27x before
    assert r["peak"] <= 3.5 * r["result"], r


def test_shell_plots_refuse_before_drawing(plain, small_budget) -> None:
    pytest.importorskip("matplotlib")
    pytest.importorskip("matplotlib.backends.backend_agg")  # imported by plot_shells: not part of the timing
    pytest.importorskip("matplotlib.figure")
    from goursat_sym.app.plots import plot_shells

    _refuses_fast(lambda: plot_shells(plain, [0.0, 0.1], n_u=300, n_v=300), "plot shell", "in 2 panels")

"""Sweeps of any family: a user's parametric surface swept serially, on processes, on an
executor and on a Dask cluster whose workers share no file system with this process and never import SymPy."""

from __future__ import annotations

import multiprocessing
import os
import pickle
import struct
import subprocess
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import pytest

import goursat_sym as gs
from goursat_sym.app.cli import main
from goursat_sym.app.sweep import Table, sweep
from goursat_sym.errors import GoursatError, KernelError, SweepError
from goursat_sym.model.kernel_bundle import KernelBundle, KernelFile, bundle_of, install

#: One parameter (the same text as tests/test_families.py, so one module for both).
ONE = dict(
    U1="1.2 + c*cos(u)",
    U2="sin(u)*(1 + 0.2*cos(u))",
    V1="cos(v)",
    V2="1.5*sin(v)",
    u_range=(0, 1.5),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"c": 0.5},
)
#: Two parameters: the bulge of U2 as well.
TWO = dict(ONE, U2="sin(u)*(1 + a*cos(u))", params={"c": 0.5, "a": 0.2})

#: 8 points, 4 members (c x a), 2 deformations each.
GRID_TWO = {"c": [0.4, 0.6], "a": [0.1, 0.3], "h_frac": [0.2, 0.6]}
RTOL = 1e-6


@pytest.fixture(scope="module")
def one() -> gs.GoursatSurface:
    return gs.GoursatSurface(**ONE)


@pytest.fixture(scope="module")
def two() -> gs.GoursatSurface:
    return gs.GoursatSurface(**TWO)


def bits(t: Table) -> list[tuple]:
    """Rows with every float replaced by its IEEE-754 bytes (exact comparison)."""
    return [tuple(struct.pack("<d", x) if isinstance(x, float) else x for x in r) for r in t.rows]


def height(s: gs.GoursatSurface, h: float) -> float:
    """z of the top edge at u = 1 (a user's quantity; top level, so that worker processes can import it)."""
    return float(s.points(1.0, 1.0, h)[2])


@pytest.fixture(scope="module")
def serial_two(two: gs.GoursatSurface) -> Table:
    return sweep("total", GRID_TWO, family=two, workers=1, rtol=RTOL, progress=False)


# ------------------------------------------------------------------ serial: direct calls, bit for bit
def test_one_parameter_sweep_is_the_direct_calls(one: gs.GoursatSurface) -> None:
    t = sweep("total", {"c": [0.3, 0.5], "h": [0.1, 0.2]}, family=one, workers=1, rtol=RTOL)
    assert t.columns == ("c", "h", "W")
    assert [r[:2] for r in t.rows] == [(0.3, 0.1), (0.3, 0.2), (0.5, 0.1), (0.5, 0.2)]
    for c, h, w in t.rows:
        assert w == float(one.with_params(c=c).total_energy(h, rtol=RTOL))
    assert t.rows[0][2] != t.rows[2][2]  # the parameter reaches the member


def test_two_parameter_sweep_with_h_frac_is_the_direct_calls(two: gs.GoursatSurface, serial_two: Table) -> None:
    t = serial_two
    assert t.columns == ("c", "a", "h_frac", "h", "W") and len(t) == 8
    for c, a, f, h, w in t.rows:
        member = two.with_params(c=c, a=a)
        assert h == f * member.h_max
        assert w == float(member.total_energy(h, rtol=RTOL))
    assert len({r[4] for r in t.rows}) == 8


def test_a_parameter_left_out_takes_the_surfaces_value(two: gs.GoursatSurface) -> None:
    t = sweep("bending", [{"c": 0.4, "h": 0.1}], family=two, workers=1, rtol=RTOL)
    assert t.columns == ("c", "h", "E_b")
    assert t.rows[0][2] == float(two.with_params(c=0.4, a=0.2).bending_energy(0.1, rtol=RTOL))


def test_options_reach_the_quantities(one: gs.GoursatSurface) -> None:
    opts = gs.Options(nu=0.4, sigma=1.0, rtol=RTOL)
    t = sweep("total", {"c": [0.4], "h": [0.2]}, family=one, workers=1, options=opts)
    assert t.rows[0][2] == float(one.with_params(c=0.4).total_energy(0.2, nu=0.4, sigma=1.0, rtol=RTOL))


def test_a_user_callable_and_a_user_quantity(one: gs.GoursatSurface) -> None:
    t = sweep(height, {"c": [0.3, 0.6], "h": [0.25]}, family=one, workers=1)
    assert t.columns == ("c", "h", "value")
    assert t.column("value").tolist() == [height(one.with_params(c=c), 0.25) for c in (0.3, 0.6)]
    q = gs.user_quantity("z_top", height)
    t2 = sweep(q, {"c": [0.3, 0.6], "h": [0.25]}, family=one, workers=1)
    assert t2.columns == ("c", "h", "z_top") and t2.column("z_top").tolist() == t.column("value").tolist()
    # the closed form at rest: z(v, 0) = V2(v) = 1.5 sin(1) whatever c
    rest = sweep(height, {"c": [0.3], "h": [0.0]}, family=one, workers=1).rows[0][-1]
    assert rest == pytest.approx(1.5 * 0.8414709848078965, rel=1e-14)


def test_quantities_without_h(one: gs.GoursatSurface) -> None:
    t = sweep("h_max", {"c": [0.3, 0.6]}, family=one, workers=1)
    assert t.columns == ("c", "h_max")
    # h_max = min V2'^2 / V1'^2 = 2.25 cos^2(v) / sin^2(v) at v = +-1, whatever c
    assert t.column("h_max").tolist() == pytest.approx([2.25 / 2.4255188208147596] * 2, rel=1e-12)


def test_thread_pool_gives_the_serial_table(two: gs.GoursatSurface, serial_two: Table) -> None:
    with ThreadPoolExecutor(max_workers=3) as ex:
        par = sweep("total", GRID_TWO, family=two, executor=ex, chunk=1, rtol=RTOL, progress=False)
    assert par.columns == serial_two.columns and bits(par) == bits(serial_two)


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    "grid, quantity, match",
    [
        ({"R1": [1.0], "h": [0.1]}, "total", r"parameters \('c',\) and 'h' or 'h_frac', got an unknown parameter 'R1'"),
        ({"cc": [1.0], "h": [0.1]}, "total", r"unknown parameter 'cc'.*Did you mean 'c'"),
        ({"c": [0.4]}, "total", r"missing parameter 'h' \(or 'h_frac'\), needed by quantity 'total'"),
        ({"c": ["x"], "h": [0.1]}, "total", r"sweep c: expected a finite number, got 'x' \(str\) in grid\['c'\]"),
        ({"c": [0.4], "h": [0.1]}, "opening", r"quantity: expected one of \['bending', 'fold', 'total'.*got 'opening'"),
    ],
    ids=["other family's name", "close name", "no h", "text value", "other family's quantity"],
)
def test_a_bad_request_names_the_familys_parameters_and_quantities(
    one: gs.GoursatSurface, grid: dict, quantity: str, match: str
) -> None:
    with pytest.raises(SweepError, match=match) as info:
        sweep(quantity, grid, family=one, workers=1)
    assert isinstance(info.value, GoursatError) and isinstance(info.value, ValueError)


def test_a_bad_family_and_a_failing_point(one: gs.GoursatSurface) -> None:
    with pytest.raises(SweepError, match=r"family: expected a registered name.*Did you mean 'banana'"):
        sweep("total", {"c": [0.4], "h": [0.1]}, family="bananna")
    with pytest.raises(SweepError, match=r"point 1 failed \(c=0.4, h=5.0, h_max=0.927.*DeformationError") as info:
        sweep("total", {"c": [0.4], "h": [0.1, 5.0]}, family=one, workers=1)
    assert info.value.point == {"c": 0.4, "h": 5.0}


# ------------------------------------------------------------------ pickling and kernel files
def test_a_surface_pickles_by_its_inputs(one: gs.GoursatSurface) -> None:
    s = one.with_params(c=0.4)
    back = pickle.loads(pickle.dumps(s))
    assert back is not s and back.params == {"c": 0.4} and back.folds == s.folds and back.eps0 == s.eps0
    assert float(back.total_energy(0.1, rtol=RTOL)) == float(s.total_energy(0.1, rtol=RTOL))
    assert len(pickle.dumps(s)) < 2000  # the text and the values, not the kernels


def test_a_changed_kernel_file_is_refused_and_nothing_is_written(
    one: gs.GoursatSurface, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    one.total_energy(0.1, rtol=RTOL)
    bundle = bundle_of([one])
    names = sorted(Path(f.path).name for f in bundle.files)
    # one main module, and the family files this process loaded for it (other tests may have loaded more)
    assert sum(n.startswith("surface_") for n in names) == 1 and {"bending.py", "forms_rest.py"} <= set(names)
    assert len(bundle.entries) == 1 and bundle.entries[0].extra == {"used_params": ["c"]}
    first = bundle.files[0]
    bad = KernelBundle(
        (KernelFile(first.path, first.data.replace(b"def ", b"def  ", 1), first.digest), *bundle.files[1:]),
        bundle.entries,
        bundle.markers,
    )
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path / "cache"))
    with pytest.raises(KernelError, match="changed on its way"):
        install(bad)
    assert not (tmp_path / "cache").exists()
    with pytest.raises(KernelError, match="kernel file name"):
        install(KernelBundle((KernelFile("../x.py", first.data, first.digest),)))
    assert install(bundle) == len(bundle.files) and install(bundle) == 0  # once per bundle and cache folder
    written = sorted(p.relative_to(tmp_path / "cache").as_posix() for p in (tmp_path / "cache").rglob("*.py"))
    assert written == sorted(f.path for f in bundle.files)
    assert all((p.stat().st_mode & 0o777) == 0o600 for p in (tmp_path / "cache").rglob("*.py"))
    assert (tmp_path / "cache" / "index" / f"{bundle.entries[0].key}.json").exists()


# ------------------------------------------------------------------ the CLI
SCENE = """[scene]
name = "mine"
[surface]
U1 = "1.2 + c*cos(u)"
U2 = "sin(u)*(1 + 0.2*cos(u))"
V1 = "cos(v)"
V2 = "1.5*sin(v)"
u_range = [0.0, 1.5]
v_range = [-1.0, 1.0]
folds = [1.0]
params = {c = 0.5}
[outputs]
energy = {h = [0.1]}
"""


def test_cli_sweeps_a_scenes_surface(
    one: gs.GoursatSurface, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = tmp_path / "mine.toml"
    scene.write_text(SCENE)
    assert (
        main(
            [
                "sweep",
                "total",
                "--scene",
                str(scene),
                "--grid",
                "c=0.3,0.5",
                "--grid",
                "h=0.1",
                "--workers",
                "1",
                "--quiet",
            ]
        )
        == 0
    )
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "c,h,W"
    assert [float(x.split(",")[-1]) for x in lines[1:]] == [
        float(one.with_params(c=c).total_energy(0.1)) for c in (0.3, 0.5)
    ]
    assert main(["sweep", "total", "--scene", str(scene), "--grid", "R1=1.0", "h=0.1", "--workers", "1"]) == 1
    assert "unknown parameter 'R1'" in capsys.readouterr().err


# ------------------------------------------------------------------ other processes
@pytest.mark.slow
def test_local_processes_and_a_process_pool_give_the_serial_table(two: gs.GoursatSurface, serial_two: Table) -> None:
    par = sweep("total", GRID_TWO, family=two, workers=2, chunk=1, rtol=RTOL, progress=False)
    assert bits(par) == bits(serial_two)
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as ex:
        pool = sweep("total", GRID_TWO, family=two, executor=ex, chunk=3, rtol=RTOL, progress=False)
        user = sweep(height, {"c": [0.3, 0.6], "h": [0.25]}, family=two, executor=ex, chunk=1)
    assert bits(pool) == bits(serial_two)
    assert user.column("value").tolist() == [height(two.with_params(c=c), 0.25) for c in (0.3, 0.6)]
    with pytest.raises(SweepError, match=r"picklable.*top level"):
        sweep(lambda s, h: h, {"c": [0.3], "h": [0.1, 0.2]}, family=two, workers=2, chunk=1)


def _own_cache() -> str:
    """Give this (Dask worker) process a new empty private kernel cache; returns its folder."""
    path = tempfile.mkdtemp(prefix="gs-dask-worker-")
    os.environ["GOURSAT_SYM_CACHE"] = path
    return path


def _worker_state() -> tuple[bool, str, list[str]]:
    """('sympy' imported?, the cache folder, the kernel files in it) of this worker process."""
    root = Path(os.environ["GOURSAT_SYM_CACHE"])
    return "sympy" in sys.modules, str(root), sorted(p.name for p in root.rglob("*.py"))


@pytest.mark.slow
def test_dask_workers_without_the_cache_never_import_sympy(two: gs.GoursatSurface, serial_two: Table) -> None:
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        caches = client.run(_own_cache)
        assert len(set(caches.values())) == 2 and not any(os.listdir(c) for c in caches.values())
        par = sweep("total", GRID_TWO, family=two, client=client, chunk=2, rtol=RTOL, progress=False)
        user = sweep(lambda s, h: {"z": height(s, h)}, {"c": [0.3, 0.6], "h": [0.25]}, family=two, client=client)
        state = client.run(_worker_state)
    assert bits(par) == bits(serial_two)
    assert user.column("z").tolist() == [height(two.with_params(c=c), 0.25) for c in (0.3, 0.6)]
    for addr, (has_sympy, root, files) in state.items():
        assert not has_sympy, f"worker {addr} imported SymPy"
        assert root == caches[addr] and {"bending.py", "forms_rest.py"} <= set(files)  # its own cache, filled


@pytest.mark.slow
def test_an_unpickled_surface_finds_the_shipped_module_without_sympy(two: gs.GoursatSurface, tmp_path: Path) -> None:
    member = two.with_params(c=0.4, a=0.1)
    expected = float(member.total_energy(0.2, rtol=RTOL))
    # two pickles: the bundle, installed first, then the surface (whose unpickling rebuilds it from its text)
    (tmp_path / "b.pkl").write_bytes(pickle.dumps(bundle_of([member])))
    (tmp_path / "s.pkl").write_bytes(pickle.dumps(member))
    code = (
        "import pickle, sys\n"
        "from goursat_sym.model.kernel_bundle import install\n"
        f"install(pickle.loads(open({str(tmp_path / 'b.pkl')!r}, 'rb').read()))\n"
        f"s = pickle.loads(open({str(tmp_path / 's.pkl')!r}, 'rb').read())\n"
        f"print(repr(float(s.total_energy(0.2, rtol={RTOL!r}))), 'sympy' in sys.modules)\n"
    )
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "GOURSAT_SYM_CACHE": str(cache)},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == [repr(expected), "False"]

"""First results without waiting: what a process imports, what it derives, what it prints.

No timings are asserted: the tests check ``sys.modules`` of fresh processes, the files a call
writes, and the progress line.  The numbers are in docs/benchmarks.md.
"""

from __future__ import annotations

import os
import pty
import re
import select
import subprocess
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_HEAVY = ("numpy", "sympy", "numba", "scipy")

_HELP = textwrap.dedent("""
    import sys
    from goursat_sym.app.cli import _parser, main
    commands = sorted(_parser()._subparsers._group_actions[0].choices)
    assert len(commands) >= 10, commands
    for argv in (["--help"], *([c, "--help"] for c in commands)):
        try:
            main(argv)
        except SystemExit as exc:
            assert exc.code == 0, (argv, exc.code)
    heavy = sorted(m for m in sys.modules if m.split(".")[0] in HEAVY)
    assert not heavy, heavy
""").replace("HEAVY", repr(_HEAVY))


def _run(code: str, env: dict[str, str] | None = None, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, env={**os.environ, **(env or {})}
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return res


def test_every_help_imports_no_numpy_sympy_numba_or_scipy() -> None:
    _run(_HELP)


def test_the_cli_module_help_imports_nothing_heavy() -> None:
    res = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "goursat_sym.app.cli", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0 and "goursat-sym" in res.stdout
    imported = {
        line.rsplit("|", 1)[-1].strip().split(".")[0]
        for line in res.stderr.splitlines()
        if line.startswith("import time:")
    }
    assert "goursat_sym" in imported and not imported & set(_HEAVY), sorted(imported & set(_HEAVY))


_BANANA = textwrap.dedent("""
    import sys
    import goursat_sym as gs
    e = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold=FOLD).surface.total_energy(0.1)
    assert e > 0
    bad = [m for m in ("sympy", "scipy.optimize", "scipy.integrate") if m in sys.modules]
    assert not bad, bad
    print(repr(e))
""")


@pytest.mark.parametrize("fold", ["jun1", "tangent", "none"])
def test_a_builtin_banana_energy_imports_no_sympy_nor_scipy_optimize(
    fold: str, tmp_path: Path, seed_builtin_numba: Callable[[Path], None]
) -> None:
    """The committed module is found by its text key; the 1-D solvers and the quadrature rule need no SciPy.

    "jun1" starts from an empty cache (a fresh install: Numba compiles everything in the child, with the
    same imports); the others from Numba's cache of this run (what is found and imported is the same).
    """
    if fold != "jun1":
        import goursat_sym as gs

        gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold=fold).surface.total_energy(0.1)  # what the child runs
        seed_builtin_numba(tmp_path)
    res = _run(_BANANA.replace("FOLD", repr(fold)), env={"GOURSAT_SYM_CACHE": str(tmp_path)})
    assert float(res.stdout) > 0
    # nothing generated: only Numba's cache and compiled code, which live in the kernel cache
    assert sorted(p.name for p in tmp_path.iterdir()) == ["code", "numba"]
    assert not list(tmp_path.rglob("*.py")) and not list(tmp_path.rglob("*.json"))


_WARM = textwrap.dedent("""
    import sys
    import numpy as np
    import goursat_sym as gs
    s = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold="tangent").surface
    e = s.total_energy(0.1)
    before = [m for m in ("numba.np.arraymath", "scipy.linalg") if m in sys.modules]
    k = s.curvatures(np.linspace(0.5, 5.5, 5000), 0.3, 0.1).K  # a SIMD driver the cache does not hold
    print(repr(e), before, "numba.np.arraymath" in sys.modules, repr(k.tolist()))
""")


@pytest.mark.slow
def test_a_warm_process_loads_machine_code_without_numbas_refresh(
    tmp_path: Path, seed_builtin_numba: Callable[[Path], None]
) -> None:
    """Cached kernels are rebuilt with the symbols they link, without Numba's lowering registries (scipy.linalg
    among them); a compile later in the same process refreshes them and runs, and the values are this process's."""
    import numpy as np

    import goursat_sym as gs

    s = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold="tangent").surface
    e = s.total_energy(0.1)
    k = s.curvatures(np.linspace(0.5, 5.5, 5000), 0.3, 0.1).K
    seed_builtin_numba(tmp_path)
    for path in tmp_path.glob("numba/*/banana.curvature-*.nb[ci]"):  # the SIMD driver: the child compiles it
        path.unlink()
    got = _run(_WARM, env={"GOURSAT_SYM_CACHE": str(tmp_path)}).stdout.split(" ", 3)
    assert got[:3] == [repr(e), "[]", "True"]  # loaded without the registries; the compile imported them
    assert got[3].strip() == repr(k.tolist())


def _entries(cache: Path) -> list[Path]:
    """The text-key entries of the cache index (the other files there mark parsed pieces)."""
    return [p for p in (cache / "index").glob("*.json") if '"module"' in p.read_text()]


_USER = textwrap.dedent("""
    import sys
    import goursat_sym as gs
    s = gs.GoursatSurface(U1="2.3125 + cos(u)", U2="sin(u)", U3="0.25*u", V1="cos(v)", V2="2*sin(v)",
                          u_range=(0, 2), v_range=(-1, 1), folds=(1.0,), params={"unused": 1.0} if WARN else {})
    p = s.points([0.5, 1.5], 0.3, 0.5)
    e = s.total_energy(0.1)
    print(repr(float(e)), repr(p.tolist()), repr(s.h_max), "sympy" in sys.modules)
    u1 = s.U1  # read: parsed now
    print(u1, type(u1).__module__.split(".")[0], "sympy" in sys.modules)
""")


@pytest.mark.slow
def test_a_user_surface_found_by_its_text_needs_no_sympy_and_gives_the_same_numbers(tmp_path: Path) -> None:
    env = {"GOURSAT_SYM_CACHE": str(tmp_path)}
    first = _run(_USER.replace("WARN", "False"), env=env).stdout.splitlines()
    second = _run(_USER.replace("WARN", "False"), env=env).stdout.splitlines()
    assert first[0].endswith(" True") and second[0].endswith(" False")  # SymPy route, then the text route
    assert first[0].rsplit(" ", 1)[0] == second[0].rsplit(" ", 1)[0]  # the same energy, points and h_max
    assert first[1] == second[1] == "cos(u) + 37/16 sympy True"  # a decimal is the exact rational of its text
    (entry,) = _entries(tmp_path)
    assert '"module": "surface_' in entry.read_text()
    warned = subprocess.run(  # construction warns: nothing computed (a new module for the new params)
        [sys.executable, "-c", _USER.replace("WARN", "True").split("\np = ")[0]],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **env},
    )
    assert warned.returncode == 0 and "params ['unused'] are given values but no expression uses them" in warned.stderr


_CHECK = textwrap.dedent("""
    import sys
    import goursat_sym as gs
    s = gs.GoursatSurface(U1="2.4375 + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)", u_range=(0, 1),
                          v_range=(-0.5, 0.5))
    print(repr(float(s.points(0.5, 0.1, 0.1)[0])), "sympy" in sys.modules)
""")


@pytest.mark.slow
def test_a_tampered_module_or_index_entry_found_by_text_is_not_used(tmp_path: Path) -> None:
    env = {"GOURSAT_SYM_CACHE": str(tmp_path)}
    good = _run(_CHECK, env=env).stdout.split()[0]
    (module,) = tmp_path.glob("surface_*.py")
    (entry,) = _entries(tmp_path)
    text = module.read_text()
    assert _run(_CHECK, env=env).stdout.split() == [good, "False"]  # the text route
    module.write_text(text.replace("math.cos", "math.sin", 1))  # hand edit: the body hash no longer matches
    assert _run(_CHECK, env=env).stdout.split() == [good, "True"]  # detected: parsed, regenerated
    assert module.read_text() == text
    entry.write_text(entry.read_text().replace(module.name, "surface_0000000000000000.py"))  # a foreign entry
    assert _run(_CHECK, env=env).stdout.split() == [good, "True"]
    entry.write_text("{not json")
    assert _run(_CHECK, env=env).stdout.split() == [good, "True"]
    assert _run(_CHECK, env=env).stdout.split() == [good, "False"]  # the entry was rewritten


def test_a_new_generator_or_parser_gives_a_new_text_key(monkeypatch: pytest.MonkeyPatch) -> None:
    from goursat_sym.model import textkey

    args = ([("2 + cos(u)", "sin(u)", 0)], "cos(v)", "sin(v)", (), None)
    key = textkey.text_key(*args)
    assert key is not None and len(key) == 64 and textkey.text_key(*args) == key
    # the grammar's spelling: spacing and the written form of a number are not part of the key ...
    assert textkey.text_key([("2+cos( u )", "sin(u)", 0.0)], "cos(v)", "sin(v)", (), None) == key  # 0.0 is 0 exactly
    # ... the value is: the float 0.3 is its binary value, the text "0.3" is 3/10
    assert textkey.text_key([("2 + cos(u)", "sin(u)", 0.3)], "cos(v)", "sin(v)", (), None) != textkey.text_key(
        [("2 + cos(u)", "sin(u)", "0.3")], "cos(v)", "sin(v)", (), None
    )
    assert textkey.text_key([("2 + cos(u)", "sin(u)", "0.1")], "cos(v)", "sin(v)", (), None) != textkey.text_key(
        [("2 + cos(u)", "sin(u)", "0.1000000000000000055511151231257827")], "cos(v)", "sin(v)", (), None
    )
    assert textkey.text_key(*args[:3], ("a",), None) != key and textkey.text_key(*args[:4], "banana") != key
    import sympy as sp

    assert textkey.text_key([(sp.Integer(2), "sin(u)", 0)], "cos(v)", "sin(v)", (), None) is None  # SymPy route
    monkeypatch.setattr(textkey, "generator_fingerprint", lambda: "0" * 64)
    assert textkey.text_key(*args) != key
    monkeypatch.undo()
    monkeypatch.setattr(textkey, "parser_fingerprint", lambda: "1" * 64)
    assert textkey.text_key(*args) != key


def test_a_piece_parses_at_construction_unless_its_text_parsed_before(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import goursat_sym as gs
    from goursat_sym.codegen import index
    from goursat_sym.model.lazyexpr import LazyExpr, raw_field
    from goursat_sym.model.piece import piece_marker

    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    with pytest.raises(gs.errors.ExpressionError, match="U1: expected an expression the grammar can parse"):
        gs.Piece(U1="cos(", U2="sin(u)", u_range=(0, 1))
    eager = gs.Piece(U1="2 + cos(u)", U2="sin(u)", u_range=(0, 1))
    assert raw_field(eager, "U1").parsed
    index.mark(piece_marker(["2 + cos(u)", "sin(u)", 0]))
    lazy = gs.Piece(U1="2 + cos(u)", U2="sin(u)", u_range=(0, 1))
    assert isinstance(raw_field(lazy, "U1"), LazyExpr) and not raw_field(lazy, "U1").parsed
    assert lazy == eager and hash(lazy) == hash(eager) and repr(lazy) == repr(eager)  # reading parses
    assert str(lazy.U1) == "cos(u) + 2" and raw_field(lazy, "U1").parsed
    with pytest.raises(gs.errors.ExpressionError):
        gs.Piece(U1="cos(", U2="sin(u)", u_range=(0, 1))  # a marker is per text
    with pytest.raises(AttributeError):
        lazy.U1 = "3"  # type: ignore[misc]  # frozen


_PROGRESS = textwrap.dedent("""
    import sys
    from goursat_sym.app.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def _cli_on_a_terminal(args: list[str], env: dict[str, str]) -> str:
    """Run the CLI with stderr on a pseudo-terminal (as at a shell); its stderr text."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-c", _PROGRESS, *args], stdout=subprocess.DEVNULL, stderr=slave, env={**os.environ, **env}
    )
    os.close(slave)
    chunks: list[bytes] = []
    while True:
        ready, _, _ = select.select([master], [], [], 600)
        if not ready:
            proc.kill()
            break
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=600) == 0, b"".join(chunks).decode(errors="replace")[-3000:]
    return b"".join(chunks).decode(errors="replace").replace("\r\n", "\n")


_SCENE = """
[surface]
U1 = "2.3456 + cos(u)"
U2 = "sin(u)"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0.0, 2.0]
v_range = [-1.0, 1.0]
folds = [1.0]
[outputs]
energy = {h = [0.1]}
"""


@pytest.mark.slow
def test_the_cli_shows_each_slow_step_on_a_terminal_and_is_quiet_otherwise(tmp_path: Path) -> None:
    scene = tmp_path / "s.toml"
    scene.write_text(_SCENE)
    env = {"GOURSAT_SYM_CACHE": str(tmp_path / "cache"), "GOURSAT_SYM_PROGRESS_AFTER": "0"}
    env.pop("GOURSAT_SYM_PROGRESS", None)
    err = _cli_on_a_terminal(["energy", str(scene), "--h", "0.1"], env)
    lines = [ln for ln in err.splitlines() if ln.startswith("goursat_sym: ")]
    assert any(
        re.fullmatch(
            r"goursat_sym: deriving profile, theta, meridian kernels for surface_[0-9a-f]{16}_[0-9a-f]{16} "
            r"\(1 piece\)\.\.\. \d+\.\d s",
            ln,
        )
        for ln in lines
    ), err
    assert any(
        re.fullmatch(
            r"goursat_sym: deriving bending kernels for surface_[0-9a-f]{16}_[0-9a-f]{16} \(1 piece\)\.\.\. "
            r"\d+\.\d s",
            ln,
        )
        for ln in lines
    ), err
    loading = r"goursat_sym: loading bending kernels for surface_[0-9a-f]{16}_[0-9a-f]{16} .*\.\.\. \d+\.\d s$"
    assert not any(re.match(loading, ln) for ln in lines), err  # the energy's grid by its array twin: no compile
    compiled = {**env, "GOURSAT_SYM_CACHE": str(tmp_path / "compiled"), "GOURSAT_SYM_INTERPRET": "0"}
    err = _cli_on_a_terminal(["energy", str(scene), "--h", "0.1"], compiled)
    assert any(re.match(loading, ln) for ln in err.splitlines()), err  # Numba compiling it: a step of its own
    quiet = _cli_on_a_terminal(["--quiet", "energy", str(scene), "--h", "0.1"], env)
    assert "goursat_sym:" not in quiet
    piped = subprocess.run(
        [sys.executable, "-c", _PROGRESS, "energy", str(scene), "--h", "0.2"],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **env},
    )
    assert piped.returncode == 0 and "goursat_sym:" not in piped.stderr  # not a terminal: silent


_BAD = textwrap.dedent("""
    import math, sys
    import goursat_sym as gs
    kw = dict(U1="a + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, math.pi), v_range=(-1, 1))
    if WARM:
        gs.GoursatSurface(**kw, params={"a": 2.0}).kernels.module  # the module and its text key (nothing compiled)
    try:
        gs.GoursatSurface(**kw, params={"a": 1.0})  # U1^2 + U2^2 = 2 + 2 cos(u) vanishes at u = pi
        print("no error")
    except gs.errors.DegenerateSurfaceError as exc:
        print(exc)
    print("sympy" in sys.modules)  # False: the text route, checked on the kernels
""")


@pytest.mark.slow
def test_the_domain_checks_on_the_kernels_raise_what_the_lambdified_ones_raise(tmp_path: Path) -> None:
    """A surface found by its text is checked on its kernels: same error, same message, for new values."""
    warm = {"GOURSAT_SYM_CACHE": str(tmp_path / "warm")}
    _run(_BAD.replace("WARM", "True"), env=warm)
    on_kernels, sympy_k = _run(_BAD.replace("WARM", "False"), env=warm).stdout.strip().rsplit("\n", 1)
    lambdified, sympy_l = (
        _run(_BAD.replace("WARM", "False"), env={"GOURSAT_SYM_CACHE": str(tmp_path / "cold")})
        .stdout.strip()
        .rsplit("\n", 1)
    )
    assert sympy_k == "False" and sympy_l == "True"  # found by its text / parsed
    assert (
        on_kernels.startswith("piece 0: expected U1^2 + U2^2 > 0 on the domain, got ") and "at u=3.14159" in on_kernels
    )
    assert on_kernels == lambdified


@pytest.mark.slow
def test_quickstart_says_whether_the_cache_was_warm(tmp_path: Path) -> None:
    env = {**os.environ, "GOURSAT_SYM_CACHE": str(tmp_path / "cache")}
    runs = [
        subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "quickstart.py")],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        for _ in range(2)
    ]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr[-500:]
    assert "cold cache" in runs[0].stdout.splitlines()[-1]
    assert "warm cache" in runs[1].stdout.splitlines()[-1]

"""Generated files under crashes and concurrency: never half-written, never used when damaged."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

# Every test here starts processes in a cold kernel cache (generation, compilation, crashes, races).
pytestmark = pytest.mark.slow

_SURF = (
    "import goursat_sym as gs; "
    "s = gs.GoursatSurface(U1='2.375 + cos(u)', U2='sin(u)', V1='cos(v)', V2='sin(v)', "
    "u_range=(0, 1), v_range=(-0.5, 0.5)); "
)


def _env(cache: Path) -> dict[str, str]:
    """A new cache, and every call compiled (the processes race to generate, compile and save)."""
    return dict(os.environ, GOURSAT_SYM_CACHE=str(cache), GOURSAT_SYM_INTERPRET="0")


def test_four_processes_generate_and_compile_the_same_module(tmp_path: Path) -> None:
    code = _SURF + "print(repr(float(s.curvatures(0.3, 0.1, 0.05).K)))"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", code], env=_env(tmp_path), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for _ in range(4)
    ]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in outs]
    assert len({o.strip() for o, _ in outs}) == 1  # identical results
    mods = list(tmp_path.glob("surface_*.py"))
    assert len(mods) == 1 and not list(tmp_path.glob(".*.tmp"))
    check = (
        _SURF + "from goursat_sym.codegen.store import module_status; from pathlib import Path; "
        f"print(module_status(Path(r'{mods[0]}'), s.expression_set)); s.curvatures(0.3, 0.1, 0.05); "
        "m = s.kernels.module; print(sum(m.curvature_exact.stats.cache_hits.values()))"
    )
    res = subprocess.run(
        [sys.executable, "-c", check], env=_env(tmp_path), capture_output=True, text=True, check=True, timeout=300
    )
    status, hits = res.stdout.split()
    assert status == "ok" and int(hits) >= 1  # the Numba cache written concurrently still loads


def test_generation_killed_mid_write_leaves_the_previous_file(tmp_path: Path) -> None:
    code = _SURF + "s.points(0.5, 0.1, 0.0)"
    subprocess.run([sys.executable, "-c", code], env=_env(tmp_path), check=True, capture_output=True, timeout=300)
    (mod,) = tmp_path.glob("surface_*.py")
    before = mod.read_bytes()
    # The real write_atomic, stopped after the new text is in its temporary file (at fsync) and killed there.
    slow = (
        "import os, time\n"
        "def hang(fd):\n"
        "    print('half', flush=True); time.sleep(60)\n"
        "os.fsync = hang\n"
        "from goursat_sym.codegen.emit import generate\n"
        "import goursat_sym as gs\n"
        "s = gs.GoursatSurface(U1='2.375 + cos(u)', U2='sin(u)', V1='cos(v)', V2='sin(v)', u_range=(0, 1), "
        "v_range=(-0.5, 0.5), families=('curvature',))\n"
        f"generate(s.expression_set, r'{tmp_path}', filename='{mod.name}')\n"
    )
    p = subprocess.Popen([sys.executable, "-c", slow], env=_env(tmp_path), stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stdout.readline().strip() == "half"
    p.kill()
    p.wait(timeout=30)
    time.sleep(0.1)
    assert mod.read_bytes() == before
    res = subprocess.run(
        [sys.executable, "-c", code + "; print('ok')"], env=_env(tmp_path), capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0 and res.stdout.strip().endswith("ok")


@pytest.fixture(scope="module")
def regenerated_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The kernel cache of the damage cases: the first generates the built-in's replacement, the others find it."""
    return tmp_path_factory.mktemp("cache")


@pytest.mark.parametrize("damage", ["truncated", "edited", "other-sympy"])
def test_builtin_problems_warn_with_the_fix(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, damage: str, regenerated_cache: Path
) -> None:
    """A damaged committed module is never used nor rewritten: a warning names the problem and the command.

    The committed file is copied and damaged (tests/test_codegen.py checks that a regeneration writes the
    same bytes); the replacement lives in the kernel cache whether it was generated now or by another case.
    """
    import sympy

    from goursat_sym import codegen, kernelfile
    from goursat_sym.codegen.store import generated_dir
    from goursat_sym.errors import StaleKernelWarning
    from goursat_sym.model.families import builtin_expression_sets
    from goursat_sym.model.loading import load_module

    gen = tmp_path / "generated"
    gen.mkdir()
    es = next(e for e in builtin_expression_sets() if e.name == "banana_circle")
    path = gen / "banana_circle.py"
    text = (generated_dir() / "banana_circle.py").read_text()
    bad = {
        "truncated": text[: len(text) // 3],
        "edited": text.replace("math.sqrt", "math.fabs", 1),
        "other-sympy": kernelfile.seal(text.replace(f"# sympy {sympy.__version__},", "# sympy 1.12,", 1)),
    }[damage]
    path.write_text(bad)
    from goursat_sym.codegen import store
    from goursat_sym.runtime import loader

    monkeypatch.setattr(store, "generated_dir", lambda: gen)
    monkeypatch.setattr(loader, "_LOADED", {})
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(regenerated_cache))
    with pytest.warns(StaleKernelWarning, match=r"python scripts/generate_kernels\.py") as rec:
        mod = load_module(es, builtin=True)
    reason = {"truncated": "corrupt", "edited": "corrupt", "other-sympy": "sympy 1.12"}[damage]
    assert reason in str(rec[0].message)
    assert mod.INPUTS_SHA256 == codegen.inputs_hash(es) and Path(mod.__file__).parent == regenerated_cache
    assert path.read_text() == bad  # generated/ untouched

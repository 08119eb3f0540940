"""Generated files under crashes and concurrency (part of issue 6)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

_SURF = ("import goursat_sym as gs; "
         "s = gs.GoursatSurface(U1='2.375 + cos(u)', U2='sin(u)', V1='cos(v)', V2='sin(v)', "
         "u_range=(0, 1), v_range=(-0.5, 0.5)); ")


def _env(cache: Path) -> dict[str, str]:
    return dict(os.environ, GOURSAT_SYM_CACHE=str(cache))


def test_four_processes_generate_and_compile_the_same_module(tmp_path: Path) -> None:
    code = _SURF + "print(repr(float(s.curvatures(0.3, 0.1, 0.05).K)))"
    procs = [subprocess.Popen([sys.executable, "-c", code], env=_env(tmp_path), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(4)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in outs]
    assert len({o.strip() for o, _ in outs}) == 1  # identical results
    mods = list(tmp_path.glob("surface_*.py"))
    assert len(mods) == 1 and not list(tmp_path.glob(".*.tmp"))
    check = (_SURF + "from goursat_sym.kernels import module_status; from pathlib import Path; "
             f"print(module_status(Path(r'{mods[0]}'), s.expression_set)); s.curvatures(0.3, 0.1, 0.05); "
             "print(sum(s.kernels.module.curvature.stats.cache_hits.values()))")
    res = subprocess.run([sys.executable, "-c", check], env=_env(tmp_path), capture_output=True, text=True,
                         check=True, timeout=300)
    status, hits = res.stdout.split()
    assert status == "ok" and int(hits) >= 1  # the Numba cache written concurrently still loads


def test_generation_killed_mid_write_leaves_the_previous_file(tmp_path: Path) -> None:
    code = _SURF + "s.points(0.5, 0.1, 0.0)"
    subprocess.run([sys.executable, "-c", code], env=_env(tmp_path), check=True, capture_output=True, timeout=300)
    (mod,) = tmp_path.glob("surface_*.py")
    before = mod.read_bytes()
    # A writer that writes half of the new text, then hangs: killed there, it must not touch `mod`.
    slow = (
        "import os, sys, time, goursat_sym.atomic as A\n"
        "def slow(path, data):\n"
        "    import tempfile\n"
        "    raw = data.encode() if isinstance(data, str) else data\n"
        "    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(str(path)), prefix='.x.', suffix='.tmp')\n"
        "    os.write(fd, raw[: len(raw) // 2]); print('half', flush=True); time.sleep(60)\n"
        "A.write_atomic = slow\n"
        "import goursat_sym.codegen as C; C.write_atomic = slow\n"
        "sys.argv = ['x']\n"
        "from goursat_sym import codegen\n"
        "import goursat_sym as gs\n"
        "s = gs.GoursatSurface(U1='2.375 + cos(u)', U2='sin(u)', V1='cos(v)', V2='sin(v)', u_range=(0, 1), "
        "v_range=(-0.5, 0.5))\n"
        f"codegen.generate(s.expression_set, r'{tmp_path}')\n"
    )
    p = subprocess.Popen([sys.executable, "-c", slow], env=_env(tmp_path), stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stdout.readline().strip() == "half"
    p.kill()
    p.wait(timeout=30)
    time.sleep(0.1)
    assert mod.read_bytes() == before
    res = subprocess.run([sys.executable, "-c", code + "; print('ok')"], env=_env(tmp_path), capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0 and res.stdout.strip().endswith("ok")

"""scripts/benchmarks (imported as ``benchmarks``): the pure helpers, and the entry points on tiny sizes.

The benchmarks time; the tests do not.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import benchmarks as bench
from benchmarks.common import Report, max_rel_diff, run_python, splice_section, table
from benchmarks.start_children import readme_script

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
README = Path(__file__).resolve().parents[1] / "README.md"


def test_fit_exponent_recovers_a_power_law():
    x = np.array([10.0, 100.0, 1000.0, 1e4])
    assert math.isclose(bench.fit_exponent(x, 3.0 * x**1.7), 1.7, rel_tol=1e-12)
    noisy = 2e-3 * x * np.array([1.1, 0.9, 1.05, 0.97])
    assert abs(bench.fit_exponent(x, noisy) - 1.0) < 0.05


def test_equal_error_ratio_takes_the_fastest_run_at_least_as_accurate():
    R = bench.Run
    ours = [
        R(0.1, "goursat_sym", "rtol 1e-4", 1.0, 1e-7, 0.002),
        R(0.1, "goursat_sym", "rtol 1e-8", 1.0, 1e-10, 0.01),
        R(0.1, "goursat_sym", "rtol 1e-12", 1.0, 1e-14, 0.05),
        R(1e-4, "goursat_sym", "rtol 1e-4", 1.0, 1e-9, 1e-4),
    ]
    q, best = bench.equal_error_ratio(R(0.1, "nquad", "epsrel 1e-8", 1.0, 3e-9, 2.0), ours)
    assert best.setting == "rtol 1e-8" and math.isclose(q, 200.0)  # 1e-4 run (1e-7) is not accurate enough
    q, best = bench.equal_error_ratio(R(0.1, "nquad", "epsrel 1e-4", 1.0, 2e-7, 0.5), ours)
    assert best.setting == "rtol 1e-4" and math.isclose(q, 250.0)  # the other h is never matched
    assert bench.equal_error_ratio(R(0.1, "nquad", "x", 1.0, 1e-16, 9.0), ours) == (None, None)


def test_loop_counts_split_the_hoisted_part_from_the_point_loop():
    src = (
        "def _curvature_blk_0(u_a, v_a, params, o0):\n"
        "    # ops: 9 per point, 2 sin/cos pairs; 3 per call\n"
        "    _c0 = math.cos(p_a1) / p_R1\n"
        "    for i in range(u_a.shape[0]):\n"
        "        _s0, _k0 = sincos(u_a[i])\n"
        "        _s1, _k1 = sincos(v_a[i] / _c0)\n"
        "        o0[i] = math.sqrt(_s0 * _k1) / _k0 + ((1.0/2.0))*_s1 + math.sin(_s0)\n"
    )
    assert bench.loop_counts(src) == {"sincos": 2, "libm": 1, "sqrt": 1, "div": 2, "libm_per_call": 1}
    assert bench.trig_counts(src) == {"sin": 1, "cos": 1, "sqrt": 1, "div": 4}


def test_block_source_reads_a_piece_branch_of_the_driver(monkeypatch):
    """The driver layout: piece k's loop is the branch after its '# piece k:' comment, up to the next branch."""
    from types import ModuleType

    import benchmarks.source as source

    driver = (
        "def curvature(pid, u_a, params, out, lo, hi, loc_f, loc_i):\n"
        "    for k in range(2):\n"
        "            if k == 0:\n"
        "                # piece 0: 12 ops per point, 1 sin/cos pairs, 4 per block\n"
        "                _c0 = math.cos(p_a)\n"
        "                for i in range(x0.shape[0]):\n"
        "                    _s0, _k0 = sincos(x0[i])\n"
        "                    q0[i] = _s0 / _k0\n"
        "            elif k == 1:\n"
        "                # piece 1: 20 ops per point, 2 sin/cos pairs, 7 per block\n"
        "                for i in range(x0.shape[0]):\n"
        "                    _s0, _k0 = sincos(x0[i])\n"
        "                    _s1, _k1 = sincos(_s0)\n"
        "                    q0[i] = math.sqrt(_s1)\n"
        "            if not run:\n"
        "                scatter(bo, out, c, idx, cnt)\n"
    )
    mod = ModuleType("fake_kernels")
    mod.__file__ = "fake_kernels.py"
    real = source.kernel_source
    monkeypatch.setattr(source, "kernel_source", lambda m, name: driver if name == "curvature" else real(m, name))
    (ops0, src0), (ops1, src1) = source.block_source(mod, "curvature", 0), source.block_source(mod, "curvature", 1)
    assert ops0 == (12, 1, 4) and ops1 == (20, 2, 7)
    assert bench.loop_counts(src0) == {"sincos": 1, "libm": 0, "sqrt": 0, "div": 1, "libm_per_call": 1}
    assert bench.loop_counts(src1) == {"sincos": 2, "libm": 0, "sqrt": 1, "div": 0, "libm_per_call": 0}
    assert "scatter" not in src1 and "piece 1" not in src0
    with pytest.raises(RuntimeError, match="piece 2"):
        source.block_source(mod, "curvature", 2)


def test_simd_limit_is_the_busier_of_the_ports_and_the_divider():
    from benchmarks.kernels import simd_limit_ns

    m = {"simd_rate": 40e9, "sincos": {"vecmath_l1": 2.0}, "div_sqrt": {"div": 0.5, "sqrt": 1.25}}
    b = simd_limit_ns(90, 1, 4, 6, m)  # (90 - 10) / 40 GHz = 2 ns + 1 pair = 4 ns; divider 4 x 1.25 + 6 x 0.5 = 8 ns
    assert math.isclose(b["fp"], 4.0) and math.isclose(b["divider"], 8.0) and b["limit"] == b["divider"]


def test_kernel_op_comments_agree_with_the_ops_table():
    from benchmarks.source import block_source
    from goursat_sym.model.families import banana_surface

    s = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    s.curvatures(np.array([0.1, 1.0]), 0.2, 0.3)  # the curvature family loaded (or provided) now
    mod = s.kernels.module
    for piece in range(3):
        ops = bench.kernel_ops(mod, "curvature", piece)
        src = bench.kernel_source(mod, f"_curvature_{piece}")
        assert ops > 50 and src.startswith(f"def _curvature_{piece}(") and "@numba" not in src
        (per_point, pairs, hoisted), loop = block_source(mod, "curvature", piece)
        counts = bench.loop_counts(loop)
        assert per_point > 50 and pairs >= 1 and hoisted >= 1
        assert counts["libm"] == 0 and counts["sincos"] == pairs  # vectorised: no libm call per point


def test_energy_target_rows_use_threads_only_where_total_energy_takes_them():
    from benchmarks.energies import TARGET_HS, target_runs

    class Threaded:
        def total_energy(self, h, rtol=1e-8, threads=1):
            return 1.0 + h

    class Serial:
        def total_energy(self, h, rtol=1e-8):
            return 1.0 + h

    refs = {h: (1.0 + h, 0.0, 1e-14) for h in TARGET_HS}
    rep = Report()
    rows = target_runs(Threaded(), dict(refs), 1, rep)
    assert [(r["h"], r["threads"]) for r in rows] == [(h, t) for h in TARGET_HS for t in (1, 2)]
    assert all(r["t"] is not None and r["err"] == 0.0 for r in rows) and all(c.ok for c in rep.checks)
    assert sum("agrees with threads=1" in c.label for c in rep.checks) == len(TARGET_HS)
    rep = Report()
    rows = target_runs(Serial(), dict(refs), 1, rep)
    assert [r["t"] is None for r in rows] == [False, True] * len(TARGET_HS)
    assert len(rep.checks) == len(TARGET_HS)


def test_report_checks_and_tables():
    rep = Report()
    rep.check("a", 1e-12, 1e-10)
    rep.check("b", 2.0, 1.0)
    assert [c.ok for c in rep.checks] == [True, False]
    assert table(("x",), [[1], [2]]) == ["| x |", "|---|", "| 1 |", "| 2 |", ""]
    assert max_rel_diff(np.ones((3, 2)), np.ones((3, 2))) == 0.0
    assert max_rel_diff(np.ones((3, 2)), np.ones((2, 3))) == math.inf  # shape mismatch fails
    assert max_rel_diff(np.array([[np.nan]]), np.array([[1.0]])) == math.inf


def test_run_python_returns_the_childs_json_and_its_wall_time():
    out = run_python("import json, sys; print('noise'); print(json.dumps({'x': int(sys.argv[1])}))", "7")
    assert out["x"] == 7 and 0 < out["wall"] < 60
    with pytest.raises(RuntimeError, match="exit status 0, got 3"):
        run_python("import sys; sys.exit(3)", what="failing")


@pytest.mark.slow
def test_lambdified_peers_agree_with_the_compiled_integrands():
    """The peers of section 2 integrate what goursat_sym integrates (density and fold to 1e-10)."""
    from benchmarks.cases import folded_surface
    from benchmarks.peers import build_peers, check_peers

    rep = Report()
    check_peers(build_peers(folded_surface()), 0.1, 1, rep)
    assert len(rep.checks) == 4 and all(c.ok for c in rep.checks), [(c.label, c.value) for c in rep.checks]


@pytest.mark.slow
def test_splice_section_replaces_inserts_or_starts_a_document():
    doc = "# B\n\n## 1. K\n\nkeep\n\n## Cross-checks\n\nchecks\n"
    new = ["## 7. Start-up", "", "first", ""]
    once = splice_section(doc, new)
    assert once == "# B\n\n## 1. K\n\nkeep\n\n## 7. Start-up\n\nfirst\n\n## Cross-checks\n\nchecks\n"
    twice = splice_section(once, ["## 7. Start-up", "", "second", ""])
    assert twice == once.replace("first", "second") and twice.count("## 7. Start-up") == 1
    assert splice_section("# B\n\n## 1. K\n", new) == "# B\n\n## 1. K\n\n## 7. Start-up\n\nfirst\n"
    assert splice_section(None, new) == "## 7. Start-up\n\nfirst\n"


def test_readme_ten_lines_become_a_script_that_marks_each_statement():
    script = readme_script(README.read_text(encoding="utf-8"))
    compile(script, "README ten lines", "exec")
    body = [
        line for line in script.splitlines() if not line.startswith(("_mark(", " ", "import json", "_marks", "def "))
    ]
    assert body[0] == "import goursat_sym as gs" and "s.verify_isometry()" in script
    assert script.count("\n_mark(") == sum(
        line.startswith(">>> ")
        for line in README.read_text(encoding="utf-8")
        .split("## Ten lines")[1]
        .split("```pycon")[1]
        .split("```")[0]
        .splitlines()
    )
    with pytest.raises(ValueError, match="Ten lines"):
        readme_script("# no such block\n")


def test_bench_script_rejects_bad_repeats():
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench.py"), "--repeats", "0"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2 and "--repeats must be >= 1" in proc.stderr


def _section(text: str, heading: str) -> str:
    """The text of the section ``heading`` of a benchmark document, up to the next ``## `` heading."""
    return text.split(heading, 1)[1].split("\n## ", 1)[0]


@pytest.mark.slow
def test_bench_script_quick_writes_the_document(tmp_path: Path):
    """One quick run of the whole benchmark (the real entry point): every section, every check passes.

    The sections that can also run alone (``--only``) are checked here on the same document (one run of
    each per test session); splicing a section into a document is checked on the cheapest one below.
    """
    out = tmp_path / "b.md"
    cache = os.environ["GOURSAT_SYM_CACHE"]  # the run's (conftest.py): kernels its other tests compiled are loaded
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench.py"), "--quick", "--out", str(out), "--cache", cache],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    text = out.read_text(encoding="utf-8")
    assert proc.returncode == 0, proc.stderr + text[-3000:]
    headings = (
        "## 1. Curvatures",
        "## 2. Energies",
        "## 3. Cold start",
        "## 4. Scaling",
        "## 5. Peak memory",
        "## 6. Targets",
        "## 7. Start-up",
        "## 8. Gradients",
        "## 9. Design",
        "## 10. Fold lines",
        "## Cross-checks",
    )
    assert [text.index(h) for h in headings] == sorted(text.index(h) for h in headings)
    assert "**FAILED**" not in text and "`generated/banana.py`" in text
    assert not list(tmp_path.glob(".*.tmp"))
    # section 7 on its tiny sizes (one run per row)
    section = _section(text, "## 7. Start-up")
    rows = [line for line in section.splitlines() if line.startswith("| ") and "---" not in line]
    table_rows = rows[1:10]
    assert len(table_rows) == 9 and all(r.split(" | ")[6] in ("**yes**", "**no**", "n/a") for r in table_rows)
    assert "`goursat-sym --help`" in table_rows[0] and ">= 1.6x" in table_rows[-1]
    assert "interpreter start" in table_rows[2] and "exit" in table_rows[2]  # stages of the energy CLI row
    assert "| `opening` | second call |" in section and "| **NO** |" not in section
    assert "First exact call in the kernel cache given by `--cache`" in _section(text, "## 8. Gradients")
    # section 9: Fig. 4d on exact Jacobians against fsolve on differences, the same feasible R1 values
    section = _section(text, "## 9. Design")
    assert "| fsolve with the exact Jacobian |" in section and "Same feasible R1 values: yes" in section


def test_bench_script_rejects_an_unknown_section():
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench.py"), "--only", "kernels"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2 and "invalid choice: 'kernels'" in proc.stderr


@pytest.mark.slow
def test_bench_only_folds_quick_splices_its_section(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """``bench.py --only folds --quick`` (its main, in this process): section 10 spliced into an existing document.

    Section 10 times the fold lines with the rows screened and with every row sent down the general path:
    the general path gives the edge limits, so both must give the same doubles (a real check, not a timing).
    """
    import bench as script  # scripts/bench.py
    from benchmarks.folds import HEADING

    out = tmp_path / "b.md"
    out.write_text("# Benchmarks\n\n## 9. Design\n\nkept\n\n## Cross-checks\n\nkept too\n", encoding="utf-8")
    assert script.main(["--only", "folds", "--quick", "--out", str(out)]) == 0
    assert "; 4 checks, 0 failed" in capsys.readouterr().out
    text = out.read_text(encoding="utf-8")
    assert text.index("## 9. Design") < text.index(HEADING) < text.index("## Cross-checks")
    assert "kept\n" in text and text.endswith("kept too\n")
    rows = [line for line in _section(text, HEADING).splitlines() if line.startswith("| ") and "ms" not in line]
    assert len(rows) == 4 and all(r.endswith("| yes |") for r in rows)
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.slow
def test_bench_tradeoff_script_quick(tmp_path: Path):
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_tradeoff.py"), "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    md = (tmp_path / "tradeoff.md").read_text(encoding="utf-8")
    assert "## goursat_sym (adaptive tensor Gauss-Kronrod)" in md and "| 0.1 | ref (rtol" in md
    assert (tmp_path / "tradeoff.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_bench_kernels_script_quick():
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_kernels.py"), "--quick", "--repeats", "1"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr
    assert "max relative difference" in proc.stdout and ": OK" in proc.stdout


@pytest.mark.slow
def test_bench_scene_cost_script_refuses_a_banana_scene():
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_scene_cost.py"), "--scenes", "fig3"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "got fig3, a [banana] scene" in proc.stderr


@pytest.mark.slow
def test_bench_scene_cost_script_measures_a_user_surface():
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_scene_cost.py"), "--scenes", "shape_only", "--json"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    (r,) = json.loads(proc.stdout)["shape_only"]
    assert set(r["generate"]["families"]) == {"profile", "theta", "meridian"}
    assert r["sizes"]["njit_functions"] > 0 and r["sizes"]["numba_cache_bytes"] > 0  # compiled, cached
    assert set(r["cold"]["per_family_s"]) == set(r["warm"]["per_family_s"]) == {"profile", "theta", "meridian"}


@pytest.mark.slow
def test_bench_sweep_script_local_processes():
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_sweep.py"), "--no-dask", "--repeat", "1", "--kept-rounds", "0"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    assert "40 points, 8 shells" in proc.stdout and "(identical: yes)" in proc.stdout


def test_kept_pool_report_gives_the_ratio_the_ideal_and_the_quiet_rounds():
    from benchmarks.sweep_workers import kept_pool_lines

    def pool(wall: float, others: float) -> dict:
        return {"wall": wall, "parent": 0.01, "workers": [0.5, 0.6], "others": others}

    m = {
        "quantity": "total",
        "rtol": 1e-8,
        "points": 480,
        "workers": 2,
        "rounds": 3,
        "serial": [{"wall": w, "cpu": 1.0, "others": o} for w, o in ((2.0, 0.1), (2.4, 1.5), (2.2, 0.0))],
        "pool": [pool(1.6, 1.2), pool(2.0, 1.0), pool(1.1, 0.1)],
        "first": 3.0,
        "load": ((1.0, 1.0, 1.0), (2.0, 2.0, 2.0)),
    }
    text = "\n".join(kept_pool_lines(m))
    assert "2 workers, pool kept  :   1.100 s  speed-up 1.82x" in text  # best serial 2.0 s / best pool 1.1 s
    assert "ideal (serial / 2)     :   1.000 s" in text
    assert "same-round ratios: best 2.00x, median 1.25x" in text  # 2.0/1.6, 2.4/2.0, 2.2/1.1
    assert "quiet rounds (the rest of the machine < 0.25 cores in both halves): 1 of 3, ratio best 2.00x" in text
    assert "(= 1.00 cores; the rest of the machine 0.10 cores)" in text  # 1.1 s of CPU over 1.1 s
    assert "serial CPU / that = 1.67x" in text  # 1.0 s over the busiest worker's 0.6 s

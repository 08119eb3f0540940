"""goursat_sym.app.bench: the pure helpers, and the entry points on tiny sizes (the benchmarks time, tests don't)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from goursat_sym.app import bench
from goursat_sym.app.bench.common import Report, max_rel_diff, run_python, splice_section, table
from goursat_sym.app.bench.start_children import readme_script

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
README = Path(__file__).resolve().parents[1] / "README.md"


def test_fit_exponent_recovers_a_power_law():
    x = np.array([10.0, 100.0, 1000.0, 1e4])
    assert math.isclose(bench.fit_exponent(x, 3.0 * x**1.7), 1.7, rel_tol=1e-12)
    noisy = 2e-3 * x * np.array([1.1, 0.9, 1.05, 0.97])
    assert abs(bench.fit_exponent(x, noisy) - 1.0) < 0.05


def test_equal_error_ratio_takes_the_fastest_run_at_least_as_accurate():
    R = bench.Run
    ours = [R(0.1, "goursat_sym", "rtol 1e-4", 1.0, 1e-7, 0.002), R(0.1, "goursat_sym", "rtol 1e-8", 1.0, 1e-10, 0.01),
            R(0.1, "goursat_sym", "rtol 1e-12", 1.0, 1e-14, 0.05), R(1e-4, "goursat_sym", "rtol 1e-4", 1.0, 1e-9, 1e-4)]
    q, best = bench.equal_error_ratio(R(0.1, "nquad", "epsrel 1e-8", 1.0, 3e-9, 2.0), ours)
    assert best.setting == "rtol 1e-8" and math.isclose(q, 200.0)  # 1e-4 run (1e-7) is not accurate enough
    q, best = bench.equal_error_ratio(R(0.1, "nquad", "epsrel 1e-4", 1.0, 2e-7, 0.5), ours)
    assert best.setting == "rtol 1e-4" and math.isclose(q, 250.0)  # the other h is never matched
    assert bench.equal_error_ratio(R(0.1, "nquad", "x", 1.0, 1e-16, 9.0), ours) == (None, None)


def test_waste_counts_parameter_trig_duplicate_jets_and_distinct_calls():
    src = (
        "def _curvature_0(u, v, h, eps, params, out):\n"
        "    _j0 = math.sin(u)\n"
        "    _j1 = math.cos(p_a1)\n"
        "    _j2 = math.sin(u)\n"
        "    x = math.sin(_j0) + math.sin(_j2) + math.cos(p_a1) + math.sin((u + v))\n"
    )
    param_trig, dups, distinct = bench.waste(src)
    assert param_trig == 2  # both cos(p_a1)
    assert dups == [("_j2", "_j0")]
    # sin(u), cos(p_a1), sin(_j0) (= sin(_j2)), and the parenthesised sin((u + v)) counted as distinct
    assert distinct == 4
    assert bench.trig_counts(src) == {"sin": 5, "cos": 2, "sqrt": 0, "div": 0}


def test_kernel_op_comments_agree_with_the_ops_table():
    from goursat_sym.model.families import banana_surface

    mod = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94).kernels.module
    for piece in range(3):
        ops = bench.kernel_ops(mod, "curvature", piece)
        src = bench.kernel_source(mod, f"_curvature_{piece}")
        assert ops == mod.OPS["curvature"][piece] and ops > 50
        assert src.startswith(f"def _curvature_{piece}(") and "@numba" not in src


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
    from goursat_sym.app.bench.cases import folded_surface
    from goursat_sym.app.bench.peers import build_peers, check_peers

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
    body = [line for line in script.splitlines() if not line.startswith(("_mark(", " ", "import json", "_marks", "def "))]
    assert body[0] == "import goursat_sym as gs" and "s.verify_isometry()" in script
    assert script.count("\n_mark(") == sum(line.startswith(">>> ") for line in
                                            README.read_text(encoding="utf-8").split("## Ten lines")[1]
                                            .split("```pycon")[1].split("```")[0].splitlines())
    with pytest.raises(ValueError, match="Ten lines"):
        readme_script("# no such block\n")


def test_bench_script_rejects_bad_repeats():
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench.py"), "--repeats", "0"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2 and "--repeats must be >= 1" in proc.stderr


@pytest.mark.slow
def test_bench_script_quick_writes_the_document(tmp_path: Path):
    out = tmp_path / "b.md"
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench.py"), "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=1800)
    text = out.read_text(encoding="utf-8")
    assert proc.returncode == 0, proc.stderr + text[-3000:]
    for heading in ("## 1. Curvature kernels", "## 2. Energies", "## 3. Cold start", "## 4. Scaling",
                    "## 5. Peak memory", "## 6. Targets", "## 7. Start-up", "## Cross-checks"):
        assert heading in text, heading
    assert "**FAILED**" not in text and "`generated/banana.py`" in text
    assert not list(tmp_path.glob(".*.tmp"))


def test_bench_script_rejects_an_unknown_section():
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench.py"), "--only", "kernels"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2 and "invalid choice: 'kernels'" in proc.stderr


@pytest.mark.slow
def test_bench_only_start_quick_splices_its_section(tmp_path: Path):
    """The start-up section on its tiny sizes (one run per row), spliced into an existing document."""
    out = tmp_path / "b.md"
    out.write_text("# Benchmarks\n\n## 6. Targets\n\nkept\n\n## Cross-checks\n\nkept too\n", encoding="utf-8")
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench.py"), "--only", "start", "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=900)
    text = out.read_text(encoding="utf-8")
    assert proc.returncode == 0, proc.stderr + text[-3000:]
    assert text.index("## 6. Targets") < text.index("## 7. Start-up") < text.index("## Cross-checks")
    assert "kept\n" in text and text.endswith("kept too\n")
    section = text.split("## 7. Start-up")[1].split("## Cross-checks")[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and "---" not in line]
    table_rows = rows[1:10]
    assert len(table_rows) == 9 and all(r.split(" | ")[6] in ("**yes**", "**no**", "n/a") for r in table_rows)
    assert "`goursat-sym --help`" in table_rows[0] and ">= 1.6x" in table_rows[-1]
    assert "interpreter start" in table_rows[2] and "exit" in table_rows[2]  # stages of the energy CLI row
    assert "| `opening` | second call |" in section and "| **NO** |" not in section
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.slow
def test_bench_tradeoff_script_quick(tmp_path: Path):
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench_tradeoff.py"), "--quick", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    md = (tmp_path / "tradeoff.md").read_text(encoding="utf-8")
    assert "## goursat_sym (adaptive tensor Gauss-Kronrod)" in md and "| 0.1 | ref (rtol" in md
    assert (tmp_path / "tradeoff.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_bench_kernels_script_quick():
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench_kernels.py"), "--quick", "--repeats", "1"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr
    assert "max relative difference" in proc.stdout and ": OK" in proc.stdout


@pytest.mark.slow
def test_bench_scene_cost_script_refuses_a_banana_scene():
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench_scene_cost.py"), "--scenes", "fig3"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "got fig3, a [banana] scene" in proc.stderr


@pytest.mark.slow
def test_bench_scene_cost_script_measures_a_user_surface():
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench_scene_cost.py"), "--scenes", "shape_only", "--json"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    (r,) = json.loads(proc.stdout)["shape_only"]
    assert set(r["generate"]["families"]) == {"profile", "theta", "meridian"}
    assert r["sizes"]["njit_functions"] > 0 and r["sizes"]["numba_cache_bytes"] > 0  # compiled, cached
    assert set(r["cold"]["per_family_s"]) == set(r["warm"]["per_family_s"]) == {"profile", "theta", "meridian"}


@pytest.mark.slow
def test_bench_sweep_script_local_processes():
    proc = subprocess.run([sys.executable, str(SCRIPTS / "bench_sweep.py"), "--no-dask", "--repeat", "1"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    assert "40 points, 8 shells" in proc.stdout and "(identical: yes)" in proc.stdout

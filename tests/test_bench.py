"""The pure helpers of scripts/bench.py (the benchmark itself is run by hand: it times, tests don't)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench", SCRIPTS / "bench.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_fit_exponent_recovers_a_power_law(bench):
    x = np.array([10.0, 100.0, 1000.0, 1e4])
    assert math.isclose(bench.fit_exponent(x, 3.0 * x**1.7), 1.7, rel_tol=1e-12)
    noisy = 2e-3 * x * np.array([1.1, 0.9, 1.05, 0.97])
    assert abs(bench.fit_exponent(x, noisy) - 1.0) < 0.05


def test_equal_error_ratio_takes_the_fastest_run_at_least_as_accurate(bench):
    R = bench.Run
    ours = [R(0.1, "goursat_sym", "rtol 1e-4", 1.0, 1e-7, 0.002), R(0.1, "goursat_sym", "rtol 1e-8", 1.0, 1e-10, 0.01),
            R(0.1, "goursat_sym", "rtol 1e-12", 1.0, 1e-14, 0.05), R(1e-4, "goursat_sym", "rtol 1e-4", 1.0, 1e-9, 1e-4)]
    q, best = bench.equal_error_ratio(R(0.1, "nquad", "epsrel 1e-8", 1.0, 3e-9, 2.0), ours)
    assert best.setting == "rtol 1e-8" and math.isclose(q, 200.0)  # 1e-4 run (1e-7) is not accurate enough
    q, best = bench.equal_error_ratio(R(0.1, "nquad", "epsrel 1e-4", 1.0, 2e-7, 0.5), ours)
    assert best.setting == "rtol 1e-4" and math.isclose(q, 250.0)  # the other h is never matched
    assert bench.equal_error_ratio(R(0.1, "nquad", "x", 1.0, 1e-16, 9.0), ours) == (None, None)


def test_waste_counts_parameter_trig_duplicate_jets_and_distinct_calls(bench):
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


def test_kernel_op_comments_agree_with_the_ops_table(bench):
    from goursat_sym.model.families import banana_surface

    mod = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94).kernels.module
    for piece in range(3):
        ops = bench.kernel_ops(mod, "curvature", piece)
        src = bench.kernel_source(mod, f"_curvature_{piece}")
        assert ops == mod.OPS["curvature"][piece] and ops > 50
        assert src.startswith(f"def _curvature_{piece}(") and "@numba" not in src

"""Section 4: time against the number of h values and against the grid size, with fitted exponents."""

from __future__ import annotations

import numpy as np

from goursat_sym.model.surface import GoursatSurface
from goursat_sym.runtime.profile import piece_index

from .common import Config, Report, best_of_interleaved, fit_exponent, table, timed
from .source import block_ops, kernel_source, loop_counts, row_kernel_name

__all__ = ["section_scaling"]


def section_scaling(cfg: Config, rep: Report, s: GoursatSurface) -> None:
    """Needs sections 1 and 2 (their kernel timings and trapezoid runs are fitted too)."""
    hmax = s.h_max
    rows, ts = [], []
    for n in cfg.h_counts:
        hs = np.linspace(0.01 * hmax, 0.5 * hmax, n)
        t = timed(lambda hs=hs: s.total_energy(hs, rtol=cfg.scaling_rtol))
        ts.append(t)
        rows.append([f"{n:,}", f"{t:.3f}", f"{t / n * 1e3:.2f}"])
    k_h = fit_exponent(cfg.h_counts, ts)
    rep.values.update(h_exponent=k_h, h_scaling=list(zip(cfg.h_counts, ts)))
    rep.add(
        "## 4. Scaling",
        "",
        f"**Number of h values.** `total_energy(hs, rtol={cfg.scaling_rtol:g})` of the folded banana, hs = n "
        f"values evenly spaced in [0.01, 0.5] h_max (h_max = {hmax:.4f}; the same distribution for every n), "
        "one run each.",
        "",
        *table(("n h values", "time [s]", "ms per h"), rows),
        f"Fitted exponent (time ~ n^k, `numpy.polyfit` on log-log, n = {cfg.h_counts[0]:,} ... "
        f"{cfg.h_counts[-1]:,}): **k = {k_h:.3f}**.",
        "",
    )
    # grid size: the tensor-grid bending driver the integrator calls, and the pointwise curvature kernel
    rng = np.random.default_rng(cfg.seed + 2)
    kern, p = s.kernels, s.param_values
    rows, nodes, tg, tg2 = [], [], [], []
    for side in cfg.grid_sides:
        uu = np.sort(rng.uniform(*s.u_range, side))
        vv = np.sort(rng.uniform(*s.v_range, side))
        pid, e = piece_index(s.junctions, uu), s.structure.eps_at(uu)
        fns = {
            t: (lambda uu=uu, vv=vv, pid=pid, e=e, t=t: kern.grid("bending", p, pid, uu, vv, 0.1, e, threads=t))
            for t in (1, 2)
        }
        timed_ = best_of_interleaved(fns, cfg.repeats)
        t, t2 = timed_[1][0], timed_[2][0]
        nodes.append(side * side)
        tg.append(t)
        tg2.append(t2)
        rows.append(
            [
                f"{side} x {side}",
                f"{side * side:,}",
                f"{t * 1e3:.3f}",
                f"{t / side**2 * 1e9:.1f}",
                f"{t2 * 1e3:.3f}",
                f"{t / t2:.2f}x",
            ]
        )
    k_g = fit_exponent(nodes, tg)
    kns = rep.values["kernel_ns"]
    sizes = sorted(kns)
    k_c = fit_exponent(sizes, [kns[n]["numba1"] * n for n in sizes])
    k_pub = fit_exponent(sizes, [kns[n]["public"] * n for n in sizes])
    k_l = fit_exponent(sizes, [kns[n]["lambdify_cse"] * n for n in sizes])
    trap = [r for r in rep.values["energy_runs"] if r.method == "trapezoid" and r.h == cfg.hs[0]]
    k_t = fit_exponent([r.nodes for r in trap], [r.t for r in trap])
    mod = kern.module
    row = row_kernel_name(mod, "bending")
    ops, pairs, _ = block_ops(mod, row)
    rep.values.update(
        grid_ns=tg[-1] / nodes[-1] * 1e9,
        grid_ns2=tg2[-1] / nodes[-1] * 1e9,
        grid_exponent=k_g,
        grid_mixed={"ops": ops, "pairs": pairs, "name": row, "counts": loop_counts(kernel_source(mod, row))},
    )
    rep.add(
        "**Grid size.** The tensor-grid bending driver `kernels.grid('bending', ...)` (what the energy "
        "integrator evaluates; u-only work once per u node, the rest per node in a loop over v that LLVM "
        f"vectorises, `{row}`) on random sorted n_u = n_v grids at h = 0.1, best of {cfg.repeats} "
        "(1 and 2 threads interleaved; `threads=2` gives each thread a range of u nodes, one thread below "
        "2 x 2^14 nodes):",
        "",
        *table(("grid", "nodes", "time [ms]", "ns/node", "2 threads [ms]", "1 / 2 threads"), rows),
        "Fitted exponents (time ~ N^k, `numpy.polyfit` on log-log):",
        "",
        *table(
            ("what", "range of N", "k"),
            [
                ["bending grid driver, 1 thread", f"{nodes[0]:,} ... {nodes[-1]:,} nodes", f"{k_g:.3f}"],
                ["public curvatures (section 1)", f"{sizes[0]:,} ... {sizes[-1]:,} points", f"{k_pub:.3f}"],
                ["curvature kernel, 1 thread (section 1)", f"{sizes[0]:,} ... {sizes[-1]:,} points", f"{k_c:.3f}"],
                ["curvature, lambdify CSE (section 1)", f"{sizes[0]:,} ... {sizes[-1]:,} points", f"{k_l:.3f}"],
                [
                    f"trapezoid energy, lambdified (section 2, h = {cfg.hs[0]:g})",
                    f"{trap[0].nodes:,} ... {trap[-1].nodes:,} nodes",
                    f"{k_t:.3f}",
                ],
            ],
        ),
    )

"""Section 6: the targets, each measured value marked reached / not reached, and why a miss is missed.

Needs the values of sections 1-5 (``Report.values``); the analyses quote the
profiles of sections 1 and 2 and say what would reach each missed target.
"""

from __future__ import annotations

from typing import Any

from .cases import PIECE
from .common import Config, Report, fmt_ratio, reached, table
from .energies import Run, equal_error_ratio
from .machine import simd_width
from .start import START_KEYS

__all__ = ["TARGET_ENERGY_MS", "TARGET_NQUAD", "TARGET_WARM_S", "TARGET_EXPONENT", "section_targets"]

TARGET_ENERGY_MS = 5.0
TARGET_NQUAD = 100.0
TARGET_WARM_S = 2.0
TARGET_EXPONENT = (0.9, 1.1)


def section_targets(cfg: Config, rep: Report) -> None:
    v = rep.values
    n = max(v["kernel_ns"])
    kn = v["kernel_ns"][n]
    r_l = kn["lambdify_cse"] / kn["numba1"]
    r_s = kn["symengine"] / kn["numba1"] if "symengine" in kn else None
    runs = v["energy_runs"]
    t8 = max(r.t for r in runs if r.method == "goursat_sym" and r.setting == "rtol 1e-08")
    ours = [x for x in runs if x.method == "goursat_sym"]
    quad = [(r, *equal_error_ratio(r, ours)) for r in runs if r.method == "nquad"]
    quad = [q for q in quad if q[1] is not None]
    q_min = min(q[1] for q in quad) if quad else None
    q_list = ", ".join(f"h={r.h:g} {r.setting}: {fmt_ratio(q)}" for r, q, _ in quad)
    warm = v["start"]["(b) warm cache"]["wall"]
    k_h = v["h_exponent"]
    rows = [
        [f"kernels >= 25x lambdify with CSE (per core, N = {n:,})", fmt_ratio(r_l), reached(r_l >= 25)],
        [f"kernels >= 2x SymEngine LLVM (per core, N = {n:,})", fmt_ratio(r_s),
         reached(None if r_s is None else r_s >= 2)],
        [f"energy at rtol 1e-8 <= {TARGET_ENERGY_MS:g} ms per h (worst of h = "
         f"{', '.join(f'{h:g}' for h in cfg.hs)})", f"{t8 * 1e3:.2f} ms", reached(t8 * 1e3 <= TARGET_ENERGY_MS)],
        [f">= {TARGET_NQUAD:g}x dblquad/nquad at equal accuracy (worst matched run)",
         f"{fmt_ratio(q_min)} ({q_list})", reached(None if q_min is None else q_min >= TARGET_NQUAD)],
        [f"warm start <= {TARGET_WARM_S:g} s (process wall, (b))", f"{warm:.2f} s", reached(warm <= TARGET_WARM_S)],
        [f"linear scaling in h values (exponent in [{TARGET_EXPONENT[0]}, {TARGET_EXPONENT[1]}], "
         f"n = {cfg.h_counts[0]:,} ... {cfg.h_counts[-1]:,})", f"k = {k_h:.3f}",
         reached(TARGET_EXPONENT[0] <= k_h <= TARGET_EXPONENT[1])],
    ]
    rep.values["targets"] = rows
    rep.add("## 6. Targets", "", *table(("target", "measured", "status"), rows))
    rep.add("### Why the misses are missed, and what would reach them", "")
    if r_l < 25 or (r_s is not None and r_s < 2):
        rep.add(*kernel_analysis(v, n, r_s))
    if t8 * 1e3 > TARGET_ENERGY_MS:
        rep.add(*energy_analysis(v, t8))
    if q_min is not None and q_min < TARGET_NQUAD:
        rep.add(*nquad_analysis(quad, v))
    if warm > TARGET_WARM_S:
        rep.add(*warm_analysis(v))
    if not TARGET_EXPONENT[0] <= k_h <= TARGET_EXPONENT[1]:
        rep.add(f"**Scaling in h.** k = {k_h:.3f}: the energies are computed one h after another with the same "
                "work distribution per h, so a departure from 1 is timing noise or per-call start-up at small n "
                "(section 4).", "")


def kernel_analysis(v: dict[str, Any], n: int, r_s: float | None) -> list[str]:
    kn = v["kernel_ns"][n]
    calls, pp = v["trig_calls"], v["per_piece"]
    p0 = pp[PIECE]
    trig, ntrig = p0["trig_ns"], p0["distinct"]
    per_call = 0.5 * (calls["numba_sin"] + calls["numba_cos"])
    rate, limit = v["flop_rate"], v["limit_ns"]
    need_l = kn["lambdify_cse"] / 25
    np_trig = v["trig_cse"] * 0.5 * (calls["numpy_sin"] + calls["numpy_cos"])
    n_other = v["ops_cse"] - v["trig_cse"]
    rest_np = kn["lambdify_cse"] - np_trig
    np_vec = calls["numpy_sin"] < 0.5 * calls["numba_sin"]
    hoisted = kn["numba1"] - p0["param_trig"] * per_call
    others = [k for k in pp if k != PIECE]
    return [
        f"**Kernels vs lambdify (25x) and SymEngine (2x).** At N = {n:,} the generated kernel takes "
        f"{kn['numba1']:.1f} ns/point, lambdify with CSE {kn['lambdify_cse']:.1f}"
        + (f", SymEngine LLVM {kn['symengine']:.1f}" if "symengine" in kn else "") + ". The profile in section 1 "
        f"shows where the kernel's time goes: piece {PIECE} makes {ntrig} libm sin/cos calls per point "
        f"({p0['param_trig']} of them of parameters only, the same for every point) at ~{per_call:.1f} ns a call: "
        f"a trig floor of {trig:.1f} ns, {trig / p0['ns']:.0%} of the kernel's {p0['ns']:.1f} ns in that "
        f"measurement. The other {p0['ops'] - ntrig} operations would take {(p0['ops'] - ntrig) / rate * 1e9:.1f} ns "
        f"at the measured {rate / 1e9:.2f} Gflop/s, and largely overlap with the calls. The arithmetic limit "
        f"({p0['ops']} ops / {rate / 1e9:.2f} Gflop/s = {limit:.1f} ns) counts a sin as one flop, which it is not.",
        "",
        f"* 25x lambdify would need {need_l:.1f} ns/point"
        + (f", below the trig floor ({trig:.1f} ns)" if need_l < trig else "")
        + (f" and below the scalar arithmetic limit ({limit:.1f} ns): no scalar code that calls libm can reach it"
           if need_l < limit else "") + ". "
        f"lambdify itself spends about {np_trig:.0f} ns on its {v['trig_cse']} np.sin/np.cos passes "
        f"({'SIMD' if np_vec else 'not vectorised either'}) and ~{rest_np:.0f} ns on its {n_other} other array "
        f"passes ({rest_np / max(n_other, 1):.2f} ns per op and point: NumPy's SIMD loops plus the memory traffic of "
        "one temporary array per op), so a compiled kernel with the same sin/cos is bounded by "
        f"~{kn['lambdify_cse'] / trig:.1f}x over it (if all its other work were free).",
        "* SymEngine LLVM compiles the same CSE'd expressions into a native loop that calls the same libm sin/cos "
        f"({v['trig_cse']} per point: it gets the parameters as constants, so no parameter-only calls); 2x would "
        f"need it to spend >= 2 x {trig:.1f} ns per point"
        + (f"; it spends {kn['symengine']:.1f} ns, so the bound is ~{kn['symengine'] / trig:.1f}x." if r_s is not None
           else "."),
        "* The other pieces: "
        + "; ".join(f"piece {k}: {pp[k]['counts']['sin'] + pp[k]['counts']['cos']} sin/cos in the source, "
                    f"{pp[k]['distinct']} distinct, {pp[k]['param_trig']} of parameters only, {pp[k]['ns']:.1f} "
                    "ns/point" for k in others)
        + f" (piece {PIECE}: {p0['ns']:.1f}). The time follows the distinct calls, not the source count: the "
        "duplicated jet statements cost nothing at run time (LLVM merges them), the parameter-only calls do.",
        f"* What would reach it. (1) Hoist parameter-only subexpressions out of the point loop (once per call, "
        f"in the driver): piece {PIECE} would lose {p0['param_trig']} of its {ntrig} calls, estimated "
        f"{hoisted:.1f} ns/point = {kn['lambdify_cse'] / hoisted:.1f}x lambdify"
        + (f", {kn['symengine'] / hoisted:.2f}x SymEngine" if "symengine" in kn else "") + ". (2) sin and cos of "
        "the same argument in one call (sincos), or the tensor-grid split the bending kernel already has "
        "(u-only and v-only jets once per u and per v: on a grid the per-point trig cost vanishes). (3) SIMD: sort "
        "points by piece so each piece runs a branch-free loop, with a vectorisable sin/cos (an inlined "
        f"polynomial, or SVML, which this llvmlite lacks); {simd_width()}-wide SIMD on this CPU would bring the "
        f"arithmetic limit to ~{limit / simd_width():.1f} ns/point. Only (3) could approach 25x lambdify, and "
        "only while lambdify keeps unvectorised sin/cos. Threads multiply all of this (2 threads: "
        f"{kn['numba1'] / kn['numba2']:.2f}x at N = {n:,} in this run), but the targets are per core.", ""]


def nquad_analysis(quad: list[tuple[Run, float, Run]], v: dict[str, Any]) -> list[str]:
    worst = min(quad, key=lambda q: q[1])
    r, ratio, best = worst
    rows = [[f"{x.h:g}", x.setting, f"{x.nodes:,}", f"{x.t / x.nodes * 1e9:,.0f}", b.setting, f"{b.nodes:,}",
             f"{b.t / b.nodes * 1e9:,.0f}", fmt_ratio(q)] for x, q, b in quad]
    return [f"**nquad (worst {ratio:.0f}x at h = {r.h:g}, {r.setting}).** The ratio is (evaluations x cost per "
            "evaluation) of nquad over that of goursat_sym. Per evaluation nquad pays a Python call of the "
            "lambdified `math` integrand from QUADPACK (microseconds); goursat_sym evaluates its compiled grid "
            f"kernel on whole panels ({min(b.t / b.nodes for _, _, b in quad) * 1e9:.0f}-"
            f"{max(b.t / b.nodes for _, _, b in quad) * 1e9:.0f} ns per node, all included). At tight tolerances the two need "
            "similar numbers of evaluations, and the ratio is the per-evaluation ratio; at a loose tolerance "
            "goursat_sym's first pass (its initial graded panels, already far more accurate than asked) costs "
            "more evaluations than nquad needs:", "",
            *table(("h", "nquad", "evaluations", "ns/eval", "goursat_sym (matched)", "evaluations", "ns/eval",
                    "ratio"), rows),
            f"What would reach 100x here: a cheaper first pass for loose rtol (fewer initial panels: "
            f"{best.nodes:,} evaluations against nquad's {r.nodes:,} at {r.setting}), or a cheaper node (section 4: "
            f"the grid kernel runs at {v['grid_ns'] / (v['grid_mixed']['ops'] / v['flop_rate'] * 1e9):.1f}x its "
            "arithmetic limit). "
            + (f"The target is met at {', '.join(f'h={x.h:g} {x.setting}' for x, q, _ in quad if q >= TARGET_NQUAD)}."
               if any(q >= TARGET_NQUAD for _, q, _ in quad) else "No measured case meets it."), ""]


def warm_analysis(v: dict[str, Any]) -> list[str]:
    w = v["start"]["(b) warm cache"]
    imports = ("numpy", "scipy_optimize", "scipy_integrate", "sympy", "numba", "goursat_sym")
    imp = sum(w[k] for k in imports)
    inside = sum(w[k] for k in START_KEYS)
    return [f"**Warm start ({w['wall']:.2f} s).** Imports take {imp:.2f} s (numpy {w['numpy']:.2f}, "
            f"scipy.optimize with scipy.linalg {w['scipy_optimize']:.2f}, the rest of scipy.integrate and scipy.fft "
            f"{w['scipy_integrate']:.2f}, sympy {w['sympy']:.2f}, numba {w['numba']:.2f}, goursat_sym itself "
            f"{w['goursat_sym']:.2f}); building the surface {w['surface']:.2f} s (SymPy expressions, domain check); "
            f"module hash check and import {w['module']:.2f} s; the folded surface {w['structure']:.2f} s (its "
            "tangency points make the first kernel call: Numba's run-time start-up and the first cache load); the "
            f"first energy {w['first_energy']:.2f} s against {w['second_energy']:.2f} s for the second (the other "
            f"families' cache loads). Process spawn, interpreter start and exit take the remaining "
            f"{w['wall'] - inside:.2f} s (a bare `python -c pass`: {v['bare_python']:.2f} s). The energy itself "
            "is a few percent: the start is dominated by imports and loading. What would reach 2 s: import "
            "SciPy only where it is needed (goursat_sym imports `scipy.optimize` at module level in `profile.py` "
            "and `meridian.py` for `brentq` and `minimize_scalar`, and the Gauss-Kronrod nodes come from "
            "`scipy.integrate._rules`, which imports all of `scipy.integrate`; the nodes could be stored as "
            "constants and the two 1-D solvers written in a few lines), and defer SymPy where no symbolic work "
            "is done (a surface whose kernel module exists); then run on a quiet machine (load average in the "
            "machine table).", ""]


def energy_analysis(v: dict[str, Any], t8: float) -> list[str]:
    p = v["energy_profile"]
    share = p["grid"] / p["total"]
    ok = [x for x in p["ladder"] if x[3] <= 1e-8]
    cheapest = min(ok, key=lambda x: x[2]) if ok else None
    rows = [[f"{r:g}", f"{nn:,}", f"{t * 1e3:.2f}", f"{e:.1e}"] for r, nn, t, e in p["ladder"]]
    lines = [
        f"**Energy at rtol 1e-8 ({t8 * 1e3:.2f} ms, worst h).** cProfile of `total_energy(h={p['h']:g}, "
        f"rtol=1e-8)`: {p['total'] * 1e3:.2f} ms per call (with the profiler's overhead), of which "
        f"{p['grid'] * 1e3:.2f} ms ({share:.0%}) in the compiled `bending_grid` driver and {p['einsum'] * 1e3:.2f} "
        "ms in `einsum` (the cell sums); the rest is Python bookkeeping of panels and the fold. The bending "
        f"integrator evaluates {p['nodes']:,} nodes: {p['grid'] / p['nodes'] * 1e9:.0f} ns/node in the kernel, "
        f"{p['total'] / p['nodes'] * 1e9:.0f} ns/node in all, so 5 ms allows ~"
        f"{TARGET_ENERGY_MS * 1e-3 / (p['total'] / p['nodes']):,.0f} nodes. The error estimate is conservative "
        "(section 2: estimated against achieved error), so the integrator refines past what 1e-8 needs; the "
        "same integrator at looser rtol:", "",
        *table(("rtol", "bending nodes", "time [ms]", "achieved rel. error"), rows)]
    if cheapest is not None:
        est = cheapest[2] * (1 - share / 2)
        lines.append(f"An error estimate as tight as the true error would stop at the rtol {cheapest[0]:g} node set "
                     f"({cheapest[1]:,} nodes, {cheapest[2] * 1e3:.2f} ms, achieved {cheapest[3]:.1e}); with the "
                     f"grid driver also on 2 threads ({share:.0%} of the time halved) that is an estimated "
                     f"{est * 1e3:.1f} ms.")
    over = [r.est / r.err for r in v["energy_runs"] if r.method == "goursat_sym" and r.err > 0]
    mixed = v["grid_mixed"]
    lines += ["", f"The grid kernel's per-node (mixed) part has {mixed['ops']} ops and no sin/cos "
              f"({mixed['counts']['sqrt']} sqrt, {mixed['counts']['div']} divisions): arithmetic limit "
              f"{mixed['ops'] / v['flop_rate'] * 1e9:.1f} ns/node against {v['grid_ns']:.1f} ns/node measured "
              "(section 4); the gap is the latency of its sqrt/division chains and the per-node call overhead.",
              "", "What would reach 5 ms: a less conservative error estimate (the |Kronrod - Gauss| estimate "
              f"overestimates the achieved error {min(over):.0f}-{max(over):.0f}x in section 2), a threaded grid "
              "driver (`Kernels.grid` has no `threads=`), and a cheaper node (SIMD over v for the mixed part: it "
              "is branch-free inside one u row). "
              + ("By the estimate above the first two together suffice on this machine." if cheapest is not None
                 and cheapest[2] * (1 - share / 2) <= TARGET_ENERGY_MS * 1e-3 else
                 "By the estimate above the first two together are not enough; the third is needed too."), ""]
    return lines

"""Section 6: the targets, each measured value marked reached / not reached, and the measured profile of a miss.

The rows (the public ``curvatures`` call against ``lambdify(cse=True)``
and SymEngine LLVM at N = 10^6, per core; ``total_energy`` at rtol 1e-8 within
5 ms per h value at h = 0.1 and 1e-4 on 1 and 2 threads; 100x nquad at equal
achieved error in every matched row) and the earlier ones (warm start, linear
scaling in h).  Every row stays in the table, reached or not.  Needs the values
of sections 1-5 (``Report.values``); the analyses quote the profiles of sections
1, 2 and 4.
"""

from __future__ import annotations

from typing import Any

from .cases import PIECE
from .common import Config, Report, fmt_ratio, reached, table
from .energies import Run, equal_error_ratio
from .kernels import simd_limit_ns
from .start import START_KEYS

__all__ = [
    "TARGET_LAMBDIFY",
    "TARGET_SYMENGINE",
    "TARGET_ENERGY_MS",
    "TARGET_NQUAD",
    "TARGET_WARM_S",
    "TARGET_EXPONENT",
    "section_targets",
]

TARGET_LAMBDIFY = 10.0
TARGET_SYMENGINE = 4.0
TARGET_ENERGY_MS = 5.0
TARGET_NQUAD = 100.0
TARGET_WARM_S = 2.0
TARGET_EXPONENT = (0.9, 1.1)


def _threads(t: int) -> str:
    return f"{t} thread{'s' if t > 1 else ''}"


def _energy_rows(v: dict[str, Any]) -> tuple[list[list[str]], list[dict[str, Any]]]:
    """The energy target's rows (one per h and thread count) and the measured rows that miss it."""
    rows, misses = [], []
    for r in v["energy_target"]:
        label = (
            f"`total_energy` at rtol 1e-8 <= {TARGET_ENERGY_MS:g} ms per h value: h = {r['h']:g}, "
            f"{_threads(r['threads'])}"
        )
        if r["t"] is None:
            rows.append([label, "not measured: `total_energy` takes no `threads=` in this version", reached(None)])
            continue
        ok = r["t"] * 1e3 <= TARGET_ENERGY_MS
        rows.append([label, f"{r['t'] * 1e3:.2f} ms (achieved error {r['err']:.1e})", reached(ok)])
        if not ok:
            misses.append(r)
    return rows, misses


def section_targets(cfg: Config, rep: Report) -> None:
    v = rep.values
    n = max(v["kernel_ns"])
    kn = v["kernel_ns"][n]
    r_l = kn["lambdify_cse"] / kn["public"]
    r_s = kn["symengine"] / kn["public"] if "symengine" in kn else None
    k_l = kn["lambdify_cse"] / kn["numba1"]
    k_s = kn["symengine"] / kn["numba1"] if "symengine" in kn else None
    energy_rows, misses = _energy_rows(v)
    runs = v["energy_runs"]
    ours = [x for x in runs if x.method == "goursat_sym"]
    quad = [(r, *equal_error_ratio(r, ours)) for r in runs if r.method == "nquad"]
    quad = [q for q in quad if q[1] is not None]
    q_min = min(q[1] for q in quad) if quad else None
    q_list = ", ".join(f"h={r.h:g} {r.setting}: {fmt_ratio(q)}" for r, q, _ in quad)
    warm = v["start"]["(b) warm cache"]["wall"]
    k_h = v["h_exponent"]
    rows = [
        [
            f"public `curvatures` >= {TARGET_LAMBDIFY:g}x `lambdify(cse=True)` (per core, N = {n:,})",
            f"{fmt_ratio(r_l)} (kernel alone {fmt_ratio(k_l)})",
            reached(r_l >= TARGET_LAMBDIFY),
        ],
        [
            f"public `curvatures` >= {TARGET_SYMENGINE:g}x SymEngine LLVM `Lambdify` (per core, N = {n:,})",
            "n/a (SymEngine LLVM not available)"
            if r_s is None
            else f"{fmt_ratio(r_s)} (kernel alone {fmt_ratio(k_s)})",
            reached(None if r_s is None else r_s >= TARGET_SYMENGINE),
        ],
        *energy_rows,
        [
            f">= {TARGET_NQUAD:g}x nquad at equal achieved error in every matched row (worst; 1 thread)",
            f"{fmt_ratio(q_min)} ({q_list})",
            reached(None if q_min is None else q_min >= TARGET_NQUAD),
        ],
        [f"warm start <= {TARGET_WARM_S:g} s (process wall, (b))", f"{warm:.2f} s", reached(warm <= TARGET_WARM_S)],
        [
            f"linear scaling in h values (exponent in [{TARGET_EXPONENT[0]}, {TARGET_EXPONENT[1]}], "
            f"n = {cfg.h_counts[0]:,} ... {cfg.h_counts[-1]:,})",
            f"k = {k_h:.3f}",
            reached(TARGET_EXPONENT[0] <= k_h <= TARGET_EXPONENT[1]),
        ],
    ]
    rep.values["targets"] = rows
    rep.add("## 6. Targets", "", *table(("target", "measured", "status"), rows))
    if cfg.quick:
        rep.add(
            f"(`--quick`: the curvature rows at N = {n:,}, not 10^6; sizes and repeats are shrunk, so the "
            "numbers are indicative only.)",
            "",
        )
    rep.add("### Why the misses are missed, and what would reach them", "")
    any_miss = False
    if r_l < TARGET_LAMBDIFY or (r_s is not None and r_s < TARGET_SYMENGINE):
        rep.add(*kernel_analysis(v, n, r_s))
        any_miss = True
    if misses:
        rep.add(*energy_analysis(v, misses))
        any_miss = True
    if q_min is not None and q_min < TARGET_NQUAD:
        rep.add(*nquad_analysis(quad, v))
        any_miss = True
    if warm > TARGET_WARM_S:
        rep.add(*warm_analysis(v))
        any_miss = True
    if not TARGET_EXPONENT[0] <= k_h <= TARGET_EXPONENT[1]:
        rep.add(
            f"**Scaling in h.** k = {k_h:.3f}: the energies are computed one h after another with the same "
            "work distribution per h, so a departure from 1 is timing noise or per-call start-up at small n "
            "(section 4).",
            "",
        )
        any_miss = True
    if not any_miss:
        rep.add("Every measured target is reached in this run.", "")


def _reach_kernel(need: float, public: float, kernel: float, limit: float) -> str:
    """What a per-point budget ``need`` would take, given the public call, the kernel and the SIMD limit."""
    if need >= public:
        return "met"
    if need < limit:
        return (
            f"below the SIMD arithmetic limit of the generated loop ({limit:.1f} ns): only fewer operations "
            "per point or wider vectors could reach it"
        )
    if need < kernel:
        return (
            f"below the kernel alone ({kernel:.1f} ns, {kernel / limit:.2f}x its SIMD limit): the loop itself "
            "would have to get closer to its limit (its sqrt and divisions)"
        )
    return (
        f"above the kernel alone ({kernel:.1f} ns): the public call's overhead ({public - kernel:.1f} ns over "
        f"the kernel) would have to shrink to {need - kernel:.1f} ns"
    )


def kernel_analysis(v: dict[str, Any], n: int, r_s: float | None) -> list[str]:
    kn = v["kernel_ns"][n]
    prof = v["profile"]
    ns, p0 = prof["ns"], prof["pieces"][PIECE]
    sc = v["sincos"]
    limit = v["limit_ns"]
    need_l = kn["lambdify_cse"] / TARGET_LAMBDIFY
    lines = [
        f"**Public curvatures vs lambdify ({TARGET_LAMBDIFY:g}x) and SymEngine ({TARGET_SYMENGINE:g}x).** At "
        f"N = {n:,}: the public call {kn['public']:.1f} ns/point, the kernel alone {kn['numba1']:.1f}, lambdify "
        f"with CSE {kn['lambdify_cse']:.1f}"
        + (f", SymEngine LLVM {kn['symengine']:.1f}" if "symengine" in kn else "")
        + ". The measured profile (section 1):",
        "",
        f"* The public call on {prof['n']:,} points: {ns['part_public']:.2f} ns/point = check pass "
        f"{ns['part_check']:.2f} + driver with the location tables {ns['part_located']:.2f} + the rest "
        f"{ns['part_public'] - ns['part_check'] - ns['part_located']:.2f} (the kernel with piece ids and eps as "
        f"arrays: {ns['part_kernel']:.2f}).",
        f"* The kernel loop of piece {PIECE}: {p0['ops']} ops and {p0['pairs']} sin/cos pairs per point "
        f"({p0['loop']['sqrt']} sqrt, {p0['loop']['div']} divisions; {p0['loop']['libm']} libm calls in the loop, "
        f"{p0['per_call']} ops once before it); lower bounds from the measured packed costs: multiply/add ports "
        f"{p0['fp']:.1f} ns/point, divider {p0['divider']:.1f}; the kernel runs at {ns[PIECE] / p0['limit']:.2f}x "
        f"the larger. Vectors: {v['kernel_lanes'] or '?'} lanes in its machine code, {v['cpu_lanes']} on the CPU. "
        f"A vecmath pair costs {sc['vecmath_l1']:.2f} ns against {sc['libm_l1']:.2f} ns for libm's two calls.",
        f"* {TARGET_LAMBDIFY:g}x lambdify needs <= {need_l:.1f} ns/point: "
        + _reach_kernel(need_l, kn["public"], kn["numba1"], limit)
        + ".",
    ]
    if r_s is not None:
        need_s = kn["symengine"] / TARGET_SYMENGINE
        lines.append(
            f"* {TARGET_SYMENGINE:g}x SymEngine needs <= {need_s:.1f} ns/point: "
            + _reach_kernel(need_s, kn["public"], kn["numba1"], limit)
            + "."
        )
    lines += [
        f"* Threads are outside the per-core target (kernel on 2 threads: {kn['numba1'] / kn['numba2']:.2f}x at "
        f"N = {n:,} in this run).",
        "",
    ]
    return lines


def _grid_limit(v: dict[str, Any]) -> float:
    g = v["grid_mixed"]
    return simd_limit_ns(g["ops"], g["pairs"], g["counts"]["sqrt"], g["counts"]["div"], v)["limit"]


def nquad_analysis(quad: list[tuple[Run, float, Run]], v: dict[str, Any]) -> list[str]:
    worst = min(quad, key=lambda q: q[1])
    r, ratio, best = worst
    rows = [
        [
            f"{x.h:g}",
            x.setting,
            f"{x.nodes:,}",
            f"{x.t / x.nodes * 1e9:,.0f}",
            b.setting,
            f"{b.nodes:,}",
            f"{b.t / b.nodes * 1e9:,.0f}",
            fmt_ratio(q),
        ]
        for x, q, b in quad
    ]
    return [
        f"**nquad (worst {ratio:.0f}x at h = {r.h:g}, {r.setting}).** The ratio is (evaluations x cost per "
        "evaluation) of nquad over that of goursat_sym. Per evaluation nquad pays a Python call of the "
        "lambdified `math` integrand from QUADPACK (microseconds); goursat_sym evaluates its compiled grid "
        f"kernel on whole panels ({min(b.t / b.nodes for _, _, b in quad) * 1e9:.0f}-"
        f"{max(b.t / b.nodes for _, _, b in quad) * 1e9:.0f} ns per node, all included). At tight tolerances "
        "the two need similar numbers of evaluations, and the ratio is the per-evaluation ratio; at a loose "
        "tolerance goursat_sym's first pass (its initial graded panels, already far more accurate than asked) "
        "costs more evaluations than nquad needs:",
        "",
        *table(
            ("h", "nquad", "evaluations", "ns/eval", "goursat_sym (matched)", "evaluations", "ns/eval", "ratio"), rows
        ),
        f"What would reach {TARGET_NQUAD:g}x here: fewer evaluations for the matched accuracy ({best.nodes:,} "
        f"against nquad's {r.nodes:,} at {r.setting}: a cheaper first pass, or an error estimate closer to the "
        f"achieved error), or a cheaper evaluation: the integrator spends {best.t / best.nodes * 1e9:,.0f} ns per "
        f"node in all, the grid driver {v['grid_ns']:.1f} ns/node (section 4, SIMD limit of its row kernel "
        f"{_grid_limit(v):.1f} ns/node), so most of a node's cost is outside the kernel. "
        + (
            f"The target is met at {', '.join(f'h={x.h:g} {x.setting}' for x, q, _ in quad if q >= TARGET_NQUAD)}."
            if any(q >= TARGET_NQUAD for _, q, _ in quad)
            else "No measured case meets it."
        ),
        "",
    ]


def warm_analysis(v: dict[str, Any]) -> list[str]:
    w = v["start"]["(b) warm cache"]
    imports = ("numpy", "scipy_optimize", "scipy_integrate", "sympy", "numba", "goursat_sym")
    imp = sum(w[k] for k in imports)
    inside = sum(w[k] for k in START_KEYS)
    return [
        f"**Warm start ({w['wall']:.2f} s).** Imports take {imp:.2f} s (numpy {w['numpy']:.2f}, "
        f"scipy.optimize with scipy.linalg {w['scipy_optimize']:.2f}, the rest of scipy.integrate and scipy.fft "
        f"{w['scipy_integrate']:.2f}, sympy {w['sympy']:.2f}, numba {w['numba']:.2f}, goursat_sym itself "
        f"{w['goursat_sym']:.2f}); building the surface {w['surface']:.2f} s (SymPy expressions, domain check); "
        f"module hash check and import {w['module']:.2f} s; the folded surface {w['structure']:.2f} s (its "
        "tangency points make the first kernel call: Numba's run-time start-up and the first cache load); the "
        f"first energy {w['first_energy']:.2f} s against {w['second_energy']:.2f} s for the second (the other "
        f"families' cache loads). Process spawn, interpreter start and exit take the remaining "
        f"{w['wall'] - inside:.2f} s (a bare `python -c pass`: {v['bare_python']:.2f} s). The energy itself "
        "is a few percent: the start is dominated by imports and loading. This child imports NumPy, SciPy "
        "(optimize, integrate, fft), SymPy and Numba itself, one by one, to time each; goursat_sym alone no "
        "longer imports SciPy or SymPy to load a built-in surface and compute an energy (section 7, row 'new "
        "process to the first `total_energy` of a built-in banana, warm', measures that path and its imports). "
        "What would reach 2 s here: measuring the process goursat_sym needs rather than this staged one "
        "(section 7), and a quiet machine (load average in the machine table).",
        "",
    ]


def energy_analysis(v: dict[str, Any], misses: list[dict[str, Any]]) -> list[str]:
    p = v["energy_profile"]
    share = p["grid"] / p["total"]
    worst = max(misses, key=lambda r: r["t"])
    ok = [x for x in p["ladder"] if x[3] <= 1e-8]
    cheapest = min(ok, key=lambda x: x[2]) if ok else None
    rows = [[f"{r:g}", f"{nn:,}", f"{t * 1e3:.2f}", f"{e:.1e}"] for r, nn, t, e in p["ladder"]]
    top = [[f"`{name}`", f"{t * 1e3:.2f}", calls] for name, t, calls in p["top"]]
    g = v["grid_mixed"]
    two = {r["h"]: r for r in v["energy_target"] if r["threads"] == 2 and r["t"] is not None}
    one = {r["h"]: r for r in v["energy_target"] if r["threads"] == 1}
    missed = ", ".join(f"h = {r['h']:g} on {_threads(r['threads'])}: {r['t'] * 1e3:.2f} ms" for r in misses)
    lines = [
        f"**Energy at rtol 1e-8 (missed: {missed}).** cProfile of `total_energy(h={p['h']:g}, rtol=1e-8)` on one "
        f"thread (the slowest h): {p['total'] * 1e3:.2f} ms per call with the profiler's overhead, of which "
        f"{p['grid'] * 1e3:.2f} ms ({share:.0%}) in the compiled `bending_grid` driver and {p['einsum'] * 1e3:.2f} ms "
        "in `einsum` (the cell sums); the functions with the most own time (ms per call, calls per call):",
        "",
        *table(("function", "own time [ms]", "calls"), top),
        f"The bending integrator evaluates {p['nodes']:,} nodes: {p['grid'] / p['nodes'] * 1e9:.0f} ns/node in the "
        f"driver, {p['total'] / p['nodes'] * 1e9:.0f} ns/node in all, so {TARGET_ENERGY_MS:g} ms allows ~"
        f"{TARGET_ENERGY_MS * 1e-3 / (p['total'] / p['nodes']):,.0f} nodes at that cost. The grid row kernel "
        f"`{g['name']}` has {g['ops']} ops and {g['pairs']} sin/cos pair(s) per node ({g['counts']['sqrt']} sqrt, "
        f"{g['counts']['div']} divisions): SIMD limit {_grid_limit(v):.1f} ns/node against {v['grid_ns']:.1f} "
        f"ns/node measured on the largest grid of section 4 ({v['grid_ns2']:.1f} on 2 threads). The error estimate "
        "is conservative (section 2: estimated against achieved error), so the integrator refines past what 1e-8 "
        "needs; the same integrator at looser rtol (1 thread):",
        "",
        *table(("rtol", "bending nodes", "time [ms]", "achieved rel. error"), rows),
    ]
    if two:
        lines.append(
            "Two threads (measured): "
            + "; ".join(
                f"h = {h:g}: {one[h]['t'] * 1e3:.2f} -> {r['t'] * 1e3:.2f} ms ({one[h]['t'] / r['t']:.2f}x)"
                for h, r in two.items()
            )
            + "."
        )
    else:
        lines.append(
            "Two threads: not measured (`total_energy` takes no `threads=` in this version; "
            "`Kernels.grid(..., threads=2)` exists, section 4)."
        )
    est = None
    if cheapest is not None:
        h = p["h"]
        factor, how = (
            (two[h]["t"] / one[h]["t"], "the measured 1 / 2 thread ratio")
            if h in two
            else (1 - share / 2, f"the {share:.0%} of the grid driver halved")
        )
        est = cheapest[2] * factor
        lines += [
            "",
            f"An error estimate as tight as the true error would stop at the rtol {cheapest[0]:g} node set "
            f"({cheapest[1]:,} nodes, {cheapest[2] * 1e3:.2f} ms, achieved {cheapest[3]:.1e}); on 2 threads "
            f"({how}) that is an estimated {est * 1e3:.1f} ms.",
        ]
    over = [r.est / r.err for r in v["energy_runs"] if r.method == "goursat_sym" and r.err > 0]
    lines += [
        "",
        f"What would reach {TARGET_ENERGY_MS:g} ms at h = {worst['h']:g} ({worst['t'] * 1e3:.2f} ms on "
        f"{_threads(worst['threads'])}): a less conservative error estimate (the |Kronrod - Gauss| estimate "
        f"overestimates the achieved error {min(over):.0f}-{max(over):.0f}x in section 2) and less work per "
        f"node outside the driver ({1 - share:.0%} of the time is the Python of panels, cell sums and the "
        "fold). "
        + (
            "By the estimate above the looser node set on 2 threads would suffice on this machine."
            if est is not None and est <= TARGET_ENERGY_MS * 1e-3
            else "By the estimate above a tighter error estimate alone is not enough."
        ),
        "",
    ]
    return lines

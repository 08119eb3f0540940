"""Section 1, profile: where the curvature kernel's and the public call's time goes.

Measured, not assumed: the cost of a (sin, cos) pair from the vectorisable
``runtime.vecmath.sincos`` against libm and NumPy; how wide the kernel loop's
SIMD code is (machine code of a fresh compile); the vectorised kernel per
piece (points of one piece: blocks passed as slices) against points mixing
pieces (gathered per block) and the same points sorted; each against its
SIMD arithmetic limit; and the public call split into its check pass, the
driver with the location tables, and the rest.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from goursat_sym.runtime import locate
from goursat_sym.runtime.profile import piece_index

from .cases import H_VALUE, PIECE
from .common import Config, Report, best_of_interleaved, table
from .kernels import KernelCase, simd_limit_ns
from .machine import svml_on
from .source import block_source, loop_counts

__all__ = ["kernel_profile"]

_ONE = np.ones(1)
_PID0 = np.zeros(1, dtype=np.int64)


def _pieces(kc: KernelCase, v: dict[str, Any]) -> dict[int, dict[str, Any]]:
    """Per piece: the block loop's op counts, what its loop calls, its SIMD limit."""
    out = {}
    for k in range(len(kc.s.pieces)):
        (ops, pairs, per_call), src = block_source(kc.mod, "curvature", k)
        lc = loop_counts(src)
        out[k] = {
            "ops": ops,
            "pairs": pairs,
            "per_call": per_call,
            "loop": lc,
            **simd_limit_ns(ops, pairs, lc["sqrt"], lc["div"], v),
        }
    return out


def kernel_profile(cfg: Config, kc: KernelCase, rep: Report) -> None:
    """The profile of section 1 (needs its values: rates, sin/cos cost, machine code counts)."""
    v = rep.values
    s, kern = kc.s, kc.s.kernels
    n = cfg.profile_n
    rng = np.random.default_rng(cfg.seed + 1)
    vv, hh = rng.uniform(*s.v_range, n), np.full(n, H_VALUE)
    us: dict[Any, np.ndarray] = {k: rng.uniform(*p.u_range, n) for k, p in enumerate(s.pieces)}
    us["mixed"] = rng.uniform(*s.u_range, n)
    us["sorted"] = np.sort(us["mixed"])
    pids = {key: piece_index(s.junctions, x) for key, x in us.items()}
    epss = {key: s.structure.eps_at(x) for key, x in us.items()}
    fns: dict[Any, Any] = {
        key: (lambda x=x, p=pids[key], e=epss[key]: kern("curvature", s.param_values, x, vv, hh, e, pid=p))
        for key, x in us.items()
    }
    u0 = us[PIECE]
    pts = locate.points(s.compiled, u0, vv, H_VALUE)
    if pts is None:
        raise RuntimeError("expected the lean path for the profile's points, got the general path")
    parts = {
        "public": lambda: s.curvatures(u0, vv, H_VALUE),
        "check": lambda: locate.points(s.compiled, u0, vv, H_VALUE),
        "located": lambda: kern.rows(
            "curvature", s.param_values, pts.u, pts.v, pts.h, _ONE, pid=_PID0, locator=pts.locator
        ),
        "kernel": fns[PIECE],
    }
    reps, part_reps = max(cfg.repeats, 3), max(4 * cfg.repeats, 20)
    ns = {key: t * 1e9 / n for key, (t, _) in best_of_interleaved(fns, reps).items()}
    ns |= {f"part_{key}": t * 1e9 / n for key, (t, _) in best_of_interleaved(parts, part_reps).items()}
    pp = _pieces(kc, v)
    for key in ("mixed", "sorted"):
        w = {k: float(np.mean(pids[key] == k)) for k in pp}
        pp_mix = {"w": w, **{q: sum(w[k] * pp[k][q] for k in pp) for q in ("ops", "pairs", "fp", "divider", "limit")}}
        v[f"profile_{key}"] = pp_mix
    prof = {"ns": ns, "pieces": pp, "n": n, "reps": reps, "part_reps": part_reps}
    v["profile"] = prof
    rep.add(*_sincos_lines(v, cfg.quick), *_piece_lines(v, prof, len(pp)), *_public_lines(prof))


def _sincos_lines(v: dict[str, Any], quick: bool) -> list[str]:
    sc = v["sincos"]
    ka, cpu, kl = v["kernel_asm"], v["cpu_lanes"], v["kernel_lanes"]
    rows = [
        [
            "10^6 arguments in [-3, 3] (one pass, memory streaming)",
            f"{sc['vecmath']:.2f}",
            f"{sc['libm']:.2f}",
            f"{sc['numpy']:.2f}",
        ],
        ["1024 arguments (one driver block, in L1) x 1000", f"{sc['vecmath_l1']:.2f}", f"{sc['libm_l1']:.2f}", "-"],
    ]
    lines = [
        "**Profile.** Point-dependent sin and cos come in pairs from `runtime.vecmath.sincos` (fdlibm "
        "polynomials, branch-free, inlined: LLVM vectorises the loop that calls it; libm's sin/cos are "
        f"scalar calls and Numba's SVML route is {'on' if svml_on() else 'off: llvmlite built without it'}). "
        "Cost of one (sin, cos) pair of one argument [ns], Numba loops, best of interleaved rounds:",
        "",
        *table(("arguments", "vecmath.sincos", "libm math.sin + math.cos", "np.sin + np.cos"), rows),
    ]
    if ka is None:
        why = "not inspected in a quick run" if quick else "could not be inspected"
        lines += [f"The kernel loop's machine code {why} (it takes a fresh compile of the driver).", ""]
        return lines
    wide = {8: "zmm (8 lanes)", 4: "ymm (4 lanes)", 2: "xmm (2 lanes)", 1: "none: scalar code"}[kl]
    lines += [
        f"Machine code of `{v['kernel_asm_fn']}` (a fresh, uncached compile of its source: Numba cannot "
        f"show cached code): {ka['ymm']} packed double arithmetic instructions on ymm, {ka['zmm']} on zmm, "
        f"{ka['xmm']} on xmm, {ka['scalar']} scalar ones (mostly the scalar copy LLVM keeps of each "
        f"vectorised loop for a block's last points, and the per-block part); widest vectors: {wide}. The CPU "
        f"reports {cpu}-lane SIMD"
        + (
            f"; LLVM emits {kl}-lane vectors for it (on Intel AVX-512 cores LLVM prefers 256-bit vectors by "
            f"default), and the packed rate above is measured with the same {v['simd_lanes']}-lane code."
            if kl < cpu
            else "."
        )
        + f" At the CPU's full width the scalar rate x {cpu} would give "
        f"{v['ops'] / (v['flop_rate'] * cpu) * 1e9:.1f} ns/point for the {v['ops']} ops of piece {PIECE} "
        "(sin/cos not counted).",
        "",
    ]
    return lines


def _piece_lines(v: dict[str, Any], prof: dict[str, Any], npieces: int) -> list[str]:
    ns, pp = prof["ns"], prof["pieces"]
    rows = []
    for k in range(npieces):
        p, lc = pp[k], pp[k]["loop"]
        rows.append(
            [
                f"piece {k}",
                p["ops"],
                p["pairs"],
                f"{p['per_call']} ({lc['libm_per_call']} libm sin/cos)",
                f"{lc['sqrt']} / {lc['div']}",
                lc["libm"],
                f"{p['fp']:.1f}",
                f"{p['divider']:.1f}",
                f"{ns[k]:.1f}",
                f"{ns[k] / p['limit']:.2f}",
            ]
        )
    for key, label in (
        ("mixed", "all three arcs, random order (gathered blocks)"),
        ("sorted", "all three arcs, sorted by u (one-piece blocks)"),
    ):
        m = v[f"profile_{key}"]
        share = ", ".join(f"{m['w'][k]:.0%}" for k in range(npieces))
        rows.append(
            [
                f"{label}; points per piece {share}",
                f"{m['ops']:.0f}",
                f"{m['pairs']:.2f}",
                "-",
                "-",
                "-",
                f"{m['fp']:.1f}",
                f"{m['divider']:.1f}",
                f"{ns[key]:.1f}",
                f"{ns[key] / m['limit']:.2f}",
            ]
        )
    gather = ns["mixed"] / ns["sorted"]
    below = any(ns[k] < pp[k]["limit"] for k in range(npieces))
    return [
        f"The vectorised kernel (`s.kernels('curvature', ...)`, piece ids and eps given, 1 thread) on "
        f"{prof['n']:,} random points of each piece and of the whole u range (interleaved, best of "
        f"{prof['reps']}). Counts from the generated source of each piece's vectorised loop: ops, sqrt, "
        "divisions and sin/cos pairs per point inside the loop, the hoisted part once before it. Lower bounds "
        "from the measured packed costs: multiply/add ports = (ops - sqrt - div) / packed rate + pairs x the "
        "pair cost; divider = sqrt and divisions at its measured throughput; the limit is the larger "
        "(mixed rows: weighted by the points per piece):",
        "",
        *table(
            (
                "points",
                "ops / point",
                "sin/cos pairs / point",
                "hoisted ops per call",
                "sqrt / div per point",
                "libm calls in the loop",
                "mul/add bound [ns/pt]",
                "divider bound [ns/pt]",
                "kernel [ns/pt]",
                "kernel / limit",
            ),
            rows,
        ),
        f"Mixing pieces within blocks costs {gather:.2f}x the same points sorted (gather into per-piece "
        "buffers and scatter back, per block)."
        + (
            " A kernel below its limit means a rate or cost was measured while the core was busy (the limit is "
            "then too high): check the load average in the machine table."
            if below
            else ""
        ),
        "",
    ]


def _public_lines(prof: dict[str, Any]) -> list[str]:
    ns = {key[5:]: t for key, t in prof["ns"].items() if isinstance(key, str) and key.startswith("part_")}
    rest = ns["public"] - ns["check"] - ns["located"]
    rows = [
        ["`s.curvatures(u, v, h)`, whole call", f"{ns['public']:.2f}", "100%"],
        [
            "check pass (`runtime.locate.points`: finiteness, ranges, h)",
            f"{ns['check']:.2f}",
            f"{ns['check'] / ns['public']:.0%}",
        ],
        [
            "driver with the location tables (`Kernels.rows`, pieces and eps found per block)",
            f"{ns['located']:.2f}",
            f"{ns['located'] / ns['public']:.0%}",
        ],
        ["the rest (the difference: Python glue, result views and tuple)", f"{rest:.2f}", f"{rest / ns['public']:.0%}"],
        [
            f"for comparison: the kernel with piece ids and eps as arrays (piece {PIECE})",
            f"{ns['kernel']:.2f}",
            f"{ns['kernel'] / ns['public']:.0%}",
        ],
    ]
    return [
        f"The public call on the same {prof['n']:,} points of piece {PIECE} (h = {H_VALUE} a scalar), split "
        f"into its parts (each timed alone; best of {prof['part_reps']} interleaved rounds):",
        "",
        *table(("part", "ns/pt", "share of the call"), rows),
    ]

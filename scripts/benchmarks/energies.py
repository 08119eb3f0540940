"""Section 2: energies (bending + fold) of the folded banana at an rtol ladder against nquad and trapezoid grids.

Also the profile of the rtol 1e-8 energy (cProfile) and the same integrator at
looser rtol, for the targets' analysis.
"""

from __future__ import annotations

import cProfile
import inspect
import math
import pstats
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from goursat_sym.errors import AccuracyWarning
from goursat_sym.model.surface import GoursatSurface
from goursat_sym.runtime.energy import _bending_once, _fold_once

from .cases import NU, folded_surface, reference_total
from .common import Config, Report, best_of_interleaved, best_time, fmt_ratio, table
from .peers import Peers, build_peers, check_peers, nquad_energy, trapezoid_energy

__all__ = [
    "ENERGY_TOL",
    "TRAPEZOID_TOL",
    "TARGET_HS",
    "TARGET_THREADS",
    "Run",
    "goursat_runs",
    "equal_error_ratio",
    "energy_threads",
    "target_runs",
    "section_energies",
    "energy_profile",
]

#: goursat_sym at rtol r and nquad at epsrel r must agree with the reference to max(ENERGY_TOL, 100 r) (relative).
ENERGY_TOL = 1e-6
#: The finest trapezoid grid must be within this of the reference (it converges slowly: a sanity bound only).
TRAPEZOID_TOL = 0.25
#: The h values and thread counts of the energy target (rtol 1e-8), measured in every run (also --quick).
TARGET_HS = (0.1, 1e-4)
TARGET_THREADS = (1, 2)


@dataclass
class Run:
    """One energy computation: method, setting, value, achieved relative error, seconds, evaluations."""

    h: float
    method: str
    setting: str
    value: float
    err: float
    t: float
    nodes: int = 0
    note: str = ""
    est: float = math.nan


def bending_nodes(s: GoursatSurface, h: float, rtol: float) -> int:
    """Nodes the bending integrator evaluates at (h, rtol)."""
    return _bending_once(s.compiled, h, rtol, "paper", NU).nodes


def goursat_runs(s: GoursatSurface, h: float, ref: float, rtols: Sequence[float], repeats: int) -> list[Run]:
    """``s.total_energy(h, rtol)`` for each rtol: best time, achieved error against ``ref``, nodes, estimate."""
    runs = []
    for rtol in rtols:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", AccuracyWarning)
            t, (val, est) = best_time(lambda rtol=rtol: s.total_energy(h, rtol=rtol, return_error=True), repeats)
        nodes = bending_nodes(s, h, rtol) + sum(_fold_once(s.compiled, i, h, rtol).nodes for i in range(len(s.folds)))
        note = f"est. {est / abs(val):.1e}" + ("; AccuracyWarning" if caught else "")
        runs.append(
            Run(h, "goursat_sym", f"rtol {rtol:g}", val, abs(val - ref) / abs(ref), t, nodes, note, est / abs(val))
        )
    return runs


def equal_error_ratio(peer: Run, ours: Sequence[Run]) -> tuple[float | None, Run | None]:
    """t_peer / t of the fastest goursat_sym run (same h) whose achieved error is <= the peer's."""
    ok = [r for r in ours if r.h == peer.h and r.err <= max(peer.err, 1e-15)]
    if not ok:
        return None, None
    best = min(ok, key=lambda r: r.t)
    return peer.t / best.t, best


def energy_threads(s: GoursatSurface) -> bool:
    """Whether ``s.total_energy`` takes ``threads=`` (else only one thread is measured)."""
    return "threads" in inspect.signature(s.total_energy).parameters


def target_runs(
    s: GoursatSurface, refs: dict[float, tuple[float, float, float]], repeats: int, rep: Report
) -> list[dict[str, object]]:
    """``total_energy(h, rtol=1e-8)`` for each h of TARGET_HS on 1 and 2 threads (interleaved), checked.

    Without a ``threads=`` argument of ``total_energy`` the 2-thread rows are
    marked not measured (``t`` None).  References not in ``refs`` are computed.
    """
    threaded = energy_threads(s)
    out: list[dict[str, object]] = []
    for h in TARGET_HS:
        if h not in refs:
            refs[h] = reference_total(s, h)
        ref = refs[h][0]
        ts = TARGET_THREADS if threaded else (1,)
        fns = {t: (lambda h=h, t=t: s.total_energy(h, rtol=1e-8, **({"threads": t} if threaded else {}))) for t in ts}
        timed_ = best_of_interleaved(fns, repeats)
        for t in TARGET_THREADS:
            if t not in timed_:
                out.append({"h": h, "threads": t, "t": None, "value": math.nan, "err": math.nan})
                continue
            tt, val = timed_[t]
            err = abs(val - ref) / abs(ref)
            rep.check(
                f"energy h={h:g}: goursat_sym rtol 1e-08, threads={t}, vs reference (relative)",
                err,
                max(ENERGY_TOL, 100 * 1e-8),
            )
            if t > 1:
                rep.check(
                    f"energy h={h:g}: threads={t} agrees with threads=1 (relative)",
                    abs(val - timed_[1][1]) / abs(ref),
                    1e-12,
                )
            out.append({"h": h, "threads": t, "t": tt, "value": val, "err": err})
    return out


def section_energies(cfg: Config, rep: Report) -> tuple[GoursatSurface, list[Run]]:
    s = folded_surface()
    s.total_energy(0.1)  # load / compile
    peers = build_peers(s)
    runs: list[Run] = []
    refs = {}
    for h in cfg.hs:
        check_peers(peers, h, cfg.seed, rep)
        ref, ref_est, ref_rtol = reference_total(s, h)
        refs[h] = (ref, ref_est, ref_rtol)
        ours = goursat_runs(s, h, ref, cfg.rtols, max(cfg.repeats, 3) if not cfg.quick else 1)
        runs += ours
        for er in cfg.epsrels:
            t0 = time.perf_counter()
            val, evals, nwarn = nquad_energy(peers, h, er)
            t = time.perf_counter() - t0
            runs.append(
                Run(
                    h,
                    "nquad",
                    f"epsrel {er:g}",
                    val,
                    abs(val - ref) / abs(ref),
                    t,
                    evals,
                    f"{nwarn} IntegrationWarning(s)" if nwarn else "",
                )
            )
        for n in cfg.grids:
            t, val = best_time(lambda n=n, h=h: trapezoid_energy(peers, h, n), 1 if n >= 800 or cfg.quick else 3)
            runs.append(Run(h, "trapezoid", f"{n} x {n}", val, abs(val - ref) / abs(ref), t, n * n + n))
        for r in runs:
            if r.h == h and r.method in ("goursat_sym", "nquad"):
                tol = max(ENERGY_TOL, 100 * float(r.setting.split()[1]))
                rep.check(f"energy h={h:g}: {r.method} {r.setting} vs reference (relative)", r.err, tol)
        fine = [r for r in runs if r.h == h and r.method == "trapezoid"][-1]
        rep.check(f"energy h={h:g}: trapezoid {fine.setting} vs reference (sanity, relative)", fine.err, TRAPEZOID_TOL)
    rep.values.update(energy_runs=runs, energy_refs=dict(refs))
    _write_section(cfg, rep, s, peers, runs, refs)
    reps = max(cfg.repeats, 3)
    tr = target_runs(s, refs, reps, rep)
    rep.values.update(energy_target=tr, energy_threads=energy_threads(s), target_refs=refs)
    rows = [
        [
            f"{r['h']:g}",
            r["threads"],
            "not measured" if r["t"] is None else f"{r['value']:.13g}",
            "" if r["t"] is None else f"{r['err']:.1e}",
            "n/a: `total_energy` has no `threads=` yet" if r["t"] is None else f"{r['t'] * 1e3:.2f}",
        ]
        for r in tr
    ]
    rep.add(
        "**The target rows: rtol 1e-8, per h value, 1 and 2 threads** (`s.total_energy(h, rtol=1e-8"
        + (
            ", threads=t)`"
            if energy_threads(s)
            else ")`; 2 threads not measured: `total_energy` takes no `threads=` argument in this version"
        )
        + f"; best of {reps} interleaved rounds; the h values not in the tables above get their reference "
        "the same way):",
        "",
        *table(("h", "threads", "E", "achieved rel. error", "time [ms]"), rows),
    )
    return s, runs


def _write_section(
    cfg: Config,
    rep: Report,
    s: GoursatSurface,
    peers: Peers,
    runs: list[Run],
    refs: dict[float, tuple[float, float, float]],
) -> None:
    rep.add(
        "## 2. Energies (bending + fold)",
        "",
        "The three-arc banana of `bench_tradeoff.py` (R1=1, alpha1=0.7752, alpha2=0.5, b=1, c=d=10, v0=0.94) "
        f"with one tangent fold at u = {s.folds[0]:.6g}; total energy = bending (paper model, nu = {NU}, B = 1) "
        "+ fold (sigma = 2/sqrt(3)). Achieved error = |E - E_ref| / E_ref, E_ref from goursat_sym at the "
        "tightest rtol that converges (bending, `reference` of scripts/benchmarks/cases.py) plus the fold at "
        "rtol 1e-14.",
        "",
        "* **goursat_sym**: `s.total_energy(h, rtol=...)` (adaptive tensor Gauss-Kronrod on the compiled "
        f"tensor-grid kernel), best of {max(cfg.repeats, 3) if not cfg.quick else 1}; 'evaluations' = "
        "bending grid nodes + fold nodes; run at rtol "
        f"{', '.join(f'{r:g}' for r in cfg.rtols)}, and a peer is matched with the fastest of these runs whose "
        "achieved error is at most the peer's (so 'equal error' means equal or better, to within that ladder).",
        "* **nquad**: `scipy.integrate.nquad` (what `dblquad` calls) over u (inner, given the same u breakpoints: "
        "junctions, fold, tangency) and v, plus `quad` in v for the fold, on `sympy.lambdify(..., 'math', "
        "cse=True)` integrands written in u, v with the parameters substituted (piece and eps looked up by "
        "`bisect`); `epsabs=0`, `limit=200`; one run.",
        "* **trapezoid**: a uniform n x n grid (and the same n v nodes for the fold), "
        "`scipy.integrate.trapezoid` on `sympy.lambdify(..., 'numpy', cse=True)` integrands (chunks of 65536 "
        "points).",
        f"* lambdify set-up of the peers' integrands (SymPy substitution + lambdify, not timed below): "
        f"{peers.build_s:.1f} s.",
        "",
    )
    for h, (ref, est, r) in refs.items():
        rep.add(f"**h = {h:g}** (E_ref = {ref:.15g}, bending reference at rtol {r:g}, estimate {est / ref:.1e})", "")
        ours = [x for x in runs if x.h == h and x.method == "goursat_sym"]
        rows = []
        for x in [x for x in runs if x.h == h]:
            if x.method == "goursat_sym":
                ratio = "1 (reference method)"
            else:
                q, best = equal_error_ratio(x, ours)
                ratio = "no goursat_sym run as accurate" if q is None else f"{fmt_ratio(q)} (vs {best.setting})"
            rows.append(
                [
                    x.method,
                    x.setting,
                    f"{x.value:.13g}",
                    f"{x.err:.1e}",
                    f"{x.t * 1e3:.2f}",
                    f"{x.nodes:,}",
                    f"{x.t / x.nodes * 1e9:,.0f}",
                    ratio,
                    x.note,
                ]
            )
        rep.add(
            *table(
                (
                    "method",
                    "setting",
                    "E",
                    "achieved rel. error",
                    "time [ms]",
                    "evaluations",
                    "ns per evaluation",
                    "time / goursat_sym at equal or better error",
                    "note",
                ),
                rows,
            )
        )


def energy_profile(cfg: Config, s: GoursatSurface, rep: Report) -> None:
    """Where the 1e-8 time goes (cProfile, 1 thread, at the slowest h of the target rows), and how many nodes an
    exact error estimate would need."""
    ones = [r for r in rep.values["energy_target"] if r["threads"] == 1]
    h = max(ones, key=lambda r: r["t"])["h"]  # the slowest h of the target rows
    ref = rep.values["target_refs"][h][0]
    s.total_energy(h, rtol=1e-8)
    pr = cProfile.Profile()
    reps = 5
    pr.enable()
    for _ in range(reps):
        s.total_energy(h, rtol=1e-8)
    pr.disable()
    st = pstats.Stats(pr)
    total = st.total_tt / reps
    grid = sum(v[2] for k, v in st.stats.items() if k[2] == "bending_grid") / reps  # tottime of the compiled driver
    einsum = sum(v[2] for k, v in st.stats.items() if "einsum" in k[2]) / reps
    top = sorted(
        (
            (f"{Path(k[0]).name}:{k[2]}" if k[0] != "~" else k[2], v[2] / reps, v[0] // reps)
            for k, v in st.stats.items()
        ),
        key=lambda x: -x[1],
    )[:6]
    nodes8 = bending_nodes(s, h, 1e-8)
    ladder = []
    for rtol in (*cfg.rtol_ladder, 1e-8):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AccuracyWarning)
            t, val = best_time(lambda rtol=rtol: s.total_energy(h, rtol=rtol), 3)
        ladder.append((rtol, bending_nodes(s, h, rtol), t, abs(val - ref) / ref))
    rep.values.update(
        energy_profile={
            "total": total,
            "grid": grid,
            "einsum": einsum,
            "nodes": nodes8,
            "ladder": ladder,
            "h": h,
            "top": top,
        }
    )

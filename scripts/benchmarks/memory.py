"""Section 5: peak RSS of a 1e6-point curvature evaluation, one fresh process per method (VmHWM after clear_refs)."""

from __future__ import annotations

import gc
import json
import os
from pathlib import Path

import numpy as np

from .common import Config, Report, child_import, run_python, table
from .kernels import as_n4, build_kernel_case

__all__ = ["child_rss", "section_memory"]

_CHILD = child_import("memory", "child_rss") + "child_rss(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))\n"


def _status_kib(key: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    return -1


def child_rss(method: str, n: int, seed: int) -> None:
    """In a fresh process: build ``method``, warm it up, reset the peak, evaluate n points, print RSS in KiB."""
    import resource

    kc = build_kernel_case(n, seed)
    if method not in kc.fns:
        print(json.dumps({"method": method, "available": False}))
        return
    f = kc.fns[method]
    f(kc.uu[:1000], kc.vv[:1000], kc.hh[:1000], kc.ee[:1000], kc.pid[:1000])  # compile / load / first call
    args = (kc.uu, kc.vv, kc.hh, kc.ee, kc.pid)
    gc.collect()
    try:
        Path("/proc/self/clear_refs").write_text("5")  # reset the peak (VmHWM) to the current RSS
        reset = True
    except OSError:
        reset = False
    before = {
        "maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        "hwm": _status_kib("VmHWM"),
        "rss": _status_kib("VmRSS"),
    }
    out = f(*args)
    after = {
        "maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        "hwm": _status_kib("VmHWM"),
        "rss": _status_kib("VmRSS"),
    }
    res = as_n4(method, out, n)
    inputs = sum(a.nbytes for a in args) + (kc.X.nbytes if method == "symengine" and kc.X is not None else 0)
    print(
        json.dumps(
            {
                "method": method,
                "available": True,
                "reset": reset,
                "before": before,
                "after": after,
                "finite": bool(np.isfinite(res).all()),
                "out_bytes": int(res.nbytes),
                "input_bytes": inputs,
            }
        )
    )


def section_memory(cfg: Config, rep: Report) -> None:
    rows = []
    n = cfg.rss_n
    res = {}
    for m in cfg.rss_methods:
        env = dict(os.environ, MALLOC_MMAP_THRESHOLD_="65536")
        r = run_python(_CHILD, m, str(n), str(cfg.seed), env=env, what=f"RSS ({m})")
        res[m] = r
        if not r["available"]:
            rows.append([m, "n/a", "", "", "", "", "", ""])
            continue
        if not r["finite"]:
            rep.check(f"RSS child {m}: finite outputs (1 = not)", 1.0, 0.0)
        b, a = r["before"], r["after"]
        d = a["hwm"] - b["hwm"]
        rows.append(
            [
                m,
                f"{b['maxrss'] / 1024:.1f}",
                f"{a['maxrss'] / 1024:.1f}",
                f"{b['hwm'] / 1024:.1f}",
                f"{a['hwm'] / 1024:.1f}",
                f"**{d / 1024:.1f}**",
                f"{d * 1024 / (n * 32):.2f}",
                f"{r['input_bytes'] / 2**20:.1f}",
            ]
        )
    rep.values["rss"] = res
    reset = all(r.get("reset", True) for r in res.values())
    rep.add(
        "## 5. Peak memory of a 1e6-point evaluation",
        "",
        f"A fresh process per method builds it, evaluates 1,000 points (compile / cache load / first call), "
        f"allocates the {n:,}-point inputs and runs `gc.collect()`; "
        + (
            "then the peak is reset to the current RSS (`echo 5 > /proc/self/clear_refs`) and "
            if reset
            else "then (clear_refs not permitted: no reset) "
        )
        + "`resource.getrusage(RUSAGE_SELF).ru_maxrss` and `VmHWM` (/proc/self/status) are read, K, H, k1, k2 "
        "are evaluated once, and both are read again. `ru_maxrss` is the larger of the address space's "
        "high-water mark (`VmHWM`, which the reset clears) and the high-water mark recorded when a thread "
        "exited (which it does not clear), so it can keep an older transient peak of the set-up; the "
        "increase is therefore taken from `VmHWM` (bold), and `ru_maxrss` is shown beside it. The children "
        "run with `MALLOC_MMAP_THRESHOLD_=65536`, so that glibc serves every large array from fresh pages "
        "and returns it when freed (with the default dynamic threshold an array may reuse freed, still "
        "resident heap memory and not show up at all): the peak then measures live arrays, not allocator "
        f"history. The theoretical output is {n:,} x 4 x 8 B = {n * 32 / 2**20:.1f} MiB; the inputs are "
        f"u, v, h, eps (float64) and pid (int64), 40 B/point = {n * 40 / 2**20:.1f} MiB, plus for SymEngine the "
        "(N, 4) input array it takes.",
        "",
        *table(
            (
                "method",
                "ru_maxrss before [MiB]",
                "ru_maxrss after",
                "VmHWM before",
                "VmHWM after",
                "peak increase [MiB]",
                "increase / output size",
                "inputs [MiB]",
            ),
            rows,
        ),
    )

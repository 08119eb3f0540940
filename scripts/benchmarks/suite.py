"""The full benchmark in one run: sections 1-10 measured in order, then docs/benchmarks.md written atomically.

:func:`run_only` measures one section (``"start"``, section 7, ``"gradients"``, section 8, ``"design"``,
section 9, or ``"folds"``, section 10) and splices it into an existing document.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from goursat_sym.atomic import write_atomic

from .common import Config, Report, make_config, render_document, splice_section
from .design import HEADING as DESIGN_HEADING
from .design import section_design
from .energies import energy_profile, section_energies
from .folds import HEADING as FOLDS_HEADING
from .folds import section_folds
from .gradients import HEADING as GRADIENTS_HEADING
from .gradients import section_gradients
from .kernel_profile import kernel_profile
from .kernels import section_kernels
from .machine import machine_lines
from .memory import section_memory
from .scaling import section_scaling
from .start import section_start
from .startup import HEADING as STARTUP_HEADING
from .startup import section_startup
from .targets import section_targets

__all__ = ["run_benchmark", "run_config", "run_only", "ONLY"]

#: Sections :func:`run_only` can run alone: name -> (heading, section function).
ONLY: dict[str, tuple[str, Callable[[Config, Report, str], None]]] = {
    "start": (STARTUP_HEADING, section_startup),
    "gradients": (GRADIENTS_HEADING, section_gradients),
    "design": (DESIGN_HEADING, section_design),
    "folds": (FOLDS_HEADING, section_folds),
}


def run_config(cfg: Config, out: str | os.PathLike[str], progress: bool = True) -> int:
    """Measure every section with the sizes of ``cfg`` and write the document to ``out``; the exit status.

    Returns 1 if a cross-check failed (the document is still written, the failure marked), else 0.
    """
    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]
    machine = machine_lines(cfg, load0)
    rep = Report()
    tmp = tempfile.mkdtemp(prefix="goursat_bench_")

    def step(name: str, fn: Callable[[], Any]) -> Any:
        res = fn()
        if progress:
            print(f"[{time.perf_counter() - t_start:6.1f} s] {name}", flush=True)
        return res

    try:
        kc = step("1. kernels", lambda: section_kernels(cfg, rep))
        step("1. kernel profile", lambda: kernel_profile(cfg, kc, rep))
        s, _ = step("2. energies", lambda: section_energies(cfg, rep))
        step("2. energy profile", lambda: energy_profile(cfg, s, rep))
        step("3. cold start", lambda: section_start(cfg, rep, tmp))
        step("4. scaling", lambda: section_scaling(cfg, rep, s))
        step("5. memory", lambda: section_memory(cfg, rep))
        step("6. targets", lambda: section_targets(cfg, rep))
        step("7. start-up", lambda: section_startup(cfg, rep, tmp))
        step("8. gradients", lambda: section_gradients(cfg, rep, tmp))
        step("9. design", lambda: section_design(cfg, rep, tmp))
        step("10. folds", lambda: section_folds(cfg, rep, tmp))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    wall = time.perf_counter() - t_start
    path = write_atomic(out, render_document(cfg, rep, machine, wall, os.getloadavg()[0]))
    failed = [c for c in rep.checks if not c.ok]
    print(f"wrote {path} in {wall:.0f} s; {len(rep.checks)} checks, {len(failed)} failed")
    for c in failed:
        print(f"FAILED: {c.label}: {c.value:.2e} > {c.tol:.0e}", file=sys.stderr)
    return 1 if failed else 0


def run_only(
    section: str, out: str | os.PathLike[str] = "docs/benchmarks.md", quick: bool = False, progress: bool = True
) -> int:
    """Measure one section alone and splice it into ``out`` (replacing that section, or inserting it before the
    cross-checks; a new file holds just the section); the rest of the document is kept as it is.

    Returns 1 if one of the section's checks failed (the section is still written), else 0.
    """
    if section not in ONLY:
        raise ValueError(f"section: expected one of {tuple(ONLY)}, got {section!r}. Pick one of those.")
    heading, measure = ONLY[section]
    cfg = make_config(quick, None, 12345)
    rep = Report(values={"only": section})
    t0 = time.perf_counter()
    tmp = tempfile.mkdtemp(prefix="goursat_bench_")
    try:
        measure(cfg, rep, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    path = Path(out)
    old = path.read_text(encoding="utf-8") if path.is_file() else None
    write_atomic(path, splice_section(old, rep.lines))
    failed = [c for c in rep.checks if not c.ok]
    if progress:
        print(
            f"wrote {heading!r} into {path} in {time.perf_counter() - t0:.0f} s; {len(rep.checks)} checks, "
            f"{len(failed)} failed"
        )
    for c in failed:
        print(f"FAILED: {c.label}: {c.value:.2e} > {c.tol:.0e}", file=sys.stderr)
    return 1 if failed else 0


def run_benchmark(
    out: str | os.PathLike[str] = "docs/benchmarks.md",
    quick: bool = False,
    repeats: int | None = None,
    seed: int = 12345,
    progress: bool = True,
    cache: str | os.PathLike[str] | None = None,
) -> int:
    """Run the side-by-side benchmark of goursat_sym against its peers and write the markdown report.

    Parameters
    ----------
    out : path
        The markdown file (relative to the current directory).
    quick : bool
        Small sizes, 1 repeat, slow parts shrunk (about a minute instead of ten).
    repeats : int, optional
        Timed rounds, the best reported (default 5, 1 with ``quick``).
    seed : int
        Seed of the random points.
    progress : bool
        Print a line after each section.
    cache : path, optional
        The kernel cache of the in-process sections, kept afterwards (a test run passes its own, so
        that kernels compiled by its other tests are loaded, not compiled again).  Default: a new
        temporary one, removed at the end.  The cold-start rows use new empty caches either way.

    Returns
    -------
    int
        0, or 1 if a cross-check between methods failed.

    Notes
    -----
    The kernels are generated into a new temporary ``GOURSAT_SYM_CACHE`` (never the
    user's cache), removed at the end, or into ``cache``; the variable is restored.
    Nothing outside ``out``, ``cache`` and temporary directories is written (Numba's
    cache of the built-in banana kernels goes to the kernel cache's ``numba/`` folder).
    """
    if repeats is not None and repeats < 1:
        raise ValueError(f"repeats: expected an integer >= 1, got {repeats!r}. Leave it out for the default.")
    cfg = make_config(quick, repeats, seed)
    if cache is not None:
        cfg = replace(cfg, fresh_cache=False)
    folder = str(cache) if cache is not None else tempfile.mkdtemp(prefix="goursat_bench_cache_")
    old = os.environ.get("GOURSAT_SYM_CACHE")
    os.environ["GOURSAT_SYM_CACHE"] = folder
    try:
        return run_config(cfg, Path(out), progress=progress)
    finally:
        if old is None:
            os.environ.pop("GOURSAT_SYM_CACHE", None)
        else:
            os.environ["GOURSAT_SYM_CACHE"] = old
        if cache is None:
            shutil.rmtree(folder, ignore_errors=True)

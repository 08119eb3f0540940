"""Benchmarks of goursat_sym against what users would otherwise write (``python scripts/bench*.py``).

A plain package of the checkout's scripts, not installed with goursat_sym: ``scripts/bench*.py``
import it as ``benchmarks`` (their folder is on ``sys.path``), and so do the tests (pytest's
``pythonpath``).  It measures the installed package through its modules, private names included
where the benchmark times an inner step.  ``goursat-sym bench`` is :mod:`goursat_sym.app.quick_bench`.

* :func:`run_benchmark`: every peer in one run, written to docs/benchmarks.md; one
  module per section: ``kernels`` with ``kernel_profile`` (1), ``energies`` with ``peers`` (2), ``start``
  (3), ``scaling`` (4), ``memory`` (5), ``targets`` (6), ``startup`` with
  ``start_children`` and ``sweep_calls`` (7), ``gradients`` (8), ``design`` (9), run in order by ``suite``;
* :func:`run_only`: one section alone (``"start"``, ``"gradients"``, ``"design"``), spliced into the document;
* :func:`run_tradeoff`: speed against accuracy of the energy integrators (docs/tradeoff.md);
* :func:`run_kernel_report`: the curvature kernel alone, with code generation and load times;
* :func:`run_sweep_bench`: sweeps on 1 and 2 workers, local processes and Dask;
* :func:`run_scene_cost`: generation, compile and load cost of scenes.

Shared: the benchmarked cases (``cases``), timers, fresh-process runners and the
markdown writer (``common``), the lambdified peers' expressions (``expressions``),
the reading of the generated source (``source``), the machine (``machine``).
SymPy's lambdify and SymEngine are peers here; the runtime layer never imports them.
"""

from __future__ import annotations

from .common import fit_exponent
from .energies import Run, equal_error_ratio
from .kernel_report import run_kernel_report
from .scene_cost import run_scene_cost
from .source import block_ops, kernel_ops, kernel_source, loop_counts, trig_counts
from .suite import run_benchmark, run_only
from .sweep_workers import run_sweep_bench
from .tradeoff import run_tradeoff

__all__ = [
    "run_benchmark",
    "run_only",
    "run_tradeoff",
    "run_kernel_report",
    "run_sweep_bench",
    "run_scene_cost",
    "fit_exponent",
    "Run",
    "equal_error_ratio",
    "kernel_ops",
    "block_ops",
    "kernel_source",
    "trig_counts",
    "loop_counts",
]

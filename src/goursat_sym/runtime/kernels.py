"""Typed access to a generated kernel module: arrays in, (n, n_outputs) arrays out.

Numba compiles each kernel family on its first call (``cache=True`` keeps
the machine code next to the module), so a caller that only asks for points
never compiles the curvature kernels.  A module generated with a subset of
the families raises :class:`~goursat_sym.errors.KernelError` naming the
family and the fix when another is called.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from ..errors import KernelError
from ..kernelspec import ALL_FAMILIES, FAMILIES, USED_BY

__all__ = ["Kernels"]

#: Fewest points per thread worth a thread (below it the pool's start-up costs more than it saves).
_MIN_CHUNK = 2 ** 14


@dataclass(frozen=True)
class Kernels:
    """Typed access to one generated module: arrays in, (n, n_out) arrays out."""

    module: ModuleType

    def outputs(self, family: str) -> tuple[str, ...]:
        """The output columns of ``family`` (as the module was generated, or as specified if it was not)."""
        return tuple(getattr(self.module, "OUTPUTS", {}).get(family, FAMILIES[family].outputs))

    def column(self, family: str, output: str) -> int:
        """The column of ``output`` in the results of ``family``."""
        return self.outputs(family).index(output)

    @property
    def families(self) -> tuple[str, ...]:
        """The kernel families this module provides."""
        return tuple(getattr(self.module, "FAMILIES", ALL_FAMILIES))

    def _require(self, family: str) -> None:
        available = self.families
        if family in available:
            return
        if family not in FAMILIES:
            raise KernelError(
                f"kernel family: expected one of {list(ALL_FAMILIES)}, got {family!r}. Fix the family name."
            )
        path = getattr(self.module, "__file__", None) or self.module.__name__
        raise KernelError(
            f"kernel family {family!r} (needed by {USED_BY.get(family, family)}): expected it in the generated "
            f"module, got a module with only {list(available)} ({path}). Build the surface with "
            f"families=None (all families) or add {family!r} to families=...; in a scene, request an output "
            "that needs it."
        )

    def grid(self, family: str, params: np.ndarray, pid: np.ndarray, u: np.ndarray, v: np.ndarray, h: float,
             eps: np.ndarray) -> np.ndarray:
        """``family`` on the tensor grid u x v (u-only work once per u); shape (len(u) * len(v), n_outputs)."""
        self._require(family)
        driver = getattr(self.module, family + "_grid", None)
        if driver is None:
            raise KernelError(
                f"kernel family {family!r}: expected a tensor-grid driver, got none (only the families in "
                "kernelspec.GRID_FAMILIES have one). Call the pointwise driver kernels(family, ...) instead."
            )
        uu = np.ascontiguousarray(u, dtype=np.float64)
        vv = np.ascontiguousarray(v, dtype=np.float64)
        out = np.empty((uu.size * vv.size, len(self.module.OUTPUTS[family])), dtype=np.float64)
        driver(np.ascontiguousarray(pid, dtype=np.int64), uu, vv, float(h), np.ascontiguousarray(eps, dtype=np.float64),
               params, out)
        return out

    def __call__(self, family: str, params: np.ndarray, *args: np.ndarray, pid: np.ndarray | None = None,
                 threads: int = 1) -> np.ndarray:
        """Run the driver of ``family`` on 1-D arrays of length n; returns shape (n, n_outputs).

        ``threads > 1`` splits the points into that many contiguous chunks run
        on a thread pool (the drivers are compiled ``nogil=True``); the result
        is bit-identical to ``threads=1``.  Below 2 ** 14 points per thread the
        pool's start-up costs more than it saves, so fewer threads are used.
        """
        self._require(family)
        if not isinstance(threads, (int, np.integer)) or isinstance(threads, bool) or threads < 1:
            raise KernelError(f"threads: expected a positive integer, got {threads!r}. Pass threads=1 (default) "
                              f"or up to os.cpu_count() = {os.cpu_count()}.")
        fam = FAMILIES[family]
        arrays = [np.ascontiguousarray(a, dtype=np.float64).reshape(-1) for a in args]
        n = arrays[0].shape[0]
        out = np.empty((n, len(self.module.OUTPUTS[family])), dtype=np.float64)
        fn = getattr(self.module, family)
        if fam.axis != "v":
            assert pid is not None
            arrays.insert(0, np.ascontiguousarray(pid, dtype=np.int64).reshape(-1))
        chunks = max(1, min(int(threads), n // _MIN_CHUNK))
        if chunks == 1:
            fn(*arrays, params, out)
            return out
        edges = np.linspace(0, n, chunks + 1).astype(np.int64)
        with ThreadPoolExecutor(max_workers=chunks) as pool:
            jobs = [pool.submit(fn, *(a[lo:hi] for a in arrays), params, out[lo:hi])
                    for lo, hi in zip(edges[:-1], edges[1:])]
            for job in jobs:
                job.result()
        return out

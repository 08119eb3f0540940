"""Typed access to a generated kernel module: arrays in, (n, n_outputs) arrays out.

Numba compiles each kernel family on its first call (``cache=True`` keeps
the machine code next to the module), so a caller that only asks for points
never compiles the curvature kernels; a first call that takes over a second
(compiling, or loading a large cache) shows one line
(:func:`goursat_sym.progress.stage`).  A family the module does not hold yet
is asked of ``provide`` (the model derives and loads it; the runtime never
derives).  A family outside ``allowed`` (a surface's ``families=``) raises
:class:`~goursat_sym.errors.KernelError` naming the family and the fix.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from ..errors import KernelError
from ..kernelspec import ALL_FAMILIES, FAMILIES, USED_BY
from ..progress import stage

__all__ = ["Kernels"]

#: Fewest points per thread worth a thread (below it the pool's start-up costs more than it saves).
_MIN_CHUNK = 2 ** 14


class _NoStage:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


_NO_STAGE = _NoStage()


@dataclass(frozen=True)
class Kernels:
    """Typed access to one generated module: arrays in, (n, n_out) arrays out.

    Attributes
    ----------
    module : module
        The loaded module; families loaded later are set on it as attributes.
    provide : callable, optional
        ``provide(family)`` makes ``module.<family>`` available (generating and
        loading it); None: the module holds every family it offers.
    allowed : tuple of str, optional
        The families a caller may use (None: every family the module offers).
    """

    module: ModuleType
    provide: Callable[[str], None] | None = None
    allowed: tuple[str, ...] | None = None

    def outputs(self, family: str) -> tuple[str, ...]:
        """The output columns of ``family`` (as the module was generated, or as specified if it was not)."""
        return tuple(getattr(self.module, "OUTPUTS", {}).get(family, FAMILIES[family].outputs))

    def column(self, family: str, output: str) -> int:
        """The column of ``output`` in the results of ``family``."""
        return self.outputs(family).index(output)

    @property
    def families(self) -> tuple[str, ...]:
        """The kernel families this module provides (generated now or on first use)."""
        if self.allowed is not None:
            return self.allowed
        if self.provide is not None:
            return ALL_FAMILIES
        held = getattr(self.module, "FAMILIES", ALL_FAMILIES)  # the file's, and any loaded onto it since
        return tuple(f for f in ALL_FAMILIES if f in held or getattr(self.module, f, None) is not None)

    def _driver(self, family: str, suffix: str = "") -> Any:
        """The driver ``family + suffix``, provided first if the module does not hold it yet."""
        fn = getattr(self.module, family + suffix, None)
        if fn is None and self.provide is not None:
            self.provide(family)
            fn = getattr(self.module, family + suffix, None)
        return fn

    def _first_call(self, fn: Any, family: str) -> Any:
        """A context for the call of ``fn``: a progress stage if Numba has not compiled or loaded it yet."""
        if getattr(fn, "signatures", True):
            return _NO_STAGE
        where = Path(getattr(self.module, "__file__", "") or "kernels").stem
        return stage(f"loading {family} kernels for {where} (Numba compiles them on first use)")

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
        driver = self._driver(family, "_grid")
        if driver is None:
            raise KernelError(
                f"kernel family {family!r}: expected a tensor-grid driver, got none (only the families in "
                "kernelspec.GRID_FAMILIES have one). Call the pointwise driver kernels(family, ...) instead."
            )
        uu = np.ascontiguousarray(u, dtype=np.float64)
        vv = np.ascontiguousarray(v, dtype=np.float64)
        out = np.empty((uu.size * vv.size, len(self.outputs(family))), dtype=np.float64)
        with self._first_call(driver, family):
            driver(np.ascontiguousarray(pid, dtype=np.int64), uu, vv, float(h),
                   np.ascontiguousarray(eps, dtype=np.float64), params, out)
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
        fn = self._driver(family)
        out = np.empty((n, len(self.outputs(family))), dtype=np.float64)
        if fam.axis != "v":
            assert pid is not None
            arrays.insert(0, np.ascontiguousarray(pid, dtype=np.int64).reshape(-1))
        chunks = max(1, min(int(threads), n // _MIN_CHUNK))
        with self._first_call(fn, family):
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

"""Typed access to a generated kernel module: arrays in, (n, n_outputs) arrays out.

Numba compiles each kernel family on its first call (``cache=True`` keeps
the machine code next to the module), so a caller that only asks for points
never compiles the curvature kernels; until then, small calls of a driver
that is not saved in the cache run its Python twin (:mod:`.interpreted`:
the same operations, no compilation to wait for).  A first call that takes over a second
(compiling, or loading a large cache) shows one line
(:func:`goursat_sym.progress.stage`).  A family the module does not hold yet
is asked of ``provide`` (the model derives and loads it; the runtime never
derives).  A family outside ``allowed`` (a surface's ``families=``) raises
:class:`~goursat_sym.errors.KernelError` naming the family and the fix.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from ..errors import KernelError
from ..kernelspec import (
    ALL_FAMILIES,
    CHAINED_FAMILIES,
    FAMILIES,
    GRADIENT_FAMILIES,
    STATUS_LIBM,
    STATUS_MAYBE_NONFINITE,
    USED_BY,
    family_outputs,
)
from ..progress import stage
from . import interpreted
from .blocks import BAD_PIECE
from .jet_chain import chained_grid, chained_rows

__all__ = ["Kernels"]

#: "No location tables": the drivers read pid and eps / tau.
_NO_LOCATOR = (np.empty(0, dtype=np.float64), np.empty(0, dtype=np.int64))

#: Fewest points for the vectorised driver of a vectorised family: below it the libm point-by-point driver runs
#: (it compiles in a third of the time, and on fewer points the SIMD loop would save under 0.3 ms), so a
#: first session of small calls never waits for the vectorised loops' compilation.
_VECTOR_MIN = 2**12

#: Fewest points per thread worth a thread (below it the pool's start-up costs more than it saves).
_MIN_CHUNK = 2**14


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
        ``provide(family, simd=False)`` makes the libm drivers of ``family`` (``simd``: its
        vectorised driver ``module.<family>``) available (generating and
        loading it); None: the module holds every family it offers.
    allowed : tuple of str, optional
        The families a caller may use (None: every family the module offers).
    shared : callable, optional
        ``shared()`` returns the loaded surface-independent jet kernels: the
        :data:`~goursat_sym.kernelspec.CHAINED_FAMILIES` the module does not hold are computed
        from them and the surface's jets (:mod:`.jet_chain`); None: those families raise
        :class:`~goursat_sym.errors.KernelError`.
    """

    module: ModuleType
    provide: Callable[..., None] | None = None
    allowed: tuple[str, ...] | None = None
    shared: Callable[[], ModuleType] | None = None

    def outputs(self, family: str) -> tuple[str, ...]:
        """The output columns of ``family`` (as the module was generated, or as specified if it was not).

        Sensitivity families in the parameters have one set of columns per
        parameter of the module (:func:`goursat_sym.kernelspec.family_outputs`).
        """
        held = getattr(self.module, "OUTPUTS", {}).get(family)
        return tuple(held) if held is not None else family_outputs(family, tuple(getattr(self.module, "PARAMS", ())))

    def column(self, family: str, output: str) -> int:
        """The column of ``output`` in the results of ``family``."""
        return self.outputs(family).index(output)

    @property
    def families(self) -> tuple[str, ...]:
        """The kernel families this module provides (generated now or on first use).

        A full model's: the gradient families (:data:`~goursat_sym.kernelspec.GRADIENT_FAMILIES`)
        are not listed, but are provided on first use as well where ``provide`` is set and
        ``allowed`` is None.
        """
        if self.allowed is not None:
            return self.allowed
        if self.provide is not None:
            return ALL_FAMILIES
        held = getattr(self.module, "FAMILIES", ALL_FAMILIES)  # the file's, and any loaded onto it since
        return tuple(f for f in FAMILIES if f in held or getattr(self.module, f, None) is not None)

    def _driver(self, family: str, suffix: str = "") -> Any:
        """The driver ``family + suffix``, provided first if the module does not hold it yet.

        A vectorised family's driver (``suffix=""``) is provided apart from its libm drivers: its
        SIMD loops are derived and compiled only for the first call large enough to run them.
        """
        fn = getattr(self.module, family + suffix, None)
        if fn is None and self.provide is not None:
            if suffix == "" and FAMILIES[family].vectorised:
                self.provide(family, simd=True)
            else:
                self.provide(family)
            fn = getattr(self.module, family + suffix, None)
        return fn

    def _check_pid(self, pid: np.ndarray) -> None:
        n_pieces = getattr(self.module, "N_PIECES", None)
        if n_pieces is not None and (pid.min() < 0 or pid.max() >= n_pieces):
            raise KernelError(
                f"pid: expected piece ids in [0, {n_pieces}), got {sorted(set(pid.tolist()))[:8]}. "
                "Compute them with piece_index(...)."
            )

    def driver(self, family: str, exact: bool = False) -> Any:
        """The compiled driver of ``family`` (``exact``: its libm point-by-point variant ``<family>_exact``).

        The drivers' contract is in :mod:`goursat_sym.codegen.pointwise`; most
        callers want :meth:`__call__` or :meth:`rows` instead.
        """
        self._require(family)
        return self._driver(family, "_exact" if exact else "")

    def _first_call(self, fn: Any, family: str, n: int | None = None) -> Any:
        """A context for the call of ``fn``: a progress stage if Numba has not compiled or loaded it yet.

        None when a call on ``n`` points will run the driver's interpreted twin (a stage's timer
        thread would cost more than the call: ~0.25 ms).
        """
        if getattr(fn, "overloads", True):  # a dispatcher's compiled signatures (``signatures`` copies them)
            return _NO_STAGE
        if n is not None and interpreted.BUDGET.allows(fn, interpreted.driver_work(fn, family, n)):
            return _NO_STAGE
        where = Path(getattr(self.module, "__file__", "") or "kernels").stem
        return stage(f"loading {family} kernels for {where} (Numba compiles them on first use)")

    def _require(self, family: str) -> None:
        available = self.families
        if family in available or (family in GRADIENT_FAMILIES and self.provide is not None and self.allowed is None):
            return
        if family not in FAMILIES:
            raise KernelError(f"kernel family: expected one of {list(FAMILIES)}, got {family!r}. Fix the family name.")
        path = getattr(self.module, "__file__", None) or self.module.__name__
        raise KernelError(
            f"kernel family {family!r} (needed by {USED_BY.get(family, family)}): expected it in the generated "
            f"module, got a module with only {list(available)} ({path}). Build the surface with "
            f"families=None (all families) or add {family!r} to families=...; in a scene, request an output "
            "that needs it."
        )

    def grid(
        self,
        family: str,
        params: np.ndarray,
        pid: np.ndarray,
        u: np.ndarray,
        v: np.ndarray,
        h: float,
        eps: np.ndarray,
        threads: int = 1,
    ) -> np.ndarray:
        """``family`` on the tensor grid u x v (u-only work once per u); shape (len(u) * len(v), n_outputs).

        Row ``i * len(v) + j`` is the node (u[i], v[j]).  The result is the
        transpose of a C-ordered (n_outputs, n) array: each output column is
        contiguous.  ``threads > 1`` gives each thread a range of u nodes
        (bit-identical to ``threads=1``).
        """
        self._require(family)
        _check_threads(threads)
        params = _frozen(params)
        if self._chains(family):
            uu, vv = (_flat(x, np.float64) for x in (u, v))
            pp = _flat(pid, np.int64)
            ee = _flat(eps, np.float64)
            if uu.size * vv.size == 0:
                return np.empty((len(self.outputs(family)), 0)).T
            self._check_pid(pp)
            n_params = len(getattr(self.module, "PARAMS", ()))
            return chained_grid(self.rows, self.module, self.shared, family, params, n_params, pp, uu, vv, h, ee).T
        driver = self._driver(family, "_grid")
        if driver is None:
            raise KernelError(
                f"kernel family {family!r}: expected a tensor-grid driver, got none (only the families in "
                "kernelspec.GRID_FAMILIES have one). Call the pointwise driver kernels(family, ...) instead."
            )
        uu = _flat(u, np.float64)
        vv = _flat(v, np.float64)
        pp = _flat(pid, np.int64)
        ee = _flat(eps, np.float64)
        out = np.empty((len(self.outputs(family)), uu.size * vv.size), dtype=np.float64)
        if out.size == 0:
            return out.T
        if self._grid_twin(driver, family, pp, uu, vv, float(h), ee, params, out):
            return out.T
        chunks = max(1, min(int(threads), (uu.size * vv.size) // _MIN_CHUNK, uu.size))
        status = []
        with self._first_call(driver, family):
            _run_ranges(
                lambda lo, hi: status.append(int(driver(pp, uu, vv, float(h), ee, params, out, lo, hi))),
                uu.size,
                chunks,
            )
        if any(st & STATUS_LIBM for st in status):  # a sin/cos argument beyond vecmath.XMAX: the libm kernels
            ui, vj = np.repeat(np.arange(uu.size), vv.size), np.tile(np.arange(vv.size), uu.size)
            self._driver(family, "_exact")(
                pp[ui], uu[ui], vv[vj], np.array([float(h)]), ee[ui], params, out, 0, out.shape[1], *_NO_LOCATOR
            )
        return out.T

    def _grid_twin(
        self,
        driver: Any,
        family: str,
        pid: np.ndarray,
        u: np.ndarray,
        v: np.ndarray,
        h: float,
        eps: np.ndarray,
        params: np.ndarray,
        out: np.ndarray,
    ) -> bool:
        """Whether the grid driver's array twin filled ``out`` (while it is cold: :func:`.interpreted.run_arrays`)."""
        twin: Any = getattr(self.module, family + "_grid_np", None)
        o = out.reshape(out.shape[0], u.size, v.size)  # a view: ``out`` is a new C-ordered array

        def block(lo: int, hi: int) -> None:
            twin(pid[lo:hi], u[lo:hi], v, h, eps[lo:hi], params, o[:, lo:hi])

        ops = interpreted.family_ops(driver, family + "_grid")
        return interpreted.run_arrays(driver, ops, u.size, v.size, block if twin else None, lambda: out)

    def __call__(self, family: str, params: np.ndarray, *args: Any, pid: Any = None, threads: int = 1) -> np.ndarray:
        """Run the driver of ``family`` on n points; returns shape (n, n_outputs).

        Every argument (and ``pid``) is an array of length n or a scalar
        (length 1: the same value at every point, no array is made).  The
        result is the transpose of the C-ordered (n_outputs, n) array of
        :meth:`rows`, so each output column is contiguous.  ``threads > 1``
        splits the points into that many ranges run on a thread pool (the
        drivers are compiled ``nogil=True``); the result is bit-identical to
        ``threads=1``.  Below 2 ** 14 points per thread the pool's start-up
        costs more than it saves, so fewer threads are used.
        """
        return self.rows(family, params, *args, pid=pid, threads=threads)[0].T

    def at_point(
        self, family: str, params: np.ndarray, *args: float, pid: int | None = None
    ) -> Callable[[float], np.ndarray]:
        """``f(x)``: the outputs of ``family`` at one point whose first argument is ``x``, shape (n_outputs,).

        For scalar root finders, which call it about 10 times per root and 10^5 times in a family's
        sweep: the arguments are checked and the arrays made once, and each call runs the libm driver
        on them, about 1.5 us against about 13 us through :meth:`rows` (the same values, bit for bit).
        ``args`` are the family's other arguments (fixed scalars), ``pid`` the piece (families along
        u).  One caller at a time: ``f`` reuses its arrays.  Values are returned as the driver writes
        them, non-finite ones included (:meth:`rows` reports those): a root finder's caller checks
        what it needs.

        Examples
        --------
        >>> import goursat_sym as gs
        >>> cs = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94).surface.compiled
        >>> w = cs.kernels.at_point("profile", cs.param_values, pid=0)
        >>> bool(w(0.3)[cs.kernels.column("profile", "w")] == cs.kernels("profile", cs.param_values, 0.3, pid=0)[0, 4])
        True
        """
        self._require(family)
        fam = FAMILIES[family]
        if self._chains(family):
            raise KernelError(
                f"at_point({family!r}): expected a family the module holds, got one computed by the chain rule. "
                "Use rows(...) for it."
            )
        if len(args) != len(fam.args) - 1:
            raise KernelError(
                f"at_point({family!r}): expected values of {list(fam.args[1:])} after the point's "
                f"{fam.args[0]!r}, got {len(args)} value(s). Pass them as scalars: at_point(family, params, ...)."
            )
        p = _frozen(params)
        fn = self._driver(family, "_exact" if fam.vectorised else "")
        x = np.zeros(1)
        arrays: list[np.ndarray] = [x, *(np.full(1, a, dtype=np.float64) for a in args)]
        loc: tuple[np.ndarray, ...] = ()
        if fam.axis != "v":
            if pid is None:
                raise KernelError(f"pid: expected a piece id for family {family!r}, got None. Pass pid=...")
            pids = np.full(1, pid, dtype=np.int64)
            self._check_pid(pids)
            arrays.insert(0, pids)
            loc = _NO_LOCATOR
        out = np.empty((len(self.outputs(family)), 1), dtype=np.float64)
        call = (*arrays, p, out, 0, 1, *loc)
        compiled = bool(getattr(fn, "overloads", True)) or not interpreted.enabled()

        def f(value: float) -> np.ndarray:
            nonlocal compiled
            x[0] = value
            if compiled:
                fn(*call)
            else:  # the driver's first evaluations by the interpreter, until they add up to a compilation
                interpreted.run(fn, family, 1, call, out, 0, 1)
                compiled = bool(fn.overloads)  # compiled (or loaded) once the budget is spent
            return out[:, 0].copy()

        return f

    def rows(
        self,
        family: str,
        params: np.ndarray,
        *args: Any,
        pid: Any = None,
        threads: int = 1,
        locator: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, bool]:
        """``(rows, nonfinite)``: the outputs as rows, shape (n_outputs, n), and whether any is not finite.

        ``nonfinite`` is exact: the ranges whose driver reports
        :data:`~goursat_sym.kernelspec.STATUS_MAYBE_NONFINITE` without screening its outputs (the
        point-by-point drivers) are screened here, so a caller takes its non-finite path only when needed.

        ``locator`` = (loc_f, loc_i), the tables of
        :func:`goursat_sym.runtime.blocks.locate_block`: the driver computes
        the piece ids and panel signs itself, block by block (a vectorised
        driver) or point by point (a libm driver,
        :func:`~goursat_sym.runtime.blocks.locate_point`); ``pid`` and the
        eps / tau argument are then not read: pass scalars.  A range whose
        sin/cos arguments exceed what the vectorised sin/cos covers
        (:data:`goursat_sym.runtime.vecmath.XMAX`, or not finite) is rerun
        with libm (``<family>_exact``); fewer than 4096 points run the libm
        driver directly (:data:`_VECTOR_MIN`: the results agree to ~1e-15
        relative, not bit for bit).
        """
        self._require(family)
        _check_threads(threads)
        params = _frozen(params)
        fam = FAMILIES[family]
        arrays: list[np.ndarray] = [_flat(a, np.float64) for a in args]
        if fam.axis != "v":
            if pid is None:
                raise KernelError(f"pid: expected piece ids for family {family!r}, got None. Pass pid=...")
            arrays.insert(0, _flat(pid, np.int64))
        n = _common_length(arrays, family)
        if self._chains(family):
            return self._chained(family, params, arrays, n, locator)
        small = fam.vectorised and n < _VECTOR_MIN
        fn = self._driver(family, "_exact" if small else "")
        if fam.axis != "v" and (small or not fam.vectorised) and arrays[0].size:
            self._check_pid(arrays[0])  # the vectorised drivers check them themselves
        out = np.empty((len(self.outputs(family)), n), dtype=np.float64)
        if n == 0:
            return out, False
        chunks = max(1, min(int(threads), n // _MIN_CHUNK))
        nonfinite: list[bool] = []
        loc = () if fam.axis == "v" else (locator if locator is not None else _NO_LOCATOR)

        def run(lo: int, hi: int) -> None:
            try:
                st = int(interpreted.run(fn, family, hi - lo, (*arrays, params, out, lo, hi, *loc), out, lo, hi))
            except IndexError as exc:
                if BAD_PIECE not in str(exc):
                    raise  # not the drivers' piece-id check (blocks.block_piece): a real error, unchanged
                raise KernelError(
                    f"pid: expected piece ids in [0, {getattr(self.module, 'N_PIECES', '?')}), got "
                    f"{sorted(set(np.unique(arrays[0]).tolist()))[:8]}. Compute them with piece_index(...)."
                ) from None
            if st & STATUS_LIBM:
                st = int(self._driver(family, "_exact")(*arrays, params, out, lo, hi, *loc))
            nonfinite.append(bool(st & STATUS_MAYBE_NONFINITE) and not np.isfinite(out[:, lo:hi]).all())

        with self._first_call(fn, family, n if chunks == 1 else None):
            _run_ranges(run, n, chunks)
        return out, any(nonfinite)

    def _chains(self, family: str) -> bool:
        """Whether ``family`` is computed by the chain rule (a chained family the module does not hold)."""
        return family in CHAINED_FAMILIES and getattr(self.module, family, None) is None

    def _chained(
        self, family: str, params: np.ndarray, arrays: list[np.ndarray], n: int, locator: Any
    ) -> tuple[np.ndarray, bool]:
        """:meth:`rows` of a chained family (:mod:`.jet_chain`): the arrays broadcast to n points."""
        if locator is not None:
            raise KernelError(
                f"kernel family {family!r}: expected piece ids and signs (pid, eps), got a locator; the chained "
                "families read the jets point by point. Pass pid= and eps instead."
            )
        if n == 0:
            return np.empty((len(self.outputs(family)), 0)), False
        full = [np.broadcast_to(a, (n,)) if a.shape[0] == 1 else a for a in arrays]
        fam = FAMILIES[family]
        pid = None
        if fam.axis != "v":
            pid = np.ascontiguousarray(full.pop(0))
            self._check_pid(pid)
        named = {name: np.ascontiguousarray(a) for name, a in zip(fam.args, full)}
        n_params = len(getattr(self.module, "PARAMS", ()))
        return chained_rows(self.rows, self.module, self.shared, family, params, n_params, named, pid)


def _flat(a: Any, dtype: type) -> np.ndarray:
    """``a`` as a writable contiguous 1-D array of ``dtype``: one Numba signature per driver.

    A read-only array (a cached node table) is a type of its own to Numba, whose first call with
    it would compile the driver again (seconds); copying it costs microseconds.
    """
    out: np.ndarray = np.ascontiguousarray(a, dtype=dtype).reshape(-1)
    return out if out.flags.writeable else out.copy()


def _frozen(params: np.ndarray) -> np.ndarray:
    """The parameter values as a read-only float64 array (how a compiled surface holds them: one signature)."""
    p = np.ascontiguousarray(params, dtype=np.float64)
    if p.flags.writeable:
        p = p.view()
        p.setflags(write=False)
    return p


def _check_threads(threads: Any) -> None:
    if not isinstance(threads, (int, np.integer)) or isinstance(threads, bool) or threads < 1:
        raise KernelError(
            f"threads: expected a positive integer, got {threads!r}. Pass threads=1 (default) "
            f"or up to os.cpu_count() = {os.cpu_count()}."
        )


def _common_length(arrays: list[np.ndarray], family: str) -> int:
    """The number of points: the length of the arrays that are not scalars (all equal)."""
    sizes = {a.shape[0] for a in arrays if a.shape[0] != 1}
    if len(sizes) > 1:
        raise KernelError(
            f"{family} arguments: expected arrays of one length (or scalars), got lengths "
            f"{[a.shape[0] for a in arrays]}. Broadcast them first."
        )
    if sizes:
        return sizes.pop()
    return 0 if any(a.shape[0] == 0 for a in arrays) else 1


_POOL: list[ThreadPoolExecutor] = []
_POOL_LOCK = threading.Lock()


def _pool() -> ThreadPoolExecutor:
    """The process's kernel thread pool, started on first use and kept (a new pool per call cost ~0.2 ms)."""
    with _POOL_LOCK:
        if not _POOL:
            _POOL.append(ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2), thread_name_prefix="goursat"))
        return _POOL[0]


def _run_ranges(fn: Callable[[int, int], Any], n: int, chunks: int) -> None:
    """``fn(lo, hi)`` over ``chunks`` contiguous ranges covering 0..n-1, on threads when chunks > 1.

    The last range runs on the calling thread, the others on the kept pool.
    """
    if chunks == 1:
        fn(0, n)
        return
    edges = np.linspace(0, n, chunks + 1).astype(np.int64)
    pool = _pool()
    jobs = [pool.submit(fn, int(lo), int(hi)) for lo, hi in zip(edges[:-2], edges[1:-1])]
    fn(int(edges[-2]), int(edges[-1]))
    for job in jobs:
        job.result()

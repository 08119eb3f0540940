"""Drivers run without Numba: a first small call by the interpreter, a first grid by NumPy, no compile to wait for.

A generated driver is plain Python (``math`` calls, arithmetic, array indexing and loops) that
Numba compiles on its first call in a process whose kernel cache does not hold it yet: 0.2-1.5 s
per driver.  The same source run by the interpreter costs 40-75 ns per operation, so a call on a
few points (the README's ``curvatures(1.5, 0.3, 0.5)``, a root finder's evaluations, the input
scan of a pointwise call) is answered in well under a millisecond by the driver's *twin*: its
Python function, with every Numba function it calls replaced by that function's own twin
(:func:`twin`).  A driver is interpreted only while

* it is neither compiled in this process nor saved in Numba's cache (loading saved machine code
  takes milliseconds: a warm process runs compiled code, as before),
* the call is small (:data:`CALL_OPS`), and
* the driver's interpreted work stays under :data:`BUDGET_OPS`, a fraction of a compilation,
  counted over the processes of the kernel cache (a tally beside Numba's index); then it
  compiles, and later calls, and later processes, run compiled.

The work is counted in operations (points x the family's ``OPS``, the kernels' SymPy operation
counts, + :data:`POINT_OPS`), not timed, so which calls are interpreted does not depend on the
machine's load.

The twin runs the compiled driver's operations in the same order on IEEE doubles: the printed
kernels have no integer powers (products instead), Numba compiles them without ``fastmath``,
and ``math.sin``, ``math.exp`` and ``math.sqrt`` are the C library's and the CPU's in both.  The
results agree to the last bit where both call the same C library (tests compare them).  Where
the two would differ, the twin's result is not used: Python raises on a division by zero, the
square root of a negative number or an overflowing ``exp`` where the compiled code gives inf or
NaN, so an arithmetic error, or a non-finite value written by a driver, reruns the range
compiled (:func:`run`), and the compiled driver's own screening reports it as before.

The energies' grid drivers are called on tens of thousands of nodes, too many for the
interpreter; they have *array twins* instead (``<driver>_np``, printed beside the driver by
:mod:`goursat_sym.codegen.arrays`): the same statements on NumPy arrays, u nodes along axis 0
and v nodes along axis 1, about 1 ns per operation and node against 0.3-2.5 s of compilation
per driver.  The C library's functions are called elementwise
(:mod:`.libm_arrays`) and the vectorised sin/cos is ported operation for operation
(:func:`.vecmath.sincos_arrays`), so an array twin writes the compiled driver's bits
(tests/test_array_twins.py).  :func:`run_arrays` runs one while its driver is cold and its work
(operations x nodes, :data:`ARRAY_CALL_NODES` per block included) fits
:data:`ARRAY_BUDGET_OPS`; a non-finite value or an arithmetic error reruns the call compiled.

``GOURSAT_SYM_INTERPRET=0`` turns the twins off: every call compiled, as before them (for
benchmarks of the compiled code and tests about compilation); :func:`compiled_calls` does the
same for the calls of one thread (a sweep's warm-up, whose drivers its workers will load).  Numba's own
``NUMBA_DISABLE_JIT`` cannot choose per call: it makes the whole process interpreted, at import.
A twin's module globals are copied when it is made: the generated modules and the runtime's
helpers never rebind theirs.
"""

from __future__ import annotations

import atexit
import contextlib
import contextvars
import os
import threading
import types
import weakref
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from numba.core.dispatcher import Dispatcher

from .jitcache import has_saved, read_tally, tally_path, write_tally

__all__ = [
    "CALL_OPS",
    "BUDGET_OPS",
    "POINT_OPS",
    "BUDGET",
    "Budget",
    "enabled",
    "family_ops",
    "driver_work",
    "twin",
    "call",
    "run",
    "ARRAY_BUDGET_OPS",
    "ARRAY_BLOCK",
    "ARRAY_CALL_NODES",
    "ARRAY_BUDGET",
    "compiled_calls",
    "run_arrays",
]

#: Most work one call may interpret, in operations: about 10 ms of the interpreter.
CALL_OPS = 200_000

#: Most work one driver interprets before it compiles (and saves its machine code), over the
#: processes of one kernel cache (:class:`Budget`): about 25 ms of the interpreter, a few times
#: what loading saved machine code costs.  The README's statements and a new surface's first
#: energy and gradient interpret at most 0.15 million operations of any driver; the process that
#: would pass the budget compiles, so that the processes after it load (a script run again).
BUDGET_OPS = 500_000

#: A driver's own work per point (its loop, indexing and stores), in operations of a kernel.
POINT_OPS = 12

_LOCK = threading.RLock()  # twins are made recursively (a driver's, then its callees')
_TWINS: weakref.WeakKeyDictionary[Any, Callable[..., Any]] = weakref.WeakKeyDictionary()
_GLOBALS: dict[int, tuple[dict[str, Any], dict[str, Any]]] = {}


_COMPILED: contextvars.ContextVar[bool] = contextvars.ContextVar("goursat_sym_compiled_calls", default=False)


def enabled() -> bool:
    """Whether first calls may run twins (``GOURSAT_SYM_INTERPRET`` is not ``0``, not in :func:`compiled_calls`)."""
    return not _COMPILED.get() and os.environ.get("GOURSAT_SYM_INTERPRET", "1").strip() != "0"


@contextlib.contextmanager
def compiled_calls() -> Iterator[None]:
    """A context (this thread) in which every call runs compiled: for warming kernels that many calls will use.

    A sweep warms a family before its workers load it (``goursat_sym.app.sweep.warm``): the
    drivers it calls are compiled and saved, so the workers load machine code instead of each
    running twins.

    >>> with compiled_calls():
    ...     enabled()
    False
    """
    token = _COMPILED.set(True)
    try:
        yield
    finally:
        _COMPILED.reset(token)


def _twin_globals(module_globals: dict[str, Any]) -> dict[str, Any]:
    """A copy of a module's globals with every Numba dispatcher replaced by its twin (one copy per module)."""
    held = _GLOBALS.get(id(module_globals))
    if held is not None and held[0] is module_globals:
        return held[1]
    copy = dict(module_globals)
    _GLOBALS[id(module_globals)] = (module_globals, copy)  # first: functions of one module calling each other
    for name, value in module_globals.items():
        if isinstance(value, Dispatcher):
            copy[name] = twin(value)
    return copy


def twin(dispatcher: Any) -> Callable[..., Any]:
    """The Python function of a Numba dispatcher, calling the twins of the dispatchers it calls.

    Parameters
    ----------
    dispatcher : numba dispatcher
        A ``numba.njit`` function: a generated driver or kernel, or a runtime helper.

    Returns
    -------
    callable
        The same code as a plain function, run by the interpreter (made once per dispatcher).

    Examples
    --------
    >>> import numpy as np
    >>> from goursat_sym.runtime.locate import _scan
    >>> u, v, h = np.array([0.5, 1.5]), np.array([0.1]), np.array([0.0])
    >>> int(twin(_scan)(u, v, h, 0.0, 2.0, -1.0, 1.0, 1e-12, 1e-12, 1.0))   # bit 4: some h == 0
    4
    """
    with _LOCK:
        found = _TWINS.get(dispatcher)
        if found is not None:
            return found
        py = dispatcher.py_func
        names = _twin_globals(py.__globals__)
        fn = types.FunctionType(py.__code__, names, py.__name__, py.__defaults__, py.__closure__)
        fn.__kwdefaults__ = py.__kwdefaults__
        fn.__qualname__ = py.__qualname__
        fn.__doc__ = py.__doc__
        _TWINS[dispatcher] = fn
        return fn


class Budget:
    """The work each driver's twins have done, in this process and in earlier ones (operations).

    ``limits()`` gives (most work of one call or None, most work per driver), read at each
    decision (the module's constants).  With ``tally`` (a name), the work is also counted across
    processes: each process adds its work to a file beside the driver's Numba index when it exits
    (:func:`.jitcache.write_tally`), and a driver's budget is what earlier processes have not
    spent.  So a driver that many processes use compiles once, in the process that spends the
    rest of the budget, and every process after it loads the machine code; one used rarely is
    never compiled.
    """

    def __init__(
        self, limits: Callable[[], tuple[int | None, int]] = lambda: (CALL_OPS, BUDGET_OPS), tally: str | None = None
    ) -> None:
        self._limits = limits
        self._tally = tally
        self._spent: weakref.WeakKeyDictionary[Any, int] = weakref.WeakKeyDictionary()
        self._before: weakref.WeakKeyDictionary[Any, int] = weakref.WeakKeyDictionary()
        self._cold: weakref.WeakKeyDictionary[Any, bool] = weakref.WeakKeyDictionary()
        self._lock = threading.Lock()
        if tally is not None:
            atexit.register(self.save)

    def save(self) -> None:
        """Write each driver's work (earlier processes' and this one's) to its tally (at exit; idempotent)."""
        if self._tally is None:
            return
        with self._lock:
            items = [(d, spent, self._before.get(d, 0)) for d, spent in self._spent.items() if spent]
        for dispatcher, spent, before in items:
            write_tally(tally_path(dispatcher, self._tally), before + spent)

    def take(self, dispatcher: Any, work: int) -> bool:
        """Whether ``work`` more operations of ``dispatcher`` may be interpreted (they are counted if so).

        No for anything but a Numba dispatcher, one compiled or loaded in this process, one saved in
        Numba's cache when first asked about, a call over :data:`CALL_OPS`, or when the driver's
        interpreted work would pass :data:`BUDGET_OPS`.
        """
        return self._decide(dispatcher, work, count=True)

    def allows(self, dispatcher: Any, work: int) -> bool:
        """What :meth:`take` would answer, without counting the work."""
        return self._decide(dispatcher, work, count=False)

    def _decide(self, dispatcher: Any, work: int, count: bool) -> bool:
        if not isinstance(dispatcher, Dispatcher) or dispatcher.overloads or not enabled():
            return False  # first: a warm call decides on one attribute
        per_call, per_driver = self._limits()
        if per_call is not None and work > per_call:
            return False
        with self._lock:
            cold = self._cold.get(dispatcher)
            if cold is None:
                cold = self._cold[dispatcher] = not has_saved(dispatcher)
                if cold and self._tally is not None:
                    self._before[dispatcher] = read_tally(tally_path(dispatcher, self._tally))
            spent = self._spent.get(dispatcher, 0) + self._before.get(dispatcher, 0)
            if not cold or spent + work > per_driver:
                return False
            if count:
                self._spent[dispatcher] = self._spent.get(dispatcher, 0) + work
            return True

    def spent(self, dispatcher: Any) -> int:
        """The operations of ``dispatcher``'s twins so far in this process."""
        with self._lock:
            return self._spent.get(dispatcher, 0)


#: The budget of the drivers' twins (counted across processes: ``<index>.twins``).
BUDGET = Budget(tally="twins")

#: Most work (operations x grid nodes, :data:`ARRAY_CALL_NODES` included) the array twins of one
#: grid driver evaluate before it compiles, over the processes of one kernel cache: about 0.6 s
#: of NumPy, a fraction of the driver's compilation (0.3-2.5 s).  A new surface's first gradient
#: is about 0.3 billion of its largest driver (the shared ``bending_dp_grid``).
ARRAY_BUDGET_OPS = 1_000_000_000

#: The grid nodes of one call of an array twin (its temporaries stay in the CPU's caches).
ARRAY_BLOCK = 8192

#: What one NumPy operation costs beyond its nodes, in nodes (about 1 us against 0.5 ns per node):
#: a call's work is ops x (its nodes + this per block), so the budget is about time, small grids included.
ARRAY_CALL_NODES = 2000

#: The budget of the array twins (counted across processes: ``<index>.arrays``).
ARRAY_BUDGET = Budget(lambda: (None, ARRAY_BUDGET_OPS), tally="arrays")


def family_ops(dispatcher: Any, family: str) -> int:
    """The most operations per point of ``family`` in the driver's module (its ``OPS``), 1000 if it has none."""
    table = getattr(getattr(dispatcher, "py_func", None), "__globals__", {}).get("OPS", {})
    counts = table.get(family)
    return int(max(counts)) if counts else 1000


def driver_work(dispatcher: Any, family: str, n: int) -> int:
    """The operations of a driver's call on n points: n x (the family's ``OPS`` + :data:`POINT_OPS`)."""
    return n * (family_ops(dispatcher, family) + POINT_OPS)


def _attempt(twin_call: Callable[[], Any], written: Callable[[], np.ndarray] | None) -> tuple[bool, Any]:
    """(whether the twin's result stands, its return value): not after an arithmetic error or, with
    ``written``, a non-finite value written (the compiled function then computes the call)."""
    try:
        with np.errstate(all="ignore"):
            value = twin_call()
            return written is None or bool(np.isfinite(written()).all()), value
    except (ArithmeticError, ValueError):
        return False, None


def call(dispatcher: Any, work: int, *args: Any) -> Any:
    """``dispatcher(*args)``, by its twin while ``work`` fits the budget (:class:`Budget`).

    For the runtime's helpers that return flags or indices and write no array: an arithmetic
    error of the twin runs the compiled function instead.
    """
    if BUDGET.take(dispatcher, work):
        ok, value = _attempt(lambda: twin(dispatcher)(*args), None)
        if ok:
            return value
    return dispatcher(*args)


def run(dispatcher: Any, family: str, n: int, args: tuple[Any, ...], out: np.ndarray, lo: int, hi: int) -> Any:
    """A driver's ``dispatcher(*args)`` on n points, by its twin while the work fits the budget.

    ``out`` is the (n_outputs, N) array the driver writes in columns ``lo:hi``.  The compiled
    driver reruns the range when the twin raises an arithmetic error or writes a non-finite
    value (so non-finite results are always the compiled driver's).  Returns the driver's status.
    """
    if BUDGET.take(dispatcher, driver_work(dispatcher, family, n)):
        ok, status = _attempt(lambda: twin(dispatcher)(*args), lambda: out[:, lo:hi])
        if ok:
            return status
    return dispatcher(*args)


def run_arrays(
    dispatcher: Any,
    ops: int,
    n_rows: int,
    nv: int,
    block: Callable[[int, int], Any] | None,
    written: Callable[[], np.ndarray],
) -> bool:
    """Whether a grid driver's array twin computed the call (else the caller runs ``dispatcher``).

    ``block(lo, hi)`` runs the twin on the u nodes lo..hi-1 of the call (``n_rows`` of them,
    ``nv`` v nodes each; ``ops`` operations per node), in blocks of about :data:`ARRAY_BLOCK`
    nodes; ``written()`` is what it wrote.  The twin runs while the driver is cold and its
    work fits :data:`ARRAY_BUDGET` (:class:`Budget`), under ``np.errstate(all="ignore")``; an
    arithmetic error or a non-finite value written returns False (the compiled driver then
    computes the call and reports its non-finite values as it does).

    Examples
    --------
    >>> import numba
    >>> import numpy as np
    >>> fill = numba.njit(lambda out: out.fill(1.0))   # a driver not compiled yet
    >>> out = np.zeros((1, 6))
    >>> def block(lo, hi):
    ...     out[0, lo * 3 : hi * 3] = 1.0
    >>> run_arrays(fill, 1, 2, 3, block, lambda: out), float(out.sum()), fill.signatures
    (True, 6.0, [])
    """
    if block is None:
        return False
    step = max(1, ARRAY_BLOCK // max(nv, 1))
    if not ARRAY_BUDGET.take(dispatcher, ops * (n_rows * nv + ARRAY_CALL_NODES * -(-n_rows // step))):
        return False

    def blocks() -> None:
        for lo in range(0, n_rows, step):
            block(lo, min(n_rows, lo + step))

    return _attempt(blocks, written)[0]

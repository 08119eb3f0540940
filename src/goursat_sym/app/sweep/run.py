"""The public :func:`sweep`: check the request, pick where it runs, and assemble the table in grid order."""

from __future__ import annotations

import math
import numbers
import os
import pickle
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from typing import Any

from ...errors import SweepError
from ...warn import warn
from .executors import (
    PointResult,
    error_text,
    plan_tasks,
    progress_bar,
    run_local_processes,
    run_on_dask,
    run_on_executor,
    run_serial,
)
from .grid import describe_point, grid_points
from .quantities import QUANTITIES, check_quantity, quantity_name, quantity_needs_h
from .table import Table

__all__ = ["sweep"]


def sweep(
    quantity: str | Callable[..., Any],
    grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]],
    client: Any = None,
    workers: int | None = None,
    progress: bool | None = None,
    chunk: int | None = None,
    *,
    rtol: float = 1e-8,
    executor: Executor | None = None,
) -> Table:
    """Evaluate ``quantity`` at every point of ``grid`` over the banana family; a :class:`Table` in grid order.

    Parameters
    ----------
    quantity : str or callable
        ``"opening"`` (Delta S / Vol^(2/3), column ``dS_bar``), ``"lambda"``,
        ``"bending"`` (``E_b``), ``"fold"`` (``E_fold``), ``"total"`` (``W``),
        ``"volume"``, ``"saddle"`` (``k_meridional``, ``k_longitudinal`` at
        (u, v) = (0, 0)) -- the registry :data:`QUANTITIES`; or a picklable
        callable ``f(shell, h)`` returning a float (column ``value``) or a dict
        of floats (one column per key, the same keys at every point).  With
        worker processes it must be defined at module top level (a Dask client
        also ships lambdas, by cloudpickle).
    grid : mapping or list of dicts
        name -> 1-D sequence (cartesian product in the mapping's order, the
        last name fastest) or a list of rows {name: value}.  Names: R1, b, d
        (required), alpha1, alpha2, c, v0, fold (defaults :data:`DEFAULTS`),
        and ``h`` or ``h_frac`` (h = h_frac * h_max of each shell; not needed
        for ``"volume"``).
    client : dask.distributed.Client, optional
        Submit the chunks to this client (``client.map`` / ``client.gather``);
        ``workers`` is then ignored.
    workers : int, optional
        Local worker processes ("spawn"), default ``os.cpu_count()``; 1
        evaluates in this process.  The processes form one pool that outlives
        the call: later sweeps with the same count reuse it (no start-up), a
        different count replaces it, and it is shut down at interpreter exit
        (or by :func:`~goursat_sym.app.sweep.close_pool`).  Each worker loads
        the banana kernels once when it starts.
    progress : bool, optional
        A tqdm bar over chunks; default: only when stderr is a terminal.
    chunk : int, optional
        Points per task (default: about four tasks per worker).  A task builds
        each of its shells once and evaluates all of its h values.
    rtol : float, keyword only
        Relative tolerance of the energy integrals (``"bending"``, ``"fold"``,
        ``"total"``).
    executor : concurrent.futures.Executor, keyword only
        Run the chunks on this executor instead (``submit``; e.g. your own
        ``ProcessPoolExecutor`` or a ``ThreadPoolExecutor``); not with
        ``client`` or ``workers`` (it decides how many workers run; chunks are
        sized for its ``max_workers``).  It is not shut down.  Threads of one
        process evaluate one chunk at a time (warning filters are process-wide),
        so a ``ThreadPoolExecutor`` gives the same table and warnings as the
        serial path but no speed-up: use processes for that.

    Raises
    ------
    SweepError
        Unknown quantity or parameter name, empty grid, invalid value (the
        message names the parameter and the fix), ``executor`` given with
        ``client`` or ``workers``, or a point whose evaluation
        failed (``point`` holds its parameters; the first failing point in
        grid order is reported, ``failures`` lists all).
    """
    check_quantity(quantity)
    names, points = grid_points(grid, quantity_needs_h(quantity), quantity_name(quantity))
    _check_options(rtol, workers, chunk)
    _check_executor(executor, client, workers)
    n_workers = _worker_count(client, workers, executor)
    if chunk is None:
        chunk = max(1, math.ceil(len(points) / (4 * n_workers)))
    tasks = plan_tasks(points, int(chunk))
    local = executor is None and client is None and n_workers > 1 and len(tasks) > 1
    if (local or isinstance(executor, ProcessPoolExecutor)) and callable(quantity):
        try:
            pickle.dumps(quantity)
        except Exception as e:
            raise SweepError(f"sweep quantity: expected a picklable callable for worker processes, got "
                             f"{quantity_name(quantity)!r} ({error_text(e)}). Define it at module top level, "
                             "or run it in this process (workers=1, no executor).") from None

    bar = progress_bar(len(tasks), progress)
    try:
        if client is not None:
            results = run_on_dask(quantity, rtol, tasks, points, bar, client)
        elif executor is not None:
            results = run_on_executor(quantity, rtol, tasks, points, bar, executor)
        elif local:
            results = run_local_processes(quantity, rtol, tasks, points, bar, n_workers)
        else:
            results = run_serial(quantity, rtol, tasks, bar)
    finally:
        if bar is not None:
            bar.close()

    return _assemble_table(quantity, names, points, results)


def _check_options(rtol: Any, workers: Any, chunk: Any) -> None:
    """SweepError for an rtol outside [1e-14, 1e-1], or a ``workers`` or ``chunk`` that is not an integer >= 1."""
    if not (isinstance(rtol, numbers.Real) and not isinstance(rtol, bool) and 1e-14 <= float(rtol) <= 1e-1):
        raise SweepError(f"sweep rtol: expected a number in [1e-14, 1e-1], got {rtol!r}. Give e.g. rtol=1e-8.")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1):
        raise SweepError(f"sweep workers: expected an integer >= 1, got {workers!r}. Give workers=1 to run in-process.")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, numbers.Integral) or chunk < 1):
        raise SweepError(f"sweep chunk: expected an integer >= 1 (points per task), got {chunk!r}. Give e.g. chunk=8.")


def _check_executor(executor: Any, client: Any, workers: Any) -> None:
    """SweepError for an ``executor`` that is not a concurrent.futures.Executor, or given with ``client``/``workers``."""
    if executor is None:
        return
    if not isinstance(executor, Executor):
        hint = ("Pass a dask Client as client=." if hasattr(executor, "scheduler_info")
                else "Pass e.g. concurrent.futures.ProcessPoolExecutor(2).")
        raise SweepError(f"sweep executor: expected a concurrent.futures.Executor, got {type(executor).__name__}. "
                         f"{hint}")
    if client is not None:
        raise SweepError("sweep: expected one of client= (Dask) or executor=, got both. Pass only one of them.")
    if workers is not None:
        raise SweepError(f"sweep: expected workers= (local processes) or executor=, got both (workers={workers!r}). "
                         "The executor decides how many workers run: remove workers=, or size the executor "
                         "(max_workers).")


def _worker_count(client: Any, workers: int | None, executor: Executor | None = None) -> int:
    """The workers the chunks are sized for: the Dask cluster's, the executor's, ``workers``, or the CPU count."""
    if executor is not None:
        n = getattr(executor, "_max_workers", None)  # ProcessPoolExecutor, ThreadPoolExecutor; only sizes chunks
        return n if isinstance(n, int) and n >= 1 else (os.cpu_count() or 1)
    if client is not None:
        try:
            return max(1, len(client.scheduler_info().get("workers", {})))
        except Exception:  # only used to size chunks
            return 1
    return int(workers) if workers is not None else (os.cpu_count() or 1)


def _assemble_table(quantity: str | Callable[..., Any], names: tuple[str, ...], points: list[dict[str, Any]],
                    results: list[list[PointResult]]) -> Table:
    """The table in grid order; re-emits each point's warnings, and raises SweepError for failed points."""
    per: list[PointResult] = [None] * len(points)  # type: ignore[list-item]
    for res in results:
        for rec in res:
            per[rec[0]] = rec
    failures = []
    for i, (_, h, h_max, _val, err, ws) in enumerate(per):
        where = describe_point(points[i]) + (f", h={h!r}" if h is not None and "h" not in points[i] else "")
        for cat, msg in ws:
            warn(f"sweep point ({where}): {msg}", cat if isinstance(cat, type) else RuntimeWarning)
        if err is not None:
            extra = f", h_max={h_max!r}" if h_max is not None else ""
            failures.append((i, dict(points[i]), f"({where}{extra}): {err}"))
    if failures:
        i, p, text = failures[0]
        more = f" ({len(failures) - 1} more failing point(s) in SweepError.failures)" if len(failures) > 1 else ""
        raise SweepError(f"sweep {quantity_name(quantity)!r}: point {i} failed {text}{more}. "
                         "Fix or drop this point (h_frac in [0, 1] keeps h inside [0, h_max]).",
                         point=p, cause=text, failures=tuple(failures))

    parameter_columns = tuple(names) + (("h",) if "h_frac" in names else ())
    value_columns = _value_columns(quantity, per[0][3], parameter_columns)
    rows = []
    for i, rec in enumerate(per):
        out = _row_values(quantity, rec[3], per[0][3], value_columns, i, points[i])
        parameters = tuple(points[i][n] for n in names) + ((rec[1],) if "h_frac" in names else ())
        rows.append(parameters + tuple(out))
    return Table(parameter_columns + value_columns, rows)


def _value_columns(quantity: str | Callable[..., Any], first: Any, parameter_columns: tuple[str, ...]) -> tuple:
    """The quantity's columns: from the registry, or from the callable's value at point 0 (dict keys or "value")."""
    if isinstance(quantity, str):
        return QUANTITIES[quantity].columns
    columns = tuple(first) if isinstance(first, dict) else ("value",)
    clash = [c for c in columns if c in parameter_columns]
    if clash:
        raise SweepError(f"sweep quantity {quantity_name(quantity)!r}: expected output names other than the "
                         f"parameter columns {parameter_columns}, got {clash[0]!r}. Rename that key.")
    return columns


def _row_values(quantity: str | Callable[..., Any], value: Any, first: Any, columns: tuple, i: int,
                point: dict[str, Any]) -> tuple:
    """The quantity's entries of row ``i``; a callable must return the same kind of value as at point 0."""
    if isinstance(quantity, str):
        return value
    if isinstance(value, dict) and set(value) == set(columns) and isinstance(first, dict):
        return tuple(value[c] for c in columns)
    if isinstance(value, float) and columns == ("value",) and not isinstance(first, dict):
        return (value,)
    raise SweepError(f"sweep quantity {quantity_name(quantity)!r}: expected the same output at every point as at "
                     f"point 0 (columns {columns}), got {value!r} at point {i} ({describe_point(point)}). "
                     "Return the same dict keys (or a float) everywhere.", point=dict(point))

"""The public :func:`sweep`: check the request, pick where it runs, and assemble the table in grid order."""

from __future__ import annotations

import dataclasses
import numbers
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import Any

from ...errors import GoursatError, SweepError
from ...model.families import DEFAULT_FAMILY, Family, Options, family_of
from ...warn import warn
from . import payload as pl
from .executors import (
    PointResult,
    progress_bar,
    run_local_processes,
    run_on_dask,
    run_on_executor,
    run_serial,
)
from .parameter_grid import describe_point, grid_points, member_values
from .plan import chunk_rule, largest_group, plan_tasks, samples
from .quantities import columns_of, needs_h, quantity_name, resolve
from .table import Table
from .warm import warm_here, warm_samples

__all__ = ["sweep"]


def sweep(
    quantity: str | Callable[..., Any],
    grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]],
    client: Any = None,
    workers: int | None = None,
    progress: bool | None = None,
    chunk: int | None = None,
    *,
    family: Any = DEFAULT_FAMILY,
    rtol: float | None = None,
    options: Options | None = None,
    executor: Executor | None = None,
) -> Table:
    """Evaluate ``quantity`` at every point of ``grid`` over a family of shells; a :class:`Table` in grid order.

    Parameters
    ----------
    quantity : str, Quantity or callable
        A quantity of the family by name (``family.quantities``: e.g. ``"total"``, ``"bending"``,
        ``"fold"``, ``"force"``, ``"h_max"`` for a parametric surface; an unknown name lists them),
        a :class:`~goursat_sym.model.families.Quantity` (e.g. from
        :func:`~goursat_sym.model.families.user_quantity`; its columns), or a picklable callable
        ``f(member, h)`` returning a float (column ``value``) or a dict of floats (one column per
        key, the same keys at every point).  With worker processes a callable must be defined at
        module top level (a Dask client also ships lambdas, by cloudpickle).
    grid : mapping or list of dicts
        name -> 1-D sequence (cartesian product in the mapping's order, the last name fastest) or a
        list of rows {name: value}.  Names: the family's parameters (those without a default are
        required; the others take the family's defaults) and ``h`` or ``h_frac`` (h = h_frac * h_max
        of each member; not needed by a quantity that takes no h).
    client : dask.distributed.Client, optional
        Submit the chunks to this client (``client.map`` / ``client.gather``); ``workers`` is then
        ignored.  The workers need no shared file system nor SymPy work: the quantity is evaluated
        once here first, and the kernel files it used travel with the tasks (hash-checked on
        arrival, written into each worker's own cache), so a worker finds every module by its text key.
    workers : int, optional
        Local worker processes ("spawn"), default ``os.cpu_count()``; 1 evaluates in this process.
        The processes form one pool that outlives the call: later sweeps with the same count reuse
        it (no start-up), a different count (or kernel cache folder) replaces it, and it is shut down
        at interpreter exit (or by :func:`~goursat_sym.app.sweep.close_pool`).  They share this
        process's kernel cache: the first time the pool serves a family and quantity, they are
        evaluated once here on a sample member (kernels derived or compiled once, while the workers
        start), then once in each worker before its first task (kernels loaded).
    progress : bool, optional
        A tqdm bar over the points; default: only when stderr is a terminal.
    chunk : int, optional
        Points per task.  A task builds each of its members once and evaluates all of its h values;
        the points of one member stay in one task unless they are more than ``chunk``.  Default
        (:func:`~.plan.chunk_rule`): on several workers, each task about a ``2 * workers``-th of the
        points left, at least a ``12 * workers``-th of all (large tasks first, small ones last, so
        the workers finish together); in this process eight equal tasks.
    family : str, GoursatSurface or Family, keyword only
        A registered name (default: the default family, :data:`~goursat_sym.model.families.DEFAULT_FAMILY`),
        a ``GoursatSurface`` with ``params`` (members ``s.with_params(...)``; one kernel module serves
        them all) or a :class:`~goursat_sym.model.families.Family`.
    rtol : float, keyword only
        Relative tolerance of the energy integrals (default ``options.rtol``, 1e-8).
    options : Options, keyword only
        Material and accuracy options of the family's quantities (nu, sigma, B, rtol, model).
    executor : concurrent.futures.Executor, keyword only
        Run the chunks on this executor instead (``submit``; e.g. your own ``ProcessPoolExecutor`` or
        a ``ThreadPoolExecutor``); not with ``client`` or ``workers`` (it decides how many workers
        run; chunks are sized for its ``max_workers``).  It is not shut down.  Threads of one
        process evaluate one chunk at a time (warning filters are process-wide), so a
        ``ThreadPoolExecutor`` gives the same table and warnings as the serial path but no
        speed-up: use processes for that.

    Raises
    ------
    SweepError
        Unknown family, quantity or parameter name, empty grid, invalid value (the family's message,
        naming where the value was given), ``executor`` given with ``client`` or ``workers``, or a
        point whose evaluation failed (``point`` holds its parameters; the first failing point in
        grid order is reported, ``failures`` lists all).
    """
    fam = _family(family)
    q = resolve(fam, quantity)
    names, points = grid_points(grid, fam, needs_h(q), quantity_name(quantity))
    opts = _options(options, rtol)
    _check_options(opts.rtol, workers, chunk)
    _check_executor(executor, client, workers)
    n_workers = _worker_count(client, workers, executor)
    members = _members(fam, points)
    rule = chunk_rule(len(points), n_workers, largest_group(members)) if chunk is None else chunk
    tasks = plan_tasks(points, members, rule)
    local = executor is None and client is None and n_workers > 1 and len(tasks) > 1
    processes = executor is not None and not isinstance(executor, ThreadPoolExecutor)
    warm = warm_samples(fam, quantity, samples(tasks))
    if client is not None:
        payload = _dask_payload(family, fam, quantity, opts, samples(tasks), warm)
    elif local or processes:
        payload = pl.packed(family, fam, quantity, opts, warm=warm)
    else:
        payload = pl.local(fam, quantity, opts)

    def warm_this() -> None:
        warm_here(fam, q, opts, warm)

    bar = progress_bar(len(points), progress)
    try:
        if client is not None:
            results = run_on_dask(payload, tasks, points, bar, client)
        elif executor is not None:
            if processes:
                warm_this()  # the executor's processes may share this cache: derive what is missing once, here
            results = run_on_executor(payload, tasks, points, bar, executor)
        elif local:
            results = run_local_processes(payload, tasks, points, bar, n_workers, warm_this)
        else:
            results = run_serial(payload, tasks, bar)
    finally:
        if bar is not None:
            bar.close()

    return _assemble_table(q, names, points, results)


def _family(family: Any) -> Family:
    """The family of ``family`` (a name, a parametric surface, a Family), or SweepError with the registry's message."""
    try:
        return family_of(family)
    except GoursatError as e:
        raise SweepError(f"sweep {e}") from None


def _options(options: Any, rtol: Any) -> Options:
    """``options`` (default Options()) with ``rtol`` over its own; SweepError for something that is not Options."""
    if options is None:
        options = Options()
    elif not isinstance(options, Options):
        raise SweepError(
            f"sweep options: expected a goursat_sym Options, got {type(options).__name__}. "
            "Pass e.g. gs.Options(nu=0.3, rtol=1e-8)."
        )
    return options if rtol is None else dataclasses.replace(options, rtol=rtol)


def _members(family: Family, points: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Every point's member values (the family's defaults filled in), computed once per distinct parameter set."""
    seen: dict[tuple, dict[str, Any]] = {}
    out = []
    for i, p in enumerate(points):
        given = tuple((k, v) for k, v in p.items() if k not in ("h", "h_frac"))
        if given not in seen:
            seen[given] = member_values(family, p, f" at point {i} ({describe_point(p)})")
        out.append(seen[given])
    return out


def _dask_payload(given: Any, family: Family, quantity: Any, options: Options, shipped: list, warm: list) -> pl.Payload:
    """The payload for Dask workers: pickled with cloudpickle, with the kernel files the quantity needs (evaluated
    here first on the sample members ``shipped``, whatever the quantity), and ``warm`` for each worker."""
    import cloudpickle

    kernels = pl.kernels_for(family, quantity, options, shipped)
    return pl.packed(given, family, quantity, options, dumps=cloudpickle.dumps, kernels=kernels, warm=warm)


def _check_options(rtol: Any, workers: Any, chunk: Any) -> None:
    """SweepError for an rtol outside [1e-14, 1e-1], or a ``workers`` or ``chunk`` that is not an integer >= 1."""
    if not (isinstance(rtol, numbers.Real) and not isinstance(rtol, bool) and 1e-14 <= float(rtol) <= 1e-1):
        raise SweepError(f"sweep rtol: expected a number in [1e-14, 1e-1], got {rtol!r}. Give e.g. rtol=1e-8.")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1):
        raise SweepError(f"sweep workers: expected an integer >= 1, got {workers!r}. Give workers=1 to run in-process.")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, numbers.Integral) or chunk < 1):
        raise SweepError(f"sweep chunk: expected an integer >= 1 (points per task), got {chunk!r}. Give e.g. chunk=8.")


def _check_executor(executor: Any, client: Any, workers: Any) -> None:
    """SweepError for an ``executor`` that is not a concurrent.futures.Executor, or given with
    ``client``/``workers``.
    """
    if executor is None:
        return
    if not isinstance(executor, Executor):
        hint = (
            "Pass a dask Client as client=."
            if hasattr(executor, "scheduler_info")
            else "Pass e.g. concurrent.futures.ProcessPoolExecutor(2)."
        )
        raise SweepError(
            f"sweep executor: expected a concurrent.futures.Executor, got {type(executor).__name__}. {hint}"
        )
    if client is not None:
        raise SweepError("sweep: expected one of client= (Dask) or executor=, got both. Pass only one of them.")
    if workers is not None:
        raise SweepError(
            f"sweep: expected workers= (local processes) or executor=, got both (workers={workers!r}). "
            "The executor decides how many workers run: remove workers=, or size the executor "
            "(max_workers)."
        )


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


def _assemble_table(
    quantity: Any, names: tuple[str, ...], points: list[dict[str, Any]], results: list[list[PointResult]]
) -> Table:
    """The table in grid order; re-emits each point's warnings, and raises SweepError for failed points."""
    by_index = {rec[0]: rec for res in results for rec in res}
    per = [by_index[i] for i in range(len(points))]  # every point has its record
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
        raise SweepError(
            f"sweep {quantity_name(quantity)!r}: point {i} failed {text}{more}. "
            "Fix or drop this point (h_frac in [0, 1] keeps h inside [0, h_max]).",
            point=p,
            cause=text,
            failures=tuple(failures),
        )

    parameter_columns = tuple(names) + (("h",) if "h_frac" in names else ())
    value_columns = _value_columns(quantity, per[0][3], parameter_columns)
    rows = []
    for i, rec in enumerate(per):
        out = _row_values(quantity, rec[3], per[0][3], value_columns, i, points[i])
        parameters = tuple(points[i][n] for n in names) + ((rec[1],) if "h_frac" in names else ())
        rows.append(parameters + tuple(out))
    return Table(parameter_columns + value_columns, rows)


def _value_columns(quantity: Any, first: Any, parameter_columns: tuple[str, ...]) -> tuple:
    """The quantity's columns: its own, or from the callable's value at point 0 (dict keys or "value")."""
    columns = columns_of(quantity)
    if columns is None:
        columns = tuple(first) if isinstance(first, dict) else ("value",)
    clash = [c for c in columns if c in parameter_columns]
    if clash:
        raise SweepError(
            f"sweep quantity {quantity_name(quantity)!r}: expected output names other than the "
            f"parameter columns {parameter_columns}, got {clash[0]!r}. Rename that key."
        )
    return columns


def _row_values(quantity: Any, value: Any, first: Any, columns: tuple, i: int, point: dict[str, Any]) -> tuple:
    """The quantity's entries of row ``i``; a callable must return the same kind of value as at point 0."""
    if columns_of(quantity) is not None:
        return value
    if isinstance(value, dict) and set(value) == set(columns) and isinstance(first, dict):
        return tuple(value[c] for c in columns)
    if isinstance(value, float) and columns == ("value",) and not isinstance(first, dict):
        return (value,)
    raise SweepError(
        f"sweep quantity {quantity_name(quantity)!r}: expected the same output at every point as at "
        f"point 0 (columns {columns}), got {value!r} at point {i} ({describe_point(point)}). "
        "Return the same dict keys (or a float) everywhere.",
        point=dict(point),
    )

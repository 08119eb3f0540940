"""Parameter sweeps of the banana family, serial, on local worker processes or on a Dask cluster.

>>> from goursat_sym.app.sweep import sweep
>>> t = sweep("lambda", {"R1": [0.71], "b": [0.5], "d": [10.0], "h_frac": [0.0, 1.0]}, workers=1)
>>> t.columns
('R1', 'b', 'd', 'h_frac', 'h', 'lambda')
>>> [round(r[-1], 5) for r in t.rows]
[1.0, 0.87435]

A grid is a mapping name -> 1-D sequence (cartesian product, the last name
varying fastest) or a list of dict rows.  Names are the banana parameters
``R1, alpha1, alpha2, b, c, d, v0, fold`` (defaults of the Fig. 4 family:
alpha1 = 0.54, alpha2 = 0.37, c = 10, v0 = 0.94, fold = "tangent"; R1, b and
d have no default) and the deformation, given either as ``h`` or as
``h_frac`` (h = h_frac * h_max of that shell).

Work is split into chunks of grid points; a chunk builds each of its
:class:`~goursat_sym.families.banana.Banana` shells once and evaluates all of
its h values, one scalar h at a time, so that a point's value does not depend
on the chunking: the serial path (``workers=1``), local processes and a Dask
client return bit-identical tables.  Warnings raised while evaluating a point
(e.g. :class:`~goursat_sym.energy.AccuracyWarning`) are collected in the
worker and re-emitted by :func:`sweep`, in grid order, prefixed by the point.
"""

from __future__ import annotations

import csv
import difflib
import io
import itertools
import math
import numbers
import os
import pickle
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...atomic import write_atomic
from ...errors import SweepError

__all__ = ["SweepError", "Table", "sweep", "QUANTITIES", "DEFAULTS", "PARAMETERS"]


#: Quantity name -> output columns.
QUANTITIES: dict[str, tuple[str, ...]] = {
    "opening": ("dS_bar",),
    "lambda": ("lambda",),
    "bending": ("E_b",),
    "fold": ("E_fold",),
    "total": ("W",),
    "volume": ("volume",),
    "saddle": ("k_meridional", "k_longitudinal"),
}

#: Banana parameters that may be left out of a grid.
DEFAULTS: dict[str, Any] = {"alpha1": 0.54, "alpha2": 0.37, "c": 10.0, "v0": 0.94, "fold": "tangent"}
SHAPE = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0", "fold")
REQUIRED = ("R1", "b", "d")
#: Every name a grid may use.
PARAMETERS = SHAPE + ("h", "h_frac")
FOLDS = ("none", "jun1", "jun2", "tangent")


# --------------------------------------------------------------------------
# The result table
# --------------------------------------------------------------------------


def _cell(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


@dataclass(frozen=True)
class Table:
    """A tidy table: one row per grid point, in grid order; ``columns`` names the entries of each row tuple.

    Parameter columns come first (as given in the grid, numbers as floats,
    ``fold`` as given), then ``h`` (when the grid gives ``h_frac``), then the
    quantity's columns.
    """

    columns: tuple[str, ...]
    rows: list[tuple]

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        """One column as an array (float64 if every entry is a number, else object)."""
        try:
            j = self.columns.index(name)
        except ValueError:
            raise SweepError(f"Table column: expected one of {self.columns}, got {name!r}. Pick one of those.") from None
        vals = [r[j] for r in self.rows]
        if all(isinstance(x, float | int) and not isinstance(x, bool) for x in vals):
            return np.array(vals, dtype=np.float64)
        return np.array(vals, dtype=object)

    def as_arrays(self) -> dict[str, np.ndarray]:
        """column name -> 1-D array (float64, or object for a column with strings such as ``fold``)."""
        return {c: self.column(c) for c in self.columns}

    def to_csv_text(self) -> str:
        """The CSV text: a header row, then one row per point; floats as ``repr`` (they read back bit for bit)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow([repr(x) if isinstance(x, float) else x for x in r])
        return buf.getvalue()

    def to_csv(self, path: str | os.PathLike[str]):  # noqa: ANN201 - pathlib.Path
        """Write the table as CSV, atomically (:func:`goursat_sym.atomic.write_atomic`); returns the path."""
        return write_atomic(path, self.to_csv_text())

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> Table:
        """Read a table written by :meth:`to_csv` (cells that parse as numbers become floats)."""
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            try:
                header = next(reader)
            except StopIteration:
                raise SweepError(f"Table.from_csv: expected a header row, got an empty file {str(path)!r}. "
                                 "Pass a file written by Table.to_csv.") from None
            rows = [tuple(_cell(x) for x in r) for r in reader if r]
        return cls(tuple(header), rows)


# --------------------------------------------------------------------------
# Checking the request
# --------------------------------------------------------------------------


def _fmt(point: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in point.items())


def _number(name: str, x: Any, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise SweepError(f"sweep {name}: expected a real number, got {x!r} ({type(x).__name__}){where}. "
                         f"Give {name} as a float.")
    x = float(x)
    if not math.isfinite(x):
        raise SweepError(f"sweep {name}: expected a finite number, got {x!r}{where}. Remove NaN and inf values.")
    return x


def _check_value(name: str, x: Any, where: str) -> float | str:
    """The normalised value of parameter ``name`` (floats, or a fold name), or SweepError naming it."""
    if name == "fold":
        if isinstance(x, str):
            if x not in FOLDS:
                raise SweepError(f"sweep fold: expected one of {FOLDS} or a number, got {x!r}{where}. Pick one of those.")
            return x
        return _number("fold", x, where)
    x = _number(name, x, where)
    if name in ("R1", "b", "c", "d") and not x > 0:
        raise SweepError(f"sweep {name}: expected a number > 0, got {x!r}{where}. Give {name} > 0.")
    if name in ("alpha1", "alpha2") and not 0 < x < math.pi / 2:
        raise SweepError(f"sweep {name}: expected 0 < {name} < pi/2, got {x!r}{where}. Choose the angle in that range.")
    if name == "v0" and not 0 < x < math.pi / 2:
        raise SweepError(f"sweep v0: expected 0 < v0 < pi/2, got {x!r}{where}. Give v0 in (0, pi/2).")
    if name == "h" and x < 0:
        raise SweepError(f"sweep h: expected h >= 0, got {x!r}{where}. The deformation is defined for 0 <= h <= h_max.")
    if name == "h_frac" and not 0 <= x <= 1:
        raise SweepError(f"sweep h_frac: expected 0 <= h_frac <= 1 (h = h_frac * h_max), got {x!r}{where}. "
                         "Give fractions of h_max in [0, 1].")
    return x


def _check_names(names: Sequence[str], quantity: str | Callable) -> None:
    for n in names:
        if not isinstance(n, str) or n not in PARAMETERS:
            close = difflib.get_close_matches(str(n), PARAMETERS, n=1, cutoff=0.5)
            hint = f"Did you mean {close[0]!r}?" if close else f"Rename or remove {n!r}."
            raise SweepError(f"sweep grid: unknown parameter {n!r}, expected names among {PARAMETERS}. {hint}")
    missing = [n for n in REQUIRED if n not in names]
    if missing:
        raise SweepError(f"sweep grid: missing parameter {missing[0]!r} (R1, b and d have no default), got names "
                         f"{tuple(names)}. Add {missing[0]!r} to the grid.")
    if "h" in names and "h_frac" in names:
        raise SweepError("sweep grid: expected one of 'h' or 'h_frac', got both. Remove one of them.")
    if "h" not in names and "h_frac" not in names and quantity != "volume":
        raise SweepError(f"sweep grid: missing parameter 'h' (or 'h_frac'), needed by quantity {_qname(quantity)!r}. "
                         "Add 'h' or 'h_frac' (h = h_frac * h_max) to the grid.")


def _points(grid: Any, quantity: str | Callable) -> tuple[tuple[str, ...], list[dict[str, Any]]]:
    """(names, points): the grid's parameter names and one normalised dict per point, in grid order."""
    if isinstance(grid, Mapping):
        if not grid:
            raise SweepError("sweep grid: expected at least one parameter, got an empty mapping. "
                             "Give e.g. {'R1': [...], 'b': [...], 'd': [...], 'h_frac': [...]}.")
        names = tuple(grid)
        _check_names(names, quantity)
        axes = []
        for n, seq in grid.items():
            if isinstance(seq, str | bytes) or not isinstance(seq, Sequence | np.ndarray):
                raise SweepError(f"sweep grid {n!r}: expected a 1-D sequence of values, got {seq!r}. "
                                 f"Wrap it in a list: {n!r}: [{seq!r}].")
            if np.ndim(seq) != 1 and not all(np.ndim(x) == 0 for x in seq):
                raise SweepError(f"sweep grid {n!r}: expected a 1-D sequence, got an array of shape {np.shape(seq)}. "
                                 "Flatten it, or give a list of rows.")
            if len(seq) == 0:
                raise SweepError(f"sweep grid {n!r}: expected at least one value, got an empty sequence "
                                 "(the grid would have no point). Give one value or more.")
            axes.append([_check_value(n, x, f" in grid[{n!r}]") for x in seq])
        points = [dict(zip(names, combo)) for combo in itertools.product(*axes)]
    elif isinstance(grid, Sequence) and not isinstance(grid, str | bytes):
        if len(grid) == 0:
            raise SweepError("sweep grid: expected at least one row, got an empty list. Give a list of dicts.")
        if not all(isinstance(r, Mapping) for r in grid):
            bad = next(r for r in grid if not isinstance(r, Mapping))
            raise SweepError(f"sweep grid: expected a list of dict rows, got a row {bad!r}. "
                             "Give each row as a dict {name: value}.")
        names = tuple(grid[0])
        _check_names(names, quantity)
        points = []
        for i, row in enumerate(grid):
            if set(row) != set(names):
                extra = sorted(set(map(str, row)) - set(names))
                lack = sorted(set(names) - set(row))
                raise SweepError(f"sweep grid row {i}: expected the names of row 0 {names}, got "
                                 f"{'extra ' + repr(extra) if extra else ''}{' ' if extra and lack else ''}"
                                 f"{'missing ' + repr(lack) if lack else ''}. Give every row the same names.")
            points.append({n: _check_value(n, row[n], f" in row {i}") for n in names})
    else:
        raise SweepError(f"sweep grid: expected a mapping name -> sequence or a list of dict rows, got "
                         f"{type(grid).__name__}. Give e.g. {{'R1': [1.0], 'b': [0.5], 'd': [10.0], 'h_frac': [0.5]}}.")
    for i, p in enumerate(points):
        a1 = p.get("alpha1", DEFAULTS["alpha1"])
        a2 = p.get("alpha2", DEFAULTS["alpha2"])
        if not a2 <= a1:
            raise SweepError(f"sweep alpha1, alpha2: expected alpha2 <= alpha1, got alpha1={a1!r}, alpha2={a2!r} "
                             f"at point {i} ({_fmt(p)}). Choose alpha2 <= alpha1.")
    return names, points


def _qname(quantity: Any) -> str:
    return quantity if isinstance(quantity, str) else getattr(quantity, "__name__", type(quantity).__name__)


def _check_quantity(quantity: Any) -> None:
    if isinstance(quantity, str):
        if quantity not in QUANTITIES:
            close = difflib.get_close_matches(quantity, QUANTITIES, n=1)
            hint = f"Did you mean {close[0]!r}?" if close else "Pick one of those, or pass a callable."
            raise SweepError(f"sweep quantity: expected one of {tuple(QUANTITIES)} or a callable(Banana, h), "
                             f"got {quantity!r}. {hint}")
    elif not callable(quantity):
        raise SweepError(f"sweep quantity: expected one of {tuple(QUANTITIES)} or a callable(Banana, h), got "
                         f"{type(quantity).__name__}. Pass a name or a function.")


# --------------------------------------------------------------------------
# Work: chunks of (shell, points) segments, evaluated by top-level functions
# --------------------------------------------------------------------------


def _shell_key(p: Mapping[str, Any]) -> tuple:
    return tuple(p.get(n, DEFAULTS.get(n)) for n in SHAPE)


def _plan(points: list[dict[str, Any]], chunk: int) -> list[list[tuple[tuple, list[tuple[int, str | None, float]]]]]:
    """Tasks: lists of segments (shell key, [(index, "h" | "h_frac" | None, value)]), at most ``chunk`` points each.

    Points of one shell stay in one task unless they are more than ``chunk``.
    """
    groups: dict[tuple, list[tuple[int, str | None, float]]] = {}
    for i, p in enumerate(points):
        kind = "h" if "h" in p else "h_frac" if "h_frac" in p else None
        groups.setdefault(_shell_key(p), []).append((i, kind, p.get(kind, 0.0) if kind else 0.0))
    tasks: list[list] = []
    cur: list = []
    n = 0
    for key, pts in groups.items():
        if n and n + len(pts) > chunk and len(pts) <= chunk:
            tasks.append(cur)
            cur, n = [], 0
        while pts:
            take = min(len(pts), chunk - n)
            cur.append((key, pts[:take]))
            pts = pts[take:]
            n += take
            if n == chunk:
                tasks.append(cur)
                cur, n = [], 0
    if cur:
        tasks.append(cur)
    return tasks


def _evaluate(quantity: str | Callable, sh: Any, h: float | None, rtol: float) -> Any:
    if callable(quantity):
        out = quantity(sh, h)
        if isinstance(out, Mapping):
            return {str(k): float(v) for k, v in out.items()}
        return float(out)
    if quantity == "opening":
        return (float(sh.opening_area(h, normalised=True)),)
    if quantity == "lambda":
        return (float(sh.vertical_deformation(h)),)
    if quantity == "bending":
        return (float(sh.surface.bending_energy(h, rtol=rtol)),)
    if quantity == "fold":
        return (float(sh.surface.fold_energy(h, rtol=rtol)),)
    if quantity == "total":
        return (float(sh.surface.total_energy(h, rtol=rtol)),)
    if quantity == "volume":
        return (float(sh.volume()),)
    if quantity == "saddle":
        km, kl = sh.saddle_curvatures(h)
        return (float(km), float(kl))
    raise AssertionError(quantity)  # pragma: no cover - checked by sweep()


def _error_text(e: BaseException) -> str:
    return f"{type(e).__name__}: {e}"


def _run_chunk(quantity: str | Callable, rtol: float, task: list) -> list[tuple]:
    """Evaluate one chunk; returns (index, h, h_max, value or None, error text or None, warnings) per point.

    Top level (picklable by reference) for "spawn" worker processes and Dask.
    Errors are caught per point and returned as text, so a failing point never
    loses the rest of the chunk and nothing unpicklable crosses processes.
    """
    from ...model.families.banana import Banana
    from ...runtime.validate import check_h

    out = []
    for key, pts in task:
        R1, a1, a2, b, c, d, v0, fold = key
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                sh = Banana(R1, a1, a2, b, c, d, v0, fold=fold)
                err = None
            except Exception as e:  # noqa: BLE001 - reported with the point's parameters
                sh, err = None, "building the shell: " + _error_text(e)
        built = [(w.category, str(w.message)) for w in caught]
        for i, kind, x in pts:
            if sh is None:
                out.append((i, None, None, None, err, built))
                continue
            h = x * sh.h_max if kind == "h_frac" else x if kind == "h" else None
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    if h is not None:
                        check_h(sh.surface.compiled, h)
                    val, perr = _evaluate(quantity, sh, h, rtol), None
                except Exception as e:  # noqa: BLE001 - reported with the point's parameters
                    val, perr = None, _error_text(e)
            ws = built + [(w.category, str(w.message)) for w in caught]
            built = []
            out.append((i, h, sh.h_max, val, perr, ws))
    return out


# --------------------------------------------------------------------------
# Drivers
# --------------------------------------------------------------------------


def _bar(total: int, progress: bool | None):  # noqa: ANN202
    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)())
        if not progress:
            return None
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return None
    elif not progress:
        return None
    else:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            raise SweepError("sweep progress=True: expected tqdm to be installed, got ImportError. "
                             "pip install tqdm, or pass progress=False.") from None
    return tqdm(total=total, desc="sweep", unit="chunk", file=sys.stderr)


def _chunk_failed(task: list, points: list[dict[str, Any]], e: BaseException) -> SweepError:
    first = points[task[0][1][0][0]]
    return SweepError(f"sweep: a worker failed on the chunk starting at point ({_fmt(first)}): {_error_text(e)}. "
                      "Check that the quantity is importable on the workers (a top-level function) "
                      "and that goursat_sym is installed there.", point=first, cause=_error_text(e))


def _serial(quantity, rtol, tasks, points, bar) -> list[list[tuple]]:  # noqa: ANN001
    results = []
    for task in tasks:
        results.append(_run_chunk(quantity, rtol, task))
        if bar is not None:
            bar.update(1)
    return results


def _local(quantity, rtol, tasks, points, bar, workers: int) -> list[list[tuple]]:  # noqa: ANN001
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results: list[list[tuple] | None] = [None] * len(tasks)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        futs = {ex.submit(_run_chunk, quantity, rtol, t): k for k, t in enumerate(tasks)}
        try:
            for f in as_completed(futs):
                k = futs[f]
                try:
                    results[k] = f.result()
                except Exception as e:  # noqa: BLE001 - e.g. BrokenProcessPool
                    raise _chunk_failed(tasks[k], points, e) from e
                if bar is not None:
                    bar.update(1)
        except BaseException:
            for f in futs:
                f.cancel()
            raise
    return results  # type: ignore[return-value]


def _dask(quantity, rtol, tasks, points, bar, client) -> list[list[tuple]]:  # noqa: ANN001
    n = len(tasks)
    futs = client.map(_run_chunk, [quantity] * n, [rtol] * n, tasks, pure=False)
    try:
        if bar is not None:
            from distributed import as_completed

            for _ in as_completed(futs):
                bar.update(1)
        try:
            return client.gather(futs)
        except Exception as e:  # noqa: BLE001 - a task (not a point) failed
            for k, f in enumerate(futs):
                if f.status == "error":
                    raise _chunk_failed(tasks[k], points, e) from e
            raise _chunk_failed(tasks[0], points, e) from e
    finally:
        client.cancel(futs)


def sweep(
    quantity: str | Callable[..., Any],
    grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]],
    client: Any = None,
    workers: int | None = None,
    progress: bool | None = None,
    chunk: int | None = None,
    *,
    rtol: float = 1e-8,
) -> Table:
    """Evaluate ``quantity`` at every point of ``grid`` over the banana family; a :class:`Table` in grid order.

    Parameters
    ----------
    quantity : str or callable
        ``"opening"`` (Delta S / Vol^(2/3), column ``dS_bar``), ``"lambda"``,
        ``"bending"`` (``E_b``), ``"fold"`` (``E_fold``), ``"total"`` (``W``),
        ``"volume"``, ``"saddle"`` (``k_meridional``, ``k_longitudinal`` at
        (u, v) = (0, 0)); or a picklable callable ``f(shell, h)`` returning a
        float (column ``value``) or a dict of floats (one column per key, the
        same keys at every point).  With worker processes it must be defined at
        module top level (a Dask client also ships lambdas, by cloudpickle).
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
        Local worker processes ("spawn"), default ``os.cpu_count()`` (capped at
        the number of chunks); 1 evaluates in this process.
    progress : bool, optional
        A tqdm bar over chunks; default: only when stderr is a terminal.
    chunk : int, optional
        Points per task (default: about four tasks per worker).  A task builds
        each of its shells once and evaluates all of its h values.
    rtol : float, keyword only
        Relative tolerance of the energy integrals (``"bending"``, ``"fold"``,
        ``"total"``).

    Raises
    ------
    SweepError
        Unknown quantity or parameter name, empty grid, invalid value (the
        message names the parameter and the fix), or a point whose evaluation
        failed (``point`` holds its parameters; the first failing point in
        grid order is reported, ``failures`` lists all).
    """
    _check_quantity(quantity)
    names, points = _points(grid, quantity)
    if not (isinstance(rtol, numbers.Real) and not isinstance(rtol, bool) and 1e-14 <= float(rtol) <= 1e-1):
        raise SweepError(f"sweep rtol: expected a number in [1e-14, 1e-1], got {rtol!r}. Give e.g. rtol=1e-8.")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1):
        raise SweepError(f"sweep workers: expected an integer >= 1, got {workers!r}. Give workers=1 to run in-process.")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, numbers.Integral) or chunk < 1):
        raise SweepError(f"sweep chunk: expected an integer >= 1 (points per task), got {chunk!r}. Give e.g. chunk=8.")
    nw = 1 if client is not None else int(workers) if workers is not None else (os.cpu_count() or 1)
    if client is not None:
        try:
            nw = max(1, len(client.scheduler_info().get("workers", {})))
        except Exception:  # noqa: BLE001 - only used to size chunks
            nw = 1
    if chunk is None:
        chunk = max(1, math.ceil(len(points) / (4 * nw)))
    tasks = _plan(points, int(chunk))
    if client is None and nw > 1 and len(tasks) > 1 and callable(quantity):
        try:
            pickle.dumps(quantity)
        except Exception as e:  # noqa: BLE001
            raise SweepError(f"sweep quantity: expected a picklable callable for worker processes, got "
                             f"{_qname(quantity)!r} ({_error_text(e)}). Define it at module top level, "
                             "or pass workers=1.") from None

    bar = _bar(len(tasks), progress)
    try:
        if client is not None:
            results = _dask(quantity, rtol, tasks, points, bar, client)
        elif nw == 1 or len(tasks) == 1:
            results = _serial(quantity, rtol, tasks, points, bar)
        else:
            results = _local(quantity, rtol, tasks, points, bar, min(nw, len(tasks)))
    finally:
        if bar is not None:
            bar.close()

    return _assemble(quantity, names, points, results)


def _assemble(quantity, names, points, results) -> Table:  # noqa: ANN001
    per: list[tuple | None] = [None] * len(points)
    for res in results:
        for rec in res:
            per[rec[0]] = rec
    failures = []
    for i, (_, h, h_max, _val, err, ws) in enumerate(per):  # type: ignore[misc]
        where = _fmt(points[i]) + (f", h={h!r}" if h is not None and "h" not in points[i] else "")
        for cat, msg in ws:
            warnings.warn(f"sweep point ({where}): {msg}", cat if isinstance(cat, type) else RuntimeWarning,
                          stacklevel=3)
        if err is not None:
            extra = f", h_max={h_max!r}" if h_max is not None else ""
            failures.append((i, dict(points[i]), f"({where}{extra}): {err}"))
    if failures:
        i, p, text = failures[0]
        more = f" ({len(failures) - 1} more failing point(s) in SweepError.failures)" if len(failures) > 1 else ""
        raise SweepError(f"sweep {_qname(quantity)!r}: point {i} failed {text}{more}. "
                         "Fix or drop this point (h_frac in [0, 1] keeps h inside [0, h_max]).",
                         point=p, cause=text, failures=tuple(failures))

    pcols = tuple(names) + (("h",) if "h_frac" in names else ())
    if isinstance(quantity, str):
        qcols = QUANTITIES[quantity]
    else:
        first = per[0][3]  # type: ignore[index]
        qcols = tuple(first) if isinstance(first, dict) else ("value",)
        clash = [c for c in qcols if c in pcols]
        if clash:
            raise SweepError(f"sweep quantity {_qname(quantity)!r}: expected output names other than the parameter "
                             f"columns {pcols}, got {clash[0]!r}. Rename that key.")
    rows = []
    for i, rec in enumerate(per):
        val = rec[3]  # type: ignore[index]
        if isinstance(quantity, str):
            out = val
        elif isinstance(val, dict) and set(val) == set(qcols) and isinstance(per[0][3], dict):  # type: ignore[index]
            out = tuple(val[c] for c in qcols)
        elif isinstance(val, float) and qcols == ("value",) and not isinstance(per[0][3], dict):  # type: ignore[index]
            out = (val,)
        else:
            raise SweepError(f"sweep quantity {_qname(quantity)!r}: expected the same output at every point as at "
                             f"point 0 (columns {qcols}), got {val!r} at point {i} ({_fmt(points[i])}). "
                             "Return the same dict keys (or a float) everywhere.", point=dict(points[i]))
        pvals = tuple(points[i][n] for n in names) + ((rec[1],) if "h_frac" in names else ())  # type: ignore[index]
        rows.append(pvals + tuple(out))
    return Table(pcols + qcols, rows)

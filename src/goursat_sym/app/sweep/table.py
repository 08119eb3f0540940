"""The result of a sweep: a tidy table (one row per grid point), its columns and its CSV form.

>>> t = Table(("c", "kind", "W"), [(0.5, "tangent", 0.0569)])
>>> print(t.to_csv_text(), end="")
c,kind,W
0.5,tangent,0.0569
>>> t.column("W")
array([0.0569])
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...atomic import write_atomic
from ...errors import SweepError

__all__ = ["Table"]


def _number_or_text(cell: str) -> float | str:
    """A CSV cell read back: a float when it parses as one (e.g. ``"0.5"``), else the text (``"tangent"``)."""
    try:
        return float(cell)
    except ValueError:
        return cell


@dataclass(frozen=True)
class Table:
    """A tidy table: one row per grid point, in grid order; ``columns`` names the entries of each row tuple.

    Parameter columns come first (as given in the grid, numbers as floats,
    named choices as given), then ``h`` (when the grid gives ``h_frac``), then the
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
            raise SweepError(
                f"Table column: expected one of {self.columns}, got {name!r}. Pick one of those."
            ) from None
        vals = [r[j] for r in self.rows]
        if all(isinstance(x, float | int) and not isinstance(x, bool) for x in vals):
            return np.array(vals, dtype=np.float64)
        return np.array(vals, dtype=object)

    def as_arrays(self) -> dict[str, np.ndarray]:
        """column name -> 1-D array (float64, or object for a column with strings, e.g. a named choice)."""
        return {c: self.column(c) for c in self.columns}

    def to_csv_text(self) -> str:
        """The CSV text: a header row, then one row per point; floats as ``repr`` (they read back bit for bit)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow([repr(x) if isinstance(x, float) else x for x in r])
        return buf.getvalue()

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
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
                raise SweepError(
                    f"Table.from_csv: expected a header row, got an empty file {str(path)!r}. "
                    "Pass a file written by Table.to_csv."
                ) from None
            rows = [tuple(_number_or_text(x) for x in r) for r in reader if r]
        return cls(tuple(header), rows)

"""Parameter sweeps of the banana family: serial, on local worker processes, on an executor or on Dask.

>>> from goursat_sym.app.sweep import sweep
>>> t = sweep("lambda", {"R1": [0.71], "b": [0.5], "d": [10.0], "h_frac": [0.0, 1.0]}, workers=1)
>>> t.columns
('R1', 'b', 'd', 'h_frac', 'h', 'lambda')
>>> [round(r[-1], 5) for r in t.rows]
[1.0, 0.87435]

A grid is a mapping name -> 1-D sequence (cartesian product, the last name
varying fastest) or a list of dict rows.  Names are the banana parameters
``R1, alpha1, alpha2, b, c, d, v0, fold`` (defaults of the Fig. 4 family,
:data:`goursat_sym.constants.FIG4_DEFAULTS`: alpha1 = 0.54, alpha2 = 0.37,
c = 10, v0 = 0.94, fold = "tangent"; R1, b and d have no default) and the
deformation, given either as ``h`` or as ``h_frac`` (h = h_frac * h_max of
that shell).

Work is split into chunks of grid points; a chunk builds each of its
:class:`~goursat_sym.model.families.banana.Banana` shells once and evaluates all
of its h values, one scalar h at a time, so that a point's value does not depend
on the chunking: the serial path (``workers=1``), local processes and a Dask
client return bit-identical tables.  Local worker processes form one pool
that outlives a call (:mod:`.pool`): a second sweep pays no start-up.  Any
:class:`concurrent.futures.Executor` can run the chunks instead
(``executor=``).  Warnings raised while evaluating a point
(e.g. :class:`~goursat_sym.errors.AccuracyWarning`) are collected in the
worker and re-emitted by :func:`sweep`, in grid order, prefixed by the point.

Modules: :mod:`.table` (the result), :mod:`.grid` (names, defaults, checked
points), :mod:`.quantities` (the registry of named quantities),
:mod:`.executors` (tasks and where they run), :mod:`.pool` (the persistent
local processes), :mod:`.run` (:func:`sweep`).
"""

from __future__ import annotations

from ...errors import SweepError
from .grid import DEFAULTS, PARAMETERS
from .pool import close_pool
from .quantities import QUANTITIES, Quantity
from .run import sweep
from .table import Table

__all__ = ["SweepError", "Table", "sweep", "close_pool", "QUANTITIES", "Quantity", "DEFAULTS", "PARAMETERS"]

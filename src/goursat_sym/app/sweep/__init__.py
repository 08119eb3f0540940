"""Parameter sweeps of any family of shells: serial, on local worker processes, on an executor or on Dask.

>>> import goursat_sym as gs
>>> s = gs.GoursatSurface(U1="1.2 + c*cos(u)", U2="sin(u)", V1="cos(v)", V2="1.5*sin(v)",
...                       u_range=(0, 1), v_range=(-1, 1), params={"c": 0.5})
>>> t = sweep("h_max", {"c": [0.4, 0.6], "h_frac": [0.0, 1.0]}, family=s, workers=1)
>>> t.columns
('c', 'h_frac', 'h', 'h_max')
>>> [round(r[2], 6) for r in t.rows]
[0.0, 0.927637, 0.0, 0.927637]

``family`` is a registered name (default :data:`~goursat_sym.model.families.DEFAULT_FAMILY`), a
``GoursatSurface`` with ``params`` or a :class:`~goursat_sym.model.families.Family`
(:func:`~goursat_sym.model.families.family_of`).  A grid is a mapping name -> 1-D sequence
(cartesian product, the last name varying fastest) or a list of dict rows.  Names are the
family's parameters (checked by them; those left out take the family's defaults) and the
deformation, given either as ``h`` or as ``h_frac`` (h = h_frac * h_max of that member).  The
quantity is one of the family's (by name), a ``Quantity``, or a callable ``f(member, h)``.

Work is split into tasks of whole members (:mod:`.plan`: large tasks first, small ones last); a
task builds each of its members once and evaluates all of its h values, one scalar h at a time,
so that a point's value does not depend on the tasks: the serial path (``workers=1``), local
processes, any executor and a Dask client return bit-identical tables.  Local worker processes
form one pool that outlives a call (:mod:`.pool`): a second sweep pays no start-up, and a family
is warmed once for the pool (:mod:`.warm`: its kernels derived or compiled once here, loaded once
in each worker).  Any :class:`concurrent.futures.Executor` can
run the chunks instead (``executor=``).  A Dask cluster needs no shared file system: the kernel
files travel with the tasks (:mod:`.payload`).  Warnings raised while evaluating a point (e.g.
:class:`~goursat_sym.errors.AccuracyWarning`) are collected in the worker and re-emitted by
:func:`sweep`, in grid order, prefixed by the point.

Modules: :mod:`.table` (the result), :mod:`.parameter_grid` (names, checked points, member values),
:mod:`.quantities` (what is evaluated), :mod:`.plan` (points cut into tasks), :mod:`.payload` (what
tasks carry: family, quantity, options, kernel files, warm-up samples), :mod:`.warm` (a family
warmed here and in each worker), :mod:`.executors` (where tasks run), :mod:`.pool` (the
persistent local processes), :mod:`.dispatch` (:func:`sweep`).
"""

from __future__ import annotations

from ...errors import SweepError
from .dispatch import sweep
from .pool import close_pool
from .table import Table

__all__ = ["SweepError", "Table", "sweep", "close_pool"]

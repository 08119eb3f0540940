"""The memory budget: the most bytes one mesh, view, points or export request may allocate.

Every request that builds arrays in proportion to its sizes (``points``,
``theta``, ``z``, the fields on many points, ``mesh``, the app's meshes, mesh
exports, views, scene outputs) estimates its peak from those sizes with the
per-element costs below, measured as the resident-memory peak of the request
in a fresh process, and calls :func:`check` *before* allocating anything of
that size.  Above the budget it raises
:class:`~goursat_sym.errors.MemoryBudgetError` naming the estimate, the
budget and the fix.

The budget is

* ``GOURSAT_SYM_MEMORY_BUDGET`` when set: bytes, or a number with a suffix
  ``K``, ``M``, ``G`` or ``T`` (powers of 1024; ``KB``, ``KiB`` ... too),
  e.g. ``GOURSAT_SYM_MEMORY_BUDGET=8G``; read at every check;
* else :data:`FRACTION` (1/4) of the memory available now: ``MemAvailable``
  of ``/proc/meminfo`` (Linux), else ``os.sysconf("SC_AVPHYS_PAGES")`` pages;
* else (neither can be read) :data:`FALLBACK` (2 GiB).

Requests estimated at most :data:`ALWAYS_ALLOWED` (16 MiB) pass without reading
the available memory (a point or a small grid costs no system call); with the
variable set, every request is compared with it.

>>> parse_size("1.5G") == 3 * 2 ** 29, parse_size("512 MiB") == 2 ** 29, parse_size("4096")
(True, True, 4096)
"""

from __future__ import annotations

import math
import os
import re

from ..errors import MemoryBudgetError

__all__ = [
    "ENV",
    "FRACTION",
    "FALLBACK",
    "ALWAYS_ALLOWED",
    "POINT_BYTES",
    "TRANSIENT_POINTS",
    "TRANSIENT_POINT_BYTES",
    "MESH_NODE_BYTES",
    "ISOMETRY_NODE_BYTES",
    "budget",
    "available_memory",
    "parse_size",
    "format_bytes",
    "transient",
    "check",
    "check_points",
    "check_mesh",
]

#: The environment variable that overrides the budget (bytes, or e.g. ``8G``).
ENV = "GOURSAT_SYM_MEMORY_BUDGET"
#: Share of the available memory one request may use.
FRACTION = 0.25
#: The budget when the available memory cannot be read.
FALLBACK = 2 * 2**30
#: Requests up to this size are not compared with the available memory (only with the variable, when set).
ALWAYS_ALLOWED = 16 * 2**20

# Per-element costs of the runtime's requests (bytes), measured as the peak increase of resident memory
# (VmHWM) of one call in a fresh process at 10^6 .. 10^7 points or nodes (scripts/measure_memory.py), rounded
# up.  The app's meshes, exports and views keep theirs beside their code (app/meshing.py, app/export.py,
# app/view/), and check them here.
#: A pointwise call (points, theta, z, normal, the fields): per point and n-sized float64 array beside the
#: output (the checked copy of an input array, a general-path gather, the sort of a non-scalar h into groups).
POINT_BYTES = 8
#: At most this many points are evaluated at once: two chunks of :data:`goursat_sym.runtime.chunks.CHUNK`
#: (the last chunk of a call takes the remainder).
TRANSIENT_POINTS = 2**15
#: Temporaries per point of the chunk being evaluated (kernel outputs, Chebyshev bases, cos and sin):
#: measured 490 (points, normal) to 580 (points with U3).
TRANSIENT_POINT_BYTES = 768
#: :meth:`ShapeEvaluator.mesh`: vertices (24 B), two triangles (48 B) and their index temporaries: measured 80.
MESH_NODE_BYTES = 96
#: :func:`~goursat_sym.runtime.mesh_isometry.isometry_report`: two meshes, the unique edges and their
#: lengths: measured 581.
ISOMETRY_NODE_BYTES = 640

_SUFFIX = {"": 1, "k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}
_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?)\s*([kmgt]?)(?:i?b)?\s*$", re.IGNORECASE)


def parse_size(text: str) -> int:
    """Bytes from ``"123456"``, ``"512M"``, ``"1.5G"``, ``"2GiB"`` (suffixes are powers of 1024)."""
    m = _SIZE.match(str(text))
    if m is None or float(m.group(1)) <= 0:
        raise MemoryBudgetError(
            f"{ENV}: expected a positive number of bytes, optionally with a suffix K, M, G or T (e.g. 8G), got "
            f"{text!r}. Set it to e.g. {ENV}=8G, or unset it for 1/4 of the available memory."
        )
    return int(float(m.group(1)) * _SUFFIX[m.group(2).lower()])


def available_memory() -> int | None:
    """Bytes of memory available now (``MemAvailable``, else free pages), None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        pages, size = os.sysconf("SC_AVPHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    return pages * size if pages > 0 and size > 0 else None


def budget() -> tuple[int, str]:
    """The budget in bytes and where it comes from (for messages)."""
    env = os.environ.get(ENV)
    if env is not None and env.strip():
        return parse_size(env), f"{ENV}={env.strip()}"
    avail = available_memory()
    if avail is None:
        return FALLBACK, "the fallback: the available memory cannot be read"
    return int(FRACTION * avail), f"1/{round(1 / FRACTION)} of the {format_bytes(avail)} available"


def format_bytes(n: float) -> str:
    """``1536`` -> ``'1.5 KiB'``; ``3 * 2 ** 30`` -> ``'3 GiB'``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


def check(what: str, nbytes: int, detail: str, fix: str) -> None:
    """Raise :class:`~goursat_sym.errors.MemoryBudgetError` when ``nbytes`` (an estimated peak) exceeds the budget.

    ``what`` names the request (``"mesh"``), ``detail`` the sizes behind the
    estimate (``"20000 x 20000 nodes"``), ``fix`` how to ask for less
    (``"Pass smaller n_u, n_v"``).
    """
    if nbytes <= ALWAYS_ALLOWED and not os.environ.get(ENV, "").strip():
        return
    limit, source = budget()
    if nbytes > limit:
        raise MemoryBudgetError(
            f"{what}: expected arrays within the memory budget of {format_bytes(limit)} ({source}), got an estimated "
            f"{format_bytes(nbytes)} for {detail}. {fix}, or (with that much memory free) set {ENV}={_above(nbytes)}."
        )


def _above(nbytes: int) -> str:
    """A value of the variable just above ``nbytes``: ``'36G'``, ``'81M'``."""
    unit, size = ("G", 2**30) if nbytes >= 2**30 else ("M", 2**20)
    return f"{math.ceil(nbytes / size)}{unit}"


def transient(n: int) -> int:
    """Bytes of the temporaries of a chunked evaluation of n points (those of its largest chunk)."""
    return min(int(n), TRANSIENT_POINTS) * TRANSIENT_POINT_BYTES


def check_points(what: str, n: int, columns: int, copies: float = 0) -> None:
    """A pointwise call on ``n`` points with ``columns`` float64 outputs and ``copies`` n-sized input copies."""
    nbytes = n * 8 * columns + int(n * POINT_BYTES * copies) + transient(n)
    check(
        what,
        nbytes,
        f"{n:,} points x {columns} output{'s' if columns != 1 else ''}",
        "Evaluate fewer points per call (a loop over slices of u, v)",
    )


def check_mesh(what: str, n_u: int, n_v: int, per_node: int, fix: str = "Pass smaller n_u, n_v") -> None:
    """A mesh of ``n_u`` x ``n_v`` nodes costing ``per_node`` bytes each (plus one chunk of temporaries)."""
    n = n_u * n_v
    check(what, n * per_node + transient(n), f"{n_u:,} x {n_v:,} = {n:,} nodes at {per_node} B each", fix)

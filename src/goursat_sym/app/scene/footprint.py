"""What a scene's outputs cost before they are computed: peak memory (against the budget) and file sizes.

:meth:`Scene.run <goursat_sym.app.scene.run.Scene.run>` calls :func:`check_memory`
after checking the outputs' h values and before computing anything: the
tables are all held until the files are written, so their estimates add up,
and the largest mesh export or view is computed beside them.  The CLI warns
with :func:`file_sizes` before a run writes a large file
(:mod:`goursat_sym.app.large_files`).

Per CSV value (a row of the points table holds 6), measured on 10^6-row
tables (scripts/measure_memory.py): 64 B of peak memory (the columns, their
stacking, the ``%.17g`` text and its encoding) and 20 B of file.
"""

from __future__ import annotations

from pathlib import Path

from ...runtime.budget import check, transient
from ..export import export_bytes, file_bytes
from ..view import DEFAULT_FRAMES
from ..view.frames import view_bytes
from .spec import CurvatureOutput, FoldAnglesOutput, MeshOutput, Output, PointsOutput, ViewOutput

__all__ = ["TABLE_VALUE_BYTES", "CSV_VALUE_BYTES", "table_shape", "output_bytes", "check_memory", "file_sizes"]

#: Peak memory per CSV value of a table output (measured 64 B), rounded up.
TABLE_VALUE_BYTES = 72
#: File bytes per CSV value (``%.17g`` and a comma: measured 20 B).
CSV_VALUE_BYTES = 20


def table_shape(o: Output, n_folds: int) -> tuple[int, int] | None:
    """(rows, columns) of a table output's CSV, None for the other outputs (energy tables are tiny)."""
    if isinstance(o, PointsOutput):
        return o.n_u * (len(o.v) if o.v is not None else o.n_v) * len(o.h), 6
    if isinstance(o, CurvatureOutput):
        return o.n_u * o.n_v * len(o.h), 7
    if isinstance(o, FoldAnglesOutput):
        return o.n_v * n_folds * len(o.h), 5
    return None


def output_bytes(o: Output, mirrored: bool, n_folds: int) -> tuple[int, str]:
    """Estimated peak bytes of one output and the sizes behind it (0 for energies and figures).

    ``mirrored``: a view's mirror when it sets none (the scene's :attr:`~.run.Scene.mirrored`).
    """
    shape = table_shape(o, n_folds)
    if shape is not None:
        rows, cols = shape
        return rows * cols * TABLE_VALUE_BYTES + transient(rows), f"a table of {rows:,} rows x {cols} columns"
    if isinstance(o, MeshOutput):
        return (
            export_bytes(o.n_u * o.n_v, o.format, o.mirror, o.fields and o.format in ("vtu", "vtk")),
            f"a {o.n_u:,} x {o.n_v:,} mesh{' with its mirror image' * o.mirror}",
        )
    if isinstance(o, ViewOutput):
        frames = len(o.h) or DEFAULT_FRAMES
        return (
            view_bytes(o.n_u * o.n_v, frames, bool(o.mirror) if o.mirror is not None else mirrored),
            f"a view of {frames} frames of {o.n_u:,} x {o.n_v:,}",
        )
    return 0, ""


def check_memory(outputs: tuple[Output, ...], mirrored: bool, n_folds: int, where: str) -> None:
    """MemoryBudgetError (naming ``<where>: outputs.<kind>``) if the outputs would exceed the memory budget.

    The tables are held together, the largest mesh or view is computed beside them.
    """
    costs = [(o, *output_bytes(o, mirrored, n_folds)) for o in outputs]
    tables = [(o, b, d) for o, b, d in costs if table_shape(o, n_folds) is not None]
    others = [(o, b, d) for o, b, d in costs if table_shape(o, n_folds) is None and b > 0]
    held = sum(b for _, b, _ in tables)
    worst = max(others, key=lambda c: c[1], default=None)
    total = held + (worst[1] if worst is not None else 0)
    named = max(costs, key=lambda c: c[1])
    parts = [d for _, _, d in tables] + ([worst[2]] if worst is not None else [])
    check(
        f"scene {where}: outputs.{named[0].kind}",
        total,
        " and ".join(parts),
        f"Use smaller n_u, n_v{' or fewer h values' * bool(tables)} in the scene's outputs",
    )


def file_sizes(outputs: tuple[Output, ...], n_folds: int, outdir: Path) -> list[tuple[Path, int]]:
    """Estimated size of each CSV table and mesh file a run writes (views stay below ~80 MB, figures small)."""
    out = []
    for o in outputs:
        shape = table_shape(o, n_folds)
        if shape is not None:
            out.append((outdir / f"{o.kind}.csv", shape[0] * shape[1] * CSV_VALUE_BYTES))
        elif isinstance(o, MeshOutput):
            size = file_bytes(o.n_u * o.n_v, o.format, o.mirror, o.fields)
            out.extend((outdir / f"mesh_h{hv.label}.{o.format}", size) for hv in o.h)
    return out

"""The command line's warning before it writes a large file: one stderr line; the file is still written.

``goursat-sym mesh`` estimates its file from the format and the grid
(:func:`goursat_sym.app.export.file_bytes`), ``goursat-sym run`` each CSV
table and mesh file of the scene (:func:`goursat_sym.app.scene.footprint.file_sizes`);
a file estimated above :data:`LARGE_FILE_BYTES` gets a line
``goursat-sym CMD: warning: ...`` naming its size and how to make it smaller.
The estimate never raises: a bad argument, or a request over the memory
budget, is left to the command, which refuses it with its usual error.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TextIO

from ..constants import MESH_FORMATS
from ..errors import GoursatError
from ..runtime.budget import format_bytes
from .export import check_export, file_bytes
from .scene import Scene
from .scene.footprint import check_memory, file_sizes

__all__ = ["LARGE_FILE_BYTES", "warn_large", "warn_mesh", "warn_scene"]

#: Files estimated above this size (bytes) get a warning.
LARGE_FILE_BYTES = 100 * 10**6


def warn_large(cmd: str, files: Iterable[tuple[Path, int]], fix: str, stream: TextIO | None = None) -> int:
    """One line on ``stream`` (stderr) per file above :data:`LARGE_FILE_BYTES`; returns how many."""
    stream = sys.stderr if stream is None else stream
    count = 0
    for path, size in files:
        if size > LARGE_FILE_BYTES:
            print(
                f"goursat-sym {cmd}: warning: {path} will be about {format_bytes(size)} (more than "
                f"{format_bytes(LARGE_FILE_BYTES)}); writing it. {fix}.",
                file=stream,
            )
            count += 1
    return count


def warn_mesh(a: Any) -> int:
    """``goursat-sym mesh``: the file of ``--out`` from ``--n-u``, ``--n-v``, ``--format`` (or the suffix),
    ``--mirror``.
    """
    fmt = str(a.format if a.format is not None else Path(a.out).suffix).lower().lstrip(".")
    if fmt not in MESH_FORMATS:
        return 0
    try:
        n_u, n_v = check_export(a.n_u, a.n_v, fmt, a.mirror, fields=True)
    except GoursatError:  # a bad count, or over the memory budget: the command refuses it
        return 0
    return warn_large(
        "mesh",
        [(Path(a.out), file_bytes(n_u * n_v, fmt, a.mirror, fields=True))],
        "Pass smaller --n-u, --n-v (or a format without point data: ply, stl)",
    )


def warn_scene(scene: Scene, outdir: str | Path) -> int:
    """``goursat-sym run``: the scene's CSV tables and mesh files."""
    try:
        n_folds = len(scene.surface().folds) if scene.output("fold_angles") is not None else 0
        check_memory(scene.outputs, scene.mirrored, n_folds, scene.where)
    except GoursatError:  # a bad scene, or over the memory budget: the run refuses it
        return 0
    return warn_large(
        "run", file_sizes(scene.outputs, n_folds, Path(outdir)), "Use smaller n_u, n_v or fewer h values in the scene"
    )

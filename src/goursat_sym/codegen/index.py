"""The text-key index of the cache: canonical input text -> module file, read without SymPy.

A user surface's module is named by the inputs hash, SHA-256 of the SymPy
form of its expressions (:func:`~goursat_sym.codegen.expression_set.inputs_hash`):
computing it means importing SymPy and parsing.  The model also forms a *text
key* of the input text (the strings as typed, the parameter names, the
generator and parser sources: :mod:`goursat_sym.model.textkey`); the first
process that builds the module records ``text key -> (module file, inputs
hash)`` here, one small JSON file per key in ``<cache>/index/``, written
atomically (concurrent writers write the same bytes).  A later process finds
the module from the text alone.  The module file is still checked (inputs
hash, body hash, versions) before it is used, so a stale or tampered module is
detected as on the SymPy route; a damaged or foreign index entry is ignored
(the SymPy route then rewrites it).  :func:`mark` records, the same way, that
the text of a piece parsed, so that :class:`~goursat_sym.model.piece.Piece`
can keep it unparsed.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from ..atomic import write_atomic
from ..errors import OutputError
from .store import cache_dir, file_status

__all__ = ["Entry", "lookup", "record", "entry_path", "mark", "marked"]

_KEY = re.compile(r"^[0-9a-f]{64}$")

#: (module path, inputs hash, extra facts the model stored with the entry).
Entry = tuple[Path, str, dict[str, Any]]


def entry_path(key: str) -> Path:
    """The index file of ``key``."""
    if not _KEY.match(key):
        raise ValueError(f"text key: expected 64 hexadecimal digits, got {key!r}")
    return cache_dir() / "index" / f"{key}.json"


def lookup(key: str) -> Entry | None:
    """The usable module recorded for ``key``, or None (no entry, a damaged one, or a module not 'ok')."""
    try:
        data = json.loads(entry_path(key).read_text(encoding="utf-8"))
        module, sha, extra = data["module"], data["inputs_sha256"], data.get("extra", {})
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not (isinstance(module, str) and "/" not in module and "\\" not in module and isinstance(sha, str)
            and _KEY.match(sha) and isinstance(extra, dict)):
        return None
    path = cache_dir() / module
    return (path, sha, extra) if file_status(path, sha) == "ok" else None


def record(key: str, module: Path, sha: str, extra: dict[str, Any] | None = None) -> None:
    """Record ``key -> module`` (a file in :func:`cache_dir`); a cache that cannot be written is skipped."""
    if module.parent != cache_dir():
        return
    text = json.dumps({"module": module.name, "inputs_sha256": sha, "extra": extra or {}}, sort_keys=True)
    path = entry_path(key)
    try:
        if path.read_text(encoding="utf-8") == text:
            return
    except (OSError, UnicodeDecodeError):
        pass
    try:
        write_atomic(path, text)
    except OutputError:  # a read-only cache still serves its modules; the next process parses again
        pass


def marked(key: str) -> bool:
    """Whether :func:`mark` recorded ``key`` (an input text that parsed: see :func:`goursat_sym.model.piece.piece_marker`)."""
    try:
        return entry_path(key).read_text(encoding="utf-8") == _MARK
    except (OSError, UnicodeDecodeError, ValueError):
        return False


def mark(key: str) -> None:
    """Record that the input text of ``key`` parsed (skipped when the cache cannot be written)."""
    if marked(key):
        return
    try:
        write_atomic(entry_path(key), _MARK)
    except OutputError:
        pass


_MARK = '{"parsed": true}'

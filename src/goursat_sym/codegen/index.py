"""The text-key index of the cache: canonical input text -> module file, read without SymPy.

A user surface's module is named by the inputs hash, SHA-256 of the SymPy
form of its expressions (:func:`~goursat_sym.codegen.expression_set.inputs_hash`):
computing it means importing SymPy and parsing.  The model also forms a *text
key* of the input text (the strings as typed, the parameter names, the
generator and parser sources: :mod:`goursat_sym.model.textkey`); the first
process that builds the module records ``text key -> (module file, inputs
hash)`` here, one small JSON file per key in ``<cache>/index/``, written
atomically with mode 0600 (concurrent writers write the same bytes).  A later
process finds the module from the text alone.  The entry is checked against
the module's own header before it is used: the module must carry the key
(``# text-key:``) and the entry's inputs hash, and pass the file hash and the
versions, so an entry pointed at another module, a stale or a tampered module
is ignored as if there were none (the SymPy route then rewrites the entry).
The index folder is checked like the rest of the cache
(:func:`goursat_sym.cachedir.check_tree`).  :func:`mark` records, the same way, that
the text of a piece parsed, so that :class:`~goursat_sym.model.piece.Piece`
can keep it unparsed.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from ..atomic import write_atomic
from ..cachedir import FILE_MODE, check_tree, private_dir
from ..errors import OutputError
from .store import cache_dir, header_field, verified_source

__all__ = ["Entry", "lookup", "record", "entry_path", "mark", "marked"]

_KEY = re.compile(r"^[0-9a-f]{64}$")

#: (module path, inputs hash, extra facts the model stored with the entry).
Entry = tuple[Path, str, dict[str, Any]]


def entry_path(key: str) -> Path:
    """The index file of ``key``."""
    if not _KEY.match(key):
        raise ValueError(f"text key: expected 64 hexadecimal digits, got {key!r}")
    return cache_dir() / "index" / f"{key}.json"


def _read(path: Path) -> str:
    check_tree(path.parent)
    return path.read_text(encoding="utf-8")


def _write(path: Path, text: str) -> None:
    """Write an index file privately; a cache that cannot be written is skipped (the next process parses again)."""
    try:
        private_dir(path.parent)
        write_atomic(path, text, mode=FILE_MODE)
    except OutputError:
        pass


def lookup(key: str) -> Entry | None:
    """The usable module recorded for ``key``, or None.

    None for no entry, a damaged one, or one whose module is not 'ok' for
    the entry's inputs hash or does not carry ``key`` in its header.
    """
    try:
        data = json.loads(_read(entry_path(key)))
        module, sha, extra = data["module"], data["inputs_sha256"], data.get("extra", {})
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not (
        isinstance(module, str)
        and "/" not in module
        and "\\" not in module
        and isinstance(sha, str)
        and _KEY.match(sha)
        and isinstance(extra, dict)
    ):
        return None
    path = cache_dir() / module
    source = verified_source(path, sha)
    return (path, sha, extra) if source is not None and header_field(source, "text-key") == key else None


def record(key: str, module: Path, sha: str, extra: dict[str, Any] | None = None) -> None:
    """Record ``key -> module`` (a file in :func:`cache_dir`); a cache that cannot be written is skipped.

    Only what :func:`lookup` would accept is recorded: a module that is 'ok' for ``sha`` and carries ``key``.
    """
    if module.parent != cache_dir():
        return
    source = verified_source(module, sha)
    if source is None or header_field(source, "text-key") != key:
        return
    text = json.dumps({"module": module.name, "inputs_sha256": sha, "extra": extra or {}}, sort_keys=True)
    path = entry_path(key)
    try:
        if _read(path) == text:
            return
    except (OSError, UnicodeDecodeError):
        pass
    _write(path, text)


def marked(key: str) -> bool:
    """Whether :func:`mark` recorded ``key`` (an input text that parsed: see
    :func:`goursat_sym.model.piece.piece_marker`).
    """
    try:
        return _read(entry_path(key)) == _MARK
    except (OSError, UnicodeDecodeError, ValueError):
        return False


def mark(key: str) -> None:
    """Record that the input text of ``key`` parsed (skipped when the cache cannot be written)."""
    if not marked(key):
        _write(entry_path(key), _MARK)


_MARK = '{"parsed": true}'

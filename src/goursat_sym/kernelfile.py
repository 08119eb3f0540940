"""The self-hash of a generated kernel file: one SHA-256 over every byte of the file but its own line.

A generated module (and a family file) carries ``# file-sha256: <hex>`` in its
header, before ``# end-of-header``: the SHA-256 of the file's bytes with that
line (and its newline) left out.  A line added, removed or changed anywhere,
in the header too, changes the digest.  :func:`seal` writes the line,
:func:`verified` checks the bytes: the store checks a file with it before it
is used, and the loader checks the very bytes it executes.  This module
imports no layer.

>>> text = seal("# file-sha256: " + "0" * 64 + "\\n# end-of-header\\nX = 1\\n")
>>> verified(text.encode()) is not None, verified(text.replace("X = 1", "X = 2").encode())
(True, None)
"""

from __future__ import annotations

import hashlib
import re

__all__ = ["FIELD", "END", "PLACEHOLDER", "digest", "verified", "seal"]

#: The header field of the digest.
FIELD = "file-sha256"
#: The line that ends the header.
END = b"\n# end-of-header\n"
#: What a generator writes on the line before :func:`seal` fills it in.
PLACEHOLDER = "0" * 64

_LINE = re.compile(rb"^# file-sha256: ([0-9a-f]{64})\n", re.M)


def _line(data: bytes) -> re.Match[bytes] | None:
    """The one hash line of the header, or None (no header, no line, or more than one)."""
    end = data.find(END)
    if end < 0:
        return None
    hits = list(_LINE.finditer(data, 0, end + 1))
    return hits[0] if len(hits) == 1 else None


def _digest(data: bytes, m: re.Match[bytes]) -> str:
    view = memoryview(data)
    h = hashlib.sha256(view[: m.start()])
    h.update(view[m.end() :])
    return h.hexdigest()


def digest(data: bytes) -> str | None:
    """The SHA-256 of ``data`` without its hash line, or None if the header has not exactly one such line."""
    m = _line(data)
    return None if m is None else _digest(data, m)


def verified(data: bytes) -> str | None:
    """The digest of ``data`` if it equals the one its header records, else None (edited, truncated, foreign)."""
    m = _line(data)
    if m is None:
        return None
    d = _digest(data, m)
    return d if d == m.group(1).decode("ascii") else None


def seal(text: str) -> str:
    """``text`` with its hash line set to the digest of the rest (the line must be there, any 64 hex digits)."""
    data = text.encode("utf-8")
    m = _line(data)
    if m is None:
        raise ValueError(
            f"kernel file text: expected one '# {FIELD}:' line before '# end-of-header', got none or several"
        )
    line = f"# {FIELD}: {_digest(data, m)}\n".encode("ascii")
    return (data[: m.start()] + line + data[m.end() :]).decode("utf-8")

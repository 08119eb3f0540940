"""Compiled code objects of generated modules, kept in the kernel cache folder.

The loader executes the bytes it checked rather than letting the import
system read the file again, so Python's ``__pycache__`` is not used (nor
written into ``generated/`` or site-packages).  Compiling a module's text
costs ~0.1 s (``generated/banana.py``); :func:`code_for` keeps the code
object in ``<cache>/code/`` (folder 0700, files 0600), keyed by the file's
verified SHA-256, its path (the code carries it: Numba's cache and tracebacks
use it) and the interpreter's bytecode version.  Each entry carries the
SHA-256 of its marshalled code; an entry that does not match, or cannot be
read or unmarshalled, is compiled again and rewritten.  A cache that cannot
be written only costs the compile.  Like Numba's cache, this is a kernel
cache artefact: ``PYTHONDONTWRITEBYTECODE`` (which concerns ``__pycache__``)
does not turn it off.
"""

from __future__ import annotations

import hashlib
import importlib.util
import marshal
import os
import sys
from pathlib import Path
from types import CodeType

from ..atomic import write_atomic
from ..cachedir import FILE_MODE, cache_dir, check_tree, private_dir
from ..errors import OutputError

__all__ = ["code_for", "code_path"]

_MAGIC = b"gs-code1"


def code_path(digest: str, path: str | os.PathLike[str]) -> Path:
    """The cache entry of the code of the file ``path`` whose verified SHA-256 is ``digest``."""
    key = "\0".join((digest, os.fspath(path), sys.implementation.cache_tag or "", importlib.util.MAGIC_NUMBER.hex()))
    return cache_dir() / "code" / f"{hashlib.sha256(key.encode()).hexdigest()[:40]}.bin"


def _load(entry: Path) -> CodeType | None:
    try:
        check_tree(entry.parent)
        data = entry.read_bytes()
    except OSError:
        return None
    head, body = data[: len(_MAGIC) + 32], data[len(_MAGIC) + 32 :]
    if head != _MAGIC + hashlib.sha256(body).digest():
        return None
    try:
        code = marshal.loads(body)
    except (ValueError, EOFError, TypeError):
        return None
    return code if isinstance(code, CodeType) else None


def code_for(source: bytes, path: str | os.PathLike[str], digest: str) -> CodeType:
    """The code object of ``source`` (the checked bytes of the file ``path``, SHA-256 ``digest``)."""
    entry = code_path(digest, path)
    code = _load(entry)
    if code is not None:
        return code
    code = compile(source, os.fspath(path), "exec", dont_inherit=True)
    body = marshal.dumps(code)
    try:
        private_dir(entry.parent)
        write_atomic(entry, _MAGIC + hashlib.sha256(body).digest() + body, mode=FILE_MODE)
    except OutputError:
        pass
    return code

"""Kernel files that travel: the loaded modules of some surfaces as bytes, installed into another process's cache.

A worker that shares no file system with the process that planned the work (a Dask cluster)
would otherwise derive every module again, with SymPy.  :func:`bundle_of` reads, on the sending
side, what a set of surfaces has loaded: the main module of each user surface (a built-in's is
in ``generated/``, which ships with the package), every family file attached to a module
(``<stem>_families/<family>.py``), the surface's text-key index entry and its piece markers;
each file with the digest of its ``# file-sha256:`` line (:mod:`goursat_sym.kernelfile`).

:func:`install` runs on arrival: every file must match its digest (else
:class:`~goursat_sym.errors.KernelError`, and nothing is written); each is written into this
process's kernel cache as the cache writes (folders 0700, files 0600, atomically,
:func:`goursat_sym.cachedir.private_dir`) unless an intact file is there already; the index
entries go through :func:`goursat_sym.codegen.index.record`, which accepts an entry only for a
module that carries its key and is usable here.  A surface built afterwards from the same text
(an unpickled one) then finds its module by the text key and loads it with no SymPy; the store
checks every file as always when it is used (inputs hash, SymPy and Numba versions: a worker
running other versions derives its own).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..atomic import write_atomic
from ..cachedir import FILE_MODE, cache_dir, private_dir
from ..codegen import index
from ..codegen.store import family_path, generated_dir, header_field, verified_source
from ..errors import KernelError
from ..kernelfile import verified
from ..kernelspec import FAMILIES

__all__ = ["KernelFile", "IndexEntry", "KernelBundle", "bundle_of", "install"]

#: A file of the bundle, relative to the cache folder: a module, or a family file beside it.
_PATH = re.compile(r"^[A-Za-z0-9_]+\.py$|^[A-Za-z0-9_]+_families/[A-Za-z0-9_]+\.py$")
_KEY = re.compile(r"^[0-9a-f]{64}$")


@dataclass(frozen=True)
class KernelFile:
    """One kernel file: its path relative to the cache folder, its bytes and their ``file-sha256`` digest."""

    path: str
    data: bytes = field(repr=False)
    digest: str


@dataclass(frozen=True)
class IndexEntry:
    """A text-key index entry: the key, the module's file name, its inputs hash, the facts stored with it."""

    key: str
    module: str
    inputs_sha256: str
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class KernelBundle:
    """The kernel files, index entries and piece markers of some surfaces (see the module docstring)."""

    files: tuple[KernelFile, ...] = ()
    entries: tuple[IndexEntry, ...] = ()
    markers: tuple[str, ...] = ()

    @property
    def digest(self) -> str:
        """SHA-256 over the files' paths and digests, the entries and the markers: the bundle's identity."""
        h = hashlib.sha256()
        for f in self.files:
            h.update(f"file {f.path} {f.digest}\n".encode())
        for e in self.entries:
            h.update(f"entry {e.key} {e.module} {e.inputs_sha256} {sorted(e.extra.items())!r}\n".encode())
        for m in self.markers:
            h.update(f"marker {m}\n".encode())
        return h.hexdigest()

    @property
    def size(self) -> int:
        """Bytes of file content carried."""
        return sum(len(f.data) for f in self.files)


def _relative(path: Path, root: Path) -> str | None:
    try:
        rel = path.resolve().relative_to(root.resolve()).as_posix()
    except ValueError:
        return None
    return rel if _PATH.match(rel) else None


def _files_of(surface: Any, root: Path) -> tuple[list[KernelFile], IndexEntry | None, tuple[str, ...]]:
    """The files, index entry and markers of one surface's loaded module (loading it if needed)."""
    mod = surface.kernels.module
    main = Path(mod.__file__ or "")
    data = verified_source(main, None)
    if data is None:  # changed since it was loaded: nothing reliable to send
        return [], None, ()
    sha = header_field(data, "inputs-sha256") or ""
    files = []
    builtin = main.parent == generated_dir()
    if builtin:  # generated/ ships with the package; its family files live in the cache (as loading writes them)
        beside = root / f"{main.stem}_{sha[:16]}.py"
    else:
        beside = main
        rel = _relative(main, root)
        if rel is not None:
            files.append(KernelFile(rel, data, verified(data) or ""))
    own = set(getattr(mod, "FAMILIES", ()))
    for family in FAMILIES:
        if family in own:
            continue
        held = (("libm", family + "_exact"), ("simd", family)) if FAMILIES[family].vectorised else (("libm", family),)
        for part, name in held:
            if getattr(mod, name, None) is None:
                continue
            path = family_path(beside, family, part)
            source = verified_source(path, sha)
            rel = _relative(path, root)
            if source is not None and rel is not None:
                files.append(KernelFile(rel, source, verified(source) or ""))
    kernel_source = getattr(surface, "_kernel_source", None)
    key = getattr(kernel_source, "text_key", None)
    entry = None
    if kernel_source is not None and key and not builtin and not getattr(kernel_source, "builtin", False):
        used = kernel_source.used_params
        entry = IndexEntry(key, main.name, sha, {"used_params": list(used)} if used is not None else {})
    return files, entry, tuple(getattr(kernel_source, "markers", ()))


def bundle_of(surfaces: Iterable[Any]) -> KernelBundle:
    """The kernel files of ``surfaces`` (GoursatSurfaces) as loaded in this process: see the module docstring.

    Only families already attached to a module travel: evaluate what the receiver will evaluate
    once here first, so that every family it needs has been derived and loaded.
    """
    root = cache_dir()
    files: dict[str, KernelFile] = {}
    entries: dict[str, IndexEntry] = {}
    markers: dict[str, None] = {}
    for s in surfaces:
        fs, entry, marks = _files_of(s, root)
        for f in fs:
            files.setdefault(f.path, f)
        if entry is not None:
            entries.setdefault(entry.key, entry)
        markers.update(dict.fromkeys(marks))
    return KernelBundle(tuple(files.values()), tuple(entries.values()), tuple(markers))


_INSTALLED: set[tuple[str, str]] = set()


def _check(bundle: KernelBundle) -> None:
    """KernelError unless every path is a cache file name, every file matches its digest and every key is one."""
    for f in bundle.files:
        if not _PATH.match(f.path):
            raise KernelError(
                f"kernel bundle: expected a kernel file name such as 'surface_<hash>.py', got "
                f"{f.path!r}. Nothing was written; send a bundle made by bundle_of."
            )
        got = verified(f.data)
        if got is None or got != f.digest:
            raise KernelError(
                f"kernel bundle file {f.path}: expected bytes matching their file-sha256 "
                f"{f.digest[:16]}..., got {'other bytes' if got else 'bytes that fail their own hash'}."
                " Nothing was written: the file changed on its way; send it again."
            )
    keys = [e.key for e in bundle.entries] + [e.inputs_sha256 for e in bundle.entries] + list(bundle.markers)
    bad = [k for k in keys if not (isinstance(k, str) and _KEY.match(k))]
    if bad or not all(_PATH.match(e.module) and "/" not in e.module for e in bundle.entries):
        raise KernelError(
            f"kernel bundle: expected 64-digit hexadecimal keys and module file names, got "
            f"{(bad or [e.module for e in bundle.entries])[0]!r}. Send a bundle made by bundle_of."
        )


def install(bundle: KernelBundle) -> int:
    """Write the bundle's files into this process's kernel cache and record its index entries; the files written.

    Checked first, all of it (:class:`~goursat_sym.errors.KernelError` and nothing written if a
    file does not match its digest); an intact file already in the cache is kept.  Done once per
    bundle, cache folder and process.

    Raises
    ------
    KernelError
        A file whose bytes do not match their digest, or a path or key that is not one.
    OutputError
        The cache folder cannot be created or written.
    """
    root = cache_dir()
    memo = (bundle.digest, str(root))
    if memo in _INSTALLED:
        return 0
    _check(bundle)
    written = 0
    for f in bundle.files:
        path = root / f.path
        private_dir(path.parent)
        try:
            old = path.read_bytes()
        except OSError:
            old = None
        if old is not None and verified(old) is not None:
            continue
        write_atomic(path, f.data, mode=FILE_MODE)
        written += 1
    for e in bundle.entries:
        index.record(e.key, root / e.module, e.inputs_sha256, e.extra)
    for key in bundle.markers:
        index.mark(key)
    _INSTALLED.add(memo)
    return written

"""Where generated modules live, whether one may be used, and generating it when it may not.

Built-in surfaces (those with a ``name``) look first in the package's
``goursat_sym.generated`` (the repository's top-level ``generated/``, shipped
inside the wheel); user surfaces live in the kernel cache folder,
:func:`~goursat_sym.cachedir.cache_dir`: ``$GOURSAT_SYM_CACHE`` if set, else
``$XDG_CACHE_HOME/goursat_sym`` or ``~/.cache/goursat_sym``.  A user surface's
module is named by its inputs hash and, when it was given as text, its text
key (``surface_<inputs>_<key>.py``).

Cache policy (docs/architecture.md, "Kernel cache"):

* **Ours alone.**  The cache's folders are created 0700 and its files 0600
  whatever the umask; a folder owned by another user or writable by group or
  others is refused with :class:`~goursat_sym.errors.CacheSecurityError`
  before anything is read from it (:mod:`goursat_sym.cachedir`, once per
  process and folder).
* **Checked before import.**  A file is used only if the SHA-256 of all its
  bytes but its own ``# file-sha256:`` line matches that line
  (:mod:`goursat_sym.kernelfile`: a line added anywhere, in the header too,
  is caught), the inputs hash in its header equals the expression set's and
  the SymPy and Numba that wrote it are the ones running.  The bytes that
  were checked are the bytes executed (:func:`ensure_module_source`,
  :func:`verified_source`; the loader compiles them itself and checks them
  again), so the file cannot change in between.
* **On damage**, a cache file is regenerated; ``generated/`` is never
  rewritten behind the user's back (a
  :class:`~goursat_sym.errors.StaleKernelWarning` names the fix, ``python
  scripts/generate_kernels.py``, and a regenerated copy in the cache is used).
  Numba's own cache (``<cache>/numba/``) is handled by
  :mod:`goursat_sym.runtime.jitcache`: damaged files are removed and compiled
  again, a failed save is a :class:`~goursat_sym.errors.KernelCacheWarning`.

A module file holds the families it was written with (``FAMILIES``); a family
asked for later goes into a file of its own, ``<stem>_families/<family>.py``
beside it (:func:`ensure_family`), checked the same way.  Files are never
appended to: Numba's cache of a module is keyed on the file's content, so
rewriting a module would recompile every family in it.

Nothing here imports SymPy or Numba at import time: the checks of a file
against a known hash (:func:`file_status`) and the versions
(:func:`toolchain`) work without them.
"""

from __future__ import annotations

import os
import re
import sys
from dataclasses import replace
from functools import cache
from importlib import metadata
from pathlib import Path

from ..atomic import write_atomic
from ..cachedir import FILE_MODE, cache_dir, check_tree, private_dir
from ..errors import KernelError, StaleKernelWarning
from ..kernelfile import END, verified
from ..warn import warn
from .expression_set import ExpressionSet, inputs_hash

__all__ = [
    "cache_dir",
    "generated_dir",
    "module_status",
    "file_status",
    "module_path",
    "ensure_module",
    "ensure_module_source",
    "ensure_family",
    "ensure_family_source",
    "family_path",
    "find_builtin",
    "header_field",
    "toolchain",
    "generate",
    "verified_source",
]

_FIELDS = {
    name: re.compile(rf"^# {name}: ([0-9a-f]{{64}})$", re.M) for name in ("inputs-sha256", "file-sha256", "text-key")
}
_TOOLS_RE = re.compile(r"^# sympy (\S+), numba (\S+)$", re.M)


def generated_dir() -> Path:
    """The folder of the built-in modules: the package ``goursat_sym.generated``.

    In a source checkout that is the top-level ``generated/`` (mapped by
    ``pyproject.toml``); in an installed wheel, the copy inside the package.
    """
    from .. import generated

    return Path(next(iter(generated.__path__))).resolve()


def _version(name: str) -> str:
    module = sys.modules.get(name)
    if module is not None and hasattr(module, "__version__"):
        return str(module.__version__)
    return _installed_version(name)


@cache
def _installed_version(name: str) -> str:
    """The version in the package's metadata (read once: ~1 ms, against ~0.3 s to import SymPy)."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:  # pragma: no cover - a source tree without metadata
        return str(__import__(name).__version__)


def toolchain() -> tuple[str, str]:
    """(SymPy version, Numba version) running now (from the package metadata while they are not imported)."""
    return _version("sympy"), _version("numba")


def _header(data: bytes | str) -> str:
    """The header of a module file (the text before ``# end-of-header``), '' if it has none."""
    raw = data.encode("utf-8", "replace") if isinstance(data, str) else data
    head, sep, _ = raw.partition(END)
    return head.decode("utf-8", "replace") + "\n" if sep else ""


def _written_by(head: str) -> tuple[str, str] | None:
    t = _TOOLS_RE.search(head)
    return (t.group(1), t.group(2)) if t else None


def header_field(text: str | bytes, name: str) -> str | None:
    """``inputs-sha256``, ``file-sha256`` or ``text-key`` from a module's header, or None."""
    m = _FIELDS[name].search(_header(text))
    return m.group(1) if m else None


def _status_of(data: bytes, sha: str | None) -> str:
    if verified(data) is None:
        return "corrupt"
    head = _header(data)
    m = _FIELDS["inputs-sha256"].search(head)
    if not m:
        return "corrupt"
    if sha is not None and m.group(1) != sha:
        return "stale"
    if _written_by(head) != toolchain():
        return "toolchain"
    return "ok"


def _read(path: Path) -> bytes | None:
    """The file's bytes; None if missing; b'' if unreadable (counts as corrupt).

    A file in the kernel cache is read only from folders that pass
    :func:`~goursat_sym.cachedir.check_tree`.
    """
    check_tree(path.parent)
    try:
        return path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError:
        return b""


def file_status(path: Path, sha: str | None) -> str:
    """The state of the module file at ``path`` for the inputs hash ``sha`` (None: any), without SymPy.

    'ok'; 'missing'; 'corrupt' (its bytes do not match its ``# file-sha256:``
    line: edited anywhere, header included, truncated, or no valid header);
    'stale' (written for other inputs or by another generator); or
    'toolchain' (written by another SymPy or Numba version than the one
    running, so the text this generator would write may differ).
    """
    data = _read(path)
    return "missing" if data is None else _status_of(data, sha)


def verified_source(path: Path, sha: str | None) -> bytes | None:
    """The bytes of the module file at ``path`` if its state is 'ok' for ``sha``, else None (read once).

    What the loader executes: the bytes that were checked, not the file read again.
    """
    data = _read(path)
    return data if data is not None and _status_of(data, sha) == "ok" else None


def module_status(path: Path, es: ExpressionSet) -> str:
    """The state of the module file at ``path`` for the expression set ``es`` (see :func:`file_status`)."""
    return file_status(path, inputs_hash(es))


def _why(path: Path, status: str) -> str:
    """One sentence on what is wrong with the module at ``path``."""
    if status == "toolchain":
        old = _written_by(_header(_read(path) or b""))
        now = toolchain()
        return (
            f"{path} was written by sympy {old[0] if old else '?'}, numba {old[1] if old else '?'}; this is "
            f"sympy {now[0]}, numba {now[1]}"
        )
    return {
        "stale": f"{path} was generated for other expressions or by another generator",
        "corrupt": f"{path} is corrupt (its bytes do not match its file-sha256: edited, truncated or a line added)",
    }.get(status, f"{path} is {status}")


def module_path(es: ExpressionSet, builtin: bool) -> Path:
    """The cache file for ``es`` (built-ins regenerated there carry their hash in the name)."""
    sha = inputs_hash(es)
    return cache_dir() / (f"{es.name}_{sha[:16]}.py" if builtin else f"{es.name}.py")


def generate(
    es: ExpressionSet, directory: str | os.PathLike[str], filename: str | None = None, part: str = "all"
) -> Path:
    """Write the module for ``es`` (all of ``es.families``) into the cache folder ``directory``, privately.

    The folder is made with :func:`~goursat_sym.cachedir.private_dir` (0700), the file written atomically
    with mode 0600 (:func:`.emit.generate` writes anywhere else, 0644).
    """
    from .emit import module_source

    path = private_dir(directory) / (filename or f"{es.name}.py")
    write_atomic(path, module_source(es, part), mode=FILE_MODE)
    return path


def _fresh(es: ExpressionSet, path: Path, sha: str, part: str = "all") -> bytes:
    """Generate ``es`` at ``path`` and return the bytes read back, checked (concurrent writers write the same)."""
    generate(es, path.parent, filename=path.name, part=part)
    data = verified_source(path, sha)
    if data is None:
        raise KernelError(
            f"kernel module {path}: expected the file just written to pass its checks, got "
            f"{file_status(path, sha)!r}. Another process may be writing it: run again."
        )
    return data


def ensure_module_source(es: ExpressionSet, builtin: bool = False) -> tuple[Path, bytes]:
    """(path, checked bytes) of a usable module for ``es``, generating it into the cache if there is none.

    A usable module may hold fewer families than ``es.families`` (see
    :func:`ensure_family` for the others); a new one is written with
    ``es.families``.  A built-in whose file in ``generated/`` is damaged or
    stale gives a :class:`~goursat_sym.errors.StaleKernelWarning` that names the
    fix, and the cache copy is used (regenerated if needed).
    """
    sha = inputs_hash(es)
    cached = module_path(es, builtin)
    candidates = ([generated_dir() / f"{es.name}.py"] if builtin else []) + [cached]
    for path in candidates:
        data = _read(path)
        status = "missing" if data is None else _status_of(data, sha)
        if status == "ok" and data is not None:
            return path, data
        if builtin and path.parent == generated_dir() and status != "missing":
            warn(
                f"{_why(path, status)}; using a regenerated copy in {cached.parent}. "
                "Run `python scripts/generate_kernels.py` to update generated/.",
                StaleKernelWarning,
            )
    return cached, _fresh(es, cached, sha)


def ensure_module(es: ExpressionSet, builtin: bool = False) -> Path:
    """The path of a usable module for ``es`` (see :func:`ensure_module_source`)."""
    return ensure_module_source(es, builtin)[0]


def family_path(module: Path, family: str, part: str = "libm") -> Path:
    """The file of ``family`` for the module file ``module``: ``<stem>_families/<family>.py`` beside it.

    ``part="simd"``: the file of its vectorised driver, ``<family>_simd.py``.
    """
    return module.parent / f"{module.stem}_families" / f"{family}{'_simd' if part == 'simd' else ''}.py"


def ensure_family_source(es: ExpressionSet, module: Path, family: str, part: str = "libm") -> tuple[Path, bytes]:
    """(path, checked bytes) of the file of one ``family`` of ``es`` beside ``module``, generated if not usable.

    ``part``: ``"libm"`` (the scalar kernels, ``<family>_exact`` and the grid driver; every
    driver of a family that is not vectorised) or ``"simd"`` (the vectorised driver, generated on
    the first call large enough to use it).
    """
    sha = inputs_hash(es)
    path = family_path(module, family, part)
    data = verified_source(path, sha)
    return (path, data) if data is not None else (path, _fresh(replace(es, families=(family,)), path, sha, part))


def ensure_family(es: ExpressionSet, module: Path, family: str, part: str = "libm") -> Path:
    """The usable file of one ``family`` of ``es`` beside ``module`` (see :func:`ensure_family_source`)."""
    return ensure_family_source(es, module, family, part)[0]


#: find_builtin's answers: (path, text key) -> (the bytes it checked, the answer).
_BUILTIN_FOUND: dict[tuple[str, str], tuple[bytes, tuple[Path, str] | None]] = {}


def find_builtin(name: str, text_key: str) -> tuple[Path, str] | None:
    """(path, inputs hash) of ``generated/<name>.py`` if its header carries ``text_key`` and the file is usable.

    The SymPy-free route of a built-in: the text key covers the generator and
    the source the expressions are built from, so a match means the header's
    inputs hash is the one SymPy would compute; the file hash and the versions
    are checked as always.  Anything else: None (the caller takes the SymPy
    route, which warns about a damaged file as :func:`ensure_module` does).

    The file is read on every call; bytes equal to those checked before get the same answer
    without hashing them again (a family's sweep builds thousands of members of one built-in:
    the SHA-256 of its ~0.7 MB was about 0.4 ms per member, the comparison is about 0.03 ms).
    """
    path = generated_dir() / f"{name}.py"
    data = _read(path)
    kept = _BUILTIN_FOUND.get((str(path), text_key))
    if kept is not None and data is not None and kept[0] == data:
        return kept[1]
    found = _found(path, data, text_key)
    if data:
        _BUILTIN_FOUND[(str(path), text_key)] = (data, found)
    return found


def _found(path: Path, data: bytes | None, text_key: str) -> tuple[Path, str] | None:
    if not data or header_field(data, "text-key") != text_key:
        return None
    sha = header_field(data, "inputs-sha256")
    return (path, sha) if sha and _status_of(data, sha) == "ok" else None

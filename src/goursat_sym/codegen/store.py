"""Where generated modules live, whether one is usable, and generating it when it is not.

Built-in surfaces (those with a ``name``) look first in the package's
``goursat_sym.generated`` (the repository's top-level ``generated/``, shipped
inside the wheel); user surfaces live in the user cache directory:
``$GOURSAT_SYM_CACHE`` if set, else ``$XDG_CACHE_HOME/goursat_sym`` or
``~/.cache/goursat_sym``.  A module is used only if the SHA-256 of the
symbolic inputs in its header equals the expression set's, the SHA-256 of its
body matches the header and the SymPy and Numba that wrote it are the ones
running; otherwise it is regenerated in the cache directory (``generated/``
is never rewritten behind the user's back: run
``python scripts/generate_kernels.py`` for that).

A module file holds the families it was written with (``FAMILIES``); a family
asked for later goes into a file of its own, ``<stem>_families/<family>.py``
beside it (:func:`ensure_family`), checked the same way.  Files are never
appended to: Numba's cache of a module is keyed on the file's size and
modification time, so rewriting a module would recompile every family in it.

Nothing here imports SymPy or Numba at import time: the checks of a file
against a known hash (:func:`file_status`) and the versions
(:func:`toolchain`) work without them.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
from dataclasses import replace
from functools import cache
from importlib import metadata
from pathlib import Path

from ..errors import StaleKernelWarning
from ..warn import warn
from .expression_set import ExpressionSet, inputs_hash

__all__ = ["cache_dir", "generated_dir", "module_status", "file_status", "module_path", "ensure_module",
           "ensure_family", "family_path", "find_builtin", "header_field", "toolchain", "generate"]

_SHA_RE = re.compile(r"^# inputs-sha256: ([0-9a-f]{64})$", re.M)
_BODY_RE = re.compile(r"^# body-sha256: ([0-9a-f]{64})$", re.M)
_TEXT_RE = re.compile(r"^# text-key: ([0-9a-f]{64})$", re.M)
_TOOLS_RE = re.compile(r"^# sympy (\S+), numba (\S+)$", re.M)
_END = "\n# end-of-header\n"


def cache_dir() -> Path:
    """Directory of generated modules for user surfaces (and regenerated built-ins)."""
    env = os.environ.get("GOURSAT_SYM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "goursat_sym"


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


def _written_by(text: str) -> tuple[str, str] | None:
    t = _TOOLS_RE.search(text)
    return (t.group(1), t.group(2)) if t else None


def header_field(text: str, name: str) -> str | None:
    """``inputs-sha256``, ``body-sha256`` or ``text-key`` from a module's header, or None."""
    rx = {"inputs-sha256": _SHA_RE, "body-sha256": _BODY_RE, "text-key": _TEXT_RE}[name]
    m = rx.search(text.split(_END, 1)[0] + "\n")
    return m.group(1) if m else None


def _status_of_text(text: str, sha: str | None) -> str:
    m, b = _SHA_RE.search(text), _BODY_RE.search(text)
    if not m or not b:
        return "corrupt"
    if sha is not None and m.group(1) != sha:
        return "stale"
    body = text.split(_END, 1)
    if len(body) != 2 or hashlib.sha256(body[1].encode()).hexdigest() != b.group(1):
        return "corrupt"
    if _written_by(text) != toolchain():
        return "toolchain"
    return "ok"


def _read(path: Path) -> str | None:
    """The file's text; None if missing; '' if unreadable (counts as corrupt)."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError):
        return ""


def file_status(path: Path, sha: str | None) -> str:
    """The state of the module file at ``path`` for the inputs hash ``sha`` (None: any), without SymPy.

    'ok'; 'missing'; 'stale' (written for other inputs or by another
    generator); 'toolchain' (written by another SymPy or Numba version than the
    one running, so the text this generator would write may differ); or
    'corrupt' (no valid header, edited or truncated: the body hash differs).
    """
    text = _read(path)
    return "missing" if text is None else _status_of_text(text, sha)


def module_status(path: Path, es: ExpressionSet) -> str:
    """The state of the module file at ``path`` for the expression set ``es`` (see :func:`file_status`)."""
    return file_status(path, inputs_hash(es))


def _why(path: Path, status: str) -> str:
    """One sentence on what is wrong with the module at ``path``."""
    if status == "toolchain":
        try:
            old = _written_by(path.read_text(encoding="utf-8"))
        except OSError:
            old = None
        now = toolchain()
        return (f"{path} was written by sympy {old[0] if old else '?'}, numba {old[1] if old else '?'}; this is "
                f"sympy {now[0]}, numba {now[1]}")
    return {"stale": f"{path} was generated for other expressions or by another generator",
            "corrupt": f"{path} is corrupt (its body does not match its body-sha256: edited or truncated)"}.get(
        status, f"{path} is {status}")


def module_path(es: ExpressionSet, builtin: bool) -> Path:
    """The cache file for ``es`` (built-ins regenerated there carry their hash in the name)."""
    sha = inputs_hash(es)
    return cache_dir() / (f"{es.name}_{sha[:16]}.py" if builtin else f"{es.name}.py")


def generate(es: ExpressionSet, directory: str | os.PathLike[str], filename: str | None = None) -> Path:
    """Write the module for ``es`` (all of ``es.families``) into ``directory``: :func:`.emit.generate`."""
    from .emit import generate as emit_generate

    return emit_generate(es, directory, filename=filename)


def ensure_module(es: ExpressionSet, builtin: bool = False) -> Path:
    """The path of a usable module for ``es``, generating it into the cache if there is none.

    A usable module may hold fewer families than ``es.families`` (see
    :func:`ensure_family` for the others); a new one is written with
    ``es.families``.  A built-in whose file in ``generated/`` is damaged or
    stale gives a :class:`~goursat_sym.errors.StaleKernelWarning` that names the
    fix, and the cache copy is used (regenerated if needed).
    """
    cached = module_path(es, builtin)
    candidates = ([generated_dir() / f"{es.name}.py"] if builtin else []) + [cached]
    for path in candidates:
        status = module_status(path, es)
        if status == "ok":
            return path
        if builtin and path.parent == generated_dir() and status != "missing":
            warn(
                f"{_why(path, status)}; using a regenerated copy in {cached.parent}. "
                "Run `python scripts/generate_kernels.py` to update generated/.",
                StaleKernelWarning)
    return generate(es, cached.parent, filename=cached.name)


def family_path(module: Path, family: str) -> Path:
    """The file of ``family`` for the module file ``module``: ``<stem>_families/<family>.py`` beside it."""
    return module.parent / f"{module.stem}_families" / f"{family}.py"


def ensure_family(es: ExpressionSet, module: Path, family: str) -> Path:
    """The usable file of one ``family`` of ``es`` beside ``module``, generated (atomically) if it is not."""
    path = family_path(module, family)
    if module_status(path, es) != "ok":
        generate(replace(es, families=(family,)), path.parent, filename=path.name)
    return path


def find_builtin(name: str, text_key: str) -> tuple[Path, str] | None:
    """(path, inputs hash) of ``generated/<name>.py`` if its header carries ``text_key`` and the file is usable.

    The SymPy-free route of a built-in: the text key covers the generator and
    the source the expressions are built from, so a match means the header's
    inputs hash is the one SymPy would compute; the body and the versions are
    checked as always.  Anything else: None (the caller takes the SymPy route,
    which warns about a damaged file as :func:`ensure_module` does).
    """
    path = generated_dir() / f"{name}.py"
    text = _read(path)
    if not text or header_field(text, "text-key") != text_key:
        return None
    sha = header_field(text, "inputs-sha256")
    return (path, sha) if sha and _status_of_text(text, sha) == "ok" else None

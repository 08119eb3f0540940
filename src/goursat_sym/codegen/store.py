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
"""

from __future__ import annotations

import hashlib
import os
import re
import warnings
from pathlib import Path

from ..errors import StaleKernelWarning
from .emit import generate
from .expression_set import ExpressionSet, inputs_hash

__all__ = ["cache_dir", "generated_dir", "module_status", "module_path", "ensure_module", "toolchain"]

_SHA_RE = re.compile(r"^# inputs-sha256: ([0-9a-f]{64})$", re.M)
_BODY_RE = re.compile(r"^# body-sha256: ([0-9a-f]{64})$", re.M)
_TOOLS_RE = re.compile(r"^# sympy (\S+), numba (\S+)$", re.M)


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


def toolchain() -> tuple[str, str]:
    """(SymPy version, Numba version) running now."""
    import numba
    import sympy

    return sympy.__version__, numba.__version__


def _written_by(text: str) -> tuple[str, str] | None:
    t = _TOOLS_RE.search(text)
    return (t.group(1), t.group(2)) if t else None


def module_status(path: Path, es: ExpressionSet) -> str:
    """The state of the module file at ``path`` for the expression set ``es``.

    'ok'; 'missing'; 'stale' (written for other inputs or by another
    generator); 'toolchain' (written by another SymPy or Numba version than the
    one running, so the text this generator would write may differ); or
    'corrupt' (no valid header, edited or truncated: the body hash differs).
    """
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return "missing"
    except (OSError, UnicodeDecodeError):
        return "corrupt"
    m, b = _SHA_RE.search(text), _BODY_RE.search(text)
    if not m or not b:
        return "corrupt"
    if m.group(1) != inputs_hash(es):
        return "stale"
    body = text.split("\n# end-of-header\n", 1)
    if len(body) != 2 or hashlib.sha256(body[1].encode()).hexdigest() != b.group(1):
        return "corrupt"
    if _written_by(text) != toolchain():
        return "toolchain"
    return "ok"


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


def ensure_module(es: ExpressionSet, builtin: bool = False) -> Path:
    """The path of a usable module for ``es``, generating it into the cache if there is none.

    A built-in whose file in ``generated/`` is damaged or stale gives a
    :class:`~goursat_sym.errors.StaleKernelWarning` that names the fix, and the
    cache copy is used (regenerated if needed).
    """
    cached = module_path(es, builtin)
    candidates = ([generated_dir() / f"{es.name}.py"] if builtin else []) + [cached]
    for path in candidates:
        status = module_status(path, es)
        if status == "ok":
            return path
        if builtin and path.parent == generated_dir() and status != "missing":
            warnings.warn(
                f"{_why(path, status)}; using a regenerated copy in {cached.parent}. "
                "Run `python scripts/generate_kernels.py` to update generated/.",
                StaleKernelWarning,
                stacklevel=4,
            )
    return generate(es, cached.parent, filename=cached.name)

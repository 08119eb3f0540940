"""Finding, checking, (re)generating and loading generated kernel modules.

Built-in surfaces (those with a ``name``) look first in the repository's
``generated/`` folder; user surfaces live in the user cache directory:
``$GOURSAT_SYM_CACHE`` if set, else ``$XDG_CACHE_HOME/goursat_sym`` or
``~/.cache/goursat_sym``.  A module is used only if the SHA-256 of the
symbolic inputs in its header equals the surface's and the SHA-256 of its
body matches the header; otherwise it is regenerated in the cache directory
(``generated/`` is never rewritten behind the user's back: run
``python scripts/generate_kernels.py`` for that).

Numba compiles each kernel family on its first call (``cache=True`` keeps
the machine code next to the module), so a caller that only asks for points
never compiles the curvature kernels.  A surface built with
``families=(...)`` gets a module with only those families (a different
inputs hash, so a different file); calling one that was left out raises
:class:`~goursat_sym.errors.KernelError` naming the family and the fix.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import sys
import threading
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from .codegen import ALL_FAMILIES, FAMILIES, ExpressionSet, generate, inputs_hash
from .errors import KernelError, StaleKernelError, StaleKernelWarning

if TYPE_CHECKING:
    from .surface import GoursatSurface

__all__ = ["cache_dir", "generated_dir", "module_status", "load_module", "Kernels", "SHAPE_FAMILIES",
           "normalise_families"]

#: Families every surface needs (its structure, theta, z and points); always generated.
SHAPE_FAMILIES: tuple[str, ...] = ("profile", "theta", "meridian")

#: What asks for each family (for error messages).
_USED_BY = {
    "profile": "every evaluation",
    "theta": "theta(), points(), mesh()",
    "meridian": "z(), points(), mesh(), energies",
    "forms": "first_form()/second_form()/area_element() at h > 0",
    "forms_rest": "first_form(), area_element(), second_form() at h = 0, fold_energy()",
    "curvature": "curvatures() at h > 0",
    "curvature_rest": "curvatures() at h = 0",
    "normal": "normal(), fold_angle() at h > 0",
    "normal_rest": "normal(), fold_angle() at h = 0",
    "bending": "bending_energy(), total_energy()",
    "normal_delta": "fold_energy(), total_energy() with folds",
}

_LOCK = threading.Lock()
_LOADED: dict[str, ModuleType] = {}
_SHA_RE = re.compile(r"^# inputs-sha256: ([0-9a-f]{64})$", re.M)
_MIN_CHUNK = 2 ** 14
_BODY_RE = re.compile(r"^# body-sha256: ([0-9a-f]{64})$", re.M)
_TOOLS_RE = re.compile(r"^# sympy (\S+), numba (\S+)$", re.M)


def cache_dir() -> Path:
    """Directory of generated modules for user surfaces."""
    env = os.environ.get("GOURSAT_SYM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "goursat_sym"


def generated_dir() -> Path:
    """The repository's ``generated/`` folder (built-in surfaces)."""
    return Path(__file__).resolve().parents[2] / "generated"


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
    if _written_by(text) != _toolchain():
        return "toolchain"
    return "ok"


def _toolchain() -> tuple[str, str]:
    import numba
    import sympy

    return sympy.__version__, numba.__version__


def _written_by(text: str) -> tuple[str, str] | None:
    t = _TOOLS_RE.search(text)
    return (t.group(1), t.group(2)) if t else None


def _why(path: Path, status: str) -> str:
    """One sentence on what is wrong with the module at ``path``."""
    if status == "toolchain":
        try:
            old = _written_by(path.read_text(encoding="utf-8"))
        except OSError:
            old = None
        now = _toolchain()
        return (f"{path} was written by sympy {old[0] if old else '?'}, numba {old[1] if old else '?'}; this is "
                f"sympy {now[0]}, numba {now[1]}")
    return {"stale": f"{path} was generated for other expressions or by another generator",
            "corrupt": f"{path} is corrupt (its body does not match its body-sha256: edited or truncated)"}.get(
        status, f"{path} is {status}")


def _import(path: Path, sha: str) -> ModuleType:
    name = f"goursat_sym_generated.{path.stem}_{sha[:12]}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise KernelError(f"kernel module: expected an importable file, got {path}. Delete it to regenerate.")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except Exception as exc:  # pragma: no cover - corrupt file that passed the hash check
        del sys.modules[name]
        raise KernelError(f"kernel module {path}: expected it to import, got {exc!r}. Delete it to regenerate.") from exc
    if getattr(mod, "INPUTS_SHA256", None) != sha:
        raise StaleKernelError(f"kernel module {path}: expected inputs hash {sha}, got another. Delete it to regenerate.")
    return mod


def load_module(es: ExpressionSet, builtin: bool = False) -> ModuleType:
    """Return the loaded kernel module for ``es``, generating it if needed."""
    sha = inputs_hash(es)
    with _LOCK:
        if sha in _LOADED:
            return _LOADED[sha]
        candidates = []
        if builtin:
            candidates.append(generated_dir() / f"{es.name}.py")
        cached = cache_dir() / (f"{es.name}_{sha[:16]}.py" if builtin else f"{es.name}.py")
        candidates.append(cached)
        for path in candidates:
            status = module_status(path, es)
            if status == "ok":
                mod = _import(path, sha)
                break
            if builtin and path.parent == generated_dir() and status != "missing":
                warnings.warn(
                    f"{_why(path, status)}; using a regenerated copy in {cached.parent}. "
                    "Run `python scripts/generate_kernels.py` to update generated/.",
                    StaleKernelWarning,
                    stacklevel=3,
                )
        else:
            path = generate(es, cached.parent, filename=cached.name)
            mod = _import(path, sha)
        _LOADED[sha] = mod
        return mod


def normalise_families(families: object) -> tuple[str, ...]:
    """Known family names in canonical (``codegen.FAMILIES``) order, the shape families added.

    >>> normalise_families(["curvature", "curvature_rest"])
    ('profile', 'theta', 'meridian', 'curvature', 'curvature_rest')
    """
    if isinstance(families, str) or not isinstance(families, (tuple, list, set, frozenset)):
        raise KernelError(
            f"families: expected a sequence of family names such as ('curvature', 'curvature_rest'), got "
            f"{families!r}. Give a tuple of names among {list(ALL_FAMILIES)}, or None for all."
        )
    unknown = sorted(repr(f) for f in families if not (isinstance(f, str) and f in FAMILIES))
    if unknown:
        raise KernelError(
            f"families: expected names among {list(ALL_FAMILIES)}, got unknown {unknown}. "
            "Fix the spelling, or pass families=None for all."
        )
    wanted = set(families) | set(SHAPE_FAMILIES)
    return tuple(f for f in ALL_FAMILIES if f in wanted)


@dataclass(frozen=True)
class Kernels:
    """Typed access to one generated module: arrays in, (n, n_out) arrays out."""

    module: ModuleType

    @classmethod
    def for_surface(cls, surface: GoursatSurface) -> Kernels:
        return cls(load_module(surface.expression_set, builtin=surface.name is not None))

    def outputs(self, family: str) -> tuple[str, ...]:
        return FAMILIES[family].outputs

    @property
    def families(self) -> tuple[str, ...]:
        """The kernel families this module provides."""
        return tuple(getattr(self.module, "FAMILIES", ALL_FAMILIES))

    def _require(self, family: str) -> None:
        available = self.families
        if family in available:
            return
        if family not in FAMILIES:
            raise KernelError(
                f"kernel family: expected one of {list(ALL_FAMILIES)}, got {family!r}. Fix the family name."
            )
        path = getattr(self.module, "__file__", None) or self.module.__name__
        raise KernelError(
            f"kernel family {family!r} (needed by {_USED_BY.get(family, family)}): expected it in the generated "
            f"module, got a module with only {list(available)} ({path}). Build the surface with "
            f"families=None (all families) or add {family!r} to families=...; in a scene, request an output "
            "that needs it."
        )

    def grid(self, family: str, params: np.ndarray, pid: np.ndarray, u: np.ndarray, v: np.ndarray, h: float,
             eps: np.ndarray) -> np.ndarray:
        """``family`` on the tensor grid u x v (u-only work once per u); shape (len(u) * len(v), n_outputs)."""
        self._require(family)
        driver = getattr(self.module, family + "_grid", None)
        if driver is None:
            raise KernelError(
                f"kernel family {family!r}: expected a tensor-grid driver, got none (only the families in "
                "codegen.GRID_FAMILIES have one). Call the pointwise driver kernels(family, ...) instead."
            )
        fam = FAMILIES[family]
        uu = np.ascontiguousarray(u, dtype=np.float64)
        vv = np.ascontiguousarray(v, dtype=np.float64)
        out = np.empty((uu.size * vv.size, len(fam.outputs)), dtype=np.float64)
        driver(np.ascontiguousarray(pid, dtype=np.int64), uu, vv, float(h), np.ascontiguousarray(eps, dtype=np.float64),
               params, out)
        return out

    def __call__(self, family: str, params: np.ndarray, *args: np.ndarray, pid: np.ndarray | None = None,
                 threads: int = 1) -> np.ndarray:
        """Run the driver of ``family`` on 1-D arrays of length n; returns shape (n, n_outputs).

        ``threads > 1`` splits the points into that many contiguous chunks run
        on a thread pool (the drivers are compiled ``nogil=True``); the result
        is bit-identical to ``threads=1``.  Below 2 ** 14 points per thread the
        pool's start-up costs more than it saves, so fewer threads are used.
        """
        self._require(family)
        if not isinstance(threads, (int, np.integer)) or isinstance(threads, bool) or threads < 1:
            raise KernelError(f"threads: expected a positive integer, got {threads!r}. Pass threads=1 (default) "
                              f"or up to os.cpu_count() = {os.cpu_count()}.")
        fam = FAMILIES[family]
        arrays = [np.ascontiguousarray(a, dtype=np.float64).reshape(-1) for a in args]
        n = arrays[0].shape[0]
        out = np.empty((n, len(fam.outputs)), dtype=np.float64)
        fn = getattr(self.module, family)
        if fam.axis != "v":
            assert pid is not None
            arrays.insert(0, np.ascontiguousarray(pid, dtype=np.int64).reshape(-1))
        chunks = max(1, min(int(threads), n // _MIN_CHUNK))
        if chunks == 1:
            fn(*arrays, params, out)
            return out
        edges = np.linspace(0, n, chunks + 1).astype(np.int64)
        with ThreadPoolExecutor(max_workers=chunks) as pool:
            jobs = [pool.submit(fn, *(a[lo:hi] for a in arrays), params, out[lo:hi])
                    for lo, hi in zip(edges[:-1], edges[1:])]
            for job in jobs:
                job.result()
        return out

"""Finding or generating the kernel module of an expression set, and importing it (once per process).

The model joins the two halves: :mod:`goursat_sym.codegen.store` finds a
usable file or generates one and hands over the bytes it checked,
:mod:`goursat_sym.runtime.loader` executes those bytes.

Two ways in:

* :func:`load_module` (``goursat-sym generate``, scripts): every family of the
  expression set, generated now where missing;
* :class:`SurfaceKernels` (what a :class:`~.surface.GoursatSurface` uses): the
  module file found from the input text (no SymPy), or generated with the shape
  families only (profile, theta, meridian); any other family is derived,
  written into a file of its own and compiled when a call first needs it
  (:meth:`SurfaceKernels.provide`).  Slow steps show a progress line
  (:mod:`goursat_sym.progress`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType
from typing import Any

from ..codegen import index
from ..codegen.expression_set import ExpressionSet, chain_inputs_hash, inputs_hash
from ..codegen.store import (
    cache_dir,
    ensure_family_source,
    ensure_module_source,
    family_path,
    file_status,
    generated_dir,
    verified_source,
)
from ..errors import KernelError, StaleKernelWarning
from ..kernelspec import FAMILIES, GRID_FAMILIES, SHAPE_FAMILIES
from ..progress import stage
from ..runtime.loader import import_family_module, import_kernel_module, loaded_module
from ..warn import warn

__all__ = ["load_module", "SurfaceKernels", "jet_kernels_module"]

_LOCK = threading.RLock()


def _pieces(n: int) -> str:
    return f"{n} piece{'s' if n != 1 else ''}"


def _load_main(es: ExpressionSet, builtin: bool) -> ModuleType:
    sha = inputs_hash(es)
    mod = loaded_module(sha)
    if mod is not None:
        return mod
    with _LOCK:
        mod = loaded_module(sha)
        if mod is None:
            with stage(f"deriving {', '.join(es.families)} kernels for {es.name} ({_pieces(len(es.pieces))})"):
                path, source = ensure_module_source(es, builtin=builtin)
            mod = import_kernel_module(path, sha, source=source)
        return mod


def _family_file(mod: ModuleType, family: str, es: Callable[[], ExpressionSet], sha: str, part: str) -> ModuleType:
    """The module of ``family``'s file (``part``: "libm" or "simd"), derived and written first if not usable."""
    main = Path(mod.__file__ or "")
    if main.parent == generated_dir():  # generated/ is never written: family files go to the cache
        main = cache_dir() / f"{main.stem}_{sha[:16]}.py"
    path = family_path(main, family, part)
    source = verified_source(path, sha)
    if source is None:
        full = es()
        what = f"{family} kernels" if part == "libm" else f"vectorised {family} loops"
        with stage(f"deriving {what} for {full.name} ({_pieces(len(full.pieces))})"):
            path, source = ensure_family_source(full, main, family, part)
    return import_family_module(path, sha, family, source=source, part=part)


def _attach(mod: ModuleType, family: str, es: Callable[[], ExpressionSet], sha: str) -> None:
    """Load ``family``'s libm part (its scalar kernels, ``_exact`` and grid drivers) from its own file onto ``mod``.

    A vectorised family's driver ``<family>`` lives in a file of its own (:func:`_attach_simd`),
    derived on the first call large enough to use it.
    """
    with _LOCK:
        if getattr(mod, family + "_exact", None) is not None:
            return
        fmod = _family_file(mod, family, es, sha, "libm")
        columns = getattr(fmod, "OUTPUTS", {})
        if family in columns:  # a sensitivity family's columns depend on the parameters
            merged = {**getattr(mod, "OUTPUTS", {}), family: columns[family]}
            mod.OUTPUTS = merged  # type: ignore[attr-defined]  # a module attribute
        if family in GRID_FAMILIES:
            setattr(mod, family + "_grid", fmod.__dict__[family + "_grid"])
            if family + "_grid_np" in fmod.__dict__:  # its array twin (none where a term has no NumPy form)
                setattr(mod, family + "_grid_np", fmod.__dict__[family + "_grid_np"])
        if not FAMILIES[family].vectorised:
            setattr(mod, family, fmod.__dict__[family])
        setattr(mod, family + "_exact", fmod.__dict__[family + "_exact"])  # last: its presence means "attached"


def _attach_simd(mod: ModuleType, family: str, es: Callable[[], ExpressionSet], sha: str) -> None:
    """Load the vectorised driver ``<family>`` of a vectorised family from its own file onto ``mod``."""
    with _LOCK:
        if getattr(mod, family, None) is None:
            setattr(mod, family, _family_file(mod, family, es, sha, "simd").__dict__[family])


def jet_kernels_module() -> ModuleType:
    """The surface-independent jet kernels (:mod:`goursat_sym.runtime.jet_chain`), imported once.

    ``generated/jet_kernels.py`` when it is usable (no SymPy: its inputs hash is computed from the
    generator's source and the declarations); otherwise a copy in the kernel cache, derived there
    once (SymPy, tens of seconds) after a :class:`~goursat_sym.errors.StaleKernelWarning` naming
    the fix.
    """
    sha = chain_inputs_hash()
    mod = loaded_module(sha)
    if mod is not None:
        return mod
    with _LOCK:
        mod = loaded_module(sha)
        if mod is not None:
            return mod
        shipped = generated_dir() / "jet_kernels.py"
        cached = cache_dir() / f"jet_kernels_{sha[:16]}.py"
        source = verified_source(shipped, sha)
        if source is not None:
            return import_kernel_module(shipped, sha, source=source)
        status = file_status(shipped, sha)
        if status != "missing":
            warn(
                f"{shipped} is {status} for this generator; using a copy in {cached.parent} (derived there once). "
                "Run `python scripts/generate_kernels.py` to update generated/.",
                StaleKernelWarning,
            )
        source = verified_source(cached, sha)
        if source is not None:
            return import_kernel_module(cached, sha, source=source)
        from ..cachedir import FILE_MODE, private_dir
        from ..codegen.jet_kernels import generate

        with stage("deriving the shared gradient kernels in the jets (once per installation)"):
            generate(private_dir(cached.parent), filename=cached.name, mode=FILE_MODE)
        source = verified_source(cached, sha)
        if source is None:  # pragma: no cover - another process rewrote it between the write and the read
            raise KernelError(f"{cached}: expected the file just written to pass its checks, got another. Run again.")
        return import_kernel_module(cached, sha, source=source)


def load_module(es: ExpressionSet, builtin: bool = False) -> ModuleType:
    """The loaded kernel module for ``es`` with every family of ``es.families``, generated first where missing."""
    mod = _load_main(es, builtin)
    for family in es.families:
        _attach(mod, family, lambda: es, inputs_hash(es))
        if FAMILIES[family].vectorised:
            _attach_simd(mod, family, lambda: es, inputs_hash(es))
    return mod


@dataclass
class SurfaceKernels:
    """The kernel module of one surface, loaded on first use, families added as calls need them.

    Attributes
    ----------
    expressions : callable
        The surface's expression set (parses: SymPy), called only when something
        must be generated.
    builtin : bool
        Whether the surface is a built-in (``generated/`` first).
    known : (path, inputs hash), optional
        The module file found from the text key (no SymPy needed to load it).
    text_key : str, optional
        Recorded in the cache index once the module is known (user surfaces).
    markers : tuple of str
        Piece markers recorded with it (:func:`goursat_sym.model.piece.piece_marker`).
    used_params : list of str, optional
        The parameters some expression uses (user surfaces), recorded in the index entry.
    """

    expressions: Callable[[], ExpressionSet]
    builtin: bool
    known: tuple[Path, str] | None = None
    text_key: str | None = None
    markers: tuple[str, ...] = ()
    used_params: list[str] | None = None
    _module: ModuleType | None = field(default=None, repr=False)
    _sha: str = field(default="", repr=False)

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_module": None}

    @property
    def module(self) -> ModuleType:
        """The main module (shape families and whatever else its file holds), imported once."""
        if self._module is None:
            with _LOCK:
                if self._module is None:
                    self._module, self._sha = self._load()
        return self._module

    def _load(self) -> tuple[ModuleType, str]:
        if self.known is not None:
            path, sha = self.known
            mod = loaded_module(sha)
            source = None if mod is not None else verified_source(path, sha)
            if source is not None:
                mod = import_kernel_module(path, sha, source=source)
            if mod is not None:
                return mod, sha
            # the file changed since the text key found it: the SymPy route below
        es = self.expressions()
        sha = inputs_hash(es)
        mod = loaded_module(sha) or _load_main(replace(es, families=SHAPE_FAMILIES), self.builtin)
        if self.text_key is not None and not self.builtin:
            used = self.used_params
            index.record(
                self.text_key, Path(mod.__file__ or ""), sha, {"used_params": used} if used is not None else None
            )
            for key in self.markers:
                index.mark(key)
        return mod, sha

    def provide(self, family: str, simd: bool = False) -> None:
        """Make ``family``'s libm drivers (``simd``: its vectorised driver) available on the module.

        From its file, or derived and written first.
        """
        mod = self.module
        if simd:
            _attach_simd(mod, family, self.expressions, self._sha)
        else:
            _attach(mod, family, self.expressions, self._sha)

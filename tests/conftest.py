"""Shared surfaces (one kernel module each, compiled once per test session), and the suite's own rules.

* The surfaces below are session fixtures: a test that needs one of them takes the fixture instead
  of spelling the surface again (another spelling of the same text is another kernel module to
  generate and compile, about a minute of a cold run).
* :func:`seed_builtin_numba` fills a new kernel cache with this run's compiled runtime and built-in
  kernels: for a test of a new process whose subject is not the first compile.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

import goursat_sym as gs
from goursat_sym.errors import RestShapeWarning
from goursat_sym.model.families import banana_surface

#: Torus-like profile with U3 != 0 and one fold (no tangency point on [0, 2]).
FOLD_U3 = dict(
    U1="2 + cos(u)",
    U2="sin(u)",
    U3="0.3*u",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
)
#: Circle offset from the axis: w = 1 + 1.5 cos(u) vanishes at u* = acos(-2/3) ~ 2.3005.
TANGENT = dict(U1="1.5 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 3.0), v_range=(-1.0, 1.0))


@pytest.fixture(scope="session")
def fold_u3() -> gs.GoursatSurface:
    return gs.GoursatSurface(**FOLD_U3)


@pytest.fixture(scope="session")
def plain() -> gs.GoursatSurface:
    """Same profile, U3 = 0, no fold."""
    kw = dict(FOLD_U3, U3=0, folds=())
    return gs.GoursatSurface(**kw)


@pytest.fixture(scope="session")
def tangent() -> gs.GoursatSurface:
    """No fold at the tangency point on purpose (the sqrt(h) layer of an unfolded zero of w)."""
    with pytest.warns(RestShapeWarning, match="2.300523983"):
        return gs.GoursatSurface(**TANGENT)


@pytest.fixture(scope="session")
def banana() -> gs.GoursatSurface:
    """Three-arc banana (Fig. 3 parameters with alpha2 = 0.5), fold at the second tangency point."""
    s = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    return banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, folds=(s.tangency_points()[1],))


# ------------------------------------------------------------------ Numba's cache of the built-ins
def _builtin_numba_folders() -> list[str]:
    """The folders under ``<cache>/numba`` of the runtime's functions and of the built-in modules (fixed paths)."""
    from goursat_sym import runtime
    from goursat_sym.codegen.store import generated_dir
    from goursat_sym.runtime.jitcache import KernelCacheLocator

    folders = (Path(runtime.__file__).parent, generated_dir())
    return [KernelCacheLocator.get_suitable_cache_subpath(str(d / "x.py")) for d in folders]


@pytest.fixture(scope="session")
def seed_builtin_numba() -> Callable[[Path], None]:
    """``seed(cache)``: copy this run's Numba cache of the runtime and the built-in modules into a new kernel cache.

    For a test that starts a process on an empty cache to check what it imports, finds or writes, not
    how it compiles: the process then loads the machine code instead of compiling it again (10-15 s
    of CPU each).  Call what the process will call in the test first (the same kernels, the same
    argument types), so that this run's cache holds it.  Nothing else is copied: the modules, the
    text-key index and the compiled code objects are the process's to find or write.  A test about
    the cold path (a first compile, Numba's cache files) keeps its cache empty.
    """
    from goursat_sym.runtime.jitcache import numba_dir

    def seed(cache: Path) -> None:
        cache.mkdir(mode=0o700, parents=True, exist_ok=True)
        (cache / "numba").mkdir(mode=0o700, exist_ok=True)
        for name in _builtin_numba_folders():
            if (numba_dir() / name).is_dir():  # Numba's files only, not a half-written one (``<file>.tmp.<id>``)
                shutil.copytree(numba_dir() / name, cache / "numba" / name, ignore=shutil.ignore_patterns("*.tmp.*"))

    return seed

"""Shared surfaces (one kernel module each, compiled once per test session), and the suite's own rules.

* The surfaces below are session fixtures: a test that needs one of them takes the fixture instead
  of spelling the surface again (another spelling of the same text is another kernel module to
  generate and compile, about a minute of a cold run).
* :func:`seed_builtin_numba` fills a new kernel cache with this run's compiled runtime and built-in
  kernels: for a test of a new process whose subject is not the first compile.
* :data:`LONGEST`: the longest tests, handed to the xdist workers first (see
  :func:`pytest_collection_modifyitems`).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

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


# ------------------------------------------------------------------ the order of a parallel run
#: What pytest-xdist hands out first, longest first: a test id (the test alone, every parameter if the id has
#: none) or a test file (its tests together).  Measured CPU seconds of a cold run, in CONTRIBUTING.md; a test
#: started last that runs a minute is a minute with one core idle.  Names no longer collected are ignored.
LONGEST: tuple[str, ...] = (
    "tests/test_bench.py::test_bench_script_quick_writes_the_document",
    "tests/test_jet_chain.py::test_own_gradient_kernels_replace_the_shared_ones_with_equal_values",
    "tests/test_figures.py::test_reproduce_figures_full",
    "tests/test_cli.py::test_every_builtin_scene_runs_and_every_design_optimizes",
    "tests/test_jet_chain.py::test_chained_families_equal_kernels_generated_for_the_surface",
    "tests/test_reliability.py::test_builtin_problems_warn_with_the_fix",
    "tests/test_simd_accuracy.py::test_vectorised_driver_matches_libm_kernel_or_mpmath",
    "tests/test_bad_input_fuzz.py::test_fuzz_fast",
    "tests/test_jet_chain.py::test_a_banana_gradient_in_a_fresh_cache_derives_nothing",
    "tests/test_gradients_energy.py::test_one_point_of_the_sensitivity_kernels_against_30_digit_mpmath",
    "tests/test_bench.py::test_bench_kernels_script_quick",
    "tests/test_design_banana.py::test_builtin_design_scene_is_a_kkt_point_whose_constraints_hold",
    "tests/test_force.py::test_kernels_against_40_digit_mpmath",
    "tests/test_sweep_family.py::test_dask_workers_without_the_cache_never_import_sympy",
    "tests/test_reliability.py::test_four_processes_generate_and_compile_the_same_module",
    "tests/test_design_family.py::test_two_parameters_with_an_equality_is_a_kkt_point_and_a_lagrange_point",
    "tests/test_bad_input_fuzz.py::test_fuzz_slow",
    "tests/test_bench.py::test_lambdified_peers_agree_with_the_compiled_integrands",
    "tests/test_force.py::test_gradient_families_are_generated_only_when_a_force_is_asked",
    "tests/test_startup.py::test_a_user_surface_found_by_its_text_needs_no_sympy_and_gives_the_same_numbers",
    "tests/test_properties.py::test_no_silent_nan",
    "tests/test_cubature_tiers.py::test_energies_are_the_same_in_both_tiers",
    "tests/test_families.py::test_a_user_surface_member_is_with_params_and_its_energy_gradient_is_exact",
    "tests/test_cache_security.py::test_damaged_numba_cache_files_are_removed_and_compiled_again",
    "tests/test_cache_security.py::test_read_only_home_and_site_packages_do_not_matter",
    "tests/test_startup.py::test_a_builtin_banana_energy_imports_no_sympy_nor_scipy_optimize",
    "tests/test_bench.py::test_bench_scene_cost_script_measures_a_user_surface",
    "tests/test_jet_chain.py::test_a_new_surface_generates_only_its_jet_families",
    "tests/test_startup.py::test_the_cli_shows_each_slow_step_on_a_terminal_and_is_quiet_otherwise",
    "tests/test_startup.py::test_a_tampered_module_or_index_entry_found_by_text_is_not_used",
    "tests/test_startup.py::test_quickstart_says_whether_the_cache_was_warm",
    "tests/test_sweep_family.py::test_an_unpickled_surface_finds_the_shipped_module_without_sympy",
    # whole files, the heaviest first
    "tests/test_codegen.py",
    "tests/test_force.py",
    "tests/test_fit.py",
    "tests/test_simd_accuracy.py",
    "tests/test_energy_reference.py",
    "tests/test_gradients_energy.py",
    "tests/test_jet_chain.py",
    "tests/test_design_banana.py",
    "tests/test_cache_security.py",
    "tests/test_error_catalogue.py",
    "tests/test_sweep_family.py",
    "tests/test_startup.py",
    "tests/test_reliability.py",
    "tests/test_design_family.py",
    "tests/test_memory_budget.py",
    "tests/test_rest_shape.py",
    "tests/test_nonsmooth.py",
    "tests/test_scene.py",
)


#: Tests of :data:`LONGEST` whose parameters share a module fixture that costs more than a case (the first
#: case derives what the others find): one work unit, all its cases on one worker, instead of one unit a case.
TOGETHER: frozenset[str] = frozenset({"tests/test_reliability.py::test_builtin_problems_warn_with_the_fix"})


def _rank(nodeid: str) -> int:
    """Position of a test in :data:`LONGEST` (its id, its id without parameters, or its file), else after all."""
    for key in (nodeid, nodeid.split("[", 1)[0], nodeid.split("::", 1)[0]):
        if key in _RANKS:
            return _RANKS[key]
    return len(_RANKS)


_RANKS = {name: i for i, name in enumerate(LONGEST)}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """In a pytest-xdist worker: the tests of :data:`LONGEST` first, in its order (the rest keeps its order)."""
    if hasattr(config, "workerinput"):
        items.sort(key=lambda item: _rank(item.nodeid))


def pytest_xdist_make_scheduler(config: pytest.Config, log: Any) -> Any:
    """``-n N`` (``--dist load``): whole test files to one worker at a time, the tests of :data:`LONGEST` alone first.

    A file's module fixtures are then set up once, by one worker, and the long tests do not meet at the end
    of the run.  Another ``--dist`` is pytest-xdist's own.
    """
    if config.getvalue("dist") != "load":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class LongestFirst(LoadScopeScheduling):
        """Work units in the collection's order (the workers sort it: :func:`pytest_collection_modifyitems`)."""

        def __init__(self, config: pytest.Config, log: Any = None) -> None:
            super().__init__(config, log)
            config.option.loadscopereorder = False  # keep that order (xdist would sort by the number of tests)

        def _split_scope(self, nodeid: str) -> str:
            key = nodeid.split("[", 1)[0]
            if key in TOGETHER:
                return key
            return nodeid if nodeid in _RANKS or key in _RANKS else nodeid.split("::", 1)[0]

    return LongestFirst(config, log)

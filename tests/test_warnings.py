"""Warnings: each once, at the caller's line, in the words of the surface at hand.

API warnings name the file and line of the call that led to them, whatever the path inside
the package; the command line prints each once, as one line without a source, and not at
all with ``--quiet``; the test run's kernel cache is never the user's.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import threading
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app.cli import main
from goursat_sym.app.scene import parse_scene
from goursat_sym.codegen.store import cache_dir
from goursat_sym.errors import (
    AccuracyWarning,
    DivergenceWarning,
    RestShapeWarning,
    StaleKernelWarning,
    UnusedParameterWarning,
)
from goursat_sym.runtime.meridian import flat_at
from goursat_sym.warn import warn

#: The surfaces of conftest.py: a fold, no zero of w; a zero of w at u* = acos(-2/3) ~ 2.3005 and no fold there.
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
TANGENT = dict(U1="1.5 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 3.0), v_range=(-1.0, 1.0))
#: The tangent surface as a scene: one RestShapeWarning (the zero of w at u = 2.3005 is not folded).
TANGENT_SCENE = """
[surface]
U1 = "1.5 + cos(u)"
U2 = "sin(u)"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0, 3]
v_range = [-1, 1]
[outputs]
points = {h = [0.0, 0.1], n_u = 4, n_v = 4}
"""


def _here() -> int:
    """The line number of the caller."""
    return sys._getframe(1).f_lineno


def _warned(category: type[Warning], call: Callable[[], object]) -> warnings.WarningMessage:
    """The one warning of ``category`` that ``call()`` gives (every warning recorded, none filtered)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call()
    hits = [w for w in caught if issubclass(w.category, category)]
    assert len(hits) == 1, [str(w.message) for w in caught]
    return hits[0]


# ------------------------------------------------------------------ the caller's line
def test_rest_shape_warning_points_at_the_construction() -> None:
    w = _warned(RestShapeWarning, lambda: gs.GoursatSurface(**TANGENT))
    assert (w.filename, w.lineno) == (__file__, _here() - 1)
    assert "2.300523983" in str(w.message)


def test_unused_parameter_warning_points_at_the_construction() -> None:
    w = _warned(UnusedParameterWarning, lambda: gs.GoursatSurface(**FOLD_U3, params={"zz": 1.0}))
    assert (w.filename, w.lineno) == (__file__, _here() - 1)
    assert "['zz']" in str(w.message)


def test_with_params_warns_at_its_own_call() -> None:
    """A copy made by with_params (through dataclasses.replace) is checked again: the warning names that line."""
    kw = dict(TANGENT, U1="a + cos(u)", params={"a": 1.5})
    with pytest.warns(RestShapeWarning):
        s = gs.GoursatSurface(**kw)
    w = _warned(RestShapeWarning, lambda: s.with_params(a=1.6))
    assert (w.filename, w.lineno) == (__file__, _here() - 1)


def test_divergence_warnings_point_at_the_call(plain: gs.GoursatSurface, tangent: gs.GoursatSurface) -> None:
    """Each method reaches the runtime at its own depth (total_energy through bending_energy): the same line."""
    for call in (lambda: plain.bending_energy(plain.h_max), lambda: plain.total_energy(plain.h_max)):
        w = _warned(DivergenceWarning, call)
        assert (w.filename, w.lineno) == (__file__, _here() - 2)
    for call in (lambda: tangent.actuation_force(0.0, rtol=1e-6), lambda: tangent.bending_force(0.0, rtol=1e-6)):
        w = _warned(DivergenceWarning, call)
        assert (w.filename, w.lineno) == (__file__, _here() - 2)
        assert "h^(-1/2)" in str(w.message)


def test_accuracy_warning_points_at_the_call(plain: gs.GoursatSurface) -> None:
    h = plain.h_max * (1 - 1e-12)  # the density next to the v ends is known to ~1e-4: rtol 1e-8 cannot be met
    w = _warned(AccuracyWarning, lambda: plain.bending_energy(h, rtol=1e-8))
    assert (w.filename, w.lineno) == (__file__, _here() - 1)
    assert "not reached" in str(w.message)


def test_stale_kernel_warning_points_at_the_call(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A damaged copy of a committed module (another SymPy in its header): the warning names the banana's line,
    not the loader deep under its domain checks."""
    import sympy

    from goursat_sym.codegen import store
    from goursat_sym.kernelfile import seal
    from goursat_sym.runtime import loader

    gen = tmp_path / "generated"
    gen.mkdir()
    text = (store.generated_dir() / "banana_circle.py").read_text()
    # another SymPy's module, sealed (its file hash matches), so the warning is about the version
    (gen / "banana_circle.py").write_text(seal(text.replace(f"# sympy {sympy.__version__},", "# sympy 1.12,", 1)))

    class Regenerated(Exception):
        pass

    def regenerate(*args: object, **kwargs: object) -> Path:
        raise Regenerated  # the copy the warning announces: not needed here

    monkeypatch.setattr(store, "generated_dir", lambda: gen)
    monkeypatch.setattr(store, "generate", regenerate)
    monkeypatch.setattr(loader, "_LOADED", {})
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path / "cache"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(Regenerated):
            gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")
        line = _here() - 1
    (w,) = [w for w in caught if issubclass(w.category, StaleKernelWarning)]
    assert (w.filename, w.lineno) == (__file__, line)
    assert "sympy 1.12" in str(w.message) and "generate_kernels.py" in str(w.message)


def test_scene_warns_once_at_the_parse_line() -> None:
    """The parser builds the surface and the scene derives its others from it: one warning, not one per build."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = _here() + 1
        scene = parse_scene(TANGENT_SCENE, name="tangent")
        restricted, full = scene.surface(), scene.surface(all_families=True)
    hits = [w for w in caught if issubclass(w.category, RestShapeWarning)]
    assert [(w.filename, w.lineno) for w in hits] == [(__file__, line)]
    assert restricted.families == ("profile", "theta", "meridian") and full.families is None
    assert restricted.expression_set.families == ("profile", "theta", "meridian")
    assert restricted.h_max == full.h_max == pytest.approx(4 / math.tan(1.0) ** 2, rel=1e-12)
    assert np.array_equal(restricted.points(1.0, 0.5, 0.1), full.points(1.0, 0.5, 0.1))


def test_no_frame_outside_the_package_falls_back_to_the_site() -> None:
    """Raised in a thread that only package code runs in: attributed to where it was raised, not to threading."""
    space = {"__name__": "goursat_sym._probe", "warn": warn}
    exec(compile("def site():\n    warn('from a worker', UserWarning)\n", "<probe>", "exec"), space)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t = threading.Thread(target=space["site"])
        t.start()
        t.join()
    assert [(w.filename, w.lineno) for w in caught] == [("<probe>", 2)]


def test_numpy_runtime_warnings_in_package_code_stay_errors() -> None:
    """pyproject's error::RuntimeWarning:goursat_sym.* still turns NumPy's overflow in package code into an error."""
    space = {"__name__": "goursat_sym._probe", "np": np}
    exec(compile("def f():\n    return np.exp(np.array([1000.0]))\n", "<probe>", "exec"), space)
    with pytest.raises(RuntimeWarning, match="overflow"):
        space["f"]()


# ------------------------------------------------------------------ the words of the surface
def test_divergence_message_speaks_of_the_surface_at_hand(plain: gs.GoursatSurface) -> None:
    msg = str(_warned(DivergenceWarning, lambda: plain.bending_energy(plain.h_max)).message)
    assert "banana" not in msg and "v0" not in msg
    assert "v = -1 and v = 1" in msg and "v_range=(-1.0, 1.0)" in msg and repr(plain.h_max) in msg


def test_flat_at_names_the_end_that_reaches_h_max(plain: gs.GoursatSurface) -> None:
    """V1 = cos v, V2 = 2 sin v: V2'^2 / V1'^2 = 4 cot^2 v, smallest at the end farther from 0."""
    c = plain.compiled
    for v_range, ends in [((-1.0, 0.5), (-1.0,)), ((-0.5, 1.0), (1.0,)), ((-1.0, 1.0), (-1.0, 1.0))]:
        hm = min(4 / math.tan(abs(v)) ** 2 for v in v_range)
        assert flat_at(c.kernels, c.param_values, v_range, hm) == ends


# ------------------------------------------------------------------ the command line
def _scene_file(tmp_path: Path, extra: str = "") -> str:
    path = tmp_path / "tangent.toml"
    path.write_text(TANGENT_SCENE.replace("v_range = [-1, 1]\n", f"v_range = [-1, 1]\n{extra}"))
    return str(path)


def test_cli_prints_each_warning_once_as_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = _scene_file(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("always")  # a second build would print a second line: the filter hides nothing
        assert main(["run", scene, "--out", str(tmp_path / "out")]) == 0
        assert main(["energy", scene, "--h", "0.1", "--rtol", "1e-6"]) == 0
    err = capsys.readouterr().err.splitlines()
    lines = [x for x in err if "RestShapeWarning" in x]
    assert len(lines) == 2, err
    for cmd, line in zip(("run", "energy"), lines):
        assert line.startswith(f"goursat-sym {cmd}: RestShapeWarning: GoursatSurface: w = U1 U2' - U2 U1' changes")
    assert all(x.startswith("goursat-sym ") and ".py:" not in x for x in err), err  # no source path, no code line


def test_cli_quiet_silences_warnings_not_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = _scene_file(tmp_path, "params = {zz = 1.0}\n")
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert main(["--quiet", "run", scene, "--out", str(tmp_path / "out")]) == 0
        assert main(["--quiet", "energy", scene, "--h", "-1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("goursat-sym energy: DeformationError: h: expected h >= 0"), err
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert main(["run", scene, "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert err.count("UnusedParameterWarning") == 1 and err.count("RestShapeWarning") == 1


# ------------------------------------------------------------------ the test run's cache
def test_the_kernel_cache_of_the_tests_is_not_the_users() -> None:
    env = os.environ.get("GOURSAT_SYM_CACHE")
    assert env, "conftest.py sets GOURSAT_SYM_CACHE before anything computes"
    here = cache_dir()
    assert here == Path(env)
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "goursat_sym"
    assert not here.resolve().is_relative_to(user.resolve())
    if here.name.startswith("goursat_sym-tests-"):  # chosen by conftest (CI sets its own)
        assert here.is_dir() and here.stat().st_mode & 0o777 == 0o700 and here.stat().st_uid == os.getuid()


@pytest.mark.slow
def test_a_test_run_leaves_home_untouched(tmp_path: Path) -> None:
    """A real pytest run with HOME pointing at an empty folder and no GOURSAT_SYM_CACHE: nothing appears there."""
    import subprocess

    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("GOURSAT_SYM_CACHE", "XDG_CACHE_HOME")}
    env["HOME"] = str(home)
    root = Path(__file__).resolve().parents[1]
    probe = root / "tests" / "test_warnings.py"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:randomly",
            "-p",
            "no:cacheprovider",
            f"{probe}::test_the_kernel_cache_of_the_tests_is_not_the_users",
            f"{probe}::test_rest_shape_warning_points_at_the_construction",
        ],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert not (home / ".cache" / "goursat_sym").exists()
    shutil.rmtree(home)


def test_every_warning_of_the_package_goes_through_the_helper() -> None:
    """No warnings.warn with a fixed stacklevel left in src/goursat_sym (the helper's own call is warn_explicit)."""
    src = Path(__file__).resolve().parents[1] / "src" / "goursat_sym"
    found = [
        f"{p.relative_to(src)}:{i}"
        for p in sorted(src.rglob("*.py"))
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
        if "warnings.warn(" in line
    ]
    assert not found, found


def test_unused_parameter_warns_and_used_ones_do_not() -> None:
    kw = dict(U1="a + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)", u_range=(0, 1), v_range=(-1, 1))
    with pytest.warns(UnusedParameterWarning, match=r"\['aa'\].*no expression uses them"):
        gs.GoursatSurface(**kw, params={"a": 2.0, "aa": 1.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnusedParameterWarning)
        gs.GoursatSurface(**kw, params={"a": 2.0})
        gs.banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94)  # built-ins: one parameter list for all modules


def test_accuracy_warning_names_the_real_cause_at_small_h() -> None:
    """At h = 1e-10 the budget runs out in the sqrt(h) layer at a zero of w, not near h_max (0.93)."""
    s = gs.GoursatSurface(
        U1="3 + cos(u)", U2="sin(u)", V1="cos(v)", V2="1.5*sin(v)", u_range=(0, 6), v_range=(-1, 1), folds="tangent"
    )
    assert s.h_max == pytest.approx(0.9276, abs=1e-4)
    with pytest.warns(AccuracyWarning) as rec:
        s.bending_energy(1e-10, rtol=1e-12)
    msg = str(rec[0].message)
    assert "zero of w" in msg and "sqrt(h)" in msg and "h_max" not in msg

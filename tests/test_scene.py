"""Scenes: TOML validation, families from outputs, modules with only those families, run()."""

from __future__ import annotations

import ast
import math
import types
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym import kernelspec
from goursat_sym.app import scene as sc
from goursat_sym.errors import KernelError, SceneError
from goursat_sym.model.loading import load_module

SHAPE = ("profile", "theta", "meridian")
#: The README surface (tests/conftest.py README).
README = dict(
    U1="2 + cos(u)",
    U2="sin(u)",
    U3="0.3*u",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
)

# A surface used by no other test, so that its modules are really generated in the temporary cache.
SURFACE = """
[surface]
U1 = "a + cos(u)"
U2 = "sin(u)"
U3 = "0.3*u"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0.0, 2.0]
v_range = [-1.0, 1.0]
params = {a = 2.25}
"""
FOLDS = "folds = [1.0]\n"
# The shape_only fixture's own expressions: one module serves every family set of an expression set, so a
# surface no other test loads is the one whose module is really generated, shape families only, in the cache.
SHAPE_SURFACE = SURFACE.replace('U1 = "a + cos(u)"', 'U1 = "a + cos(u) + u/64"')


def _scene(outputs: str, folds: bool = True, surface: str = SURFACE) -> sc.Scene:
    return sc.parse_scene(surface + (FOLDS if folds else "") + "\n[outputs]\n" + outputs, name="test")


def _module_text(s: gs.GoursatSurface) -> tuple[Path, str]:
    path = Path(s.kernels.module.__file__)
    return path, path.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def cold_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("goursat_cache")


@pytest.fixture(scope="module")
def shape_only(cold_cache: Path) -> sc.Scene:
    """A shape-only scene whose module is generated (and loaded) in a fresh GOURSAT_SYM_CACHE."""
    scene = _scene(
        "points = {h = [0.0, 0.5], n_u = 5, n_v = 4}\nmesh = {h = 0.5, n_u = 6, n_v = 5}\n", surface=SHAPE_SURFACE
    )
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GOURSAT_SYM_CACHE", str(cold_cache))
        scene.surface().kernels  # noqa: B018 - generate and import now, inside the temporary cache
    return scene


# --------------------------------------------------------------------------- built-in scenes
def test_every_builtin_scene_loads() -> None:
    names = sc.list_builtin_scenes()
    assert {"fig1", "fig2", "fig3", "fig4", "quickstart", "shape_only"} <= set(names)
    for name in names:
        scene = sc.builtin_scene(name)
        assert scene.name == name and scene.outputs and scene.description
        assert scene.families()[:3] == SHAPE
        assert scene.source == f"builtin:{name}"


def test_builtin_figures_use_the_papers_parameters() -> None:
    f1, f3, f4 = (sc.builtin_scene(n).spec for n in ("fig1", "fig3", "fig4"))
    assert (f1.R1, f1.b, f1.d, f1.fold) == (0.58, 0.5, 30.0, "jun1")
    assert (f3.R1, f3.alpha1, f3.alpha2, f3.b, f3.c, f3.d, f3.v0, f3.fold) == (
        1.0,
        0.7752,
        0.7752,
        1.0,
        10.0,
        10.0,
        0.94,
        "jun1",
    )
    from goursat_sym.model.families import studies

    assert (f4.alpha1, f4.alpha2, f4.c, f4.v0, f4.fold) == (
        studies.ALPHA1,
        studies.ALPHA2,
        studies.C,
        studies.V0,
        "tangent",
    )
    assert f4.R1 in studies.R1_VALUES and f4.d == pytest.approx(10.0 / f4.R1**2, rel=1e-15)
    assert sc.builtin_scene("fig3").families() == kernelspec.ALL_FAMILIES
    energy = sc.builtin_scene("fig3").output("energy")
    assert energy.h[-1] == sc.HValue(0.999, True) and energy.rtol == 1e-6


def test_quickstart_is_the_readme_surface_with_every_family() -> None:
    scene = sc.builtin_scene("quickstart")
    assert scene.families() == kernelspec.ALL_FAMILIES
    s = scene.surface()
    assert s.families is None  # all families: the same module as gs.GoursatSurface(**README)
    assert s.expression_set == gs.GoursatSurface(**README).expression_set
    assert s.folds == (1.0,) and s.U3 != 0


def test_shape_only_builtin_asks_for_shape_families_only() -> None:
    scene = sc.builtin_scene("shape_only")
    assert scene.families() == SHAPE
    assert scene.surface().expression_set.families == SHAPE
    assert scene.surface(all_families=True).families is None


def test_unknown_builtin_scene_suggests_a_name() -> None:
    with pytest.raises(SceneError, match="did you mean 'fig3'"):
        sc.builtin_scene("fig_3")


# --------------------------------------------------------------------------- families
@pytest.mark.parametrize(
    "outputs, folds, extra",
    [
        ("points = {h = 0.1}", True, ()),
        ('mesh = {h = 0.1, format = "ply"}', True, ()),
        ("mesh = {h = 0.1, fields = true}", True, ("curvature", "curvature_rest")),
        ("curvature = {h = [0.1]}", True, ("curvature", "curvature_rest")),
        ("energy = {h = [0.1]}", True, ("forms", "forms_rest", "bending", "normal_delta")),
        ("energy = {h = [0.1]}", False, ("forms", "forms_rest", "bending")),
        ("fold_angles = {h = [0.1]}", True, ("normal", "normal_rest")),
        ("fold_angles = {h = [0.1]}", False, ()),
    ],
)
def test_families_follow_the_outputs(outputs: str, folds: bool, extra: tuple[str, ...]) -> None:
    fam = _scene(outputs, folds=folds).families()
    assert fam == tuple(f for f in kernelspec.ALL_FAMILIES if f in SHAPE + extra)


def test_banana_scene_families_and_fold() -> None:
    none = sc.parse_scene(
        "[banana]\nR1 = 1.0\nalpha1 = 0.7752\nalpha2 = 0.5\nb = 1.0\nc = 10.0\nd = 10.0\n"
        "v0 = 0.94\n[outputs]\nenergy = {h = [0.1]}\n"
    )
    assert none.spec.fold == "none" and "normal_delta" not in none.families()


def test_surface_families_are_canonical_and_kept_by_with_params() -> None:
    kw = dict(README, U1="a + cos(u)", params={"a": 2.0})
    a = gs.GoursatSurface(**kw, families=("curvature_rest", "curvature"))
    b = gs.GoursatSurface(**kw, families=["curvature", "curvature_rest", "profile"])
    assert a.families == b.families == SHAPE + ("curvature", "curvature_rest")
    assert a.expression_set == b.expression_set
    # one module per expression set: a subset of families shares it (families are derived into it on first use)
    assert a.expression_set.name == gs.GoursatSurface(**kw).expression_set.name
    c = a.with_params(a=2.5)
    assert c.families == a.families and c.expression_set == a.expression_set
    assert gs.GoursatSurface(**kw).expression_set.families == kernelspec.ALL_FAMILIES  # default unchanged
    with pytest.raises(KernelError, match="curvatures"):
        gs.GoursatSurface(**kw, families=("curvatures",))
    with pytest.raises(KernelError, match="sequence of family names"):
        gs.GoursatSurface(**kw, families="curvature")


# --------------------------------------------------------------------------- generated modules
@pytest.mark.slow
def test_shape_only_module_has_no_curvature_or_bending_kernel(shape_only: sc.Scene, cold_cache: Path) -> None:
    s = shape_only.surface()
    path, text = _module_text(s)
    assert path.parent == cold_cache  # generated here, not picked up from the user cache
    (families,) = [
        n.value
        for n in ast.parse(text).body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "FAMILIES"
    ]
    assert ast.literal_eval(families) == SHAPE
    for fam in SHAPE:
        assert f"def _{fam}_0(" in text
    for absent in (
        "def _curvature_",
        "def _bending_",
        "def bending_grid(",
        "def _normal_delta_",
        "def _forms_",
        "def _normal_",
    ):
        assert absent not in text
    assert s.kernels.families == SHAPE


@pytest.mark.slow
def test_missing_family_raises_kernel_error(shape_only: sc.Scene) -> None:
    s = shape_only.surface()
    p = s.points([0.5, 1.5], 0.3, 0.5)  # the shape families are there
    assert p.shape == (2, 3) and np.all(np.isfinite(p))
    with pytest.raises(KernelError) as info:
        s.curvatures(1.5, 0.3, 0.5)
    msg = str(info.value)
    assert "'curvature'" in msg and "families=None" in msg and "curvatures()" in msg
    with pytest.raises(KernelError, match="'bending'"):
        s.bending_energy(0.1)
    with pytest.raises(KernelError, match="'normal'"):
        s.fold_angle(0, 0.3, 0.5)
    with pytest.raises(KernelError, match="'forms_rest'"):
        s.first_form(1.5, 0.3)


@pytest.mark.slow
def test_full_scene_module_has_every_kernel(cold_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from goursat_sym.runtime import loader

    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(cold_cache))
    monkeypatch.setattr(loader, "_LOADED", {})  # another test of this process may have loaded it from elsewhere
    scene = _scene("points = {h = 0.1}\ncurvature = {h = 0.1}\nenergy = {h = 0.1}\nfold_angles = {h = 0.1}\n")
    assert scene.families() == kernelspec.ALL_FAMILIES
    mod = load_module(scene.surface().expression_set)
    path, text = Path(mod.__file__), Path(mod.__file__).read_text(encoding="utf-8")
    assert path.parent == cold_cache
    for fam in kernelspec.ALL_FAMILIES:
        assert f"def _{fam}_0(" in text
    assert "def bending_grid(" in text


@pytest.mark.slow
def test_surface_without_folds_has_no_normal_delta_kernel(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from goursat_sym.runtime import loader

    # a cache of its own: SURFACE's module (one per expression set, whatever the families) is in cold_cache already
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    monkeypatch.setattr(loader, "_LOADED", {})
    scene = _scene("energy = {h = [0.1]}\nfold_angles = {h = [0.1]}\n", folds=False)
    mod = load_module(scene.surface().expression_set)
    text = Path(mod.__file__).read_text(encoding="utf-8")
    assert Path(mod.__file__).parent == tmp_path
    assert "def _bending_0(" in text and "def bending_grid(" in text and "def _forms_rest_0(" in text
    assert "def _normal_delta_" not in text and "def _normal_" not in text and "def _curvature_" not in text


# --------------------------------------------------------------------------- bad scene files
BANANA = "[banana]\nR1 = 1.0\nalpha1 = 0.7752\nalpha2 = 0.7752\nb = 1.0\nc = 10.0\nd = 10.0\nv0 = 0.94\n"
OK_SURFACE = SURFACE + FOLDS
OUT = "\n[outputs]\npoints = {h = [0.1]}\n"
#: Two pieces: the first the README arc on [0, 1]; the second's U1, U2 and u_range to fill in.
_PIECES = (
    '[surface]\nV1 = "cos(v)"\nV2 = "2*sin(v)"\nv_range = [-1, 1]\n'
    '[[surface.pieces]]\nU1 = "2 + cos(u)"\nU2 = "sin(u)"\nu_range = [0, 1]\n'
    '[[surface.pieces]]\nU1 = "%s"\nU2 = "%s"\nu_range = %s\n' + OUT
)

BAD = {
    "missing V2": (OK_SURFACE.replace('V2 = "2*sin(v)"\n', "") + OUT, "surface.V2"),
    "missing u_range": (OK_SURFACE.replace("u_range = [0.0, 2.0]\n", "") + OUT, "surface.u_range"),
    "missing banana d": (BANANA.replace("d = 10.0\n", "") + OUT, "banana.d"),
    "missing h": (OK_SURFACE + "\n[outputs]\npoints = {n_u = 4}\n", "outputs.points.h"),
    "missing surface": (OUT, "surface"),
    "missing outputs": (OK_SURFACE, "outputs"),
    "empty outputs": (OK_SURFACE + "\n[outputs]\n", "outputs"),
    "rtol is a string": (OK_SURFACE + '\n[outputs]\nenergy = {h = [0.1], rtol = "small"}\n', "outputs.energy.rtol"),
    "rtol out of range": (OK_SURFACE + "\n[outputs]\nenergy = {h = [0.1], rtol = 1.0}\n", "outputs.energy.rtol"),
    "poisson out of range": (OK_SURFACE + "\n[outputs]\nenergy = {h = [0.1], nu = 0.7}\n", "outputs.energy.nu"),
    "n_u is a float": (OK_SURFACE + "\n[outputs]\npoints = {h = [0.1], n_u = 3.5}\n", "outputs.points.n_u"),
    "n_u is a bool": (OK_SURFACE + "\n[outputs]\npoints = {h = [0.1], n_u = true}\n", "outputs.points.n_u"),
    "old nu in points": (OK_SURFACE + "\n[outputs]\npoints = {h = [0.1], nu = 32}\n", "outputs.points.nu"),
    "old nv in mesh": (OK_SURFACE + "\n[outputs]\nmesh = {h = 0.1, n_u = 8, nv = 8}\n", "outputs.mesh.nv"),
    "old nv in fold angles": (OK_SURFACE + "\n[outputs]\nfold_angles = {h = 0.1, nv = 8}\n", "outputs.fold_angles.nv"),
    "u_range not a pair": (OK_SURFACE.replace("u_range = [0.0, 2.0]", "u_range = [0.0]") + OUT, "surface.u_range"),
    "v_range reversed": (OK_SURFACE.replace("v_range = [-1.0, 1.0]", "v_range = [1.0, -1.0]") + OUT, "surface.v_range"),
    "params not numbers": (OK_SURFACE.replace("a = 2.25", 'a = "two"') + OUT, "surface.params.a"),
    "output not a table": (OK_SURFACE + "\n[outputs]\npoints = 3\n", "outputs.points"),
    "unknown output": (OK_SURFACE + "\n[outputs]\nvolume = {h = [0.1]}\n", "outputs.volume"),
    "misspelled option": (OK_SURFACE + "\n[outputs]\nenergy = {h = [0.1], rtoll = 1e-6}\n", "outputs.energy.rtoll"),
    "misspelled section": (OK_SURFACE + "\n[output]\npoints = {h = [0.1]}\n", "output"),
    "unparsable expression": (OK_SURFACE.replace('"a + cos(u)"', '"a + cos(u"') + OUT, "surface.U1"),
    "unknown symbol": (OK_SURFACE.replace('"a + cos(u)"', '"b + cos(u)"') + OUT, "surface.U1"),
    "v in a profile": (OK_SURFACE.replace('"sin(u)"', '"sin(u) * v"') + OUT, "surface.U2"),
    "expression is an array": (OK_SURFACE.replace('"cos(v)"', "[1, 2]") + OUT, "surface.V1"),
    "V2 decreasing": (OK_SURFACE.replace('"2*sin(v)"', '"-2*sin(v)"') + OUT, "surface.V2"),
    "fold outside": (SURFACE + "folds = [3.0]\n" + OUT, "surface.folds"),
    "folds unsorted": (SURFACE + "folds = [1.5, 1.0]\n" + OUT, "surface.folds"),
    "fold not a number": (SURFACE + 'folds = ["1"]\n' + OUT, "surface.folds[0]"),
    "h negative": (OK_SURFACE + "\n[outputs]\npoints = {h = -0.1}\n", "outputs.points.h"),
    "h bad string": (OK_SURFACE + '\n[outputs]\npoints = {h = ["0.5*hmax"]}\n', "outputs.points.h[0]"),
    "h fraction above 1": (OK_SURFACE + '\n[outputs]\npoints = {h = ["1.5*h_max"]}\n', "outputs.points.h[0]"),
    "v outside v_range": (OK_SURFACE + "\n[outputs]\npoints = {h = 0.1, v = [2.0]}\n", "outputs.points.v[0]"),
    "mesh fields in ply": (
        OK_SURFACE + '\n[outputs]\nmesh = {h = 0.1, format = "ply", fields = true}\n',
        "outputs.mesh.fields",
    ),
    "mesh format": (OK_SURFACE + '\n[outputs]\nmesh = {h = 0.1, format = "vtp"}\n', "outputs.mesh.format"),
    "caps on a user surface": (
        OK_SURFACE + "\n[outputs]\nmesh = {h = 0.1, mirror = true, caps = true}\n",
        "outputs.mesh.caps",
    ),
    "figure name": (OK_SURFACE + '\n[outputs]\nfigures = ["fig5"]\n', "outputs.figures[0]"),
    "both models": (OK_SURFACE + BANANA + OUT, "banana"),
    "pieces and U1": (OK_SURFACE + '[[surface.pieces]]\nU1 = "2"\nU2 = "u"\nu_range = [0, 1]\n' + OUT, "surface.U1"),
    "pieces gap": (
        '[surface]\nV1 = "cos(v)"\nV2 = "2*sin(v)"\nv_range = [-1, 1]\n'
        '[[surface.pieces]]\nU1 = "2 + cos(u)"\nU2 = "sin(u)"\nu_range = [0, 1]\n'
        '[[surface.pieces]]\nU1 = "2 + cos(u)"\nU2 = "sin(u)"\nu_range = [1.5, 2]\n' + OUT,
        "surface.pieces[1].u_range",
    ),
    "pieces do not meet": (_PIECES % ("3 + cos(u)", "sin(u)", "[1, 2]"), "surface.pieces[1]"),
    "piece range reversed": (_PIECES % ("2 + cos(u)", "sin(u)", "[2, 1]"), "surface.pieces[1].u_range"),
    "piece with an unknown symbol": (_PIECES % ("2 + cos(u)", "q*sin(u)", "[1, 2]"), "surface.pieces[1].U2"),
    "piece not real": (_PIECES % ("log(u - 1.5)", "sin(u)", "[1, 2]"), "surface.pieces[1].U1"),
    "piece through the axis": (_PIECES % ("2 - u", "0", "[1, 2]"), "surface.pieces[1]"),
    "V1 not real": (OK_SURFACE.replace('"cos(v)"', '"sqrt(v)"') + OUT, "surface.V1"),
    "V1 with an unknown symbol": (OK_SURFACE.replace('"cos(v)"', '"k*cos(v)"') + OUT, "surface.V1"),
    "V1 + U3 vanishes": (OK_SURFACE.replace('"cos(v)"', '"cos(v) - 0.8"') + OUT, "surface"),
    "profile through the axis": (
        OK_SURFACE.replace('"a + cos(u)"', '"a*(1 - u)"').replace('"sin(u)"', '"0"') + OUT,
        "surface",
    ),
    "param name reserved": (OK_SURFACE.replace("a = 2.25", "a = 2.25, h = 1.0") + OUT, "surface.params.h"),
    "param not finite": (OK_SURFACE.replace("a = 2.25", "a = inf") + OUT, "surface.params.a"),
    "banana R1 negative": (BANANA.replace("R1 = 1.0", "R1 = -1.0") + OUT, "banana.R1"),
    "banana fold outside": (BANANA + "fold = 99.0\n" + OUT, "banana.fold"),
    "banana alpha2 > alpha1": (BANANA.replace("alpha2 = 0.7752", "alpha2 = 0.8") + OUT, "banana.alpha2"),
    "banana fold name": (BANANA + 'fold = "jun3"\n' + OUT, "banana.fold"),
    "banana jun2 without middle arc": (BANANA + 'fold = "jun2"\n' + OUT, "banana.fold"),
    "banana v0": (BANANA.replace("v0 = 0.94", "v0 = 2.0") + OUT, "banana.v0"),
    "toml syntax": (OK_SURFACE + "\n[outputs]\npoints = {h = [0.1}\n", "(toml)"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scene_raises_scene_error_naming_the_key(case: str, tmp_path: Path) -> None:
    text, key = BAD[case]
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SceneError) as info:
        sc.load_scene(path)
    err = info.value
    assert err.key == key, str(err)
    msg = str(err)
    assert key in msg and str(path) in msg and "expected" in msg and "got" in msg, msg
    assert isinstance(err, ValueError) and isinstance(err, gs.errors.GoursatError)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]  # nothing written


def test_old_grid_count_keys_are_ordinary_errors() -> None:
    """``nu`` is Poisson's ratio wherever it is an option, and an unknown key elsewhere; ``nv`` is unknown."""
    with pytest.raises(SceneError) as info:
        sc.parse_scene(OK_SURFACE + "\n[outputs]\nmesh = {h = 0.1, nu = 64}\n")
    assert info.value.key == "outputs.mesh.nu" and "(-1, 0.5]" in str(info.value) and "renamed" not in str(info.value)
    with pytest.raises(SceneError) as info:
        sc.parse_scene(OK_SURFACE + "\n[outputs]\nfold_angles = {h = 0.1, nv = 17}\n")
    assert info.value.key == "outputs.fold_angles.nv" and "one of the keys" in str(info.value)
    energy = sc.parse_scene(OK_SURFACE + "\n[outputs]\nenergy = {h = 0.1, nu = 0.25}\n").output("energy")
    assert energy.nu == 0.25  # Poisson's ratio
    for make in (
        lambda: sc.PointsOutput((sc.HValue(0.1),), nu=6),
        lambda: sc.FoldAnglesOutput((sc.HValue(0.1),), nv=5),
    ):
        with pytest.raises(TypeError, match="unexpected keyword argument") as info:
            make()
        assert not isinstance(info.value, gs.errors.GoursatError)
    assert sc.MeshOutput((sc.HValue(0.1),), nu=0.25).nu == 0.25  # a mesh's nu is Poisson's ratio (fields)
    assert sc.EnergyOutput((sc.HValue(0.1),), nu=0.25).nu == 0.25


def test_model_errors_keep_their_message_and_add_the_key() -> None:
    with pytest.raises(SceneError) as info:
        sc.parse_scene(BAD["pieces gap"][0])
    msg = str(info.value)
    assert "surface.pieces[1].u_range: pieces 0 and 1: expected contiguous u ranges, got a gap" in msg
    with pytest.raises(SceneError) as info:
        sc.parse_scene(BAD["unknown symbol"][0])
    assert "['b']" in str(info.value) and "params = {name = value}" in str(info.value)
    assert isinstance(info.value.__cause__, gs.errors.UnknownSymbolError)


def test_tangent_folds_pass_through_to_the_model() -> None:
    scene = sc.parse_scene(OK_SURFACE.replace("folds = [1.0]", 'folds = "tangent"') + OUT)
    assert scene.spec.folds == "tangent" and scene.has_folds
    with pytest.raises(SceneError) as info:
        sc.parse_scene(OK_SURFACE.replace("folds = [1.0]", 'folds = "tangents"') + OUT)
    assert info.value.key == "surface.folds"


def test_h_above_h_max_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(RUN_SURFACE + "\n[outputs]\npoints = {h = [0.1, 10.0]}\n", encoding="utf-8")
    scene = sc.load_scene(path)  # h_max needs the compiled meridian: checked by check() and run()
    for call in (scene.check, lambda: scene.run(tmp_path / "out")):
        with pytest.raises(SceneError) as info:
            call()
        assert info.value.key == "outputs.points.h[1]"
        assert "expected 0 <= h <= h_max=" in str(info.value) and str(path) in str(info.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_error_messages_suggest_fixes() -> None:
    with pytest.raises(SceneError, match="did you mean 'rtol'"):
        sc.parse_scene(BAD["misspelled option"][0])
    with pytest.raises(SceneError, match="did you mean 'outputs'"):
        sc.parse_scene(BAD["misspelled section"][0])
    with pytest.raises(
        SceneError,
        match=r"outputs\.energy\.rtol: expected a finite number in \[1e-14, 0\.1\], "
        r"got 'small' \(a string\)\. Fix:",
    ):
        sc.parse_scene(BAD["rtol is a string"][0])


def test_missing_scene_file(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="readable UTF-8 TOML file"):
        sc.load_scene(tmp_path / "none.toml")


def test_pieces_build_the_same_surface_as_gs_piece() -> None:
    scene = sc.parse_scene(
        '[surface]\nV1 = "cos(v)"\nV2 = "2*sin(v)"\nv_range = [-1, 1]\nfolds = [1.5]\n'
        '[[surface.pieces]]\nU1 = "2 + cos(u)"\nU2 = "sin(u)"\nu_range = [0, 1]\n'
        '[[surface.pieces]]\nU1 = "2 + cos(1) - sin(1)*(u - 1)"\nU2 = "sin(1) + cos(1)*(u - 1)"\n'
        "U3 = 0\nu_range = [1, 2]\n" + OUT
    )
    direct = gs.GoursatSurface(
        pieces=[
            gs.Piece(U1="2 + cos(u)", U2="sin(u)", u_range=(0, 1)),
            gs.Piece(U1="2 + cos(1) - sin(1)*(u - 1)", U2="sin(1) + cos(1)*(u - 1)", u_range=(1, 2)),
        ],
        V1="cos(v)",
        V2="2*sin(v)",
        v_range=(-1, 1),
        folds=(1.5,),
        families=SHAPE,
    )
    assert scene.surface().expression_set == direct.expression_set
    assert len(scene.surface().pieces) == 2


# --------------------------------------------------------------------------- run
RUN_SURFACE = """
[surface]
U1 = "2 + cos(u)"
U2 = "sin(u)"
U3 = "0.3*u"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0.0, 2.0]
v_range = [-1.0, 1.0]
folds = [1.0]
"""


def _read(path: Path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text(encoding="utf-8").splitlines()
    return lines[0].split(","), np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_run_writes_finite_csvs(tmp_path: Path) -> None:
    # the README surface with every family: the module other tests use (compiled once per session)
    scene = sc.parse_scene(
        RUN_SURFACE
        + """
[outputs]
points = {h = [0.0, "0.5*h_max"], n_u = 5, n_v = 4}
curvature = {h = [0.0, 0.5], n_u = 4, n_v = 3}
energy = {h = [0.0, 0.1], rtol = 1e-6, nu = 0.3}
fold_angles = {h = [0.5], n_v = 5}
""",
        name="small",
    )
    written = scene.run(tmp_path / "out")
    assert set(written) == {"points", "curvature", "energy", "fold_angles"}
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(
        ["points.csv", "curvature.csv", "energy.csv", "fold_angles.csv"]
    )  # no temporary files left
    s = scene.surface()
    cols, pts = _read(written["points"][0])
    assert cols == ["h", "u", "v", "x", "y", "z"] and pts.shape == (2 * 5 * 4, 6) and np.all(np.isfinite(pts))
    assert set(pts[:, 0]) == {0.0, 0.5 * s.h_max}
    np.testing.assert_allclose(pts[:, 3:], s.points(pts[:, 1], pts[:, 2], pts[:, 0]), rtol=0, atol=1e-15)
    cols, cur = _read(written["curvature"][0])
    assert cols == ["h", "u", "v", "K", "H", "k1", "k2"] and cur.shape == (2 * 12, 7) and np.all(np.isfinite(cur))
    np.testing.assert_allclose(cur[:12, 3], cur[12:, 3], rtol=1e-9, atol=1e-12)  # K is the same for every h
    cols, en = _read(written["energy"][0])
    assert cols == ["h", "E_b", "E_fold", "E_total", "error"] and en.shape == (2, 5) and np.all(np.isfinite(en))
    assert en[0, 1:4].tolist() == [0.0, 0.0, 0.0] and en[1, 1] > 0 and en[1, 2] > 0
    assert en[1, 3] == pytest.approx(en[1, 1] + en[1, 2], rel=1e-15)
    assert en[1, 3] == pytest.approx(float(s.total_energy(0.1, rtol=1e-6)), rel=1e-12)
    assert 0 < en[1, 4] <= 1e-6 * en[1, 3]
    cols, fa = _read(written["fold_angles"][0])
    assert cols == ["fold", "u", "v", "h", "alpha"] and fa.shape == (5, 5)
    assert np.all(np.isfinite(fa)) and np.all((fa[:, 4] >= 0) & (fa[:, 4] <= math.pi))


# The scenes below need only the shape families of SHAPE_SURFACE: the same expression set, so the module
# that the shape_only fixture generated in the temporary cache (folds are runtime data).
@pytest.mark.slow
def test_run_fold_angles_without_folds_writes_a_header(tmp_path: Path, shape_only: sc.Scene) -> None:
    scene = _scene("fold_angles = {h = [0.1], n_v = 4}", folds=False, surface=SHAPE_SURFACE)
    assert scene.families() == SHAPE
    assert scene.surface().kernels.module is shape_only.surface().kernels.module
    out = scene.run(tmp_path)
    assert out["fold_angles"][0].read_text() == "fold,u,v,h,alpha\n"


class _FakeExport(types.ModuleType):
    def __init__(self) -> None:
        super().__init__("goursat_sym.app.export")
        self.calls: list[tuple] = []

    def write_mesh(
        self, surface, path, h, n_u=64, n_v=64, fmt=None, mirror=False, caps=False, fields=True, nu=0.3
    ) -> Path:
        self.calls.append((surface, Path(path).name, h, n_u, n_v, fmt, mirror, caps, fields))
        Path(path).write_text("mesh")
        return Path(path)


@pytest.mark.slow
def test_run_calls_export_write_mesh(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, shape_only: sc.Scene) -> None:
    from goursat_sym.app import export

    fake = _FakeExport()
    monkeypatch.setattr(export, "write_mesh", fake.write_mesh)
    scene = sc.Scene(
        "m",
        shape_only.spec,
        (sc.MeshOutput((sc.HValue(0.0), sc.HValue(0.5, True)), n_u=6, n_v=5, format="ply", mirror=True),),
    )
    out = scene.run(tmp_path)
    s = scene.surface()
    assert [c[1:] for c in fake.calls] == [
        ("mesh_h0.ply", 0.0, 6, 5, "ply", True, False, False),
        ("mesh_h0.5hmax.ply", 0.5 * s.h_max, 6, 5, "ply", True, False, False),
    ]
    assert fake.calls[0][0] is s
    assert out == {"mesh": (tmp_path / "mesh_h0.ply", tmp_path / "mesh_h0.5hmax.ply")}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh_h0.5hmax.ply", "mesh_h0.ply"]  # staging removed


@pytest.mark.slow
def test_run_with_real_export_shape_only(tmp_path: Path, shape_only: sc.Scene) -> None:
    pytest.importorskip("meshio")
    pytest.importorskip("goursat_sym.app.export")
    out = shape_only.run(tmp_path)  # a vtu without fields: no curvature kernel needed
    assert out["mesh"][0].name == "mesh_h0.5.vtu" and out["mesh"][0].stat().st_size > 0
    assert out["points"][0].exists()


@pytest.mark.slow
def test_failed_mesh_writes_nothing(tmp_path: Path, shape_only: sc.Scene) -> None:
    pytest.importorskip("meshio")
    pytest.importorskip("goursat_sym.app.export")
    # built directly (load_scene would refuse caps on a user surface): the exporter fails, after the points
    scene = sc.Scene(
        "bad_mesh",
        shape_only.spec,
        (
            sc.PointsOutput((sc.HValue(0.0),), n_u=3, n_v=3),
            sc.MeshOutput((sc.HValue(0.1),), n_u=6, n_v=5, mirror=True, caps=True),
        ),
    )
    with pytest.raises(SceneError) as info:
        scene.run(tmp_path)
    assert info.value.key == "outputs.mesh" and "caps" in str(info.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_run_renders_figures(tmp_path: Path) -> None:
    """outputs.figures renders the named paper figures (goursat_sym.app.figures, in process) next to the CSVs."""
    scene = sc.parse_scene(RUN_SURFACE + '\n[outputs]\npoints = {h = 0.0, n_u = 3, n_v = 3}\nfigures = ["fig1"]\n')
    out = scene.run(tmp_path)
    (png,) = out["figures"]
    assert png == tmp_path / "fig1.png" and png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig1.png", "points.csv"]  # no staging folder left


def test_view_output_writes_one_html_file(tmp_path: Path) -> None:
    pytest.importorskip("plotly")
    scene = _scene('view = {h = [0.0, "0.5*h_max"], field = "K", n_u = 12, n_v = 8, energy = false}')
    assert {"curvature", "curvature_rest"} <= set(scene.families())
    out = scene.run(tmp_path / "out")
    (path,) = out["view"]
    text = path.read_text(encoding="utf-8")
    assert path.name == "view.html" and "<html" in text.lower() and "Plotly" in text
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["view.html"]  # no staging left


@pytest.mark.parametrize(
    "outputs, key, fragment",
    [
        ("mesh = {h = 0.1, poisson = 0.3}", "outputs.mesh.poisson", "one of the keys"),
        ("mesh = {h = 0.1, nu = 64}", "outputs.mesh.nu", "(-1, 0.5]"),
        ('view = {field = "curl"}', "outputs.view.field", "curl"),
    ],
)
def test_mesh_and_view_keys(outputs: str, key: str, fragment: str) -> None:
    with pytest.raises(SceneError) as info:
        _scene(outputs)
    assert info.value.key == key and fragment in str(info.value)


def test_mesh_output_takes_poisson_ratio_as_nu() -> None:
    (o,) = _scene("mesh = {h = 0.1, nu = 0.25, fields = true}").outputs
    assert o.nu == 0.25

"""Scenes declare a family: errors keyed by their field, one build, the schema, --set, --h, info."""

from __future__ import annotations

import dataclasses
import json
import math
import pickle
from pathlib import Path

import pytest

import goursat_sym as gs
from goursat_sym.app import scene as sc
from goursat_sym.app.cli import main
from goursat_sym.app.scene import spec as specs
from goursat_sym.constants import BANANA_DEFAULTS
from goursat_sym.errors import (
    DesignError,
    GoursatError,
    RangeError,
    SceneError,
    SweepError,
    in_field,
)
from goursat_sym.model import surface as surface_module
from goursat_sym.model.families import Banana

#: The README surface: V2'^2 - h V1'^2 = 4 cos^2 v - h sin^2 v >= 0 on [-1, 1] gives h_max = 4 cot^2(1).
README_H_MAX = 4.0 / math.tan(1.0) ** 2
#: The Fig. 3 banana: h_max = d^2 / (c^2 tan^2 v0) (c = d = 10, v0 = 0.94).
FIG3_H_MAX = 1.0 / math.tan(0.94) ** 2

SURFACE = """[surface]
U1 = "a + cos(u)"
U2 = "sin(u)"
U3 = "0"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0.0, 2.0]
v_range = [-1.0, 1.0]
folds = [1.0]
params = {a = 2.0}
"""
PIECES = """[surface]
V1 = "cos(v)"
V2 = "2*sin(v)"
v_range = [-1, 1]
[[surface.pieces]]
U1 = "2 + cos(u)"
U2 = "sin(u)"
U3 = "0"
u_range = [0, 1]
[[surface.pieces]]
U1 = "2 + cos(1) - sin(1)*(u - 1)"
U2 = "sin(1) + cos(1)*(u - 1)"
U3 = "0"
u_range = [1, 2]
"""
BANANA = '[banana]\nR1 = 1.0\nalpha1 = 0.7752\nalpha2 = 0.7752\nb = 1.0\nc = 10.0\nd = 10.0\nv0 = 0.94\nfold = "jun1"\n'
OUT = "[outputs]\npoints = {h = [0.1], n_u = 4, n_v = 3}\n"


@pytest.fixture
def builds(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """Counts of GoursatSurface constructions (every one runs resolve.check_inputs) and Banana constructions."""
    counts = {"surface": 0, "banana": 0}
    check_inputs, banana_init = surface_module.check_inputs, Banana.__init__

    def counted_check_inputs(*args: object) -> object:
        counts["surface"] += 1
        return check_inputs(*args)

    def counted_banana(self: Banana, *args: object, **kwargs: object) -> None:
        counts["banana"] += 1
        banana_init(self, *args, **kwargs)

    monkeypatch.setattr(surface_module, "check_inputs", counted_check_inputs)
    monkeypatch.setattr(Banana, "__init__", counted_banana)
    return counts


# --------------------------------------------------------------------------- GoursatError.field
def test_field_is_optional_and_survives_pickling() -> None:
    assert RangeError("no field").field is None and GoursatError("x").field is None
    for exc in (
        RangeError("v_range: bad", field="v_range"),
        SweepError("bad point", point={"R1": 1.0}, cause="c"),
        DesignError("bad", key="bounds.R1"),
        SceneError("scene x: k: bad", key="k", path="p"),
    ):
        exc.field = exc.field or "params.a"
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and str(back) == str(exc) and back.field == exc.field
        assert vars(back) == vars(exc)


def test_in_field_prefixes_the_field_of_what_is_raised_inside() -> None:
    with pytest.raises(RangeError) as info, in_field("pieces[2]"), in_field(None):
        raise RangeError("u_range: bad", field="u_range")
    assert info.value.field == "pieces[2].u_range"
    with pytest.raises(ValueError) as plain, in_field("pieces[0]"):
        raise ValueError("not ours")
    assert not hasattr(plain.value, "field")


BASE = dict(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 2.0), v_range=(-1.0, 1.0))


def _pieces(second: dict[str, object]) -> dict[str, object]:
    first = gs.Piece(U1="2 + cos(u)", U2="sin(u)", u_range=(0, 1))
    return dict(
        V1="cos(v)",
        V2="2*sin(v)",
        v_range=(-1, 1),
        pieces=[first, gs.Piece(**{"U1": "2 + cos(u)", "U2": "sin(u)", "u_range": (1, 2), **second})],
    )


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(BASE, U1="2 + cos(u"), "U1"),  # the grammar
        (dict(BASE, U2="q*sin(u)"), "U2"),  # an unknown symbol
        (dict(BASE, U3="sqrt(u - 1)"), "U3"),  # not real on u_range (domain samples)
        (dict(BASE, V1="k*cos(v)"), "V1"),
        (dict(BASE, V2="-2*sin(v)"), "V2"),  # V2' < 0
        (dict(BASE, u_range=(2.0, 0.0)), "u_range"),
        (dict(BASE, v_range=(0.0, math.inf)), "v_range"),
        (dict(BASE, folds=(3.0,)), "folds"),
        (dict(BASE, U1="a + cos(u)", params={"a": math.nan}), "params.a"),
        (dict(BASE, U1="h + cos(u)", params={"h": 1.0}), "params.h"),  # a reserved name
        (dict(BASE, U3="-0.7"), None),  # V1 + U3 = 0: two fields together
        (_pieces({"u_range": (1.5, 2)}), "pieces[1].u_range"),  # a gap
        (_pieces({"U1": "3 + cos(u)"}), "pieces[1]"),  # a jump at the junction
        (_pieces({"U2": "q*sin(u)"}), "pieces[1].U2"),
        (_pieces({"U1": "log(u - 1.5)"}), "pieces[1].U1"),
    ],
)
def test_the_model_names_the_field_it_refuses(kwargs: dict[str, object], field: str | None) -> None:
    with pytest.raises(GoursatError) as info:
        gs.GoursatSurface(**kwargs)
    assert info.value.field == field, str(info.value)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"R1": -1.0}, "R1"),
        ({"alpha1": 2.0}, "alpha1"),
        ({"alpha2": 0.8}, "alpha2"),
        ({"b": "x"}, "b"),
        ({"c": 0.0}, "c"),
        ({"d": 1e308}, "d"),
        ({"v0": 2.0}, "v0"),
        ({"fold": 99.0}, "fold"),
        ({"fold": "jun2"}, "fold"),
    ],
)
def test_the_banana_names_the_parameter_it_refuses(change: dict[str, object], field: str) -> None:
    values = {**{k: v for k, v in BANANA_DEFAULTS.items() if k != "fold"}, "fold": "none", **change}
    with pytest.raises(GoursatError) as info:
        gs.banana(**values)
    assert info.value.field == field, str(info.value)


# --------------------------------------------------------------------------- scene keys from fields
SURFACE_BAD = [
    ('U1 = "a + cos(u)"', 'U1 = "a + cos(u"', "surface.U1"),
    ('U2 = "sin(u)"', 'U2 = "q*sin(u)"', "surface.U2"),
    ('U3 = "0"', 'U3 = "sqrt(u - 1)"', "surface.U3"),
    ('V1 = "cos(v)"', 'V1 = "sqrt(v)"', "surface.V1"),
    ('V2 = "2*sin(v)"', 'V2 = "-2*sin(v)"', "surface.V2"),
    ("u_range = [0.0, 2.0]", "u_range = [2.0, 0.0]", "surface.u_range"),
    ("v_range = [-1.0, 1.0]", "v_range = [1.0, 1.0]", "surface.v_range"),
    ("folds = [1.0]", "folds = [2.5]", "surface.folds"),
    ("params = {a = 2.0}", "params = {a = inf}", "surface.params.a"),
    ('U3 = "0"', 'U3 = "-0.7"', "surface"),
]
PIECES_BAD = [
    ('U1 = "2 + cos(u)"', 'U1 = "2 + cos(u"', "surface.pieces[0].U1"),
    ('U2 = "sin(u)"\nU3', 'U2 = "p*sin(u)"\nU3', "surface.pieces[0].U2"),
    ('U3 = "0"\nu_range = [0, 1]', 'U3 = "sqrt(u - 0.5)"\nu_range = [0, 1]', "surface.pieces[0].U3"),
    ("u_range = [0, 1]", "u_range = [0, 0.5]", "surface.pieces[1].u_range"),
    ("u_range = [1, 2]", "u_range = [1, inf]", "surface.pieces[1].u_range"),
    ('U1 = "2 + cos(1) - sin(1)*(u - 1)"', 'U1 = "3 + cos(1) - sin(1)*(u - 1)"', "surface.pieces[1]"),
]
BANANA_BAD = [
    (f"{k} = {BANANA_DEFAULTS[k]!r}", f"{k} = {bad}", f"banana.{k}")
    for k, bad in (
        ("R1", "-1.0"),
        ("alpha1", "1.6"),
        ("alpha2", "0.8"),
        ("b", "0.0"),
        ("c", "-10.0"),
        ("d", "1e300"),
        ("v0", "2.0"),
    )
]
BANANA_BAD += [
    ('fold = "jun1"', "fold = 99.0", "banana.fold"),
    ('fold = "jun1"', 'fold = "jun2"', "banana.fold"),
    ('fold = "jun1"', 'fold = "jun3"', "banana.fold"),
]


_FIELD_CASES = (
    [(SURFACE, *c) for c in SURFACE_BAD] + [(PIECES, *c) for c in PIECES_BAD] + [(BANANA, *c) for c in BANANA_BAD]
)


@pytest.mark.parametrize("doc, old, new, key", _FIELD_CASES, ids=[c[-1] for c in _FIELD_CASES])
def test_a_bad_value_in_each_field_names_its_key_and_builds_once(
    doc: str, old: str, new: str, key: str, builds: dict[str, int]
) -> None:
    assert old in doc
    with pytest.raises(SceneError) as info:
        sc.parse_scene(doc.replace(old, new, 1) + OUT, name="bad")
    err = info.value
    assert err.key == key, str(err)
    assert f": {key}: " in str(err) and "expected" in str(err) and "got" in str(err)
    if doc is BANANA:
        assert builds["banana"] <= 1 and builds["surface"] <= 3  # one shell (its own three surfaces), no probes
        assert "surface" not in key
    else:
        assert builds["surface"] <= 1 and builds["banana"] == 0  # refused once: nothing was asked again
        assert "banana" not in str(err)


def test_a_scene_builds_its_model_once_on_every_path(builds: dict[str, int], tmp_path: Path) -> None:
    scene = sc.parse_scene(SURFACE + OUT + 'fold_angles = {h = ["0.5*h_max"], n_v = 3}\n', name="once")
    assert builds["surface"] == 1
    scene.check()
    s = scene.surface()
    assert scene.surface(all_families=True) is scene.member and s.families is not None
    assert scene.family.parameter_names == ("a",) and scene.family.build(scene.values) is scene.member
    scene.run(tmp_path / "out")
    from goursat_sym.app.large_files import warn_scene

    warn_scene(scene, tmp_path / "out2")
    assert builds == {"surface": 1, "banana": 0}
    direct = sc.Scene("direct", scene.spec, scene.outputs)  # built on first use, once
    direct.check()
    direct.surface(all_families=True)
    assert builds["surface"] == 2


def test_a_banana_scene_builds_its_shell_once(builds: dict[str, int]) -> None:
    scene = sc.parse_scene(BANANA + OUT, name="b")
    assert builds["banana"] == 1
    scene.check()
    assert isinstance(scene.member, Banana) and scene.surface() is scene.member.surface and scene.mirrored
    assert (
        scene.surface(all_families=True) is scene.member.surface
        and scene.family.surface(scene.member) is scene.member.surface
    )
    assert builds["banana"] == 1


# --------------------------------------------------------------------------- one schema per output
def test_every_output_option_is_in_its_schema() -> None:
    for cls in specs.OUTPUT_KINDS.values():
        names = [f.name for f in dataclasses.fields(cls)]
        assert [o.name for o in specs.options(cls)] == names, cls
        for o in specs.options(cls):
            assert o.required == (o.name in ("h", "names") and cls is not specs.ViewOutput)


@pytest.mark.parametrize("kind", [k for k in specs.OUTPUT_KINDS if k != "figures"])
def test_a_minimal_output_takes_the_dataclass_defaults(kind: str) -> None:
    cls = specs.OUTPUT_KINDS[kind]
    (o,) = sc.parse_scene(SURFACE + f"[outputs]\n{kind} = {{h = 0.25}}\n").outputs
    assert o == cls(h=(sc.HValue(0.25),))  # every other option: its dataclass default, nothing restated


def _bad_values(o: specs.OptionField) -> list[object]:
    """Values just outside an option's bounds (or of the wrong type)."""
    opt = o.option
    if opt.kind in ("count", "number", "poisson"):
        out: list[object] = ["x", True]
        for b, below in ((opt.lo, True), (opt.hi, False)):
            if b is not None:
                step = max(abs(b), 1.0) * 1e-9 if opt.kind != "count" else 1
                closed = not (opt.lo_open if below else opt.hi_open)
                out.append(b - step if below else b + step)
                if not closed:
                    out.append(b)
        return out
    if opt.kind == "flag":
        return ["yes", 1]
    if opt.kind == "choice":
        return ["nope", 3]
    return []


_CASES = [
    (kind, o.name, bad)
    for kind, cls in specs.OUTPUT_KINDS.items()
    if kind != "figures"
    for o in specs.options(cls)
    for bad in _bad_values(o)
]


@pytest.mark.parametrize("kind, name, bad", _CASES, ids=[f"{k}.{n}={b!r}" for k, n, b in _CASES])
def test_values_outside_the_schema_name_their_key(kind: str, name: str, bad: object) -> None:
    text = json.dumps(bad) if isinstance(bad, (str, bool)) else repr(float(bad) if isinstance(bad, float) else bad)
    with pytest.raises(SceneError) as info:
        sc.parse_scene(SURFACE + f"[outputs]\n{kind} = {{h = 0.1, {name} = {text}}}\n")
    assert info.value.key == f"outputs.{kind}.{name}", str(info.value)


def test_values_on_a_closed_bound_are_accepted() -> None:
    (o,) = sc.parse_scene(SURFACE + "[outputs]\nenergy = {h = 0.1, rtol = 1e-14, nu = 0.5}\n").outputs
    assert (o.rtol, o.nu) == (1e-14, 0.5)
    (o,) = sc.parse_scene(SURFACE + "[outputs]\npoints = {h = 0.1, n_u = 2, n_v = 1}\n").outputs
    assert (o.n_u, o.n_v) == (2, 1)


# --------------------------------------------------------------------------- the family of a scene
def test_a_surface_scene_is_the_family_of_its_params() -> None:
    scene = sc.parse_scene(SURFACE + OUT)
    fam = scene.family
    assert fam.parameter_names == ("a",) and fam.parameter("a").default == 2.0 and scene.values == {"a": 2.0}
    assert isinstance(scene.member, gs.GoursatSurface) and scene.member.params == {"a": 2.0}
    other = fam.build({"a": 2.2})  # the same module, another member
    assert other.params == {"a": 2.2} and other.expression_set.name == scene.member.expression_set.name


def test_a_banana_scene_is_the_banana_family_with_the_scene_defaults() -> None:
    scene = sc.parse_scene(BANANA.replace("alpha2 = 0.7752", "alpha2 = 0.5") + OUT)
    fam = scene.family
    assert fam.name == "banana" and fam.parameter_names == ("R1", "alpha1", "alpha2", "b", "c", "d", "v0", "fold")
    assert {p.name: p.default for p in fam.parameters} == BANANA_DEFAULTS
    assert scene.values == {**BANANA_DEFAULTS, "alpha2": 0.5, "fold": "jun1"}
    sh = scene.member
    assert isinstance(sh, Banana) and (sh.alpha2, sh.fold) == (0.5, "jun1")
    assert sh.h_max == pytest.approx(FIG3_H_MAX, rel=1e-13)


def test_the_view_output_works_on_either_kind(tmp_path: Path) -> None:
    pytest.importorskip("plotly")
    view = '[outputs]\nview = {h = [0.0, "0.5*h_max"], n_u = 6, n_v = 5, energy = false}\n'
    for doc in (SURFACE, BANANA):
        scene = sc.parse_scene(doc + view)
        (path,) = scene.run(tmp_path / scene.spec.table)["view"]
        assert path.name == "view.html" and path.stat().st_size > 10_000


def test_family_tables_are_held_with_the_family() -> None:
    scene = sc.parse_scene(SURFACE + '[sweep]\nquantity = "total"\n[sweep.grid]\na = [2.0, 2.5]\n')
    assert scene.outputs == ()  # a scene of a [sweep] needs no outputs
    t = scene.table("sweep")
    assert t is not None and scene.table("fit") is None
    assert t.family is scene.family and t.parameters == ("a",) and dict(t.values) == {"a": 2.0}
    assert t.table["grid"] == {"a": [2.0, 2.5]} and t.parameter("a", "grid.a").name == "a"
    with pytest.raises(TypeError):
        t.table["quantity"] = "other"  # type: ignore[index]
    fit = sc.parse_scene(BANANA + '[fit]\nvariables = ["alpah1"]\n' + OUT).table("fit")
    assert fit is not None and fit.parameters[:2] == ("R1", "alpha1")
    with pytest.raises(SceneError, match="did you mean 'alpha1'") as info:
        fit.parameter(fit.table["variables"][0], "variables[0]")
    assert info.value.key == "fit.variables[0]"
    with pytest.raises(SceneError) as info:
        sc.parse_scene("sweep = 3\n" + SURFACE + OUT)
    assert info.value.key == "sweep"


# --------------------------------------------------------------------------- --set
def test_values_set_a_surface_parameter_before_the_build(builds: dict[str, int]) -> None:
    scene = sc.parse_scene(SURFACE + OUT, values={"a": 2.2})
    assert builds["surface"] == 1 and scene.member.params == {"a": 2.2} and scene.values == {"a": 2.2}
    assert scene.family.parameter("a").default == 2.0  # the file's value
    assert scene.family.build(scene.values) is scene.member and scene.family.build({}).params == {"a": 2.0}
    p = scene.member.points(0.0, 0.0, 0.0)
    assert p[0] == pytest.approx(2.2 + 1.0, rel=1e-15)  # V1(0) (U1(0), U2(0), 0) = (a + 1, 0, 0)


def test_values_set_a_banana_parameter_and_the_design_start() -> None:
    scene = sc.builtin_scene("design", values={"alpha2": 0.45, "d": 12.0})
    assert (scene.member.alpha2, scene.member.d) == (0.45, 12.0)
    p = scene.design_problem()
    assert p.start["d"] == 12.0 and p.fixed.get("d") == 12.0
    assert p.h == pytest.approx(0.5 * 1.44 / math.tan(0.94) ** 2, rel=1e-13)  # 0.5 h_max of the new start


@pytest.mark.parametrize(
    "doc, values, key, fragment",
    [
        (SURFACE, {"aa": 1.0}, "surface.params", "did you mean 'a'"),
        (
            SURFACE.replace("params = {a = 2.0}\n", "").replace("a + cos", "2 + cos"),
            {"a": 1.0},
            "surface.params",
            "has no params",
        ),
        (BANANA, {"alpa2": 0.5}, "banana", "did you mean 'alpha2'"),
        (SURFACE, {"a": math.inf}, "surface.params.a", "finite"),
        (SURFACE, {"a": "two"}, "surface.params.a", "real number"),
        (BANANA, {"R1": -1.0}, "banana.R1", "> 0"),
        (BANANA, {"fold": "jun3"}, "banana.fold", "jun2"),
    ],
)
def test_bad_values_name_the_family_parameters(doc: str, values: dict[str, object], key: str, fragment: str) -> None:
    with pytest.raises(SceneError) as info:
        sc.parse_scene(doc + OUT, values=values)
    assert info.value.key == key and fragment in str(info.value), str(info.value)
    if doc is not BANANA:
        assert "banana" not in str(info.value)
    if key == "banana":
        assert "['R1', 'alpha1', 'alpha2', 'b', 'c', 'd', 'v0', 'fold']" in str(info.value)


def test_cli_set_and_info(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SURFACE + OUT)
    assert main(["info", str(path), "--set", "a=2.2"]) == 0
    out = capsys.readouterr().out
    assert "family: surface (1 parameter" in out and "  a     2.2    2.0      -" in out
    assert main(["info", str(path), "--set", "b=1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "SceneError" in err[0] and "['a']" in err[0]
    assert main(["info", str(path), "--set", "a"]) == 1
    assert "expected NAME=VALUE" in capsys.readouterr().err


def _info(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict[str, str]:
    assert main(["info", *argv]) == 0
    lines = capsys.readouterr().out.splitlines()
    return {ln.split(":", 1)[0]: ln.split(":", 1)[1].strip() for ln in lines if ":" in ln and not ln.startswith(" ")}


def test_info_of_a_surface_scene(capsys: pytest.CaptureFixture[str]) -> None:
    info = _info(["quickstart"], capsys)
    assert float(info["h_max"]) == pytest.approx(README_H_MAX, rel=1e-12)
    assert info["folds"] == "1.0" and info["family"].startswith("surface (0 parameters")
    assert info["v_range"].startswith("[-1.0, 1.0]; V1 = cos(v), V2 = 2*sin(v)")
    assert info["u_range"] == "[0.0, 2.0]; 1 piece"
    assert info["zeros of w = U1 U2' - U2 U1' (tangency points)"] == "none; sign changes: none"  # w = 1 + 2 cos u > 0
    assert main(["info", "quickstart"]) == 0
    assert "[0] u in [0.0, 2.0]: U1 = cos(u) + 2, U2 = sin(u), U3 = 3*u/10" in capsys.readouterr().out


def test_info_of_a_banana_scene(capsys: pytest.CaptureFixture[str]) -> None:
    info = _info(["fig3", "--set", "alpha2=0.5", "--set", "fold=tangent"], capsys)
    assert float(info["h_max"]) == pytest.approx(FIG3_H_MAX, rel=1e-12)
    zeros, changes = info["zeros of w = U1 U2' - U2 U1' (tangency points)"].split("; sign changes: ")
    zs = [float(x) for x in zeros.split(", ")]
    assert zs[0] == pytest.approx(0.7752, abs=1e-12)  # u_jun,1 = R1 alpha1: the tangent of C1 passes the origin
    assert [float(x) for x in changes.split(", ")] == pytest.approx(zs[1:], abs=1e-12)
    assert [float(x) for x in info["folds"].split(" (")[0].split(", ")] == pytest.approx(zs[1:], abs=1e-12)
    assert info["u_range"].endswith("3 pieces")
    assert main(["info", "fig3", "--set", "alpha2=0.5"]) == 0
    out = capsys.readouterr().out
    assert "  alpha2  0.5     0.7752   (0, 1.5708)" in out and "  fold    'jun1'  'none'   one of none" in out


# --------------------------------------------------------------------------- --h with fractions of h_max
def test_energy_takes_fractions_of_h_max(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["energy", "--h", "0.25*h_max", "0.1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["h"] == pytest.approx(0.25 * README_H_MAX, rel=1e-14) and rows[1]["h"] == 0.1
    assert rows[0]["E_total"] > rows[1]["E_total"] > 0


@pytest.mark.parametrize(
    "h, fragment",
    [
        ("1.5*h_max", "fraction of h_max in [0, 1]"),
        ("0.5*hmax", "<fraction>*h_max"),
        ("--h=-0.5*h_max", "fraction of h_max in [0, 1]"),
    ],
)
def test_a_bad_fraction_of_h_max_is_one_typed_line(h: str, fragment: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["energy", *([h] if h.startswith("--") else ["--h", h])]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("goursat-sym energy: DeformationError: --h") and fragment in err[0]


def test_a_fraction_of_an_infinite_h_max_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "flat.toml"
    path.write_text(SURFACE.replace('V1 = "cos(v)"', 'V1 = "1"').replace("folds = [1.0]\n", "") + OUT)
    assert main(["energy", str(path), "--h", "h_max"]) == 1
    assert "h_max is infinite" in capsys.readouterr().err


def test_mesh_and_verify_take_fractions_of_h_max(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.stl"
    assert main(["mesh", "shape_only", "--h", "h_max", "--n-u", "6", "--n-v", "5", "--out", str(out)]) == 0
    assert out.stat().st_size > 500
    assert main(["verify", "quickstart", "--mesh", "--h", "0.5*h_max", "--n-u", "8", "--n-v", "8"]) == 0
    assert "scene quickstart" in capsys.readouterr().out


def test_a_fit_starts_from_the_scene_family_and_the_values_set() -> None:
    from goursat_sym.app.fit.scene_io import scene_document, scene_family

    scene = sc.builtin_scene("fig3", values={"alpha2": 0.5})
    family, start, table = scene_family(scene, scene_document(scene))
    assert family is scene.family and table == "banana" and start == {**scene.values, "alpha2": 0.5}
    scene = sc.builtin_scene("equilibrium")
    family, start, table = scene_family(scene, scene_document(scene))
    assert table == "surface" and family.surface(family.build(start)) is scene.member

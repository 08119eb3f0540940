"""The ``[design]`` table of a scene and ``goursat-sym optimize``: parsing, keyed errors, the CLI's output and
exit codes.

The CLI tests solve on :func:`design_stub.stub_family` registered as "banana" (the solver's wiring, not the
banana's gradients: those are in tests/test_design_banana.py), so they take well under a second each
once the scene's banana is built.  A ``[surface]`` scene's design: tests/test_design_family.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from design_stub import stub_family

from goursat_sym.app import scene as sc
from goursat_sym.app.cli import main
from goursat_sym.errors import SceneError
from goursat_sym.model.families import registry

BANANA = """[banana]
R1 = 1.0
alpha1 = 0.7752
alpha2 = 0.5
b = 1.0
c = 10.0
d = 10.0
v0 = 0.94
fold = "tangent"
"""

DESIGN = """[design]
variables = ["R1", "b"]
h = "0.375*h_max"
minimize = "energy"
constraints = [{quantity = "volume", equals = "start"}]
[design.bounds]
R1 = [0.5, 2.0]
b = [0.3, 2.0]
"""


def _scene(design: str = DESIGN, banana: str = BANANA, outputs: str = "") -> sc.Scene:
    return sc.parse_scene(banana + design + outputs)


def test_design_table_builds_the_problem() -> None:
    p = _scene().design
    assert p is not None and p.variable_names == ("R1", "b") and p.settings == {"fold": "tangent"}
    assert p.h == pytest.approx(0.375 * 0.5333893565120543, rel=1e-14)  # h_max of the start, closed form
    assert str(p.objective) == "minimize energy" and str(p.constraints[0]) == "volume == start"
    assert p.fixed["alpha1"] == 0.7752 and p.method == "SLSQP"


def test_design_scene_needs_no_outputs_but_run_refuses_it(tmp_path: Path) -> None:
    s = _scene()
    assert s.outputs == ()
    with pytest.raises(SceneError, match="goursat-sym optimize") as info:
        s.run(tmp_path / "out")
    assert info.value.key == "outputs" and not (tmp_path / "out").exists()


def test_builtin_design_scene() -> None:
    s = sc.builtin_scene("design")
    p = s.design_problem()
    assert p.variable_names == ("alpha1", "alpha2") and p.objective.sense == "minimize"
    assert [c.kind for c in p.constraints] == ["eq", "ge", "le"] and s.outputs


def test_a_scene_without_design_has_no_problem() -> None:
    with pytest.raises(SceneError, match=r"\[design\]") as info:
        sc.builtin_scene("fig4").design_problem()
    assert info.value.key == "design"


BAD = [
    ("unknown key", DESIGN.replace("minimize", "minimise"), "design.minimise", "'minimize'"),
    (
        "both senses",
        DESIGN.replace('minimize = "energy"', 'minimize = "energy"\nmaximize = "opening"'),
        "design.minimize",
        "exactly one",
    ),
    ("no sense", DESIGN.replace('minimize = "energy"\n', ""), "design.minimize", "exactly one"),
    ("bad quantity", DESIGN.replace('minimize = "energy"', 'minimize = "energie"'), "design.minimize", "'energy'"),
    ("unknown variable", DESIGN.replace('["R1", "b"]', '["R1", "bb"]'), "design.bounds.b", "one of the keys"),
    (
        "variable typo",
        DESIGN.replace('["R1", "b"]', '["R1", "bb"]').replace("b = [0.3", "bb = [0.3"),
        "design.variables[1]",
        "did you mean 'b'",
    ),
    ("missing bounds", DESIGN.replace("b = [0.3, 2.0]\n", ""), "design.bounds.b", "every variable needs bounds"),
    ("bounds not numbers", DESIGN.replace("[0.3, 2.0]", '[0.3, "x"]'), "design.bounds.b[1]", "a finite number"),
    ("reversed bounds", DESIGN.replace("[0.3, 2.0]", "[2.0, 0.3]"), "design.bounds.b", "lower < upper"),
    ("start outside", DESIGN.replace("[0.3, 2.0]", "[1.5, 2.0]"), "design.bounds.b", "inside the bounds"),
    ("h missing", DESIGN.replace('h = "0.375*h_max"\n', ""), "design.h", "the deformation h"),
    ("h fraction", DESIGN.replace('"0.375*h_max"', '"1.5*h_max"'), "design.h", "fraction of h_max"),
    ("h at h_max", DESIGN.replace('"0.375*h_max"', '"h_max"'), "design.h", "0 <= h < h_max"),
    (
        "constraint without target",
        DESIGN.replace(', equals = "start"', ""),
        "design.constraints[0]",
        "equals = <target>",
    ),
    (
        "constraint target",
        DESIGN.replace('equals = "start"', 'equals = "begin"'),
        "design.constraints[0].equals",
        '"start"',
    ),
    ("method", DESIGN + 'method = "BFGS"\n', "design.method", "'SLSQP'"),
]


@pytest.mark.parametrize("label, design, key, fragment", BAD, ids=[b[0] for b in BAD])
def test_bad_design_tables_name_the_key(label: str, design: str, key: str, fragment: str) -> None:
    if label == "method":  # keys after [design.bounds] would land in that table
        design = design.replace('method = "BFGS"\n', "").replace("[design.bounds]", 'method = "BFGS"\n[design.bounds]')
    with pytest.raises(SceneError) as info:
        _scene(design)
    msg = str(info.value)
    assert info.value.key == key and fragment in msg and "expected" in msg and "got" in msg, msg


def test_equal_angles_at_the_start_name_the_banana_key() -> None:
    with pytest.raises(SceneError, match="refused at alpha1 = alpha2") as info:
        _scene(banana=BANANA.replace("alpha2 = 0.5", "alpha2 = 0.7752"))
    assert info.value.key == "banana.alpha2"


def test_a_surface_scene_has_its_own_coordinates() -> None:
    surface = (
        '[surface]\nU1 = "2 + cos(u)"\nU2 = "sin(u)"\nV1 = "cos(v)"\nV2 = "2*sin(v)"\nu_range = [0, 2]\n'
        "v_range = [-1, 1]\n"
    )
    with pytest.raises(SceneError, match=r"one of \['h'\]") as info:  # no params: h alone may vary
        sc.parse_scene(surface + DESIGN)
    assert info.value.key == "design.variables[0]"
    with pytest.raises(SceneError, match="'opening'") as info:  # the banana's quantities are not a surface's
        sc.parse_scene(
            surface
            + DESIGN.replace('["R1", "b"]', '["h"]')
            .replace("R1 = [0.5, 2.0]\nb = [0.3, 2.0]", "h = [0.1, 0.5]")
            .replace('"volume"', '"opening"')
        )
    assert info.value.key == "design.constraints[0].quantity"


# --------------------------------------------------------------------------- the command
@pytest.fixture
def stub(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(registry._FACTORIES, "banana", stub_family)


def test_optimize_prints_the_table_and_writes_the_result(
    stub: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "d.toml"
    path.write_text(BANANA + DESIGN)
    assert main(["optimize", str(path), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "status: optimal" in out and "constraint residual" in out and "wrote" in out
    data = json.loads((tmp_path / "out" / "design.json").read_text())
    assert data["status"] == "optimal" and data["kkt"]["residual"] <= 1e-10
    assert set(data["x"]) == {"R1", "b"} and (tmp_path / "out" / "design.csv").is_file()
    assert not [p for p in (tmp_path / "out").iterdir() if ".tmp" in p.name]


def test_optimize_json_to_stdout(stub: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "d.toml"
    path.write_text(BANANA + DESIGN)
    assert main(["optimize", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["objective"]["expression"] == "minimize energy"


def test_optimize_an_unreachable_target_writes_then_exits_1(
    stub: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "d.toml"
    path.write_text(BANANA + DESIGN.replace('equals = "start"', "equals = 1e6"))
    assert main(["optimize", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("goursat-sym optimize: DesignError:") and "residual" in err[0]
    assert json.loads((tmp_path / "out" / "design.json").read_text())["status"] == "infeasible"


def test_optimize_a_scene_without_design_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["optimize", "fig4"]) == 1
    assert "SceneError" in capsys.readouterr().err

"""The goursat-sym command line: exit codes 0/1/2, one-line errors, real output."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app import plots
from goursat_sym.app import scene as sc
from goursat_sym.app.cli import main

#: The README's surface (the default of the plot commands).
README_SURFACE = dict(
    U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1), folds=(1.0,)
)


def test_verify_general(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", "--general"]) == 0
    out = capsys.readouterr().out
    assert "isometric" in out and "E(h) - E(0) = 0" in out and "M = 0" in out


def test_usage_error_exits_2() -> None:
    with pytest.raises(SystemExit) as info:
        main(["no-such-command"])
    assert info.value.code == 2


def test_every_subcommand_has_help() -> None:
    for cmd in ("generate", "verify", "run", "energy", "mesh", "plot", "figures", "sweep", "bench"):
        with pytest.raises(SystemExit) as info:
            main([cmd, "--help"])
        assert info.value.code == 0


def test_energy_json_and_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["energy", "--h", "0.0", "0.1", "--rtol", "1e-6", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["E_b"] == 0.0 and rows[1]["E_total"] > 0 and rows[1]["error"] <= 1e-6 * rows[1]["E_total"]
    assert main(["energy", "--h", "-1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "expected h >= 0" in err[0] and "Traceback" not in err[0]


def test_sweep_grid_parse_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "opening", "--grid", "R1"]) == 1
    assert "NAME=v1,v2" in capsys.readouterr().err


@pytest.mark.slow
def test_console_script_runs() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "goursat_sym.app.cli", "bench", "--n", "2000"],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    assert "ns/point" in res.stdout and "ms per h value" in res.stdout


def test_sweep_run_and_mesh(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "s.csv"
    assert (
        main(
            [
                "sweep",
                "opening",
                "--grid",
                "R1=0.7,1.0",
                "b=0.5",
                "d=10",
                "h_frac=0.01",
                "--workers",
                "1",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    lines = out.read_text().splitlines()
    assert lines[0] == "R1,b,d,h_frac,h,dS_bar" and len(lines) == 3 and float(lines[1].split(",")[-1]) > 0
    mesh = tmp_path / "m.stl"
    assert main(["mesh", "shape_only", "--h", "0.1", "--n-u", "8", "--n-v", "8", "--out", str(mesh)]) == 0
    assert mesh.stat().st_size > 1000
    assert main(["mesh", "--h", "0.1", "--out", str(tmp_path / "m.gltf")]) == 1
    assert "expected a suffix among" in capsys.readouterr().err
    assert main(["run", "shape_only", "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "points.csv").exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", sc.list_builtin_scenes())
def test_every_builtin_scene_runs_and_every_design_optimizes(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A built-in scene must succeed wherever the package installs: `run` each, `optimize` each with a [design].

    A scene's paper figures are rendered on their quick grids here: the full ones are
    tests/test_figures.py::test_reproduce_figures_full (the same renderer; Fig. 4 alone is a minute).
    """
    from goursat_sym.app import figures

    monkeypatch.setattr(figures, "render_figures", functools.partial(figures.render_figures, quick=True))
    monkeypatch.chdir(tmp_path)
    assert main(["run", name]) == 0
    csvs = sorted((tmp_path / "goursat_out").rglob("*.csv"))
    assert csvs and all(len(p.read_text(encoding="utf-8").splitlines()) >= 2 for p in csvs)  # a header and rows
    if sc.builtin_scene(name).design is None:
        assert main(["optimize", name]) == 1  # no [design] table: a one-line error, not a crash
        return
    assert main(["optimize", name, "--out", "opt"]) == 0
    data = json.loads((tmp_path / "opt" / "design.json").read_text(encoding="utf-8"))
    assert data["status"] == "optimal" and data["criterion"] == "gradient_tol"
    assert data["kkt"]["projected_gradient_scaled"] <= data["kkt"]["gradient_tol"]


@pytest.mark.slow
def test_plot_commands(tmp_path) -> None:
    for what, extra in (
        ("shell", ["--h", "0.3", "--field", "H", "--n-u", "16"]),
        ("energy", ["--h", "0.0", "0.2", "0.4"]),
        ("traces", ["--h", "0.0", "0.3"]),
    ):
        out = tmp_path / f"{what}.png"
        assert main(["plot", what, *extra, "--out", str(out)]) == 0
        assert out.read_bytes()[:4] == b"\x89PNG" and out.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv",
    [
        ["mesh", "--h", "0.1", "--nv", "8", "--out", "x.vtu"],
        ["plot", "shell", "--h", "0.1", "--nv", "16", "--out", "x.png"],
        ["view", "--nv", "8", "--out", "x.html"],
    ],
)
def test_an_old_grid_flag_is_an_unknown_flag(
    argv: list[str], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``--nv`` is not a flag (the grid counts are ``--n-u``/``--n-v``): argparse's usage error, nothing written."""
    argv = [a if not a.startswith("x.") else str(tmp_path / a) for a in argv]
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2 and "unrecognized arguments: --nv" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_nu_is_poissons_ratio_on_the_command_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """``--nu 8`` is an out-of-range Poisson's ratio (a typed error naming the range), never a grid count."""
    assert main(["mesh", "--h", "0.1", "--nu", "8", "--out", str(tmp_path / "x.vtu")]) == 1
    err = capsys.readouterr().err
    assert "MeshExportError: nu: expected Poisson's ratio in (-1, 0.5], got 8.0" in err
    assert not (tmp_path / "x.vtu").exists()


def test_every_option_of_every_subcommand_has_help() -> None:
    import argparse

    from goursat_sym.app.cli import _parser

    missing = []
    for action in _parser()._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                missing += [
                    f"{name} {a.dest}" for a in sub._actions if not a.help and not isinstance(a, argparse._HelpAction)
                ]
    assert missing == []


@pytest.mark.slow
def test_mesh_of_a_scene_without_field_outputs_writes_its_fields(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The scene asks for points only; the vtu still carries K, H, k1, k2 (a KernelError before)."""
    meshio = pytest.importorskip("meshio")
    scene = tmp_path / "s.toml"
    scene.write_text(
        '[scene]\nname = "p"\n[surface]\nU1 = "2 + cos(u)"\nU2 = "sin(u)"\nV1 = "cos(v)"\n'
        'V2 = "2*sin(v)"\nu_range = [0.0, 1.0]\nv_range = [-1.0, 1.0]\n'
        "[outputs]\npoints = {h = [0.0], n_u = 4, n_v = 4}\n",
        encoding="utf-8",
    )
    out = tmp_path / "m.vtu"
    assert main(["mesh", str(scene), "--h", "0.3", "--n-u", "8", "--n-v", "8", "--out", str(out)]) == 0, (
        capsys.readouterr().err
    )
    m = meshio.read(out)
    assert m.points.shape == (64, 3) and set(m.point_data) >= {"K", "H", "k1", "k2"}
    assert all(bool((abs(x) < 1e300).all()) for x in m.point_data.values())


def test_plot_energy_without_h_draws_a_range(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    seen: dict[str, np.ndarray] = {}
    real = plots.plot_energy

    def spy(s: gs.GoursatSurface, hs: np.ndarray, **kw: float) -> object:
        seen["hs"] = np.asarray(hs)
        return real(s, hs[::10], **kw)  # draw a few: the point is the range asked for

    monkeypatch.setattr(plots, "plot_energy", spy)
    assert main(["plot", "energy", "--out", str(tmp_path / "e.png")]) == 0
    s = gs.GoursatSurface(**README_SURFACE)
    hs = seen["hs"]
    assert hs.size == 50 and hs[0] == 0.0 and hs[-1] == pytest.approx(0.99 * s.h_max, rel=1e-12)
    assert (tmp_path / "e.png").stat().st_size > 0


def test_plot_shell_draws_one_panel_per_h(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    figs = []
    real = plots.save_figure
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: (figs.append(fig), real(fig, path))[1])
    assert (
        main(["plot", "shell", "--h", "0.1", "0.4", "--n-u", "12", "--n-v", "8", "--out", str(tmp_path / "s.png")]) == 0
    )
    panels = [ax for ax in figs[0].axes if ax.name == "3d"]
    assert [ax.get_title() for ax in panels] == ["K at h = 0.1", "K at h = 0.4"]
    for ax in panels:  # equal axis scales
        spans = [np.ptp(lim) for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
        assert max(spans) == pytest.approx(min(spans), rel=1e-9)


def test_run_into_an_unwritable_folder_is_an_output_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """EPERM on the staging folder (an immutable or read-only folder; root ignores plain modes)."""
    import tempfile

    def refuse(*args: object, **kwargs: object) -> str:
        raise PermissionError(1, "Operation not permitted", str(tmp_path / ".scene-staging-x"))

    monkeypatch.setattr(tempfile, "mkdtemp", refuse)
    assert main(["run", "shape_only", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "OutputError" in err and "expected a folder this process can write" in err and "--out" in err
    assert list(tmp_path.iterdir()) == []

"""A scene's [sweep] and [fit] tables drive `goursat-sym sweep --scene` and `goursat-sym fit` on the scene's family."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app.cli import main

SURFACE = """[scene]
name = "fam"
[surface]
U1 = "1.2 + c*cos(u)"
U2 = "sin(u)*(1 + 0.2*cos(u))"
V1 = "cos(v)"
V2 = "1.5*sin(v)"
u_range = [0.0, 1.5]
v_range = [-1.0, 1.0]
folds = [1.0]
params = {c = 0.5}
"""
USER = dict(
    U1="1.2 + c*cos(u)",
    U2="sin(u)*(1 + 0.2*cos(u))",
    V1="cos(v)",
    V2="1.5*sin(v)",
    u_range=(0, 1.5),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"c": 0.5},
)


def _rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


def test_a_sweep_table_runs_on_the_scene_family(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = tmp_path / "s.toml"
    scene.write_text(
        SURFACE + '[sweep]\nquantity = "total"\ngrid = {c = [0.4, 0.5], h_frac = [0.2]}\n', encoding="utf-8"
    )
    assert main(["sweep", "--scene", str(scene), "--workers", "1"]) == 0
    rows = _rows(capsys.readouterr().out)
    s = gs.GoursatSurface(**USER)
    assert [r["c"] for r in rows] == ["0.4", "0.5"]
    for r in rows:  # the CSV's repr reads back bit for bit
        m = s.with_params(c=float(r["c"]))
        assert float(r["h"]) == 0.2 * m.h_max and float(r["W"]) == float(m.total_energy(float(r["h"])))
    # the command line's grid and h replace the table's
    assert main(["sweep", "--scene", str(scene), "--workers", "1", "--grid", "c=0.45", "--grid", "h=0.1"]) == 0
    (row,) = _rows(capsys.readouterr().out)
    assert float(row["W"]) == float(s.with_params(c=0.45).total_energy(0.1))


def test_a_sweep_table_names_its_bad_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = tmp_path / "s.toml"
    scene.write_text(SURFACE + '[sweep]\nquantity = "total"\ngrid = {cc = [0.4]}\n', encoding="utf-8")
    assert main(["sweep", "--scene", str(scene)]) == 1
    err = capsys.readouterr().err
    assert "sweep.grid.cc" in err and "did you mean 'c'" in err
    scene.write_text(SURFACE + '[sweep]\nquantiti = "total"\n', encoding="utf-8")
    assert main(["sweep", "--scene", str(scene)]) == 1
    assert "did you mean 'quantity'" in capsys.readouterr().err


def test_a_banana_scene_sweeps_around_its_member(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(["sweep", "lambda", "--scene", "fig3", "--workers", "1", "--grid", "d=10,12", "--grid", "h_frac=0.5"]) == 0
    )
    rows = _rows(capsys.readouterr().out)
    for r in rows:  # fig3: the Fig. 3 shell; only d and h vary
        sh = gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=float(r["d"]), v0=0.94, fold="jun1")
        assert float(r["lambda"]) == sh.vertical_deformation(0.5 * sh.h_max)


@pytest.mark.slow
def test_a_fit_table_gives_the_scan_and_what_to_fit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    s = gs.GoursatSurface(**USER)
    uu, vv = np.meshgrid(np.linspace(0.05, 1.45, 40), np.linspace(-0.9, 0.9, 30))
    pts = s.with_params(c=0.37).points(uu, vv, 0.41).reshape(-1, 3)
    np.savetxt(tmp_path / "scan.csv", pts, delimiter=",", header="x,y,z", comments="")
    scene = tmp_path / "s.toml"
    scene.write_text(SURFACE + '[fit]\npoints = "scan.csv"\nwrt = ["c", "h"]\nh = 0.3\n', encoding="utf-8")
    monkeypatch.chdir(tmp_path)  # the table's scan is relative to where the command runs
    assert main(["fit", "s.toml", "--out", "out"]) == 0, capsys.readouterr().err
    from goursat_sym.app.scene import load_scene

    fitted = load_scene(tmp_path / "out" / "fam_fit.toml")
    assert abs(fitted.values["c"] - 0.37) < 1e-8

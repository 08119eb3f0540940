"""goursat_sym.app.figures: single figures in-process (coarse grids), and scripts/reproduce_figures.py end to end.

The full run (~90-250 s on the 2-core machine of 2026-12-16) runs once per CI run.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from goursat_sym.app.figures import FIGURES, render_figures
from goursat_sym.errors import PlotError

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "reproduce_figures.py"


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    header = path.read_text(encoding="utf-8").splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def _is_png(path: Path, min_size: int = 20_000) -> bool:
    return path.is_file() and path.stat().st_size > min_size and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_render_figures_quick_returns_the_files_of_each_figure(tmp_path: Path) -> None:
    written = render_figures(("fig3", "fig1"), tmp_path, quick=True, quiet=True)
    assert list(written) == ["fig1", "fig3", "summary"]  # the package's order, whatever the order asked
    for name in ("fig1", "fig3"):
        png, *csvs = written[name]
        assert png == tmp_path / f"{name}.png" and _is_png(png)
        assert csvs and all(p.suffix == ".csv" and p.parent == tmp_path and p.is_file() for p in csvs)
        assert all(p.name.startswith(name) for p in csvs)
    files = sorted(p for paths in written.values() for p in paths)
    assert files == sorted(tmp_path.iterdir())  # nothing else written, no temporary file left
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert summary["quick"] is True and set(summary) == {"quick", "fig1", "fig3", "wall_time_s"}
    assert summary["fig3"]["h_max"] == pytest.approx(0.5334, abs=1e-4)
    assert summary["fig1"]["folds"] == [pytest.approx(summary["fig1"]["u_jun1"])]
    _, energy = _read_csv(tmp_path / "fig3e_energy.csv")
    np.testing.assert_allclose(energy[:, 3], energy[:, 1] + energy[:, 2], rtol=1e-12)
    assert energy.shape == (12, 4) and np.all(np.diff(energy[:, 0]) > 0) and np.all(energy[1:, 1] > 0)


def test_render_figures_rejects_an_unknown_name_before_computing(tmp_path: Path) -> None:
    with pytest.raises(PlotError, match=r"expected names among fig1, fig2, fig3, fig4, got 'fig5'"):
        render_figures("fig1,fig5", tmp_path / "out", quick=True, quiet=True)
    assert not (tmp_path / "out").exists()
    assert list(FIGURES) == ["fig1", "fig2", "fig3", "fig4"]


@pytest.mark.slow
def test_script_renders_one_quick_figure(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--quiet", "--only", "fig2", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert f"to {tmp_path}" in proc.stdout and "wall time" in proc.stdout
    assert _is_png(tmp_path / "fig2.png") and not (tmp_path / "fig1.png").exists()
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    # config (1) has no fold: it never closes; the tangent-fold config (4) closes near h_max
    assert summary["fig2"]["config1"]["folds_u"] == []
    assert summary["fig2"]["config4"]["opening_area_sign"]["0.99"] == -1


@pytest.mark.slow
def test_script_reports_an_unknown_figure_as_a_usage_error(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--only", "fig9", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "got 'fig9'" in proc.stderr


@pytest.mark.slow
def test_reproduce_figures_full(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quiet", "--out", str(tmp_path)], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    assert "wall time" in proc.stdout
    for k in range(1, 5):
        assert _is_png(tmp_path / f"fig{k}.png"), k
    assert not list(tmp_path.glob(".*.tmp")), "temporary files left behind"

    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert {"fig1", "fig2", "fig3", "fig4"} <= set(summary)
    assert summary["fig3"]["h_max"] == pytest.approx(0.5334, abs=1e-4)

    expected = {
        "fig3e_energy.csv": ["h", "E_b", "E_fold", "E_total"],
        "fig3c_meridional_curvature.csv": ["h", "k_meridional"],
        "fig2b_config2_h0.5hmax.csv": ["u", "x", "y"],
        "fig4ab_vary_d_R1_0.71.csv": ["h", "one_minus_lambda", "dS_bar", "E_b", "E_fold", "W"],
    }
    for name, columns in expected.items():
        header, data = _read_csv(tmp_path / name)
        assert header == columns, name
        assert data.shape[1] == len(columns) and data.shape[0] >= 10, name
        assert np.all(np.isfinite(data)), name
    _, energy = _read_csv(tmp_path / "fig3e_energy.csv")
    np.testing.assert_allclose(energy[:, 3], energy[:, 1] + energy[:, 2], rtol=1e-12)
    assert np.all(np.diff(energy[:, 0]) > 0)

    # Fig. 4d: converged wherever an admissible shape exists (see studies.vary_R1_constant_opening)
    d4 = summary["fig4"]
    for key, entry in d4["fig4d"].items():
        assert entry["n_converged"] == entry["n_feasible"] >= 5, key  # every feasible R1 converged


def test_fig1_png_has_a_blank_border(tmp_path: Path) -> None:
    """tight_layout ignores 3-D tick labels: Fig. 1's were cut at the bottom edge; now every edge is blank."""
    import matplotlib.image as mpimg

    from goursat_sym.app.figures import render_figures

    png = render_figures(("fig1",), tmp_path, quick=True, quiet=True)["fig1"][0]
    img = mpimg.imread(png)[..., :3]
    for name, edge in (("top", img[:4]), ("bottom", img[-4:]), ("left", img[:, :4]), ("right", img[:, -4:])):
        assert edge.min() > 0.9, f"{name} edge of fig1.png is not blank: a label runs off the page"

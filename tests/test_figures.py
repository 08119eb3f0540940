"""scripts/reproduce_figures.py end to end: the full figure run (~250 s on the 2-core machine of 2026-12-16), once per CI run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "reproduce_figures.py"


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    header = path.read_text(encoding="utf-8").splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.mark.slow
def test_reproduce_figures_full(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quiet", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "wall time" in proc.stdout
    for k in range(1, 5):
        png = tmp_path / f"fig{k}.png"
        assert png.is_file() and png.stat().st_size > 20_000, png
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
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

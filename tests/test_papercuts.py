"""Rough spots a new user hits (issue 12, item 5): each one failed before its fix."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym import errors as E
from goursat_sym.app import plots
from goursat_sym.app.cli import main

ROOT = Path(__file__).resolve().parents[1]
README_SURFACE = dict(
    U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1), folds=(1.0,)
)


def test_curvatures_unpack_like_a_tuple() -> None:
    s = gs.GoursatSurface(**README_SURFACE)
    K, H, k1, k2 = s.curvatures(1.5, 0.3, 0.5)
    c = s.curvatures(1.5, 0.3, 0.5)
    assert (K, H, k1, k2) == (c.K, c.H, c.k1, c.k2)
    assert float(k1) >= float(k2) and math.isclose(float(k1 * k2), float(K), rel_tol=1e-12)


def test_nan_parameter_is_a_parameter_value_error() -> None:
    with pytest.raises(E.ParameterValueError, match=r"params\['a'\]: expected a finite number, got nan"):
        gs.GoursatSurface(
            U1="a + cos(u)",
            U2="sin(u)",
            V1="cos(v)",
            V2="sin(v)",
            u_range=(0, 1),
            v_range=(-1, 1),
            params={"a": math.nan},
        )
    assert not issubclass(E.ParameterValueError, E.MissingParameterError)


def test_unused_parameter_warns_and_used_ones_do_not() -> None:
    kw = dict(U1="a + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)", u_range=(0, 1), v_range=(-1, 1))
    with pytest.warns(E.UnusedParameterWarning, match=r"\['aa'\].*no expression uses them"):
        gs.GoursatSurface(**kw, params={"a": 2.0, "aa": 1.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error", E.UnusedParameterWarning)
        gs.GoursatSurface(**kw, params={"a": 2.0})
        gs.banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94)  # built-ins: one parameter list for all modules


def test_accuracy_warning_names_the_real_cause_at_small_h() -> None:
    """At h = 1e-10 the budget runs out in the sqrt(h) layer at a zero of w, not near h_max (0.93)."""
    s = gs.GoursatSurface(
        U1="3 + cos(u)", U2="sin(u)", V1="cos(v)", V2="1.5*sin(v)", u_range=(0, 6), v_range=(-1, 1), folds="tangent"
    )
    assert s.h_max == pytest.approx(0.9276, abs=1e-4)
    with pytest.warns(E.AccuracyWarning) as rec:
        s.bending_energy(1e-10, rtol=1e-12)
    msg = str(rec[0].message)
    assert "zero of w" in msg and "sqrt(h)" in msg and "h_max" not in msg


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


@pytest.mark.slow
def test_quickstart_says_whether_the_cache_was_warm(tmp_path: Path) -> None:
    env = {**os.environ, "GOURSAT_SYM_CACHE": str(tmp_path / "cache")}
    runs = [
        subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "quickstart.py")],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        for _ in range(2)
    ]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr[-500:]
    assert "cold cache" in runs[0].stdout.splitlines()[-1]
    assert "warm cache" in runs[1].stdout.splitlines()[-1]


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

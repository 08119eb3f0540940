"""The kernel rows report non-finite outputs exactly, so a fold line takes its general path only where needed.

The point-by-point drivers do not screen their outputs (they return
``STATUS_MAYBE_NONFINITE``); :meth:`Kernels.rows` screens them.  The fold energy,
the fold force and the fold energy gradient read a fold line through
:func:`goursat_sym.runtime.fold_line.fold_sides`, whose general path
(``evaluate_flat``: edge limits or the error naming the point) is counted here:
never taken on a regular surface, taken where an output is not finite.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import NonFiniteError, RestShapeWarning
from goursat_sym.kernelspec import STATUS_LIBM, STATUS_MAYBE_NONFINITE
from goursat_sym.runtime import fold_line
from goursat_sym.runtime.kernels import Kernels

#: The surface of tests/test_gradients_energy.py with its fixed fold: two parameters, a zero of w inside u_range.
TWO = dict(
    U1="a + cos(u)",
    U2="b*sin(u)",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0, 3),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"a": 2.0, "b": 1.0},
)


@pytest.fixture(scope="module")
def two() -> gs.GoursatSurface:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RestShapeWarning)  # the reflected rest section at the zero of w
        return gs.GoursatSurface(**TWO)


@pytest.fixture
def general_path(monkeypatch) -> list[str]:
    """The families for which a fold line took the general path (one entry per side evaluated)."""
    calls: list[str] = []
    real = fold_line.evaluate_flat

    def counted(s, family, *args, **kw):
        calls.append(family)
        return real(s, family, *args, **kw)

    monkeypatch.setattr(fold_line, "evaluate_flat", counted)
    return calls


def _nan_on_fold_lines(monkeypatch, s: gs.GoursatSurface, family: str) -> None:
    """Make the driver of ``family`` write NaN at the first point of every call with a scalar piece id.

    Those are the fold-line calls (one piece per side); the general path passes an array of
    piece ids and gets the true values, so a result that reads the general path is unchanged.
    """
    module = s.compiled.kernels.module
    real = getattr(module, family, None)
    if real is None:  # a family computed from the shared jet kernels (runtime.jet_chain)
        _nan_on_chained_fold_lines(monkeypatch, family)
        return

    def poisoned(pid, *rest):
        st = real(pid, *rest)
        out, lo = rest[-5], rest[-4]
        if pid.shape[0] == 1:
            out[:, lo] = np.nan
        return st

    monkeypatch.setattr(module, family, poisoned)


def _nan_on_chained_fold_lines(monkeypatch, family: str) -> None:
    """As :func:`_nan_on_fold_lines` for a chained family: NaN at the first point of its rows when the piece id
    given is one scalar (the fold-line calls)."""
    real = Kernels._chained

    def poisoned(self, fam, params, arrays, n, locator):
        rows, bad = real(self, fam, params, arrays, n, locator)
        if fam == family and arrays[0].dtype == np.int64 and arrays[0].shape[0] == 1:
            rows = rows.copy()
            rows[:, 0] = np.nan
            bad = True
        return rows, bad

    monkeypatch.setattr(Kernels, "_chained", poisoned)


def test_status_bits_are_distinct_single_bits() -> None:
    assert {STATUS_LIBM, STATUS_MAYBE_NONFINITE} == {1, 2}


def test_rows_report_non_finite_outputs_exactly(fold_u3) -> None:
    """Point-by-point (meridian, forms_rest) and vectorised (curvature, 5000 points) drivers alike."""
    c = fold_u3.compiled
    k = c.kernels
    v = np.linspace(-0.9, 0.9, 7)
    rows, bad = k.rows("meridian", c.param_values, v, 0.1)
    assert not bad and np.allclose(rows[0], np.cos(v), rtol=1e-15) and np.allclose(rows[1], 2 * np.sin(v), rtol=1e-15)
    assert k.rows("meridian", c.param_values, np.r_[v, np.nan], 0.1)[1]
    assert not k.rows("forms_rest", c.param_values, 0.5, v, 1.0, pid=0)[1]
    assert k.rows("forms_rest", c.param_values, 0.5, np.r_[v, np.nan], 1.0, pid=0)[1]
    u = np.linspace(0.1, 0.9, 5000)
    assert not k.rows("curvature", c.param_values, u, 0.3, 0.1, 1.0, pid=0)[1]
    u[1234] = np.nan
    assert k.rows("curvature", c.param_values, u, 0.3, 0.1, 1.0, pid=0)[1]


def test_regular_fold_lines_take_no_general_path(fold_u3, general_path) -> None:
    """The README surface: its fold energy (README value) and fold force read the rows once."""
    E = fold_u3.fold_energy(0.5, sigma=2 / 3**0.5, rtol=1e-10)
    assert E == pytest.approx(0.003142118196, abs=1e-12)
    assert fold_u3.fold_energy(0.1, rtol=1e-10) > 0
    assert fold_u3.fold_force(0.1, rtol=1e-10) > 0
    assert general_path == []


def test_regular_fold_gradient_takes_no_general_path(two, general_path) -> None:
    E, _, g = two.fold_energy(0.2, grad=True, rtol=1e-10)
    assert E > 0 and all(np.isfinite(x) for x in g.values())
    assert general_path == []


def test_non_finite_fold_rows_take_the_general_path(fold_u3, monkeypatch, general_path) -> None:
    """NaN in the fold-line rows: the general path's values replace them (the energy and force are unchanged)."""
    E, F = fold_u3.fold_energy(0.1, rtol=1e-10), fold_u3.fold_force(0.1, rtol=1e-10)
    _nan_on_fold_lines(monkeypatch, fold_u3, "normal_delta")
    _nan_on_fold_lines(monkeypatch, fold_u3, "normal_dh")
    assert fold_u3.fold_energy(0.1, rtol=1e-10) == pytest.approx(E, rel=1e-14)
    assert fold_u3.fold_force(0.1, rtol=1e-10) == pytest.approx(F, rel=1e-14)
    assert {"normal_delta", "normal_dh"} <= set(general_path)


def test_non_finite_fold_gradient_rows_take_the_general_path(two, monkeypatch, general_path) -> None:
    """The gradient reads the fold line as the energy does: NaN rows are replaced, never returned."""
    _, _, g = two.fold_energy(0.2, grad=True, rtol=1e-10)
    for family in ("fold", "fold_dp"):
        _nan_on_fold_lines(monkeypatch, two, family)
    _, _, g2 = two.fold_energy(0.2, grad=True, rtol=1e-10)
    for name in g:
        assert g2[name] == pytest.approx(g[name], rel=1e-14)
    assert {"fold", "fold_dp"} <= set(general_path)


def test_non_finite_values_everywhere_are_the_typed_error(fold_u3, monkeypatch) -> None:
    """Where the general path finds them too (not on the edge V2'^2 = h V1'^2), the error names the point."""
    module = fold_u3.compiled.kernels.module
    fold_u3.fold_energy(0.1)  # loads normal_delta
    real = module.normal_delta

    def poisoned(pid, *rest):
        st = real(pid, *rest)
        rest[-5][:, rest[-4]] = np.nan
        return st

    monkeypatch.setattr(module, "normal_delta", poisoned)
    with pytest.raises(NonFiniteError, match="normal_delta: expected finite values"):
        fold_u3.fold_energy(0.1)

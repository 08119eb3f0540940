"""The bending energy's error estimate and rtol, rung by rung, and its building blocks.

Sections: 1. the cubature (:mod:`goursat_sym.runtime.cubature`) against
closed forms: exactness of the tensor rule, the blocks of new cells, splits,
marking, and the adaptive loop on integrands with an end-point singularity, a
conical kink and a layer, where the estimate must stay above the true error;
2. the panels: the grading ratio against its Bernstein-ellipse formula, the
sub-layer grading at a zero of w; 3. the energies on the reference cases
(sqrt(h) layers at zeros of w, conical kinks at umbilics, h near h_max, small
h; paper and Koiter): on every rung of the rtol ladder the achieved error
against the rtol 1e-14 value is at most rtol, and the estimate is at least the
achieved error.  (The rtol 1e-14 values themselves are checked against
dblquad, nested quad and mpmath in test_energy_reference.py and
test_energy_stability.py.)  ``pytest -s`` prints the est/true ratios.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import AccuracyWarning
from goursat_sym.runtime import energy as en
from goursat_sym.runtime.cubature import GAMMA, adapt, evaluate, evaluate_tensor, mark, split
from goursat_sym.runtime.panels import MIN_RATIO, SUBLAYER_WIDTH, grading_ratio, u_breaks
from goursat_sym.runtime.quadrature import graded_breaks

LADDER = (1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12)


# ===================================================================== 1. cubature
def _separable(fu, fv):
    return lambda u, v: np.multiply.outer(fu(u), fv(v)).reshape(-1)


def test_tensor_rule_is_exact_to_degree_22_and_the_estimates_vanish_to_13() -> None:
    ub, vb = np.array([-1.0, 0.2, 1.5]), np.array([0.0, 0.7, 2.0])
    for p, q in ((22, 0), (0, 22), (13, 13), (22, 22)):
        cells, n = evaluate_tensor(_separable(lambda u, p=p: u**p, lambda v, q=q: v**q), ub, vb)
        exact = (1.5 ** (p + 1) - (-1.0) ** (p + 1)) / (p + 1) * 2.0 ** (q + 1) / (q + 1)
        assert n == 225 * 4 and abs(cells.q.sum() - exact) <= 1e-13 * abs(exact), (p, q)
        for deg, e in ((p, cells.eu), (q, cells.ev)):
            if deg <= 13:
                assert np.all(e <= 1e-13 * np.abs(cells.q).max()), (p, q)


def _mixed(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return (np.exp(u)[:, None] * np.cos(v)[None, :] + np.sin(u[:, None] * v[None, :])).reshape(-1)


def test_blocks_of_new_cells_equal_cell_by_cell_evaluation() -> None:
    for fn in (_separable(np.exp, np.cos), _mixed):
        box = np.array(
            [
                [0.0, 1.0, 0.0, 1.0],
                [1.0, 2.0, 0.0, 1.0],
                [0.0, 1.0, 1.0, 1.5],
                [1.0, 1.5, 1.0, 1.5],
                [1.5, 2.0, 1.0, 1.25],
                [1.5, 2.0, 1.25, 1.5],
                [0.0, 2.0, 1.5, 3.0],
            ]
        )
        cells, n = evaluate(fn, box)
        assert n == 225 * len(box) and len(cells) == len(box)
        for b in box:
            one, _ = evaluate_tensor(fn, b[:2], b[2:])
            i = int(np.nonzero((cells.box == b).all(axis=1))[0][0])
            assert abs(cells.q[i] - one.q[0]) <= 1e-15 * abs(one.q[0])
            assert cells.eu[i] == pytest.approx(one.eu[0], rel=1e-9, abs=1e-17)
            assert cells.ev[i] == pytest.approx(one.ev[0], rel=1e-9, abs=1e-17)


def test_split_tiles_its_parents() -> None:
    box = np.array([[0.0, 1.0, 0.0, 2.0], [1.0, 3.0, 0.0, 2.0], [0.0, 3.0, 2.0, 3.0]])
    mu, mv = np.array([True, False, True]), np.array([False, True, True])
    kids = split(box, mu, mv)
    assert len(kids) == 2 + 2 + 4

    def area(b: np.ndarray) -> np.ndarray:
        return (b[:, 1] - b[:, 0]) * (b[:, 3] - b[:, 2])

    assert area(kids).sum() == area(box).sum()
    for b in box:
        inside = (kids[:, 0] >= b[0]) & (kids[:, 1] <= b[1]) & (kids[:, 2] >= b[2]) & (kids[:, 3] <= b[3])
        assert area(kids[inside]).sum() == area(b[None])[0]


def test_mark_leaves_at_most_the_target_unmarked_and_marks_no_more() -> None:
    cells, _ = evaluate_tensor(_separable(np.sqrt, np.exp), np.linspace(0, 1, 9), np.linspace(0, 1, 5))
    e = np.concatenate([cells.eu, cells.ev])
    for target in (0.5 * e.sum(), 1e-3 * e.sum(), 1e-9 * e.sum()):
        mu, mv = mark(cells, target)
        m = np.concatenate([mu, mv])
        assert e[~m].sum() <= target
        assert e[m].min() >= e[~m].max(initial=0.0)
        assert e[~m].sum() + e[m].min() > target  # one fewer would not do
    mu, mv = mark(cells, 0.0, most=3)
    assert mu.sum() + mv.sum() == 3


CLOSED_FORMS = {
    # sqrt end point in u: int_0^1 sqrt(u) du int_0^1 cos(v) dv
    "sqrt end": (_separable(np.sqrt, np.cos), (0.0, 1.0), (0.0, 1.0), 2.0 / 3.0 * math.sin(1.0)),
    # a layer of width 1e-3 at u = 0 (as the sqrt(h) layer at a zero of w): int_{-1}^{1} sqrt(u^2 + d^2) du * 2
    "layer": (
        _separable(lambda u: np.sqrt(u * u + 1e-6), np.ones_like),
        (-1.0, 0.0, 1.0),
        (0.0, 2.0),
        2.0 * (math.sqrt(1 + 1e-6) + 1e-6 * math.asinh(1 / 1e-3)),
    ),
    # a conical kink inside a cell (as at an umbilic): int over [-1, 1]^2 of sqrt(u^2 + v^2)
    "cone": (lambda u, v: np.hypot(u[:, None] - 0.1, v[None, :] - 0.2).reshape(-1), (-1.0, 1.0), (-1.0, 1.0), None),
}


def _cone_exact() -> float:
    """int over [-1.1, 0.9] x [-1.2, 0.8] of r: the sum over the four quadrants of the corner integrals."""

    def corner(a: float, b: float) -> float:  # int_0^a int_0^b sqrt(x^2 + y^2) dy dx
        r = math.hypot(a, b)
        return (2 * a * b * r + a**3 * math.log((b + r) / a) + b**3 * math.log((a + r) / b)) / 6.0

    return sum(corner(a, b) for a in (1.1, 0.9) for b in (1.2, 0.8))


@pytest.mark.parametrize("name", list(CLOSED_FORMS))
def test_adapt_meets_rtol_and_the_estimate_bounds_the_error(name: str) -> None:
    fn, ub, vb, exact = CLOSED_FORMS[name]
    exact = _cone_exact() if exact is None else exact
    print(f"\n{name}: rtol, nodes, true/|I|, estimate/true")
    for rtol in LADDER:
        r = adapt(fn, np.array(ub), np.array(vb), rtol, 4_000_000, 60)
        true = abs(r.value - exact) / abs(exact)
        print(f"  {rtol:.0e} {r.nodes:8d} {true:.1e} {r.error / abs(exact) / max(true, 1e-300):.1e}")
        assert r.status == "ok" and r.error <= rtol * abs(r.value)
        assert true <= rtol
        if true > 1e-14:  # above the rounding of the sums
            assert r.error >= abs(r.value - exact), (name, rtol)


def test_adapt_stops_at_the_node_budget() -> None:
    fn = _separable(lambda u: np.abs(u - 1 / 3) ** 0.25, np.ones_like)
    r = adapt(fn, np.array([0.0, 1.0]), np.array([0.0, 1.0]), 1e-14, 20 * 225, 60)
    assert r.status == "budget" and r.nodes <= 20 * 225 and r.error > 1e-14 * abs(r.value)


# ======================================================================= 2. panels
@pytest.mark.parametrize("rtol", [1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14])
def test_grading_ratio_puts_the_gauss_error_of_a_graded_panel_at_rtol(rtol: float) -> None:
    """A panel [r D, D], its end x = 2 r / (1 - r) half-widths from a singularity at 0: rho(x)^-14 = rtol."""
    r = grading_ratio(rtol)
    x = 2 * r / (1 - r)
    rho = x + math.sqrt(x * x + 1)
    assert rho**-14 == pytest.approx(rtol, rel=1e-9)
    assert grading_ratio(1e-2) == MIN_RATIO < grading_ratio(1e-4) and grading_ratio(None) == 0.3


def test_graded_breaks_have_no_sliver_panel() -> None:
    for target in (1e-6, 1.2e-6, 1.9e-6, 3e-6):
        br = graded_breaks(0.0, 1.0, target, None, ratio=0.3)
        w = np.diff(br)
        assert br[1] == target and np.all(w[1:] >= w[:-1] * (1 - 1e-12))  # widths grow away from the end
        assert w[1] >= 0.5 * target  # the sliver the old loop left: w[1] = 0.05 target at target = 1.9e-6
        fine = graded_breaks(0.0, 1.0, target, None, ratio=0.3, finer=(target * 1e-3, None))
        assert fine[1] == pytest.approx(target * 1e-3) and set(br) <= set(fine)


def test_u_breaks_grade_the_sublayer_at_a_zero_of_w(tangent: gs.GoursatSurface) -> None:
    c = tangent.compiled
    (z,) = c.structure.tangency
    for h, rtol, graded in ((1e-4, 1e-8, True), (1e-4, 1e-4, False), (1e-8, 1e-6, True), (1e-8, 1e-2, False)):
        br = u_breaks(c, h, rtol)
        inner = min(br[br > z][0] - z, z - br[br < z][-1])
        assert (inner <= SUBLAYER_WIDTH * h * (1 + 1e-9)) == graded, (h, rtol, inner)


# ===================================================================== 3. energies
#: (fixture, h or fraction of h_max, models, lowest rung): small meshes, < 0.1 s per rung.
CASES = [
    ("banana", 0.1, ("paper", "koiter"), 1e-12),  # the benchmark case: tangent fold, umbilic kinks
    ("banana", 1e-4, ("paper",), 1e-12),  # sqrt(h) layers and sub-layers at two zeros of w
    ("tangent", 1e-6, ("paper", "koiter"), 1e-12),  # an unfolded zero of w
    ("tangent", 1e-8, ("paper",), 1e-10),  # small h: the sub-layer is below the node spacing
    ("fold_u3", 1.2, ("paper",), 1e-12),  # umbilic kinks (dblquad loses digits there)
    ("fold_u3", "hmax6", ("paper",), 1e-10),  # h = h_max (1 - 1e-6): the v ends
    ("plain", 1e-4, ("paper",), 1e-12),  # a zero of w just outside u_range
]


def _reference(s: gs.GoursatSurface, h: float, model: str) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # h = 1e-8 and h_max (1 - 1e-6) stop at the float64 floor
        return en._bending_once(s.compiled, h, 1e-14, model, 0.3).value


@pytest.mark.parametrize(("name", "hh", "models", "lowest"), CASES)
def test_ladder_achieved_error_and_estimate(request, name, hh, models, lowest) -> None:
    s = request.getfixturevalue(name)
    h = s.h_max * (1 - 1e-6) if hh == "hmax6" else hh
    for model in models:
        ref = _reference(s, h, model)
        print(f"\n{name} h={h:.6g} {model}: rtol, nodes, achieved, estimate / achieved")
        for rtol in (r for r in LADDER if r >= lowest):
            with warnings.catch_warnings():
                warnings.simplefilter("error", AccuracyWarning)
                r = en._bending_once(s.compiled, h, rtol, model, 0.3)
            true = abs(r.value - ref)
            print(f"  {rtol:.0e} {r.nodes:8d} {true / ref:.1e} {r.error / max(true, 1e-300):.1e}")
            assert r.error <= rtol * abs(r.value)
            assert true <= rtol * abs(ref), (name, h, model, rtol, true / ref)
            if true > 1e-13 * abs(ref):  # off the rounding of the reference
                assert r.error >= 1.5 * true, (name, h, model, rtol, r.error / true)
    assert GAMMA < 1

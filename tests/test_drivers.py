"""The driver contract: blocks per piece, broadcast scalars, located calls, threads, the lean evaluation path."""

from __future__ import annotations

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import KernelError
from goursat_sym.model.families import banana_surface
from goursat_sym.runtime import fields
from goursat_sym.runtime.locate import locator, points


@pytest.fixture(scope="module")
def banana():
    s0 = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    return banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, folds=(s0.tangency_points()[1],))


def _random(s, n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(*s.u_range, n), rng.uniform(*s.v_range, n)


def test_blocks_of_mixed_pieces_equal_point_by_point(banana) -> None:
    """Random order (every block mixes the three arcs), sorted order and one call per point agree exactly."""
    c = banana.compiled
    uu, vv = _random(c, 5000)
    pid, eps = c.piece_index(uu), c.structure.eps_at(uu)
    mixed = c.kernels("curvature", c.param_values, uu, vv, np.full(uu.size, 0.3), eps, pid=pid)
    order = np.argsort(uu)
    srt = c.kernels("curvature", c.param_values, uu[order], vv[order], 0.3, eps[order], pid=pid[order])
    assert np.array_equal(mixed[order], srt)
    drv = c.kernels.driver("curvature")  # the vectorised driver on one point at a time
    loc = (np.empty(0), np.empty(0, dtype=np.int64))
    one = []
    for i in range(0, 5000, 97):
        out = np.empty((4, 1))
        drv(
            pid[i : i + 1],
            uu[i : i + 1],
            vv[i : i + 1],
            np.array([0.3]),
            eps[i : i + 1],
            c.param_values,
            out,
            0,
            1,
            *loc,
        )
        one.append(out[:, 0])
    assert np.array_equal(np.array(one), mixed[::97])


def test_small_calls_run_the_libm_driver_and_agree(banana) -> None:
    """Below 4096 points the libm point-by-point driver runs (no vectorised compile for small calls)."""
    c = banana.compiled
    uu, vv = _random(c, 5000, 4)
    pid, eps = c.piece_index(uu), c.structure.eps_at(uu)
    big = c.kernels("curvature", c.param_values, uu, vv, 0.3, eps, pid=pid)
    small = np.concatenate(
        [
            c.kernels(
                "curvature",
                c.param_values,
                uu[a : a + 1000],
                vv[a : a + 1000],
                0.3,
                eps[a : a + 1000],
                pid=pid[a : a + 1000],
            )
            for a in range(0, 5000, 1000)
        ]
    )
    scale = np.abs(big).max(axis=1, keepdims=True)
    assert np.all(np.abs(small - big) <= 1e-14 * np.maximum(np.abs(big), scale))


def test_scalar_arguments_broadcast_like_arrays(banana) -> None:
    c = banana.compiled
    uu, vv = _random(c, 3000, 1)
    pid, eps = c.piece_index(uu), c.structure.eps_at(uu)
    full = c.kernels("forms", c.param_values, uu, vv, np.full(3000, 0.2), eps, pid=pid)
    scal = c.kernels("forms", c.param_values, uu, vv, 0.2, eps, pid=pid)
    assert np.array_equal(full, scal)
    u0 = c.kernels("forms", c.param_values, uu[7], vv, 0.2, eps[7], pid=pid[7])
    assert np.array_equal(
        u0,
        c.kernels(
            "forms", c.param_values, np.full(3000, uu[7]), vv, 0.2, np.full(3000, eps[7]), pid=np.full(3000, pid[7])
        ),
    )


def test_located_driver_equals_explicit_pieces_and_signs(banana) -> None:
    """Piece ids and panel signs found inside the driver are those of piece_index and the panel table."""
    c = banana.compiled
    st = c.structure
    uu, vv = _random(c, 4000, 2)
    special = np.array(list(c.junctions) + list(banana.folds) + list(st.breaks))
    uu[: special.size] = special  # on junctions, folds and panel ends
    explicit, _ = c.kernels.rows("curvature", c.param_values, uu, vv, 0.1, st.eps_at(uu), pid=c.piece_index(uu))
    loc = locator(c.junctions, st.breaks, st.eps)
    located, _ = c.kernels.rows("curvature", c.param_values, uu, vv, 0.1, 1.0, pid=0, locator=loc)
    assert np.array_equal(explicit, located)


def test_bad_piece_ids_and_lengths_are_typed_errors(banana) -> None:
    c = banana.compiled
    with pytest.raises(gs.errors.KernelError, match="piece ids in"):
        c.kernels("curvature", c.param_values, np.ones(3), np.zeros(3), 0.1, 1.0, pid=np.array([0, 5, 1]))
    with pytest.raises(gs.errors.KernelError, match="one length"):
        c.kernels("curvature", c.param_values, np.ones(3), np.zeros(4), 0.1, 1.0, pid=0)
    n = 5000  # the vectorised driver: it checks the piece ids itself
    with pytest.raises(gs.errors.KernelError, match="piece ids in"):
        c.kernels("curvature", c.param_values, np.ones(n), np.zeros(n), 0.1, 1.0, pid=np.full(n, 7))


def test_an_index_error_that_is_not_a_piece_id_reaches_the_caller() -> None:
    """Only the drivers' piece-id check becomes the KernelError about pid; any other IndexError (from a
    compilation, say) is raised as it was, not misreported as bad piece ids."""
    from types import SimpleNamespace

    from goursat_sym.runtime.kernels import Kernels

    def driver(*args):
        raise IndexError("tuple index out of range")

    module = SimpleNamespace(
        curvature=driver,
        curvature_exact=driver,
        N_PIECES=1,
        FAMILIES=("curvature",),
        OUTPUTS={"curvature": ("K", "H", "k1", "k2")},
    )
    with pytest.raises(IndexError, match="tuple index"):
        Kernels(module).rows("curvature", np.empty(0), np.ones(5000), np.zeros(5000), 0.1, 1.0, pid=0)


def test_at_point_is_rows_at_one_point_bit_for_bit(banana) -> None:
    """``Kernels.at_point`` (the root finders' one-point call) gives the doubles of ``rows``, for a family along u
    (one closure per piece) and one along v; its arguments are checked once, when it is made."""
    c = banana.compiled
    k, p = c.kernels, c.param_values
    for pid, (a, b) in enumerate(c.piece_ranges):
        f = k.at_point("profile", p, pid=pid)
        for x in np.linspace(a, b, 7):
            assert np.array_equal(f(x), k.rows("profile", p, np.array([x]), pid=np.array([pid]))[0][:, 0])
    g = k.at_point("meridian", p, 0.3)
    for v in np.linspace(*c.v_range, 5):
        assert np.array_equal(g(v), k.rows("meridian", p, np.array([v]), np.array([0.3]))[0][:, 0])
    with pytest.raises(KernelError, match=r"piece ids in \[0, 3\)"):
        k.at_point("profile", p, pid=3)
    with pytest.raises(KernelError, match="expected a piece id"):
        k.at_point("profile", p)
    with pytest.raises(KernelError, match=r"expected values of \['h'\] after the point's 'v', got 0"):
        k.at_point("meridian", p)


def test_grid_threads_are_bit_identical(banana) -> None:
    c = banana.compiled
    u = np.linspace(*c.u_range, 301)
    v = np.linspace(c.v_range[0] * 0.99, c.v_range[1] * 0.99, 200)
    args = (c.param_values, c.piece_index(u), u, v, 0.1, c.structure.eps_at(u))
    one = c.kernels.grid("bending", *args)
    two = c.kernels.grid("bending", *args, threads=2)
    assert np.array_equal(one, two) and np.isfinite(one).all()
    uu, vv = np.repeat(u, v.size), np.tile(v, u.size)
    point = c.kernels("bending", c.param_values, uu, vv, 0.1, c.structure.eps_at(uu), pid=c.piece_index(uu))
    np.testing.assert_allclose(one, point, rtol=1e-13, atol=1e-13 * np.abs(point).max())


@pytest.mark.parametrize("h", [0.0, 0.3, "array", "mixed"])
def test_lean_path_equals_general_path(banana, h) -> None:
    c = banana.compiled
    uu, vv = _random(c, 2000, 3)
    hh = {"array": np.linspace(0.01, 0.5, 2000), "mixed": np.where(np.arange(2000) % 3 == 0, 0.0, 0.2)}.get(h, h)
    lean = fields.evaluate(c, "curvature", uu, vv, hh)
    uf, vf, hf = np.broadcast_arrays(uu, vv, np.asarray(hh, dtype=float))
    general = fields.evaluate_flat(c, "curvature", uf.ravel(), vf.ravel(), hf.ravel()).reshape(lean.shape)
    assert np.array_equal(lean, general)
    covered = points(c, uu, vv, hh) is not None
    assert covered == (h != "mixed")  # mixed rest / deformed h arrays take the general path


def test_lean_path_keeps_shapes_and_edge_limits(banana) -> None:
    c = banana.compiled
    u = np.linspace(*c.u_range, 7)[:, None]
    v = np.linspace(*c.v_range, 5)[None, :]
    out = fields.evaluate(c, "curvature", u, v, c.h_max)  # v ends at h_max: edge limits, never NaN
    assert out.shape == (7, 5, 4) and not np.isnan(out).any()
    K, H, k1, k2 = banana.curvatures(u, v, c.h_max)
    assert np.isinf(H[:, 0]).all() and np.isfinite(K).all()


def test_lean_path_errors_are_the_general_messages(banana) -> None:
    with pytest.raises(gs.errors.DomainError, match=r"index 1 of 3"):
        banana.curvatures(np.array([0.1, np.nan, 0.2]), 0.0, 0.1)
    with pytest.raises(gs.errors.DomainError, match="v_range"):
        banana.curvatures(0.1, 5.0, 0.1)
    with pytest.raises(gs.errors.DeformationError, match="h_max"):
        banana.curvatures(0.1, 0.0, 10.0)


def test_energy_threads_are_bit_identical(banana) -> None:
    for h in (0.1, 1e-4):
        assert banana.total_energy(h, threads=2) == banana.total_energy(h)
    with pytest.raises(gs.errors.KernelError, match="positive integer"):
        banana.bending_energy(0.1, threads=0)


@pytest.mark.parametrize("spread", [1e-3, 0.05, 3.0])
def test_locate_block_is_the_searchsorted_rule_on_one_piece_and_mixed_blocks(spread: float) -> None:
    """Piece ids = searchsorted(junctions, u, 'right'), signs of the panels [b_j, b_j+1) (the last one closed).

    Blocks of points within ``spread`` of a centre: the smallest lie inside one piece and panel (the
    one-range path), the widest straddle junctions and breakpoints; points exactly on them included.
    """
    from goursat_sym.runtime.blocks import BLOCK, locate_block
    from goursat_sym.runtime.locate import locator

    junctions = np.array([0.7, 1.9])
    breaks = np.array([0.0, 0.4, 0.7, 1.3, 2.5, 3.0])  # panels between breakpoints
    signs = np.array([1.0, -1.0, -1.0, 1.0, -1.0])
    loc_f, loc_i = locator(junctions, breaks, signs)
    rng = np.random.default_rng(7)
    for centre in (0.2, 0.4, 0.69, 0.7, 1.0, 1.3, 2.2, 2.9):
        u = np.clip(centre + spread * rng.uniform(-1, 1, 3 * BLOCK), 0.0, 3.0)
        u[::97] = centre
        pid, sign = np.empty(BLOCK, dtype=np.int64), np.empty(BLOCK)
        for c in range(0, u.size, BLOCK):
            m = min(BLOCK, u.size - c)
            locate_block(u, c, m, loc_f, loc_i, pid, sign)
            x = u[c : c + m]
            panel = np.clip(np.searchsorted(breaks, x, "right") - 1, 0, signs.size - 1)
            np.testing.assert_array_equal(pid[:m], np.searchsorted(junctions, x, "right"))
            np.testing.assert_array_equal(sign[:m], signs[panel])
        one = np.array([u[0]])  # a broadcast u: one value for the whole block
        locate_block(one, 5, 100, loc_f, loc_i, pid, sign)
        panel = np.clip(np.searchsorted(breaks, one, "right") - 1, 0, signs.size - 1)
        assert (pid[:100] == np.searchsorted(junctions, one, "right")).all() and (sign[:100] == signs[panel]).all()


def test_locate_point_is_the_same_rule_and_its_interval_holds_one_answer() -> None:
    """:func:`locate_point` gives each point the pid and sign of the searchsorted rule, and [lo, hi) around it
    holds no junction nor breakpoint: its two ends (hi just below) locate to the same pair.  NaN: an empty
    interval (the driver locates the next point again) and piece 0, as :func:`locate_block` gives it.
    """
    from goursat_sym.runtime.blocks import locate_block, locate_point
    from goursat_sym.runtime.locate import locator

    junctions = np.array([0.7, 1.9])
    breaks = np.array([0.0, 0.4, 0.7, 1.3, 2.5, 3.0])
    signs = np.array([1.0, -1.0, -1.0, 1.0, -1.0])
    loc_f, loc_i = locator(junctions, breaks, signs)
    u = np.concatenate([np.linspace(0.0, 3.0, 301), junctions, breaks, np.nextafter(breaks, -np.inf)[1:]])
    panel = np.clip(np.searchsorted(breaks, u, "right") - 1, 0, signs.size - 1)
    for x, p_want, s_want in zip(u, np.searchsorted(junctions, u, "right"), signs[panel]):
        p, s, lo, hi = locate_point(x, loc_f, loc_i)
        assert (p, s) == (p_want, s_want), x
        assert lo <= x < hi, (x, lo, hi)
        assert not np.any((junctions > lo) & (junctions < hi)) and not np.any((breaks > lo) & (breaks < hi))
        for end in (lo, np.nextafter(hi, -np.inf)):
            if np.isfinite(end):
                assert locate_point(end, loc_f, loc_i)[:2] == (p, s), (x, end)
    p, s, lo, hi = locate_point(np.nan, loc_f, loc_i)
    pid, sign = np.empty(1, dtype=np.int64), np.empty(1)
    locate_block(np.array([np.nan]), 0, 1, loc_f, loc_i, pid, sign)
    assert (p, s) == (pid[0], sign[0]) and not lo < hi

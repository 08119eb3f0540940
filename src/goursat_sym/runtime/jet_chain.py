"""Gradient families from the surface's jets: shipped jet kernels, the chain rule for the parameters.

Every gradient family (:data:`goursat_sym.kernelspec.CHAINED_FAMILIES`: ``bending_dh``, ``fold``,
``bending_dp``, ``profile_du`` ...) is an expression in the jets J (U1, U1', ... V2''), h and eps
only, so it is not generated per surface: the surface-independent module ``jet_kernels``
(shipped in ``generated/``; :mod:`goursat_sym.codegen.jet_kernels`) holds it once for every
surface.  Per surface only the jets and their sensitivities dJ/dp are generated (``jets_u``,
``jets_v``, ``jets_u_dp``, ``jets_v_dp``: plain derivatives of the user's functions, small
kernels), and this module evaluates the jets at the points, runs the shared kernel on them and,
for a family in the parameters, contracts d out/dp = sum_J (d out/d J) dJ/dp.  So a new
surface's first gradient derives no density and compiles no density kernel; the pointwise
calls (along a fold line, at a few points) run the shared drivers' interpreted twins while
those are not compiled (:mod:`.interpreted`).

A jet whose sensitivity is exactly 0 at a point adds nothing there, whatever its partial (a
partial may be infinite where the density is not differentiable in that jet), as in a kernel
that drops the vanishing terms.  The results are those of a per-surface kernel of the same
expressions up to rounding (the order of the sums differs).
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType
from typing import Any

import numba
import numpy as np

from ..errors import KernelError
from ..kernelspec import FAMILIES, STATUS_MAYBE_NONFINITE, U_JETS
from . import interpreted

__all__ = ["chained_rows", "chained_grid"]

#: ``Kernels.rows``-like access to the surface's jets: (family, params, *args, pid=...) -> (rows, nonfinite).
_Rows = Callable[..., tuple[np.ndarray, bool]]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _contract(d, s, n_out, out):  # pragma: no cover - compiled
    """out[p * n_out + o, i] = sum_j d[o * nl + j, i] s[p, j, i], the terms with s = 0 left out."""
    n_p, nl, n = s.shape
    for p in range(n_p):
        for o in range(n_out):
            r = p * n_out + o
            for i in range(n):
                out[r, i] = 0.0
            for j in range(nl):
                q = o * nl + j
                for i in range(n):
                    x = s[p, j, i]
                    if x != 0.0:
                        out[r, i] += d[q, i] * x
    return 0


def _module(kernels: Callable[[], ModuleType] | None, family: str) -> ModuleType:
    if kernels is None:
        raise KernelError(
            f"kernel family {family!r}: expected the shared jet kernels to compute it from the surface's jets, "
            "got kernels without them. Build the compiled surface from a GoursatSurface (s.compiled)."
        )
    return kernels()


def _evaluate(
    mod: ModuleType, family: str, jets: np.ndarray, sens: np.ndarray, z: np.ndarray, h: np.ndarray, eps: np.ndarray
) -> tuple[np.ndarray, bool]:
    """The shared kernel of ``family`` at the points (``jets``: (nl, n); per U3 variant ``z``), contracted with
    ``sens`` (n_params, nl, n) for a family in the parameters."""
    n = jets.shape[1]
    d = np.empty((int(mod.COLUMNS[family]), n))
    status = 0
    for tag, flag in (("z", True), ("g", False)):
        sel = z == flag
        if not sel.any():
            continue
        fn = getattr(mod, f"{family}_{tag}")
        if sel.all():
            status |= int(interpreted.run(fn, family, n, (jets, h, eps, d, 0, n), d, 0, n))
            continue
        idx = np.flatnonzero(sel)
        part = np.empty((d.shape[0], idx.size))
        hh = h if h.shape[0] == 1 else np.ascontiguousarray(h[idx])
        ee = eps if eps.shape[0] == 1 else np.ascontiguousarray(eps[idx])
        args = (np.ascontiguousarray(jets[:, idx]), hh, ee, part, 0, idx.size)
        status |= int(interpreted.run(fn, family, idx.size, args, part, 0, idx.size))
        d[:, idx] = part
    if FAMILIES[family].wrt == "params":
        n_out = len(FAMILIES[family].outputs)
        out = np.empty((sens.shape[0] * n_out, n))
        interpreted.call(_contract, 3 * sens.size * n_out, d, sens, n_out, out)  # a multiply-add per term
        d = out
    return d, bool(status & STATUS_MAYBE_NONFINITE) and not np.isfinite(d).all()


def _u3_zero(module: ModuleType, pid: np.ndarray | None, n: int) -> np.ndarray:
    """Per point, whether its piece has U3 = 0 (axis-v families: the first piece's, as their kernels)."""
    flags = np.asarray(getattr(module, "U3_ZERO", (False,)), dtype=bool)
    return np.full(n, flags[0]) if pid is None else flags[pid]


def chained_rows(
    rows: _Rows,
    module: ModuleType,
    kernels: Callable[[], ModuleType] | None,
    family: str,
    params: np.ndarray,
    n_params: int,
    arrays: dict[str, np.ndarray],
    pid: np.ndarray | None,
) -> tuple[np.ndarray, bool]:
    """(rows, nonfinite) of the chained ``family`` at n points (``arrays``: its arguments by name, length n).

    ``rows`` is the surface's ``Kernels.rows`` (for the jet families), ``module`` its main module
    (``U3_ZERO``), ``kernels()`` the shared jet kernels.  _Rows: shape (n_columns, n) as ``Kernels.rows``.
    """
    mod = _module(kernels, family)
    n = next(iter(arrays.values())).shape[0]
    order, u_names, v_names = _order(mod, family)
    chain = FAMILIES[family].wrt == "params"
    jets = np.empty((len(order), n))
    sens = np.empty((n_params if chain else 0, len(order), n))
    for side, names, piece in (("u", u_names, pid), ("v", v_names, None)):
        if names:
            at = [order.index(j) for j in names]
            jets[at], s = _side(rows, params, side, names, arrays[side], piece, n_params, chain)
            if chain:
                sens[:, at] = s
    h = arrays.get("h", np.zeros(1))
    eps = arrays.get("eps", np.ones(1))
    return _evaluate(mod, family, jets, sens, _u3_zero(module, pid, n), h, eps)


def _order(mod: ModuleType, family: str) -> tuple[list[str], tuple[str, ...], tuple[str, ...]]:
    """The jets of ``family`` in the module's order, and those of them that are U jets and V jets."""
    order = list(mod.JETS[family])
    return order, tuple(j for j in order if j in U_JETS), tuple(j for j in order if j not in U_JETS)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _contract_grid(d, su, sv, u_at, v_at, nl, n_out, nv, out):  # pragma: no cover - compiled
    """out[p * n_out + o, i * nv + j] = sum over the U jets (su[p, k, i]) and V jets (sv[p, k, j]) of d's partials."""
    n_p = su.shape[0]
    nu = out.shape[1] // nv if nv else 0
    for p in range(n_p):
        for o in range(n_out):
            r = p * n_out + o
            for c in range(out.shape[1]):
                out[r, c] = 0.0
            for k in range(u_at.shape[0]):
                q = o * nl + u_at[k]
                for i in range(nu):
                    x = su[p, k, i]
                    if x != 0.0:
                        for j in range(nv):
                            out[r, i * nv + j] += d[q, i * nv + j] * x
            for k in range(v_at.shape[0]):
                q = o * nl + v_at[k]
                for i in range(nu):
                    for j in range(nv):
                        x = sv[p, k, j]
                        if x != 0.0:
                            out[r, i * nv + j] += d[q, i * nv + j] * x
    return 0


def _side(
    rows: _Rows,
    params: np.ndarray,
    side: str,
    names: tuple[str, ...],
    x: np.ndarray,
    pid: Any,
    n_params: int,
    chain: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """(jets (len(names), n), sensitivities (n_params, len(names), n) or empty) of one side at its nodes x."""
    fam = f"jets_{side}"
    base = FAMILIES[fam].outputs
    idx = [base.index(j) for j in names]
    if not names:
        return np.empty((0, x.size)), np.empty((n_params, 0, x.size))
    vals, _ = rows(fam, params, x, pid=pid)
    if not chain:
        return np.ascontiguousarray(vals[idx]), np.empty((0, 0, x.size))
    sens, _ = rows(fam + "_dp", params, x, pid=pid)
    return np.ascontiguousarray(vals[idx]), np.ascontiguousarray(sens.reshape(n_params, len(base), -1)[:, idx, :])


def chained_grid(
    rows: _Rows,
    module: ModuleType,
    kernels: Callable[[], ModuleType] | None,
    family: str,
    params: np.ndarray,
    n_params: int,
    pid: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    h: float,
    eps: np.ndarray,
) -> np.ndarray:
    """_Rows (n_columns, len(u) * len(v)) of the chained grid ``family`` on the tensor grid u x v (node i * nv + j).

    The jets and their sensitivities are evaluated once per u node and once per v node; the shared
    grid driver computes the terms of a u node once (``F_grid_<z|g>``).
    """
    mod = _module(kernels, family)
    order, u_names, v_names = _order(mod, family)
    chain = FAMILIES[family].wrt == "params"
    uj, su = _side(rows, params, "u", u_names, u, pid, n_params, chain)
    vj, sv = _side(rows, params, "v", v_names, v, None, n_params, chain)
    nu, nv = u.size, v.size
    d = np.empty((int(mod.COLUMNS[family]), nu * nv))
    z = _u3_zero(module, pid, nu)
    for tag, flag in (("z", True), ("g", False)):
        sel = np.flatnonzero(z == flag)
        if sel.size and not _grid_twin(mod, f"{family}_grid_{tag}", family, sel, uj, vj, eps, float(h), d):
            getattr(mod, f"{family}_grid_{tag}")(sel, uj, vj, eps, float(h), d)
    if not chain:
        return d
    n_out = len(FAMILIES[family].outputs)
    out = np.empty((n_params * n_out, nu * nv))
    u_at = np.array([order.index(j) for j in u_names], dtype=np.int64)
    v_at = np.array([order.index(j) for j in v_names], dtype=np.int64)
    args = (d, su, sv, u_at, v_at, len(order), n_out, nv, out)
    ops = 2 * n_params * n_out * (u_at.size + v_at.size)  # a multiply-add per term and node
    if not interpreted.run_arrays(_contract_grid, ops, 1, nu * nv, lambda lo, hi: _contract_arrays(*args), lambda: out):
        _contract_grid(*args)
    return out


def _grid_twin(
    mod: ModuleType,
    name: str,
    family: str,
    rows: np.ndarray,
    uj: np.ndarray,
    vj: np.ndarray,
    eps: np.ndarray,
    h: float,
    d: np.ndarray,
) -> bool:
    """Whether the shared grid driver ``name``'s array twin filled the u nodes ``rows`` of ``d`` (while it is cold)."""
    driver = getattr(mod, name)
    twin: Any = getattr(mod, name + "_np", None)
    nv = vj.shape[1]
    o = d.reshape(d.shape[0], -1, nv)  # a view: ``d`` is a new C-ordered array

    def block(lo: int, hi: int) -> None:
        twin(rows[lo:hi], uj, vj, eps, h, o)

    ops = interpreted.family_ops(driver, family)
    return interpreted.run_arrays(driver, ops, rows.size, nv, block if twin else None, lambda: o[:, rows])


def _contract_arrays(d, su, sv, u_at, v_at, nl, n_out, nv, out):  # the arguments of _contract_grid
    """:func:`_contract_grid` on arrays (NumPy): the same sums in the same order, for its cold calls.

    A term whose sensitivity is 0 adds +0.0 (the compiled loop skips it: the same value, but for
    the sign of a zero).
    """
    n_p = su.shape[0]
    nu = out.shape[1] // nv if nv else 0
    d3 = d.reshape(d.shape[0], nu, nv)
    o3 = out.reshape(out.shape[0], nu, nv)
    for p in range(n_p):
        for o in range(n_out):
            r = o3[p * n_out + o]
            r[...] = 0.0
            for k in range(u_at.shape[0]):
                x = su[p, k].reshape(-1, 1)
                if x.any():
                    r += np.where(x != 0.0, d3[o * nl + u_at[k]] * x, 0.0)
            for k in range(v_at.shape[0]):
                x = sv[p, k].reshape(1, -1)
                if x.any():
                    r += np.where(x != 0.0, d3[o * nl + v_at[k]] * x, 0.0)
    return 0

"""Seeded random calls with mixed bad inputs: every call returns a NaN-free result or raises a GoursatError.

Where :mod:`nan_probe` draws *valid* calls and looks for silent NaN, this
module mixes every argument of every public numeric function of a user surface
(the README's, U3 = 0.3 u, one fold) and of a banana shell with values from a
pool of bad and awkward ones: NaN, +-inf, negative, huge (1e308), tiny
(1e-300), empty arrays, arrays whose shapes do not broadcast, complex numbers,
strings, None, lists of mixed types, bools, 0-d and integer arrays, h above
h_max and exactly h_max, u and v outside their ranges, and bad keyword values
(rtol, nu, B, sigma, model, n_u, n_v, fold index, ...).  Each argument is
valid with probability :data:`P_VALID`, so calls with one bad argument and
calls with several are both common.

A call's outcome is ``"ok"`` (finite values), ``"typed:<Error>"``, ``"inf"``
(an infinite value where it is documented: an h argument equal to h_max, or
h = 0 for a force or a gradient, see the README), ``"bad-inf"`` (any other
infinity), ``"accepted-bad"`` (a result for a value no numeric argument may take,
:data:`MUST_FAIL`: a complex number, a string, None, NaN, a bool, ...), ``"nan"``
or ``"untyped:<Error>"``.  The last four are bugs.

>>> fz = Fuzzer.default()                                   # doctest: +SKIP
>>> report = fz.run(300, seed=0); report.bad                # doctest: +SKIP
[]
"""

from __future__ import annotations

import collections
import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import goursat_sym as gs
from goursat_sym.app.meshing import mesh_arrays, mesh_fields
from goursat_sym.constants import SIGMA
from goursat_sym.errors import GoursatError
from goursat_sym.model.families.banana import Banana

#: The README's user surface (with U3 and a fold): h_max = 4 cot^2(1), reached at v = +-1.
SURFACE = dict(
    U1="2 + cos(u)",
    U2="sin(u)",
    U3="0.3*u",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
)
#: The README's banana shell.
BANANA = dict(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")
#: The README's gradient shell (alpha2 < alpha1: the gradients exist; a tangent fold).
GRAD_BANANA = dict(BANANA, alpha2=0.5, fold="tangent")
#: Probability that an argument takes a valid value.
P_VALID = 0.55

#: Methods whose documented value at h = 0 may be infinite (a zero of w: dE/dh ~ h^(-1/2), dS/dh ~ log h).
_INF_AT_ZERO = ("force", "grad")

Pool = Sequence[tuple[str, Any]]

#: Values no numeric argument accepts: a call given one must raise (else it is ``"accepted-bad"``: a value was
#: silently reinterpreted, e.g. a complex number's imaginary part dropped or a string parsed).
MUST_FAIL = frozenset(
    {
        "nan",
        "inf",
        "-inf",
        "complex",
        "complex-0j",
        "complex-array",
        "complex-array-0j",
        "str",
        "str-word",
        "str-array",
        "None",
        "list-str",
        "list-None",
        "ragged",
        "bool",
        "bool-array",
        "huge-int",
        "dict",
        "nan-in-array",
        "inf-in-array",
        "datetime",
        "float32-nan",
    }
)
#: The arguments :data:`MUST_FAIL` applies to (not flags, grid counts, model names or ``wrt``: None is valid there).
_STRICT = frozenset({"u", "v", "h", "h0", "rtol", "nu", "B", "sigma", "lam", "parameter", "u_range", "v_range"})


def _bad_numbers(outside: float) -> list[tuple[str, Any]]:
    """Bad or awkward values common to coordinates and h (``outside`` lies beyond the valid range)."""
    return [
        ("nan", math.nan),
        ("inf", math.inf),
        ("-inf", -math.inf),
        ("negative", -0.75),
        ("huge", 1e308),
        ("-huge", -1e308),
        ("tiny", 1e-300),
        ("outside", outside),
        ("empty", np.array([])),
        ("empty-2d", np.zeros((0, 2))),
        ("len2", np.array([0.1, 0.2])),
        ("len3", np.array([0.1, 0.2, 0.3])),
        ("column3", np.array([[0.1], [0.2], [0.3]])),
        ("complex", 0.5 + 1j),
        ("complex-0j", complex(0.5, 0.0)),
        ("complex-array", np.array([0.5 + 0.5j])),
        ("complex-array-0j", np.array([0.5 + 0j])),
        ("str", "0.5"),
        ("str-word", "x"),
        ("str-array", np.array(["a", "b"])),
        ("None", None),
        ("list-str", [0.5, "a"]),
        ("list-None", [0.5, None]),
        ("ragged", [[0.5], [0.5, 0.6]]),
        ("bool", True),
        ("bool-array", np.array([True, False])),
        ("huge-int", 10**400),
        ("object-array", np.array([0.5, 1], dtype=object)),
        ("dict", {"x": 1}),
        ("nan-in-array", np.array([0.5, math.nan])),
        ("inf-in-array", np.array([0.5, math.inf])),
        ("datetime", np.datetime64("2020-01-01")),
        ("float32-nan", np.float32("nan")),
    ]


def coordinate_pool(lo: float, hi: float) -> tuple[Pool, Pool]:
    """(valid, bad) values of a coordinate with range (lo, hi)."""
    mid = 0.5 * (lo + hi)
    ints = np.arange(math.ceil(lo), math.floor(hi) + 1)
    valid = [
        ("mid", mid),
        ("lo", lo),
        ("hi", hi),
        ("array", np.linspace(lo, hi, 5)),
        ("0d", np.array(mid)),
        ("int", int(ints[0])),
        ("int-array", ints),
        ("grid", np.linspace(lo, hi, 4)[:, None]),
        ("float32", np.float32(mid)),
        ("list", [lo, mid, hi]),
    ]
    return valid, _bad_numbers(hi + 0.5) + [("just-outside", hi + 1e-6 * (hi - lo))]


def h_pool(h_max: float) -> tuple[Pool, Pool]:
    """(valid, bad) values of h for a surface with this h_max (finite)."""
    valid = [
        ("h=0", 0.0),
        ("mid", 0.5 * h_max),
        ("small", 1e-3 * h_max),
        ("h_max", h_max),
        ("below-h_max", h_max * (1 - 1e-12)),
        ("array", np.array([0.0, 0.2 * h_max, 0.6 * h_max])),
        ("0d", np.array(0.3 * h_max)),
        ("int-0", 0),
        ("tiny", 1e-300),
    ]
    bad = [b for b in _bad_numbers(1.01 * h_max) if b[0] != "tiny"]
    return valid, bad + [("above-h_max", h_max * (1 + 1e-9)), ("array-above", np.array([0.1, 2 * h_max]))]


def keyword_pools() -> dict[str, tuple[Pool, Pool]]:
    """(valid, bad) values of each keyword argument."""
    common_bad: list[tuple[str, Any]] = [
        ("nan", math.nan),
        ("inf", math.inf),
        ("str", "x"),
        ("None", None),
        ("complex", 0.3 + 1j),
        ("list", [0.3]),
        ("array2", np.array([0.1, 0.2])),
    ]
    return {
        "rtol": (
            [("1e-6", 1e-6), ("1e-4", 1e-4), ("0d", np.array(1e-6))],
            common_bad + [("0", 0.0), ("-1", -1.0), ("1e-20", 1e-20), ("2", 2.0), ("bool", True)],
        ),
        "nu": (
            [("0.3", 0.3), ("0", 0.0), ("0.5", 0.5), ("-0.5", -0.5), ("int-0", 0)],
            common_bad + [("0.7", 0.7), ("-1", -1.0), ("bool", True), ("huge", 1e308)],
        ),
        "B": (
            [("1", 1.0), ("int-2", 2), ("1e3", 1e3)],
            common_bad + [("0", 0.0), ("-1", -1.0), ("bool", True), ("huge", 1e308), ("tiny", 1e-320)],
        ),
        "sigma": ([("SIGMA", SIGMA), ("1", 1.0)], common_bad + [("0", 0.0), ("-1", -1.0), ("huge", 1e308)]),
        "model": (
            [("paper", "paper"), ("koiter", "koiter")],
            [("x", "x"), ("None", None), ("3", 3), ("PAPER", "PAPER")],
        ),
        "n": (
            [("9", 9), ("2", 2), ("np-int", np.int64(5))],
            [
                ("0", 0),
                ("1", 1),
                ("-5", -5),
                ("2.5", 2.5),
                ("9.0", 9.0),
                ("str", "x"),
                ("None", None),
                ("bool", True),
                ("nan", math.nan),
                ("huge", 1e308),
                ("list", [3, 4]),
            ],
        ),
        "fold": (
            [("0", 0), ("np-int", np.int64(0))],
            [("1", 1), ("-1", -1), ("0.0", 0.0), ("str", "0"), ("None", None), ("bool", True), ("nan", math.nan)],
        ),
        "flag": ([("False", False), ("True", True)], [("str", "x"), ("None", None), ("2", 2)]),
        "threads": ([("1", 1), ("2", 2)], [("0", 0), ("-1", -1), ("str", "x"), ("2.5", 2.5), ("None", None)]),
        "wrt": ([("None", None)], [("x", "x"), ("3", 3), ("list-x", ["x"]), ("list-nu", ["nu"])]),
        "lam": ([], common_bad + [("0.5", 0.5), ("1.5", 1.5), ("-1", -1.0), ("empty", np.array([]))]),
        "trace_n": (
            [("50", 50), ("2", 2)],
            [("0", 0), ("1", 1), ("-3", -3), ("2.5", 2.5), ("str", "x"), ("None", None), ("bool", True)],
        ),
        "range": (
            [],
            [
                ("huge", (0.0, 1e308)),
                ("both-huge", (-1e308, 1e308)),
                ("nan", (0.0, math.nan)),
                ("reversed", (2.0, 0.0)),
                ("str", "02"),
                ("None", None),
                ("complex", (0.0, 2 + 1j)),
                ("triple", (0.0, 1.0, 2.0)),
                ("empty", (1.0, 1.0)),
                ("wide", (-1e200, 1e200)),
                ("bool", (False, True)),
                ("list-str", (0.0, "2")),
            ],
        ),
        "banana": (
            [],
            [
                ("str", "x"),
                ("None", None),
                ("list", [1.0]),
                ("nan", math.nan),
                ("inf", math.inf),
                ("-1", -1.0),
                ("0", 0.0),
                ("huge", 1e308),
                ("tiny", 1e-308),
                ("bool", True),
                ("complex", 1.0 + 1j),
                ("array", np.array([1.0, 2.0])),
                ("big", 1e200),
                ("small", 1e-200),
            ],
        ),
    }


@dataclass
class Call:
    """One drawn call: its text (for the failure summary), the thunk, the h values it uses."""

    text: str
    fn: Callable[[], Any]
    method: str
    h: Any = None
    must_fail: tuple[str, ...] = ()
    h_max: float = math.inf  # of the object the call is made on (an h equal to it may give a documented inf)


@dataclass
class Report:
    """Counts of outcomes and the offending calls (outcome, call text, message)."""

    counts: collections.Counter = field(default_factory=collections.Counter)
    by_method: dict[str, collections.Counter] = field(
        default_factory=lambda: collections.defaultdict(collections.Counter)
    )
    bad: list[tuple[str, str, str]] = field(default_factory=list)

    def summary(self, first: int = 8) -> str:
        """The counts and the first offending calls."""
        lines = [f"{sum(self.counts.values())} calls: " + ", ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))]
        for outcome, text, msg in self.bad[:first]:
            lines.append(f"  {outcome}: {text}\n      -> {msg[:300]}")
        if len(self.bad) > first:
            lines.append(f"  ... and {len(self.bad) - first} more")
        return "\n".join(lines)


def _values(x: Any) -> list[np.ndarray]:
    """Every numeric array inside a result (tuples, named tuples, dicts, dataclasses); other objects skipped."""
    if isinstance(x, Mapping):
        return [a for y in x.values() for a in _values(y)]
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return [a for f in dataclasses.fields(x) for a in _values(getattr(x, f.name))]
    if isinstance(x, (tuple, list)):
        return [a for y in x for a in _values(y)]
    if isinstance(x, (bool, str, bytes)) or x is None:
        return []
    arr = np.asarray(x)
    if arr.dtype.kind in "fc":
        return [arr]
    if arr.dtype.kind in "iu":
        return [arr.astype(float)]
    return []


def _shell_numbers(bn: Banana) -> tuple[float, float, float]:
    """What a freshly built shell computes first: h_max, lambda_max, u_cl0."""
    return bn.h_max, bn.lambda_max, bn.u_cl0


def _has_h(h: Any, target: float) -> bool:
    try:
        arr = np.asarray(h, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        return False
    return bool(np.any(arr == target))


def classify(call: Call) -> tuple[str, str]:
    """(outcome, message) of one call; see the module docstring."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = call.fn()
    except GoursatError as exc:
        return f"typed:{type(exc).__name__}", str(exc)
    except Exception as exc:  # the bug this fuzzer looks for
        return f"untyped:{type(exc).__name__}", str(exc)
    vals = _values(res)
    if any(np.isnan(a).any() for a in vals):
        return "nan", repr(res)[:300]
    if all(np.isfinite(a).all() for a in vals) and not call.must_fail:
        return "ok", ""
    if call.must_fail:
        return "accepted-bad", f"accepted {', '.join(call.must_fail)}: {repr(res)[:200]}"
    documented = _has_h(call.h, call.h_max) or (any(k in call.method for k in _INF_AT_ZERO) and _has_h(call.h, 0.0))
    return ("inf" if documented else "bad-inf"), repr(res)[:300]


class Fuzzer:
    """Draws mixed calls on one user surface and one banana shell (see the module docstring)."""

    def __init__(self, surface: gs.GoursatSurface, shell: Banana, grad_shell: Banana) -> None:
        self.s, self.sh, self.gsh = surface, shell, grad_shell
        self.u = coordinate_pool(*surface.u_range)
        self.v = coordinate_pool(*surface.v_range)
        self.h = h_pool(surface.h_max)
        self.bv = coordinate_pool(*shell.surface.v_range)
        self.bh = h_pool(shell.h_max)
        self.gh = h_pool(grad_shell.h_max)
        self._h_max = {id(self.h): surface.h_max, id(self.bh): shell.h_max, id(self.gh): grad_shell.h_max}
        self.kw = keyword_pools()
        lo = shell.lambda_max
        self.kw["lam"] = ([("mid", 0.5 * (lo + 1.0)), ("1", 1.0), ("lambda_max", lo)], self.kw["lam"][1])

    @classmethod
    def default(cls) -> Fuzzer:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return cls(gs.GoursatSurface(**SURFACE), gs.banana(**BANANA), gs.banana(**GRAD_BANANA))

    # ------------------------------------------------------------ drawing
    def _pick(self, rng: np.random.Generator, pool: tuple[Pool, Pool], p_valid: float = P_VALID) -> tuple[str, Any]:
        valid, bad = pool
        side = valid if (valid and rng.random() < p_valid) or not bad else bad
        return side[int(rng.integers(len(side)))]

    def _args(
        self, rng: np.random.Generator, spec: Sequence[tuple[str, tuple[Pool, Pool]]]
    ) -> tuple[list[Any], str, tuple[str, ...]]:
        picked = [(name, self._pick(rng, pool)) for name, pool in spec]
        text = ", ".join(f"{name}={label}" for name, (label, _) in picked)
        strict = tuple(f"{name}={label}" for name, (label, _) in picked if name in _STRICT and label in MUST_FAIL)
        return [val for _, (_, val) in picked], text, strict

    def _surface_call(self, rng: np.random.Generator) -> Call:
        s, kw = self.s, self.kw
        U, V, H = self.u, self.v, self.h
        energy_kw = [("h", H), ("nu", kw["nu"]), ("B", kw["B"]), ("rtol", kw["rtol"]), ("model", kw["model"])]
        table: dict[str, tuple[list[tuple[str, tuple[Pool, Pool]]], Callable[..., Any]]] = {
            "theta": ([("u", U), ("h", H)], s.theta),
            "z": ([("v", V), ("h", H)], s.z),
            "points": ([("u", U), ("v", V), ("h", H)], s.points),
            "first_form": ([("u", U), ("v", V)], s.first_form),
            "second_form": ([("u", U), ("v", V), ("h", H)], s.second_form),
            "area_element": ([("u", U), ("v", V)], s.area_element),
            "curvatures": ([("u", U), ("v", V), ("h", H)], s.curvatures),
            "normal": ([("u", U), ("v", V), ("h", H)], s.normal),
            "fold_angle": ([("i", kw["fold"]), ("v", V), ("h", H)], s.fold_angle),
            "mesh": ([("h", H), ("n_u", kw["n"]), ("n_v", kw["n"])], lambda h, a, b: s.mesh(h, a, b)),
            "mesh_nodes": ([("n_u", kw["n"]), ("n_v", kw["n"])], s.mesh_nodes),
            "isometry_report": (
                [("h", H), ("n_u", kw["n"]), ("n_v", kw["n"]), ("h0", H)],
                lambda h, a, b, h0: s.isometry_report(h, a, b, h0),
            ),
            "bending_energy": (
                energy_kw + [("return_error", kw["flag"])],
                lambda h, nu, B, rtol, model, re: s.bending_energy(
                    h, nu=nu, B=B, rtol=rtol, model=model, return_error=re
                ),
            ),
            "fold_energy": (
                [("h", H), ("sigma", kw["sigma"]), ("B", kw["B"]), ("rtol", kw["rtol"]), ("per_fold", kw["flag"])],
                lambda h, sg, B, rtol, pf: s.fold_energy(h, sigma=sg, B=B, rtol=rtol, per_fold=pf),
            ),
            "total_energy": (
                energy_kw + [("sigma", kw["sigma"])],
                lambda h, nu, B, rtol, model, sg: s.total_energy(h, nu=nu, B=B, rtol=rtol, model=model, sigma=sg),
            ),
            "bending_energy.threads": (
                [("h", H), ("threads", kw["threads"])],
                lambda h, t: s.bending_energy(h, rtol=1e-6, threads=t),
            ),
            "actuation_force": (
                energy_kw,
                lambda h, nu, B, rtol, model: s.actuation_force(h, nu=nu, B=B, rtol=rtol, model=model),
            ),
            "fold_force": (
                [("h", H), ("sigma", kw["sigma"]), ("rtol", kw["rtol"])],
                lambda h, sg, rtol: s.fold_force(h, sigma=sg, rtol=rtol),
            ),
            "total_energy.grad": (
                [("h", H), ("rtol", kw["rtol"]), ("wrt", kw["wrt"])],
                lambda h, rtol, wrt: s.total_energy(h, rtol=rtol, grad=True, wrt=wrt),
            ),
            "mesh_arrays": ([("h", H), ("n_u", kw["n"]), ("n_v", kw["n"])], lambda h, a, b: mesh_arrays(s, h, a, b)),
            "GoursatSurface.u_range": (
                [("u_range", kw["range"])],
                lambda r: gs.GoursatSurface(**{**SURFACE, "u_range": r}).h_max,
            ),
            "GoursatSurface.v_range": (
                [("v_range", kw["range"])],
                lambda r: gs.GoursatSurface(**{**SURFACE, "v_range": r}).h_max,
            ),
        }
        return self._from_table(rng, table)

    def _banana_call(self, rng: np.random.Generator) -> Call:
        sh, gsh, kw, H, V = self.sh, self.gsh, self.kw, self.bh, self.bv
        table: dict[str, tuple[list[tuple[str, tuple[Pool, Pool]]], Callable[..., Any]]] = {
            "banana.opening_area": (
                [("h", H), ("normalised", kw["flag"])],
                lambda h, n: sh.opening_area(h, normalised=n),
            ),
            "banana.opening_area.grad": ([("h", self.gh)], lambda h: gsh.opening_area(h, normalised=True, grad=True)),
            "banana.total_energy.grad": (
                [("h", self.gh), ("rtol", kw["rtol"]), ("wrt", kw["wrt"])],
                lambda h, rtol, wrt: gsh.total_energy(h, rtol=rtol, grad=True, wrt=wrt),
            ),
            "banana.volume.grad": ([], lambda: gsh.volume(grad=True)),
            "mesh_fields": (
                [("h", H), ("n_u", kw["n"]), ("n_v", kw["n"]), ("nu", kw["nu"]), ("mirror", kw["flag"])],
                lambda h, a, b, nu, m: mesh_fields(sh, h, a, b, mirror=bool(m), caps=bool(m), nu=nu),
            ),
            "banana.vertical_deformation": ([("h", H)], sh.vertical_deformation),
            "banana.vertical_deformation.grad": ([("h", H)], lambda h: sh.vertical_deformation(h, grad=True)),
            "banana.saddle_curvatures": ([("h", H)], sh.saddle_curvatures),
            "banana.trace": ([("h", H), ("n", kw["trace_n"]), ("v", V)], lambda h, n, v: sh.trace(h, n=n, v=v)),
            "banana.rest_fold_angles": ([("v", V)], sh.rest_fold_angles),
            "banana.deformation_for": ([("lam", kw["lam"])], sh.deformation_for),
            "banana.seal": ([("lam", kw["lam"])], sh.seal),
            "banana.total_energy": (
                [("h", H), ("nu", kw["nu"]), ("rtol", kw["rtol"])],
                lambda h, nu, rtol: sh.total_energy(h, nu=nu, rtol=rtol),
            ),
            "banana.actuation_force": (
                [("h", H), ("rtol", kw["rtol"])],
                lambda h, rtol: sh.actuation_force(h, rtol=rtol),
            ),
            "banana.volume": ([("grad", kw["flag"])], lambda g: sh.volume(grad=g)),
            "banana()": ([("parameter", kw["banana"])], None),
        }
        return self._from_table(rng, table)

    def _from_table(self, rng: np.random.Generator, table: Mapping[str, Any]) -> Call:
        name = list(table)[int(rng.integers(len(table)))]
        spec, fn = table[name]
        if name == "banana()":  # one parameter replaced by a bad or extreme value
            param = ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")[int(rng.integers(7))]
            label, val = self._pick(rng, spec[0][1], 0.0)
            strict = (f"{param}={label}",) if label in MUST_FAIL else ()
            return Call(
                f"gs.banana({param}={label})",
                lambda: _shell_numbers(gs.banana(**{**BANANA, param: val})),
                name,
                must_fail=strict,
            )
        vals, text, strict = self._args(rng, spec)
        names = [n for n, _ in spec]
        if "h" not in names:
            return Call(f"{name}({text})", lambda: fn(*vals), name, None, strict)
        k = names.index("h")
        return Call(f"{name}({text})", lambda: fn(*vals), name, vals[k], strict, self._h_max[id(spec[k][1])])

    def draw(self, rng: np.random.Generator) -> Call:
        """A random call on the user surface (60 %) or on a banana shell."""
        return self._surface_call(rng) if rng.random() < 0.6 else self._banana_call(rng)

    def run(self, n: int, seed: int = 0) -> Report:
        """``n`` seeded calls; the report's ``bad`` lists the untyped, NaN and undocumented-inf outcomes."""
        rng = np.random.default_rng(seed)
        rep = Report()
        for _ in range(n):
            call = self.draw(rng)
            outcome, msg = classify(call)
            rep.counts[outcome.split(":")[0]] += 1
            rep.by_method[call.method][outcome] += 1
            if outcome.startswith("untyped") or outcome in ("nan", "bad-inf", "accepted-bad"):
                rep.bad.append((outcome, call.text, msg))
        return rep

"""The expression grammar: strings are parsed, never run; limits; decimals are exact rationals.

Every payload goes through each string entry: the API (GoursatSurface, Piece, V1), a scene
file parsed in-process and the CLI run on it.  Each raises ExpressionError (a SceneError
naming the key in a scene, exit 1 on the command line), creates no file and returns at once.
"""

from __future__ import annotations

import contextlib
import io
import os
import time
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import goursat_sym as gs
from goursat_sym.app.cli import main
from goursat_sym.app.scene import parse_scene
from goursat_sym.errors import ExpressionError, SceneError, UnknownSymbolError
from goursat_sym.model.textkey import PARSER_SOURCES
from goursat_sym.symbolic import grammar
from goursat_sym.symbolic.names import FUNCTION_NAMES, check_param_name
from goursat_sym.symbolic.symbols import to_expr, u, v

BASE = dict(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 2.0), v_range=(-1.0, 1.0))
SCENE = """[surface]
U1 = {U1}
U2 = "sin(u)"
V1 = {V1}
V2 = "2*sin(v)"
u_range = [0.0, 2.0]
v_range = [-1.0, 1.0]
[outputs]
points = {{h = [0.0], n_u = 4, n_v = 4}}
"""
#: Generous bound for "returns at once" on a loaded 2-core machine (the point: not a hang).
PROMPT = 5.0


def _touching(name: str) -> dict[str, str]:
    """Payloads that would create the file ``name`` in the working directory if they ran as Python."""
    return {
        "import": f"2 + cos(u) + 0*__import__('os').system('touch {name}')",
        "exec": f"2 + cos(u) + 0*len(str(exec(\"open('{name}', 'w')\")))",
        "open": f"2 + cos(u) + 0*len(open('{name}', 'w').name)",
        "eval": f"eval(\"__import__('os').system('touch {name}')\")",
        "lambda": f"(lambda: __import__('os').system('touch {name}'))()",
        "comprehension": f"2 + 0*len([__import__('os').system('touch {name}') for _ in 'x'])",
        "attribute-of-symbol": "u.func.__globals__",
    }


#: Payloads that hung the process, or raised a raw RecursionError / MemoryError / NameError.
HANGS = {
    "tower-compare": "2 + cos(u) + 0*(9**9**9 > 0)",
    "tower": "2 + cos(u) + 0*9**9**9",
    "factorial": "factorial(10**8)",
    "signs-10000": "-" * 10000 + "u",
    "signs-4000": "-" * 4000 + "u",
    "flat-sum-16KB": " + ".join(["u"] * 4000),
    "flat-sum-2000": "+".join(["u"] * 2000),
    "lambda": "lambda x: x",
    "merged-powers": "*".join(["(1 + u)**100"] * 30),
    "exponent-term": "2**(u + 10**6)",
    "huge-literal": "1e400*u",
    "closed-forms": "+".join(f"tan({k}*pi/240)" for k in range(1, 40)),
}


@pytest.fixture()
def in_tmp(tmp_path: Path) -> Path:
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        yield tmp_path
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("kind", sorted(_touching("x")))
def test_code_in_a_string_never_runs(kind: str, in_tmp: Path) -> None:
    payload = _touching("pwned")[kind]
    for build in (
        lambda: gs.GoursatSurface(**{**BASE, "U1": payload}),
        lambda: gs.Piece(U1=payload, U2="sin(u)", u_range=(0, 1)),
        lambda: gs.GoursatSurface(**{**BASE, "V1": payload}),
    ):
        with pytest.raises(ExpressionError):
            build()
    with pytest.raises(SceneError) as info:
        parse_scene(SCENE.format(U1=f"'''{payload}'''", V1='"cos(v)"'))
    assert info.value.key == "surface.U1" and "expected an expression" in str(info.value)
    assert not (in_tmp / "pwned").exists()


def _run_cli(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(args)
    return code, err.getvalue()


@pytest.mark.parametrize("cmd", ["run", "verify", "energy"])
def test_cli_scene_with_code_exits_1_and_runs_nothing(cmd: str, in_tmp: Path) -> None:
    scene = in_tmp / "evil.toml"
    scene.write_text(SCENE.format(U1=f"'''{_touching('pwned')['import']}'''", V1='"cos(v)"'), encoding="utf-8")
    args = {
        "run": ["run", str(scene), "--out", "out"],
        "verify": ["verify", str(scene)],
        "energy": ["energy", str(scene), "--h", "0.1"],
    }[cmd]
    code, err = _run_cli(args)
    assert code == 1
    line = err.strip().splitlines()[-1]
    assert line.startswith(f"goursat-sym {cmd}: SceneError:") and "surface.U1" in line and "column 16" in line
    assert not (in_tmp / "pwned").exists() and not (in_tmp / "out").exists()


@pytest.mark.parametrize("name", sorted(HANGS))
def test_hangs_and_raw_errors_are_prompt_expression_errors(name: str) -> None:
    payload = HANGS[name]
    t0 = time.perf_counter()
    with pytest.raises(ExpressionError) as info:
        gs.GoursatSurface(**{**BASE, "U1": payload})
    assert time.perf_counter() - t0 < PROMPT
    assert str(info.value).startswith("U1: expected") and "Fix:" in str(info.value)


@pytest.mark.parametrize("name", ["tower", "signs-4000", "flat-sum-16KB", "lambda"])
def test_hangs_through_a_scene_and_the_cli(name: str, in_tmp: Path) -> None:
    (in_tmp / "s.toml").write_text(SCENE.format(U1=f"'''{HANGS[name]}'''", V1='"cos(v)"'), encoding="utf-8")
    t0 = time.perf_counter()
    code, err = _run_cli(["run", "s.toml", "--out", "out"])
    assert time.perf_counter() - t0 < PROMPT
    assert code == 1 and "SceneError" in err and "surface.U1: expected" in err


def test_deeply_nested_toml_is_a_scene_error(in_tmp: Path) -> None:
    text = SCENE.format(U1="[" * 5000 + "]" * 5000, V1='"cos(v)"')
    with pytest.raises(SceneError, match="nested at most 32 deep, got 5000"):
        parse_scene(text)
    (in_tmp / "deep.toml").write_text(text, encoding="utf-8")
    code, err = _run_cli(["run", "deep.toml"])
    assert code == 1 and "SceneError" in err and "RecursionError" not in err
    ok = SCENE.format(U1='"2 + cos(u)"', V1="'''cos(v) # [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[['''")
    assert parse_scene(ok).spec.V1.startswith("cos(v)")  # brackets inside a string or a comment do not count


@pytest.mark.parametrize(
    ("text", "where", "construct"),
    [
        ("2 + u.real", "column 5", "an attribute access"),
        ("u + sinn(u)", "column 5", "the unknown function 'sinn'"),
        ("cos(u) + log(u, base=2)", "column 17", "the keyword argument base="),
        ("2*u - (u > 1)", "column 8", "a comparison"),
        ("(u +\n   u.real)", "line 2, column 4", "an attribute access"),
        ("u + 'a'", "column 5", "a string"),
        ("u + 2j", "column 5", "the imaginary number 2j"),
        ("3 + I*u", "column 5", "'I' (the imaginary unit)"),
        ("u // 2", "column 1", "the operator //"),
        ("u + _secret", "column 5", "the name '_secret'"),
        ("u^2 + u^3 + u.real", "column 13", "an attribute access"),  # ^ is read as **: columns still count the text
        ("(u +\r\n  u^2 +\r u.real)", "line 3, column 2", "an attribute access"),
    ],
)
def test_message_names_the_construct_and_its_column(text: str, where: str, construct: str) -> None:
    with pytest.raises(ExpressionError) as info:
        to_expr(text, "U1", None)
    msg = str(info.value)
    assert f"got {construct}" in msg and f"at {where} of" in msg, msg


def test_syntax_error_and_limits_have_clear_messages() -> None:
    with pytest.raises(ExpressionError, match=r"syntax error at column 8 .*never closed.*Fix:"):
        to_expr("2 + cos(u", "U1", None)
    with pytest.raises(ExpressionError, match=f"at most {grammar.MAX_LENGTH}"):
        to_expr("u" + "+u" * grammar.MAX_LENGTH, "U1", None)
    with pytest.raises(ExpressionError, match=f"more than {grammar.MAX_NODES} syntax nodes"):
        to_expr("+".join(["u"] * 1100), "U1", None)
    with pytest.raises(ExpressionError, match=f"more than {grammar.MAX_DEPTH} levels of nesting"):
        to_expr("u" + "**u" * (grammar.MAX_DEPTH + 1), "U1", None)
    with pytest.raises(ExpressionError, match="101 nested brackets"):
        to_expr("(" * 101 + "u" + ")" * 101, "U1", None)
    with pytest.raises(ExpressionError, match="exponent 101"):
        to_expr("u**101", "U1", None)
    with pytest.raises(ExpressionError, match="digits"):
        to_expr("1" * 51 + "*u", "U1", None)
    # at the limits: accepted
    assert to_expr("(" * 99 + "u" + ")" * 99, "U1", None) == u
    assert to_expr("+".join(["u"] * 999), "U1", None) == 999 * u
    assert to_expr("u**100 + 1e-100 + 2**-100", "U1", None) == u**100 + sp.Rational(1, 10**100) + sp.Rational(1, 2**100)


def test_decimals_are_the_exact_rationals_of_their_text() -> None:
    assert to_expr("0.3*u", "U3", [u]) == sp.Rational(3, 10) * u
    cases = {
        "1e-3": sp.Rational(1, 1000),
        "2.5E+2": sp.Integer(250),
        ".5": sp.Rational(1, 2),
        "5.": sp.Integer(5),
        "0.1": sp.Rational(1, 10),
        "1_000.25": sp.Rational(4001, 4),
        "3.14159e-2": sp.Rational(314159, 10**7),
        "-0.3": sp.Rational(-3, 10),
        "0x1f": sp.Integer(31),
    }
    for text, want in cases.items():
        got = to_expr(text, "U1", None)
        assert got == want and type(got) is type(want), text
    assert not to_expr("2 + 0.2*cos(u)**0.5", "U1", None).atoms(sp.Float)


def test_floats_from_the_caller_are_converted_exactly() -> None:
    exact = sp.Rational(5404319552844595, 18014398509481984)  # the double nearest 0.3
    assert to_expr(0.3, "U3", [u]) == exact
    e = to_expr(2 + sp.Float(0.3) * sp.cos(u), "U1", [u])
    assert e == 2 + exact * sp.cos(u) and not e.atoms(sp.Float)
    assert float(exact) == 0.3
    with pytest.raises(ExpressionError, match="finite"):
        to_expr(float("nan"), "U3", [u])


def test_names_functions_and_constants() -> None:
    a = sp.Symbol("a", real=True)
    assert to_expr("a*cos(u) + pi + E", "U1", None) == a * sp.cos(u) + sp.pi + sp.E
    assert to_expr("a*cos(v)", "V1", [v, a]) == a * sp.cos(v)
    with pytest.raises(UnknownSymbolError):
        to_expr("b*cos(v)", "V1", [v, a])
    with pytest.raises(UnknownSymbolError, match="function of u"):
        to_expr("cos(u) + h", "U1", None, forbidden=("v", "h", "eps"))
    assert sorted(grammar.FUNCTIONS) == sorted(FUNCTION_NAMES)
    x = sp.Rational(1, 3) + u / 5
    for name, (fn, lo, _) in grammar.FUNCTIONS.items():
        args = [x] * lo if name not in ("log", "atan2", "Min", "Max") else [x, 2 + u]
        assert to_expr(f"{name}({', '.join(map(str, args))})", "U1", None) == fn(*args), name
    assert to_expr("abs(u) + ln(u) + u^2", "U1", None) == sp.Abs(u) + sp.log(u) + u**2  # ^ binds as **
    assert to_expr("2*u^-2^2 - u^0.5", "U1", None) == 2 * u ** sp.Integer(-4) - sp.sqrt(u)
    for bad in ("E", "pi", "sin", "I", "nan"):
        with pytest.raises(ExpressionError, match="Rename"):
            check_param_name(bad)


def test_the_grammar_is_part_of_the_text_key() -> None:
    parser = {
        "symbolic/grammar.py",
        "symbolic/grammar_source.py",
        "symbolic/grammar_tree.py",
        "symbolic/names.py",
        "symbolic/symbols.py",
    }
    assert parser <= set(PARSER_SOURCES)
    here = Path(grammar.__file__).parent
    assert {f"symbolic/{p.name}" for p in here.glob("grammar*.py")} <= set(PARSER_SOURCES)  # a new part is keyed too


def test_typical_parse_is_fast() -> None:
    to_expr("a + b*cos(u)**2 - sqrt(1 + u**2)/3", "U1", None)
    t0 = time.perf_counter()
    for _ in range(50):
        to_expr("sin(u)*(1 + 0.2*cos(u)) + a*u**2/3", "U1", None)
    assert (time.perf_counter() - t0) / 50 < 0.05


# ---------------------------------------------------------------- decimals: the isometry proof is exact
_README = dict(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1))
ZEROS = {"E": 0, "F": 0, "G": 0, "M": 0}


@pytest.mark.filterwarnings("ignore::goursat_sym.errors.RestShapeWarning")
@pytest.mark.parametrize(
    "change",
    [
        {"U1": "2 + 0.3*cos(u)"},
        {"U2": "sin(u)*(1 + 0.2*cos(u))"},
        {"U1": 2 + sp.Float(0.3) * sp.cos(u)},
        {"U1": "2 + 0.3*cos(u)", "U3": "0.3*u"},
    ],
    ids=["U1-decimal", "U2-decimal", "sympy-Float", "U3-decimal"],
)
def test_isometry_proof_holds_with_decimal_coefficients(change: dict) -> None:
    s = gs.GoursatSurface(**{**_README, **change}, families=())
    t0 = time.perf_counter()
    assert s.verify_isometry() == ZEROS
    assert time.perf_counter() - t0 < 30  # was an IsometryError (float round-off 2.2e-16*h*...) after seconds


@pytest.mark.filterwarnings("ignore::goursat_sym.errors.RestShapeWarning")
def test_cli_verify_on_a_decimal_scene(in_tmp: Path) -> None:
    (in_tmp / "dec.toml").write_text(SCENE.format(U1='"2 + 0.3*cos(u)"', V1='"cos(v) + 0.25"'), encoding="utf-8")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["verify", "dec.toml"]) == 0
    assert "isometric" in out.getvalue() and "E(h) - E(0) = 0" in out.getvalue() and "M = 0" in out.getvalue()


# ---------------------------------------------------------------- round trip of random expressions
_A = sp.Symbol("a", real=True)
_LEAVES = st.sampled_from([u, _A, sp.Integer(2), sp.Integer(-3), sp.Rational(3, 10), sp.Rational(-7, 4), sp.pi, sp.E])
_UNARY = [sp.sin, sp.cos, sp.tan, sp.exp, sp.sqrt, sp.atan, sp.sinh, sp.log, sp.Abs, sp.sign, sp.cot, sp.cbrt]


def _trees(leaves: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(
        st.tuples(leaves, leaves).map(lambda p: p[0] + p[1]),
        st.tuples(leaves, leaves).map(lambda p: p[0] * p[1]),
        st.tuples(leaves, leaves).map(lambda p: p[0] - p[1]),
        st.tuples(leaves, st.sampled_from([u, _A, 2 + u])).map(lambda p: p[0] / p[1]),
        st.tuples(leaves, st.sampled_from([2, 3, -1, sp.Rational(1, 2), sp.Rational(-3, 2)])).map(
            lambda p: p[0] ** p[1]
        ),
        st.tuples(st.sampled_from(_UNARY), leaves).map(lambda p: p[0](p[1])),
        st.tuples(leaves, leaves).map(_atan2_max),
    )


def _atan2_max(p: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
    """atan2(a, b) + Max(a, u); a plain sum where a subtree is zoo, nan, complex or a number SymPy cannot compare
    (``cbrt(-3)``, the principal root, has no I in it): SymPy's Max refuses those ("The argument '(-3)**(1/3)' is
    not comparable", raised while Hypothesis draws the example)."""
    a, b = p
    if any(
        x.has(sp.zoo, sp.nan, sp.I) or x.is_extended_real is False or (x.is_number and not x.is_comparable) for x in p
    ):
        return a + b
    return sp.atan2(a, b) + sp.Max(a, u)


_EXPRS = st.recursive(_LEAVES, _trees, max_leaves=8)


@settings(max_examples=40, deadline=None)
@given(_EXPRS)
def test_printed_expressions_round_trip(expr: sp.Expr) -> None:
    """str() of a random SymPy tree parses back to an equal expression, the one SymPy's own parser gives."""
    if expr.has(sp.zoo, sp.nan, sp.I) or not expr.free_symbols <= {u, _A}:
        return
    text = str(expr)
    got = to_expr(text, "U1", None)
    assert got == sp.sympify(text, locals={"u": u, "a": _A}), text  # trusted text: SymPy's parser as the reference
    if got != expr:  # printing may regroup numbers, e.g. 3/(10*(2 + pi)) reads back as 3/(20 + 10*pi)
        point = {u: sp.Rational(7, 10), _A: sp.Rational(-13, 10)}
        assert abs(complex((got - expr).subs(point).evalf(30))) < 1e-25, text


def test_expression_sets_refuse_strings() -> None:
    """The generator calls sympy.sympify on an ExpressionSet's fields: a string there must never arrive."""
    from goursat_sym.codegen import ExpressionSet

    with pytest.raises(ExpressionError, match="expected a SymPy expression, got the string"):
        ExpressionSet(pieces=(("__import__('os')", sp.sin(u), sp.Integer(0)),), V1=sp.cos(v), V2=sp.sin(v), params=())

"""Generated modules are laid out as ``ruff format`` would lay them out, without their meaning changing."""

from __future__ import annotations

import ast
import shutil
import subprocess
from pathlib import Path

import pytest
import sympy as sp

from goursat_sym.codegen.emit import module_source
from goursat_sym.codegen.expression_set import ExpressionSet
from goursat_sym.codegen.layout import WIDTH, layout_lines, layout_statement
from goursat_sym.codegen.printer import pycode
from goursat_sym.symbolic.symbols import u, v

ROOT = Path(__file__).resolve().parents[1]
a, b, h = sp.symbols("p_a p_b h")

EXPRESSIONS = [
    sp.sqrt(u**2 + v**2) / (u * v) ** 3,
    -(u - v) * (u + v) ** 2 / sp.sqrt(a * u + b),
    sp.Heaviside(u - v) * sp.cos(u * a) ** 2 + sp.Abs(v - 1) ** -3,
    sum(sp.Symbol(f"_x{k}") * (u + k) for k in range(40)) * (a - sum(sp.Symbol(f"_j{k}") for k in range(30))),
    sp.Piecewise((u**2, u > a), (sp.sin(v) / (1 + v**2), True)),
    sp.Rational(1, 3) * u ** sp.Rational(3, 2) - 2 ** (u + v),
]


@pytest.mark.parametrize("k", range(len(EXPRESSIONS)))
@pytest.mark.parametrize("indent", [0, 20])
def test_layout_keeps_the_syntax_tree_and_the_line_length(k: int, indent: int) -> None:
    src = f"_r0 = {pycode(EXPRESSIONS[k])}"
    out = layout_statement(src, indent)
    assert ast.dump(ast.parse(out)) == ast.dump(ast.parse(src))
    # one statement over several lines when long: every line fits (the first one after the indent)
    assert indent + len(out.splitlines()[0]) <= WIDTH and all(len(x) <= WIDTH for x in out.splitlines()[1:])


def test_layout_spaces_operators_and_drops_redundant_parentheses() -> None:
    assert layout_statement("x = (a*b)/(1.0/(c))**2") == "x = a * b / (1.0 / c) ** 2"
    assert layout_statement("x = (u**2) + a.b**-c") == "x = u**2 + a.b**-c"
    assert layout_statement("q = out[0, c:c + m]") == "q = out[0, c : c + m]"
    assert layout_statement("return (_r0, _r1,)") == "return (_r0, _r1)"
    assert layout_statement("return (_r0,)") == "return (_r0,)"


def test_layout_lines_keeps_trailing_comments_and_docstrings() -> None:
    src = '    """Doc.\n\n    x = not code\n    """\n    return 2  # outputs not screened\n    y = (a*b)'
    assert (
        layout_lines(src)
        == '    """Doc.\n\n    x = not code\n    """\n    return 2  # outputs not screened\n    y = a * b'
    )


def _ruff_diff(path: Path) -> str:
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed")
    r = subprocess.run(
        [ruff, "format", "--check", "--diff", "--isolated", "--line-length", str(WIDTH), str(path)],
        capture_output=True,
        text=True,
    )
    return r.stdout + r.stderr if r.returncode else ""


@pytest.mark.slow
def test_generated_modules_are_stable_under_ruff_format() -> None:
    assert _ruff_diff(ROOT / "generated") == ""


@pytest.mark.slow
def test_a_freshly_emitted_module_is_stable_under_ruff_format(tmp_path: Path) -> None:
    p = sp.Symbol("a")
    es = ExpressionSet(
        pieces=((2 + p * sp.cos(u), sp.sin(u) / (1 + p * u**2), sp.Integer(0)), (3 + u, p * u, u**2 / 5)),
        V1=sp.cos(v),
        V2=2 * sp.sin(v) + p,
        params=("a",),
        families=("profile", "theta", "forms", "curvature", "bending", "profile_dp"),
        name="layout_demo",
    )
    path = tmp_path / "layout_demo.py"
    path.write_text(module_source(es))
    assert _ruff_diff(path) == ""
    assert max(len(x) for x in path.read_text().splitlines()) <= WIDTH

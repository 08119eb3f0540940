"""The catalogue of bad inputs behind docs/errors.md: one row per case.

Each :class:`Case` is run by ``tests/test_error_catalogue.py`` (one parametrised
test per row) and by ``scripts/error_report.py``, which writes the table of
docs/errors.md with the messages actually raised.  API rows are Python
statements executed with the names of :func:`namespace`; CLI rows are the
arguments of ``goursat-sym``, run in-process (``goursat_sym.app.cli.main``) in a
scratch working directory.  ``setup`` (shown as "given") prepares files there.

A row either raises (``exc``; for the CLI: exit status 1 and one stderr line
``goursat-sym CMD: ExcName: message``, or argparse's exit status 2), or, for
kernel files that can be rebuilt, *recovers*: ``exc`` is None, the call
succeeds and the file is regenerated.  Every row must leave no temporary or
half-written file behind, and ``writes`` must not exist afterwards.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import shlex
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import goursat_sym as gs
from goursat_sym import errors as E
from goursat_sym.errors import EnergyError, MeshExportError, SweepError

#: A small valid surface (the README's, without U3): h_max = 4 cot^2(1) is reached at v = +-1.
BASE = dict(
    U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0.0, 2.0), v_range=(-1.0, 1.0), folds=(1.0,)
)

#: A scene computing points only (a 3-family module, ~1 s to compile).
POINTS_SCENE = """[scene]
name = "bad"
[surface]
U1 = "2 + cos(u)"
U2 = "sin(u)"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0.0, 2.0]
v_range = [-1.0, 1.0]
[outputs]
points = {h = [0.0, 0.5], n_u = 8, n_v = 8}
"""


@dataclass(frozen=True)
class Case:
    """One bad input: what it is, how it is given, what must happen."""

    id: str
    area: str  # "API" or "CLI"
    bad: str  # what is wrong, in words
    code: str  # API: a Python statement; CLI: the arguments of goursat-sym
    exc: type[BaseException] | None  # None: the call recovers (a kernel file is rebuilt)
    fragment: str  # must appear in the message (or, for recovery, in the status after)
    setup: str = ""  # Python run first in the scratch directory
    writes: str = ""  # a path (relative to the scratch directory) that must not exist afterwards


def namespace(tmp: Path) -> dict[str, Any]:
    """Names the API rows and setups may use."""
    from goursat_sym import codegen, kernelfile, kernelspec
    from goursat_sym.app import design
    from goursat_sym.app.export import write_mesh
    from goursat_sym.codegen import emit  # noqa: F401  (the rows call codegen.emit.generate)
    from goursat_sym.model.loading import load_module
    from goursat_sym.symbolic.expressions import builder

    return dict(
        gs=gs,
        np=np,
        math=math,
        Path=Path,
        tmp=tmp,
        BASE=BASE,
        S=surface(),
        load_module=load_module,
        write_mesh=write_mesh,
        codegen=codegen,
        POINTS_SCENE=POINTS_SCENE,
        os=os,
        D=design,
        kernelfile=kernelfile,
        kernelspec=kernelspec,
        builder=builder,
    )


_SURFACE: list[gs.GoursatSurface] = []


def surface() -> gs.GoursatSurface:
    """The valid surface of the API rows (built once)."""
    if not _SURFACE:
        _SURFACE.append(gs.GoursatSurface(**BASE))
    return _SURFACE[0]


def _fresh(tag: str) -> str:
    """Source of a surface with a module nobody has loaded (so that it is generated in this process)."""
    return (
        f"gs.GoursatSurface(U1='{tag} + cos(u)', U2='sin(u)', V1='cos(v)', V2='sin(v)', u_range=(0, 1), "
        "v_range=(-0.5, 0.5), families=())"
    )


_G = "gs.GoursatSurface(**{**BASE, %s})"
_SCENE = "Path('s.toml').write_text(POINTS_SCENE%s)"

CASES: tuple[Case, ...] = (
    # ------------------------------------------------------------ surfaces
    Case("unparsable", "API", "unparsable string", _G % "'U1': '2 + cos(u'", E.ExpressionError, "parse"),
    Case(
        "wrong-type",
        "API",
        "wrong type for an expression",
        _G % "'U1': [1, 2]",
        E.ExpressionError,
        "expected a SymPy expression",
    ),
    Case(
        "bool-expression",
        "API",
        "a bool as an expression",
        _G % "'U2': True",
        E.ExpressionError,
        "expected a SymPy expression",
    ),
    Case("unknown-symbol", "API", "unknown symbol", _G % "'U2': 'a*sin(u)'", E.UnknownSymbolError, "params"),
    Case("v-in-U", "API", "U depends on v", _G % "'U1': '2 + cos(u) + v'", E.UnknownSymbolError, "function of u"),
    Case(
        "param-not-number",
        "API",
        "a parameter value that is not a number",
        _G % "'U1': 'a + cos(u)', 'params': {'a': 'x'}",
        E.ParameterValueError,
        "real number",
    ),
    Case(
        "param-nan",
        "API",
        "NaN parameter value",
        _G % "'U1': 'a + cos(u)', 'params': {'a': math.nan}",
        E.ParameterValueError,
        "finite",
    ),
    Case(
        "reserved-param",
        "API",
        "a parameter named like a coordinate",
        _G % "'U1': 'h + cos(u)', 'params': {'h': 1.0}",
        E.ExpressionError,
        "Rename",
    ),
    Case("complex-constant", "API", "complex-valued expression", _G % "'U1': '2 + I*u'", E.ExpressionError, "real"),
    Case(
        "complex-on-domain",
        "API",
        "complex on part of the domain",
        _G % "'U1': 'sqrt(u - 1) + 2'",
        E.ExpressionError,
        "real finite",
    ),
    Case(
        "P-zero",
        "API",
        "U1^2 + U2^2 = 0 on the domain",
        _G % "'U1': 'u - 1', 'U2': '0*u + (u - 1)'",
        E.DegenerateSurfaceError,
        "U1^2 + U2^2 > 0",
    ),
    Case(
        "V1-plus-U3-zero", "API", "V1 + U3 = 0 on the domain", _G % "'U3': '-0.7'", E.DegenerateSurfaceError, "V1 + U3"
    ),
    Case(
        "V2-decreasing",
        "API",
        "V2' < 0 (meridian runs downwards)",
        _G % "'V2': '-2*sin(v)'",
        E.DegenerateSurfaceError,
        "-V2",
    ),
    Case(
        "singular-profile",
        "API",
        "U' = 0 at a point",
        _G % "'U1': '2 + (u - 1)**2', 'U2': '(u - 1)**2'",
        E.DegenerateSurfaceError,
        "regular",
    ),
    Case("reversed-range", "API", "reversed range", _G % "'u_range': (2.0, 0.0)", E.RangeError, "Swap"),
    Case("empty-range", "API", "empty range", _G % "'v_range': (1.0, 1.0)", E.RangeError, "positive length"),
    Case("nan-range", "API", "NaN in a range", _G % "'u_range': (0.0, math.nan)", E.RangeError, "finite"),
    Case("string-range", "API", "a string as a range", _G % "'u_range': '02'", E.RangeError, "pair of finite"),
    Case("fold-outside", "API", "fold outside the range", _G % "'folds': (2.5,)", E.FoldError, "inside"),
    Case("fold-at-end", "API", "fold on the range's end", _G % "'folds': (0.0,)", E.FoldError, "strictly inside"),
    Case("fold-duplicated", "API", "duplicated folds", _G % "'folds': (1.0, 1.0)", E.FoldError, "increasing"),
    Case("eps0", "API", "eps0 not +-1", _G % "'eps0': 0", E.FoldError, "eps0"),
    Case(
        "piece-gap",
        "API",
        "pieces with a gap",
        "gs.GoursatSurface(pieces=[gs.Piece('2+cos(u)', 'sin(u)', u_range=(0, 1)), "
        "gs.Piece('2+cos(u)', 'sin(u)', u_range=(1.1, 2))], V1='cos(v)', V2='sin(v)', v_range=(-1, 1))",
        E.PieceError,
        "gap",
    ),
    Case(
        "piece-overlap",
        "API",
        "overlapping pieces",
        "gs.GoursatSurface(pieces=[gs.Piece('2+cos(u)', 'sin(u)', u_range=(0, 1)), "
        "gs.Piece('2+cos(u)', 'sin(u)', u_range=(0.9, 2))], V1='cos(v)', V2='sin(v)', v_range=(-1, 1))",
        E.PieceError,
        "overlap",
    ),
    Case(
        "piece-jump",
        "API",
        "pieces that jump",
        "gs.GoursatSurface(pieces=[gs.Piece('2+cos(u)', 'sin(u)', u_range=(0, 1)), "
        "gs.Piece('3+cos(u)', 'sin(u)', u_range=(1, 2))], V1='cos(v)', V2='sin(v)', v_range=(-1, 1))",
        E.PieceError,
        "jump",
    ),
    Case("unknown-family", "API", "misspelt kernel family", _G % "'families': ('curvatur',)", E.KernelError, "unknown"),
    Case(
        "with-params-unknown",
        "API",
        "changing a parameter the surface does not have",
        "S.with_params(a=2.0)",
        E.MissingParameterError,
        "existing parameter",
    ),
    # ---------------------------------------------------------- evaluation
    Case("h-negative", "API", "h < 0", "S.points(0.5, 0.1, -0.1)", E.DeformationError, "h >= 0"),
    Case("h-above-hmax", "API", "h > h_max", "S.points(0.5, 0.1, 1.01 * S.h_max)", E.DeformationError, "h_max"),
    Case("h-nan", "API", "h = NaN", "S.theta(0.5, math.nan)", E.DeformationError, "finite"),
    Case("h-inf", "API", "h = inf", "S.bending_energy(math.inf)", E.DeformationError, "finite"),
    Case(
        "force-at-hmax",
        "API",
        "the actuation force at h = h_max (it diverges like 1/(h_max - h))",
        "S.actuation_force(S.h_max)",
        E.DeformationError,
        "expected h < h_max",
    ),
    Case(
        "grad-at-hmax",
        "API",
        "an energy gradient at h = h_max",
        "S.total_energy(S.h_max, grad=True)",
        E.DeformationError,
        "expected h < h_max",
    ),
    Case(
        "grad-not-free",
        "API",
        "a gradient with respect to a name that is not a free parameter",
        "S.total_energy(0.1, grad=True, wrt=['nu'])",
        E.GradientError,
        "not free: 'nu'",
    ),
    Case(
        "design-start-infeasible",
        "API",
        "a design problem whose start has alpha2 >= alpha1",
        "D.DesignProblem(start=dict(R1=1.0, alpha1=0.5, alpha2=0.6, b=1.0, c=10.0, d=10.0, v0=0.94, fold='tangent'), "
        "h=0.1, variables=(D.Variable('alpha1', 0.3, 1.0),), objective=D.Objective(D.Expr('energy')))",
        E.DesignError,
        "expected alpha2 < alpha1",
    ),
    Case(
        "grad-topology",
        "API",
        "a banana gradient at alpha1 = alpha2 (the middle arc appears: one-sided)",
        "gs.banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94).total_energy(0.1, grad=True)",
        E.TopologyError,
        "expected alpha2 < alpha1",
    ),
    Case("u-inf", "API", "u = inf", "S.curvatures(math.inf, 0.1, 0.1)", E.DomainError, "finite"),
    Case("u-outside", "API", "u outside u_range", "S.points(2.5, 0.1, 0.1)", E.DomainError, "u_range"),
    Case("v-outside", "API", "v outside v_range", "S.normal(0.5, -1.5, 0.1)", E.DomainError, "v_range"),
    Case("fold-index", "API", "fold index out of range", "S.fold_angle(3, 0.0, 0.1)", E.FoldError, "fold index"),
    Case("rtol-small", "API", "rtol below 1e-14", "S.bending_energy(0.1, rtol=1e-20)", EnergyError, "rtol"),
    Case("rtol-nan", "API", "rtol = NaN", "S.fold_energy(0.1, rtol=math.nan)", EnergyError, "finite real"),
    Case("poisson", "API", "Poisson ratio out of range", "S.bending_energy(0.1, nu=0.7)", EnergyError, "Poisson"),
    Case(
        "family-not-generated",
        "API",
        "an energy of a surface built without its kernels",
        _G % "'families': ('curvature',)" + ".bending_energy(0.1)",
        E.KernelError,
        "families=None",
    ),
    # -------------------------------------------------------------- banana
    Case(
        "banana-angles",
        "API",
        "banana alpha2 > alpha1",
        "gs.banana(1.0, 0.5, 0.7752, 1.0, 10.0, 10.0, 0.94)",
        E.RangeError,
        "0 < alpha2 <= alpha1",
    ),
    Case(
        "banana-R1",
        "API",
        "banana R1 <= 0",
        "gs.banana(-1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)",
        E.RangeError,
        "R1 > 0",
    ),
    Case(
        "banana-v0",
        "API",
        "banana v0 >= pi/2",
        "gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 2.0)",
        E.RangeError,
        "v0 in (0, pi/2)",
    ),
    Case(
        "banana-fold",
        "API",
        "unknown banana fold",
        "gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold='jun3')",
        E.RangeError,
        "tangent",
    ),
    Case(
        "sweep-quantity", "API", "unknown sweep quantity", "gs.sweep('nothing', {'R1': [1.0]})", SweepError, "callable"
    ),
    # ------------------------------------------------------------- outputs
    Case(
        "mesh-into-a-file",
        "API",
        "mesh output folder is a file",
        "write_mesh(S, tmp / 'afile' / 'm.vtu', h=0.1)",
        MeshExportError,
        "writable folder",
        setup="(tmp / 'afile').write_text('x')",
        writes="afile/m.vtu",
    ),
    Case(
        "write-into-a-file",
        "API",
        "output folder is a file (every writer)",
        "gs.atomic.write_atomic(tmp / 'afile' / 'x.csv', 'a,b')",
        E.OutputError,
        "expected a folder",
        setup="(tmp / 'afile').write_text('x')",
        writes="afile/x.csv",
    ),
    Case(
        "cache-unwritable",
        "API",
        "the kernel cache folder cannot be created",
        _fresh("2.0625") + ".points(0.5, 0.1, 0.1)",
        E.OutputError,
        "Choose another output location",
        setup="(tmp / 'afile').write_text('x'); os.environ['GOURSAT_SYM_CACHE'] = str(tmp / 'afile' / 'cache')",
        writes="afile/cache",
    ),
    Case(
        "module-truncated",
        "API",
        "a truncated generated module (cache)",
        "s.points(0.5, 0.1, 0.1)",
        None,
        "ok",
        setup="os.environ['GOURSAT_SYM_CACHE'] = str(tmp / 'cache'); s = " + _fresh("2.125") + "; "
        "p = codegen.emit.generate(s.expression_set, tmp / 'cache'); p.write_text(p.read_text()[:3000]); "
        "assert codegen.module_status(p, s.expression_set) == 'corrupt'",
    ),
    Case(
        "module-hand-edited",
        "API",
        "a hand-edited generated module (cache)",
        "s.points(0.5, 0.1, 0.1)",
        None,
        "ok",
        setup="os.environ['GOURSAT_SYM_CACHE'] = str(tmp / 'cache'); s = " + _fresh("2.1875") + "; "
        "p = codegen.emit.generate(s.expression_set, tmp / 'cache'); "
        "p.write_text(p.read_text().replace('math.cos', 'math.sin', 1)); "
        "assert codegen.module_status(p, s.expression_set) == 'corrupt'",
    ),
    Case(
        "module-other-sympy",
        "API",
        "a module written by another SymPy version (cache)",
        "s.points(0.5, 0.1, 0.1)",
        None,
        "ok",
        setup="import sympy; os.environ['GOURSAT_SYM_CACHE'] = str(tmp / 'cache'); s = " + _fresh("2.25") + "; "
        "p = codegen.emit.generate(s.expression_set, tmp / 'cache'); "
        "p.write_text(kernelfile.seal(p.read_text().replace('# sympy ' + sympy.__version__, '# sympy 1.12', 1))); "
        "assert codegen.module_status(p, s.expression_set) == 'toolchain'",
    ),
    # ----------------------------------------------------------------- CLI
    Case("cli-h-negative", "CLI", "h < 0 on the command line", "energy --h -1", E.DeformationError, "h >= 0"),
    Case("cli-h-not-a-number", "CLI", "h that is not a number", "energy --h abc", SystemExit, "invalid float value"),
    Case("cli-rtol", "CLI", "rtol out of range", "energy --h 0.1 --rtol 2", EnergyError, "rtol"),
    Case(
        "cli-scene-missing",
        "CLI",
        "scene file that does not exist",
        "run nosuch.toml --out out",
        E.SceneError,
        "nosuch.toml",
        writes="out",
    ),
    Case(
        "cli-scene-syntax",
        "CLI",
        "scene file that is not TOML",
        "run s.toml --out out",
        E.SceneError,
        "TOML",
        setup="Path('s.toml').write_text('[surface\\nU1 = 1')",
        writes="out",
    ),
    Case(
        "cli-scene-unknown-key",
        "CLI",
        "unknown key in a scene",
        "run s.toml --out out",
        E.SceneError,
        "U4",
        setup=_SCENE % ".replace('U1 =', 'U4 = \"u\"\\nU1 =')",
        writes="out",
    ),
    Case(
        "cli-scene-wrong-type",
        "CLI",
        "wrong type in a scene",
        "run s.toml --out out",
        E.SceneError,
        "n_u",
        setup=_SCENE % ".replace('n_u = 8', 'n_u = \"many\"')",
        writes="out",
    ),
    Case(
        "cli-scene-bad-expression",
        "CLI",
        "unparsable expression in a scene",
        "run s.toml --out out",
        E.SceneError,
        "surface.V1",
        setup=_SCENE % ".replace('\"cos(v)\"', '\"cos(v\"')",
        writes="out",
    ),
    Case(
        "cli-scene-h-above-hmax",
        "CLI",
        "a scene output past h_max: nothing is written",
        "run s.toml --out out",
        E.SceneError,
        "h_max",
        setup=_SCENE % ".replace('0.5]', '99.0]')",
        writes="out/points.csv",
    ),
    Case(
        "cli-out-is-a-file",
        "CLI",
        "output directory is a file",
        "run s.toml --out afile",
        E.OutputError,
        "afile",
        setup=_SCENE % "" + "; Path('afile').write_text('x')",
        writes="afile/points.csv",
    ),
    Case(
        "cli-mesh-format", "CLI", "unknown mesh format", "mesh --out m.xyz", MeshExportError, "format", writes="m.xyz"
    ),
    Case("cli-sweep-grid", "CLI", "malformed sweep grid", "sweep volume --grid R1", SweepError, "NAME=v1,v2"),
    Case(
        "cli-generated-corrupt",
        "CLI",
        "a truncated module in generated/ (check)",
        "generate --check --out gen",
        E.StaleKernelError,
        "corrupt",
        setup="import shutil; from goursat_sym.codegen.store import generated_dir; "
        "shutil.copytree(generated_dir(), 'gen'); p = Path('gen/banana.py'); p.write_text(p.read_text()[:5000])",
    ),
    # --- parser: expression strings are read by a grammar, never run as Python ---
    Case(
        "expr-code-injection",
        "API",
        "Python code in an expression string (refused, never run)",
        _G % "'U1': \"2 + cos(u) + 0*__import__('os').system('touch pwned')\"",
        E.ExpressionError,
        "a call of an attribute at column 16",
        writes="pwned",
    ),
    Case(
        "cli-scene-code-injection",
        "CLI",
        "Python code in a scene's expression (refused, never run)",
        "run s.toml --out out",
        E.SceneError,
        "surface.U1: expected an expression of numbers",
        setup=_SCENE
        % ".replace('\"2 + cos(u)\"', '\"2 + cos(u) + 0*__import__(\\'os\\').system(\\'touch pwned\\')\"')",
        writes="pwned",
    ),
    Case(
        "expr-integer-tower",
        "API",
        "an integer tower 9**9**9 (refused before it is computed)",
        _G % "'U1': '2 + cos(u) + 0*9**9**9'",
        E.ExpressionError,
        "the exponent 387420489",
    ),
    Case(
        "expr-unknown-function",
        "API",
        "a function outside the grammar",
        _G % "'U1': '2 + factorial(u)'",
        E.ExpressionError,
        "unknown function 'factorial'",
    ),
    Case(
        "expr-keyword-argument",
        "API",
        "a keyword argument in a call",
        _G % "'U1': '2 + log(u + 1, base=2)'",
        E.ExpressionError,
        "keyword argument base=",
    ),
    Case(
        "expr-too-long",
        "API",
        "an expression over 5000 characters (a 4000-term sum)",
        _G % "'U1': ' + '.join(['u'] * 4000)",
        E.ExpressionError,
        "(at most 5000)",
    ),
    Case(
        "expr-too-deep",
        "API",
        "an expression nested over 100 levels (4000 signs)",
        _G % "'U1': '-' * 4000 + 'u'",
        E.ExpressionError,
        "levels of nesting",
    ),
    Case(
        "cli-scene-toml-too-deep",
        "CLI",
        "a scene value nested 5000 arrays deep",
        "run s.toml --out out",
        E.SceneError,
        "nested at most 32 deep",
        setup=_SCENE % ".replace('\"2 + cos(u)\"', '[' * 5000 + ']' * 5000)",
        writes="out",
    ),
    # --- typed: bad numeric input that escaped untyped or gave a silent wrong number ---
    Case(
        "broadcast-mismatch",
        "API",
        "u and v arrays whose shapes do not broadcast",
        "S.points([0.1, 0.2], [0.1, 0.2, 0.3], 0.5)",
        E.DomainError,
        "expected shapes that broadcast",
    ),
    Case(
        "u-complex",
        "API",
        "complex u (its imaginary part is never dropped)",
        "S.points(np.array([0.5 + 1e-3j]), 0.3, 0.5)",
        E.DomainError,
        "not cut to its real part",
    ),
    Case(
        "h-complex",
        "API",
        "complex h, even with a zero imaginary part",
        "S.curvatures(0.5, 0.3, 0.5 + 0j)",
        E.DeformationError,
        "complex",
    ),
    Case("u-string", "API", "a string as a coordinate", "S.theta('0.5', 0.1)", E.DomainError, "expected real numbers"),
    Case(
        "mesh-h-array",
        "API",
        "an array of h for a mesh",
        "S.mesh(np.array([0.1, 0.2]), 8, 8)",
        E.DeformationError,
        "expected one number",
    ),
    Case(
        "range-huge",
        "API",
        "a range beyond +-1e150 (its width squared overflows)",
        _G % "'u_range': (0.0, 1e308)",
        E.RangeError,
        "within +-1e+150",
    ),
    Case(
        "V2-zero-at-end",
        "API",
        "V2' = 0 at a v end (h_max would be 0)",
        _G % "'v_range': (-1.0, math.pi / 2)",
        E.DegenerateSurfaceError,
        "at the v end",
    ),
    Case(
        "banana-not-a-number",
        "API",
        "a banana parameter that is not a number",
        "gs.banana('x', 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)",
        E.ParameterValueError,
        "expected a real number",
    ),
    Case(
        "banana-overflow",
        "API",
        "banana d = 1e308 (h_max overflows: lambda_max was NaN)",
        "gs.banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 1e308, 0.94)",
        E.RangeError,
        "h_max = d^2 / (c^2 tan^2 v0)",
    ),
    Case(
        "banana-lambda-array",
        "API",
        "an array of lambda for the seal",
        "gs.banana(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94, fold='jun1').seal(np.array([0.95, 0.96]))",
        E.RangeError,
        "one finite real number",
    ),
    Case(
        "cli-scene-fraction-of-infinite-hmax",
        "CLI",
        "a fraction of h_max where h_max is infinite (V1 constant)",
        "run s.toml --out out",
        E.SceneError,
        "h_max is infinite",
        setup=_SCENE % ".replace('V1 = \"cos(v)\"', 'V1 = \"1\"').replace('0.5]', '\"0.5*h_max\"]')",
        writes="out/points.csv",
    ),
    # --- cache: a kernel cache that is ours alone ---
    Case(
        "cache-open-to-others",
        "API",
        "a kernel cache folder others can write (mode 0777)",
        _fresh("2.3125"),
        E.CacheSecurityError,
        "chmod 700",
        setup="d = tmp / 'cache'; d.mkdir(); d.chmod(0o777); os.environ['GOURSAT_SYM_CACHE'] = str(d)",
    ),
    Case(
        "module-line-before-end-of-header",
        "API",
        "a line slipped into the header of a cached module (not run: regenerated)",
        "s.points(0.5, 0.1, 0.1)",
        None,
        "ok",
        setup="os.environ['GOURSAT_SYM_CACHE'] = str(tmp / 'cache'); s = " + _fresh("2.34375") + "; "
        "p = codegen.emit.generate(s.expression_set, tmp / 'cache'); "
        "p.write_text(p.read_text().replace('# end-of-header', \"open('pwned', 'w')\\n# end-of-header\", 1)); "
        "assert codegen.module_status(p, s.expression_set) == 'corrupt'",
        writes="pwned",
    ),
    Case(
        "family-line-before-end-of-header",
        "API",
        "a line slipped into the header of a family file (not run: regenerated)",
        "s.curvatures(0.3, 0.1, 0.1)",
        None,
        "ok",
        setup="os.environ['GOURSAT_SYM_CACHE'] = str(tmp / 'cache'); "
        "s = gs.GoursatSurface(U1='2.359375 + cos(u)', U2='sin(u)', V1='cos(v)', V2='sin(v)', u_range=(0, 1), "
        "v_range=(-0.5, 0.5)); m = codegen.store.ensure_module(s.expression_set); "
        "f = codegen.store.ensure_family(s.expression_set, m, 'curvature'); "
        "f.write_text(f.read_text().replace('# end-of-header', \"open('pwned', 'w')\\n# end-of-header\", 1)); "
        "assert codegen.store.file_status(f, codegen.inputs_hash(s.expression_set)) == 'corrupt'",
        writes="pwned",
    ),
    Case(
        "index-entry-other-module",
        "API",
        "a text-key index entry pointed at another valid module (ignored: the surface's own points)",
        "s = " + _fresh("2.375") + "; assert abs(s.points(0.5, 0.0, 0.0)[0] - (2.375 + math.cos(0.5))) < 1e-12",
        None,
        "ok",
        setup="os.environ['GOURSAT_SYM_CACHE'] = str(tmp / 'cache'); a = "
        + _fresh("2.375")
        + "; b = "
        + _fresh("2.390625")
        + "; codegen.store.ensure_module(a.expression_set); "
        "pb = codegen.store.ensure_module(b.expression_set); e = codegen.index.entry_path(a._kernel_source.text_key); "
        'e.parent.mkdir(); e.write_text(\'{"module": "%s", "inputs_sha256": "%s", "extra": {}}\' '
        "% (pb.name, codegen.inputs_hash(b.expression_set)))",
    ),
    # --- memory: bounded memory: a typed error naming the size, before allocating ---
    Case(
        "mesh-over-memory-budget",
        "API",
        "a mesh whose arrays exceed the memory budget (here 1 GiB)",
        "S.mesh(0.1, n_u=20000, n_v=20000)",
        E.MemoryBudgetError,
        "20,000 x 20,000",
        setup="os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = '1G'",
    ),
    Case(
        "mesh-count-1e9",
        "API",
        "a grid count of 10^9 (fails at once, whatever the budget)",
        "S.mesh(0.1, n_u=10**9)",
        E.MemoryBudgetError,
        "Pass smaller n_u, n_v",
        setup="os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = '4G'",
    ),
    Case("mesh-count-negative", "API", "a negative grid count", "S.mesh(0.1, n_u=-5)", E.DomainError, "integer >= 2"),
    Case(
        "points-over-memory-budget",
        "API",
        "points on 10^10 broadcast points",
        "S.points(np.linspace(0, 2, 10**5)[:, None], np.linspace(-1, 1, 10**5), 0.1)",
        E.MemoryBudgetError,
        "10,000,000,000 points",
        setup="os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = '4G'",
    ),
    Case(
        "view-over-memory-budget",
        "API",
        "a view whose frames exceed the memory budget (here 16 MiB)",
        "gs.view(S, [0.0, 0.1], n_u=256, n_v=256, out=tmp / 'v.html')",
        E.MemoryBudgetError,
        "frames",
        setup="os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = '16M'",
        writes="v.html",
    ),
    Case(
        "memory-budget-malformed",
        "API",
        "GOURSAT_SYM_MEMORY_BUDGET that is not a size",
        "S.points(0.5, 0.1, 0.1)",
        E.MemoryBudgetError,
        "suffix K, M, G or T",
        setup="os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = 'lots'",
    ),
    Case(
        "cli-scene-mesh-over-memory-budget",
        "CLI",
        "a 10000 x 10000 scene mesh (the parser's cap) over the budget",
        "run s.toml --out out",
        E.MemoryBudgetError,
        "outputs.mesh",
        setup=_SCENE % ".replace('points = {h = [0.0, 0.5], n_u = 8, n_v = 8}', "
        "'mesh = {h = 0.1, n_u = 10000, n_v = 10000}')" + "; os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = '1G'",
        writes="out",
    ),
    Case(
        "cli-mesh-over-memory-budget",
        "CLI",
        "goursat-sym mesh of 10^10 nodes",
        "mesh --n-u 100000 --n-v 100000 --out m.vtu",
        E.MemoryBudgetError,
        "mesh export",
        setup="os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = '4G'",
        writes="m.vtu",
    ),
    # --- sweepfam: sweeps of any family ---
    Case(
        "sweep-unknown-family",
        "API",
        "sweep over a family that is not registered",
        "gs.sweep('total', {'h': [0.1]}, family='bananna')",
        SweepError,
        "Did you mean 'banana'",
    ),
    Case(
        "sweep-other-familys-parameter",
        "API",
        "sweep grid name that is not the surface family's parameter",
        "gs.sweep('total', {'R1': [1.0], 'h': [0.1]}, family=gs.GoursatSurface(**{**BASE, 'U1': 'a + cos(u)', "
        "'params': {'a': 2.0}}))",
        SweepError,
        "parameters ('a',)",
    ),
    Case(
        "sweep-parameter-value",
        "API",
        "sweep grid value the family's parameter refuses",
        "gs.sweep('lambda', {'R1': [1.0, -1.0], 'b': [1.0], 'd': [10.0], 'h_frac': [0.5]})",
        SweepError,
        "grid['R1']",
    ),
    Case(
        "cli-sweep-scene-parameter",
        "CLI",
        "goursat-sym sweep --scene with a name the scene's surface lacks",
        "sweep total --scene s.toml --grid R1=1.0 h=0.1",
        SweepError,
        "unknown parameter 'R1'",
        setup=_SCENE % "",
    ),
    # --- fit: fitting a family to measured points ---
    Case(
        "fit-too-few-points",
        "API",
        "a cloud of 5 points (at least 10, and more residuals than unknowns)",
        "gs.fit(S, np.zeros((5, 3)))",
        E.FitError,
        "at least 10 points of a cloud",
    ),
    Case(
        "fit-nan-points",
        "API",
        "measured points with a NaN coordinate",
        "gs.fit(S, np.where(np.arange(60).reshape(20, 3) == 22, np.nan, 0.0))",
        E.FitError,
        "with NaN or inf, the first at row 7",
    ),
    Case(
        "fit-far-cloud",
        "API",
        "a cloud 10 units away from the surface (the median and largest distances named)",
        "gs.fit(S, S.points(np.linspace(0, 2, 20), 0.1, 0.3) + 10.0, start={'h': 0.3})",
        E.FitError,
        "of the size) and a largest one",
    ),
    Case(
        "fit-rank-deficient",
        "API",
        "points that cannot determine the unknowns (one point four times, rigid motion)",
        "gs.fit(S, S.points([0.5] * 4, 0.1, 0.3), uv=([0.5] * 4, [0.1] * 4), wrt=(), rigid=True)",
        E.FitError,
        "rank-deficient Jacobian at the start",
    ),
    Case(
        "fit-h-outside",
        "API",
        "a fit started at h > h_max",
        "gs.fit(S, S.points(np.linspace(0, 2, 20), 0.1, 0.3), start={'h': 10.0})",
        E.FitError,
        "start h: expected a number with 0 <= h < h_max",
    ),
    Case(
        "fit-points-suffix",
        "API",
        "a scan file of an unknown kind",
        "gs.fit(S, 'scan.xyzw')",
        E.FitError,
        "expected a suffix among .ply, .stl, .obj",
    ),
    Case(
        "fit-over-memory-budget",
        "API",
        "a fit of 10^5 points over the memory budget (here 64 MiB)",
        "gs.fit(S, np.zeros((10**5, 3)))",
        E.MemoryBudgetError,
        "100,000 points x 1 unknown",
        setup="os.environ['GOURSAT_SYM_MEMORY_BUDGET'] = '64M'",
    ),
    Case(
        "cli-fit-points-missing",
        "CLI",
        "goursat-sym fit with a scan file that does not exist",
        "fit quickstart --points nope.ply --out out",
        E.FitError,
        "expected an existing file",
        writes="out",
    ),
    # --- designfam: the design of any family ---
    Case(
        "design-quantity-no-gradient",
        "API",
        "a design objective on a quantity without an exact gradient (the force)",
        "D.DesignProblem(family=S, h=D.Variable('h', 0.1, 0.5), objective=D.Objective(D.Expr('force')))",
        E.DesignError,
        "expected a quantity with an exact gradient",
    ),
    Case(
        "design-quantity-not-of-family",
        "API",
        "a banana quantity (the volume) in a user surface's design",
        "D.DesignProblem(family=S, h=D.Variable('h', 0.1, 0.5), objective=D.Objective(D.Expr('volume')))",
        E.DesignError,
        "quantities with an exact gradient",
    ),
    Case(
        "design-variable-not-of-family",
        "API",
        "a banana parameter freed in a design of a surface without params",
        "D.DesignProblem(family=S, h=0.3, variables=(D.Variable('R1', 0.5, 2.0),), "
        "objective=D.Objective(D.Expr('energy')))",
        E.DesignError,
        "expected one of ['h']",
    ),
    Case(
        "design-h-max-without-gradient",
        "API",
        "a family whose h_max has no gradient, with a parameter free",
        "D.DesignProblem(family=gs.family_of('banana').with_quantity(gs.user_quantity('h_max', "
        "lambda m, h: m.h_max, needs_h=False)), start=dict(R1=1.0, b=1.0, d=10.0), h=0.1, "
        "variables=(D.Variable('c', 9.0, 11.0),), objective=D.Objective(D.Expr('energy')))",
        E.DesignError,
        "h_max's gradient",
    ),
    # --- scenefam: scenes declare a family: --set and --h as a fraction of h_max ---
    Case(
        "cli-set-unknown-name",
        "CLI",
        "--set naming no parameter of the scene's family",
        "info s.toml --set aa=2.5",
        E.SceneError,
        "did you mean 'a'",
        setup=_SCENE % ".replace('U1 = \"2 + cos(u)\"', 'U1 = \"a + cos(u)\"\\nparams = {a = 2.0}')",
    ),
    Case(
        "cli-set-malformed",
        "CLI",
        "--set without a value",
        "run s.toml --set a --out out",
        E.SceneError,
        "NAME=VALUE",
        setup=_SCENE % "",
        writes="out",
    ),
    Case(
        "cli-set-refused-value",
        "CLI",
        "--set giving a parameter a value its family refuses",
        "info fig3 --set alpha2=0.9",
        E.SceneError,
        "banana.alpha2: ",
    ),
    Case(
        "cli-h-fraction-above-1",
        "CLI",
        "--h as a fraction of h_max above 1",
        "energy --h 1.5*h_max",
        E.DeformationError,
        "a fraction of h_max in [0, 1]",
    ),
    Case(
        "cli-h-fraction-misspelled",
        "CLI",
        "--h naming h_max wrongly",
        "energy --h 0.5*hmax",
        E.DeformationError,
        '"<fraction>*h_max"',
    ),
    # --- kfam: a kernel family is one declaration plus one expression builder ---
    Case(
        "kernel-family-bad-axis",
        "API",
        "a kernel family declared with an axis other than u, v, uv",
        "kernelspec.Family('metric_det', ('u', 'v', 'h', 'eps'), ('EG_F2',), 'w')",
        E.KernelError,
        "expected axis among ['u', 'v', 'uv']",
    ),
    Case(
        "kernel-family-second-builder",
        "API",
        "a second expression builder for a group that has one",
        "builder('curvature')(lambda u3_zero, state: {})",
        E.KernelError,
        "one builder per group",
    ),
)

#: Environment variables a row's setup may set; run_case restores them.
_ENV = ("GOURSAT_SYM_CACHE", "GOURSAT_SYM_MEMORY_BUDGET")


@dataclass
class Outcome:
    """What a case did: the exception (or exit status) and the message."""

    exc: type[BaseException] | None
    message: str
    status: str = ""  # recovery rows: the module status after the call


def run_case(case: Case, tmp: Path) -> Outcome:
    """Run ``case`` in the scratch directory ``tmp`` (cwd and the variables of ``_ENV`` restored after)."""
    cwd, env = os.getcwd(), {k: os.environ.get(k) for k in _ENV}
    os.chdir(tmp)
    if case.exc is None:  # recovery rows start from a module file nobody in this process has imported yet
        from goursat_sym.runtime import loader

        loader._LOADED.clear()
    try:
        ns = namespace(tmp)
        if case.setup:
            exec(case.setup, ns)
        if case.area == "CLI":
            return _run_cli(case)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                exec(case.code, ns)
        except Exception as exc:
            return Outcome(type(exc), str(exc))
        status = ""
        if case.exc is None:
            s = ns["s"]
            from goursat_sym.codegen.store import cache_dir, module_status

            status = module_status(cache_dir() / f"{s.expression_set.name}.py", s.expression_set)
        return Outcome(None, "", status)
    finally:
        os.chdir(cwd)
        for k, x in env.items():
            if x is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = x


def _run_cli(case: Case) -> Outcome:
    from goursat_sym.app.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(shlex.split(case.code))
        except SystemExit as exc:
            return Outcome(SystemExit, f"exit {exc.code}: " + err.getvalue().strip().splitlines()[-1])
    text = err.getvalue().strip()
    if code == 0:
        return Outcome(None, text)
    lines = text.splitlines()
    line = lines[-1] if lines else ""
    prefix = f"goursat-sym {shlex.split(case.code)[0]}: "
    name = line[len(prefix) :].split(":", 1)[0] if line.startswith(prefix) else ""
    exc = _EXC_BY_NAME.get(name, RuntimeError)
    return Outcome(exc, f"exit {code}: {line}" + ("" if len(lines) == 1 else f" (+{len(lines) - 1} lines)"))


def _all_exceptions() -> dict[str, type[BaseException]]:
    out: dict[str, type[BaseException]] = {n: getattr(E, n) for n in E.__all__}
    out.update(EnergyError=EnergyError, MeshExportError=MeshExportError, SweepError=SweepError)
    return out


_EXC_BY_NAME = _all_exceptions()


def leftovers(tmp: Path) -> list[str]:
    """Temporary or staging files left anywhere under ``tmp``."""
    return sorted(
        str(p.relative_to(tmp)) for p in tmp.rglob("*") if ".tmp" in p.name or p.name.startswith(".scene-staging-")
    )


def display(case: Case) -> str:
    """How the row's input is shown in docs/errors.md."""
    return ("goursat-sym " + case.code) if case.area == "CLI" else case.code

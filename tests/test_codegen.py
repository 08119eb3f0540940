"""Generated code: byte-for-byte reproducible, hashed, atomic, loaded only when fresh, compiled lazily."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import goursat_sym as gs
from goursat_sym import codegen
from goursat_sym.codegen import emit
from goursat_sym.model.families import banana_surface, generate_builtins
from goursat_sym.model.loading import load_module

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_generated_dir_is_up_to_date(tmp_path: Path) -> None:
    """Regenerate into a temporary directory and diff byte for byte against generated/."""
    status = generate_builtins(tmp_path)
    assert set(status.values()) == {"written"}
    for path in tmp_path.glob("*.py"):
        committed = ROOT / "generated" / path.name
        assert committed.exists(), f"{committed} missing: run `python scripts/generate_kernels.py`"
        assert path.read_bytes() == committed.read_bytes(), (
            f"{committed} is stale: run `python scripts/generate_kernels.py`"
        )


@pytest.mark.slow
def test_cli_generate_check_passes_on_the_committed_tree(capsys: pytest.CaptureFixture[str]) -> None:
    """``goursat-sym generate --check --derive`` on generated/ (beside the test above: its derivation is cached)."""
    from goursat_sym.app.cli import main

    assert main(["generate", "--check", "--derive"]) == 0
    out = capsys.readouterr().out
    assert out.count("ok ") == len(list((ROOT / "generated").glob("[a-z]*.py"))) == 3


def test_cli_generate_check_reads_the_headers(monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    """``goursat-sym generate --check`` stops at the headers (derivation made to fail: still ok); ``--derive``
    alone is refused with exit 2, as the script refuses it."""
    import goursat_sym.model.families as families
    from goursat_sym.app.cli import main

    def no_derivation(es):
        raise AssertionError("derived")

    monkeypatch.setattr(families, "_builtin_source", no_derivation)
    assert main(["generate", "--check"]) == 0
    assert capsys.readouterr().out.count("ok ") == 3
    assert main(["generate", "--derive"]) == 2
    assert "needs --check" in capsys.readouterr().err
    script = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "generate_kernels.py"), "--derive"], capture_output=True, text=True
    )
    assert script.returncode == 2 and "needs --check" in script.stderr


@pytest.mark.slow
def test_check_script_flags_an_edited_file(tmp_path: Path) -> None:
    for name in ("banana.py", "banana_circle.py"):  # what a regeneration writes (test_generated_dir_is_up_to_date)
        (tmp_path / name).write_bytes((ROOT / "generated" / name).read_bytes())
    target = tmp_path / "banana.py"
    target.write_text(target.read_text().replace("math.sqrt", "math.sqrt ", 1))
    res = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "generate_kernels.py"), "--check", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 1
    assert "banana.py is corrupt" in res.stderr and "python scripts/generate_kernels.py" in res.stderr
    assert "banana_circle.py" not in res.stderr


def test_a_header_check_derives_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """``generate_builtins(check=True, derive=False)`` (the script's ``--check``) passes on the committed tree
    from the headers alone: with the derivation made to fail, it still reports every file ok."""
    import goursat_sym.model.families as families

    def no_derivation(es):
        raise AssertionError("derived")

    monkeypatch.setattr(families, "_builtin_source", no_derivation)
    status = families.generate_builtins(check=True, derive=False)
    assert set(status.values()) == {"ok"} and len(status) == 3
    with pytest.raises(AssertionError, match="derived"):
        families.generate_builtins(check=True)


_SRC = """
import sys, sympy as sp
from goursat_sym import codegen
from goursat_sym.codegen import emit
from goursat_sym.symbolic.symbols import u, v
a = sp.Symbol("a", real=True)
es = codegen.ExpressionSet(pieces=((a + sp.cos(u), sp.sin(u) * a, u / 7), (a + 1 - u, 2 * u, sp.Integer(0))),
                           V1=sp.cos(v) + 3, V2=2 * sp.sin(v), params=("a",), name="det")
sys.stdout.write(emit.module_source(es))
"""


@pytest.mark.slow
def test_output_is_deterministic_across_hash_seeds() -> None:
    outs = []
    for seed in ("0", "12345"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        outs.append(
            subprocess.run([sys.executable, "-c", _SRC], capture_output=True, text=True, check=True, env=env).stdout
        )
    assert outs[0] == outs[1] and len(outs[0]) > 1000


def test_header_hash_versions_and_op_counts() -> None:
    text = (ROOT / "generated" / "banana.py").read_text()
    es = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94).expression_set
    assert text.startswith("# Generated by goursat_sym.codegen")
    assert "DO NOT EDIT" in text.splitlines()[0]
    assert f"# inputs-sha256: {codegen.inputs_hash(es)}" in text
    assert f"sympy {sp.__version__}" in text and "numba " in text
    ops = [int(x) for x in re.findall(r"# Total ops: (\d+)\n    # Inputs", text)]
    n_kernels = len(re.findall(r"^def _\w+(?<!_np)\(", text, re.M))  # the compiled ones (not the array twins)
    assert len(ops) == n_kernels > 10 and min(ops) > 0
    assert len(re.findall(r"^def \w+_grid_np\(", text, re.M)) == len(re.findall(r"^def \w+_grid\(", text, re.M))
    assert codegen.module_status(ROOT / "generated" / "banana.py", es) == "ok"


def test_hash_depends_on_expressions_not_values() -> None:
    s1 = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    s2 = banana_surface(1.7, 0.6, 0.3, 0.5, 10.0, 30.0, 0.5, folds=(1.0,))
    assert codegen.inputs_hash(s1.expression_set) == codegen.inputs_hash(s2.expression_set)
    s3 = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)", u_range=(0, 1), v_range=(-1, 1))
    s4 = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 1), v_range=(-1, 1))
    assert codegen.inputs_hash(s3.expression_set) != codegen.inputs_hash(s4.expression_set)


def _fresh_surface(tag: float) -> gs.GoursatSurface:
    """A surface whose module nobody loaded yet in this process."""
    return gs.GoursatSurface(
        U1=f"{tag} + cos(u)", U2="sin(u)", V1="cos(v)", V2="sin(v)", u_range=(0, 1), v_range=(-0.5, 0.5)
    )


@pytest.mark.slow
def test_stale_and_corrupt_modules_are_regenerated(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    s = _fresh_surface(2.25)
    es = s.expression_set
    path = tmp_path / f"{es.name}.py"
    assert codegen.module_status(path, es) == "missing"
    emit.generate(es, tmp_path)
    assert codegen.module_status(path, es) == "ok"
    good = path.read_text()
    path.write_text(good.replace("math.cos", "math.sin", 1))  # hand edit
    assert codegen.module_status(path, es) == "corrupt"
    path.write_text(good[: len(good) // 2])  # truncated
    assert codegen.module_status(path, es) == "corrupt"
    other = _fresh_surface(2.5).expression_set
    emit.generate(other, tmp_path, filename=path.name)  # another surface's module under this name
    assert codegen.module_status(path, es) == "stale"
    mod = load_module(es)
    assert mod.INPUTS_SHA256 == codegen.inputs_hash(es)
    assert path.read_text() == good
    assert not list(tmp_path.glob(".*.tmp")), "temporary files left behind"


@pytest.mark.slow
def test_families_are_derived_and_compiled_only_when_used(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path))
    monkeypatch.setenv("GOURSAT_SYM_INTERPRET", "0")  # small calls compile too (tests/test_interpreted.py: their twins)
    s = _fresh_surface(2.75)
    s.points([0.2, 0.5], 0.1, 0.05)
    mod = s.kernels.module
    path = Path(mod.__file__)
    text = path.read_text()
    assert path.parent == tmp_path and 'FAMILIES = ("profile", "theta", "meridian")' in text
    for absent in ("def _curvature_", "def _forms_", "def _normal_", "def _bending_", "def bending_grid("):
        assert absent not in text  # points derived the shape families only
    assert mod.theta.signatures and mod.meridian.signatures and mod.profile.signatures
    assert getattr(mod, "curvature", None) is None
    families = path.parent / f"{path.stem}_families"
    assert not list(families.glob("*.py"))
    s.curvatures(0.3, 0.1, 0.05)
    assert sorted(p.name for p in families.glob("*.py")) == ["curvature.py"]  # one file per later family
    assert 'FAMILIES = ("curvature",)' in (families / "curvature.py").read_text()
    # a one-point call ran the libm driver (compiled now); the vectorised one is not even derived: it waits for a
    # large call (its own file, curvature_simd.py)
    assert mod.curvature_exact.signatures and getattr(mod, "curvature", None) is None
    assert getattr(mod, "forms", None) is None
    assert path.read_text() == text  # never rewritten: Numba's cache of the shape kernels stays valid
    assert codegen.store.file_status(families / "curvature.py", codegen.inputs_hash(s.expression_set)) == "ok"


@pytest.mark.slow
def test_u3_terms_are_absent_when_U3_is_zero() -> None:
    text = (ROOT / "generated" / "banana.py").read_text()
    assert "U3_0" not in text and "U3_1" not in text
    es = codegen.ExpressionSet(
        pieces=((2 + sp.cos(gs.u), sp.sin(gs.u), gs.u / 3),),
        V1=sp.cos(gs.v),
        V2=sp.sin(gs.v),
        params=(),
        families=("forms",),
        name="x",
    )
    assert "U3_0" in emit.module_source(es)


def test_printer_handles_powers_inside_products() -> None:
    x, y = sp.symbols("x y", positive=True)
    src = codegen.printer.pycode(x / y**2 + y**-3 * sp.sqrt(x) + x ** sp.Rational(3, 2) / y)
    f = eval("lambda x, y: " + src, {"math": __import__("math")})
    assert abs(f(1.7, 0.3) - (1.7 / 0.09 + 0.3**-3 * 1.7**0.5 + 1.7**1.5 / 0.3)) < 1e-12


def test_threaded_driver_is_bit_identical_and_checks_threads() -> None:
    s = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    n = 3 * 2**14 + 7  # three chunks of unequal length
    rng = np.random.default_rng(3)
    args = (rng.uniform(0.0, s.junctions[0], n), rng.uniform(*s.v_range, n), np.full(n, 0.3), np.ones(n))
    pid = np.zeros(n, dtype=np.int64)
    one = s.kernels("curvature", s.param_values, *args, pid=pid)
    three = s.kernels("curvature", s.param_values, *args, pid=pid, threads=3)
    assert np.array_equal(one, three) and np.isfinite(one).all()
    with pytest.raises(gs.errors.KernelError, match="positive integer"):
        s.kernels("curvature", s.param_values, *args, pid=pid, threads=0)


# ------------------------------------------------------------------ one square root per base
def _sqrt_arguments(body: str) -> list[str]:
    """The arguments of every ``math.sqrt(...)`` in ``body`` (balanced parentheses, blanks removed)."""
    found = []
    for m in re.finditer(r"math\.sqrt\(", body):
        i = j = m.end()
        depth = 1
        while depth:
            depth += {"(": 1, ")": -1}.get(body[j], 0)
            j += 1
        found.append(re.sub(r"\s+", "", body[i : j - 1]))
    return found


def test_shared_roots_keep_the_values_and_take_each_root_once() -> None:
    from goursat_sym.codegen.fragments import cse_list

    x, y = sp.symbols("x y", positive=True)
    w = x**2 + y
    exprs = [sp.sqrt(w) * x + y / sp.sqrt(w), w ** sp.Rational(3, 2) - x / w ** sp.Rational(3, 2), sp.sqrt(w) + 1 / w]
    pairs, red = cse_list(exprs, "_x")
    roots = [a for _, e in pairs for a in e.atoms(sp.Pow) if a.exp == sp.S.Half]
    assert len(roots) == 1, pairs  # sqrt(w) once, four other powers read it
    at = {x: sp.Float(0.7, 30), y: sp.Float(1.3, 30)}
    for a, e in pairs:
        at[a] = e.xreplace(at).evalf(30)
    got = [float(e.xreplace(at).evalf(30)) for e in red]
    want = [float(e.xreplace(at).evalf(30)) for e in exprs]
    np.testing.assert_allclose(got, want, rtol=1e-15)


def test_shipped_scalar_kernels_take_each_root_once() -> None:
    """Every libm kernel of one piece (``_<family>_<k>``) computes each square root once (before: 1 in 3 twice)."""
    text = (Path(__file__).parents[1] / "generated" / "banana.py").read_text()
    checked = 0
    for body in re.split(r"\n(?=@numba)", text):
        m = re.search(r"\ndef (_[a-z_]+_\d)\(", body)
        if m is None:
            continue
        args = _sqrt_arguments(body)
        assert len(args) == len(set(args)), (m.group(1), sorted(a for a in args if args.count(a) > 1))
        checked += 1
    assert checked > 50


def _shipped_functions() -> dict[str, tuple[str, str]]:
    """name -> (decorator line, body) of every function of the shipped banana module."""
    text = (ROOT / "generated" / "banana.py").read_text()
    found = {}
    for chunk in re.split(r"\n(?=@numba)", text):
        m = re.match(r"(@numba[^\n]*)\ndef ([A-Za-z0-9_]+)\(", chunk)
        if m:
            found[m.group(2)] = (m.group(1), chunk)
    return found


def test_libm_drivers_locate_point_by_point_and_inline_their_kernels() -> None:
    """What keeps a cold process's compilation short, read from the shipped module.

    The libm drivers (``<family>_exact``, and the drivers of the families that are not vectorised)
    locate each point with the scalar ``locate_point``, never the vectorised ``locate_block``
    (~10^4 lines of LLVM IR at -O3, optimised again in every driver that links it); their
    one-piece kernels and the grids' u parts are inlined by Numba (``inline="always"``: not
    compiled a second time on their own); a grid driver calls each row kernel once, whatever its
    number of pieces.
    """
    fns = _shipped_functions()
    libm = [n for n, (_, body) in fns.items() if "loc_f, loc_i):" in body and "bo = np.empty" not in body]
    assert len(libm) >= 10, libm
    for name in libm:
        body = fns[name][1]
        assert "locate_point(" in body and "locate_block(" not in body, name
    vectorised = [n for n, (_, body) in fns.items() if "bo = np.empty" in body]
    assert vectorised and all("locate_block(" in fns[n][1] for n in vectorised)
    kernels = [n for n in fns if re.fullmatch(r"_[a-z_]+_(\d|upart_\d)", n)]
    assert len(kernels) > 50
    for name in kernels:
        assert 'inline="always"' in fns[name][0], name
    grids = [n for n in fns if n.endswith("_grid")]
    assert len(grids) >= 3
    for name in grids:
        rows = re.findall(r"\b(_[a-z_]+_row_[zg])\(", fns[name][1])
        assert rows and len(rows) == len(set(rows)), (name, rows)

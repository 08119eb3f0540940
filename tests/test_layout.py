"""The package layout: the packaged list is whole, modules stay small, the layers hold, the runtime needs no SymPy."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

import goursat_sym as gs

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "goursat_sym"

#: Modules hold one concept each, sized by that concept: above REPORT_LINES the test names the module (a
#: prompt to look for a second concept, printed with -rA), above MAX_LINES it fails.
REPORT_LINES, MAX_LINES = 500, 800


def test_packages_list_is_the_package_directories() -> None:
    """setuptools gets an explicit list (find() cannot see the mapped generated/): it must name every package."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    found = {".".join(("goursat_sym", *p.parent.relative_to(PACKAGE).parts)) for p in PACKAGE.rglob("__init__.py")}
    assert sorted(config["packages"]) == sorted(found | {"goursat_sym.generated"})
    assert len(config["packages"]) == len(set(config["packages"]))
    assert config["package-dir"]["goursat_sym.generated"] == "generated"
    assert (ROOT / "generated" / "__init__.py").is_file()


def test_every_folder_of_modules_is_a_package() -> None:
    """A folder of .py files without __init__.py would be a namespace package that the wheel leaves out."""
    folders = {p.parent for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts}
    missing = sorted(str(f.relative_to(ROOT)) for f in folders if not (f / "__init__.py").is_file())
    assert not missing, f"add an __init__.py (and the package to pyproject.toml) in {missing}"


def test_no_module_is_longer_than_the_limit() -> None:
    lengths = {
        str(p.relative_to(ROOT)): len(p.read_text(encoding="utf-8").splitlines())
        for p in sorted(PACKAGE.rglob("*.py"))
        if "__pycache__" not in p.parts
    }
    assert len(lengths) > 30
    long = {name: n for name, n in lengths.items() if n > REPORT_LINES}
    if long:
        print(f"modules over {REPORT_LINES} lines (one concept each?): {long}")
    offenders = {name: n for name, n in lengths.items() if n > MAX_LINES}
    assert not offenders, f"split these modules by concept (more than {MAX_LINES} lines): {offenders}"


def test_the_architecture_page_names_every_module() -> None:
    """docs/architecture.md is the map of the tree: every module's name appears on it (a new module is placed)."""
    import re

    page = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    modules = [p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py" and "__pycache__" not in p.parts]
    assert len(modules) > 30
    unnamed = sorted(str(p.relative_to(PACKAGE)) for p in modules if not re.search(rf"\b{p.stem}\b", page))
    assert not unnamed, f"name these modules in docs/architecture.md (the layer tree): {unnamed}"


def test_no_text_reaches_an_evaluator() -> None:
    """No eval, no sympify of text: sympify only with strict=True (strings refused), exec only of verified kernels."""
    import ast

    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Call):
                continue
            name = getattr(node.func, "id", getattr(node.func, "attr", ""))
            strict = any(k.arg == "strict" and getattr(k.value, "value", None) is True for k in node.keywords)
            if name == "eval" or (name in ("sympify", "S", "parse_expr") and not strict):
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {name}")
            if name == "exec" and path.relative_to(PACKAGE).as_posix() != "runtime/loader.py":
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} exec")
    assert not found, f"text could reach an evaluator: {found} (parse text with symbolic.to_expr)"


def test_import_contracts_hold() -> None:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (pip install -e '.[test]')")
    res = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]
    assert "0 broken" in res.stdout


_RUNTIME_ONLY = textwrap.dedent("""
    import sys
    import goursat_sym.runtime.compiled, goursat_sym.runtime.energy, goursat_sym.runtime.shape
    assert "sympy" not in sys.modules, "importing the runtime imported sympy"
""")

_RUNTIME_ENERGY = textwrap.dedent("""
    import math, sys
    from pathlib import Path
    import goursat_sym.generated as generated
    from goursat_sym.runtime.compiled import CompiledSurface
    from goursat_sym.runtime.energy import total_energy
    from goursat_sym.runtime.loader import import_kernel_module
    path = Path(next(iter(generated.__path__))) / "banana_circle.py"
    sha = next(line.split()[-1] for line in path.read_text().splitlines() if line.startswith("# inputs-sha256:"))
    mod = import_kernel_module(path, sha)
    s = CompiledSurface.build(mod, piece_ranges=((0.0, 0.7752), (0.7752, math.pi)), v_range=(-0.94, 0.94),
                              folds=(0.7752,), eps0=1,
                              params=dict(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0))
    print(repr(float(total_energy(s, 0.26, rtol=1e-6))))
    bad = sorted(m for m in sys.modules if m == "sympy" or m.startswith(("sympy.", "goursat_sym.symbolic",
                 "goursat_sym.codegen", "goursat_sym.model", "goursat_sym.app")))
    assert not bad, bad
""")


def test_runtime_imports_no_sympy() -> None:
    """goursat_sym/__init__.py is lazy, so importing the runtime must not pull in SymPy."""
    res = subprocess.run([sys.executable, "-c", _RUNTIME_ONLY], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]


@pytest.mark.slow
def test_runtime_computes_an_energy_without_sympy_or_the_model() -> None:
    """A process that only loads a shipped module and the runtime gets the README banana's energy."""
    want = gs.banana(
        R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1"
    ).surface.total_energy(0.26, rtol=1e-6)
    res = subprocess.run([sys.executable, "-c", _RUNTIME_ENERGY], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    got = float(res.stdout.strip().splitlines()[-1])
    assert math.isfinite(got) and got > 0
    assert abs(got - want) <= 1e-12 * abs(want)

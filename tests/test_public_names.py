"""The public names as type checkers see them: the TYPE_CHECKING imports of ``goursat_sym/__init__.py`` name
the same objects as the lazy loader's table, and the wheel ships ``py.typed``."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import goursat_sym

ROOT = Path(__file__).resolve().parent.parent
INIT = ROOT / "src" / "goursat_sym" / "__init__.py"


def _type_checking_imports() -> dict[str, str]:
    """Name -> absolute module of every import inside ``if TYPE_CHECKING:`` in the package's ``__init__``."""
    tree = ast.parse(INIT.read_text())
    blocks = [n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING"]
    assert len(blocks) == 1, f"expected one `if TYPE_CHECKING:` block at the top level of {INIT}, got {len(blocks)}"
    names: dict[str, str] = {}
    for node in blocks[0].body:
        assert isinstance(node, ast.ImportFrom) and node.level == 1, ast.unparse(node)
        base = "goursat_sym" + (f".{node.module}" if node.module else "")
        for alias in node.names:
            name = alias.asname or alias.name
            # ``from . import errors`` imports a module; ``from .x import y`` a name defined by (or re-exported from) .x
            names[name] = f"{base}.{alias.name}" if node.module is None else base
    return names


def test_type_checking_block_names_the_lazy_loaders_names():
    imports = _type_checking_imports()
    lazy = {**goursat_sym._EXPORTS, "errors": "goursat_sym.errors"}
    assert set(imports) == set(lazy), (
        f"only in TYPE_CHECKING: {sorted(set(imports) - set(lazy))}; "
        f"only in _EXPORTS: {sorted(set(lazy) - set(imports))}: add the name to both"
    )
    assert imports == lazy, "each TYPE_CHECKING import must come from the module _EXPORTS names"
    assert set(goursat_sym.__all__) == set(lazy) | {"__version__"}


def test_type_checking_imports_resolve_to_the_lazy_objects():
    for name, module in _type_checking_imports().items():
        if name == "errors":
            continue
        assert getattr(goursat_sym, name) is getattr(__import__(module, fromlist=[name]), name), name


def test_py_typed_is_package_data():
    assert (INIT.parent / "py.typed").is_file()
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "py.typed" in data.get("goursat_sym", [])

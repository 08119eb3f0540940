"""Sphinx configuration: the API reference from the numpy-style docstrings, and the Markdown pages.

Build with ``sphinx-build -n -W --keep-going -b html docs docs/_build/html`` (``.ci/run`` does):
``-n`` (nitpicky) makes every cross-reference that names no documented object a warning and ``-W``
makes warnings errors, so a docstring that names a moved or renamed function fails the build.

The API pages list their modules by name (``docs/api/*.rst``) rather than scanning the package, and
the top-level page is built from ``goursat_sym._EXPORTS``, the lazy loader's table of public names.
Importing a module for autodoc compiles nothing: Numba compiles a kernel on its first call only.
"""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from sphinx.ext.napoleon.docstring import NumpyDocstring  # noqa: E402

import goursat_sym  # noqa: E402

project = "goursat_sym"
author = "goursat_sym authors"
release = version = goursat_sym.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "myst_parser",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
exclude_patterns = ["_build", "figures", "**/__pycache__"]

# --- autodoc, autosummary, napoleon -------------------------------------------------------------------
autosummary_generate = False  # the one autosummary table (the top-level names) needs no pages of its own
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
# A package's page documents what its own modules define; a re-exported name (``goursat_sym.model.families.Family``)
# is linked to the module that defines it by ``_resolve_by_python`` below, so no object is documented twice.
autodoc_default_options = {"show-inheritance": True, "ignore-module-all": True}
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
# Parameter and attribute types are prose ("array_like, shape (n,)"), so they are rendered as text, not as
# references; the types of a Raises section are references (an exception that no longer exists fails the build).
napoleon_use_param = False
napoleon_use_keyword = False
napoleon_custom_sections = [("Attributes", "params_style")]
napoleon_preprocess_types = False  # parameter types are prose ("array_like, shape (n,)"), not targets

# --- cross-references ------------------------------------------------------------------------------------
nitpicky = True
# No inventory of NumPy, SciPy, SymPy, Numba or Python is available to the build (the machines reach package
# registries only, so intersphinx cannot download one). References to those libraries' objects, which come
# from type hints, are therefore left unresolved on purpose; every reference into goursat_sym must resolve.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|numpy\.typing|npt|scipy|sympy|sp|numba|mpmath)(\..+)?"),
    (r"py:.*", r"(collections\.abc|typing|types|pathlib|os|concurrent\.futures|io|enum|dataclasses)\..+"),
    (r"py:.*", r"(NDArray|ArrayLike|Path|Any|Callable|Iterable|Iterator|Sequence|Mapping|Hashable)"),
    (r"py:class", r"(int|float|complex|bool|str|bytes|object|tuple|list|dict|set|frozenset|type|None)"),
    # A SymPy undefined function (``RSQRT = sp.Function("_rsqrt")``) is a class with no module: "alias of None._rsqrt".
    (r"py:class", r"None\._\w+"),
]

# --- Markdown (MyST) -------------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

# --- HTML ------------------------------------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"goursat_sym {release}"

PUBLIC_PLACEHOLDER = ".. goursat-sym-public-names::"


def _public_table() -> str:
    """An autosummary table of the top-level names, each linking to where its object is documented."""
    rows, values = [], []
    for name, module in goursat_sym._EXPORTS.items():
        obj = getattr(goursat_sym, name)
        if isinstance(obj, type) or callable(obj) and hasattr(obj, "__qualname__"):
            rows.append(f"   ~{obj.__module__}.{obj.__qualname__}")
        else:  # a value (the SymPy symbols u, v, h, eps): named after the table, with the module defining it
            values.append(f"``{name}`` (:mod:`{module}`)")
    table = ".. autosummary::\n   :nosignatures:\n\n" + "\n".join(rows) + "\n"
    return table + ("\nValues: " + ", ".join(values) + ".\n" if values else "")


def _insert_public_names(app, docname: str, source: list[str]) -> None:
    if PUBLIC_PLACEHOLDER in source[0]:
        source[0] = source[0].replace(PUBLIC_PLACEHOLDER, _public_table())


def _lookup(path: str) -> object:
    """The object a dotted path names (a module, then attributes), or ``_MISSING``.

    A class's annotated field without a class attribute (a dataclass field) is found as ``_FIELD``.
    """
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for part in parts[i:]:
            owner, obj = obj, getattr(obj, part, _MISSING)
            if obj is _MISSING:
                fields = (n for c in getattr(owner, "__mro__", ()) for n in getattr(c, "__annotations__", {}))
                return _FIELD if part == parts[-1] and part in fields else _MISSING
        return obj
    return _MISSING


_MISSING, _FIELD = object(), object()


def _resolve_by_python(app, env, node, contnode):
    """Resolve a reference that names a real object documented under another path, or not at all.

    The name is looked up as Python would, in the class and then the module the reference is written in, then
    as a full dotted path: ``goursat_sym.model.families.Family`` (a re-export), or ``Piece`` in a module that
    imports it, links to the documented path that holds the same object; a real object with no page (a private
    helper, a dataclass field, the standard library) is shown as code without a link. Failing that, a name
    that ends exactly one documented object's path of the role's kind links there (a name imported for type
    checking only, a sibling module, an autosummary line read outside its module). Anything else (a stale
    name) stays unresolved, so the build fails on it.
    """
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip(".~")
    module, cls = node.get("py:module") or "", node.get("py:class") or ""
    scopes = [f"{module}.{cls}.{target}"] if module and cls else []
    scopes += [f"{module}.{target}"] if module else []
    scopes.append(target)
    domain = env.get_domain("py")
    last = target.rsplit(".", 1)[-1]
    for path in scopes:
        obj = _lookup(path)
        if obj is _MISSING:
            continue
        for name in domain.objects:
            if name.rsplit(".", 1)[-1] == last and _lookup(name) is obj:
                return domain.resolve_xref(env, node["refdoc"], app.builder, "obj", name, node, contnode)
        return contnode
    kinds = domain.objtypes_for_role(node["reftype"]) or ()
    ends = [name for name, entry in domain.objects.items() if name.endswith("." + target) and entry.objtype in kinds]
    if len(ends) == 1:
        return domain.resolve_xref(env, node["refdoc"], app.builder, "obj", ends[0], node, contnode)
    return None


_LITERAL = re.compile(r"(``.+?``|:[a-z:]+:`[^`]*`|`[^`]*`_?)")


def _escape_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Escape the bars of ``|x|`` (an absolute value or a norm in the docstrings), which reST reads as a substitution.

    Doctest lines and inline literals are left as they are; the docstrings hold no reST tables or line blocks.
    """
    for i, line in enumerate(lines):
        if "|" in line and not line.lstrip().startswith((">>>", "...")):
            parts = _LITERAL.split(line)
            lines[i] = "".join(p if k % 2 else p.replace("|", r"\|") for k, p in enumerate(parts))


def _consume_inline_attribute(self):
    """Napoleon, without reading an attribute docstring's first words up to a colon as its type."""
    lines = [self._lines.next(), *self._dedent(self._consume_to_end())]
    return "", self.__class__(lines, self._config).lines()


# An attribute's type comes from its annotation; ``#: Points per chunk: ...`` is prose, not ``type: text``.
NumpyDocstring._consume_inline_attribute = _consume_inline_attribute


MODULE_PAGES = Path(__file__).parent / "api" / "_modules"


def _package_modules() -> list[str]:
    """Every module of the package (the benchmarks live in scripts/, not here)."""
    import pkgutil

    import goursat_sym

    return [m.name for m in pkgutil.walk_packages(goursat_sym.__path__, "goursat_sym.")]


def _write_module_pages(app) -> None:
    """Write a page (``automodule``) for every module a layer page lists as ``_modules/<module>``.

    autosummary's stubs are not used: it imports a module by attribute, so a package that re-exports a
    function named like its module (``families.banana``) would get the function's page.
    """
    names = {m for page in MODULE_PAGES.parent.glob("*.rst") for m in re.findall(r"_modules/(\S+)", page.read_text())}
    missing = sorted(set(_package_modules()) - names)
    if missing:  # the API pages must match the tree: a new module is listed on its layer's page
        raise RuntimeError(f"docs/api/*.rst: modules not listed: {missing}. Add each to its layer's page.")
    MODULE_PAGES.mkdir(exist_ok=True)
    for stale in MODULE_PAGES.glob("*.rst"):
        if stale.stem not in names:
            stale.unlink()
    for name in sorted(names):
        text = f"{name}\n{'=' * len(name)}\n\n"
        text += f".. automodule:: {name}\n   :members:\n   :show-inheritance:\n"
        page = MODULE_PAGES / f"{name}.rst"
        if not page.exists() or page.read_text() != text:
            page.write_text(text)


def _factory_defaults(app, what, name, obj, options, signature, return_annotation):
    """Show a dataclass field's ``default_factory`` as ``...``: Sphinx cannot parse ``memo: dict = <factory>``."""
    if signature and "<factory>" in signature:
        signature = re.sub(r"\s*=\s*<factory>", "=...", signature)
    return signature, return_annotation


def setup(app):
    app.connect("autodoc-process-signature", _factory_defaults)
    app.connect("builder-inited", _write_module_pages)
    app.connect("source-read", _insert_public_names)
    app.connect("missing-reference", _resolve_by_python)
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)  # before napoleon (500)

"""Reading a scene: TOML text -> a validated :class:`~goursat_sym.app.scene.run.Scene`.

The parser checks the document: its tables and keys (a misspelled key gets a suggestion, an old
``nu``/``nv`` grid count names ``n_u``/``n_v``), the TOML types of the values and the options of each
output, read from the output's schema (:func:`.spec.options`: defaults, bounds and fixes are stated
there, once; ``[design]``: :mod:`.design_table`).  The values of ``[surface]`` (or of the table of a
registered family, named after it) are checked by building the model once (:mod:`.build`: an error's
``field`` names the key), which generates no kernel; h against h_max, which needs the compiled meridian, is checked by
:meth:`Scene.check` (:meth:`Scene.run` calls it first).  ``values`` (the command line's ``--set``)
give some of the family's parameters new values before the member is built (:mod:`.members`).

>>> text = ('[surface]\\nU1 = "2 + cos(u)"\\nU2 = "sin(u)"\\nV1 = "cos(v)"\\nV2 = "2*sin(v)"\\n'
...         'u_range = [0, 2]\\nv_range = [-1, 1]\\nfolds = [2.5]\\n[outputs]\\npoints = {h = 0.1}\\n')
>>> parse_scene(text)  # doctest: +NORMALIZE_WHITESPACE
Traceback (most recent call last):
...
goursat_sym.errors.SceneError: scene <scene>: surface.folds: expected positions strictly inside u_range=(0.0, 2.0),
got 2.5. Move the fold inside the range or drop it.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, NamedTuple, overload

from ...errors import SceneError
from ...model.families.family import Family
from ...model.families.registry import family_of, registered
from . import build, design_table, members
from .run import Scene
from .spec import (
    MAX_GRID,
    OUTPUT_KINDS,
    HValue,
    MemberSpec,
    Option,
    OptionField,
    Output,
    PieceSpec,
    SurfaceSpec,
    options,
)
from .toml_text import read_toml

__all__ = ["parse_scene", "load_scene", "MAX_GRID"]

_MISSING = object()


class _Host(NamedTuple):
    """What the outputs of a scene read of its built model: its table, v_range, whether its family closes it."""

    table: str
    v_range: tuple[float, float]
    closed: bool


_KINDS = (
    (bool, "a boolean"),
    (int, "an integer"),
    (float, "a float"),
    (str, "a string"),
    (list, "an array"),
    (dict, "a table"),
)


def _got(value: Any) -> str:
    if value is _MISSING:
        return "nothing (the key is missing)"
    text = repr(value)
    text = text if len(text) <= 80 else text[:77] + "..."
    return f"{text} ({next((k for t, k in _KINDS if isinstance(value, t)), type(value).__name__)})"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class _Parser:
    """Validating reader of one scene document; every error names its dotted key."""

    def __init__(self, where: str, source: str | None) -> None:
        self.where = where
        self.source = source

    def error(self, key: str, expected: str, got: Any, fix: str, raw: bool = False) -> SceneError:
        return build.scene_error(
            self.where, self.source, key, f"expected {expected}, got {got if raw else _got(got)}. Fix: {fix}"
        )

    def keys(self, table: dict, prefix: str, allowed: tuple[str, ...]) -> None:
        for k in table:
            if k in allowed:
                continue
            key = f"{prefix}.{k}" if prefix else k
            close = difflib.get_close_matches(str(k), allowed, n=1)
            fix = f"did you mean {close[0]!r}?" if close else f"remove it (allowed: {', '.join(allowed)})."
            raise self.error(key, f"one of the keys {list(allowed)}", k, fix)

    @overload
    def table(self, parent: dict, prefix: str, key: str, required: Literal[True] = True) -> dict: ...

    @overload
    def table(self, parent: dict, prefix: str, key: str, required: bool) -> dict | None: ...

    def table(self, parent: dict, prefix: str, key: str, required: bool = True) -> dict | None:
        full = f"{prefix}.{key}" if prefix else key
        value = parent.get(key, _MISSING)
        if value is _MISSING:
            if required:
                raise self.error(full, "a table", value, f"add the [{full}] table.")
            return None
        if not isinstance(value, dict):
            raise self.error(full, "a table", value, f"write [{full}] with keys below it, or {key} = {{...}}.")
        return value

    def real(self, value: Any, key: str, fix: str = "") -> float:
        """A TOML number (its value is the model's to check)."""
        if not _is_number(value):
            raise self.error(key, "a number", value, fix or f"write {key.rsplit('.', 1)[-1]} = <number>.")
        return float(value)

    def number(
        self,
        table: dict,
        prefix: str,
        key: str,
        default: Any = _MISSING,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        fix: str = "",
    ) -> float:
        value = table.get(key, _MISSING)
        if value is _MISSING and default is not _MISSING:
            return default
        return self.as_number(value, f"{prefix}.{key}", lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, fix=fix)

    def as_number(
        self,
        value: Any,
        key: str,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        fix: str = "",
    ) -> float:
        return self.checked(value, key, Option("number", lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, fix=fix))

    def checked(self, value: Any, key: str, o: Option) -> float:
        """A TOML number that ``o`` admits (finite, within its bounds)."""
        expected = f"a finite number{o.bounds()}"
        if not _is_number(value):
            raise self.error(key, expected, value, o.fix or f"write {key.rsplit('.', 1)[-1]} = <number>.")
        if not o.admits(float(value)):
            raise self.error(key, expected, value, o.fix or "give a value in that range.")
        return float(value)

    def integer(
        self, table: dict, prefix: str, key: str, default: int, lo: int = 2, hi: int = MAX_GRID, fix: str = ""
    ) -> int:
        value = table.get(key, _MISSING)
        if value is _MISSING:
            return default
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.error(
                f"{prefix}.{key}", f"an integer in [{lo}, {hi}]", value, fix or f"write {key} = {default}, say."
            )
        return int(value)

    def choice(self, table: dict, prefix: str, key: str, choices: tuple[str, ...], default: str) -> str:
        value = table.get(key, default)
        if not isinstance(value, str) or value not in choices:
            close = difflib.get_close_matches(str(value), choices, n=1) if isinstance(value, str) else []
            fix = f"did you mean {close[0]!r}?" if close else f"write {key} = {choices[0]!r}."
            raise self.error(f"{prefix}.{key}", f"one of {list(choices)}", value, fix)
        return value

    def pair(self, value: Any, key: str) -> tuple[float, float]:
        """An array of two numbers (that a < b, finite, is the model's to check)."""
        if not (isinstance(value, list) and len(value) == 2 and all(map(_is_number, value))):
            raise self.error(key, "an array of two numbers [a, b]", value, f"write {key.rsplit('.', 1)[-1]} = [0, 1].")
        return (float(value[0]), float(value[1]))

    def expression(self, value: Any, key: str, var: str) -> str:
        """The text of an expression (parsed and checked by the model)."""
        if value is _MISSING:
            example = "2 + cos(u)" if var == "u" else "cos(v)"
            raise self.error(
                key, f"an expression of {var} (a string)", value, f'add {key.rsplit(".", 1)[-1]} = "{example}".'
            )
        if not (_is_number(value) or isinstance(value, str)):
            raise self.error(
                key,
                f'an expression of {var} (a string such as "cos({var})", or a number)',
                value,
                "quote the expression.",
            )
        return value if isinstance(value, str) else repr(value)

    def h_values(self, table: dict, prefix: str) -> tuple[HValue, ...]:
        key = f"{prefix}.h"
        value = table.get("h", _MISSING)
        if value is _MISSING:
            raise self.error(
                key, 'a number, a list of numbers or strings such as "0.99*h_max"', value, "add h = [0.0, 0.1]."
            )
        items = value if isinstance(value, list) else [value]
        if not items:
            raise self.error(key, "at least one h value", value, "add h = [0.1], say.")
        out = []
        for i, x in enumerate(items):
            k = f"{key}[{i}]" if isinstance(value, list) else key
            if not isinstance(x, str):
                out.append(HValue(self.as_number(x, k, lo=0.0, fix="h >= 0: give a non-negative deformation.")))
                continue
            hv = HValue.parse(x)
            if hv is None:
                raise self.error(k, 'a number, "h_max" or "<fraction>*h_max"', x, 'write e.g. "0.99*h_max".')
            if not 0.0 <= hv.value <= 1.0:
                raise self.error(k, "a fraction of h_max in [0, 1]", x, "0 <= h <= h_max: use a fraction <= 1.")
            out.append(hv)
        return tuple(out)

    # ------------------------------------------------------------ the model
    def surface(self, t: dict) -> tuple[SurfaceSpec, tuple[str, ...]]:
        """The spec and the scene keys of its pieces."""
        self.keys(t, "surface", ("U1", "U2", "U3", "V1", "V2", "u_range", "v_range", "folds", "params", "pieces"))
        ptab = self.table(t, "surface", "params", required=False) or {}
        params = tuple((n, self.real(ptab[n], f"surface.params.{n}")) for n in sorted(ptab))
        if "pieces" in t:
            both = [k for k in ("U1", "U2", "U3", "u_range") if k in t]
            if both:
                raise self.error(
                    f"surface.{both[0]}",
                    "either [[surface.pieces]] or U1, U2, U3, u_range",
                    f"both ({', '.join(both)} and pieces)",
                    "keep only one of them.",
                    raw=True,
                )
            raw = t["pieces"]
            if not isinstance(raw, list) or not raw or not all(isinstance(p, dict) for p in raw):
                raise self.error(
                    "surface.pieces",
                    "a non-empty array of tables [[surface.pieces]]",
                    raw,
                    "write one [[surface.pieces]] table per piece with U1, U2, U3, u_range.",
                )
            keys = tuple(f"surface.pieces[{k}]" for k in range(len(raw)))
            for p, pre in zip(raw, keys):
                self.keys(p, pre, ("U1", "U2", "U3", "u_range"))
            pieces = tuple(self.piece(p, pre) for p, pre in zip(raw, keys))
        else:
            keys, pieces = ("surface",), (self.piece(t, "surface"),)
        V1 = self.expression(t.get("V1", _MISSING), "surface.V1", "v")
        V2 = self.expression(t.get("V2", _MISSING), "surface.V2", "v")
        v_range = self.pair(t.get("v_range", _MISSING), "surface.v_range")
        raw = t.get("folds", [])
        folds: tuple[float, ...] | str = (
            raw
            if isinstance(raw, str)
            else tuple(  # a string: "tangent", for the model
                self.real(x, f"surface.folds[{i}]", 'write folds = [1.0] (positions inside u_range), or "tangent".')
                for i, x in enumerate(raw if isinstance(raw, list) else [raw])
            )
        )
        return SurfaceSpec(pieces, V1, V2, v_range, folds, params), keys

    def piece(self, t: dict, pre: str) -> PieceSpec:
        return PieceSpec(
            self.expression(t.get("U1", _MISSING), f"{pre}.U1", "u"),
            self.expression(t.get("U2", _MISSING), f"{pre}.U2", "u"),
            self.expression(t.get("U3", 0), f"{pre}.U3", "u"),
            self.pair(t.get("u_range", _MISSING), f"{pre}.u_range"),
        )

    def member(self, t: dict, family: Family, table: str) -> dict[str, Any]:
        """The values of a family member's ``[table]``: every shape parameter (differentiable) given, the others
        (a choice such as a fold) defaulted; a parameter with named values takes one of them (or a number)."""
        self.keys(t, table, family.parameter_names)
        out: dict[str, Any] = {}
        for p in family.parameters:
            key, value = f"{table}.{p.name}", t.get(p.name, _MISSING)
            if value is _MISSING and not p.differentiable:
                out[p.name] = p.default
            elif p.choices and (isinstance(value, str) or not p.numeric):
                out[p.name] = self.choice(t, table, p.name, p.choices, str(p.default))
            elif p.choices:
                out[p.name] = self.real(value, key, f"write one of {', '.join(map(repr, p.choices))} or a number.")
            else:
                out[p.name] = self.real(
                    value,
                    key,
                    f"write {p.name} = {p.default!r} (the family's default)."
                    if p.default is not None
                    else f"write {p.name} = <number>.",
                )
        return out

    # ------------------------------------------------------------ outputs
    def outputs(self, t: dict, host: _Host) -> tuple[Output, ...]:
        if not t:
            raise self.error(
                "outputs",
                f"at least one output among {list(OUTPUT_KINDS)}",
                "an empty table",
                "add e.g. points = {h = [0.0, 0.1]}.",
                raw=True,
            )
        self.keys(t, "outputs", tuple(OUTPUT_KINDS))
        return tuple(self.output(OUTPUT_KINDS[kind], value, f"outputs.{kind}", host) for kind, value in t.items())

    def output(self, cls: type[Output], value: Any, pre: str, host: _Host) -> Output:
        """An output from its TOML value, read against its schema (:func:`.spec.options`), built by keyword."""
        opts = options(cls)
        if len(opts) == 1 and opts[0].option.kind == "names":  # figures = ["fig3"]: an array, not a table
            return cls(**{opts[0].name: self.names(value, pre, opts[0].option)})
        if not isinstance(value, dict):
            raise self.error(pre, "a table", value, f"write {cls.kind} = {{h = [0.1]}}.")
        self.keys(value, pre, tuple(o.name for o in opts))
        for a, b in cls.exclusive:
            if a in value and b in value:
                raise self.error(f"{pre}.{a}", f"either {a} or {b}", "both", "keep only one of them.", raw=True)
        out = cls(**{o.name: self.option(value, pre, o, host) for o in opts if o.required or o.name in value})
        conflict = out.conflict(host.table, host.closed)
        if conflict is not None:
            raise self.error(f"{pre}.{conflict.key}", conflict.expected, conflict.got, conflict.fix, raw=True)
        return out

    def option(self, t: dict, pre: str, o: OptionField, host: _Host) -> Any:
        """One option's value, checked against its :class:`~.spec.Option`."""
        opt, name = o.option, o.name
        fix = opt.fix.format(name=name, default=o.default)
        if opt.kind == "h":
            return self.h_values(t, pre)
        if opt.kind == "count":
            return self.integer(t, pre, name, o.default, lo=int(opt.lo or 0), hi=int(opt.hi or MAX_GRID), fix=fix)
        if opt.kind in ("number", "poisson"):
            return self.checked(t[name], f"{pre}.{name}", opt)
        if opt.kind == "flag":
            if not isinstance(t[name], bool):
                raise self.error(
                    f"{pre}.{name}", "a boolean (true or false)", t[name], f"write {name} = true or false."
                )
            return t[name]
        if opt.kind == "choice":
            return self.choice(t, pre, name, opt.choices, o.default)
        if opt.kind == "v":
            raw = t[name] if isinstance(t[name], list) else [t[name]]
            if not raw:
                raise self.error(f"{pre}.{name}", f"at least one {name} value", t[name], f"write {name} = [0.0].")
            a, b = host.v_range
            return tuple(
                self.checked(x, f"{pre}.{name}[{i}]", Option("number", lo=a, hi=b, fix=fix)) for i, x in enumerate(raw)
            )
        raise ValueError(f"scene option {pre}.{name}: unknown kind {opt.kind!r}")  # a schema mistake, not input

    def names(self, value: Any, pre: str, opt: Option) -> tuple[str, ...]:
        names = list(opt.choices)
        if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
            raise self.error(pre, f"a non-empty array of names among {names}", value, opt.fix)
        for i, x in enumerate(value):
            if x not in names:
                close = difflib.get_close_matches(x, names, n=1)
                raise self.error(
                    f"{pre}[{i}]",
                    f"one of {names}",
                    x,
                    f"did you mean {close[0]!r}?" if close else 'write e.g. "fig3".',
                )
        return tuple(value)

    # ------------------------------------------------------------ the document
    def scene(self, doc: dict, default_name: str, values: Mapping[str, Any] | None = None) -> Scene:
        names = registered()  # a registered family's table: a member of it
        tables = [k for k in ("surface", *names) if k in doc]
        self.keys(doc, "", ("scene", "surface", *names, "outputs", "design", *members.FAMILY_TABLES))
        meta = self.table(doc, "", "scene", required=False) or {}
        self.keys(meta, "scene", ("name", "description"))
        name = meta.get("name", default_name)
        if not isinstance(name, str) or not name:
            raise self.error("scene.name", "a non-empty string", name, 'write name = "my_scene".')
        description = meta.get("description", "")
        if not isinstance(description, str):
            raise self.error("scene.description", "a string", description, "quote the description.")
        if len(tables) > 1:
            raise self.error(tables[1], f"one of [{'], ['.join(tables)}]", "both", "keep only one of them.", raw=True)
        if not tables:
            raise self.error(
                "surface",
                f"a [surface] table (a user surface) or a registered family's table {['[' + n + ']' for n in names]}",
                _MISSING,
                f"add [surface] with U1, U2, V1, V2, u_range, v_range, or a family's table such as [{names[0]}].",
            )
        spec: SurfaceSpec | MemberSpec
        if tables[0] != "surface":
            table = tables[0]
            family = build.table_family(table)
            spec = MemberSpec(table, tuple(self.member(self.table(doc, "", table), family, table).items()))
            spec = members.with_values(spec, values or {}, self.where, self.source)
            built = build.family_member(spec, family, self.where, self.source)  # the model checks the values, once
        else:
            given, keys = self.surface(self.table(doc, "", "surface"))
            spec = members.with_values(given, values or {}, self.where, self.source)
            built = build.user_surface(spec, None, self.where, self.source, keys)  # every check, once, no kernel
            family = build.with_defaults(family_of(built), given.values)  # its params; defaults: the file's values
        design = (
            design_table.parse_design(self, doc["design"], spec, self.where, self.source, built)
            if "design" in doc
            else None
        )
        held = tuple(
            members.FamilyTable(k, self.table(doc, "", k), family, spec.values, self.where, self.source)
            for k in members.FAMILY_TABLES
            if k in doc
        )
        outputs: tuple[Output, ...] = ()
        if "outputs" in doc or (design is None and not held):
            host = _Host(spec.table, family.surface(built).v_range, family.closed_by_mirror(built))
            outputs = self.outputs(self.table(doc, "", "outputs"), host)
        return Scene(name, spec, outputs, description, self.source, design, built, family, held)


def parse_scene(
    text: str, name: str = "scene", source: str | None = None, values: Mapping[str, Any] | None = None
) -> Scene:
    """A validated :class:`Scene` from TOML text (``name`` is used when [scene] gives none).

    ``values`` set some parameters of the scene's family (a ``[surface]``'s params, the parameters
    of a family's table) before its member is built.  Every problem raises
    :class:`~goursat_sym.errors.SceneError` naming the key; no kernel is generated (h against h_max:
    :meth:`Scene.check`).
    """
    where = source or f"<{name}>"
    return _Parser(where, source).scene(read_toml(text, where, source), name, values)


def load_scene(path: str | Path, values: Mapping[str, Any] | None = None) -> Scene:
    """Read and validate a scene file (``values``: as :func:`parse_scene`); every problem raises
    :class:`~goursat_sym.errors.SceneError` naming the key."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(
            f"scene {p}: expected a readable UTF-8 TOML file, got {exc.__class__.__name__}: {exc}. "
            "Fix: check the path, or use a built-in scene (goursat_sym.app.scene.list_builtin_scenes()).",
            key=None,
            path=str(p),
        ) from None
    return parse_scene(text, name=p.stem, source=str(p), values=values)

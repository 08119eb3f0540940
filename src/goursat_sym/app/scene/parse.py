"""Reading a scene: TOML text -> a validated :class:`~goursat_sym.app.scene.run.Scene`.

The parser checks the document: its tables and keys (a misspelled key gets a suggestion, an old
``nu``/``nv`` grid count names ``n_u``/``n_v``), the TOML types of the values and the options of each
output (``[design]``: :mod:`.design_table`).  The values of ``[surface]`` and ``[banana]`` are checked by
building the model (:mod:`.build`), which generates no kernel; h against h_max, which needs the
compiled meridian, is checked by :meth:`Scene.check` (:meth:`Scene.run` calls it first).

>>> sc = parse_scene('[banana]\\nR1 = 1.0\\nalpha1 = 0.7752\\nalpha2 = 0.8\\nb = 1.0\\nc = 10.0\\nd = 10.0\\n'
...                  'v0 = 0.94\\n[outputs]\\npoints = {h = 0.1}\\n')
Traceback (most recent call last):
...
goursat_sym.errors.SceneError: scene <scene>: banana.alpha2: banana alpha1, alpha2: expected 0 < alpha2 <= alpha1 < pi/2, got alpha1=0.7752, alpha2=0.8. Choose the angles in that range.
"""

from __future__ import annotations

import difflib
import math
import re
from pathlib import Path
from typing import Any

from ...constants import BANANA_DEFAULTS, FOLD_KINDS, MESH_FIELD_FORMATS, MESH_FORMATS, POISSON, SIGMA
from ...errors import SceneError
from ...model.renamed import RENAMED
from ..figures import FIGURES
from . import build, design_table
from .run import Scene
from .spec import (
    OUTPUT_KINDS,
    BananaSpec,
    CurvatureOutput,
    EnergyOutput,
    FiguresOutput,
    FoldAnglesOutput,
    HValue,
    MeshOutput,
    Output,
    PieceSpec,
    PointsOutput,
    SurfaceSpec,
    ViewOutput,
)
from .toml_text import read_toml

__all__ = ["parse_scene", "load_scene", "MAX_GRID"]

#: Largest grid count a scene may ask for along u or v.
MAX_GRID = 10_000
_MISSING = object()
_H_RE = re.compile(r"^\s*(?:([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*\*\s*)?h_max\s*$")
_KINDS = ((bool, "a boolean"), (int, "an integer"), (float, "a float"), (str, "a string"), (list, "an array"),
          (dict, "a table"))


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
        return build.scene_error(self.where, self.source, key,
                                 f"expected {expected}, got {got if raw else _got(got)}. Fix: {fix}")

    def keys(self, table: dict, prefix: str, allowed: tuple[str, ...]) -> None:
        for k in table:
            if k in allowed:
                continue
            key = f"{prefix}.{k}" if prefix else k
            new = RENAMED.get(k)
            if new in allowed:  # a grid count under its old name (nu is Poisson's ratio)
                raise self.error(key, f"{new} = <grid points> (renamed {new} in 0.2: nu is Poisson's ratio everywhere, "
                                 "n_u and n_v count grid points)", f"{k} = {table[k]!r}", f"write {new} = {table[k]!r}.",
                                 raw=True)
            close = difflib.get_close_matches(str(k), allowed, n=1)
            fix = f"did you mean {close[0]!r}?" if close else f"remove it (allowed: {', '.join(allowed)})."
            raise self.error(key, f"one of the keys {list(allowed)}", k, fix)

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

    def number(self, table: dict, prefix: str, key: str, default: Any = _MISSING, *, lo: float | None = None,
               hi: float | None = None, lo_open: bool = False, hi_open: bool = False, fix: str = "") -> float:
        value = table.get(key, _MISSING)
        if value is _MISSING and default is not _MISSING:
            return default
        return self.as_number(value, f"{prefix}.{key}", lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, fix=fix)

    def as_number(self, value: Any, key: str, *, lo: float | None = None, hi: float | None = None,
                  lo_open: bool = False, hi_open: bool = False, fix: str = "") -> float:
        bounds = ""
        if lo is not None or hi is not None:
            left = "-inf" if lo is None else repr(lo)
            right = "inf" if hi is None else repr(hi)
            bounds = f" in {'(' if lo_open or lo is None else '['}{left}, {right}{')' if hi_open or hi is None else ']'}"
        expected = f"a finite number{bounds}"
        if not _is_number(value):
            raise self.error(key, expected, value, fix or f"write {key.rsplit('.', 1)[-1]} = <number>.")
        x = float(value)
        ok = math.isfinite(x) and (lo is None or (x > lo if lo_open else x >= lo))
        if not (ok and (hi is None or (x < hi if hi_open else x <= hi))):
            raise self.error(key, expected, value, fix or "give a value in that range.")
        return x

    def integer(self, table: dict, prefix: str, key: str, default: int, lo: int = 2, hi: int = MAX_GRID) -> int:
        value = table.get(key, _MISSING)
        if value is _MISSING:
            return default
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.error(f"{prefix}.{key}", f"an integer in [{lo}, {hi}]", value, f"write {key} = {default}, say.")
        return int(value)

    def boolean(self, table: dict, prefix: str, key: str, default: bool) -> bool:
        value = table.get(key, default)
        if not isinstance(value, bool):
            raise self.error(f"{prefix}.{key}", "a boolean (true or false)", value, f"write {key} = true or false.")
        return value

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
            raise self.error(key, f"an expression of {var} (a string)", value,
                             f"add {key.rsplit('.', 1)[-1]} = \"{example}\".")
        if not (_is_number(value) or isinstance(value, str)):
            raise self.error(key, f"an expression of {var} (a string such as \"cos({var})\", or a number)", value,
                             "quote the expression.")
        return value if isinstance(value, str) else repr(value)

    def h_values(self, table: dict, prefix: str) -> tuple[HValue, ...]:
        key = f"{prefix}.h"
        value = table.get("h", _MISSING)
        if value is _MISSING:
            raise self.error(key, "a number, a list of numbers or strings such as \"0.99*h_max\"", value,
                             "add h = [0.0, 0.1].")
        items = value if isinstance(value, list) else [value]
        if not items:
            raise self.error(key, "at least one h value", value, "add h = [0.1], say.")
        out = []
        for i, x in enumerate(items):
            k = f"{key}[{i}]" if isinstance(value, list) else key
            if not isinstance(x, str):
                out.append(HValue(self.as_number(x, k, lo=0.0, fix="h >= 0: give a non-negative deformation.")))
                continue
            m = _H_RE.match(x)
            if not m:
                raise self.error(k, "a number, \"h_max\" or \"<fraction>*h_max\"", x, "write e.g. \"0.99*h_max\".")
            frac = float(m.group(1)) if m.group(1) else 1.0
            if not 0.0 <= frac <= 1.0:
                raise self.error(k, "a fraction of h_max in [0, 1]", x, "0 <= h <= h_max: use a fraction <= 1.")
            out.append(HValue(frac, True))
        return tuple(out)

    def surface(self, t: dict) -> tuple[SurfaceSpec, tuple[str, ...]]:
        """The spec and the scene keys of its pieces."""
        self.keys(t, "surface", ("U1", "U2", "U3", "V1", "V2", "u_range", "v_range", "folds", "params", "pieces"))
        ptab = self.table(t, "surface", "params", required=False) or {}
        params = tuple((n, self.real(ptab[n], f"surface.params.{n}")) for n in sorted(ptab))
        if "pieces" in t:
            both = [k for k in ("U1", "U2", "U3", "u_range") if k in t]
            if both:
                raise self.error(f"surface.{both[0]}", "either [[surface.pieces]] or U1, U2, U3, u_range",
                                 f"both ({', '.join(both)} and pieces)", "keep only one of them.", raw=True)
            raw = t["pieces"]
            if not isinstance(raw, list) or not raw or not all(isinstance(p, dict) for p in raw):
                raise self.error("surface.pieces", "a non-empty array of tables [[surface.pieces]]", raw,
                                 "write one [[surface.pieces]] table per piece with U1, U2, U3, u_range.")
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
        folds: tuple[float, ...] | str = raw if isinstance(raw, str) else tuple(  # a string: "tangent", for the model
            self.real(x, f"surface.folds[{i}]", "write folds = [1.0] (positions inside u_range), or \"tangent\".")
            for i, x in enumerate(raw if isinstance(raw, list) else [raw]))
        return SurfaceSpec(pieces, V1, V2, v_range, folds, params), keys

    def piece(self, t: dict, pre: str) -> PieceSpec:
        return PieceSpec(self.expression(t.get("U1", _MISSING), f"{pre}.U1", "u"),
                         self.expression(t.get("U2", _MISSING), f"{pre}.U2", "u"),
                         self.expression(t.get("U3", 0), f"{pre}.U3", "u"),
                         self.pair(t.get("u_range", _MISSING), f"{pre}.u_range"))

    def banana(self, t: dict) -> BananaSpec:
        keys = build.BANANA_KEYS
        self.keys(t, "banana", (*keys, "fold"))
        vals = {k: self.real(t.get(k, _MISSING), f"banana.{k}", f"write {k} = {BANANA_DEFAULTS[k]!r} (Fig. 3).")
                for k in keys}
        fold = t.get("fold", BANANA_DEFAULTS["fold"])
        if not isinstance(fold, str):
            fold = self.real(fold, "banana.fold", f"write one of {', '.join(map(repr, FOLD_KINDS))} or a u position.")
        return BananaSpec(**vals, fold=fold)

    def outputs(self, t: dict, spec: SurfaceSpec | BananaSpec) -> tuple[Output, ...]:
        if not t:
            raise self.error("outputs", f"at least one output among {list(OUTPUT_KINDS)}", "an empty table",
                             "add e.g. points = {h = [0.0, 0.1]}.", raw=True)
        self.keys(t, "outputs", tuple(OUTPUT_KINDS))
        out: list[Output] = []
        for kind, value in t.items():
            pre = f"outputs.{kind}"
            if kind == "figures":
                out.append(self.figures(value, pre))
            elif not isinstance(value, dict):
                raise self.error(pre, "a table", value, f"write {kind} = {{h = [0.1]}}.")
            else:
                out.append(self.output(kind, value, pre, spec))
        return tuple(out)

    def figures(self, value: Any, pre: str) -> FiguresOutput:
        names = list(FIGURES)
        if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
            raise self.error(pre, f"a non-empty array of names among {names}", value, "write figures = [\"fig3\"].")
        for i, x in enumerate(value):
            if x not in names:
                close = difflib.get_close_matches(x, names, n=1)
                raise self.error(f"{pre}[{i}]", f"one of {names}", x,
                                 f"did you mean {close[0]!r}?" if close else "write e.g. \"fig3\".")
        return FiguresOutput(tuple(value))

    def output(self, kind: str, t: dict, pre: str, spec: SurfaceSpec | BananaSpec) -> Output:
        if kind == "points":
            self.keys(t, pre, ("h", "n_u", "n_v", "v"))
            vs = None
            if "v" in t:
                if "n_v" in t:
                    raise self.error(f"{pre}.v", "either v = [...] or n_v", "both", "keep only one of them.", raw=True)
                raw = t["v"] if isinstance(t["v"], list) else [t["v"]]
                if not raw:
                    raise self.error(f"{pre}.v", "at least one v value", t["v"], "write v = [0.0].")
                a, b = spec.v_range
                vs = tuple(self.as_number(x, f"{pre}.v[{i}]", lo=a, hi=b, fix="give v inside v_range.")
                           for i, x in enumerate(raw))
            return PointsOutput(self.h_values(t, pre), self.integer(t, pre, "n_u", 32),
                                self.integer(t, pre, "n_v", 32, lo=1), vs)
        if kind == "curvature":
            self.keys(t, pre, ("h", "n_u", "n_v"))
            return CurvatureOutput(self.h_values(t, pre), self.integer(t, pre, "n_u", 32),
                                   self.integer(t, pre, "n_v", 32))
        if kind == "energy":
            self.keys(t, pre, ("h", "rtol", "nu", "sigma", "B", "model"))
            return EnergyOutput(
                self.h_values(t, pre),
                rtol=self.number(t, pre, "rtol", 1e-8, lo=1e-14, hi=1e-1, fix="write rtol = 1e-8, say."),
                nu=self.number(t, pre, "nu", POISSON, lo=-1.0, hi=0.5, lo_open=True,
                               fix=f"nu is Poisson's ratio here, in (-1, 0.5]: write nu = {POISSON}."),
                sigma=self.number(t, pre, "sigma", SIGMA, lo=0.0, lo_open=True,
                                  fix=f"sigma > 0: write sigma = {SIGMA:.5g}, say."),
                B=self.number(t, pre, "B", 1.0, lo=0.0, lo_open=True, fix="B > 0: write B = 1.0."),
                model=self.choice(t, pre, "model", ("paper", "koiter"), "paper"),
            )
        if kind == "fold_angles":
            self.keys(t, pre, ("h", "n_v"))
            return FoldAnglesOutput(self.h_values(t, pre), self.integer(t, pre, "n_v", 32, lo=1))
        if kind == "view":
            return self.view(t, pre)
        return self.mesh(t, pre, spec)

    def mesh(self, t: dict, pre: str, spec: SurfaceSpec | BananaSpec) -> MeshOutput:
        if "poisson" in t:
            raise self.error(f"{pre}.poisson", "nu = <Poisson's ratio> (renamed nu in 0.2: nu is Poisson's ratio "
                             "everywhere)", f"poisson = {t['poisson']!r}", f"write nu = {t['poisson']!r}.", raw=True)
        self.keys(t, pre, ("h", "n_u", "n_v", "format", "mirror", "caps", "fields", "nu"))
        o = MeshOutput(self.h_values(t, pre), self.integer(t, pre, "n_u", 64), self.integer(t, pre, "n_v", 64),
                       self.choice(t, pre, "format", MESH_FORMATS, "vtu"), self.boolean(t, pre, "mirror", False),
                       self.boolean(t, pre, "caps", False), self.boolean(t, pre, "fields", False),
                       self.poisson_ratio(t, pre))
        if o.fields and o.format not in MESH_FIELD_FORMATS:
            raise self.error(f"{pre}.fields", f"fields = true only with format in {list(MESH_FIELD_FORMATS)}",
                             f"format = {o.format!r}", "use format = \"vtu\", or drop fields.", raw=True)
        if o.caps and not o.mirror:
            raise self.error(f"{pre}.caps", "caps = true only with mirror = true", "mirror = false",
                             "add mirror = true (the caps close the mirrored shell).", raw=True)
        if o.caps and not isinstance(spec, BananaSpec):
            raise self.error(f"{pre}.caps", "caps = true only for a [banana] scene", "a [surface] scene",
                             "drop caps.", raw=True)
        return o

    def poisson_ratio(self, t: dict, pre: str) -> float:
        """``nu`` (Poisson's ratio) of a mesh or view output; an integer > 0.5 was meant as a grid count."""
        raw = t.get("nu", POISSON)
        if isinstance(raw, int) and not isinstance(raw, bool) and raw > 0.5:
            raise self.error(f"{pre}.nu", "Poisson's ratio in (-1, 0.5] (the grid count was renamed n_u in 0.2)",
                             f"nu = {raw!r}", f"write n_u = {raw!r} for the grid, nu = {POISSON} for the material.",
                             raw=True)
        return self.number(t, pre, "nu", POISSON, lo=-1.0, hi=0.5, lo_open=True,
                           fix=f"nu is Poisson's ratio here, in (-1, 0.5]: write nu = {POISSON}.")

    def view(self, t: dict, pre: str) -> ViewOutput:
        self.keys(t, pre, ("h", "field", "n_u", "n_v", "mirror", "nu", "energy"))
        mirror = self.boolean(t, pre, "mirror", False) if "mirror" in t else None
        return ViewOutput(self.h_values(t, pre) if "h" in t else (),
                          self.choice(t, pre, "field", ("K", "H", "k1", "k2", "bending_density"), "H"),
                          self.integer(t, pre, "n_u", 64), self.integer(t, pre, "n_v", 64), mirror,
                          self.poisson_ratio(t, pre), self.boolean(t, pre, "energy", True))

    def scene(self, doc: dict, default_name: str) -> Scene:
        self.keys(doc, "", ("scene", "surface", "banana", "outputs", "design"))
        meta = self.table(doc, "", "scene", required=False) or {}
        self.keys(meta, "scene", ("name", "description"))
        name = meta.get("name", default_name)
        if not isinstance(name, str) or not name:
            raise self.error("scene.name", "a non-empty string", name, "write name = \"my_scene\".")
        description = meta.get("description", "")
        if not isinstance(description, str):
            raise self.error("scene.description", "a string", description, "quote the description.")
        if "surface" in doc and "banana" in doc:
            raise self.error("banana", "either [surface] or [banana]", "both", "keep only one of them.", raw=True)
        spec: SurfaceSpec | BananaSpec
        built = None
        if "banana" in doc:
            spec = self.banana(self.table(doc, "", "banana"))
            spec.build(self.where, self.source)  # the model checks the values (the shell is kept for the scene)
        elif "surface" in doc:
            spec, keys = self.surface(self.table(doc, "", "surface"))
            built = build.user_surface(spec, None, self.where, self.source, keys)  # every check, no kernel
        else:
            raise self.error("surface", "a [surface] table (a user surface) or a [banana] table", _MISSING,
                             "add [surface] with U1, U2, V1, V2, u_range, v_range, or [banana].")
        design = (design_table.parse_design(self, doc["design"], spec, self.where, self.source, built)
                  if "design" in doc else None)
        outputs = self.outputs(self.table(doc, "", "outputs"), spec) if "outputs" in doc or design is None else ()
        return Scene(name, spec, outputs, description, self.source, design, built)


def parse_scene(text: str, name: str = "scene", source: str | None = None) -> Scene:
    """A validated :class:`Scene` from TOML text (``name`` is used when [scene] gives none).

    Every problem raises :class:`~goursat_sym.errors.SceneError` naming the key; no kernel
    is generated (h against h_max: :meth:`Scene.check`).
    """
    where = source or f"<{name}>"
    return _Parser(where, source).scene(read_toml(text, where, source), name)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; every problem raises :class:`~goursat_sym.errors.SceneError` naming the key."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"scene {p}: expected a readable UTF-8 TOML file, got {exc.__class__.__name__}: {exc}. "
                         "Fix: check the path, or use a built-in scene (goursat_sym.app.scene.list_builtin_scenes()).",
                         key=None, path=str(p)) from None
    return parse_scene(text, name=p.stem, source=str(p))

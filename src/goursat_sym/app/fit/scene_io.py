"""A scene as the start of a fit, and the fitted scene written back as TOML.

The family of a scene is the family of its ``[surface]`` (the surface's ``params``) or of the table named like
a registered family (:func:`~goursat_sym.model.families.registered`), whose keys that are the family's
parameters are the start values.  The fitted scene is the same document with the fitted values written into
that table, a ``[scene]`` naming the fit, ``[outputs]`` replaced by a mesh and points at the fitted h, no
``[design]``, and the fit's table as comments at the top.  Kept small and self-contained: a TOML writer for
the values a scene holds (strings, numbers, booleans, arrays, tables, arrays of tables).

>>> print(toml_text({"scene": {"name": "s"}, "surface": {"params": {"c": 0.5}, "u_range": [0.0, 1.5]}}))
[scene]
name = "s"
<BLANKLINE>
[surface]
params = {c = 0.5}
u_range = [0.0, 1.5]
<BLANKLINE>
"""

from __future__ import annotations

import json
import math
from importlib.resources import files
from pathlib import Path
from typing import Any

from ...errors import SceneError
from ...model.families import Family, registered
from ..scene import Scene
from ..scene.toml_text import read_toml
from .result import FitResult

__all__ = ["scene_document", "scene_family", "fitted_scene", "toml_text"]


def scene_document(scene: Scene) -> dict[str, Any]:
    """The TOML document of a scene file or a built-in scene (``builtin:<name>``)."""
    src = scene.source or f"builtin:{scene.name}"
    if src.startswith("builtin:"):
        text = (files("goursat_sym.app.scene") / "scenes" / f"{src[len('builtin:') :]}.toml").read_text(
            encoding="utf-8"
        )
    else:
        text = Path(src).read_text(encoding="utf-8")
    return read_toml(text, scene.where, scene.source)


def scene_family(scene: Scene, doc: dict[str, Any]) -> tuple[Family, dict[str, Any], str]:
    """(family, start values, the table that holds them) of a scene: the scene's family and its member's values
    (``--set`` included: the scene set them before building its member)."""
    if scene.spec.table not in doc:  # a scene built directly, not from its document
        raise SceneError(
            f"scene {scene.where}: expected a [surface] or a family table among {list(registered())}, "
            f"got {sorted(doc)}. Fix: fit a scene that declares a surface.",
            key=None,
            path=scene.source,
        )
    return scene.family, dict(scene.values), scene.spec.table


def fitted_scene(scene: Scene, doc: dict[str, Any], table: str, r: FitResult, points: str) -> str:
    """The TOML text of the fitted scene (module docstring)."""
    out = {k: x for k, x in doc.items() if k not in ("outputs", "design")}
    fitted = {k: x for k, x in r.values.items() if k != "h"}
    if table == "surface":
        out["surface"] = (
            {**doc["surface"], "params": {k: fitted[k] for k in sorted(fitted)}} if fitted else dict(doc["surface"])
        )
    else:
        out[table] = {**doc[table], **fitted}
    h = float(r.values["h"])
    out["scene"] = {
        "name": f"{scene.name}_fit",
        "description": f"{scene.name} fitted to {Path(points).name}: "
        f"h = {h:.6g}, rms {r.rms:.3g} over {len(r.distances)} points",
    }
    out["outputs"] = {
        "points": {"h": [h], "n_u": 32, "n_v": 32},
        "mesh": {"h": h, "n_u": 64, "n_v": 64, "format": "vtu"},
    }
    head = [
        f"# Fitted by goursat-sym fit to {points} ({len(r.distances)} points, rms {r.rms:.6g}; {r.message})",
        "# unknown = value +- standard error:",
    ]
    head += [f"#   {n} = {r.value(n)!r} +- {r.stderr[n]:.3g}" for n in r.fitted]
    if r.rigid is not None:
        head.append(
            f"# the surface sits in the points' frame as Q S + b: rotation vector {list(r.rigid.rotation)}, "
            f"translation {list(r.rigid.translation)}"
        )
    order = ["scene", *[k for k in out if k not in ("scene", "outputs")], "outputs"]
    return "\n".join(head) + "\n\n" + toml_text({k: out[k] for k in order})


# ---------------------------------------------------------------- a small TOML writer
def _value(x: Any) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return repr(x) if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))
    if isinstance(x, str):
        return json.dumps(x)
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in x) + "]"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in x.items()) + "}"
    if hasattr(x, "item"):  # a NumPy scalar
        return _value(x.item())
    raise TypeError(f"TOML value: expected a string, number, boolean, array or table, got {type(x).__name__}")


def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) else json.dumps(k)


def _is_table_array(x: Any) -> bool:
    return isinstance(x, list) and bool(x) and all(isinstance(v, dict) for v in x)


def toml_text(doc: dict[str, Any]) -> str:
    """TOML text of a document whose top level holds tables (module docstring)."""
    lines: list[str] = []
    for name, table in doc.items():
        lines.append(f"[{_key(name)}]")
        arrays = []
        for k, x in table.items():
            if _is_table_array(x):
                arrays.append((k, x))
            else:
                lines.append(f"{_key(k)} = {_value(x)}")
        lines.append("")
        for k, items in arrays:
            for item in items:
                lines.append(f"[[{_key(name)}.{_key(k)}]]")
                lines += [f"{_key(kk)} = {_value(v)}" for kk, v in item.items()]
                lines.append("")
    return "\n".join(lines)

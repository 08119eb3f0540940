"""What a scene's model is, in text (``goursat-sym info SCENE``): its family and parameters, h_max, folds, the
zeros of w, the pieces and the meridian.

Everything is asked of the scene's family and of its member's surface; nothing is computed
but h_max and the profile structure (the shape kernels are loaded, no other family).

>>> from goursat_sym.app.scene import parse_scene
>>> sc = parse_scene('[surface]\\nU1 = "a + cos(u)"\\nU2 = "sin(u)"\\nV1 = "1"\\nV2 = "v"\\nu_range = [0, 1]\\n'
...                  'v_range = [-1, 1]\\nparams = {a = 2.0}\\n[outputs]\\npoints = {h = 0.1}\\n', name="doc")
>>> print(parameter_table(sc))
  name  value  default  bounds
  a     2.0    2.0      -
"""

from __future__ import annotations

import math
from typing import Any

from ...model.families.family import Parameter
from .run import Scene

__all__ = ["describe", "parameter_table", "bounds_text"]


def bounds_text(p: Parameter) -> str:
    """A parameter's admissible values, short: ``(0, inf)``, ``one of none, jun1 or a number``, ``-`` (any number)."""
    rng = (
        ""
        if not p.numeric
        else (f"({p.lower:g}, {p.upper:g})" if math.isfinite(p.lower) or math.isfinite(p.upper) else "")
    )
    if p.choices:
        named = f"one of {', '.join(p.choices)}"
        return f"{named} or a number in {rng}" if rng else (f"{named} or a number" if p.numeric else named)
    return rng or "-"


def _shown(x: Any) -> str:
    return repr(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else repr(x) if x is not None else "-"


def parameter_table(scene: Scene) -> str:
    """The family's parameters: name, the scene's value, the family's default, the bounds (aligned columns)."""
    family, values = scene.family, scene.values
    rows = [("name", "value", "default", "bounds")]
    rows += [(p.name, _shown(values.get(p.name)), _shown(p.default), bounds_text(p)) for p in family.parameters]
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    return "\n".join("  " + "  ".join(c.ljust(w) for c, w in zip(r[:3], widths)) + "  " + r[3] for r in rows)


def _numbers(xs: Any) -> str:
    xs = tuple(xs)
    return ", ".join(repr(float(x)) for x in xs) if xs else "none"


def describe(scene: Scene) -> str:
    """The text of ``goursat-sym info``: scene, family and parameters, h_max, folds, zeros of w, pieces, v_range."""
    s = scene.surface()
    family = scene.family
    lines = [f"scene {scene.name} ({scene.where})" + (f": {scene.description}" if scene.description else "")]
    n = len(family.parameters)
    lines.append(f"family: {family.name} ({n} parameter{'s' if n != 1 else ''}; a [{scene.spec.table}] scene)")
    if n:
        lines.append(parameter_table(scene))
    h_max = s.h_max
    lines.append(f"h_max: {h_max!r}" + ("" if math.isfinite(h_max) else " (V1' = 0 on v_range: every h >= 0)"))
    rule = ' (folds = "tangent": where w changes sign)' if s.fold_rule == "tangent" else ""
    lines.append(f"folds: {_numbers(s.folds)}{rule}")
    lines.append(
        f"zeros of w = U1 U2' - U2 U1' (tangency points): {_numbers(s.tangency_points())}; "
        f"sign changes: {_numbers(s.w_sign_changes)}"
    )
    (u0, u1), (v0, v1) = s.u_range, s.v_range  # type: ignore[misc]  # not None once built
    pieces: tuple[Any, ...] = tuple(s.pieces)  # type: ignore[arg-type]  # not None once built
    lines.append(f"v_range: [{v0!r}, {v1!r}]; V1 = {s.V1}, V2 = {s.V2}")
    lines.append(f"u_range: [{u0!r}, {u1!r}]; {len(pieces)} piece{'s' * (len(pieces) != 1)}")
    for k, p in enumerate(pieces):
        a, b = p.u_range
        lines.append(f"  [{k}] u in [{a!r}, {b!r}]: U1 = {p.U1}, U2 = {p.U2}, U3 = {p.U3}")
    return "\n".join(lines)

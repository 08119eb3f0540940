"""The scenes shipped with the package: ``scenes/<name>.toml``, read with :mod:`importlib.resources`.

>>> {"quickstart", "shape_only", "fig3"} <= set(list_builtin_scenes())
True
>>> builtin_scene("fig3").spec.fold
'jun1'
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from importlib.resources import files
from importlib.resources.abc import Traversable
from typing import Any

from ...errors import SceneError
from .reader import parse_scene
from .run import Scene

__all__ = ["builtin_scene", "list_builtin_scenes"]


def _scenes_dir() -> Traversable:
    return files("goursat_sym.app.scene") / "scenes"


def list_builtin_scenes() -> tuple[str, ...]:
    """Names of the scenes shipped with the package (``goursat_sym/app/scene/scenes/*.toml``), sorted."""
    return tuple(sorted(f.name[: -len(".toml")] for f in _scenes_dir().iterdir() if f.name.endswith(".toml")))


def builtin_scene(name: str, values: Mapping[str, Any] | None = None) -> Scene:
    """A shipped scene by name, e.g. ``builtin_scene("fig3")`` (``values``: parameters to set, as
    :func:`~goursat_sym.app.scene.parse_scene`)."""
    names = list_builtin_scenes()
    if name not in names:
        close = difflib.get_close_matches(str(name), names, n=1)
        raise SceneError(
            f"scene: expected a built-in scene among {list(names)}, got {name!r}. Fix: "
            + (f"did you mean {close[0]!r}?" if close else "pick one of those, or load_scene(path)."),
            key=None,
        )
    text = (_scenes_dir() / f"{name}.toml").read_text(encoding="utf-8")
    return parse_scene(text, name=name, source=f"builtin:{name}", values=values)

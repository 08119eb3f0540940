"""goursat_sym: folded Goursat surfaces, their isometric deformations and energies.

The public names are imported on first use (PEP 562), so ``import goursat_sym``
costs nothing and a runtime-only process never imports SymPy.

>>> import goursat_sym as gs
>>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))
>>> s.verify_isometry()
{'E': 0, 'F': 0, 'G': 0, 'M': 0}
"""

from __future__ import annotations

import importlib
from typing import Any

from .constants import VERSION as __version__

#: Public name -> module that defines it.
_EXPORTS: dict[str, str] = {
    "GoursatSurface": "goursat_sym.model.surface",
    "Piece": "goursat_sym.model.surface",
    "verify_isometry": "goursat_sym.model.surface",
    "banana": "goursat_sym.model.families",
    "Family": "goursat_sym.model.families",
    "Parameter": "goursat_sym.model.families",
    "Quantity": "goursat_sym.model.families",
    "Options": "goursat_sym.model.families",
    "family_of": "goursat_sym.model.families",
    "register_family": "goursat_sym.model.families",
    "user_quantity": "goursat_sym.model.families",
    "sweep": "goursat_sym.app.sweep",
    "view": "goursat_sym.app.view",
    "fit": "goursat_sym.app.fit",
    "Curvatures": "goursat_sym.runtime.fields",
    "AccuracyWarning": "goursat_sym.errors",
    "EnergyError": "goursat_sym.errors",
    "verify_goursat_theorem": "goursat_sym.symbolic.isometry",
    "u": "goursat_sym.symbolic.symbols",
    "v": "goursat_sym.symbolic.symbols",
    "h": "goursat_sym.symbolic.symbols",
    "eps": "goursat_sym.symbolic.symbols",
}

__all__ = [*_EXPORTS, "errors", "__version__"]


def __getattr__(name: str) -> Any:
    if name == "errors":
        return importlib.import_module("goursat_sym.errors")
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'goursat_sym' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)

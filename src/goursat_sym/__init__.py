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
from typing import TYPE_CHECKING, Any

from .constants import VERSION as __version__

#: Public name -> module that defines it.
_EXPORTS: dict[str, str] = {
    "GoursatSurface": "goursat_sym.model.surface",
    "Piece": "goursat_sym.model.surface",
    "verify_isometry": "goursat_sym.model.surface",
    "banana": "goursat_sym.model.families.banana",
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

# The same names for type checkers, which do not run __getattr__ (tests/test_public_names.py keeps the two lists equal).
if TYPE_CHECKING:  # "import x as x": an explicit re-export (PEP 484)
    from . import errors as errors
    from .app.fit import fit as fit
    from .app.sweep import sweep as sweep
    from .app.view import view as view
    from .errors import AccuracyWarning as AccuracyWarning
    from .errors import EnergyError as EnergyError
    from .model.families import Family as Family
    from .model.families import Options as Options
    from .model.families import Parameter as Parameter
    from .model.families import Quantity as Quantity
    from .model.families import family_of as family_of
    from .model.families import register_family as register_family
    from .model.families import user_quantity as user_quantity
    from .model.families.banana import banana as banana
    from .model.surface import GoursatSurface as GoursatSurface
    from .model.surface import Piece as Piece
    from .model.surface import verify_isometry as verify_isometry
    from .runtime.fields import Curvatures as Curvatures
    from .symbolic.isometry import verify_goursat_theorem as verify_goursat_theorem
    from .symbolic.symbols import eps as eps
    from .symbolic.symbols import h as h
    from .symbolic.symbols import u as u
    from .symbolic.symbols import v as v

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

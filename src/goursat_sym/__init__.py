"""goursat_sym: folded Goursat surfaces, their isometric deformations and energies.

>>> import goursat_sym as gs
>>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))
>>> s.verify_isometry()
{'E': 0, 'F': 0, 'G': 0, 'M': 0}
"""

from __future__ import annotations

from . import errors
from .energy import AccuracyWarning, EnergyError
from .families import Banana, banana
from .fields import Curvatures
from .isometry import verify_goursat_theorem, verify_isometry
from .surface import GoursatSurface, Piece
from .sweep import sweep
from .symbols import eps, h, u, v

__all__ = [
    "GoursatSurface",
    "Piece",
    "sweep",
    "Curvatures",
    "Banana",
    "banana",
    "AccuracyWarning",
    "EnergyError",
    "verify_goursat_theorem",
    "verify_isometry",
    "errors",
    "u",
    "v",
    "h",
    "eps",
]

__version__ = "0.1.0"

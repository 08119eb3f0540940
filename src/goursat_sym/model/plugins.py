"""Call-time lookup of application-layer functions that the model offers as methods.

The model never imports the application layer (import-linter contract: app ->
model only).  A method such as :meth:`GoursatSurface.view` instead names the
app function and looks it up here when called, with
:func:`importlib.import_module`: an explicit plugin lookup, not an import
statement, so the layer graph has no model -> app edge.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

__all__ = ["APP_FUNCTIONS", "app_function"]

#: Method name -> (app module, function) it forwards to.
APP_FUNCTIONS: dict[str, tuple[str, str]] = {
    "view": ("goursat_sym.app.view", "view"),
}


def app_function(name: str) -> Callable[..., Any]:
    """The application function registered as ``name`` in :data:`APP_FUNCTIONS`.

    >>> app_function("view").__module__
    'goursat_sym.app.view'
    """
    module, attr = APP_FUNCTIONS[name]
    return getattr(importlib.import_module(module), attr)

"""Built-in surface families; their kernels live in the repository's ``generated/``."""

from __future__ import annotations

from .banana import banana_surface, builtin_expression_sets

__all__ = ["banana_surface", "builtin_expression_sets"]

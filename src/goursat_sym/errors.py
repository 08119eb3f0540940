"""Typed errors of goursat_sym.

Every error says what was expected, what was got and what to do. All of them
derive from :class:`GoursatError` and from the builtin that fits
(``ValueError`` or ``TypeError``) so that callers can catch either.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = [
    "GoursatError",
    "in_field",
    "join_field",
    "ExpressionError",
    "UnknownSymbolError",
    "MissingParameterError",
    "ParameterValueError",
    "RangeError",
    "PieceError",
    "FoldError",
    "DegenerateSurfaceError",
    "DomainError",
    "DeformationError",
    "NonFiniteError",
    "IsometryError",
    "KernelError",
    "StaleKernelError",
    "CacheSecurityError",
    "SceneError",
    "OutputError",
    "EnergyError",
    "GradientError",
    "TopologyError",
    "PlotError",
    "MeshExportError",
    "SweepError",
    "ViewError",
    "DesignError",
    "FitError",
    "MemoryBudgetError",
    "ExtraNotInstalledError",
    "StaleKernelWarning",
    "KernelCacheWarning",
    "AccuracyWarning",
    "DivergenceWarning",
    "RestShapeWarning",
]


class GoursatError(Exception):
    """Base class of every error raised on purpose by goursat_sym.

    ``field`` names the input an error concerns, as a path into the arguments of the object being built
    (``"U1"``, ``"pieces[1].u_range"``, ``"v_range"``, ``"folds"``, ``"params.a"``, the banana's ``"R1"``), or is
    None when no single input is at fault (or the error is not about an input).  It is set where the error is
    raised, and a caller that builds a part under a name prefixes it (:func:`in_field`), so a scene maps an
    error to its key without guessing.  It survives pickling (errors cross process boundaries).

    >>> e = RangeError("v_range: expected a < b, got (1.0, 0.0). Swap the bounds.", field="v_range")
    >>> e.field, RangeError("no field").field
    ('v_range', None)
    """

    field: str | None = None

    def __init__(self, *args: Any, field: str | None = None) -> None:
        super().__init__(*args)
        self.field = field


def join_field(prefix: str | None, field: str | None) -> str | None:
    """``prefix.field`` (``pieces[1]`` + ``u_range``), or the one that is given; None when neither is.

    >>> join_field("pieces[1]", "u_range"), join_field("pieces[0]", None), join_field(None, "V1")
    ('pieces[1].u_range', 'pieces[0]', 'V1')
    """
    if not prefix:
        return field or None
    return f"{prefix}.{field}" if field else prefix


@contextmanager
def in_field(prefix: str | None) -> Iterator[None]:
    """Errors raised inside concern the input ``prefix``: their ``field`` is prefixed with it (set to it when None).

    >>> try:
    ...     with in_field("pieces[1]"):
    ...         raise RangeError("u_range: expected a < b", field="u_range")
    ... except RangeError as exc:
    ...     print(exc.field)
    pieces[1].u_range
    """
    try:
        yield
    except GoursatError as exc:
        exc.field = join_field(prefix, exc.field)
        raise


class ExpressionError(GoursatError, ValueError):
    """A profile function could not be parsed or is not a real expression."""


class UnknownSymbolError(GoursatError, ValueError):
    """An expression uses a symbol that is neither a coordinate nor a parameter."""


class MissingParameterError(GoursatError, ValueError):
    """A parameter symbol has no value."""


class ParameterValueError(GoursatError, ValueError):
    """A parameter value is not a finite real number (NaN, inf, a string, ...)."""


class RangeError(GoursatError, ValueError):
    """A u or v range is malformed (reversed, empty or non-finite)."""


class PieceError(GoursatError, ValueError):
    """Pieces of a piecewise profile leave a gap, overlap or jump."""


class FoldError(GoursatError, ValueError):
    """Fold positions are outside the u range, unsorted or duplicated."""


class DegenerateSurfaceError(GoursatError, ValueError):
    """The parametrisation degenerates: U1^2+U2^2 = 0, V1+U3 = 0, U' = 0 ..."""


class DomainError(GoursatError, ValueError):
    """A coordinate (u or v) lies outside the surface's ranges."""


class DeformationError(GoursatError, ValueError):
    """The deformation parameter h is negative, above h_max or not finite."""


class NonFiniteError(GoursatError, ValueError):
    """A computed quantity is not finite; the message gives where."""


class IsometryError(GoursatError, ValueError):
    """The first fundamental form depends on h (or M is not zero)."""


class KernelError(GoursatError, RuntimeError):
    """A generated kernel module is missing, corrupt or cannot be built."""


class StaleKernelError(KernelError):
    """A generated kernel module does not match the expressions it serves."""


class StaleKernelWarning(UserWarning):
    """A committed module in ``generated/`` is stale, corrupt or from another SymPy/Numba; a fresh copy is used."""


class CacheSecurityError(KernelError):
    """A folder of the kernel cache is owned by another user or writable by group or others: nothing is read from it.

    Whoever can write there can make goursat_sym run code (a generated module, Numba's pickles); the message
    names the folder, ``GOURSAT_SYM_CACHE`` and the fix (``chmod 700`` it, or point the variable elsewhere).
    """


class KernelCacheWarning(UserWarning):
    """Numba's cache of a kernel could not be read (damaged: removed, compiled again) or saved (the call goes on
    uncached).
    """


class OutputError(GoursatError, OSError):
    """An output file or directory cannot be written (not a directory, no permission, disk full)."""


class SceneError(GoursatError, ValueError):
    """A scene file (TOML) is malformed, or one of its outputs cannot be produced.

    ``key`` is the dotted path of the offending entry (e.g. ``"outputs.energy.rtol"``),
    ``path`` the scene file (None for built-in or in-memory scenes).
    """

    def __init__(self, message: str, key: str | None = None, path: str | None = None) -> None:
        super().__init__(message)
        self.key = key
        self.path = path


class EnergyError(GoursatError, ValueError):
    """A material or accuracy argument of an energy is out of range."""


class GradientError(GoursatError, ValueError):
    """A gradient was asked for a parameter that is not free, or where it does not exist."""


class TopologyError(GradientError):
    """A gradient was asked where the topology of the domain changes (a zero of w meets a junction or an end,
    a double zero of w, a piece of zero length): the derivative is one-sided or does not exist there."""


class PlotError(GoursatError, ValueError):
    """A plot argument is not understood (field name, axes, file format)."""


class MeshExportError(GoursatError, ValueError):
    """A mesh cannot be built or written as asked (format, mirror, caps, destination)."""


class ViewError(GoursatError, ValueError):
    """An interactive view cannot be drawn as asked (field, h values, grid too large for a browser)."""


class MemoryBudgetError(GoursatError, MemoryError):
    """A request's arrays would exceed the memory budget (1/4 of the available memory, or
    ``GOURSAT_SYM_MEMORY_BUDGET``; :mod:`goursat_sym.runtime.budget`), or that variable is malformed.

    Raised before anything large is allocated; the message names the estimate, the budget and the fix.
    """


class ExtraNotInstalledError(GoursatError, ImportError):
    """An optional dependency is missing; the message names the extra to install
    (``pip install 'goursat_sym[...]'``).
    """


class SweepError(GoursatError, ValueError):
    """A sweep request is malformed, or a grid point failed (``point`` holds its parameters, ``cause`` the error).

    ``failures`` lists every failing point as ``(index, parameters, message)``, in grid order.
    """

    def __init__(
        self,
        message: str,
        point: dict[str, Any] | None = None,
        cause: str | None = None,
        failures: tuple[tuple[int, dict[str, Any], str], ...] = (),
    ) -> None:
        super().__init__(message)
        self.point = point
        self.cause = cause
        self.failures = failures

    def __reduce__(self) -> tuple[Any, ...]:
        """Keep the attributes through pickling (worker processes)."""
        return (type(self), (self.args[0], self.point, self.cause, self.failures), {"field": self.field})


class AccuracyWarning(RuntimeWarning):
    """The requested rtol was not reached; the returned error estimate says by how much."""


class DivergenceWarning(RuntimeWarning):
    """A quantity is infinite where it is asked (the bending energy at h = h_max); the value returned is +-inf."""


class RestShapeWarning(UserWarning):
    """The rest surface (h = 0) is not the entered profile: w = U1 U2' - U2 U1' changes sign inside a fold-free panel.

    Past such a point theta^eps(u, 0) keeps turning while the polar angle of the profile turns back, so the
    rest surface is the entered profile reflected there.  ``folds="tangent"`` (or a fold at that u) avoids it.
    """


class UnusedParameterWarning(UserWarning):
    """A parameter was given a value but no expression of the surface uses it (a typo, or a leftover)."""


class DesignError(GoursatError, ValueError):
    """A design problem is malformed or cannot be solved as posed (infeasible start, unknown quantity, bad bounds).

    ``key`` is the entry of the problem at fault (e.g. ``"bounds.alpha1"``, ``"start.alpha2"``), None when the
    problem as a whole is (a model refusal at a point the solver reached); the scene parser prefixes ``design.``.
    """

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key

    def __reduce__(self) -> tuple[Any, ...]:
        """Keep the key (and the field) through pickling (worker processes)."""
        return (type(self), (self.args[0], self.key), {"field": self.field})


class FitError(GoursatError, ValueError):
    """A fit of a family to measured points cannot be posed or solved as asked: too few or non-finite points, a
    cloud far from the surface, a start outside the parameters' or h's range, or unknowns the points cannot
    determine (a rank-deficient Jacobian: ``undetermined`` names them)."""

    def __init__(self, message: str, undetermined: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.undetermined = tuple(undetermined)

    def __reduce__(self) -> tuple[Any, ...]:
        """Keep the names (and the field) through pickling (worker processes)."""
        return (type(self), (self.args[0], self.undetermined), {"field": self.field})

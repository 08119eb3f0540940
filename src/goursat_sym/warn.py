"""Warnings attributed to the caller: the line of user code that called into goursat_sym.

:func:`warn` issues a warning with the file, line and module of the first stack frame
outside the package, whatever the depth of the call inside it (a facade method, the
runtime, a cached property, a dataclass ``__init__``), so that the message names the line
to change and Python's default filter shows it once per location of that line (the frame's
``__warningregistry__``).  A hard-coded ``stacklevel`` cannot do that: the depth differs by
call path, and too large a one ends at ``sys:1``.

Frames that are skipped on the way out:

* the package's own modules (``goursat_sym.*``) and its generated kernel modules
  (``goursat_sym_generated.*``); a doctest of one of them counts as the caller;
* the standard library between two of them or between one and the caller
  (``functools.cached_property``, ``dataclasses.replace``, ``contextlib``, the import system).

With no such frame (a warning raised at import time from the top level, or in a thread the
package started) the warning is attributed to the frame that raised it.

>>> import warnings
>>> with warnings.catch_warnings(record=True) as caught:
...     warnings.simplefilter("always")
...     warn("something to know", UserWarning)
>>> caught[0].filename.startswith("<doctest"), str(caught[0].message)
(True, 'something to know')
"""

from __future__ import annotations

import os
import sys
import sysconfig
import warnings
from types import FrameType

__all__ = ["warn", "caller_frame"]

#: First component of the module names of the package's own frames.
_OWN = frozenset({"goursat_sym", "goursat_sym_generated"})
#: Folders of the standard library (a module named like a stdlib one elsewhere is user code).
_STDLIB = tuple(
    os.path.normcase(os.path.realpath(p)) + os.sep
    for p in {sysconfig.get_paths()["stdlib"], sysconfig.get_paths()["platstdlib"], os.path.dirname(os.__file__)}
)


def _own(frame: FrameType) -> bool:
    name = str(frame.f_globals.get("__name__", ""))
    return name.partition(".")[0] in _OWN and not frame.f_code.co_filename.startswith("<doctest")


def _stdlib(frame: FrameType) -> bool:
    name = str(frame.f_globals.get("__name__", ""))
    if name.partition(".")[0] not in sys.stdlib_module_names:
        return False
    filename = frame.f_code.co_filename
    if filename.startswith("<frozen "):
        return True
    return os.path.normcase(os.path.realpath(filename)).startswith(_STDLIB)


def caller_frame(start: FrameType | None) -> FrameType | None:
    """The first frame from ``start`` outward that is neither the package's nor the standard library's, or None."""
    frame = start
    while frame is not None and (_own(frame) or _stdlib(frame)):
        frame = frame.f_back
    return frame


def warn(message: str, category: type[Warning]) -> None:
    """Issue ``category(message)`` at the caller's line (see the module docstring); once per line by default.

    Parameters
    ----------
    message : str
        The text: what happened, what it means for the result, what to do.
    category : type of Warning
        A class of :mod:`goursat_sym.errors` (or a builtin warning re-issued for a worker).
    """
    site = sys._getframe(1)
    frame = caller_frame(site) or site
    g = frame.f_globals
    # no module_globals: with them warn_explicit asks the module's loader for its source, which raises for
    # ``python -c`` (its __main__ has the BuiltinImporter); linecache reads a real file by its name anyway
    warnings.warn_explicit(
        message,
        category,
        frame.f_code.co_filename,
        frame.f_lineno,
        module=str(g.get("__name__", "<string>")),
        registry=g.setdefault("__warningregistry__", {}),
    )

"""One line on stderr for every wait over a second: deriving, generating, compiling, loading kernels.

:func:`stage` wraps a step that may be slow.  If it is still running after
:data:`THRESHOLD` seconds, ``goursat_sym: <what>...`` is written to stderr, and
the time is appended when it ends (``goursat_sym: deriving bending kernels for
surface_1a2b... (1 piece)... 1.8 s``); a step that ends sooner prints nothing.
Every step over the threshold is also logged (logger ``"goursat_sym"``, level
INFO), whether or not it was shown.

Whether the line is shown: :func:`set_mode` (``"auto"``: when stderr is a
terminal; ``"on"``; ``"off"``), overridden by the environment variable
``GOURSAT_SYM_PROGRESS`` (``1``/``0``); ``GOURSAT_SYM_PROGRESS_AFTER`` replaces
the threshold (seconds; ``0`` shows every step, which the tests use).  The command line sets ``"off"`` with
``--quiet``; the API keeps ``"auto"``, so a notebook (stderr not a terminal)
and a batch job stay silent and a terminal session sees what it waits for.

>>> with stage("nothing slow"):
...     pass
"""

from __future__ import annotations

import logging
import os
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["THRESHOLD", "stage", "set_mode", "showing", "LOGGER"]

#: Seconds a step runs before its line is shown.
THRESHOLD = 1.0

LOGGER = logging.getLogger("goursat_sym")

_MODE = "auto"
_LOCK = threading.Lock()
_active = threading.local()


def set_mode(mode: str) -> None:
    """``"auto"`` (stderr is a terminal), ``"on"`` or ``"off"``."""
    global _MODE
    if mode not in ("auto", "on", "off"):
        raise ValueError(f"progress mode: expected 'auto', 'on' or 'off', got {mode!r}")
    _MODE = mode


def showing() -> bool:
    """Whether a slow step would be shown on stderr now."""
    env = os.environ.get("GOURSAT_SYM_PROGRESS", "").strip().lower()
    if env in ("1", "on", "yes", "true"):
        return True
    if env in ("0", "off", "no", "false"):
        return False
    if _MODE != "auto":
        return _MODE == "on"
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):
        return False


def _write(text: str) -> None:
    try:
        sys.stderr.write(text)
        sys.stderr.flush()
    except (AttributeError, ValueError, OSError):  # closed or replaced stderr: progress is optional
        pass


def _threshold() -> float:
    try:
        return max(0.0, float(os.environ["GOURSAT_SYM_PROGRESS_AFTER"]))
    except (KeyError, ValueError):
        return THRESHOLD


@contextmanager
def stage(what: str) -> Iterator[None]:
    """Show ``what`` if the block runs longer than :data:`THRESHOLD` seconds (nested stages stay silent)."""
    if getattr(_active, "depth", 0):
        yield
        return
    _active.depth = 1
    shown = threading.Event()
    show = showing()
    after = _threshold()

    def announce() -> None:
        with _LOCK:
            if show and not done.is_set():
                _write(f"goursat_sym: {what}...")
                shown.set()

    done = threading.Event()
    timer = threading.Timer(after, announce)
    timer.daemon = True
    t0 = time.perf_counter()
    if after == 0:
        announce()
    else:
        timer.start()
    try:
        yield
    finally:
        _active.depth = 0
        with _LOCK:
            done.set()
            timer.cancel()
            dt = time.perf_counter() - t0
            if shown.is_set():
                _write(f" {dt:.1f} s\n")
        if dt >= after:
            LOGGER.info("%s... %.1f s", what, dt)

"""The test run's kernel cache: a private folder, never the user's ``~/.cache/goursat_sym``.

At the top of the checkout so that every run sees it: ``tests/`` and the doctests of
``src/goursat_sym`` (which compute too) alike.  The fixtures are in ``tests/conftest.py``.
"""

from __future__ import annotations

import getpass
import os
import stat
import tempfile
from pathlib import Path

import pytest


def _private(path: Path) -> bool:
    """Whether ``path`` is a real folder of this user that nobody else may write (it holds code we import)."""
    st = path.lstat()
    mine = not hasattr(os, "getuid") or st.st_uid == os.getuid()
    return stat.S_ISDIR(st.st_mode) and mine and not st.st_mode & 0o077


def private_cache_dir() -> Path:
    """``<tempdir>/goursat_sym-tests-<user>``, mode 0700, kept between runs; a new private folder if it is not ours."""
    user = str(os.getuid()) if hasattr(os, "getuid") else getpass.getuser()
    path = Path(tempfile.gettempdir()) / f"goursat_sym-tests-{user}"
    try:
        path.mkdir(mode=0o700, exist_ok=True)
        if _private(path):
            return path
    except OSError:
        pass
    return Path(tempfile.mkdtemp(prefix="goursat_sym-tests-"))


def pytest_configure(config: pytest.Config) -> None:
    """Point ``GOURSAT_SYM_CACHE`` at :func:`private_cache_dir` unless it is set (CI sets its own).

    This runs on the controller before pytest-xdist starts its workers, which inherit the
    environment: every worker of a run shares the folder, so each kernel module is generated
    and compiled once per run, and, the folder being kept, not again in the next run.
    Subprocesses started by tests inherit it the same way.
    """
    if not os.environ.get("GOURSAT_SYM_CACHE"):
        os.environ["GOURSAT_SYM_CACHE"] = str(private_cache_dir())

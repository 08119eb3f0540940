#!/usr/bin/env python
"""Write the built-in surfaces' Numba kernels into generated/ (or check them).

    python scripts/generate_kernels.py            # regenerate generated/*.py
    python scripts/generate_kernels.py --check    # exit 1 if generated/ is stale (headers: seconds)
    python scripts/generate_kernels.py --check --derive   # also derive each file again, byte for byte (~1 min)

``--check`` reads each file's header as the runtime does before it loads a shipped module: the
inputs hash of the current sources and expressions, the SymPy and Numba versions, the file's own
hash.  The test suite derives generated/ again and compares it byte for byte
(tests/test_codegen.py), which ``--derive`` does here too.

Run by an interpreter that cannot import goursat_sym, it runs again with the checkout's
``.venv`` (or CI's ``.venv-ci``), installing the checkout into ``.venv`` first if there is none.

User surfaces do not need this: their modules are generated on first use in
the cache directory ($GOURSAT_SYM_CACHE or ~/.cache/goursat_sym).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


_BOOTSTRAPPED = "GOURSAT_SYM_GENERATE_BOOTSTRAPPED"


def _installed_python() -> str | None:
    """The checkout's virtual environment (``.venv``, then CI's ``.venv-ci``) when it is not this interpreter."""
    for name in (".venv", ".venv-ci"):
        python = ROOT / name / "bin" / "python"
        if python.is_file() and Path(sys.prefix).resolve() != (ROOT / name).resolve():
            return str(python)
    return None


def _imports_the_package(python: str) -> bool:
    """Whether ``python`` can import goursat_sym's generator (a checkout's venv may predate the install)."""
    probe = [python, "-c", "import goursat_sym.model.families"]
    return subprocess.run(probe, capture_output=True, check=False).returncode == 0


def _bootstrap(reason: str) -> str | None:
    """Install the checkout into ``.venv`` (the README's first command) and return its python; None if that fails.

    For an interpreter that has neither the package nor its dependencies (a bare ``python`` on a fresh
    checkout) and no environment of the checkout to run in.  Said on stderr before it starts: it takes a
    minute or two and needs the package index.
    """
    venv = ROOT / ".venv"
    python = venv / "bin" / "python"
    print(
        f"generate_kernels: {sys.executable} cannot import goursat_sym ({reason}); installing the checkout "
        f"into {venv} (`pip install -e .`) ...",
        file=sys.stderr,
        flush=True,
    )
    try:
        if not python.is_file():
            subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "-e", str(ROOT)], check=True)
    except (OSError, subprocess.CalledProcessError) as exc:
        print(f"generate_kernels: the install failed: {exc}", file=sys.stderr)
        return None
    return str(python)


try:
    from goursat_sym.model.families import generate_builtins
except ModuleNotFoundError as exc:  # run by an interpreter without the package (or its dependencies)
    first = not os.environ.get(_BOOTSTRAPPED)
    python = _installed_python() if first else None
    if first and (python is None or not _imports_the_package(python)):
        python = _bootstrap(str(exc))
    if python is not None:
        os.environ[_BOOTSTRAPPED] = "1"  # the environment run next does not install again
        os.execv(python, [python, __file__, *sys.argv[1:]])
    sys.exit(
        f"generate_kernels: expected goursat_sym and its dependencies importable by {sys.executable}, got "
        f"ModuleNotFoundError: {exc}. Install the checkout first (the README's first command, "
        "`pip install -e .`, in a virtual environment such as .venv), then run the script with its python."
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare only; exit 1 when a file differs")
    ap.add_argument("--derive", action="store_true", help="with --check: derive each file and compare its text")
    ap.add_argument("--out", default=None, help="target directory (default: the repository's generated/)")
    args = ap.parse_args(argv)
    if args.derive and not args.check:
        ap.error("--derive compares, so it needs --check; add --check")
    t0 = time.perf_counter()
    status = generate_builtins(args.out, check=args.check, derive=args.derive)
    bad = {p: s for p, s in status.items() if s not in ("ok", "written")}
    for path, s in status.items():
        print(f"{s:8s} {path}")
    what = (
        ""
        if not args.check
        else " (derived and compared)"
        if args.derive
        else " (headers; --derive also compares the text)"
    )
    print(f"({time.perf_counter() - t0:.1f} s){what}")
    if bad:
        for path, s in bad.items():
            print(f"error: {path} is {s}; run `python scripts/generate_kernels.py` to update it.", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env bash
# Wheel check: build a wheel of this checkout, install it into a fresh virtual environment outside the
# checkout and compute the README banana's energy with an empty kernel cache. It passes only if the
# built-in kernel module comes from the wheel (goursat_sym.generated inside site-packages), nothing
# is generated into the cache, the built-in scenes (package data) load and no benchmark module ships.
#
# Usage: scripts/check_wheel.sh            (PYTHON=python3.11 scripts/check_wheel.sh to pick the interpreter)
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
py="${PYTHON:-python3}"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/goursat_sym_wheel.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
case "$tmp/" in
    "$root"/*) echo "check_wheel: the temporary directory $tmp is inside the checkout $root" >&2; exit 1 ;;
esac

# 1. A copy of the checkout's files (tracked and untracked, .gitignore respected), so the build
#    neither writes build/ or *.egg-info into the checkout nor picks up a stale build/lib.
mkdir "$tmp/src"
if git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    (
        cd "$root"
        git ls-files -z --cached --others --exclude-standard |
            while IFS= read -r -d '' f; do [ -e "$f" ] && printf '%s\0' "$f"; done |
            tar --null -T - -cf -
    ) | tar -xf - -C "$tmp/src"
else
    (cd "$root" && tar --exclude=.git --exclude='.venv*' --exclude=build --exclude=dist --exclude='*.egg-info' \
        --exclude=__pycache__ -cf - .) | tar -xf - -C "$tmp/src"
fi

# 2. The wheel (the build package is in the test extra).
if ! "$py" -c "import build" 2>/dev/null; then
    "$py" -m pip install --quiet "build>=1"
fi
"$py" -m build --wheel --outdir "$tmp/dist" "$tmp/src" >"$tmp/build.log" 2>&1 || {
    cat "$tmp/build.log" >&2
    echo "check_wheel: building the wheel failed (log above)" >&2
    exit 1
}

# 2b. The benchmarks are scripts of the checkout (scripts/benchmarks), not part of the product.
"$py" - "$tmp"/dist/*.whl <<'EOF'
import sys
import zipfile

names = zipfile.ZipFile(sys.argv[1]).namelist()
bench = [n for n in names if n.startswith(("goursat_sym/app/bench/", "benchmarks/"))]
if bench:
    raise SystemExit(f"check_wheel: expected no benchmark modules in the wheel, got {bench[:5]}")
if "goursat_sym/app/quick_bench.py" not in names:
    raise SystemExit("check_wheel: expected goursat_sym/app/quick_bench.py (goursat-sym bench) in the wheel")
# The view's page scripts are package data: the mirror script and the vendored plotly.js bundle.
for script in ("goursat_sym/app/view/js/mirror.js", "goursat_sym/app/view/js/plotly-gl3d.min.js"):
    if script not in names:
        raise SystemExit(f"check_wheel: expected {script} (package data of the view) in the wheel")
EOF

# 3. A fresh environment with only the wheel (and its dependencies).
"$py" -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install --quiet "$tmp"/dist/*.whl

# 4. Compute from an unrelated directory with an empty kernel cache.
mkdir "$tmp/work" "$tmp/cache"
cd "$tmp/work"
env -u PYTHONPATH GOURSAT_SYM_CACHE="$tmp/cache" "$tmp/venv/bin/python" - <<'EOF'
import math
import os
import sysconfig
from pathlib import Path

import goursat_sym as gs
import goursat_sym.generated

site = Path(sysconfig.get_paths()["purelib"]).resolve()
generated = Path(next(iter(goursat_sym.generated.__path__))).resolve()
if not generated.is_relative_to(site):
    raise SystemExit(f"check_wheel: expected goursat_sym.generated inside {site}, got {generated}")

shell = gs.banana(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")
energy = float(shell.surface.total_energy(0.26, rtol=1e-6))
if not (math.isfinite(energy) and energy > 0):
    raise SystemExit(f"check_wheel: expected a finite positive total energy, got {energy!r}")

module = Path(shell.surface.kernels.module.__file__).resolve()
if module.parent != generated:
    raise SystemExit(f"check_wheel: expected the kernels from {generated}, got {module}")
cache = Path(os.environ["GOURSAT_SYM_CACHE"])
written = sorted(str(p.relative_to(cache)) for p in cache.rglob("*.py"))
if written:
    raise SystemExit(f"check_wheel: expected no generated module in the cache {cache}, got {written}")

from goursat_sym.app.scene import builtin_scene, list_builtin_scenes  # package data (scene TOML) shipped too

scenes = list_builtin_scenes()
if "quickstart" not in scenes:
    raise SystemExit(f"check_wheel: expected the built-in scenes in the wheel, got {scenes}")
builtin_scene("quickstart")

print(f"wheel ok: total_energy(0.26) = {energy:.12g}, kernels {module.name} from {generated}")
EOF

#!/usr/bin/env python
"""Write docs/errors.md: every bad input of the catalogue with the error it raises, and a no-NaN fuzz report.

With the default ``--out`` it also rewrites the README's summary of that page (the span between
``<!-- error-report ... -->`` markers: the number of catalogued inputs and the fuzz counts), so the
README never states a count by hand (``tests/test_error_catalogue.py`` checks it).

Runs each case of ``tests/error_catalogue.py`` in a scratch folder and
records the exception type and the message actually raised (scratch paths
shown as ``<tmp>``), then draws ``--seeds`` random valid calls of every public
numeric function (``tests/nan_probe.py``: random profiles of a parametrised
family and two bananas, edges of the domain favoured) and counts the
outcomes.  Exit status 1 if a case does not raise what the catalogue says,
or if any call returned NaN or raised an untyped error (+-inf is reported: it is the
documented value where a quantity diverges, at h = h_max).

    python scripts/error_report.py               # 400 seeds (~1 min)
    python scripts/error_report.py --seeds 50 --out /tmp/errors.md
"""

from __future__ import annotations

import argparse
import collections
import datetime
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from error_catalogue import CASES, display, leftovers, run_case  # noqa: E402
from nan_probe import banana_calls, classify, draw_profile, random_family, surface_calls  # noqa: E402

import goursat_sym as gs  # noqa: E402
from goursat_sym.atomic import write_atomic  # noqa: E402
from goursat_sym.codegen.store import cache_dir  # noqa: E402

HEADER = """# Errors: every bad input gets a typed error

Written by `python scripts/error_report.py` on {date} (do not edit by hand; `tests/test_error_catalogue.py`
checks that every catalogue row is here). Each row is one case of `tests/error_catalogue.py`, and one
parametrised test (`test_bad_input[<id>]`) asserts its type, a fragment of its message, and that no
temporary, staging or half-written file is left (the row's output, if any, does not exist afterwards).

Every error derives from `goursat_sym.errors.GoursatError` and from the builtin that fits (`ValueError`,
`TypeError`, `RuntimeError` or `OSError`), and says *what* was wrong, what was *expected*, what was *got*
and what to do. The command line prints one line, `goursat-sym CMD: ErrorName: message`, and exits with 1
(2 for usage errors found by argparse); `--debug` adds the traceback.

"""

POLICY = """
## Generated kernel files

| situation | what happens | tested by |
|---|---|---|
| module in the cache truncated or hand-edited | the SHA-256 of every byte but the `# file-sha256:` line no longer matches that line: status `corrupt`, regenerated on load | `module-truncated`, `module-hand-edited` above; `test_stale_and_corrupt_modules_are_regenerated` |
| a line slipped in before `# end-of-header` (a cached module, a family file, a copy of the wheel's `generated/`) | the file hash covers the header too: status `corrupt`, regenerated (`generated/`: `StaleKernelWarning`, a cache copy); the line never runs, since the loader executes only the bytes that were checked (no re-read, no `__pycache__`) | `module-line-before-end-of-header`, `family-line-before-end-of-header` above; `test_cache_security.py` (`test_a_payload_in_*`, `test_a_line_before_end_of_header_in_generated_is_refused_without_running`) |
| module written by another SymPy or Numba version | header `# sympy X, numba Y` differs from the running versions: status `toolchain`, regenerated on load | `module-other-sympy` above |
| module for other expressions or another generator | inputs SHA-256 (expressions, families, generator source) differs: status `stale`, regenerated | `test_stale_and_corrupt_modules_are_regenerated` |
| a text-key index entry pointed at another (valid) module | used only if the module carries the entry's key (`# text-key:`) and inputs hash in its header; otherwise ignored, the SymPy route computes the surface's own points and rewrites the entry | `index-entry-other-module` above; `test_an_index_entry_pointed_at_another_module_is_ignored_and_rewritten` |
| a committed `generated/` module in any of those states | never rewritten behind the user's back: a `StaleKernelWarning` names the problem and the fix (`python scripts/generate_kernels.py`), and a regenerated copy in the cache is used | `test_builtin_problems_warn_with_the_fix` |
| `generate --check` on such a file | exit 1, `StaleKernelError` naming the file, its state and the one command that fixes it | `cli-generated-corrupt` above; `test_check_script_flags_an_edited_file` |
| the cache folder cannot be created | `OutputError` saying so and what to do | `cache-unwritable` above |
| a cache folder (or a subfolder: `index/`, `numba/`, ...) owned by another user or writable by group or others | `CacheSecurityError` before anything is read from it, naming the folder, `GOURSAT_SYM_CACHE` and the fix (`chmod 700 DIR` or a private folder); checked once per process and folder | `cache-open-to-others` above; `test_a_cache_folder_others_can_write_is_refused`, `test_a_cache_folder_owned_by_another_user_is_refused` |
| any umask (000 included) | cache folders are created 0700, files 0600 (modules, family files, index, code objects, Numba's `.nbi`/`.nbc`) | `test_every_cache_folder_is_0700_and_every_file_0600_under_umask_000` |
| a Numba cache file (`.nbi`, `.nbc`) truncated or random bytes | removed and the function compiled again, one `KernelCacheWarning` per folder and process; the next process loads the repaired cache | `test_damaged_numba_cache_files_are_removed_and_compiled_again` |
| a full disk (any `OSError`) while Numba saves its cache | one `KernelCacheWarning` per folder; the kernels run compiled but uncached and the call returns its result | `test_a_full_disk_while_numba_saves_is_a_warning_not_an_abort` |
| read-only HOME and read-only site-packages | Numba's cache is in `$GOURSAT_SYM_CACHE/numba/`, code objects in `code/`: the built-in banana computes and a second process compiles nothing; a `NUMBA_CACHE_DIR` the user set is kept when usable | `test_read_only_home_and_site_packages_do_not_matter`, `test_numba_cache_dir_set_by_the_user_is_kept_when_usable` |
| a generation killed in mid-write | writes go to a temporary file in the same folder, fsynced, then `os.replace`: the previous file is intact | `test_generation_killed_mid_write_leaves_the_previous_file` |
| four processes generating and compiling the same module at once | all succeed with identical results, one valid file remains, no temporary files, and a fifth process gets Numba cache hits | `test_four_processes_generate_and_compile_the_same_module` |
"""


_AT_H = re.compile(r"\(u, v, h\)=\([^,]+, [^,]+, ([^)]+)\)")

#: The README's summary of docs/errors.md lies between these markers (rewritten with the report).
README_SPAN = re.compile(
    r"(<!-- error-report: written by scripts/error_report.py -->)(.*?)(<!-- /error-report -->)", re.S
)


def readme_summary(n_api: int, n_cli: int, n_calls: int, n_nan: int, n_untyped: int, n_typed: int, n_inf: int) -> str:
    """The README's sentence on docs/errors.md, from the catalogue and the fuzz counts."""
    inf = f"the {n_inf} infinite results are all at h = h_max" if n_inf else "no result was infinite"
    return (
        f"[docs/errors.md](docs/errors.md) lists {n_api + n_cli} such inputs ({n_api} API, {n_cli} CLI) with the "
        "message each one raises (one parametrised test per row), and a fuzz report: "
        f"{n_calls} random valid calls of every public numeric function, edges of the domain favoured, gave "
        f"{n_nan} NaN, {n_untyped} untyped and {n_typed} typed errors; {inf}"
    )


def update_readme(path: Path, summary: str) -> None:
    """Replace the README's marked summary (atomically); a README without the markers is an error."""
    text = path.read_text(encoding="utf-8")
    new, n = README_SPAN.subn(lambda m: m.group(1) + summary + m.group(3), text)
    if n != 1:
        raise SystemExit(f"{path}: expected one '<!-- error-report ... -->' span, found {n}")
    if new != text:
        write_atomic(path, new)


def _clean(msg: str, tmp: Path) -> str:
    msg = msg.replace(str(tmp), "<tmp>").replace(str(cache_dir()), "<cache>")
    return msg.replace("|", "\\|").replace("\n", " ")


def catalogue_rows() -> tuple[list[str], list[str]]:
    rows, problems = [], []
    for c in CASES:
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d).resolve()
            out = run_case(c, tmp)
            left = leftovers(tmp)
            wrote = bool(c.writes) and (tmp / c.writes).exists()
            msg = _clean(out.message, tmp)
        if c.exc is None:
            ok = out.exc is None and out.status == c.fragment
            got = "recovers" if ok else (out.exc.__name__ if out.exc else "?")
            msg = f"no error: the module is regenerated (status after the call: `{out.status}`)" if ok else msg
        else:
            ok = out.exc is not None and issubclass(out.exc, c.exc) and c.fragment in out.message
            got = out.exc.__name__ if out.exc else "no error"
        if not ok or left or wrote:
            problems.append(f"{c.id}: got {got}: {msg} (leftovers {left}, wrote {wrote})")
        given = f" given `{c.setup}`" if c.setup else ""
        rows.append(
            f"| `{c.id}` | {c.area} | {c.bad} | `{_clean(display(c), Path('/nonexistent'))}`{given} | `{got}` | {msg} |"
        )
    return rows, problems


def fuzz(
    seeds: int,
) -> tuple[dict[str, collections.Counter], int, list[str], dict[str, str], dict[str, collections.Counter]]:
    base = random_family()
    bananas = [gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94, fold=f) for f in ("tangent", "none", "jun2")]
    counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    rejected, bad = 0, []
    examples: dict[str, str] = {}
    where: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        s = draw_profile(base, rng)
        calls = []
        if s is None:
            rejected += 1
        else:
            calls += [("profile." + n, f) for n, f in surface_calls(s, rng)]
        bn = bananas[seed % len(bananas)]
        calls += [("banana.surface." + n, f) for n, f in surface_calls(bn.surface, rng)] + banana_calls(bn, rng)
        for name, fn in calls:
            outcome, msg = classify(fn)
            counts[name][outcome] += 1
            if outcome.startswith("typed:"):
                examples.setdefault(name, msg)
                surf = s if name.startswith("profile.") else bn.surface
                m = _AT_H.search(msg)
                where[name.split(".")[-1]]["at h_max" if m and float(m.group(1)) == surf.h_max else "elsewhere"] += 1
            if not (outcome in ("finite", "inf") or outcome.startswith("typed:")):
                bad.append(f"seed {seed} {name}: {outcome}: {msg[:200]}")
    return counts, rejected, bad, examples, where


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=400)
    ap.add_argument("--out", default=str(ROOT / "docs" / "errors.md"))
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows, problems = catalogue_rows()
    t1 = time.perf_counter()
    counts, rejected, bad, examples, where = fuzz(a.seeds)
    t2 = time.perf_counter()
    total = collections.Counter()
    for c in counts.values():
        total.update(c)
    n_calls = sum(total.values())
    n_nan = total["nan"]
    n_untyped = sum(v for k, v in total.items() if k.startswith("untyped:"))
    text = [
        HEADER.format(date=datetime.date.today().isoformat()),
        f"## Bad inputs ({len(CASES)} cases: {sum(c.area == 'API' for c in CASES)} API, "
        f"{sum(c.area == 'CLI' for c in CASES)} CLI; {len(problems)} not as catalogued)\n",
        "| id | where | bad input | call | raises | message |",
        "|---|---|---|---|---|---|",
        *rows,
        POLICY,
        f"## No silent NaN: fuzz report ({a.seeds} seeds, {n_calls} calls, {t2 - t1:.0f} s)\n",
        "Each seed draws a random member of `tests/nan_probe.py`'s profile family (0–2 folds; "
        f"{rejected} draws were refused by the constructor's typed checks and skipped) and one of three bananas "
        "(tangent, no fold, fold at u_jun,2), then calls every public numeric function once at random valid "
        "inputs with the domain's edges favoured (range ends, folds, junctions, tangency points and 1e-12 off "
        "them; h = 0, 1e-300, 1e-12, h_max(1 - 1e-12), h_max). A typed error must say where; "
        "`tests/test_properties.py::test_no_silent_nan` runs the same check on Hypothesis-drawn seeds in CI.\n",
        f"**Inputs tried: {n_calls}. Finite results: {total['finite']}. Typed errors: "
        f"{sum(v for k, v in total.items() if k.startswith('typed:'))}. +-inf returned (h = h_max): "
        f"{total['inf']}. NaN returned: {n_nan}. "
        f"Untyped exceptions: {n_untyped}.**\n",
        "| function | calls | finite | +-inf | typed errors |",
        "|---|---|---|---|---|",
    ]
    for name in sorted(counts):
        c = counts[name]
        typed = ", ".join(f"{k[6:]} {v}" for k, v in sorted(c.items()) if k.startswith("typed:")) or "0"
        text.append(f"| `{name}` | {sum(c.values())} | {c['finite']} | {c['inf']} | {typed} |")
    at_max = sum(c["at h_max"] for c in where.values())
    elsewhere = sum(c["elsewhere"] for c in where.values())
    text.append(
        f"\nAt h = h_max the bending energy is +inf (it grows like log(1/(h_max - h))) and the curvatures that "
        "diverge at the meridian's ends (V2'^2 - h V1'^2 = 0) are +-inf: those are the +-inf results. "
        f"Of the typed errors, {at_max} report h = h_max exactly and {elsewhere} another h (or none)."
    )
    text.append(
        "\nFound and fixed by this fuzz (2026-12-13): at h = 1e-300 the grading toward a zero of w went "
        "below 1e-15, so Gauss-Kronrod nodes rounded onto the zero itself, where the bending density is "
        "0/0 (a NonFiniteError at h = 1e-300); panel widths are now floored at 1e-12 |u|. Before that, "
        "z(v, h) and points() failed for h within 1e-3 of h_max (rounding floored the Chebyshev tails at "
        "the square-root end points of z'); panels are now accepted on their integrated error."
    )
    if examples:
        text.append("\nExamples of the typed errors (one per function):\n")
        text += [f"* `{name}`: {_clean(msg, Path('/nonexistent'))[:300]}" for name, msg in sorted(examples.items())]
    text.append("")
    write_atomic(a.out, "\n".join(text))
    n_typed = sum(v for k, v in total.items() if k.startswith("typed:"))
    if Path(a.out).resolve() == (ROOT / "docs" / "errors.md").resolve():
        update_readme(
            ROOT / "README.md",
            readme_summary(
                sum(c.area == "API" for c in CASES),
                sum(c.area == "CLI" for c in CASES),
                n_calls,
                n_nan,
                n_untyped,
                n_typed,
                total["inf"],
            ),
        )
    print(
        f"wrote {a.out}: {len(CASES)} cases ({t1 - t0:.0f} s), {n_calls} fuzz calls ({t2 - t1:.0f} s), "
        f"NaN {n_nan}, untyped {n_untyped}, problems {len(problems)}"
    )
    for p in problems + bad:
        print("error:", p, file=sys.stderr)
    return 1 if problems or bad else 0


if __name__ == "__main__":
    sys.exit(main())

"""Every row of docs/errors.md (tests/error_catalogue.py): the type, a message fragment, no half-written file."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from error_catalogue import CASES, leftovers, run_case

ROOT = Path(__file__).resolve().parents[1]


# Cases that generate or regenerate kernel modules (a cold cache, a damaged module, generated/ checked): full runs.
COLD = {
    "cache-unwritable",
    "module-truncated",
    "module-hand-edited",
    "module-other-sympy",
    "cli-generated-corrupt",
    "module-line-before-end-of-header",
    "family-line-before-end-of-header",
    "index-entry-other-module",
}


@pytest.mark.parametrize(
    "case", [pytest.param(c, id=c.id, marks=[pytest.mark.slow] if c.id in COLD else []) for c in CASES]
)
def test_bad_input(case, tmp_path: Path) -> None:
    out = run_case(case, tmp_path)
    if case.exc is None:  # a kernel file that can be rebuilt: the call succeeds and the file is valid again
        assert out.exc is None, out.message
        assert out.status == case.fragment
    else:
        assert out.exc is not None and issubclass(out.exc, case.exc), f"got {out.exc}: {out.message}"
        assert case.fragment in out.message, out.message
        if case.exc is not SystemExit:  # argparse's own messages have their own style
            assert "expected" in out.message and "got" in out.message, out.message
            assert "Traceback" not in out.message and "np.float64" not in out.message, out.message
    assert not leftovers(tmp_path), leftovers(tmp_path)
    if case.writes:
        assert not (tmp_path / case.writes).exists(), f"{case.writes} was written"


def test_catalogue_is_large_and_distinct() -> None:
    ids = [c.id for c in CASES]
    assert COLD <= set(ids)
    assert len(set(ids)) == len(ids) >= 25
    assert {c.area for c in CASES} == {"API", "CLI"}
    assert sum(c.area == "CLI" for c in CASES) >= 10


def test_docs_table_lists_every_case_with_its_type() -> None:
    """docs/errors.md is written by scripts/error_report.py from this catalogue; it must be current."""
    text = (ROOT / "docs" / "errors.md").read_text(encoding="utf-8")
    rows = {m.group(1): m.group(0) for m in re.finditer(r"^\| `([a-zA-Z0-9-]+)` \|.*$", text, re.M)}
    missing = [c.id for c in CASES if c.id not in rows]
    assert not missing, f"rerun python scripts/error_report.py: missing rows {missing}"
    for c in CASES:
        name = c.exc.__name__ if c.exc is not None else "recovers"
        assert f"`{name}`" in rows[c.id], f"row {c.id} does not name {name}: rerun python scripts/error_report.py"


def test_readme_counts_come_from_the_catalogue_and_the_report() -> None:
    """The README's summary of docs/errors.md (written by scripts/error_report.py) states the catalogue's size
    and the report's fuzz counts; rerun the script after adding a row."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    span = re.search(
        r"<!-- error-report: written by scripts/error_report.py -->(.*?)<!-- /error-report -->", readme, re.S
    )
    assert span, "README.md lost its error-report markers"
    api, cli = sum(c.area == "API" for c in CASES), sum(c.area == "CLI" for c in CASES)
    assert f"lists {api + cli} such inputs ({api} API, {cli} CLI)" in span.group(1), (
        "rerun python scripts/error_report.py"
    )
    report = (ROOT / "docs" / "errors.md").read_text(encoding="utf-8")
    fuzz = re.search(r"\*\*Inputs tried: (\d+)\. .*?NaN returned: (\d+)\. Untyped exceptions: (\d+)\.\*\*", report)
    assert fuzz, "docs/errors.md has no fuzz summary"
    calls, nan, untyped = fuzz.groups()
    assert f"{calls} random valid calls" in span.group(1) and f"gave {nan} NaN, {untyped} untyped" in span.group(1)

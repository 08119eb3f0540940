"""The README cannot drift: its ``pycon`` blocks run as doctests, its command lines run and print what it shows.

A command block line ``$ goursat-sym ARGS   # comment`` is followed by the output the
README claims (possibly none); commands with output are compared line by line.
"""

from __future__ import annotations

import doctest
import re
import shlex
from pathlib import Path

import pytest

from goursat_sym.app.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"

#: Commands run by the fast test (seconds each); the others run in the slow one, or not at all (below).
FAST = ("verify", "energy", "run")
#: Too long for a test (the full figures, the benchmark) or a pair of commands on one line.
NOT_RUN = ("figures", "bench", "generate --check;")


def _commands() -> list[tuple[str, list[str]]]:
    """(command line, expected output lines) for each ``$ goursat-sym`` line of the README."""
    text = README.read_text(encoding="utf-8")
    out: list[tuple[str, list[str]]] = []
    for block in re.findall(r"```text\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            if line.startswith("$ goursat-sym "):
                out.append((line[2:].split("  #")[0].strip(), []))
            elif out and not line.startswith("$"):
                out[-1][1].append(line.rstrip())
    return out


def test_readme_pycon_blocks_run_as_doctests() -> None:
    res = doctest.testfile(
        str(README), module_relative=False, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    )
    assert res.attempted >= 20 and res.failed == 0


def _run(cmd: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> list[str]:
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(cmd)[1:]
    assert main(argv) == 0, f"{cmd}: {capsys.readouterr().err}"
    return [line.rstrip() for line in capsys.readouterr().out.splitlines()]


@pytest.mark.parametrize(
    "cmd, expected", [c for c in _commands() if c[0].split()[1] in FAST], ids=lambda x: str(x)[:40]
)
def test_readme_command_prints_what_the_readme_shows(
    cmd: str, expected: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    got = _run(cmd, tmp_path, monkeypatch, capsys)
    assert got == expected if expected else got


@pytest.mark.slow
@pytest.mark.parametrize(
    "cmd, expected",
    [c for c in _commands() if c[0].split()[1] not in FAST and not any(n in c[0] for n in NOT_RUN)],
    ids=lambda x: str(x)[:40],
)
def test_readme_other_commands_run(
    cmd: str, expected: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    got = _run(cmd, tmp_path, monkeypatch, capsys)
    if expected:
        assert got == expected


def test_readme_lists_every_command_it_claims() -> None:
    names = {c.split()[1] for c, _ in _commands()}
    assert {"verify", "energy", "run", "mesh", "plot", "figures", "sweep", "view"} <= names

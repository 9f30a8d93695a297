"""The README's `analyzer plan` examples are what the command prints: every line of each
example (``...`` stands for lines left out) appears in the real output, in order."""
import re
import shlex
from pathlib import Path

import pytest

from analyzer.cli import main

ROOT = Path(__file__).resolve().parent.parent


def examples():
    """[(argv, expected lines)] of the README's console blocks that run `analyzer plan`."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    out = []
    for block in re.findall(r"```\n(\$ analyzer plan .*?)```", text, flags=re.S):
        command, *lines = block.rstrip("\n").split("\n")
        out.append((shlex.split(command[2:])[1:], lines))
    return out


def test_the_readme_has_examples():
    assert len(examples()) >= 3


@pytest.mark.parametrize("argv, expected", examples(), ids=[" ".join(argv) for argv, _ in examples()])
def test_example_lines_are_the_output(argv, expected, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(argv) in (0, 1)
    printed = capsys.readouterr().out.splitlines()
    at = 0
    for line in (x for x in expected if x != "..."):
        assert line in printed[at:], f"README line not printed (in this order) by `analyzer plan {' '.join(argv)}`: {line}"
        at = printed.index(line, at) + 1

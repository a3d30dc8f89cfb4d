"""Keep the README true: its quickstart is what CI runs, its commands exist."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from uvms_dyn.cli import build_parser

REPOSITORY = Path(__file__).resolve().parents[1]
README = (REPOSITORY / "README.md").read_text()
CI_SCRIPT = (REPOSITORY / ".ci" / "run").read_text()


def _quickstart_commands() -> list[str]:
    section = README.split("## Quickstart", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```\n(.*?)```", section, re.DOTALL)
    assert block is not None, "the Quickstart section has no code block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def _subcommands() -> set[str]:
    parser = build_parser()
    actions = [a for a in parser._actions if a.dest == "command"]
    return set(actions[0].choices)


def test_quickstart_is_two_commands():
    assert len(_quickstart_commands()) == 2


def test_quickstart_installs_as_ci_does():
    install, tests = _quickstart_commands()
    assert 'pip install -e ".[dev]"' in install
    assert '\npip install -e ".[dev]"\n' in CI_SCRIPT
    assert tests == "pytest"
    assert CI_SCRIPT.rstrip().endswith("\npytest")


def test_quickstart_main_job_is_a_real_subcommand():
    install, _ = _quickstart_commands()
    job = install.rsplit("&&", 1)[1].split()
    assert job[0] == "uvms" and job[1] in _subcommands()


def test_every_uvms_command_in_readme_exists():
    mentioned = set(re.findall(r"`uvms ([a-z]+)", README))
    assert mentioned, "the README mentions no uvms command"
    assert mentioned <= _subcommands()


@pytest.mark.parametrize("heading", ["Use it from Python", "Controllers"])
def test_python_example_prints_what_the_readme_says(capsys, heading):
    section = README.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    printed = re.search(r"prints[^\n]*\n\n```\n(.*?)```", section, re.DOTALL)
    assert code is not None and printed is not None
    exec(compile(code.group(1), "README.md", "exec"), {})
    assert capsys.readouterr().out == printed.group(1)

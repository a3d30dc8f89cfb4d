"""Keep the README and the docs pages true: the quickstart is what CI runs, the commands exist,
the Python examples print what the pages say, and the README fits on a screen or two."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from uvms_dyn.cli import build_parser

REPOSITORY = Path(__file__).resolve().parents[1]
README = (REPOSITORY / "README.md").read_text()
PAGES = {
    path.relative_to(REPOSITORY).as_posix(): path.read_text()
    for path in [REPOSITORY / "README.md", *sorted((REPOSITORY / "docs").glob("*.md"))]
}
"""The README and every page in ``docs/``, by their path from the repository root."""
README_MAX_LINES = 250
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


def test_readme_fits_on_a_screen_or_two():
    lines = len(README.splitlines())
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines, at most {README_MAX_LINES}"


def test_every_uvms_command_in_readme_exists():
    mentioned = set(re.findall(r"`uvms ([a-z]+)", README))
    assert mentioned, "the README mentions no uvms command"
    assert mentioned <= _subcommands()


@pytest.mark.parametrize("page", sorted(PAGES))
def test_every_uvms_command_in_a_page_exists(page):
    mentioned = set(re.findall(r"`uvms ([a-z]+)", PAGES[page]))
    assert mentioned <= _subcommands(), f"{page}: {sorted(mentioned - _subcommands())}"


EXAMPLES = [("README.md", "Use it from Python"), ("docs/controllers.md", "At a glance")]
"""(page, section heading) of each Python example whose printed output the page shows."""


def test_every_python_example_with_its_output_is_run():
    """A page that shows a Python block and what it prints is listed in :data:`EXAMPLES`."""
    shown = {
        page
        for page, text in PAGES.items()
        if re.search(r"```python\n.*?```\s*\n+prints", text, re.DOTALL)
    }
    assert shown <= {page for page, _ in EXAMPLES}


@pytest.mark.parametrize(("page", "heading"), EXAMPLES)
def test_python_example_prints_what_the_page_says(capsys, page, heading):
    section = PAGES[page].split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    printed = re.search(r"prints[^\n]*\n\n```\n(.*?)```", section, re.DOTALL)
    assert code is not None and printed is not None
    exec(compile(code.group(1), page, "exec"), {})
    assert capsys.readouterr().out == printed.group(1)

"""Mistakes every sub-command can make are reported the same way: one line, exit status 2."""

from __future__ import annotations

import tomllib

import pytest

from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.cli import main
from uvms_dyn.experiment.tomlio import toml_text


@pytest.mark.parametrize("command", ["run", "bounds", "view"])
def test_a_scenario_without_controllers_is_one_error_for_every_command(command, tmp_path, capsys):
    data = tomllib.loads((SCENARIO_DIR / "paper_step1.toml").read_text())
    data["controllers"] = {}
    path = tmp_path / "none.toml"
    path.write_text(toml_text(data))
    status = main([command, str(path), "--duration", "0.2", "--out", str(tmp_path / "out")])
    error = capsys.readouterr().err
    assert status == 2
    assert error == f"uvms {command}: error: {path}: names no controllers; give one with -c NAME\n"
    assert not (tmp_path / "out").exists()

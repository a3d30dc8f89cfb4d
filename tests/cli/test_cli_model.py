"""``uvms model``: the arm summary as text and JSON, and its one-line errors."""

from __future__ import annotations

import json

import pytest

from uvms_dyn import load_arm
from uvms_dyn.assets import SHIPPED_ARM
from uvms_dyn.cli import main


def test_cli_model_text(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    assert "upper_arm" in out and "shoulder" in out and "[-30, 180]" in out


def test_cli_model_json(capsys):
    assert main(["model", str(SHIPPED_ARM), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [link["name"] for link in summary["links"]][:2] == ["neck_link", "upper_arm"]
    assert [joint["name"] for joint in summary["joints"]] == list(load_arm().joint_names)
    upper = summary["links"][1]
    # Net weight in water: (2.0 kg - 1000 kg/m^3 * 0.0016 m^3) * 9.81 m/s^2.
    assert upper["net_weight_in_water_N"] == pytest.approx(0.4 * 9.81, rel=1e-12)


def test_cli_reports_model_errors(tmp_path, capsys):
    assert main(["model", str(tmp_path / "none.urdf")]) == 2
    assert "error: URDF file not found" in capsys.readouterr().err

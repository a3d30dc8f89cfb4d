"""`uvms run` end to end through the CLI entry point and the console script."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from uvms_dyn.cli import main
from uvms_dyn.cli.run import metrics_table
from uvms_dyn.experiment.record import load_run


def test_run_prints_metrics_and_writes_runs(tmp_path, capsys):
    out = tmp_path / "runs"
    status = main(
        ["run", "paper_step1", "-c", "pid", "-c", "smc", "--duration", "0.5", "--out", str(out),
         "--figure"]
    )  # fmt: skip
    printed = capsys.readouterr().out
    assert status == 0
    assert "paper_step1 / pid (preset default): completed" in printed
    assert "overshoot_deg" in printed and "steady_state_error_deg" in printed
    for controller in ("pid", "smc"):
        record = load_run(out / controller)
        assert record.controller == controller and record.samples == 51
        assert record.provenance["command"]
        assert (out / controller / "run.png").read_bytes()[:4] == b"\x89PNG"
    assert metrics_table(load_run(out / "pid")) in printed  # the saved run prints the same
    assert not (out / "pid" / "playback.html").exists()  # only with --html
    main(["run", "paper_step1", "-c", "pid", "--duration", "0.2", "--out", str(out / "plain")])
    assert not (out / "plain" / "pid" / "run.png").exists()  # only with --figure
    # The stored scenario is a scenario again (provenance is ignored when loading).
    assert main(["run", str(out / "pid" / "scenario.toml"), "-c", "pid", "--duration", "0.2"]) == 0


def test_run_html_writes_a_standalone_page_into_the_run(tmp_path, capsys):
    out = tmp_path / "runs"
    arguments = ["run", "paper_step1", "-c", "pid", "--duration", "0.5", "--html"]
    assert main(arguments) == 2
    assert "give --out DIR" in capsys.readouterr().err
    assert main([*arguments, "--out", str(out)]) == 0
    page = (out / "pid" / "playback.html").read_text()
    # The page embeds the viewer and the animation (tests/viz/test_viz.py renders such pages).
    assert page.lstrip().lower().startswith("<!doctype html") and len(page) > 100_000
    assert f"playback page {out / 'pid' / 'playback.html'}" in capsys.readouterr().out


def test_run_refuses_an_existing_directory_unless_forced(tmp_path, capsys):
    out = tmp_path / "runs"
    arguments = ["run", "paper_sine", "-c", "pid", "--duration", "0.2", "--out", str(out)]
    assert main(arguments) == 0
    assert main(arguments) == 2
    assert "already exists" in capsys.readouterr().err
    assert main([*arguments, "--force"]) == 0


@pytest.mark.parametrize(
    ("arguments", "fragment"),
    [
        (["--set", "simulation.durtion=1"], "did you mean 'simulation.duration'"),
        (["--set", "reference.target=[1, 2]"], "expected 4 numbers"),
        (["-c", "bogus"], "unknown controller 'bogus'"),
        (["--preset", "fast"], "unknown preset 'fast'"),
    ],
)
def test_run_errors_are_one_line_messages(arguments, fragment, capsys):
    status = main(["run", "paper_step1", "--duration", "0.2", *arguments])
    error = capsys.readouterr().err
    assert status == 2
    assert error.startswith("uvms run: error: ") and fragment in error
    assert "Traceback" not in error


def test_run_reports_divergence_and_keeps_the_partial_run(tmp_path, capsys):
    out = tmp_path / "runs"
    status = main(
        ["run", "paper_step2", "-c", "pid", "--duration", "2", "--out", str(out),
         "--set", "simulation.saturation_time=0.1"]
    )  # fmt: skip
    assert status == 1
    assert "saturated" in capsys.readouterr().err
    record = load_run(out / "pid")
    assert record.diverged and record.status.startswith("diverged")


def test_console_script_entry_point(tmp_path):
    script = Path(sys.executable).with_name("uvms")
    command = [str(script)] if script.exists() else [shutil.which("uvms") or "uvms"]
    result = subprocess.run(
        [*command, "run", "paper_step1", "-c", "pid", "--duration", "0.2",
         "--out", str(tmp_path / "r")],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "paper_step1 / pid" in result.stdout
    index = json.loads((tmp_path / "r" / "pid" / "run.json").read_text())
    assert index["controller"] == "pid" and index["status"] == "completed"

"""examples/: a user's controller (fourier_fat) through ``uvms run``, ``uvms bounds``, campaigns."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from uvms_dyn.campaign import load_campaign
from uvms_dyn.cli import main
from uvms_dyn.errors import CampaignError
from uvms_dyn.experiment.record import load_run

REPOSITORY = Path(__file__).resolve().parents[1]
FOURIER = "examples.fourier_fat:fourier_fat"


@pytest.fixture
def in_the_repository(monkeypatch, fresh_registry):
    """The working directory is the repository's and not on sys.path (as for `uvms`)."""
    monkeypatch.chdir(REPOSITORY)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", ".", str(REPOSITORY))])


def test_uvms_run_runs_the_example_controller_and_records_it(in_the_repository, tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["run", "any_sine", "-c", f"{FOURIER}@slow", "--duration", "4",
                 "--out", str(out)]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert f"{FOURIER}@slow: run written to" in printed
    assert "any_sine / fourier_fat (preset slow): completed" in printed
    record = load_run(out / f"{FOURIER}@slow")
    assert record.controller == "fourier_fat" and not record.diverged
    assert record.provenance["controller"] == f"{FOURIER}@slow"
    assert record.provenance["preset"] == "slow"
    assert np.all(np.isfinite(record.H_hat)) and np.abs(record.H_hat[-1]).max() > 0.0  # it adapts
    assert all(math.isfinite(x) for x in record.metrics["rmse_deg"])


def test_uvms_bounds_analyses_the_example_controller(in_the_repository, tmp_path, capsys):
    out = tmp_path / "bounds"
    assert main(["bounds", "any_sine", "-c", FOURIER, "--duration", "4", "--orders", "2,4",
                 "--out", str(out)]) == 0  # fmt: skip
    assert "any_sine / fourier_fat (preset default): completed" in capsys.readouterr().out
    analysis = json.loads((out / "bounds.json").read_text())
    assert analysis["controller"] == "fourier_fat"
    assert (out / "run").is_dir()


def test_uvms_bounds_on_a_saved_run_imports_the_controller_again(
    in_the_repository, tmp_path, capsys
):
    """As in a new process: the run's provenance names the module to import."""
    from uvms_control import registry

    out = tmp_path / "runs"
    assert main(["run", "any_sine", "-c", FOURIER, "--duration", "3", "--out", str(out)]) == 0
    del registry._REGISTRY["fourier_fat"]
    for name in [m for m in sys.modules if m.split(".")[0] == "examples"]:
        del sys.modules[name]
    assert main(["bounds", str(out / FOURIER), "--orders", "2", "--out",
                 str(tmp_path / "bounds")]) == 0  # fmt: skip
    assert "fourier_fat" in registry._REGISTRY
    assert json.loads((tmp_path / "bounds" / "bounds.json").read_text())["controller"] == (
        "fourier_fat")  # fmt: skip


def test_a_campaign_lists_the_example_controller_with_a_preset(in_the_repository, tmp_path):
    path = tmp_path / "c.toml"
    head = 'scenario = "any_sine"\nduration = 1.0\nsamples = 1\n'
    path.write_text(head + f'controllers = ["pid", "{FOURIER}@slow"]\n')
    campaign = load_campaign(path)
    assert [c.label for c in campaign.controllers] == ["pid", f"{FOURIER}@slow"]
    assert campaign.controllers[1].registry_name == "fourier_fat"
    path.write_text(head + f'controllers = ["{FOURIER}@fast"]\n')
    with pytest.raises(CampaignError, match=r"fourier_fat: unknown preset 'fast'; valid presets: "
                                            r"default, slow"):  # fmt: skip
        load_campaign(path)

"""``--arm NAME`` in a campaign is the arm of ``uvms run --arm NAME``: its URDF and its overlay.

The pool arm ships an overlay (``urdf/uvms_arm_pool.toml``: the fitted sensor, T_s and the
rig's step smoothing).
A campaign row run with ``--arm pool`` is run again by ``uvms run --arm pool`` with the row's
seed and drawn values as ``--set``: the metrics are the same numbers. And the campaign's store
names the arm by its content: a copy of the checkout elsewhere resumes it without running again.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

from tests.campaign.conftest import campaign_command
from tests.support.checkout import checkout_environment, copy_checkout
from uvms_dyn import assets
from uvms_dyn.campaign import adapter, load_campaign, run_campaign
from uvms_dyn.campaign.evaluation import metric_columns
from uvms_dyn.campaign.store import read_table
from uvms_dyn.cli import main
from uvms_dyn.experiment.record import load_run

POOL = """
name = "pool"
scenario = "paper_step1"
duration = 2.0
controllers = ["pid"]
samples = 1
seed = 5
[perturb]
"actuator.deadband" = { relative = 0.2 }
"""
JOINTS = ("neck", "shoulder", "elbow", "wrist", "claw")


@pytest.fixture(scope="module")
def overlay():
    """The pool arm's overlay: dotted scenario key → value (sensor and Ts)."""
    keys = assets.arm_overlay(assets.arm_path("pool"))
    assert {"sensor.noise", "simulation.control_period"} <= set(keys)
    return keys


def test_a_campaigns_arm_brings_its_overlay(tmp_path, overlay):
    path = tmp_path / "pool.toml"
    path.write_text(POOL)
    campaign = load_campaign(path, arm="pool")
    assert list(campaign.base_overrides[0][: 1 + len(overlay)]) == assets.arm_overrides("pool")
    scenario = adapter.load(campaign.scenarios[0], campaign.base_overrides[0])
    for key, value in overlay.items():
        table, name = key.split(".")
        assert np.all(getattr(getattr(scenario, table), name) == np.asarray(value)), key


def test_a_perturbed_key_wins_over_the_overlay_as_set_does_over_arm(tmp_path, overlay):
    """The overlay comes right after ``arm.urdf``; the campaign's own keys come later."""
    path = tmp_path / "noisy.toml"
    path.write_text(POOL + '"sensor.noise" = { uniform = [0.3, 0.4] }\n')
    campaign = load_campaign(path, arm="pool")
    (noise,) = (p for p in campaign.perturbations if p.key == "sensor.noise")
    assert noise.extremes(0) == [0.3, 0.4]
    assert overlay["sensor.noise"] < 0.3


@pytest.fixture(scope="module")
def pool_campaign(tmp_path_factory):
    """POOL on the pool arm, its one row and its kept run record."""
    folder = tmp_path_factory.mktemp("pool")
    path = folder / "pool.toml"
    path.write_text(POOL)
    result = run_campaign(
        path, folder / "out", jobs=1, arm="pool", keep_records=True, progress=False
    )
    (row,) = read_table(result.table)
    (record,) = (folder / "out" / "records").iterdir()
    return folder, row, load_run(record)


def test_the_campaigns_run_has_the_overlays_sensor_and_period(pool_campaign, overlay):
    _, row, record = pool_campaign
    assert row["status"] == "ok"
    assert record.provenance["arm"] == str(assets.arm_path("pool"))
    for key, value in overlay.items():
        table, name = key.split(".")
        assert record.scenario[table][name] == value, key
    assert record.metrics["control_period_s"] == overlay["simulation.control_period"]


def test_a_campaign_row_is_uvms_run_with_the_rows_overrides(pool_campaign):
    folder, row, _ = pool_campaign
    drawn = [f"actuator.{j}.deadband={json.dumps(row[f'actuator.{j}.deadband'])}" for j in JOINTS]
    settings = [f"simulation.seed={row['simulation.seed']}", *drawn]
    out = folder / "run"
    command = ["run", "paper_step1", "-c", "pid", "--arm", "pool", "--duration", "2",
               "--out", str(out)]  # fmt: skip
    assert main([*command, *(f"--set={text}" for text in settings)]) == 0
    metrics = metric_columns(load_run(out / "pid").metrics)
    assert metrics and {column: row[column] for column in metrics} == metrics


def test_a_campaign_on_the_pool_arm_resumes_from_another_checkout(pool_campaign, tmp_path):
    folder, _, _ = pool_campaign
    other = copy_checkout(tmp_path / "other")
    store = tmp_path / "out"
    shutil.copytree(folder / "out", store)
    command = campaign_command(folder / "pool.toml", store, "--resume", "--arm", "pool")
    done = subprocess.run(
        [*command, "--jobs", "1"], cwd=other, env=checkout_environment(other),
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert "1 runs: 1 ok, 0 diverged, 0 failed (1 stored before)" in done.stdout
    manifest = json.loads((store / "manifest.json").read_text())
    assert manifest["arm"] == str((other / "urdf" / "uvms_arm_pool.urdf").resolve())

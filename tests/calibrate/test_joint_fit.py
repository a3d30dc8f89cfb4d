"""The joint fit on a toy: every table, a per-joint sensor key, a structural screening."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.calibrate.toy import OPTIMUM, RATE_NOISE, SMOOTHING, toy_joint_evaluate
from uvms_dyn.calibrate.config import load_config
from uvms_dyn.calibrate.family import Family, Setting
from uvms_dyn.calibrate.run import run_calibration
from uvms_dyn.errors import CalibrationError

TOY = """
name = "toy_joint"
seed = 5
[fit]
scenario = "paper_sine"
controller = "asmc_pid_fat"
preset = "paper"
tables = ["table2", "table3", "table4", "table5"]
[joint_parameters]
no_load_speed = { bounds = [0.05, 0.5], scale = "log" }
dead_time = { bounds = [0.01, 0.5], scale = "log" }
rate_noise = { key = "sensor.rate_noise", bounds = [0.05, 2.0], scale = "log" }
[reading]
control_period = [0.01]
[departure]
lambda1_scale = { bounds = [1e-6, 1.0], scale = "log" }
[screening]
samples = 2
[structures]
samples = 6
[structures.prefilter]
description = "the step is smoothed"
joint_parameters.smoothing = { key = "reference.smoothing", bounds = [0.2, 6.0], scale = "log" }
[structures.offset_reading]
steady_metric = "steady_state_offset_deg"
[optimizer]
restarts = 1
population = 8
generations = 80
sigma0 = 0.3
discrete_rounds = 0
[profiles]
points = 2
[start]
smoothing = 1.0
"""


@pytest.fixture(scope="module")
def joint_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("toy_joint")
    config = folder / "toy.toml"
    config.write_text(TOY)
    outcome = run_calibration(
        config, folder / "out", jobs=1, ship_files=False, progress=False,
        evaluate=toy_joint_evaluate,
    )  # fmt: skip
    return config, outcome


def test_the_screening_picks_the_structure_that_can_fit_the_steps(joint_run):
    result = joint_run[1].result
    screened = result["structures"]["candidates"]
    assert list(screened) == ["base", "prefilter", "offset_reading"]
    assert all(len(c["objectives"]) == 1 + 6 for c in screened.values())
    # the toy's offset reading has no column: every step number counts 100 times off
    assert screened["offset_reading"]["best_objective"] > screened["base"]["best_objective"]
    assert result["structures"]["chosen"] == result["structure"] == "prefilter"


def test_the_joint_fit_recovers_every_parameter_of_the_toy(joint_run):
    result = joint_run[1].result
    best = result["best"]["setting"]
    assert result["best"]["objective"] < 1e-3  # Σr² over 36 numbers
    for index, joint in enumerate(("neck", "shoulder", "elbow", "wrist")):
        np.testing.assert_allclose(best["joints"][joint]["smoothing"], SMOOTHING, rtol=0.03)
        np.testing.assert_allclose(
            best["joints"][joint]["no_load_speed"], OPTIMUM["no_load_speed"][index], rtol=0.03
        )
        np.testing.assert_allclose(
            best["joints"][joint]["rate_noise"], RATE_NOISE[index], rtol=0.03
        )
    fit = result["validation"]["fit"]
    assert (fit["count"], fit["within"]) == (36, 36)
    assert result["validation"]["held_out_steps_count"] == 0  # the steps are fitted


def test_a_per_joint_key_is_a_list_and_smoothing_reaches_only_step_scenarios(joint_run):
    config = load_config(joint_run[0]).with_structure("prefilter")
    family = Family(config, departure=True)
    units = {name: np.full(size, 0.5) for name, size in family.blocks.items()}
    setting = family.setting(units, config.start_reading())
    sine = dict(o.split("=", 1) for o in family.candidate(setting).overrides)
    step = dict(o.split("=", 1) for o in family.candidate(setting, "paper_step1").overrides)
    assert "reference.smoothing" not in sine and "reference.smoothing" in step
    assert len(json.loads(sine["sensor.rate_noise"])) == 4  # one per controlled joint
    assert len(json.loads(step["reference.smoothing"])) == 4
    actuators = family.candidate(setting).actuators
    assert all("rate_noise" not in dict(values) for _, values in actuators)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('tables = ["table2", "table3", "table4", "table5"]', 'tables = ["table2"]',
         r"tables = \['table2'\]: expected \['table4', 'table5'\] among them"),
        ('tables = ["table2", "table3", "table4", "table5"]', 'tables = ["table9"]',
         r"expected a non-empty list of"),
        ('rate_noise = { key = "sensor.rate_noise"', 'rate_noise = { key = "water.density"',
         r"joint_parameters.rate_noise.key = 'water.density': expected one of"),
        ('steady_metric = "steady_state_offset_deg"', 'steady_metric = "max"',
         r"structures.offset_reading.steady_metric = 'max': expected one of"),
        ("[structures.offset_reading]", "[structures.base]", r"the name of the file's family"),
    ],
)  # fmt: skip
def test_bad_joint_fit_files_are_named(tmp_path, old, new, message):
    path = tmp_path / "bad.toml"
    path.write_text(TOY.replace(old, new))
    with pytest.raises(CalibrationError, match=message):
        load_config(path)


def test_a_setting_read_back_from_json_gives_the_same_runs(joint_run):
    """A stored result's JSON sorts the joints; its lists still follow the scenario's order."""
    config = load_config(joint_run[0]).with_structure("prefilter")
    family = Family(config, departure=True)
    units = {name: np.linspace(0.2, 0.8, size) for name, size in family.blocks.items()}
    for joint, vector in zip(family.joints, np.linspace(0.1, 0.9, 4), strict=True):
        units[joint] = np.full(len(units[joint]), vector)  # every joint its own values
    setting = family.setting(units, config.start_reading())
    again = Setting.from_dict(json.loads(json.dumps(setting.as_dict(), sort_keys=True)))
    assert list(again.joints) != list(family.joints)  # sorted: elbow first
    for scenario in ("paper_sine", "paper_step1"):
        ours, theirs = (family.candidate(s, scenario) for s in (setting, again))
        assert ours.actuators == theirs.actuators
        assert sorted(ours.overrides) == sorted(theirs.overrides)

"""The calibration end to end on a toy with a known optimum: the real engine, store and search."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from tests.calibrate.toy import OPTIMUM, toy_evaluate
from uvms_dyn.calibrate.config import load_config
from uvms_dyn.calibrate.objective import PENALTY_RATIO, log_ratio
from uvms_dyn.calibrate.run import run_calibration
from uvms_dyn.errors import CalibrationError

TOY = """
name = "toy"
seed = 4
[fit]
scenario = "paper_sine"
controller = "asmc_pid_fat"
preset = "paper"
lag_metric = "reversal_dwell_s"
arm = "uvms_arm"
[joint_parameters]
no_load_speed = { bounds = [0.05, 0.5], scale = "log" }
dead_time = { bounds = [0.01, 0.5], scale = "log" }
[shared_parameters]
rate_noise = { key = "sensor.rate_noise", bounds = [0.01, 3.0], scale = "log" }
[reading]
control_period = [0.01]
[departure]
lambda1_scale = { bounds = [1e-6, 1.0], scale = "log" }
[screening]
samples = 4
[optimizer]
restarts = 2
population = 6
generations = 60
sigma0 = 0.3
[profiles]
points = 3
"""


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("toy")
    config = folder / "toy.toml"
    config.write_text(TOY)
    outcome = run_calibration(
        config, folder / "out", jobs=1, ship_files=False, progress=False, evaluate=toy_evaluate
    )
    return config, folder, outcome


def test_the_toy_optimum_is_recovered_through_the_engine_and_the_store(toy_run):
    _, folder, outcome = toy_run
    result = outcome.result
    assert result["departure"] is True  # the literal λ1 is 1000 times the toy's: not smooth
    assert result["screening"]["smooth_runs"] == 0
    best = result["best"]["setting"]
    assert result["best"]["objective"] < 2e-3  # Σr² over 20 numbers: r ~ 1 %
    for index, joint in enumerate(("neck", "shoulder", "elbow", "wrist")):
        for name in ("no_load_speed", "dead_time"):
            np.testing.assert_allclose(
                best["joints"][joint][name], OPTIMUM[name][index], rtol=0.03, err_msg=name
            )
    np.testing.assert_allclose(best["shared"]["rate_noise"], OPTIMUM["rate_noise"], rtol=0.03)
    np.testing.assert_allclose(
        best["scales"]["lambda1_scale"], OPTIMUM["lambda1_scale"], rtol=0.03
    )
    assert result["validation"]["fit"]["within"] == 20
    stored = sorted((folder / "out" / "rows").glob("*.json"))
    assert len(stored) == result["evaluations"]["simulated"] > 0
    assert (folder / "out" / "results.parquet").is_file()
    assert "Identifiability" in outcome.report.read_text()


def test_profiles_find_every_toy_parameter_determined(toy_run):
    profiles = toy_run[2].result["profiles"]
    verdicts = {k: v["verdict"] for k, v in profiles.items() if isinstance(v, dict)}
    assert len(verdicts) == 2 * 4 + 2
    assert set(verdicts.values()) <= {"determined", "weakly determined"}


def test_a_killed_calibration_resumes_to_the_same_result(toy_run, tmp_path):
    config, folder, outcome = toy_run
    copy = tmp_path / "out"
    shutil.copytree(folder / "out", copy)
    rows = sorted((copy / "rows").glob("*.json"))
    for path in rows[::3]:  # a third of the evaluations never finished
        path.unlink()
    for name in ("result.json", "report.md", "sessions.json"):
        (copy / name).unlink()
    resumed = run_calibration(
        config, copy, jobs=1, resume=True, ship_files=False, progress=False,
        evaluate=toy_evaluate,
    )  # fmt: skip
    assert resumed.result["evaluations"]["simulated"] == len(rows[::3])
    for key in ("setting", "objective", "key", "residuals"):
        assert resumed.result["best"][key] == outcome.result["best"][key]
    assert resumed.result["restarts"] == outcome.result["restarts"]
    with pytest.raises(Exception, match="already exists; pass --resume"):
        run_calibration(config, copy, jobs=1, ship_files=False, evaluate=toy_evaluate)


def test_log_ratio_penalises_missing_and_non_positive_numbers():
    paper = np.array([2.0, 2.0, 2.0, 2.0])
    r = log_ratio(np.array([2.0, np.nan, -1.0, 2e6]), paper)
    penalty = math.log(PENALTY_RATIO)
    np.testing.assert_allclose(r, [0.0, penalty, -penalty, penalty])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('seed = 4\nbogus = 1', r"bogus = 1: unknown key"),
        ('[joint_parameters]\nno_load_speed = { bounds = [0.5, 0.05] }',
         r"bounds = \[0.5, 0.05\]: expected finite 0 <= low < high"),
        ('[joint_parameters]\nno_load_speed = { bounds = [0.0, 1.0], scale = "log" }',
         r"a log scale needs low > 0"),
        ('[reading]\na_matrix = ["upside_down"]', r"a_matrix = 'upside_down'"),
        ('[optimizer]\nmethod = "nelder"', r"method = 'nelder': expected 'cma'"),
    ],
)  # fmt: skip
def test_bad_calibration_files_are_named(tmp_path, change, message):
    text = TOY
    table = change.split("\n")[0]
    if table.startswith("["):
        start = text.index(table)
        end = text.find("\n[", start + 1)
        text = text[:start] + change + "\n" + (text[end + 1 :] if end > 0 else "")
    else:
        text = text.replace("seed = 4", change)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(CalibrationError, match=message):
        load_config(path)


def test_the_shipped_calibration_file_is_valid():
    from uvms_dyn.calibrate.ship import CALIBRATION_DIR

    for name in ("pool.toml", "pool_sine.toml"):
        config = load_config(CALIBRATION_DIR / name)
        assert config.optimizer.restarts >= 2
        assert [p.name for p in config.departure] == ["lambda1_scale", "lambda2_scale"]
        assert json.dumps(config.start_reading())
    joint = load_config(CALIBRATION_DIR / "pool.toml")
    assert joint.tables == ("table2", "table3", "table4", "table5")
    assert len(joint.structures) >= 2
    assert load_config(CALIBRATION_DIR / "pool_sine.toml").tables == ("table4", "table5")


def test_a_candidates_actuator_values_override_the_scenarios_per_joint():
    """The candidate's values land on its joints; the other joints keep the scenario's keys
    (every joint's and their own ``[actuator.<joint>]``)."""
    from uvms_dyn.calibrate.evaluation import candidate_plant
    from uvms_dyn.experiment.scenario import load_scenario

    scenario = load_scenario(
        "paper_sine", ["actuator.deadband=2.5", "actuator.elbow.dead_time=0.07"]
    )
    candidate = (("neck", (("deadband", 4.0), ("stiction", 3.0))),)
    bank = candidate_plant(scenario, candidate).actuators
    params = dict(zip(bank.joint_names, bank.params, strict=True))
    assert (params["neck"].deadband, params["neck"].stiction) == (4.0, 3.0)
    assert params["shoulder"].deadband == 2.5 and params["elbow"].dead_time == 0.07
    assert params["elbow"].deadband == 2.5 and params["shoulder"].stiction == 0.0


def test_the_base_arms_overlay_applies_under_the_fitted_sensor_and_period(tmp_path):
    """As ``uvms run --arm pool``: the overlay's keys, and the fitted ones over them."""
    from uvms_dyn import assets
    from uvms_dyn.calibrate.family import Family
    from uvms_dyn.experiment.scenario import load_scenario

    path = tmp_path / "pool_base.toml"
    path.write_text(TOY.replace('arm = "uvms_arm"', 'arm = "pool"'))
    config = load_config(path)
    family = Family(config, departure=False)
    assert list(family.base) == assets.arm_overrides("pool")
    units = {name: [0.5] * size for name, size in family.blocks.items()}
    setting = family.setting(units, config.start_reading())
    candidate = family.candidate(setting)
    scenario = load_scenario(candidate.scenario, candidate.overrides)
    overlay = assets.arm_overlay(assets.arm_path("pool"))
    assert np.all(scenario.sensor.noise == overlay["sensor.noise"])  # not fitted: the overlay's
    assert np.all(scenario.sensor.rate_noise == setting.shared["rate_noise"])  # fitted: over it
    assert not np.all(setting.shared["rate_noise"] == np.asarray(overlay["sensor.rate_noise"]))
    assert scenario.simulation.control_period == 0.01  # the reading's T_s, not the overlay's


def test_the_result_records_the_arm_and_a_fitted_overlay_keeps_the_base_overlays_keys(toy_run):
    from uvms_dyn import assets
    from uvms_dyn.calibrate.run import stored_result

    config, _, outcome = toy_run
    provenance = outcome.result["provenance"]
    assert (provenance["arm"], provenance["arm_overlay"]) == (str(assets.SHIPPED_ARM), {})
    pool = assets.arm_path("pool")
    keys = stored_result(outcome.result, load_config(config), pool)["scenario_keys"]
    overlay = assets.arm_overlay(pool)
    fitted = outcome.result["stored"]["scenario_keys"]
    assert keys == {**overlay, **fitted} and keys["sensor.noise"] == overlay["sensor.noise"]


RESUME = """
import json, sys
import uvms_dyn
from tests.calibrate.toy import toy_evaluate
from uvms_dyn.calibrate.run import run_calibration
outcome = run_calibration(sys.argv[1], sys.argv[2], jobs=1, resume=True, ship_files=False,
                          progress=False, evaluate=toy_evaluate)
print(json.dumps({"package": uvms_dyn.__file__, "best": outcome.result["best"]["key"],
                  "evaluations": outcome.result["evaluations"]}))
"""


def test_a_calibration_resumes_from_another_checkout_without_running_again(toy_run, tmp_path):
    """The store's keys hold no path: a copy of the checkout elsewhere finds every evaluation."""
    import subprocess
    import sys

    from tests.support.checkout import checkout_environment, copy_checkout

    config, folder, outcome = toy_run
    other = copy_checkout(tmp_path / "other")
    store = tmp_path / "out"
    shutil.copytree(folder / "out", store)
    done = subprocess.run(
        [sys.executable, "-c", RESUME, str(config), str(store)], cwd=other,
        env=checkout_environment(other), capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    resumed = json.loads(done.stdout.splitlines()[-1])
    assert resumed["package"] == str(other / "uvms_dyn" / "__init__.py")
    assert resumed["evaluations"]["simulated"] == 0
    assert resumed["evaluations"]["total"] == outcome.result["evaluations"]["total"]
    assert resumed["best"] == outcome.result["best"]["key"]

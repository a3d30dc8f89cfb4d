"""The one door to the experiment wing: the oracle's nominal model, and a run as a row."""

from __future__ import annotations

from uvms_dyn.campaign.adapter import RunRequest, nominal_value, simulate_run, targets
from uvms_dyn.campaign.evaluation import RunTask, evaluate_run, metric_columns, metric_name
from uvms_dyn.experiment.scenario import load_scenario

BASE = ('controllers.names=["computed_torque", "asmc_pid_fat"]', "simulation.seed=5")
DRAWN = (*BASE, "actuator.deadband=4.5", "water.current.velocity=[0.3, 0.1, 0.0]")


def _voltages(oracle):
    request = RunRequest("paper_step1", DRAWN, 1.0, "computed_torque", None, oracle)
    return simulate_run(request).U


def test_the_oracle_is_handed_the_nominal_or_the_drawn_plant():
    nominal, drawn, itself = _voltages(BASE), _voltages(None), _voltages(DRAWN)
    assert (drawn == itself).all()  # handing it the drawn plant as its model is the default
    assert not (nominal == drawn).all()  # the nominal model knows another deadband and current


def test_a_run_becomes_a_row():
    ok = evaluate_run(RunTask(RunRequest("paper_step1", BASE, 1.0, "asmc_pid_fat", "sim")))
    assert ok.row["status"] == "ok" and ok.artifact is None
    assert {"overshoot_neck", "voltage_sd_wrist", "H_error_rms_elbow"} <= set(ok.row)
    kept = evaluate_run(RunTask(RunRequest("paper_step1", BASE, 0.5, "pid"), keep_record=True))
    assert kept.artifact.controller == "pid" and kept.artifact.samples == 51
    diverged = evaluate_run(
        RunTask(RunRequest("paper_step1", (*BASE, "simulation.saturation_time=0.05"), 1.0,
                           "asmc_pid_fat", "sim"))
    )  # fmt: skip
    assert diverged.row["status"] == "diverged" and "saturated" in diverged.row["message"]
    assert "overshoot_neck" not in diverged.row
    failed = evaluate_run(
        RunTask(RunRequest("paper_step1", (*BASE, "sensor.noise=-1"), 1.0, "pid"))
    )
    assert failed.row["status"] == "failed"
    assert (
        failed.row["message"].startswith("ScenarioError:")
        and "sensor.noise" in failed.row["message"]
    )


def test_metric_names_and_columns():
    keys = ("mate_deg", "lag_time_s", "sddcv_rate_V_per_s", "H_error_rms")
    assert [metric_name(k) for k in keys] == ["mate", "lag_time", "sddcv_rate", "H_error_rms"]
    metrics = {"joints": ["neck", "wrist"], "kind": "sine", "mate_deg": [1.0, None],
               "window_s": [0.0, 1.0, 2.0]}  # fmt: skip
    assert metric_columns(metrics) == {"mate_neck": 1.0, "mate_wrist": None}


def test_nominal_values_come_from_the_scenario_or_the_arm():
    scenario = load_scenario("paper_sine")
    assert nominal_value(scenario, "sensor.noise") == 0.0
    assert nominal_value(scenario, "actuator.deadband") == [3.0] * 5  # each joint's URDF value
    gains = nominal_value(scenario, "actuator.pressure_gain")
    assert gains == [j.actuator.pressure_gain for j in scenario.arm.model.joints]
    assert nominal_value(scenario, "actuator.elbow.pressure_gain") == gains[2]
    assert nominal_value(scenario, "hydro.added_mass_scale") == [1.0] * 5
    volumes = [link.volume for link in scenario.arm.model.links]
    assert nominal_value(scenario, "hydro.volume") == volumes
    assert nominal_value(scenario, "hydro.forearm.volume") == volumes[2]
    changed = load_scenario("paper_sine", ["actuator.deadband=2.0", "actuator.neck.deadband=4.0"])
    assert nominal_value(changed, "actuator.deadband") == [4.0, 2.0, 2.0, 2.0, 2.0]
    assert nominal_value(scenario, "payload.mass") == 0.0
    assert nominal_value(scenario, "reference.period") == scenario.reference.period
    assert nominal_value(scenario, "no.such.key") is None


def test_keys_for_every_joint_or_link_stand_for_their_per_name_keys():
    scenario = load_scenario("paper_step1")
    assert targets(scenario, "actuator.no_load_speed") == tuple(
        f"actuator.{j}.no_load_speed" for j in scenario.arm.model.joint_names
    )
    assert targets(scenario, "hydro.cd_axial")[1] == "hydro.upper_arm.cd_axial"
    for key in ("actuator.model", "actuator.neck.deadband", "sensor.noise", "hydro.forearm.volume"):
        assert targets(scenario, key) is None


def test_a_vehicle_metric_is_one_column_and_the_thrusters_lists_are_left_out():
    metrics = {"joints": ["neck", "wrist"], "mate_deg": [1.0, 2.0],
               "vehicle_position_error_rms_m": 0.01, "vehicle_attitude_error_max_deg": 2.5,
               "thruster_energy_j": 40.0, "thrust_rms_n": [1.0, 2.0],
               "thruster_saturation_fraction": [0.0, 0.1]}  # fmt: skip
    assert metric_columns(metrics) == {
        "mate_neck": 1.0, "mate_wrist": 2.0, "vehicle_position_error_rms": 0.01,
        "vehicle_attitude_error_max": 2.5, "thruster_energy": 40.0,
    }  # fmt: skip


DP = ('base.vehicle="uvic1"', 'base.kind="dp"', "simulation.seed=2")


def test_a_floating_run_carries_the_vehicle_and_its_group_of_h():
    row = evaluate_run(RunTask(RunRequest("paper_step1", DP, 1.0, "pid"))).row
    assert row["status"] == "ok" and row["vehicle_position_error_rms"] > 0.0
    for joint in ("neck", "shoulder", "elbow", "wrist"):
        assert 0.0 < row[f"H_vehicle_share_{joint}"] < 1.0
        assert row[f"H_vehicle_rms_{joint}"] > 0.0
    fixed = evaluate_run(RunTask(RunRequest("paper_step1", BASE, 1.0, "pid"))).row
    assert not [c for c in fixed if c.startswith(("H_vehicle", "vehicle_"))]


def test_a_campaign_hands_the_dp_the_nominal_plant():
    """A 2 % heavier drawn hull: the DP that knows the nominal plant meets it with its
    integral alone, the one that knows the drawn plant with its restoring model at once."""
    drawn = (*DP, "vehicle.mass_scale=1.02")
    nominal = simulate_run(RunRequest("dp_station", drawn, 0.5, "pid", None, DP))
    knowing = simulate_run(RunRequest("dp_station", drawn, 0.5, "pid", None, None))
    unperturbed = simulate_run(RunRequest("dp_station", DP, 0.5, "pid", None, DP))
    assert (nominal.dp_wrench[0] == unperturbed.dp_wrench[0]).all()
    assert knowing.dp_wrench[0][2] - nominal.dp_wrench[0][2] > 40.0  # (s − 1) m g = 43.8 N

"""The shipped pool-calibrated arm, overlay and presets are the stored calibration result."""

from __future__ import annotations

import json

import pytest
from lxml import etree
from uvms_control import preset_params, registered

from uvms_dyn import assets
from uvms_dyn.calibrate import ship
from uvms_dyn.calibrate.config import READING_OPTIONS, SCALED_GAINS
from uvms_dyn.errors import ControllerError, ModelError
from uvms_dyn.experiment.scenario import load_scenario
from uvms_dyn.plant.urdf import ACTUATOR_ATTRIBUTES

RESULT = ship.result_path("pool")


@pytest.fixture(scope="module")
def result():
    return ship.load_result(RESULT)


def test_the_shipped_files_are_the_stored_calibration_result(result):
    for path, text in ship.shipped_files(result).items():
        assert path.is_file(), f"{path} is missing: run uvms calibrate calibration/pool.toml"
        assert path.read_text(encoding="utf-8") == text, f"{path} differs from {RESULT}"


def test_the_pool_arm_changes_only_actuator_values_of_the_shipped_arm():
    """Element by element, the two URDFs differ only in the actuator attributes and the
    joints' velocity limits (which follow the no-load speed); comments aside."""
    actuator = {(tag, attribute) for tag, attribute, _, _ in ACTUATOR_ATTRIBUTES}
    allowed = actuator | {("limit", "velocity")}
    base, pool = (
        [e for e in etree.parse(str(path)).iter() if isinstance(e.tag, str)]
        for path in (assets.SHIPPED_ARM, assets.URDF_DIR / "uvms_arm_pool.urdf")
    )
    assert [e.tag for e in base] == [e.tag for e in pool]
    changed = set()
    for old, new in zip(base, pool, strict=True):
        for name in set(old.attrib) | set(new.attrib):
            if old.get(name) != new.get(name):
                changed.add((old.tag, name))
    assert changed and changed <= allowed, changed - allowed
    assert ("friction", "stiction") in changed and ("valve", "no_load_speed") in changed


def test_the_pool_presets_differ_from_paper_only_in_the_fitted_reading(result):
    allowed = set(READING_OPTIONS) | set(SCALED_GAINS.values())
    for controller in result["presets"]:
        pool, paper = preset_params(controller, "pool"), preset_params(controller, "paper")
        differing = {name for name in paper.names() if getattr(pool, name) != getattr(paper, name)}
        assert differing <= allowed, controller
    assert "pool" in registered("asmc_pid_fat").presets
    assert "pool" in registered("fat_zirkohi").presets


def test_arm_pool_brings_its_overlay_under_the_scenario_keys(result):
    overrides = assets.arm_overrides("pool")
    assert overrides[0] == f"arm.urdf={json.dumps(str(assets.URDF_DIR / 'uvms_arm_pool.urdf'))}"
    scenario = load_scenario("paper_step1", overrides)
    written = scenario.to_mapping()  # a noise for every joint is written back as one number
    for key, value in result["scenario_keys"].items():
        table, name = key.split(".")
        assert written[table][name] == value
    joints = scenario.arm.model.joints
    for joint, values in result["actuators"].items():
        actuator = joints[scenario.arm.model.joint_index(joint)].actuator
        assert {k: getattr(actuator, k) for k in values} == values


def test_an_overlay_may_set_only_the_sensor_and_the_controller_period(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(assets.SHIPPED_ARM.read_text())
    (tmp_path / "arm.toml").write_text("[sensor]\nnoise = 0.02\n[simulation]\nduration = 5.0\n")
    with pytest.raises(ModelError, match=r"arm.toml: simulation.duration: an arm's overlay"):
        assets.arm_overlay(urdf)
    (tmp_path / "arm.toml").write_text("[sensor]\nnoise = 0.02\n")
    assert assets.arm_overlay(urdf) == {"sensor.noise": 0.02}
    assert assets.arm_overrides(str(urdf))[1:] == ["sensor.noise=0.02"]


def test_a_data_preset_with_an_unknown_base_is_refused(tmp_path, monkeypatch):
    from uvms_control import presets
    from uvms_control.asmc_pid_fat import PAPER

    monkeypatch.setattr(presets, "PRESET_DIR", tmp_path)
    (tmp_path / "mine.toml").write_text('[asmc_pid_fat]\nbase = "nope"\nlambda1 = 1.0\n')
    with pytest.raises(ControllerError, match=r"mine.toml: \[asmc_pid_fat\] base = 'nope'"):
        presets.data_presets("asmc_pid_fat", {"paper": PAPER})
    (tmp_path / "mine.toml").write_text('[asmc_pid_fat]\nbase = "paper"\nlambda1 = 2.0\n')
    assert presets.data_presets("asmc_pid_fat", {"paper": PAPER})["mine"].lambda1 == 2.0
    (tmp_path / "mine.toml").write_text('[asmc_pid_fat]\nbase = "paper"\nlambda9 = 2.0\n')
    with pytest.raises(ControllerError, match=r"mine.toml: \[asmc_pid_fat\]: .*lambda9"):
        presets.data_presets("asmc_pid_fat", {"paper": PAPER})

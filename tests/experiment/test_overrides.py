"""``--set key=value`` overrides: TOML values, applied before validation, named on errors; their
identity on any machine (a file by its content)."""

from __future__ import annotations

import hashlib
import json
import shutil

import numpy as np
import pytest

from uvms_dyn import assets
from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.overrides import (
    apply_overrides,
    parse_override,
    portable_override,
    portable_value,
)
from uvms_dyn.experiment.scenario import load_scenario


def test_overrides_apply_and_are_validated():
    scenario = load_scenario(
        "paper_step1",
        ["simulation.duration=12.5", "actuator.model=lag", "reference.target=[100, 100, 40, 120]"],
    )
    assert scenario.simulation.duration == 12.5
    assert scenario.actuator.model == "lag"
    np.testing.assert_array_equal(scenario.reference.target, [100, 100, 40, 120])


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("simulation.duration=-1", "--set simulation.duration=-1: key 'simulation.duration' = -1"),
        ("simulation.durtion=5", "did you mean 'simulation.duration'"),
        ("actuator.model=bogus", "--set actuator.model=bogus"),
        ("reference.target=[1, 2]", "expected 4 numbers"),
        ("nothing", "expected key=value"),
        ("=3", "expected key=value"),
        ("kind.sub=1", "'kind' is a value, not a table"),
    ],
)
def test_bad_overrides(override, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper_step1", [override])
    assert fragment in str(info.value)


@pytest.mark.parametrize(
    ("text", "parsed"),
    [
        ("a.b=3", ("a.b", 3)),
        ("a= 0.5 ", ("a", 0.5)),
        ("a=[1, 2.5]", ("a", [1, 2.5])),
        ("a=valve", ("a", "valve")),
        ('a="x y"', ("a", "x y")),
    ],
)
def test_parse_override_values(text, parsed):
    assert parse_override(text) == parsed


def test_a_file_named_by_absolute_path_is_its_content_wherever_it_lies(tmp_path):
    """Two checkouts: the same URDF at two paths is one override; an edited one is another."""
    here, there = tmp_path / "a" / "arm.urdf", tmp_path / "b" / "arm.urdf"
    for path in (here, there):
        path.parent.mkdir()
        shutil.copy2(assets.SHIPPED_ARM, path)
    digest = "sha256:" + hashlib.sha256(assets.SHIPPED_ARM.read_bytes()).hexdigest()
    assert portable_override(f"arm.urdf={json.dumps(str(here))}") == f'arm.urdf="{digest}"'
    assert portable_override(f"arm.urdf={json.dumps(str(there))}") == f'arm.urdf="{digest}"'
    there.write_text(there.read_text().replace("<robot", "<!-- edited -->\n<robot", 1))
    assert portable_override(f"arm.urdf={json.dumps(str(there))}") != f'arm.urdf="{digest}"'
    for kept in ('base.vehicle="uvic1"', "arm.urdf=arm.urdf", "sensor.noise=0.01",
                 f"arm.urdf={json.dumps(str(tmp_path / 'missing.urdf'))}"):  # fmt: skip
        assert portable_override(kept) == kept
    assert portable_value("paper_sine") == "paper_sine" and portable_value(0.5) == 0.5


def test_a_key_for_one_kind_of_scenario_leaves_the_others_alone():
    qualified = "step:reference.smoothing=[1.0, 2.0, 0.0, 3.0]"
    step = load_scenario("paper_step1", [qualified])
    np.testing.assert_array_equal(step.reference.smoothing, [1.0, 2.0, 0.0, 3.0])
    sine = load_scenario("paper_sine", [qualified])  # a sine has no smoothing: untouched
    assert sine.reference == load_scenario("paper_sine").reference
    data = {"kind": "sine", "reference": {"period": 100.0}}
    assert apply_overrides(data, [qualified]) == {}  # nothing applied, nothing recorded
    assert data == {"kind": "sine", "reference": {"period": 100.0}}
    with pytest.raises(ScenarioError, match=r"--set ramp:reference.smoothing=1: kind 'ramp'"):
        load_scenario("paper_step1", ["ramp:reference.smoothing=1"])


def test_an_overlays_reference_table_reaches_step_scenarios_only(tmp_path):
    urdf = tmp_path / "rig.urdf"
    shutil.copy2(assets.SHIPPED_ARM, urdf)
    urdf.with_suffix(".toml").write_text(
        "[sensor]\nnoise = 0.01\n[reference]\nsmoothing = [2.0, 2.0, 1.0, 1.0]\n"
    )
    overrides = assets.arm_overrides(urdf)
    assert "step:reference.smoothing=[2.0, 2.0, 1.0, 1.0]" in overrides
    step, sine = (load_scenario(name, overrides) for name in ("paper_step2", "paper_sine"))
    np.testing.assert_array_equal(step.reference.smoothing, [2.0, 2.0, 1.0, 1.0])
    assert float(np.max(sine.sensor.noise)) == float(np.max(step.sensor.noise)) == 0.01

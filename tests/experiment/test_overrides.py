"""``--set key=value`` overrides: TOML values, applied before validation, named on errors."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.overrides import parse_override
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

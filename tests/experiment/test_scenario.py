"""Scenario files: every shipped one loads and matches the paper; every validation rule fires."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.scenario import (
    SineReference,
    StepReference,
    dump_toml,
    load_scenario,
    parse_override,
    scenario_from_mapping,
    with_duration,
)
from uvms_dyn.paper import paper_data

SHIPPED = sorted(SCENARIO_DIR.glob("*.toml"))
STEP1 = SCENARIO_DIR / "paper_step1.toml"


def raw(path=STEP1):
    with path.open("rb") as stream:
        return tomllib.load(stream)


def write(tmp_path, data, name="case.toml"):
    path = tmp_path / name
    path.write_text(dump_toml(data))
    return path


def test_shipped_scenarios_exist():
    assert {p.stem for p in SHIPPED} >= {"paper_step1", "paper_step2", "paper_sine"}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_scenario_loads_and_round_trips(path):
    scenario = load_scenario(path)
    assert scenario.name == path.stem
    assert scenario.n == len(scenario.controlled) == 4
    assert set(scenario.controlled) | set(scenario.hold_angles) == set(scenario.arm.joint_names)
    assert scenario.controllers, "a shipped scenario names its controllers"
    again = scenario_from_mapping(tomllib.loads(dump_toml(scenario.to_mapping())), file=path)
    assert again.to_mapping() == scenario.to_mapping()


@pytest.mark.parametrize(
    ("file", "experiment"), [("paper_step1", "step1"), ("paper_step2", "step2")]
)
def test_step_scenarios_use_the_papers_angles(file, experiment):
    scenario = load_scenario(file)
    paper = paper_data()["experiments"][experiment]
    assert list(scenario.controlled) == paper_data()["joints"]
    assert isinstance(scenario.reference, StepReference)
    np.testing.assert_array_equal(scenario.reference.initial, paper["initial"])
    np.testing.assert_array_equal(scenario.reference.target, paper["target"])


@pytest.mark.parametrize("file", ["paper_sine", "sine_current", "sine_lag"])
def test_sine_scenarios_use_eq_32(file):
    scenario = load_scenario(file)
    paper = paper_data()["experiments"]["sine"]
    assert list(scenario.controlled) == paper_data()["joints"]
    assert isinstance(scenario.reference, SineReference)
    np.testing.assert_array_equal(scenario.reference.amplitude, paper["amplitude"])
    np.testing.assert_array_equal(scenario.reference.offset, paper["offset"])
    assert scenario.reference.period == paper["period"]
    # Long enough for steady state: the metric window starts after a full period.
    assert scenario.window[0] >= paper["period"]
    assert scenario.window[1] - scenario.window[0] >= paper["period"]


def test_sine_reference_derivatives_match_finite_differences():
    reference = load_scenario("paper_sine").reference
    t, h = np.linspace(0.0, 200.0, 41), 1e-4
    eta, eta_dot, eta_ddot = reference.at(t)
    assert eta.shape == (41, 4)
    np.testing.assert_allclose(
        eta_dot, (reference.at(t + h)[0] - reference.at(t - h)[0]) / (2 * h), rtol=1e-6, atol=1e-8
    )
    np.testing.assert_allclose(
        eta_ddot, (reference.at(t + h)[1] - reference.at(t - h)[1]) / (2 * h), rtol=1e-6, atol=1e-8
    )
    np.testing.assert_allclose(reference.at(25.0)[0], reference.offset + reference.amplitude)


def test_step_reference_switches_at_step_time():
    reference = StepReference(np.array([1.0, 2.0]), np.array([3.0, 4.0]), step_time=1.0)
    eta, eta_dot, eta_ddot = reference.at(np.array([0.0, 0.999, 1.0, 5.0]))
    np.testing.assert_array_equal(eta, [[1, 2], [1, 2], [3, 4], [3, 4]])
    assert not eta_dot.any() and not eta_ddot.any()


# --------------------------------------------------------------------------- validation rules


def mutated(change):
    data = copy.deepcopy(raw())
    change(data)
    return data


@pytest.mark.parametrize(
    ("change", "fragments"),
    [
        (lambda d: d.update(kidn="step"), ["unknown key 'kidn'", "did you mean 'kind'"]),
        (
            lambda d: d["simulation"].update(durtion=3.0),
            ["unknown key 'simulation.durtion'", "did you mean 'simulation.duration'"],
        ),
        (lambda d: d.update(simulaton={}), ["'simulaton'", "did you mean 'simulation'"]),
        (
            lambda d: d["reference"].update(target=[1.0, 2.0, 3.0]),
            ["reference.target", "expected 4"],
        ),
        (lambda d: d["reference"].update(initial=[45.0, 80.0, "x", 60.0]), ["list of finite"]),
        (
            lambda d: d["reference"].update(target=[200.0, 110.0, 35.0, 130.0]),
            ["reference.target", "'neck' angle 200", "outside its limits"],
        ),
        (lambda d: d["hold"].update(angles={"claw": 400.0}), ["hold.angles.claw", "outside"]),
        (
            lambda d: d["hold"].update(angles={"clwa": 90.0}),
            ["hold.angles.clwa", "'hold.angles.claw'"],
        ),
        (lambda d: d["simulation"].update(duration=0.0), ["simulation.duration", "must be > 0"]),
        (lambda d: d["simulation"].update(duration=-5.0), ["simulation.duration", "must be > 0"]),
        (
            lambda d: d["simulation"].update(duration="long"),
            ["simulation.duration", "finite number"],
        ),
        (lambda d: d["simulation"].update(plant_step=0.0), ["simulation.plant_step", "> 0"]),
        (lambda d: d["simulation"].update(control_period=-0.01), ["simulation.control_period"]),
        (
            lambda d: d["simulation"].update(control_period=0.0125, plant_step=0.01),
            ["simulation.control_period", "whole multiple"],
        ),
        (lambda d: d["simulation"].update(seed=-1), ["simulation.seed", "integer"]),
        (lambda d: d.update(kind="ramp"), ["'kind' = 'ramp'", "valid: ['step', 'sine']"]),
        (lambda d: d["actuator"].update(model="vlave"), ["actuator.model", "did you mean 'valve'"]),
        (lambda d: d["actuator"].update(dead_time=-0.1), ["actuator.dead_time", ">= 0"]),
        (
            lambda d: d["water"]["current"].update(model="tidal"),
            ["water.current.model", "'tidal'", "gauss_markov"],
        ),
        (
            lambda d: d["water"]["current"].update(velocity=[0.1, 0.0]),
            ["water.current", "current velocity: expected shape (3,)"],
        ),
        (
            lambda d: d["water"]["current"].update(speed={"mean": 0.1}),
            ["water.current", "unknown parameter(s) ['speed']"],
        ),
        (lambda d: d["arm"].update(controlled=["neck", "sholder"]), ["did you mean 'shoulder'"]),
        (lambda d: d["arm"].update(controlled=["neck", "neck"]), ["names a joint twice"]),
        (lambda d: d["arm"].update(urdf="missing.urdf"), ["arm.urdf", "not found"]),
        (lambda d: d["metrics"].update(window=[10.0, 50.0]), ["metrics.window", "duration = 40"]),
        (lambda d: d["metrics"].update(steady_window=0.0), ["metrics.steady_window", "> 0"]),
        (
            lambda d: d["controllers"].update(names=["asmc_pid_fta"]),
            [
                "controllers.names",
                "unknown controller 'asmc_pid_fta'",
                "did you mean 'asmc_pid_fat'",
            ],
        ),
        (
            lambda d: d["controllers"].update(options={"asmc_pid_fat": {"kp_typo": 1.0}}),
            ["controllers.options.asmc_pid_fat", "kp_typo"],
        ),
        (
            lambda d: d["controllers"].update(options={"asmc_pid_fat": {"preset": "fast"}}),
            ["controllers.options.asmc_pid_fat", "preset 'fast'"],
        ),
        (
            lambda d: d["controllers"].update(options={"pid_not_listed": {}}),
            ["controllers.options.pid_not_listed", "not in controllers.names"],
        ),
    ],
)
def test_validation_rule(tmp_path, change, fragments):
    path = write(tmp_path, mutated(change))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message


def test_sine_amplitude_beyond_limits(tmp_path):
    data = raw(SCENARIO_DIR / "paper_sine.toml")
    data["reference"]["amplitude"] = [50.0, 30.0, 50.0, 130.0]  # wrist 150 + 130 > 270
    with pytest.raises(ScenarioError, match=r"reference.offset \+ amplitude.*'wrist' angle 280"):
        load_scenario(write(tmp_path, data))


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ScenarioError, match=r"not found.*paper_step1"):
        load_scenario(tmp_path / "nothing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: malformed TOML"):
        load_scenario(bad)


# --------------------------------------------------------------------------- overrides


def test_overrides_apply_and_are_validated():
    scenario = load_scenario(
        "paper_step1",
        ["simulation.duration=12.5", "actuator.model=lag", "reference.target=[100, 100, 40, 120]"],
    )
    assert scenario.duration == 12.5
    assert scenario.actuator_model == "lag"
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


def test_parse_override_values():
    assert parse_override("a.b=3") == ("a.b", 3)
    assert parse_override("a= 0.5 ") == ("a", 0.5)
    assert parse_override("a=[1, 2.5]") == ("a", [1, 2.5])
    assert parse_override("a=valve") == ("a", "valve")
    assert parse_override('a="x y"') == ("a", "x y")


def test_with_duration_clips_the_window():
    short = with_duration(load_scenario("paper_sine"), 2.0)
    assert short.duration == 2.0
    assert short.window == (0.0, 2.0)
    assert short.steady_window <= 1.0


def test_density_zero_is_the_dry_arm():
    """water.density = 0 is accepted (a reference run in vacuum): no added mass, buoyancy, drag."""
    from uvms_dyn.experiment.simulate import build_plant

    scenario = load_scenario("paper_step1", ["water.density=0"])
    plant = build_plant(scenario).plant
    q = scenario.arm.to_joint(np.array([90.0, 100.0, 150.0, 160.0, 90.0]))
    terms = plant.terms(q, np.full(scenario.arm.nv, 0.2))
    for name in ("mass_added", "buoyancy", "added_mass", "drag"):
        np.testing.assert_array_equal(getattr(terms, name), 0.0, err_msg=name)
    assert np.abs(terms.gravity).max() > 1.0
    with pytest.raises(ScenarioError, match=r"water.density' = -1"):
        load_scenario("paper_step1", ["water.density=-1"])

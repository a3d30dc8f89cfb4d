"""Current models and the Water record."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.support.reference_plant import arm_by_name
from uvms_dyn.errors import InputError
from uvms_dyn.plant.water import (
    CURRENT_MODELS,
    ConstantCurrent,
    GaussMarkovCurrent,
    GaussMarkovParams,
    PiecewiseCurrent,
    SinusoidalCurrent,
    Water,
    make_current,
)


def test_constant_current_returns_its_vector_and_cannot_be_changed_through_it():
    current = ConstantCurrent([0.1, 0.0, -0.2])
    first = current.velocity(0.0)
    first[0] = 99.0
    np.testing.assert_array_equal(current.velocity(123.0), [0.1, 0.0, -0.2])


def test_gauss_markov_stationary_mean_and_variance():
    """A long seeded run against N(x̄, σ²/(2μ)); tolerances: 5 standard errors of an AR(1) sample."""
    speed = GaussMarkovParams(mean=0.3, sigma=0.05, mu=1.0)
    current = GaussMarkovCurrent(speed, sample_time=0.5, seed=7)
    count = 100_000
    samples = current.samples(count)[:, 0]
    phi = math.exp(-speed.mu * 0.5)
    variance = speed.stationary_std**2
    mean_error = math.sqrt(variance * (1 + phi) / (count * (1 - phi)))
    variance_error = variance * math.sqrt(2 * (1 + phi**2) / (count * (1 - phi**2)))
    assert abs(samples.mean() - speed.mean) < 5 * mean_error
    assert abs(samples.var() - variance) < 5 * variance_error
    lag_one = np.corrcoef(samples[:-1], samples[1:])[0, 1]
    assert abs(lag_one - phi) < 0.01


def test_gauss_markov_is_deterministic_for_a_seed_whatever_the_queries():
    params = {
        "speed": GaussMarkovParams(mean=0.2, sigma=0.02, mu=0.1, minimum=0.0, maximum=0.5),
        "azimuth": GaussMarkovParams(mean=0.5, sigma=0.05, mu=0.2),
        "elevation": GaussMarkovParams(mean=0.0, sigma=0.01, mu=0.2, minimum=-0.2, maximum=0.2),
    }
    times = np.random.default_rng(0).uniform(0.0, 300.0, 200)
    forward = GaussMarkovCurrent(**params, sample_time=0.1, seed=3)
    backward = GaussMarkovCurrent(**params, sample_time=0.1, seed=3)
    ahead = np.array([forward.velocity(t) for t in times])
    behind = np.array([backward.velocity(t) for t in times[::-1]])[::-1]
    np.testing.assert_array_equal(ahead, behind)
    other = GaussMarkovCurrent(**params, sample_time=0.1, seed=4)
    assert not np.allclose(ahead, [other.velocity(t) for t in times])


def test_gauss_markov_respects_bounds_and_interpolates_between_samples():
    speed = GaussMarkovParams(mean=0.2, sigma=0.5, mu=0.05, minimum=0.1, maximum=0.3)
    azimuth = GaussMarkovParams(mean=1.0, sigma=0.3, mu=0.1)
    current = GaussMarkovCurrent(speed, azimuth, sample_time=0.2, seed=1)
    samples = current.samples(5000)
    assert samples[:, 0].min() >= 0.1 and samples[:, 0].max() <= 0.3
    assert np.any(samples[:, 0] == 0.1) and np.any(samples[:, 0] == 0.3)  # the clamp was active
    k = 17
    v, psi = samples[k, 0], samples[k, 1]
    np.testing.assert_allclose(
        current.velocity(k * 0.2), [v * math.cos(psi), v * math.sin(psi), 0.0], atol=1e-15
    )
    middle = current.velocity((k + 0.5) * 0.2)
    np.testing.assert_allclose(
        middle, 0.5 * (current.velocity(k * 0.2) + current.velocity((k + 1) * 0.2))
    )
    np.testing.assert_array_equal(current.velocity(-1.0), current.velocity(0.0))


def test_piecewise_and_sinusoidal_profiles():
    piecewise = PiecewiseCurrent([0.0, 10.0, 20.0], [[0, 0, 0], [0.2, 0, 0], [0.2, 0.1, 0]])
    np.testing.assert_allclose(piecewise.velocity(5.0), [0.1, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(piecewise.velocity(15.0), [0.2, 0.05, 0.0], atol=1e-15)
    np.testing.assert_allclose(piecewise.velocity(-3.0), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(piecewise.velocity(99.0), [0.2, 0.1, 0.0])
    wave = SinusoidalCurrent(mean=[0.1, 0, 0], amplitude=[0.05, 0, 0.02], period=40.0, phase=0.5)
    t = 7.0
    np.testing.assert_allclose(
        wave.velocity(t),
        [
            0.1 + 0.05 * math.sin(2 * math.pi * t / 40 + 0.5),
            0,
            0.02 * math.sin(2 * math.pi * t / 40 + 0.5),
        ],
    )


def test_factory_builds_every_model_and_rejects_unknown_names():
    assert make_current("constant", {"velocity": [0.1, 0, 0]}).velocity(0.0)[0] == 0.1
    gm = make_current(
        "gauss_markov",
        {
            "speed": {"mean": 0.2, "sigma": 0.01, "mu": 0.05, "minimum": 0.0, "maximum": 0.5},
            "seed": 2,
        },
    )
    assert isinstance(gm, GaussMarkovCurrent) and gm.seed == 2
    assert (
        make_current("piecewise", {"times": [0, 1], "velocities": [[0, 0, 0], [1, 0, 0]]}).velocity(
            0.5
        )[0]
        == 0.5
    )
    assert make_current("sinusoidal", {"mean": [0, 0, 0.1]}).velocity(3.0)[2] == 0.1
    with pytest.raises(
        InputError, match=r"current model 'tidal' does not exist; valid models: .*gauss_markov"
    ):
        make_current("tidal", {})
    assert set(CURRENT_MODELS) == {"constant", "gauss_markov", "piecewise", "sinusoidal"}


@pytest.mark.parametrize(
    ("name", "params", "message"),
    [
        ("constant", {"velocity": [0, 0]}, r"current velocity: expected shape \(3,\)"),
        ("constant", {"speed": 1.0}, r"unknown parameter\(s\) \['speed'\]; valid: \['velocity'\]"),
        ("gauss_markov", {"speed": {"mean": 0.2, "mu": -1.0}}, "mu: expected > 0, got -1.0"),
        (
            "gauss_markov",
            {"speed": {"average": 0.2}},
            r"gauss_markov speed: unknown parameter\(s\) \['average'\]",
        ),
        ("gauss_markov", {"speed": {"mean": 0.9, "maximum": 0.5}}, "initial value 0.9"),
        (
            "gauss_markov",
            {"speed": {"mean": 0.2}, "seed": 1.5},
            "seed: expected an integer, got 1.5",
        ),
        (
            "gauss_markov",
            {"speed": {"mean": 0.2}, "sample_time": 0.0},
            "sample_time: expected a finite number > 0",
        ),
        (
            "piecewise",
            {"times": [0, 2, 1], "velocities": np.zeros((3, 3))},
            "times: must increase strictly",
        ),
        (
            "piecewise",
            {"times": [0, 1], "velocities": np.zeros((3, 3))},
            r"velocities: expected 2 finite 3-vectors",
        ),
        ("sinusoidal", {"period": -5.0}, "period: expected a finite number > 0"),
    ],
)
def test_bad_current_parameters_are_named(name, params, message):
    with pytest.raises(InputError, match=message):
        make_current(name, params)


def test_arm_water_with_replacements():
    arm = arm_by_name("uvms_arm")
    water = arm.water.replace()
    assert (water.density, water.gravity, water.kinematic_viscosity) == (
        arm.water.density,
        arm.water.gravity,
        arm.water.kinematic_viscosity,
    )
    assert water.current is arm.water.current
    np.testing.assert_array_equal(water.current.velocity(0.0), [0.0, 0.0, 0.0])
    sea = arm.water.replace(density=1025.0, gravity=9.8, current=[0.3, 0, 0])
    assert (sea.density, sea.gravity) == (1025.0, 9.8)
    assert sea.kinematic_viscosity == arm.water.kinematic_viscosity
    np.testing.assert_array_equal(sea.current.velocity(5.0), [0.3, 0, 0])
    wave = SinusoidalCurrent(amplitude=[0.1, 0, 0])
    assert arm.water.replace(current=wave).current is wave
    with pytest.raises(
        InputError, match=r"water density: expected a finite number >= 0, got -1\.0"
    ):
        arm.water.replace(density=-1.0)
    with pytest.raises(InputError, match="current velocity: entry 1 is nan"):
        arm.water.replace(current=[0.0, np.nan, 0.0])


def test_default_water_is_fresh_water_at_rest():
    water = Water()
    assert (water.density, water.gravity, water.kinematic_viscosity) == (1000.0, 9.81, 1.0e-6)
    np.testing.assert_array_equal(water.current.velocity(7.0), [0.0, 0.0, 0.0])
    assert isinstance(Water(1025, 0, ConstantCurrent()).density, float)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"gravity": math.nan}, r"^water gravity: expected a finite number >= 0, got nan"),
        ({"kinematic_viscosity": -1e-6}, r"^water kinematic_viscosity: expected .* got -1e-06"),
        ({"density": True}, r"^water density: expected a finite number >= 0, got True"),
        ({"current": [0.1, 0.0, 0.0]}, r"^water current: expected a current model with velocity"),
    ],
    ids=["gravity", "viscosity", "bool_density", "bare_vector"],
)
def test_bad_water_is_named(arguments, message):
    with pytest.raises(InputError, match=message):
        Water(**arguments)

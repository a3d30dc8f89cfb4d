"""The reference trajectories: the eq. 32 sinusoid's derivatives, the step's switch and filter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.reference import StepReference
from uvms_dyn.experiment.scenario import load_scenario, with_duration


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


def test_reference_angles_are_read_only_arrays():
    reference = StepReference([1.0, 2.0], [3.0, 4.0])
    assert reference.initial.dtype == float and not reference.initial.flags.writeable
    assert reference == StepReference(np.array([1.0, 2.0]), np.array([3.0, 4.0]), 0.0)
    assert reference != StepReference([1.0, 2.0], [3.0, 4.5])


# --------------------------------------------------------------------------- the smoothed step

SMOOTHED = ["reference.smoothing=0.2", "reference.step_time=0.3"]
"""A step at 0.3 s through the critically damped filter of T_f = 0.2 s."""


def critically_damped(t, initial, target, step_time, time_constant):
    """(η_d, η̇_d, η̈_d) of the filtered step, element by element with math.exp, (N, n) each."""
    out = np.zeros((3, len(t), len(initial)))
    for k, time in enumerate(t):
        for i, (start, end) in enumerate(zip(initial, target, strict=True)):
            if time < step_time:
                out[:, k, i] = start, 0.0, 0.0
                continue
            tau, delta = (time - step_time) / time_constant, end - start
            decay = math.exp(-tau)
            out[:, k, i] = (
                start + delta * (1.0 - (1.0 + tau) * decay),
                delta * tau * decay / time_constant,
                delta * (1.0 - tau) * decay / time_constant**2,
            )
    return out


def test_a_smoothed_step_rises_monotonically_with_consistent_derivatives():
    reference = StepReference([1.0, 20.0], [3.0, -10.0], step_time=1.0, smoothing=0.25)
    t, h = np.linspace(0.0, 4.0, 81), 1e-5
    eta, eta_dot, eta_ddot = reference.at(t)
    want = critically_damped(t, [1.0, 20.0], [3.0, -10.0], 1.0, 0.25)
    for got, expected in zip((eta, eta_dot, eta_ddot), want, strict=True):
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(eta[t < 1.0], [[1.0, 20.0]] * int(np.sum(t < 1.0)))
    assert np.all(np.diff(eta[:, 0]) >= 0.0) and np.all(np.diff(eta[:, 1]) <= 0.0)
    assert np.all((eta[:, 0] <= 3.0) & (eta[:, 1] >= -10.0))  # never beyond the target
    later = t > 1.0 + h
    central = (reference.at(t + h)[0] - reference.at(t - h)[0]) / (2 * h)
    np.testing.assert_allclose(eta_dot[later], central[later], rtol=1e-6, atol=1e-6)
    central = (reference.at(t + h)[1] - reference.at(t - h)[1]) / (2 * h)
    np.testing.assert_allclose(eta_ddot[later], central[later], rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(reference.at(100.0)[0], [3.0, -10.0], rtol=0, atol=1e-12)


def test_the_loop_records_the_closed_form_of_the_smoothed_step_on_both_paths():
    scenario = with_duration(load_scenario("paper_step1", SMOOTHED), 1.5)
    reference = scenario.reference
    compiled = simulate(scenario, "pid", progress=False)
    want = critically_damped(compiled.t, reference.initial, reference.target, 0.3, 0.2)
    names = ("eta_des", "eta_des_dot", "eta_des_ddot")
    got = [getattr(compiled, name) for name in names]
    for name, array, expected in zip(names, got, want, strict=True):
        np.testing.assert_allclose(array, expected, rtol=1e-12, atol=1e-12, err_msg=name)
    assert np.abs(compiled.eta_des_ddot).max() > 100.0  # the filter does accelerate
    python = simulate(scenario, "pid", progress=False, compiled=False)
    for name, array in zip(names, got, strict=True):
        np.testing.assert_array_equal(getattr(python, name), array, err_msg=name)
    for name, array, expected in zip(names, reference.at(compiled.t), got, strict=True):
        np.testing.assert_allclose(array, expected, rtol=1e-12, atol=1e-12, err_msg=name)


def test_no_smoothing_is_the_ideal_step_bit_for_bit():
    default = simulate(with_duration(load_scenario("paper_step1"), 1.0), "pid", progress=False)
    scenario = with_duration(load_scenario("paper_step1", ["reference.smoothing=0"]), 1.0)
    explicit = simulate(scenario, "pid", progress=False)
    for name, array in default.arrays().items():
        np.testing.assert_array_equal(explicit.arrays()[name], array, err_msg=name)
    ideal = np.broadcast_to(scenario.reference.target, default.eta_des.shape)  # a step at 0 s
    np.testing.assert_array_equal(default.eta_des, ideal)
    assert not default.eta_des_dot.any() and not default.eta_des_ddot.any()


def test_a_negative_smoothing_is_one_line_naming_the_key():
    with pytest.raises(ScenarioError) as caught:
        load_scenario("paper_step1", ["reference.smoothing=-0.1"])
    message = str(caught.value)
    assert "\n" not in message
    assert "key 'reference.smoothing' = -0.1: must be >= 0" in message
    assert "--set reference.smoothing=-0.1" in message


def test_each_joint_has_its_own_smoothing_and_zero_keeps_that_joints_step_ideal():
    per_joint = [0.2, 0.0, 0.5, 0.1]
    overrides = [f"reference.smoothing={per_joint}", "reference.step_time=0.3"]
    scenario = with_duration(load_scenario("paper_step1", overrides), 1.5)
    reference = scenario.reference
    np.testing.assert_array_equal(reference.smoothing, per_joint)
    compiled = simulate(scenario, "pid", progress=False)
    for i, time_constant in enumerate(per_joint):
        initial, target = reference.initial[i : i + 1], reference.target[i : i + 1]
        if time_constant == 0.0:
            after = compiled.t >= 0.3
            np.testing.assert_array_equal(
                compiled.eta_des[:, i], np.where(after, target[0], initial[0])
            )
            np.testing.assert_array_equal(compiled.eta_des_dot[:, i], 0.0)
            continue
        want = critically_damped(compiled.t, initial, target, 0.3, time_constant)
        np.testing.assert_allclose(compiled.eta_des[:, i], want[0][:, 0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(
            compiled.eta_des_dot[:, i], want[1][:, 0], rtol=1e-12, atol=1e-12
        )

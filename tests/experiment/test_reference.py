"""The reference trajectories: the eq. 32 sinusoid's derivatives, the step's switch."""

from __future__ import annotations

import numpy as np

from uvms_dyn.experiment.reference import StepReference
from uvms_dyn.experiment.scenario import load_scenario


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

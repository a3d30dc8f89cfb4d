"""The integrators: RK4 and the ROS34PW2 Rosenbrock-W step, on problems with known behaviour."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.plant.integrate import rk4_step, rosenbrock_step
from uvms_dyn.plant.kernels import rosenbrock


def oscillator(t, y, damping):
    """A damped, forced, nonlinear oscillator y = [q, v, x] (one joint) with a lagged input."""
    q, v, x = y
    mass = 1.0 + 0.3 * np.sin(q) ** 2
    force = -4.0 * np.sin(q) - damping * v + 2.0 * x + np.cos(2.0 * t)
    return np.array([v, force / mass, (np.sin(t) - x) / 0.5])


def stiff_part(damping, assumed):
    """(M, D) of the oscillator with an assumed damping D (a W-method allows any)."""
    return lambda y: (np.array([[1.0 + 0.3 * np.sin(y[0]) ** 2]]), np.array([assumed]))


def rosenbrock_with(derivative, part):
    """The Rosenbrock step as ``step(t, y, h)``."""
    return lambda t, y, h: rosenbrock_step(derivative, part, t, y, h)


def solve(step, h, duration=2.0):
    y = np.array([0.4, -0.2, 0.1])
    for n in range(round(duration / h)):
        y = step(n * h, y, h)
    return y


def test_the_tableau_is_stiffly_accurate_and_consistent():
    """b_i = α_4i + γ_4i (stiffly accurate), Σ b_i = 1, and the stage times are Σ_j α_ij."""
    last_row = rosenbrock.ALPHA[3] + rosenbrock.GAMMAS[3] + [0, 0, 0, rosenbrock.GAMMA]
    np.testing.assert_allclose(rosenbrock.WEIGHTS, last_row, rtol=0, atol=1e-15)
    assert abs(rosenbrock.WEIGHTS.sum() - 1.0) < 1e-15
    expected = [0.0, 0.8717330430169180, 0.7315799577888524, 1.0]
    np.testing.assert_allclose(rosenbrock.STAGE_TIMES, expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize("assumed", [0.0, 30.0, 300.0], ids=["W=0", "W exact", "W 10x too stiff"])
def test_rosenbrock_is_third_order_whatever_the_assumed_damping(assumed):
    """A W-method: the order (3) does not depend on W; errors against a fine RK4 reference."""
    damping = 30.0
    derivative = lambda t, y: oscillator(t, y, damping)  # noqa: E731
    reference = solve(lambda t, y, h: rk4_step(derivative, t, y, h), 5e-5)
    part = stiff_part(damping, assumed)
    steps = (0.002, 0.001, 0.0005)
    errors = np.array(
        [np.abs(solve(rosenbrock_with(derivative, part), h) - reference).max() for h in steps]
    )
    orders = np.log2(errors[:-1] / errors[1:])
    # the order rises towards 3 as h shrinks (slowest for the W that is furthest from J)
    assert orders[1] > 2.7 and orders[1] >= orders[0] - 0.05, f"errors {errors}, orders {orders}"


def test_rosenbrock_is_stable_where_rk4_is_not():
    """A damping of 2e4 1/s at h = 10 ms: RK4 (limit |λh| < 2.785) explodes, ROS34PW2 decays."""
    damping = 2.0e4
    derivative = lambda t, y: oscillator(t, y, damping)  # noqa: E731
    h = 0.01
    with np.errstate(over="ignore", invalid="ignore"):
        explicit = solve(lambda t, y, hh: rk4_step(derivative, t, y, hh), h, duration=0.5)
    assert not np.all(np.isfinite(explicit)) or np.abs(explicit).max() > 1e6
    part = stiff_part(damping, damping)
    implicit = solve(rosenbrock_with(derivative, part), h, duration=2.0)
    reference = solve(lambda t, y, hh: rk4_step(derivative, t, y, hh), 2e-5, duration=2.0)
    assert np.all(np.isfinite(implicit))
    np.testing.assert_allclose(implicit, reference, rtol=0, atol=2e-3)

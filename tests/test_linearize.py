"""ActuatedPlant.linearize against finite differences; margins of loops known in closed form."""

from __future__ import annotations

import functools
import math
import sys

import numpy as np
import pytest

from uvms_dyn import load_arm
from uvms_dyn.analysis.joint_loops import sampled_with_delays, siso_margins
from uvms_dyn.assets import shipped_arms
from uvms_dyn.errors import InputError, OptionalDependencyError
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.actuator import ActuatorBank
from uvms_dyn.plant.dynamics import Plant
from uvms_dyn.testing import random_states

control = pytest.importorskip("control")

CURRENT = np.array([0.2, -0.1, 0.05])
# (arm, actuator model): the valve with friction (the pool arm adds stiction), the lag, the ideal
CASES = [("uvms_arm", None), ("pool", None), ("uvms_arm", "lag"), ("uvms_arm", "ideal")]


@functools.cache
def actuated(arm_name: str, model: str | None) -> ActuatedPlant:
    arm = load_arm(shipped_arms()[arm_name])
    plant = Plant(arm, arm.water.replace(current=CURRENT))
    return ActuatedPlant(plant, ActuatorBank(arm, 0.0025, model))


def points(plant: ActuatedPlant, seed: int, count: int = 4):
    """Seeded states y and commands U away from the actuators' kinks (deadband, clips)."""
    rng = np.random.default_rng(seed)
    n = plant.nv
    for q, v in random_states(plant.plant.arm, rng, count, speed=0.05):
        x = rng.uniform(-0.4, 0.4, n)
        command = rng.choice([-1.0, 1.0], n) * rng.uniform(6.0, 30.0, n)
        yield plant.state(q, v, x), command


def difference(function, point: np.ndarray, scale: np.ndarray | float = 1.0) -> np.ndarray:
    """The five-point central difference (error h⁴ f⁽⁵⁾/30), step 1e-3·scale, one column each.

    ``scale`` is the coordinate's scale of change: 1, or the friction's smoothing speed.
    """
    scale = np.broadcast_to(scale, point.shape)
    columns = []
    for i in range(point.size):
        h = 1e-3 * scale[i]
        step = np.zeros_like(point)
        step[i] = h
        near = function(point + step) - function(point - step)
        far = function(point + 2.0 * step) - function(point - 2.0 * step)
        columns.append((8.0 * near - far) / (12.0 * h))
    return np.array(columns).T


def speed_scale(plant: ActuatedPlant) -> np.ndarray:
    """The smallest smoothing speed of every joint's friction, min(q̇_s, v_s) [rad/s]."""
    return np.array([min(p.velocity_scale, p.stribeck_speed) for p in plant.actuators.params])


def assert_relative(actual: np.ndarray, expected: np.ndarray, tolerance: float = 1e-6):
    """Entry by entry within ``tolerance`` of the largest entry of its row (1 at least)."""
    scale = np.maximum(1.0, np.abs(expected).max(axis=1, keepdims=True))
    np.testing.assert_array_less(
        np.abs(actual - expected), np.broadcast_to(tolerance * scale, actual.shape)
    )


@pytest.mark.parametrize(("arm_name", "model"), CASES)
def test_a_and_b_match_central_differences_of_the_derivative(arm_name, model):
    plant = actuated(arm_name, model)
    t = 0.3
    for y, command in points(plant, seed=1):
        linear = plant.linearize(y, command, t)
        n = plant.nv
        scale = np.concatenate([np.ones(n), speed_scale(plant), np.ones(n)])
        A = difference(lambda p, u=command: plant.derivative(t, p, u), y, scale)
        B = difference(lambda p, y=y: plant.derivative(t, y, p), command)
        assert_relative(linear.A, A)
        assert_relative(linear.B, B)
        # the stated error estimate is small where the entries are differenced
        scale = np.maximum(1.0, np.abs(A).max(axis=1, keepdims=True))
        assert np.all(linear.error_A <= 1e-6 * scale)


@pytest.mark.parametrize(("arm_name", "model"), CASES[:2])
def test_acceleration_rows_match_central_differences_of_forward_dynamics(arm_name, model):
    plant = actuated(arm_name, model)
    n, t = plant.nv, 0.3
    for y, command in points(plant, seed=2, count=3):
        q, v, x = (np.array(part) for part in plant.split(y))
        linear = plant.linearize(y, command, t)
        rows = slice(n, 2 * n)

        def acceleration(q_, v_, x_, u_):
            torque = plant.torque(np.concatenate([q_, v_, x_]), u_)
            return plant.plant.forward_dynamics(q_, v_, torque, t)

        def by(index, point, scale=1.0, parts=(q, v, x, command)):
            def function(p):
                arguments = list(parts)
                arguments[index] = p
                return acceleration(*arguments)

            return difference(function, point, scale)

        assert_relative(linear.A[rows, :n], by(0, q))
        assert_relative(linear.A[rows, n : 2 * n], by(1, v, speed_scale(plant)))
        assert_relative(linear.A[rows, 2 * n :], by(2, x))
        assert_relative(linear.B[rows], by(3, command))


def test_the_state_space_names_its_signals():
    plant = actuated("uvms_arm", None)
    y, command = next(points(plant, seed=3, count=1))
    linear = plant.linearize(y, command)
    system = linear.to_statespace()
    names = plant.plant.arm.joint_names
    assert system.state_labels == [f"{k}_{j}" for k in ("q", "v", "x") for j in names]
    assert system.input_labels == [f"U_{j}" for j in names]
    assert system.output_labels == system.state_labels
    np.testing.assert_array_equal(system.A, linear.A)
    np.testing.assert_array_equal(system.C, np.eye(3 * plant.nv))
    assert not linear.A.flags.writeable


def test_a_floating_base_and_bad_arguments_are_one_line_errors():
    arm = load_arm(vehicle="uvic1")
    floating = ActuatedPlant(Plant(arm), ActuatorBank(arm, 0.0025))
    y = floating.state(np.r_[np.zeros(3), 0.0, 0.0, 0.0, 1.0, np.zeros(arm.nv)],
                       np.zeros(floating.plant.model.nv))  # fmt: skip
    with pytest.raises(InputError, match="floating base") as caught:
        floating.linearize(y, np.zeros(arm.nv))
    assert "\n" not in str(caught.value)
    plant = actuated("uvms_arm", None)
    with pytest.raises(InputError, match=r"command: expected shape \(5,\)"):
        plant.linearize(np.zeros(plant.size), np.zeros(4))
    with pytest.raises(InputError, match="y: entry 0 is nan"):
        plant.linearize(np.full(plant.size, np.nan), np.zeros(5))


def test_without_python_control_the_state_space_is_a_one_line_error(monkeypatch):
    plant = actuated("uvms_arm", None)
    y, command = next(points(plant, seed=4, count=1))
    linear = plant.linearize(y, command)
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(OptionalDependencyError, match=r"pip install 'uvms-dyn\[analysis\]'"):
        linear.to_statespace()


@pytest.mark.parametrize(("gain", "delay_samples"), [(20.0, 1), (5.0, 3), (40.0, 2)])
def test_margins_of_an_integrator_behind_a_dead_time_match_the_closed_form(gain, delay_samples):
    """k/s behind a dead time d·Ts, ZOH at Ts: L(z) = k·Ts·z^(−d)/(z − 1), so

    |L(e^{jθ})| = k·Ts/(2 sin(θ/2)), arg L = −π/2 − (d + ½)θ: the phase crosses −180° at
    θ = π/(2d + 1), GM = 2 sin(π/(2(2d + 1)))/(k·Ts); the gain crosses 1 at θ_c = 2 asin(k·Ts/2),
    PM = π/2 − (d + ½)θ_c.
    """
    period = 0.01
    dead_time = delay_samples * period
    plant = control.ss([[0.0]], [[1.0]], [[gain]], [[0.0]])
    loop = sampled_with_delays(plant, np.array([dead_time]), period)
    margins = siso_margins("integrator", loop)
    theta_gm = math.pi / (2 * delay_samples + 1)
    expected_gm = 20.0 * math.log10(2.0 * math.sin(theta_gm / 2.0) / (gain * period))
    theta_c = 2.0 * math.asin(gain * period / 2.0)
    expected_pm = math.degrees(math.pi / 2.0 - (delay_samples + 0.5) * theta_c)
    assert margins.gain_margin_db == pytest.approx(expected_gm, abs=1e-9)
    assert margins.phase_crossover == pytest.approx(theta_gm / period, rel=1e-4)
    assert margins.phase_margin_deg == pytest.approx(expected_pm, abs=1e-4)
    assert margins.gain_crossover == pytest.approx(theta_c / period, rel=1e-4)
    # with four times the gain margin's worth of gain it is unstable by that much
    unstable = siso_margins("integrator", loop * 10.0 ** (expected_gm / 20.0) * 4.0)
    assert unstable.gain_margin_db == pytest.approx(-20.0 * math.log10(4.0), abs=1e-9)
    # the Padé approximant of the whole dead time: accurate at the crossovers (ωT < π/2), it
    # misses the aliases ω + 2πk/Ts that the hold folds onto them (a few tenths of a dB)
    approximated = sampled_with_delays(plant, np.array([dead_time]), period, whole_samples=False)
    whole = siso_margins("integrator", approximated, dead_time)
    assert whole.gain_pade_error_deg < 1e-6
    assert whole.gain_margin_db == pytest.approx(expected_gm, abs=0.3)


def test_the_gain_margin_of_a_sampled_lag_loop_matches_jury():
    """k/(s(τs + 1)), ZOH at Ts: (z − 1)(z − a) + κ(b1 z + b0) is stable for κ < (1 − a)/b0.

    a = e^(−Ts/τ), b1 = k(Ts − τ(1 − a)), b0 = k(τ(1 − a) − a·Ts) (Jury: |c0| < 1 binds first).
    """
    gain, tau, period = 8.0, 0.2, 0.05
    plant = control.ss(
        [[0.0, 1.0], [0.0, -1.0 / tau]], [[0.0], [gain / tau]], [[1.0, 0.0]], [[0.0]]
    )
    margins = siso_margins("lag", sampled_with_delays(plant, np.zeros(1), period))
    a = math.exp(-period / tau)
    b1, b0 = gain * (period - tau * (1.0 - a)), gain * (tau * (1.0 - a) - a * period)
    kappa = (1.0 - a) / b0
    assert 2.0 * (1.0 + a) - kappa * (b1 - b0) > 0.0  # the other Jury condition holds there
    assert margins.gain_margin_db == pytest.approx(20.0 * math.log10(kappa), abs=1e-9)
    # the complex pair on the unit circle at κ: z² + c1 z + 1 with 2 cos θ = −c1
    theta = math.acos(-(kappa * b1 - 1.0 - a) / 2.0)
    assert margins.phase_crossover == pytest.approx(theta / period, rel=1e-4)

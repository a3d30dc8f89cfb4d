"""The linearized loop: the law against its compiled kernel, the operating point, the margins."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from uvms_control import Reference, make_controller

from uvms_dyn.analysis.joint_loops import loop_margins
from uvms_dyn.analysis.linear_law import linear_law
from uvms_dyn.analysis.operating_point import operating_point
from uvms_dyn.errors import ControllerError
from uvms_dyn.experiment.build import build_plant, make_controller_for
from uvms_dyn.experiment.scenario import load_scenario

pytest.importorskip("control")

# (preset, overrides): the literal law, the tuned one, the forward step, ρ̂* > 0 with an exactly
# linear reaching function (sign, α = 1: r = (K1 + K2)·s) and u_c = none, σ-modification (with
# ρ̂ = 0, its rest under σ > 0)
LAWS = [
    ("paper", {}),
    ("sim", {}),
    ("paper", {"adaptation_step": "forward"}),
    ("paper", {"rho_initial": 5.0, "sig": "sign", "alpha": 1.0, "u_c": "none"}),
    ("paper", {"sigma": 0.1}),
]


def law_responses(controller, t0: float, inputs: list[np.ndarray]) -> np.ndarray:
    """δU of the compiled law for errors [e, ė] at samples t0, t0 + Ts, ... after one at t0 − Ts."""

    def run(errors):
        controller.reset()
        ref = Reference(np.full(controller.n, 90.0), np.zeros(controller.n), np.zeros(controller.n))
        controller(t0 - controller.Ts, ref.eta_d, ref.eta_d_dot, ref)
        out = []
        for k, w in enumerate(errors):
            n = controller.n
            out.append(
                controller(t0 + k * controller.Ts, ref.eta_d - w[:n], ref.eta_d_dot - w[n:], ref)
            )
        return np.array(out)

    return run(inputs) - run([np.zeros_like(w) for w in inputs])


@pytest.mark.parametrize(("preset", "changes"), LAWS)
def test_the_linear_law_is_the_compiled_law_about_zero_error(preset, changes):
    controller = make_controller("asmc_pid_fat", 4, 0.01, preset, **changes)
    rng = np.random.default_rng(0)
    t0 = 7.3
    inputs = [1e-4 * rng.standard_normal(8) for _ in range(3)]
    actual = law_responses(controller, t0, inputs)
    state, predicted = np.zeros(8), []
    for w in inputs:
        law = linear_law(controller, t0)
        predicted.append(law.C @ state + law.D @ w)
        state = law.A @ state + law.B @ w
    predicted = np.array(predicted)
    scale = np.abs(actual).max(axis=1)
    # the first sample exactly; later ones within the frozen basis (φ turns by ω·Ts = 0.002 a
    # sample, and the P̂ the law has gathered enters U through the next φ)
    assert np.abs(actual[0] - predicted[0]).max() <= 1e-8 * scale[0]
    assert np.all(np.abs(actual - predicted).max(axis=1) <= 5e-3 * scale)


def test_the_linear_law_refuses_another_controller_and_a_bound_outside_its_range():
    with pytest.raises(ControllerError, match="expected an asmc_pid_fat controller"):
        linear_law(make_controller("pid", 4, 0.01), 0.0)
    controller = make_controller("asmc_pid_fat", 4, 0.01)
    with pytest.raises(ControllerError, match="rho_hat"):
        linear_law(controller, 0.0, np.full(4, 100.0))


@functools.cache
def shipped(preset: str):
    scenario = load_scenario("paper_sine", [f'controllers.options.asmc_pid_fat.preset="{preset}"'])
    plant = build_plant(scenario)
    return scenario, plant, make_controller_for(scenario, "asmc_pid_fat", plant)


@pytest.mark.parametrize("t", [0.0, 25.0, 41.0])
def test_the_operating_point_moves_as_the_reference_does(t):
    scenario, plant, _ = shipped("paper")
    point = operating_point(scenario, plant, t)
    assert point.reachable.all()
    eta, eta_dot, eta_ddot = scenario.reference.at(t)
    arm = scenario.arm.model
    columns = [arm.joint_index(name) for name in scenario.arm.controlled]
    rate = plant.derivative(t, point.state, point.command)
    n = arm.nv
    np.testing.assert_allclose(arm.rate_to_paper(rate[:n])[columns], eta_dot, atol=1e-12)
    np.testing.assert_allclose(arm.rate_to_paper(rate[n : 2 * n])[columns], eta_ddot, atol=1e-6)
    np.testing.assert_allclose(rate[2 * n :], 0.0, atol=1e-9)  # the spools settled
    np.testing.assert_allclose(arm.to_paper(point.state[:n])[columns], eta, atol=1e-12)
    # the held claw needs a few mN m: its command sits just beyond the deadband's edge (3 V)
    claw = arm.joint_index("claw")
    assert not point.deadband[claw] and 3.0 < abs(point.command[claw]) < 3.1


def test_the_literal_law_has_no_margin_on_the_shipped_arm_and_the_tuned_one_has():
    scenario, plant, controller = shipped("paper")
    literal = loop_margins(scenario, plant, controller, 0.0)
    assert all(j.gain_margin_db < -40.0 for j in literal.joints)
    assert not literal.stable
    scenario, plant, controller = shipped("sim")
    tuned = loop_margins(scenario, plant, controller, 0.0)
    assert all(j.gain_margin_db > 1.0 and j.phase_margin_deg > 20.0 for j in tuned.joints)
    assert tuned.stable and tuned.spectral_radius < 1.0
    # whole samples of dead time are exact: the Padé approximant has nothing left to stand for
    assert all(j.gain_pade_error_deg == 0.0 for j in tuned.joints)

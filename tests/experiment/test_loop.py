"""The closed loop: every scenario steps, the record is consistent, divergence is caught."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.errors import SimulationDiverged, SimulationInterrupted
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.record import load_run, write_run
from uvms_dyn.experiment.scenario import load_scenario, with_duration

SHIPPED = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
CONTROLLERS = ["asmc_pid_fat", "fat_zirkohi", "pid", "smc", "computed_torque"]


def short(name, seconds=1.0, overrides=()):
    return with_duration(load_scenario(name, list(overrides)), seconds)


@pytest.mark.parametrize("name", SHIPPED)
def test_every_scenario_runs_its_first_second_with_finite_values(name):
    scenario = short(name, 1.0, ["sensor.noise=0.01", "sensor.rate_noise=0.05"])
    record = simulate(scenario, scenario.controllers.names[0], progress=False)
    assert record.status == "completed" and not record.diverged
    assert record.samples == round(1.0 / scenario.simulation.control_period) + 1
    for field in ("q", "q_dot", "eta", "eta_dot", "eta_ddot", "U", "tau", "H_true"):
        assert np.all(np.isfinite(getattr(record, field))), field


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_controller_runs_a_step_for_a_second(controller):
    record = simulate(short("paper_step1"), controller, progress=False)
    assert np.all(np.isfinite(record.eta)) and np.all(np.isfinite(record.U))
    assert np.all(np.abs(record.U) <= 40.0 + 1e-9)
    # The paper metrics of a step are there, per joint.
    assert len(record.metrics["overshoot_deg"]) == 4


def test_record_identities():
    scenario = short("paper_sine", 2.0, ["simulation.control_period=0.0025"])
    record = simulate(scenario, "pid", progress=False)
    np.testing.assert_array_equal(record.H_true, record.U - record.eta_ddot)
    # Paper angles are the angle map of q; the desired configuration holds the claw.
    arm = scenario.arm.model
    np.testing.assert_allclose(arm.to_paper(record.q)[:, :4], record.eta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(arm.to_paper(record.q_des)[:, 4], 90.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(arm.to_paper(record.q_des)[:, :4], record.eta_des, atol=1e-9)
    # eta_ddot is the plant's exact acceleration: central differences of eta_dot
    # agree to O(Ts²) wherever the motion is smooth (after the dead-time start-up).
    dt = scenario.simulation.control_period
    central = (record.eta_dot[2:] - record.eta_dot[:-2]) / (2 * dt)
    exact = record.eta_ddot[1:-1]
    later = record.t[1:-1] > 0.5
    scale = np.abs(exact[later]).max()
    assert scale > 1.0  # the joints do accelerate
    np.testing.assert_allclose(central[later], exact[later], rtol=0, atol=0.01 * scale)


def test_proposed_controller_reports_its_estimates():
    record = simulate(short("paper_sine", 0.5), "asmc_pid_fat", progress=False)
    assert np.all(np.isfinite(record.H_hat)) and np.all(np.isfinite(record.rho_hat))
    assert np.all(np.isfinite(record.s))
    assert len(record.metrics["H_error_rms"]) == 4


def test_controllers_without_estimates_log_nan():
    record = simulate(short("paper_step1", 0.5), "pid", progress=False)
    assert np.all(np.isnan(record.H_hat)) and np.all(np.isnan(record.rho_hat))
    assert "H_error_rms" not in record.metrics


def test_same_seed_same_arrays_other_seed_other_noise():
    overrides = ["sensor.noise=0.05", "sensor.rate_noise=0.2", "sensor.quantisation=0.01"]
    scenario = short("sine_current", 1.5, overrides)
    first = simulate(scenario, "smc", progress=False)
    second = simulate(scenario, "smc", progress=False)
    for field in ("q", "q_dot", "eta_ddot", "U", "tau"):
        np.testing.assert_array_equal(getattr(first, field), getattr(second, field), err_msg=field)
    other = simulate(short("sine_current", 1.5, [*overrides, "simulation.seed=9"]), "smc",
                     progress=False)  # fmt: skip
    assert not np.array_equal(first.U, other.U)


def test_saturation_divergence_keeps_the_partial_record():
    scenario = short("paper_step2", 2.0, ["simulation.saturation_time=0.1"])
    with pytest.raises(SimulationDiverged) as info:
        simulate(scenario, "pid", progress=False)
    message = str(info.value)
    assert "paper_step2 / pid" in message and "saturated" in message and "t = 0.1" in message
    record = info.value.record
    assert record.diverged and record.status.startswith("diverged: ")
    assert 0 < record.samples < 200
    assert record.t[-1] == pytest.approx(0.11, abs=0.011)
    assert record.metrics == {}


def test_limit_divergence_names_the_joint():
    # Start the wrist at rest at its upper limit, 270 deg, with almost no margin: it sags
    # past the limit under its own weight before the (dead-time delayed) valve reacts.
    at_limit = "[90, 90, 180, 270]"
    scenario = short(
        "paper_step1",
        1.0,
        [
            f"reference.initial={at_limit}",
            f"reference.target={at_limit}",
            "simulation.divergence_margin=0.001",
        ],
    )
    with pytest.raises(SimulationDiverged, match=r"joint 'wrist' .* beyond its limits") as info:
        simulate(scenario, "pid", progress=False)
    assert info.value.record.diverged
    assert info.value.record.samples >= 1


def test_non_finite_state_is_caught():
    """RK4 at 100 ms, far beyond the stability limit of the valve damping: the state blows up."""
    unstable = ['simulation.integrator="rk4"', "simulation.plant_step=0.1"]
    limits_off = "simulation.divergence_margin=1e300"
    scenario = short("paper_step1", 4.0, [*unstable, "simulation.control_period=0.1", limits_off])
    with pytest.raises(SimulationDiverged, match="non-finite state") as info:
        simulate(scenario, "pid", progress=False)
    record = info.value.record
    assert 1 < record.samples < 41
    assert np.all(np.isfinite(record.q))  # the partial record holds the finite samples only


def test_observer_sees_every_sample():
    calls = []
    scenario = short("paper_step1", 0.5)
    simulate(scenario, "pid", observer=lambda t, q, q_des: calls.append((t, q, q_des)),
             progress=False)  # fmt: skip
    assert [round(t, 6) for t, _, _ in calls] == [round(0.01 * k, 6) for k in range(51)]
    assert all(q.shape == (5,) and q_des.shape == (5,) for _, q, q_des in calls)
    np.testing.assert_allclose(
        scenario.arm.model.to_paper(calls[0][2])[:4], scenario.reference.target
    )


def test_dead_time_delays_the_torque():
    scenario = short("paper_step1", 0.6, ["actuator.model=lag", "actuator.dead_time=0.2"])
    record = simulate(scenario, "pid", progress=False)
    before = record.t < 0.2 - 1e-9
    assert np.all(np.abs(record.U[before]) > 1.0)  # commanding from the start ...
    np.testing.assert_array_equal(record.tau[before], 0.0)  # ... no torque during the dead time
    assert np.all(np.abs(record.tau[record.t > 0.25]) > 0.0)


def test_progress_line_only_when_asked(capsys):
    simulate(short("paper_step1", 0.3), "pid", progress=False)
    assert capsys.readouterr().err == ""
    simulate(short("paper_step1", 0.3), "pid", progress=True)
    assert "paper_step1 / pid" in capsys.readouterr().err


def test_ctrl_c_keeps_the_partial_record(tmp_path):
    """Ctrl-C (a KeyboardInterrupt raised inside the loop) stops the run but keeps what it has."""

    def press_ctrl_c_at_half_a_second(t, q, q_des):
        if t >= 0.5:
            raise KeyboardInterrupt

    scenario = short("paper_step1", 2.0)
    with pytest.raises(SimulationInterrupted, match=r"stopped by Ctrl-C at t = 0\.\d+ s") as info:
        simulate(scenario, "pid", observer=press_ctrl_c_at_half_a_second, progress=False)
    record = info.value.record
    assert not record.diverged and record.status.startswith("interrupted: ")
    # every sample computed is kept: at least up to the observed one, at most a chunk more
    assert 0.5 - 1e-9 <= record.t[-1] <= 0.5 + 0.1 + 1e-9 and np.all(np.isfinite(record.eta))
    saved = load_run(write_run(record, tmp_path / "partial").path)
    assert saved.status == record.status and saved.samples == record.samples

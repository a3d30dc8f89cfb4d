"""V of eq. 21 from a record: the replayed controller states, the definition, refused records."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import uvms_control as uc

from uvms_dyn import legendre
from uvms_dyn.analysis import fits
from uvms_dyn.analysis.lyapunov import controller_of, lyapunov, replay
from uvms_dyn.errors import RunRecordError
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration

WINDOW = (4.0, 12.0)


@pytest.fixture(scope="module", params=["asmc_pid_fat", "fat_zirkohi"])
def record(request):
    overrides = ["sensor.noise=0.01", "sensor.rate_noise=0.1", "sensor.quantisation=0.005"]
    scenario = with_duration(load_scenario("paper_sine", overrides), 12.0)
    return simulate(scenario, request.param, preset="sim", progress=False)


def test_the_replay_reproduces_the_recorded_estimate_from_its_coefficients(record):
    states = replay(record)
    phi = legendre.basis(np.sin(0.2 * record.t), 4)  # the sim presets' ω and m
    H_hat = np.einsum("kp,kpn->kn", phi, states.P_hat)
    np.testing.assert_allclose(H_hat, record.H_hat, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(states.s, record.s)


def test_v_is_eq_21_with_the_best_fit_and_its_peak_error(record):
    states = replay(record)
    trace = lyapunov(record, record.H_true, WINDOW, (4, 0.2), states)
    fit = fits.fit_time_basis(record.t, record.H_true, 4, 0.2, WINDOW)
    np.testing.assert_array_equal(trace.P_star, fit.coefficients)
    np.testing.assert_array_equal(trace.rho_star, fit.peak)
    mask = fits.window_mask(record.t, WINDOW)
    for k in np.flatnonzero(mask)[::97]:
        row = k - np.flatnonzero(mask)[0]
        for i in range(record.U.shape[1]):
            E = states.error[k, :, i]
            expected = 0.5 * E @ states.P0[i] @ E + np.sum(
                (fit.coefficients[:, i] - states.P_hat[k, :, i]) ** 2
            ) / (2.0 * states.lambda1[i])
            if record.controller == "asmc_pid_fat":
                expected += 0.5 * states.s[k, i] ** 2 + (
                    fit.peak[i] - states.rho_hat[k, i]
                ) ** 2 / (2.0 * states.lambda2[i])
            np.testing.assert_allclose(trace.V_joint[row, i], expected, rtol=1e-12)
    rises = trace.rises()
    assert 0.0 <= rises["total"]["fraction_rising"] <= 1.0
    np.testing.assert_allclose(trace.V, trace.V_joint.sum(axis=1), rtol=1e-14)


def test_the_compiled_replay_is_the_controller_called_at_every_sample(record):
    """law_along's states are those of per-sample calls of the rebuilt controller, bit for bit."""
    states = replay(record)
    ctrl = controller_of(record)
    for k in range(record.t.size):
        ref = uc.Reference(record.eta_des[k], record.eta_des_dot[k], record.eta_des_ddot[k])
        ctrl(float(record.t[k]), record.eta_measured[k], record.eta_dot_measured[k], ref)
        if k % 101 == 0 or k == record.t.size - 1:
            np.testing.assert_array_equal(states.P_hat[k], ctrl.diagnostics.P_hat)
            np.testing.assert_array_equal(states.rho_hat[k], ctrl.diagnostics.rho_hat)


def test_a_record_whose_samples_are_not_a_period_apart_is_refused(record):
    t = record.t.copy()
    t[30:] += 1e-3
    with pytest.raises(RunRecordError, match=r"sample 30 \(t = 0\.301 s\) is 0\.011 s after"):
        replay(dataclasses.replace(record, t=t))


def test_a_record_the_controller_did_not_write_is_refused(record):
    U = record.U.copy()
    U[50, 1] += 0.01
    with pytest.raises(RunRecordError, match=r"departs from the record at sample 50 .* in U"):
        replay(dataclasses.replace(record, U=U))


def test_v_is_only_defined_for_the_fat_controllers():
    scenario = with_duration(load_scenario("paper_sine"), 1.0)
    pid = simulate(scenario, "pid", progress=False)
    with pytest.raises(RunRecordError, match=r"V of eq\. 21 is defined for"):
        replay(pid)

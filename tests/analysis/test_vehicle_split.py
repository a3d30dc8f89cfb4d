"""The split of H on a floating base: the vehicle group closes the sum and vanishes without it;
its RMS over a window (group_share), as a campaign row takes it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uvms_dyn.analysis.uncertainty import TERMS, decompose, group_share
from uvms_dyn.errors import InputError, RunRecordError
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration

VEHICLE_TERMS = [term.name for term in TERMS if term.group == "vehicle"]
CURRENT = [
    'water.current.model="constant"', "water.current.velocity=[0.15, -0.05, 0.02]",
]  # fmt: skip


@pytest.mark.parametrize("overrides", [[], CURRENT], ids=["still", "current"])
def test_the_split_closes_on_the_passive_vehicle(overrides):
    scenario = with_duration(load_scenario("passive_vehicle_sine", overrides), 20.0)
    record = simulate(scenario, "asmc_pid_fat", progress=False)
    split = decompose(record)
    assert np.all(split.closure_error() <= 1e-12), split.closure_error()
    rms = {name: np.sqrt(np.mean(split.terms[name] ** 2, axis=0)) for name in VEHICLE_TERMS}
    # the base moves (the arm's reaction rocks it), so each term is there, on every joint
    for name, values in rms.items():
        assert np.all(values > 1e-6), (name, values)
    # and it is a modest share of H on this trimmed, heavy vehicle
    total = np.sqrt(np.mean(split.groups()["vehicle"] ** 2, axis=0))
    assert np.all(total < 0.5 * np.sqrt(np.mean(split.H_true**2, axis=0)))


def test_the_vehicle_group_is_zero_on_a_fixed_base():
    record = simulate(with_duration(load_scenario("paper_sine"), 5.0), "pid", progress=False)
    split = decompose(record)
    for name in VEHICLE_TERMS:
        np.testing.assert_array_equal(split.terms[name], 0.0, err_msg=name)


def test_a_floating_record_without_its_vehicle_arrays_is_refused():
    scenario = with_duration(load_scenario("passive_vehicle_steps"), 1.0)
    record = simulate(scenario, "pid", progress=False)
    stripped = dataclasses.replace(record, vehicle_acceleration=None)
    with pytest.raises(RunRecordError, match="vehicle_acceleration"):
        decompose(stripped)


def test_group_share_is_the_splits_group_over_the_window_at_every_kth_sample():
    scenario = with_duration(load_scenario("dp_current"), 4.0)
    record = simulate(scenario, "asmc_pid_fat", progress=False)
    split = decompose(record)
    vehicle, t = split.groups()["vehicle"], split.t
    for every in (1, 7):
        share = group_share(record, "vehicle", 1.0, 3.0, every)
        chosen = np.flatnonzero((t >= 1.0) & (t <= 3.0))[::every]
        assert share.samples == chosen.size == (201 if every == 1 else 29)
        rms = np.sqrt(np.mean(vehicle[chosen] ** 2, axis=0))
        h_rms = np.sqrt(np.mean(split.H_true[chosen] ** 2, axis=0))
        np.testing.assert_allclose(share.rms, rms, rtol=1e-12, atol=0)
        np.testing.assert_allclose(share.H_rms, h_rms, rtol=1e-15, atol=0)
        np.testing.assert_allclose(share.share, rms / h_rms, rtol=1e-12, atol=0)
    assert share.joints == ("neck", "shoulder", "elbow", "wrist") and np.all(share.rms > 0.0)
    inertia = group_share(record, "inertia", 0.0, 4.0)
    np.testing.assert_allclose(
        inertia.rms, np.sqrt(np.mean(split.groups()["inertia"] ** 2, axis=0)), rtol=1e-12
    )


def test_group_share_refuses_the_actuator_group_an_empty_window_and_a_bad_stride():
    record = simulate(with_duration(load_scenario("paper_sine"), 1.0), "pid", progress=False)
    np.testing.assert_array_equal(group_share(record, "vehicle", 0.0, 1.0).rms, 0.0)
    with pytest.raises(InputError, match="group: 'actuator'; the dynamics groups are"):
        group_share(record, "actuator", 0.0, 1.0)
    with pytest.raises(InputError, match="every: expected an integer >= 1, got 0"):
        group_share(record, "vehicle", 0.0, 1.0, every=0)
    with pytest.raises(RunRecordError, match=r"no sample in the window \[2, 3\] s"):
        group_share(record, "vehicle", 2.0, 3.0)

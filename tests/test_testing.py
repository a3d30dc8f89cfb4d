"""uvms_dyn.testing: the public identity checks find broken plants, and say what did not run."""

from __future__ import annotations

import dataclasses
import json
import math
import sys

import numpy as np
import pytest

from tests.support.reference_plant import arm_by_name, with_links
from uvms_dyn.assets import shipped_arms
from uvms_dyn.errors import InputError
from uvms_dyn.testing import (
    TOLERANCES,
    assert_dynamics_identities,
    check_dynamics_identities,
    random_states,
)


def rows(report):
    return {row.name: row for row in report.identities}


def test_a_drag_that_pushes_instead_of_resisting_fails_both_drag_identities():
    arm = with_links(arm_by_name("uvms_arm"), cd_normal=-1.1, cd_axial=-0.9,
                     linear_damping=-np.ones(6))  # fmt: skip
    report = check_dynamics_identities(arm, states=3)
    found = rows(report)
    assert found["drag dissipates, still water"].passed is False
    assert found["drag dissipates per link, in a current"].passed is False
    assert found["M symmetric"].passed and found["buoyancy = −∂U_B/∂q"].passed
    with pytest.raises(AssertionError, match=r"drag dissipates, still water .* FAIL"):
        assert_dynamics_identities(arm, states=3)


def test_a_negative_added_mass_fails_its_semi_definiteness():
    arm = arm_by_name("uvms_arm")
    negative = with_links(arm, added_mass=-np.asarray(arm.links[1].added_mass))
    report = check_dynamics_identities(negative, states=2)
    found = rows(report)
    assert found["M_A positive semi-definite"].passed is False
    assert found["M_A positive semi-definite"].value > 0.1
    assert found["M_A symmetric"].passed and found["M symmetric"].passed
    assert not report.passed and found["M_A positive semi-definite"] in report.failures


def test_the_report_lists_every_identity_with_tolerance_and_as_json():
    report = check_dynamics_identities(shipped_arms()["mixed_arm"], states=2, seed=3)
    assert [row.name for row in report.identities] == list(TOLERANCES)
    assert report.passed and (report.nv, report.states, report.seed) == (5, 2, 3)
    table = report.table()
    for name, tolerance in TOLERANCES.items():
        assert name in table
        assert rows(report)[name].tolerance == tolerance
    count = len(TOLERANCES)
    assert table.splitlines()[-1] == f"passed: {count} of {count} identities hold"
    data = json.loads(json.dumps(report.as_dict()))
    assert data["passed"] is True and len(data["identities"]) == len(TOLERANCES)


def test_without_mujoco_its_rows_do_not_run_and_say_why(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` raises ImportError
    report = check_dynamics_identities(arm_by_name("uvms_arm"), states=1)
    mujoco_rows = [row for row in report.identities if row.name.startswith("MuJoCo")]
    assert len(mujoco_rows) == 3
    for row in mujoco_rows:
        assert row.passed is None and math.isnan(row.value)
        assert "pip install 'uvms-dyn[check]'" in row.note
    assert report.passed
    assert json.loads(json.dumps(report.as_dict()))["identities"][-1]["value"] is None


def test_an_arm_without_hydrodynamic_links_does_not_run_the_drag_rows():
    arm = dataclasses.replace(arm_by_name("uvms_arm"), links=())
    found = rows(check_dynamics_identities(arm, states=1))
    assert found["drag dissipates, still water"].passed is None
    assert found["drag dissipates, still water"].note == "no hydrodynamic links"
    assert found["energy conserved (no drag, current, actuators)"].passed


def test_random_states_stay_within_the_limits_and_within_pi_without():
    arm = arm_by_name("mixed_arm")
    states = random_states(arm, np.random.default_rng(0), 200, speed=0.5)
    q = np.array([state[0] for state in states])
    low = np.array([j.lower if j.bounded else -np.pi for j in arm.joints])
    high = np.array([j.upper if j.bounded else np.pi for j in arm.joints])
    assert np.all(q >= low) and np.all(q <= high)
    assert np.all(q.min(axis=0) < low + 0.1 * (high - low))  # the whole range is drawn
    np.testing.assert_allclose(np.std([s[1] for s in states]), 0.5, rtol=0.1)


@pytest.mark.parametrize(
    ("option", "value"),
    [("states", 0), ("states", 2.5), ("speed", -1.0), ("energy_time", math.nan)],
)
def test_bad_options_name_the_option(option, value):
    with pytest.raises(InputError, match=rf"^{option}: "):
        check_dynamics_identities(arm_by_name("uvms_arm"), **{option: value})

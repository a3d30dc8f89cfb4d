"""Any arm underwater: a seeded subset of example-robot-data's fixed-base arms loads, passes
the dynamics identities and runs any_sine with PID; the viewer shows continuous joints.

The full sweep over every URDF is ``benchmarks/any_arm_sweep.py`` (too slow for each CI run).
"""

from __future__ import annotations

import math
import random
import warnings

import pytest

from tests.support.example_robots import example_robot_urdfs, fixed_base_arm, label
from uvms_dyn import load_arm
from uvms_dyn.assets import arm_path
from uvms_dyn.cli import main
from uvms_dyn.errors import UvmsWarning
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration
from uvms_dyn.testing import assert_dynamics_identities

FIXED_BASE = [path for path in example_robot_urdfs() if fixed_base_arm(path)]
#: Two arms that did not load before (a continuous joint; a massless frame on a fixed joint),
#: and three more drawn with a fixed seed.
NAMED = ("kinova_description/robots/kinova.urdf", "so_arm_description/urdf/so101.urdf")
SUBSET = [p for p in FIXED_BASE if label(p) in NAMED] + random.Random(14).sample(
    [p for p in FIXED_BASE if label(p) not in NAMED], 3
)


def test_the_subset_is_drawn_from_many_fixed_base_arms():
    assert len(FIXED_BASE) >= 50
    assert len(SUBSET) == 5 and len({label(p) for p in SUBSET}) == 5


@pytest.mark.parametrize("urdf", SUBSET, ids=label)
def test_a_fixed_base_arm_loads_obeys_the_identities_and_tracks_any_sine(urdf):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UvmsWarning)  # doubtful inertias, mimic joints
        arm = load_arm(urdf)
    assert arm.nv >= 2 and arm.model.nq == arm.model.nv
    assert_dynamics_identities(arm, states=2, energy_time=1.0)
    scenario = with_duration(load_scenario("any_sine", [f'arm.urdf="{urdf}"']), 2.0)
    assert scenario.arm.controlled == arm.joint_names
    record = simulate(scenario, "pid", progress=False)
    assert record.status == "completed" and not record.diverged
    assert all(math.isfinite(x) for x in record.metrics["rmse_deg"])


def test_the_live_viewer_draws_an_arm_with_continuous_and_prismatic_joints(tmp_path, capsys):
    page = tmp_path / "mixed.html"
    assert main(["view", "any_sine", "--arm", "mixed_arm", "-c", "pid", "--duration", "1",
                 "--speed", "max", "--no-wait", "--html", str(page)]) == 0  # fmt: skip
    assert "any_sine / pid: completed" in capsys.readouterr().out
    assert page.stat().st_size > 0


def test_any_sine_turns_a_continuous_joint_past_half_a_turn():
    """An unbounded joint is never 'beyond its limits': the turret tracks a 220 deg sine."""
    scenario = with_duration(load_scenario("any_sine", [
        f'arm.urdf="{arm_path("mixed_arm")}"', "reference.period=60.0",
        "reference.amplitude=[220.0, 5.0, 10.0, 10.0, 30.0]",
    ]), 15.0)  # fmt: skip
    record = simulate(scenario, "pid", progress=False)
    assert not record.diverged
    assert record.eta[:, 0].max() > 200.0  # past +180 deg, the angle is not wrapped

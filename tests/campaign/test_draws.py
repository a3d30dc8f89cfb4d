"""Draws and plans: common random numbers, determinism and independence of what a draw must
not depend on; sweep points; tasks, arms and pairs of a sweep."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.campaign import load_campaign
from uvms_dyn.campaign.campaign import Perturbation, Sweep
from uvms_dyn.campaign.draws import draw, sample_seed, sweep_points
from uvms_dyn.campaign.plan import Arm, pairs, tasks

RELATIVE = Perturbation("actuator.deadband", "relative", 0.2, None, (3.0, 5.0), True)
VECTOR = Perturbation("water.current.velocity", "normal", [0.1, 0.0, 0.0], [0.05, 0.05, 0.0],
                      None, False)  # fmt: skip
UNIFORM = Perturbation("sensor.noise", "uniform", 0.0, 0.05, None, False)


def test_a_draw_depends_on_seed_sample_and_key_only():
    assert draw(UNIFORM, 1, 3, 0) == draw(UNIFORM, 1, 3, 0)
    assert draw(UNIFORM, 1, 3, 0) != draw(UNIFORM, 1, 4, 0)
    assert draw(UNIFORM, 1, 3, 0) != draw(UNIFORM, 2, 3, 0)
    renamed = Perturbation("hold.gain", "uniform", 0.0, 0.05, None, False)
    assert draw(renamed, 1, 3, 0) != draw(UNIFORM, 1, 3, 0)  # each key its own stream
    assert sample_seed(1, 3) == sample_seed(1, 3) != sample_seed(1, 4)
    assert 0 <= sample_seed(1, 3) < 2**32


def test_distributions_and_their_ranges():
    values = np.array([draw(RELATIVE, 0, i, 1) for i in range(400)])
    assert values.min() >= 4.0 and values.max() <= 6.0  # 5 ± 20 % (the second scenario)
    assert values.min() < 4.1 and values.max() > 5.9
    # the same unit variate scales each scenario's nominal value
    np.testing.assert_allclose(
        [draw(RELATIVE, 0, i, 0) / 3.0 for i in range(20)],
        [draw(RELATIVE, 0, i, 1) / 5.0 for i in range(20)], rtol=1e-15,
    )  # fmt: skip
    noise = np.array([draw(UNIFORM, 0, i, 0) for i in range(400)])
    assert noise.min() >= 0.0 and noise.max() <= 0.05
    current = np.array([draw(VECTOR, 0, i, 0) for i in range(4000)])
    np.testing.assert_allclose(current.mean(axis=0), [0.1, 0.0, 0.0], atol=0.004)
    np.testing.assert_allclose(current.std(axis=0), [0.05, 0.05, 0.0], atol=0.003)
    assert abs(np.corrcoef(current[:, 0], current[:, 1])[0, 1]) < 0.05  # independent elements


def test_shared_draws_one_variate_for_every_element():
    shared = Perturbation("reference.target", "uniform", [0.0, 10.0], [1.0, 20.0], None, True)
    value = draw(shared, 0, 0, 0)
    assert value[1] == pytest.approx(10.0 + 10.0 * value[0], abs=1e-12)
    separate = Perturbation("reference.target", "uniform", [0.0, 10.0], [1.0, 20.0], None, False)
    values = np.array([draw(separate, 0, i, 0) for i in range(50)])
    assert not np.allclose(values[:, 1], 10.0 + 10.0 * values[:, 0])


def test_grid_and_latin_hypercube_points():
    grid = Sweep(("a", "b"), {}, {"a": (1, 2), "b": (10, 20, 30)}, {})
    assert sweep_points(grid, 0) == tuple({"a": a, "b": b} for a in (1, 2) for b in (10, 20, 30))
    assert grid.designs() == ("grid",) * 6 and grid.kind == "grid"
    lhs = Sweep(("a", "b"), {}, {}, {"a": (0.0, 1.0, False), "b": (10.0, 20.0, False)}, 8)
    assert lhs.points == 8 and lhs.kind == "lhs"
    points = sweep_points(lhs, 4)
    assert points == sweep_points(lhs, 4) != sweep_points(lhs, 5)
    a = np.array([p["a"] for p in points])
    b = np.array([p["b"] for p in points])
    # one point in each eighth of each range (Latin hypercube)
    assert sorted(np.floor(a * 8).astype(int)) == list(range(8))
    assert sorted(np.floor((b - 10.0) / 10.0 * 8).astype(int)) == list(range(8))


def test_one_at_a_time_beside_a_latin_hypercube_with_an_integer_key():
    sweep = Sweep(
        ("w", "m"), {"w": (0.1, 0.4), "m": (2, 6)}, {}, {"w": (0.1, 0.4, False), "m": (2, 6, True)},
        20,
    )  # fmt: skip
    assert sweep.designs() == ("nominal", "each", "each", "each", "each") + ("lhs",) * 20
    assert sweep.kind == "each+lhs" and sweep.points == 25
    points = sweep_points(sweep, 3)
    assert points[:5] == ({}, {"w": 0.1}, {"w": 0.4}, {"m": 2}, {"m": 6})
    m = [p["m"] for p in points[5:]]
    assert all(isinstance(v, int) for v in m) and sorted(set(m)) == [2, 3, 4, 5, 6]
    assert sorted(m) == sorted([2, 3, 4, 5, 6] * 4)  # 20 strata over 5 whole numbers
    w = np.array([p["w"] for p in points[5:]])
    assert sorted(np.floor((w - 0.1) / 0.3 * 20).astype(int)) == list(range(20))


JOINTS = ("actuator.a.deadband", "actuator.b.deadband", "actuator.c.deadband")
PER_JOINT = Perturbation("actuator.deadband", "relative", 0.2, None, ([3.0, 4.0, 5.0],), False,
                         JOINTS)  # fmt: skip


def test_a_key_for_every_joint_is_drawn_per_joint():
    values = np.array([draw(PER_JOINT, 0, i, 0) for i in range(400)])
    assert values.shape == (400, 3)
    factors = values / [3.0, 4.0, 5.0]
    assert factors.min() >= 0.8 and factors.max() <= 1.2
    assert abs(np.corrcoef(factors[:, 0], factors[:, 1])[0, 1]) < 0.15  # independent joints
    shared = PER_JOINT.__class__(**{**PER_JOINT.__dict__, "shared": True})
    one = np.array([draw(shared, 0, i, 0) for i in range(20)]) / [3.0, 4.0, 5.0]
    np.testing.assert_allclose(one, one[:, :1].repeat(3, axis=1), rtol=1e-14)
    assert PER_JOINT.settings([1.0, 2.0, 3.0]) == {
        "actuator.a.deadband": 1.0, "actuator.b.deadband": 2.0, "actuator.c.deadband": 3.0,
    }  # fmt: skip
    uniform = Perturbation("hydro.cd_normal", "uniform", 0.8, 1.4, None, False, ("h.x", "h.y"))
    assert uniform.shape(0) == (2,) and set(uniform.settings(1.0)) == {"h.x", "h.y"}
    assert UNIFORM.settings(0.01) == {"sensor.noise": 0.01}


CAMPAIGN = """
scenario = "paper_step1"
duration = 1.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = {samples}
seed = 9
[perturb]
"sensor.noise" = {{ uniform = [0.0, 0.05] }}
[sweep]
"controllers.options.asmc_pid_fat.omega" = [0.1, 0.2, 0.5]
"""


@pytest.fixture
def sweep_file(tmp_path):
    def write(samples: int):
        path = tmp_path / f"sweep{samples}.toml"
        path.write_text(CAMPAIGN.format(samples=samples))
        return path

    return write


def test_tasks_of_a_sweep(sweep_file):
    campaign = load_campaign(sweep_file(2))
    planned = tasks(campaign)
    # per sample: asmc_pid_fat at 3 points, pid (unswept) once
    assert [(t.identity["sample"], t.identity["controller"], t.identity["sweep_point"])
            for t in planned] == [
        (s, c, p) for s in range(2)
        for c, p in [("asmc_pid_fat@sim", 0), ("asmc_pid_fat@sim", 1), ("asmc_pid_fat@sim", 2),
                     ("pid", None)]
    ]  # fmt: skip
    assert len({t.key for t in planned}) == len(planned)
    omega = [t.identity["controllers.options.asmc_pid_fat.omega"] for t in planned[:4]]
    assert omega == [0.1, 0.2, 0.5, None]
    request = planned[1].payload.request
    assert "controllers.options.asmc_pid_fat.omega=0.2" in request.overrides
    assert (request.controller, request.preset) == ("asmc_pid_fat", "sim")
    # common random numbers: every run of a sample has its draw and seed
    first = [t.identity for t in planned[:4]]
    assert len({(i["sensor.noise"], i["simulation.seed"]) for i in first}) == 1
    # the nominal oracle model leaves the draws out
    assert "sensor.noise" not in " ".join(request.oracle_overrides)


def test_more_samples_keep_the_earlier_tasks(sweep_file):
    fewer, more = tasks(load_campaign(sweep_file(2))), tasks(load_campaign(sweep_file(3)))
    assert more[: len(fewer)] == fewer


def test_pairs_of_a_grid_sweep(sweep_file):
    compared = pairs(load_campaign(sweep_file(2)))
    pid = Arm("paper_step1", "pid", None)
    controllers = [p for p in compared if p.kind == "controllers"]
    assert controllers == [
        (Arm("paper_step1", "asmc_pid_fat@sim", point), pid, "controllers") for point in range(3)
    ]
    sweep = [(p.a.point, p.b.point) for p in compared if p.kind == "sweep"]
    assert sweep == [(0, 1), (0, 2), (1, 2)]


def test_a_campaign_over_two_scenarios(tmp_path):
    path = tmp_path / "two.toml"
    path.write_text(
        'scenarios = ["paper_step1", "paper_sine"]\nduration = 1.0\ncontrollers = ["pid"]\n'
        'samples = 3\n[perturb]\n"simulation.saturation_time" = { relative = 0.5 }\n'
    )
    campaign = load_campaign(path)
    planned = tasks(campaign)
    assert [(t.identity["scenario"], t.identity["sample"]) for t in planned] == [
        (scenario, sample) for scenario in ("paper_step1", "paper_sine") for sample in range(3)
    ]
    assert len({t.key for t in planned}) == 6
    # sample i is the same draw in both scenarios (here both nominal values are 20 s)
    step, sine = planned[:3], planned[3:]
    assert [t.identity["simulation.saturation_time"] for t in step] == [
        t.identity["simulation.saturation_time"] for t in sine
    ]
    assert all(10.0 <= t.identity["simulation.saturation_time"] <= 30.0 for t in planned)

"""Variants of a campaign's scenarios, and the vehicle's, thrusters' and DP's keys as campaign keys:
what the file accepts, one-line errors for what it does not, the runs and the pairs planned."""

from __future__ import annotations

import json

import numpy as np
import pytest

from uvms_dyn.campaign import load_campaign, run_campaign
from uvms_dyn.campaign.adapter import load, nominal_value, simulate_run, targets
from uvms_dyn.campaign.plan import Arm, campaign_hash, interactions, metric_columns, pairs, tasks
from uvms_dyn.campaign.store import read_table
from uvms_dyn.errors import CampaignError

HEAD = """
scenario = "paper_step1"
duration = 1.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = 2
seed = 7
"""
VARIANTS = """
[variants]
fixed = ['base.vehicle="uvic1"', 'base.kind="fixed"']
dp = ['base.vehicle="uvic1"', 'base.kind="dp"']
"""
VEHICLE_DRAWS = """
[perturb]
"actuator.deadband" = { relative = 0.2 }
"vehicle.mass_scale" = { relative = 0.01 }
"vehicle.center_of_gravity" = { uniform = [[-0.03, -0.005, -0.05], [-0.02, 0.005, -0.04]] }
"thruster.f_max" = { relative = 0.1 }
"base.dp.kp" = { relative = 0.1, shared = true }
"base.sensor.position_noise" = { uniform = [0.0, 0.01] }
"""


def _campaign(tmp_path, text, head=HEAD):
    path = tmp_path / "variants.toml"
    path.write_text(head + text)
    return load_campaign(path)


def test_variants_repeat_every_run_on_the_same_draws(tmp_path):
    campaign = _campaign(tmp_path, VARIANTS + VEHICLE_DRAWS)
    assert [v.name for v in campaign.variants] == ["fixed", "dp"]
    planned = tasks(campaign)
    assert [(t.identity["variant"], t.identity["sample"], t.identity["controller"])
            for t in planned] == [
        (v, s, c) for v in ("fixed", "dp") for s in range(2) for c in ("asmc_pid_fat@sim", "pid")
    ]  # fmt: skip
    assert len({t.key for t in planned}) == 8 and "-paper_step1-dp-s00001-pid" in planned[-1].key
    drawn = [c for c in planned[0].identity if c.startswith(("vehicle.", "thruster.", "base."))]
    assert "thruster.surge_port.f_max" in drawn and "vehicle.center_of_gravity[2]" in drawn
    # common random numbers: sample i has the same seed and draws in both variants
    for fixed, dp in zip(planned[:4], planned[4:], strict=True):
        same = {k: v for k, v in fixed.identity.items() if k != "variant"}
        assert same == {k: v for k, v in dp.identity.items() if k != "variant"}
        tail = [o for o in dp.payload.request.overrides if not o.startswith("base.kind")]
        assert [o for o in fixed.payload.request.overrides if not o.startswith("base.kind")] == tail
    request = planned[4].payload.request
    position = request.overrides.index('base.kind="dp"')
    seed = next(i for i, o in enumerate(request.overrides) if o.startswith("simulation.seed"))
    assert position < seed
    assert 'base.kind="dp"' in request.oracle_overrides  # the nominal model is of the variant
    assert not any(o.startswith("vehicle.") for o in request.oracle_overrides)
    kp = next(o for o in request.overrides if o.startswith("base.dp.kp="))
    assert kp.count(",") == 5  # six gains, one shared factor


def test_variant_pairs_and_interactions(tmp_path):
    campaign = _campaign(tmp_path, VARIANTS)
    compared = pairs(campaign)
    assert [(p.a.label, p.b.label, p.kind) for p in compared] == [
        ("asmc_pid_fat@sim [fixed]", "pid [fixed]", "controllers"),
        ("asmc_pid_fat@sim [dp]", "pid [dp]", "controllers"),
        ("asmc_pid_fat@sim [dp]", "asmc_pid_fat@sim [fixed]", "variants"),
        ("pid [dp]", "pid [fixed]", "variants"),
    ]
    (interaction,) = interactions(campaign)
    assert interaction.pair == compared[1] and interaction.reference == compared[0]
    arm = Arm("s", "pid", 3, "dp")
    assert (arm.label, arm.plain) == ("pid #3 [dp]", "pid #3")


def test_without_variants_the_hash_keys_and_columns_stay_as_they_were(tmp_path):
    plain = _campaign(tmp_path, "")
    assert "variants" not in plain.to_mapping() and plain.variant_names == (None,)
    assert all("variant" not in t.identity for t in tasks(plain))
    assert tasks(plain)[0].key.endswith("-paper_step1-s00000-asmc_pid_fat@sim")
    with_variants = _campaign(tmp_path, VARIANTS)
    assert campaign_hash(with_variants) != campaign_hash(plain)


def test_vehicle_metrics_are_columns_of_the_vehicle_and_metrics_choose_the_family(tmp_path):
    chosen = _campaign(tmp_path, 'metrics = ["overshoot", "vehicle_position_error_rms"]\n')
    columns = ["overshoot_neck", "mate_neck", "vehicle_position_error_rms", "H_vehicle_share_neck"]
    assert metric_columns(chosen, columns) == [
        ("overshoot_neck", "overshoot", "neck"),
        ("vehicle_position_error_rms", "vehicle_position_error_rms", "vehicle"),
    ]
    every = _campaign(tmp_path, "")
    assert [m for _, m, _ in metric_columns(every, columns)] == [
        "overshoot", "mate", "vehicle_position_error_rms", "H_vehicle_share",
    ]  # fmt: skip


def test_a_duration_per_scenario(tmp_path):
    head = HEAD.replace("duration = 1.0", "duration = { paper_sine = 2.0 }").replace(
        'scenario = "paper_step1"', 'scenarios = ["paper_step1", "paper_sine"]'
    )
    campaign = _campaign(tmp_path, "", head)
    assert (campaign.duration_of("paper_sine"), campaign.duration_of("paper_step1")) == (2.0, None)
    durations = {(t.identity["scenario"], t.payload.request.duration) for t in tasks(campaign)}
    assert durations == {("paper_step1", None), ("paper_sine", 2.0)}


def test_the_keys_of_the_vehicle_thrusters_and_dp_have_their_nominal_values():
    scenario = load("dp_station", ["base.dp.kp=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]"])
    vehicle = scenario.base.model
    assert nominal_value(scenario, "vehicle.mass_scale") == 1.0
    assert nominal_value(scenario, "vehicle.center_of_gravity") == list(vehicle.center_of_gravity)
    assert nominal_value(scenario, "thruster.f_max") == [100.0] * 8
    assert targets(scenario, "thruster.f_max")[0] == "thruster.surge_port.f_max"
    assert nominal_value(scenario, "thruster.sway_aft.time_constant") == 0.2
    assert nominal_value(scenario, "base.dp.kp") == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]  # the override
    assert nominal_value(scenario, "base.dp.ki")[0] == 42.7  # the uvic1 preset's
    assert nominal_value(scenario, "base.dp.period") == 0.01  # the controller period
    assert nominal_value(scenario, "base.dp.feedforward") == "none"
    assert targets(load("paper_step1"), "thruster.f_max") is None  # no vehicle


def test_a_dp_key_can_be_swept(tmp_path):
    head = HEAD.replace('"paper_step1"', '"dp_station"')
    campaign = _campaign(
        tmp_path, '[sweep]\n"base.dp.feedforward" = ["none", "arm_reaction"]\n'
        '[perturb]\n"base.dp.integral_limit" = { relative = 0.2 }\n', head,
    )  # fmt: skip
    assert campaign.sweep.points == 2 and campaign.sweep.affects("pid")
    planned = tasks(campaign)
    assert {t.identity["base.dp.feedforward"] for t in planned} == {"none", "arm_reaction"}
    limits = [planned[0].identity[f"base.dp.integral_limit[{i}]"] for i in range(6)]
    assert 0.8 * 45.0 <= limits[3] <= 1.2 * 45.0  # roll's, the uvic1 preset's 45 N m ± 20 %
    preset = [75.0, 75.0, 150.0, 45.0, 67.5, 63.8]
    factors = {round(x / y, 12) for x, y in zip(limits, preset, strict=True)}
    assert len(factors) == 6  # each DOF drawn apart


VARIANT_CLAIM = """
[[claims]]
source = "ff"
scenario = "paper_step1"
metrics = ["vehicle_position_error_rms"]
lower = "{lower}"
than = "{than}"
"""

BAD = [
    ("[variants]\nfixed = []", "key 'variants' = {'fixed': []}: expected two or more variants"),
    ("[variants]", "key 'variants' = {}: expected two or more variants"),
    ('[variants]\n"a b" = []\nc = []', "key 'variants.a b' = []: a variant's name is letters"),
    ('[variants]\npid = []\nc = []', "a variant's name is letters, digits, _ and -, and no "
     "controller's label"),
    ('[variants]\na = "base.kind=dp"\nb = []',
     "key 'variants.a' = 'base.kind=dp': expected a list"),
    ("[variants]\na = ['simulation.seed=3']\nb = []", "cannot be set by a variant: each sample"),
    ("[variants]\na = ['=3']\nb = []", "expected key=value with a dotted key"),
    ("[variants]\na = ['base.kind=\"dp\"']\nb = []",
     "paper_step1.toml: --set base.kind=\"dp\": key 'base.kind' = 'dp': a moving base needs "
     "a vehicle"),
    (VARIANTS + '[perturb]\n"base.kind" = { uniform = [0.0, 1.0] }', "base.kind"),
    (VARIANTS + '[perturb]\n"base.vehicle" = { uniform = [0.0, 1.0] }', "base.vehicle"),
    ('[variants]\na = ["actuator.deadband=2.0"]\nb = ["actuator.deadband=3.0"]\n'
     '[perturb]\n"actuator.neck.deadband" = { relative = 0.1 }',
     "has another nominal value in each variant of scenario 'paper_step1' ([2.0, 3.0])"),
    ('[variants]\na = ["actuator.deadband=2.0"]\nb = []\n'
     '[perturb]\n"actuator.deadband" = { uniform = [1.0, 2.0] }',
     "key 'variants.a' = ['actuator.deadband=2.0']: sets ['actuator.deadband'], which the "
     "campaign also perturbs or sweeps"),
    ('[variants]\na = ["base.dp.feedforward=\\"none\\""]\nb = []\n'
     '[sweep]\n"base.dp.feedforward" = ["none", "arm_reaction"]', "also perturbs or sweeps"),
    ('[perturb]\n"vehicle.mass_scale" = { relative = 0.1 }',
     "changes the vehicle, but the scenario has none (base.vehicle)"),
    (VARIANTS + VARIANT_CLAIM.format(lower="fixed", than="dp"),
     "key 'claims[0].lower' = 'fixed': must be listed after 'dp' in variants"),
    (VARIANTS + VARIANT_CLAIM.format(lower="dp", than="pid"),
     "key 'claims[0].than' = 'pid': not a variant of the campaign"),
    (VARIANTS + VARIANT_CLAIM.format(lower="dp", than="fixed") + 'paper = "table2"',
     "the paper compares controllers, not variants"),
    ('metrics = ["mtae"]', "key 'metrics' = 'mtae': unknown metric (did you mean 'mate'?)"),
    ("metrics = []", "key 'metrics' = []: expected a non-empty list"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m[:40] for _, m in BAD])
def test_a_bad_variant_or_vehicle_key_is_one_line(tmp_path, text, message):
    with pytest.raises(CampaignError) as caught:
        _campaign(tmp_path, text)
    assert message in str(caught.value) and "\n" not in str(caught.value)
    assert str(tmp_path / "variants.toml") in str(caught.value)


@pytest.mark.parametrize(
    ("duration", "message"),
    [
        ("{ paper_sine = 2.0 }", "key 'duration' = ['paper_sine']: not scenarios of the campaign"),
        ("{ paper_step1 = -2.0 }", "key 'duration.paper_step1' = -2.0: expected seconds > 0"),
        ('"long"', "expected a number of seconds > 0, or a table of them by scenario"),
    ],
)
def test_a_bad_duration_is_one_line(tmp_path, duration, message):
    with pytest.raises(CampaignError, match=None) as caught:
        _campaign(tmp_path, "", HEAD.replace("duration = 1.0", f"duration = {duration}"))
    assert message in str(caught.value) and "\n" not in str(caught.value)


TINY = """
name = "tiny_variants"
scenario = "paper_step1"
duration = 1.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = 3
seed = 11
metrics = ["steady_state_error", "vehicle_position_error_rms", "H_vehicle_share"]
[variants]
fixed = ['base.vehicle="uvic1"', 'base.kind="fixed"']
dp = ['base.vehicle="uvic1"', 'base.kind="dp"']
[perturb]
"actuator.deadband" = { relative = 0.2 }
"vehicle.mass_scale" = { relative = 0.01 }
"thruster.time_constant" = { relative = 0.25 }
"sensor.noise" = { uniform = [0.0, 0.02] }
[[claims]]
source = "Table 2"
scenario = "paper_step1"
metrics = ["steady_state_error"]
lower = "asmc_pid_fat@sim"
than = "pid"
"""


def test_a_variant_campaign_end_to_end_on_a_local_cluster(tmp_path):
    file = tmp_path / "tiny_variants.toml"
    file.write_text(TINY)
    result = run_campaign(file, tmp_path / "out", jobs=2, progress=False, resamples=999)
    rows = read_table(result.table)
    assert [(r["variant"], r["sample"], r["controller"], r["status"]) for r in rows] == [
        (v, s, c, "ok") for v in ("fixed", "dp") for s in range(3)
        for c in ("asmc_pid_fat@sim", "pid")
    ]  # fmt: skip
    fixed, dp = rows[:6], rows[6:]
    drawn = [c for c in rows[0] if c.startswith(("actuator.", "vehicle.", "thruster.", "sensor."))]
    drawn.append("simulation.seed")
    for a, b in zip(fixed, dp, strict=True):  # the same plant, current and noise in each
        assert [a[c] for c in drawn] == [b[c] for c in drawn]
    assert all(r["vehicle_position_error_rms"] is None for r in fixed)
    assert all(r["vehicle_position_error_rms"] > 0.0 for r in dp)
    # the fixed variant is the plain fixed-base run of its overrides, to the bit
    task = tasks(load_campaign(file))[0]
    record = simulate_run(task.payload.request)
    assert rows[0]["steady_state_error_neck"] == record.metrics["steady_state_error_deg"][0]
    statistics = json.loads(result.statistics.read_text())
    column = "steady_state_error_wrist"
    (entry,) = [c for c in statistics["interactions"] if c["column"] == column]
    change = [(dp[2 * i][column] - dp[2 * i + 1][column])
              - (fixed[2 * i][column] - fixed[2 * i + 1][column]) for i in range(3)]  # fmt: skip
    assert entry["median_difference"] == pytest.approx(float(np.median(change)), abs=1e-15)
    assert statistics["tests"] == len(statistics["comparisons"]) + len(statistics["interactions"])
    assert [c["variant"] for c in statistics["claims"]] == ["fixed", "dp"]
    (moved,) = statistics["claim_interactions"]
    assert (moved["variant"], moved["reference"], len(moved["results"])) == ("dp", "fixed", 4)
    report = result.report.read_text()
    assert "## How the claims change between variants" in report
    assert "## Interactions between variants" in report
    assert "| paper_step1 | pid [dp] | 3 | 0 | 0 |" in report

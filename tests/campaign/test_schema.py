"""The campaign file: what it accepts, and one-line errors (naming file, key and value) for what
it does not, before anything runs or is written."""

from __future__ import annotations

import pytest

from uvms_dyn.campaign import load_campaign, run_campaign
from uvms_dyn.campaign.plan import campaign_hash
from uvms_dyn.cli import main
from uvms_dyn.errors import CampaignError, ModelError

HEAD = """
scenario = "paper_step1"
duration = 1.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = 2
"""

BAD = [
    ("sampels = 3", "unknown key 'sampels' (did you mean 'samples'?)"),
    ('[perturb]\n"actuator.deadbnd" = { uniform = [1.0, 2.0] }',
     "unknown key 'actuator.deadbnd' (did you mean 'actuator.deadband'?)"),
    ('[perturb]\n"sensor.nois" = { uniform = [0.0, 0.1] }',
     "unknown key 'sensor.nois' (did you mean 'sensor.noise'?)"),
    ('[perturb]\n"sensor.noise" = { uniform = [-0.1, 0.1] }',
     "'sensor.noise' = -0.1: must be >= 0"),
    ('[perturb]\n"sensor.noise" = { uniform = [0.0, 0.1], sharde = true }',
     "did you mean 'perturb.sensor.noise.shared'?"),
    ('[perturb]\n"sensor.noise" = { uniform = [0.0, 0.1], normal = [0.0, 0.1] }',
     "expected exactly one distribution"),
    ('[perturb]\n"sensor.noise" = { uniform = [0.2, 0.1] }', "low must not exceed high"),
    ('[perturb]\n"sensor.noise" = { normal = [0.1, -1.0] }', "standard deviation must be >= 0"),
    ('[perturb]\n"actuator.deadband" = { uniform = [[1.0, 2.0], [3.0, 4.0]] }',
     "expected numbers, or lists of 5 (one per name of ['actuator.neck.deadband'"),
    ('[perturb]\n"actuator.deadband" = { relative = 0.2 }\n'
     '"actuator.neck.deadband" = { uniform = [2.0, 4.0] }',
     "key 'perturb' = ['actuator.neck.deadband']: perturbs these keys twice"),
    ('[perturb]\n"hydro.upper_arm.volume" = { relative = 0.3 }\n'
     '"hydro.volume" = { relative = 0.1 }', "perturbs these keys twice"),
    ('[perturb]\n"hydro.upper_armm.volume" = { relative = 0.3 }',
     "unknown key 'hydro.upper_armm' (did you mean 'hydro.upper_arm'?)"),
    ('[perturb]\n"actuator.deadband" = { uniform = [1.0, 45.0] }',
     "must be below voltage_max"),
    ('[perturb]\n"controllers.options.pid.kp" = { relative = 0.2 }', "no single numeric nominal"),
    ('[perturb]\n"simulation.seed" = { uniform = [1, 9] }', "each sample draws its own seed"),
    ('[sweep]\n"controllers.options.asmc_pid_fat.omgea" = [0.1, 0.2]', "omgea"),
    ('[sweep]\n"hold.gain" = { each = [] }', "'sweep.hold.gain.each' = []: expected a non-empty"),
    ('[sweep]\n"hold.gain" = { eahc = [1.0] }', "did you mean 'sweep.hold.gain.each'?"),
    ('[sweep]\n"hold.gain" = {}', "or a table with each = [...]"),
    ('sweep_points = 4\n[sweep]\n"controllers.options.asmc_pid_fat.m" = '
     '{ lhs = [2.5, 6], integer = true }', "whole numbers (integer = true)"),
    ('[sweep]\n"hold.gain" = { each = [1.0], integer = true }', "only a Latin hypercube takes it"),
    ('[sweep]\n"hold.gain" = { lhs = [0.5, 2.0] }', "key 'sweep_points' is required"),
    ('sweep_points = 4\n[sweep]\n"hold.gain" = [0.5, 2.0]', "only a Latin hypercube"),
    ('[sweep]\n"sensor.noise" = [0.0, 0.1]\n[perturb]\n"sensor.noise" = { uniform = [0.0, 0.1] }',
     "both swept and perturbed"),
    ('oracle_model = "nominall"', "did you mean 'nominal'?"),
] + [(f"[[claims]]\n{text}", message) for text, message in [
    ('source = "T2"\nscenario = "paper_step1"\nmetrics = ["mate"]\nlower = "asmc_pid_fat@sim"\n'
     'than = "pid"\nsauce = 1', "unknown key 'claims[0].sauce' (did you mean 'claims[0].source'?)"),
    ('source = "T2"\nscenario = "paper_sine"\nmetrics = ["mate"]\nlower = "asmc_pid_fat@sim"\n'
     'than = "pid"', "key 'claims[0].scenario' = 'paper_sine': not a scenario of the campaign"),
    ('source = "T2"\nscenario = "paper_step1"\nmetrics = ["mate"]\nlower = "pid"\n'
     'than = "asmc_pid_fat@sim"', "must be listed before 'asmc_pid_fat@sim' in controllers"),
    ('source = "T2"\nscenario = "paper_step1"\nmetrics = ["mate"]\nlower = "asmc_pid_fat"\n'
     'than = "pid"', "(did you mean 'asmc_pid_fat@sim'?)"),
    ('source = "T2"\nscenario = "paper_step1"\nmetrics = ["overshot"]\nlower = '
     '"asmc_pid_fat@sim"\nthan = "pid"', "unknown metric (did you mean 'overshoot'?)"),
    ('source = "T2"\nscenario = "paper_step1"\nmetrics = ["mate"]\nlower = "asmc_pid_fat@sim"\n'
     'than = "pid"\npaper = "table9"', "key 'claims[0].paper' = 'table9': not a table of paper"),
    ('source = "T2"\nscenario = "paper_step1"\nmetrics = ["mate"]\nlower = "asmc_pid_fat@sim"\n'
     'than = "pid"\npaper = "table2"', "has no column for ['mate']"),
    ('source = ""\nscenario = "paper_step1"\nmetrics = ["mate"]\nlower = "asmc_pid_fat@sim"\n'
     'than = "pid"', "key 'claims[0].source' = '': expected a non-empty string"),
]]  # fmt: skip


def _write(tmp_path, text: str, head: str = HEAD):
    path = tmp_path / "bad.toml"
    path.write_text(head + text + "\n")
    return path


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m for _, m in BAD])
def test_a_bad_campaign_is_one_line_naming_the_file_and_writes_nothing(tmp_path, text, message):
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    with pytest.raises(CampaignError) as caught:
        run_campaign(path, out, jobs=1, progress=False)
    text = str(caught.value)
    assert message in text and str(path) in text and "\n" not in text
    assert not out.exists()


@pytest.mark.parametrize(
    ("head", "message"),
    [
        (
            HEAD.replace("samples = 2", "samples = -4"),
            "key 'samples' = -4: expected an integer >= 1",
        ),
        (HEAD.replace("samples = 2", "samples = 2.5"), "key 'samples' = 2.5"),
        (HEAD.replace('"pid"]', '"pdi"]'), "unknown controller 'pdi' (did you mean 'pid'?)"),
        (HEAD.replace('"pid"]', '"pid@sim"]'), "pid@sim"),
        (HEAD.replace('"pid"]', '"pid", "pid"]'), "names a controller twice"),
        (HEAD.replace("paper_step1", "paper_stepp1"), "scenario file not found: paper_stepp1"),
        (HEAD + 'scenarios = ["paper_sine"]\n', "exactly one of 'scenario' or 'scenarios'"),
        (HEAD.replace("duration = 1.0", "duration = -1.0"), "key 'duration' = -1.0"),
        (HEAD + "samples = [", "malformed TOML"),
    ],
)
def test_bad_top_level_values(tmp_path, head, message):
    path = _write(tmp_path, "", head)
    with pytest.raises(CampaignError, match=None) as caught:
        load_campaign(path)
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_the_command_prints_one_line_and_exits_2(tmp_path, capsys):
    path = _write(tmp_path, "sampels = 3")
    assert main(["campaign", str(path), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert error.startswith("uvms campaign: error: ") and error.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_a_campaign_is_read_into_its_parts(tmp_path):
    path = _write(
        tmp_path,
        'seed = 5\n[perturb]\n"actuator.deadband" = { relative = 0.2, shared = true }\n'
        '"water.current.velocity" = { normal = [[0.1, 0.0, 0.0], [0.05, 0.05, 0.0]] }\n'
        '[sweep]\n"controllers.options.asmc_pid_fat.omega" = [0.1, 0.2, 0.5]\n',
    )
    campaign = load_campaign(path)
    assert campaign.name == "bad" and campaign.samples == 2 and campaign.seed == 5
    assert [c.label for c in campaign.controllers] == ["asmc_pid_fat@sim", "pid"]
    assert campaign.scenario_names == ("paper_step1",)
    deadband, current = campaign.perturbations
    assert (deadband.distribution, deadband.first, deadband.nominals) == (
        "relative", 0.2, ([3.0] * 5,)
    )  # fmt: skip
    assert deadband.targets == tuple(
        f"actuator.{j}.deadband" for j in ("neck", "shoulder", "elbow", "wrist", "claw")
    )
    assert current.first == [0.1, 0.0, 0.0] and current.shape(0) == (3,)
    assert current.targets is None
    assert campaign.sweep.kind == "grid" and campaign.sweep.points == 3
    assert campaign.sweep.affects("asmc_pid_fat") and not campaign.sweep.affects("pid")


def test_the_hash_covers_results_not_the_sample_count(tmp_path):
    base = tmp_path / "a.toml"
    base.write_text(HEAD)
    more = tmp_path / "b.toml"
    more.write_text(HEAD.replace("samples = 2", "samples = 9"))
    reseeded = tmp_path / "c.toml"
    reseeded.write_text(HEAD + "seed = 2\n")
    first = campaign_hash(load_campaign(base))
    assert campaign_hash(load_campaign(more)) == first
    assert campaign_hash(load_campaign(reseeded)) != first


def test_arm_names_a_shipped_arm_or_a_file(tmp_path):
    path = _write(tmp_path, "")
    campaign = load_campaign(path, arm="uvms_arm")
    assert campaign.arm.name == "uvms_arm.urdf"
    assert any(o.startswith("arm.urdf=") for o in campaign.base_overrides[0])
    with pytest.raises(ModelError, match="--arm no_such_arm: neither a URDF file nor a shipped"):
        load_campaign(path, arm="no_such_arm")


def test_a_shipped_name_is_found_beside_a_folder_of_that_name(tmp_path, monkeypatch):
    """``uvms campaign demo --out demo`` twice: the output folder must not hide the campaign."""
    (tmp_path / "demo").mkdir()
    monkeypatch.chdir(tmp_path)
    assert load_campaign("demo").name == "demo"

"""`uvms reproduce` as a function: records at their final place, the bound-validation section."""

from __future__ import annotations

from uvms_dyn.experiment.record import load_run
from uvms_dyn.reproduce.experiments import Method, RunOutcome
from uvms_dyn.reproduce.report import bounds_section, reproduce


def test_reproduce_returns_records_at_their_final_place(tmp_path):
    out = tmp_path / "report"
    _, outcomes = reproduce(out, quick=True, methods=(Method("pid"),), log=lambda _: None, jobs=1)
    assert len(outcomes) == 3
    for (scenario, label), outcome in outcomes.items():
        assert outcome.record.path == out / scenario / label
        assert load_run(outcome.record.path).controller == "pid"


def test_bounds_section_lists_every_run(fat_run, tmp_path):
    outcomes = {
        ("paper_sine", "asmc_pid_fat-sim"): RunOutcome(
            "paper_sine", Method("asmc_pid_fat", "sim"), fat_run, None
        ),
        ("x", "y"): RunOutcome("x", Method("pid"), None, None),
    }
    text = bounds_section(outcomes, tmp_path)
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) == 1 and "`asmc_pid_fat-sim`" in rows[0]
    assert (tmp_path / "bounds" / "paper_sine" / "asmc_pid_fat-sim" / "bounds.json").is_file()

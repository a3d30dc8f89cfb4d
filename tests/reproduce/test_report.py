"""`uvms reproduce` as a function: records at their final place, the bound-validation rows."""

from __future__ import annotations

from uvms_dyn.analysis.figures import BOUNDS_FIGURES
from uvms_dyn.experiment.record import load_run
from uvms_dyn.reproduce.experiments import Method, RunOutcome
from uvms_dyn.reproduce.pipeline import analysed_row
from uvms_dyn.reproduce.report import reproduce


def test_reproduce_returns_records_at_their_final_place(tmp_path):
    out = tmp_path / "report"
    _, outcomes = reproduce(out, quick=True, methods=(Method("pid"),), log=lambda _: None, jobs=1)
    assert len(outcomes) == 3
    for (scenario, label), outcome in outcomes.items():
        assert outcome.record.path == out / scenario / label
        assert load_run(outcome.record.path).controller == "pid"


def test_analysed_row_of_a_run_and_of_a_run_without_record(fat_run, tmp_path):
    outcome = RunOutcome("paper_sine", Method("asmc_pid_fat", "sim"), fat_run, None)
    row, share = analysed_row(outcome, tmp_path)
    assert row.startswith("| `paper_sine` | `asmc_pid_fat-sim` |")
    assert share is None  # a fixed base has no vehicle group to share
    assert (tmp_path / "bounds" / "paper_sine" / "asmc_pid_fat-sim" / "bounds.json").is_file()
    assert analysed_row(RunOutcome("x", Method("pid"), None, None), tmp_path) == (None, None)


def test_the_bound_figures_come_only_when_asked_for(fat_run, tmp_path):
    outcome = RunOutcome("paper_sine", Method("asmc_pid_fat", "sim"), fat_run, None)
    folder = tmp_path / "bounds" / "paper_sine" / "asmc_pid_fat-sim"
    analysed_row(outcome, tmp_path)
    assert sorted(p.name for p in folder.iterdir()) == ["bounds.json"]
    analysed_row(outcome, tmp_path, bound_figures=True)
    assert sorted(p.name for p in folder.iterdir()) == sorted(["bounds.json", *BOUNDS_FIGURES])

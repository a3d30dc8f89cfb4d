"""The command line under bad arguments and Ctrl-C: one line on stderr, exit status 2 or 130."""

from __future__ import annotations

import signal
import tomllib

import pytest

from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.cli import bounds, main
from uvms_dyn.errors import InputError, SimulationInterrupted
from uvms_dyn.experiment.record import load_run
from uvms_dyn.experiment.tomlio import toml_text


def one_line_error(capsys, command):
    err = capsys.readouterr().err
    prefix = "uvms: " if command is None else f"uvms {command}: "  # None: the top parser's
    assert err.count("\n") == 1 and err.startswith(prefix), err
    return err


def test_ctrl_c_at_start_up_is_one_line_and_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("uvms_dyn.experiment.scenario.load_scenario", interrupted)
    assert main(["run", "paper_step1", "--duration", "0.5"]) == 130
    assert one_line_error(capsys, "run") == "uvms run: interrupted (Ctrl-C)\n"


def test_ctrl_c_while_the_figure_is_written_keeps_the_finished_run(monkeypatch, tmp_path, capsys):
    def interrupted(record, folder):
        raise KeyboardInterrupt

    monkeypatch.setattr("uvms_dyn.analysis.figures.run_figure", interrupted)
    status = main(["run", "paper_step1", "-c", "pid", "--duration", "0.5", "--out",
                   str(tmp_path), "--figure"])  # fmt: skip
    assert status == 130
    assert capsys.readouterr().err == "uvms run: interrupted (Ctrl-C)\n"
    assert load_run(tmp_path / "pid").samples == 51


def test_the_cli_restores_the_default_sigint_handler(monkeypatch):
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # a parent that ignores Ctrl-C
    try:
        assert main(["model", "--json"]) == 0
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)


def test_an_existing_out_is_refused_before_the_simulation(monkeypatch, tmp_path, capsys):
    def never(*args, **kwargs):
        raise AssertionError("simulated although --out exists")

    monkeypatch.setattr("uvms_dyn.experiment.loop.simulate", never)
    (tmp_path / "pid").mkdir()
    assert main(["run", "paper_step1", "-c", "pid", "--out", str(tmp_path)]) == 2
    assert "already exists; choose another --out or pass --force" in one_line_error(capsys, "run")
    bounds_out = tmp_path / "bounds"
    bounds_out.mkdir()
    assert main(["bounds", "paper_sine", "-c", "pid", "--out", str(bounds_out)]) == 2
    assert "already exists" in one_line_error(capsys, "bounds")


@pytest.mark.parametrize(
    ("arguments", "fragment"),
    [
        (["run", "paper_step1", "--set", "simulation.plant_step=1e-9"],
         "plant steps per controller sample"),
        (["run", "paper_step1", "--set", "actuator.dead_time=1e6"], "dead time of 400000000"),
        (["run", "paper_step1", "--duration", "1e9"], "memory available"),
        (["view", "paper_step1", "--duration", "1e9"], "memory available"),
        (["bounds", "paper_sine", "--duration", "1e9"], "memory available"),
        (["reproduce", "--set-nothing"], "unrecognized arguments"),
        (["run", "paper_step1", "--duration", "abc"], "invalid float value: 'abc'"),
        (["run", "paper_step1", "--record-every", "0"], "--record-every 0"),
        (["run", "sine_current", "--set", "water.current.sample_time=5e-324"],
         "too many to count"),
    ],
)  # fmt: skip
def test_bad_runs_and_arguments_are_one_line_errors(arguments, fragment, capsys):
    try:
        status = main(arguments)
    except SystemExit as exit:  # argparse's own errors
        status = exit.code
    assert status == 2
    command = None if fragment == "unrecognized arguments" else arguments[0]
    assert fragment in one_line_error(capsys, command)


def test_the_bound_sweep_is_bounded_and_an_empty_frequency_list_refused():
    with pytest.raises(InputError, match="each from 0 to 30"):
        bounds.parse_orders("1..100000")
    assert bounds.parse_orders("2..5") == [2, 3, 4, 5]
    with pytest.raises(InputError, match="--omegas ''"):
        bounds.parse_omegas("")
    with pytest.raises(InputError, match="at most 16"):
        bounds.parse_omegas(",".join(["0.1"] * 17))


def test_the_default_bounds_folder_stays_in_the_working_directory(tmp_path, monkeypatch, capsys):
    data = tomllib.loads((SCENARIO_DIR / "paper_sine.toml").read_text())
    data["name"] = "x/../../escaped"
    inner = tmp_path / "a" / "b"
    inner.mkdir(parents=True)
    (inner / "escape.toml").write_text(toml_text(data))
    monkeypatch.chdir(inner)
    assert main(["bounds", "escape.toml", "-c", "asmc_pid_fat", "--duration", "2"]) == 0
    assert [p.name for p in inner.iterdir() if p.is_dir()] == [
        "bounds_x_.._.._escaped_asmc_pid_fat"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]


def test_bounds_refuses_a_decimated_record(tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["run", "paper_sine", "-c", "asmc_pid_fat", "--duration", "2", "--out",
                 str(out), "--record-every", "4"]) == 0  # fmt: skip
    assert main(["bounds", str(out / "asmc_pid_fat")]) == 2
    assert "stores every 4th sample only" in capsys.readouterr().err


def test_a_run_interrupted_inside_another_command_is_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise SimulationInterrupted("paper_sine / pid: stopped by Ctrl-C at t = 0.000 s")

    monkeypatch.setattr("uvms_dyn.experiment.loop.simulate", interrupted)
    assert main(["bounds", "paper_sine", "-c", "pid", "--duration", "2"]) == 130
    err = one_line_error(capsys, "bounds")
    assert err.startswith("uvms bounds: interrupted (Ctrl-C): paper_sine / pid: stopped")

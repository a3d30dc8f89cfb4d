"""`uvms bounds`: its argument parsing, on a simulated scenario and on a saved run directory."""

from __future__ import annotations

import json

import pytest

from uvms_dyn.cli import main
from uvms_dyn.cli.bounds import parse_omegas, parse_orders
from uvms_dyn.errors import InputError
from uvms_dyn.experiment.record import write_run


@pytest.mark.parametrize(
    ("text", "expected"), [("1..4", [1, 2, 3, 4]), ("2,4,6", [2, 4, 6]), ("0", [0])]
)
def test_parse_orders(text, expected):
    assert parse_orders(text) == expected


@pytest.mark.parametrize("text", ["a..3", "-1..2", "3..1", "1.5"])
def test_parse_orders_rejects(text):
    with pytest.raises(InputError, match="--orders"):
        parse_orders(text)


def test_parse_omegas():
    assert parse_omegas("0.1,0.2") == [0.1, 0.2]


@pytest.mark.parametrize("text", ["0.1,x", "0", "-0.2", "inf"])
def test_parse_omegas_rejects(text):
    with pytest.raises(InputError, match="--omegas"):
        parse_omegas(text)


def test_cli_bounds_on_a_scenario_and_on_a_run_directory(tmp_path, capsys, fat_run):
    out = tmp_path / "sim"
    code = main(
        ["bounds", "paper_step1", "-c", "fat_zirkohi", "--duration", "1.5", "--orders", "1..3",
         "--omegas", "0.2,0.5", "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    data = json.loads((out / "bounds.json").read_text())
    assert data["controller"] == "fat_zirkohi"
    assert data["best_fit_time_basis"]["orders"] == [1, 2, 3]
    assert data["online"]["mean_rho"] == [1.0] * 4  # R-A's fixed bound ρ0 = 1
    assert (out / "run" / "trajectory.npz").is_file()
    assert "bounds written to" in capsys.readouterr().out

    run_dir = write_run(fat_run, tmp_path / "run").path
    code = main(["bounds", str(run_dir), "--orders", "2", "--out", str(tmp_path / "b2")])
    assert code == 0 and not (tmp_path / "b2" / "run").exists()
    code = main(["bounds", str(run_dir), "-c", "pid", "--out", str(tmp_path / "b3")])
    assert code == 2
    assert "is a run of 'asmc_pid_fat', not of -c 'pid'" in capsys.readouterr().err
    code = main(["bounds", str(run_dir), "--orders", "x", "--out", str(tmp_path / "b4")])
    assert code == 2 and "--orders 'x'" in capsys.readouterr().err

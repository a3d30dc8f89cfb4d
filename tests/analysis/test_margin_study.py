"""The margin study's cases, its check by runs and its verdicts (the study itself: benchmarks/)."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn import assets
from uvms_dyn.analysis import margin_study as study
from uvms_dyn.experiment.build import build_plant

pytest.importorskip("control")


def test_the_grid_scales_every_valve_and_sets_every_dead_time():
    cases = study.grid_cases((1.0, 0.5), (0.0, 0.2))
    assert [c.label for c in cases] == [
        "K_v × 1, T_d = 0 s", "K_v × 1, T_d = 0.2 s", "K_v × 0.5, T_d = 0 s",
        "K_v × 0.5, T_d = 0.2 s",
    ]  # fmt: skip
    shipped = build_plant(study.Case("shipped").scenario()).actuators.params
    params = build_plant(cases[3].scenario()).actuators.params
    for base, scaled in zip(shipped, params, strict=True):
        assert scaled.no_load_speed == pytest.approx(0.5 * base.no_load_speed, rel=1e-12)
        assert scaled.dead_time == 0.2
        assert scaled.pressure_gain == base.pressure_gain


def test_a_case_names_the_command_that_runs_it():
    pool = study.Case("pool", ("actuator.dead_time=0.1",), arm="pool")
    assert pool.command() == (
        "uvms run paper_sine -c asmc_pid_fat@paper --duration 40 --arm pool "
        "--set actuator.dead_time=0.1"
    )
    scenario = pool.scenario(2.0)
    overlay = assets.arm_overlay(assets.arm_path("pool"))
    assert scenario.simulation.control_period == overlay["simulation.control_period"]
    assert scenario.simulation.duration == 2.0


def test_the_check_runs_the_law_with_and_without_adaptation():
    run = study.check(study.Case("shipped", preset="sim"), duration=1.0)
    assert run.status == "completed"
    assert run.voltage_sd.shape == run.voltage_sd_off.shape == (4,)
    assert np.all(run.voltage_sd_off > 0.0)
    assert not np.allclose(run.voltage_sd, run.voltage_sd_off)  # the adaptation acts


def fake(verdict: str, ratio: float, status: str = "completed"):
    prediction = study.CasePrediction((), np.zeros(4), np.zeros(4), verdict, 1.0, True)
    run = study.CaseRun(np.full(4, ratio), np.ones(4), np.zeros(4), np.zeros(4), status)
    return prediction, run


def test_a_positive_margin_agrees_with_a_smooth_run_and_a_negative_one_with_chatter():
    assert study.agrees(*fake("positive", 1.2))
    assert not study.agrees(*fake("positive", 1.4))
    assert study.agrees(*fake("negative", 1.4))
    assert not study.agrees(*fake("negative", 1.0))
    assert study.agrees(
        *fake("negative", 1.0, "diverged: saturated")
    )  # a stopped run is no smooth run
    assert study.agrees(*fake("saturated", 1.0)) is None

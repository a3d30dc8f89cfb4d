"""Bound validation (analysis.bounds): statistics with known answers, a run end to end, files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from uvms_dyn.analysis import bounds, fits
from uvms_dyn.analysis.figures import BOUNDS_FIGURES
from uvms_dyn.analysis.output import write_bounds
from uvms_dyn.analysis.summary import summary_text
from uvms_dyn.analysis.uncertainty import GROUPS, TERM_NAMES
from uvms_dyn.errors import InputError, RunRecordError
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration


def test_bound_statistics_known_answer():
    t = np.arange(0.0, 10.0, 0.5)  # 20 samples; the window (5, 9.5) holds the last 10
    H_true = np.zeros((20, 2))
    H_hat = np.zeros((20, 2))
    rho = np.ones((20, 2))
    # Joint 0: errors 0.5, 1.0 (on the bound: counts), 2.0, 4.0 repeated; joint 1: ε = −3 always.
    H_true[10:, 0] = [0.5, 1.0, 2.0, 4.0, 0.5, 1.0, 2.0, 4.0, 0.5, 1.0]
    H_hat[:, 1] = 3.0
    H_true[:10, 0] = 100.0  # a transient that must not count
    rho[10:, 1] = np.linspace(1.0, 5.5, 10)  # ρ̂ = 1, 1.5, …, 5.5: >= 3 on the last 6
    stats = bounds.bound_statistics(t, H_true, H_hat, rho, (5.0, 9.5))
    assert stats.samples == 10 and stats.window == (5.0, 9.5)
    np.testing.assert_allclose(stats.fraction_bounded, [0.6, 0.6])
    np.testing.assert_allclose(stats.mean_abs_error, [1.65, 3.0])
    np.testing.assert_allclose(stats.peak_abs_error, [4.0, 3.0])
    np.testing.assert_allclose(stats.rms_error, [np.sqrt(43.75 / 10), 3.0])
    np.testing.assert_allclose(stats.rms_H, [np.sqrt(43.75 / 10), 0.0])
    np.testing.assert_allclose(stats.mean_rho, [1.0, 3.25])
    np.testing.assert_allclose(stats.peak_rho, [1.0, 5.5])
    assert json.loads(json.dumps(stats.as_dict()))["fraction_bounded"] == [0.6, 0.6]


T11 = np.linspace(0.0, 1.0, 11)
ONES = np.ones((11, 2))


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ((T11, ONES, np.ones(11), ONES), r"H_hat: expected shape \(11, n\)"),
        ((T11, ONES, ONES, np.full((11, 2), np.nan)), "rho_hat: NaN or inf in the window"),
        ((T11, ONES, ONES, np.ones((11, 3))), "shapes differ"),
        ((T11, ONES, ONES, ONES, (0.5, 2.0)), "outside the record"),
    ],
)
def test_bound_statistics_bad_input(arguments, message):
    with pytest.raises(InputError, match=message):
        bounds.bound_statistics(*arguments)


def test_analysis_of_a_fat_run(fat_run):
    analysis = bounds.analyse(fat_run, transient=1.0, orders=[1, 2, 4], omegas=[0.1, 1.0])
    assert analysis.window == (1.0, pytest.approx(4.0))
    assert analysis.basis == (4, 0.2)  # the sim preset's m and ω, added to the sweep
    np.testing.assert_allclose(analysis.time_sweep.omegas, [0.1, 1.0, 0.2])
    mask = fat_run.t >= 1.0
    error = np.abs(fat_run.H_true - fat_run.H_hat)[mask]
    np.testing.assert_allclose(
        analysis.online.fraction_bounded, np.mean(error <= fat_run.rho_hat[mask], axis=0)
    )
    floor = fits.fit_time_basis(fat_run.t, fat_run.H_true, 4, 0.2, (1.0, fat_run.t[-1]))
    np.testing.assert_allclose(analysis.floor.rms, floor.rms, rtol=1e-12)
    np.testing.assert_allclose(analysis.time_sweep.rms[2, 2], floor.rms, rtol=1e-12)
    np.testing.assert_allclose(
        analysis.rms_H_true(), np.sqrt(np.mean(fat_run.H_true[mask] ** 2, axis=0)), rtol=1e-12
    )
    for sweep in analysis.state_sweeps.values():
        assert sweep.rms.shape == (1, 3, 4)
    assert set(analysis.dominant_terms()) <= set(TERM_NAMES)
    assert set(analysis.dominant_groups()) <= set(GROUPS)
    summary = json.loads(json.dumps(analysis.summary(), allow_nan=False))
    assert summary["controller_basis"] == {"m": 4, "omega": 0.2}
    assert summary["decomposition"]["held_joints"] == ["claw"]
    assert max(summary["decomposition"]["closure_error"]) < 1e-9
    assert len(summary["best_fit_time_basis"]["rms"]) == 3
    text = summary_text(analysis)
    assert "fraction |eps| <= rho_hat" in text and "best-fit floor RMS (m=4, w=0.2)" in text


def test_analysis_of_a_controller_without_estimates():
    record = simulate(with_duration(load_scenario("paper_step1"), 1.0), "pid", progress=False)
    analysis = bounds.analyse(record, orders=[2])
    assert analysis.online is None and analysis.floor is None and analysis.basis is None
    assert analysis.transient == pytest.approx(0.25)  # a quarter of the run (window starts at 0)
    summary = analysis.summary()
    assert summary["online"] is None and summary["best_fit_floor"] is None


def test_transient_outside_the_run_is_rejected(fat_run):
    with pytest.raises(InputError, match=r"transient: 5.0 s is not within the run \[0, 4\) s"):
        bounds.analyse(fat_run, transient=5.0, orders=[1])


def test_write_bounds_writes_files_and_refuses_to_overwrite(fat_run, tmp_path):
    analysis = bounds.analyse(fat_run, orders=[1, 2], omegas=[0.2])
    out = write_bounds(analysis, tmp_path / "b", record=fat_run)
    assert sorted(p.name for p in out.iterdir()) == sorted(["bounds.json", "run", *BOUNDS_FIGURES])
    assert json.loads((out / "bounds.json").read_text())["scenario"] == "paper_sine"
    with pytest.raises(RunRecordError, match="already exists"):
        write_bounds(analysis, out)
    write_bounds(analysis, out, force=True)
    assert not (out / "run").exists()

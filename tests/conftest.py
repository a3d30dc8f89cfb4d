"""Fixtures shared across the wings' tests."""

from __future__ import annotations

import pytest

from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration


@pytest.fixture(scope="session")
def fat_run():
    """4 s of the eq. 32 sinusoid under asmc_pid_fat with the sim preset (it reports Ĥ and ρ̂)."""
    scenario = with_duration(load_scenario("paper_sine"), 4.0)
    return simulate(scenario, "asmc_pid_fat", preset="sim", progress=False)

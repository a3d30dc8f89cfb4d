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


@pytest.fixture
def fresh_registry(monkeypatch):
    """The test's controller registrations, imported modules and sys.path entries are undone.

    ``uvms_control``'s registry is process-wide: a test that imports a user's controller
    module (which calls ``uvms_control.register``) would leave the controller behind for
    every later test.
    """
    import sys
    import tempfile

    from uvms_control import registry

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(sys, "path", list(sys.path))
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        where = str(getattr(sys.modules[name], "__file__", None) or "")
        if name.split(".")[0] == "examples" or where.startswith(tempfile.gettempdir()):
            del sys.modules[name]

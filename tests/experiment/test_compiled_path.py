"""The compiled path (laws in chunks inside the kernel) gives the Python path's record.

The Python path calls the controller once per sample between the kernel's two phases (the
path every user's controller takes); the compiled path runs the built-in laws inside the
kernel. Both must give the same metrics to 1e-9·max(|ref|, 1) on every shipped scenario
with every built-in controller at its ``sim`` or default preset; the chattering ``paper``
presets are chaotic, and so are the switching laws (the sign terms of ``fat_zirkohi`` and
``smc``) on a reference that holds the joints still (the station-keeping scenarios: the
errors sit where the signs switch), so for them the first 5 s of the record are compared.
"""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.assets import SCENARIO_DIR
from uvms_dyn.errors import SimulationDiverged
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration

SHIPPED = sorted(path.stem for path in SCENARIO_DIR.glob("*.toml"))
SMOOTH = [("asmc_pid_fat", "sim"), ("fat_zirkohi", "sim"), ("pid", None), ("smc", None)]
DURATION = 30.0
"""Simulated seconds per comparison (every shipped scenario is run this long)."""


def both_paths(scenario, controller, preset):
    """(compiled record, Python record); a diverging run gives its partial record."""
    records = []
    for compiled in (True, False):
        try:
            records.append(
                simulate(scenario, controller, preset=preset, compiled=compiled, progress=False)
            )
        except SimulationDiverged as exc:
            records.append(exc.record)
    return records


def flat(metrics, prefix=""):
    """Every number of a metrics mapping, by its dotted key and joint index."""
    out = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out |= flat(value, f"{name}.")
        elif isinstance(value, list):
            out |= {f"{name}[{i}]": v for i, v in enumerate(value) if isinstance(v, float | int)}
        elif isinstance(value, float | int) and not isinstance(value, bool):
            out[name] = value
    return out


SWITCHING = ("fat_zirkohi", "smc")
"""The laws with sign terms: chaotic where the errors stay at zero."""


def holds_still(scenario) -> bool:
    """Whether the reference holds the joints at their start (a step to where they are)."""
    reference = scenario.reference
    return scenario.kind == "step" and np.array_equal(reference.initial, reference.target)


@pytest.mark.parametrize(("controller", "preset"), SMOOTH, ids=[c for c, _ in SMOOTH])
@pytest.mark.parametrize("name", SHIPPED)
def test_compiled_metrics_equal_the_python_path(name, controller, preset):
    scenario = load_scenario(name)
    if controller in SWITCHING and holds_still(scenario):
        fast, reference = both_paths(with_duration(scenario, 5.0), controller, preset)
        np.testing.assert_allclose(fast.q, reference.q, rtol=1e-9, atol=1e-9)
        return
    scenario = with_duration(scenario, min(DURATION, scenario.simulation.duration))
    fast, reference = both_paths(scenario, controller, preset)
    assert fast.status == reference.status
    got, want = flat(fast.metrics), flat(reference.metrics)
    assert got.keys() == want.keys() and want
    for key, value in want.items():
        if np.isnan(value):  # undefined in both (e.g. no crossing in a short window)
            assert np.isnan(got[key]), key
            continue
        assert abs(got[key] - value) <= 1e-9 * max(abs(value), 1.0), (key, got[key], value)
    np.testing.assert_allclose(fast.U, reference.U, rtol=0, atol=1e-9)


@pytest.mark.parametrize("controller", ["asmc_pid_fat", "fat_zirkohi"])
@pytest.mark.parametrize("name", ["paper_step1", "paper_sine"])
def test_the_chattering_paper_presets_agree_over_their_first_seconds(name, controller):
    scenario = with_duration(load_scenario(name), 5.0)
    fast, reference = both_paths(scenario, controller, "paper")
    for field in ("q", "eta", "U", "H_hat", "rho_hat", "s"):
        np.testing.assert_allclose(
            getattr(fast, field), getattr(reference, field), rtol=1e-9, atol=1e-9, err_msg=field
        )


def test_a_controller_without_a_compiled_law_takes_the_python_path(fresh_registry):
    """A user's controller (examples/fourier_fat.py) runs, and both flags give one record.

    (computed_torque runs compiled too: tests/experiment/test_oracle.py checks it per sample.)
    """
    scenario = with_duration(load_scenario("paper_step1"), 2.0)
    fast, reference = both_paths(scenario, "examples.fourier_fat:fourier_fat", None)
    np.testing.assert_array_equal(fast.U, reference.U)

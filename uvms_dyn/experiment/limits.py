"""Resource bounds of a run, estimated from its scenario before any work starts.

A scenario can ask for more than a machine has: a run of 10⁹ s holds 10¹¹ samples, a plant
step of 1 ns takes 10⁷ plant steps per controller sample, a dead time of 10⁶ s needs a FIFO
of 4·10⁸ commands. :func:`estimate` computes what a run of a scenario takes, and
:func:`check_limits` refuses one beyond the documented limits with a
:class:`~uvms_dyn.errors.ScenarioError` giving the estimate and the limit:

* the memory the run holds (the record's arrays, the full-rate metric signals of a
  decimated record, the dead-time FIFO, a Gauss-Markov current's samples, a recorded
  table's reference at every sample): at most
  :data:`MEMORY_FRACTION` of the memory available when the check runs;
* at most :data:`MAX_SUBSTEPS` plant steps per controller sample;
* a dead-time FIFO of at most :data:`MAX_FIFO_STEPS` plant steps.

``uvms run``, ``view``, ``bounds``, ``reproduce`` and ``campaign`` check every run this way
before they start; ``--allow-large`` lifts the limits (the machine's memory still holds: an
allocation that fails is a :class:`~uvms_dyn.errors.ScenarioError` too).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import psutil

from uvms_dyn.errors import ScenarioError
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.recorder import metric_fields
from uvms_dyn.experiment.run_arrays import RUN_ARRAYS, RunSizes, numbers_per_sample
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.experiment.table_reference import TableReference
from uvms_dyn.plant.water import GaussMarkovCurrent

MAX_SUBSTEPS = 100_000
"""Most plant steps per controller sample (control_period / plant_step)."""
MAX_FIFO_STEPS = 1_000_000
"""Longest dead-time FIFO [plant steps] (dead time / plant_step)."""
MEMORY_FRACTION = 0.5
"""Largest share of the available memory one run may hold."""
BYTES = 8
"""Bytes of one stored number (float64)."""
_GAUSS_MARKOV_NUMBERS = 6
"""Numbers a Gauss-Markov current keeps per sample (its three states, its velocity)."""
_TABLE_NUMBERS = 3
"""Numbers a table reference keeps per controller sample and joint (η_d, η̇_d, η̈_d)."""


class Estimate(NamedTuple):
    """What one run of a scenario takes.

    Attributes:
        samples: Controller samples N of the run (both ends included).
        substeps: Plant steps per controller sample.
        fifo_steps: Length of the dead-time FIFO [plant steps].
        record_bytes: The stored record's arrays (every ``record_every``-th sample).
        metric_bytes: The full-rate signals the paper metrics need when the record is
            decimated (0 when it is not: the record holds them).
        other_bytes: The FIFO and a Gauss-Markov current's samples.
        reference_bytes: A table reference's (η_d, η̇_d, η̈_d) at every controller sample
            (0 for a step or a sine, evaluated as the run goes).
    """

    samples: int
    substeps: int
    fifo_steps: int
    record_bytes: int
    metric_bytes: int
    other_bytes: int
    reference_bytes: int

    @property
    def memory(self) -> int:
        """Bytes the run holds in all."""
        return self.record_bytes + self.metric_bytes + self.other_bytes + self.reference_bytes


def record_row_numbers(sizes: RunSizes) -> int:
    """Numbers per sample of a record of a run of these sizes (``sizes.samples`` unused).

    Its per-sample arrays (:data:`~uvms_dyn.experiment.run_arrays.RUN_ARRAYS`): on a fixed
    base ``t``, four (nv,) rows (q, q̇, q̈, q_des) and fourteen (n,) rows (η ... s, H_true),
    1 + 4 nv + 14 n; a floating base adds the vehicle's 19, a vehicle in DP 13 + nt.
    """
    return numbers_per_sample(RUN_ARRAYS, sizes)


def metric_row_numbers(sizes: RunSizes) -> int:
    """Numbers per sample of the paper metrics' signals, kept at the full rate when decimated.

    :func:`~uvms_dyn.experiment.recorder.metric_fields`: t, η, η_measured, η_d, U, Ĥ, η̈,
    1 + 6n; a floating base adds q and the vehicle's pose (nv + 7), a vehicle in DP the
    thrusts and the set-point (nt + 7).
    """
    return numbers_per_sample(metric_fields(sizes.floating, sizes.thrusters), sizes)


def estimate(scenario: Scenario, record_every: int = 1) -> Estimate:
    """What a run of ``scenario`` takes, storing every ``record_every``-th sample.

    Raises:
        ScenarioError: the plant rejects the scenario (see ``build_plant``).
    """
    simulation = scenario.simulation
    samples = round(simulation.duration / simulation.control_period) + 1
    stored = -(-samples // record_every)
    plant = build_plant(scenario)
    sizes = RunSizes(
        samples, scenario.arm.model.nv, scenario.n, plant.plant.floating, int(plant.sizes[3])
    )
    fifo = math.floor(float(plant.actuators.delays.max(initial=0.0))) + 2
    current = plant.plant.water.current
    gauss_markov = 0
    if isinstance(current, GaussMarkovCurrent):
        steps = math.floor(simulation.duration / current.sample_time) + 2
        gauss_markov = steps * _GAUSS_MARKOV_NUMBERS
    return Estimate(
        samples=samples,
        substeps=simulation.substeps,
        fifo_steps=fifo,
        record_bytes=stored * record_row_numbers(sizes) * BYTES,
        metric_bytes=0 if record_every == 1 else samples * metric_row_numbers(sizes) * BYTES,
        other_bytes=(fifo * sizes.nv + gauss_markov) * BYTES,
        reference_bytes=samples * _TABLE_NUMBERS * sizes.n * BYTES
        if isinstance(scenario.reference, TableReference)
        else 0,
    )


def available_memory() -> int:
    """Bytes of memory available to a new allocation now (``psutil``)."""
    return int(psutil.virtual_memory().available)


def check_limits(scenario: Scenario, allow_large: bool = False, record_every: int = 1) -> Estimate:
    """The run's estimate, refused beyond the limits unless ``allow_large``.

    Raises:
        ScenarioError: a limit is exceeded (the message names the file and the keys, gives
            the estimate and the limit, and how to lift it).
    """
    found = estimate(scenario, record_every)
    if allow_large:
        return found
    simulation = scenario.simulation
    where = f"{scenario.path or '<scenario>'}"
    lift = "; pass --allow-large to run it anyway"
    if found.substeps > MAX_SUBSTEPS:
        raise ScenarioError(
            f"{where}: key 'simulation.plant_step' = {simulation.plant_step!r}: "
            f"{found.substeps} plant steps per controller sample (simulation.control_period = "
            f"{simulation.control_period:g} s), more than the limit of {MAX_SUBSTEPS}{lift}"
        )
    if found.fifo_steps > MAX_FIFO_STEPS:
        raise ScenarioError(
            f"{where}: key 'actuator.dead_time': a dead time of {found.fifo_steps - 2} plant "
            f"steps of {simulation.plant_step:g} s (the largest of the joints'), longer than "
            f"the limit of {MAX_FIFO_STEPS} steps{lift}"
        )
    available = available_memory()
    if found.memory > MEMORY_FRACTION * available:
        parts = f"record {size_text(found.record_bytes)} of {found.samples} samples"
        if found.metric_bytes:
            parts += f", full-rate metric signals {size_text(found.metric_bytes)}"
        if found.other_bytes > 0.01 * found.memory:
            parts += f", FIFO and current {size_text(found.other_bytes)}"
        if found.reference_bytes > 0.01 * found.memory:
            parts += f", reference table {size_text(found.reference_bytes)}"
        key, value = "simulation.duration", simulation.duration
        if found.other_bytes > found.record_bytes:  # a Gauss-Markov current sampled finely
            key = "water.current.sample_time"
            value = scenario.water.current.params.get("sample_time")
        raise ScenarioError(
            f"{where}: key {key!r} = {value!r}: the run would hold "
            f"{size_text(found.memory)} ({parts}), more than {MEMORY_FRACTION:.0%} of the "
            f"{size_text(available)} of memory available; shorten it, store every K-th sample "
            f"with --record-every K (uvms run){lift}"
        )
    return found


def size_text(count: int) -> str:
    """A byte count as text: ``1.5 GiB``."""
    units = ("B", "KiB", "MiB", "GiB", "TiB", "PiB")
    power = min(int(math.log(max(count, 1), 1024)), len(units) - 1)
    return f"{count / 1024**power:.3g} {units[power]}"

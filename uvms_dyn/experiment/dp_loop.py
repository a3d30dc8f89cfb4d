"""The DP of a run, built from its scenario: the vehicle controller, the allocation, the sensors.

:func:`dp_loop` packs a scenario's ``[base.dp]`` and ``[base.sensor]`` into the
:class:`~uvms_dyn.experiment.dp_kernel.DpLoop` the compiled loop runs (an inactive one without
DP), and :class:`VehicleSensorNoise` draws its sensors' normals, DP sample after DP sample in
the same order whatever the chunks, from a stream of its own (seed, 2), apart from the
joints' sensor (seed, 1) and the current.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from uvms_control import RateFilter, make_vehicle_controller

from uvms_dyn.errors import InputError
from uvms_dyn.experiment.dp_kernel import NOISE_WIDTH, DpLoop
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.plant.allocation import Allocator
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.kernels.allocation import (
    AllocationProblem,
    allocation_problem,
    allocation_scratch,
)
from uvms_dyn.plant.kernels.plant import workspace


@dataclass
class VehicleSensorNoise:
    """The standard normals of a run's vehicle sensors, DP sample after DP sample.

    Attributes:
        rng: The seeded generator.
    """

    rng: np.random.Generator

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> VehicleSensorNoise:
        """The scenario's stream (seed, 2)."""
        return cls(np.random.default_rng([scenario.simulation.seed, 2]))

    def normals(self, count: int) -> np.ndarray:
        """The next ``count`` DP samples' normals, shape (count, NOISE_WIDTH)."""
        return self.rng.standard_normal((count, NOISE_WIDTH))


def dp_samples(period_steps: int, substeps: int, k0: int, k1: int) -> int:
    """DP samples at the plant steps of controller samples k0 … k1 − 1 (each a full sample).

    A DP sample happens at plant step g = k·substeps + s when g is a multiple of the period.
    """
    if period_steps <= 0 or k1 <= k0:
        return 0
    first, stop = k0 * substeps, k1 * substeps
    return (stop - 1) // period_steps - (first - 1) // period_steps if stop > first else 0


def dp_loop(
    scenario: Scenario,
    compiled: CompiledPlant,
    joints_start: np.ndarray,
    model: CompiledPlant | None = None,
) -> DpLoop:
    """The run's DP: active for ``[base] kind = "dp"``, else inactive (zero-size arrays).

    What the DP knows of the plant is ``model``: its tables give the nominal restoring rows
    and the arm-reaction feedforward, its vehicle's thrusters (their directions, positions and
    limits) the allocation. The thrusters that push are the plant's (``compiled``'s tables).

    Args:
        scenario: The scenario.
        compiled: The plant the run integrates.
        joints_start: The joints' start angles [rad | m], shape (na,).
        model: The plant the DP knows, of the same system (a campaign's nominal plant of a
            perturbed one, ``oracle_model = "nominal"``); default ``compiled``.

    Raises:
        ModelError: a thruster layout the allocation refuses.
        ControllerError: a bad vehicle controller, preset or parameter.
        InputError: a ``model`` of another system (other sizes of q, v, joints, thrusters).
    """
    model = compiled if model is None else model
    plant = compiled.plant
    if tuple(model.plant.sizes) != tuple(plant.sizes):
        raise InputError(
            f"model: a plant of sizes {tuple(model.plant.sizes)} (nq, nv, na, nt) for the DP "
            f"of a plant of sizes {tuple(plant.sizes)}"
        )
    nq, nv, na, nt = (int(n) for n in plant.sizes)
    simulation = scenario.simulation
    active = scenario.base.holding
    dp = scenario.base.dp
    period = dp.resolved_period(simulation.control_period)
    if active:
        controller = make_vehicle_controller(dp.controller, period, dp.preset, **dp.params)
        law_params, law_state = (np.array(a) for a in controller.compiled)
        # writable copies: numba compiles read-only arrays as a type of their own
        packed = Allocator(model.plant.plant.vehicle).problem
        problem = AllocationProblem(*(np.array(array) for array in packed))
        rate_filter = RateFilter(na, period, dp.filter_bandwidth)
        filter_params, filter_state = (np.array(a) for a in rate_filter.compiled)
        sensor = scenario.base.sensor
        noises = sensor.noises
        readings = ("position", "depth", "velocity")
        every = np.array([sensor.every(name, period) for name in readings], dtype=np.int64)
        setpoint = dp.setpoint.configuration
    else:
        law_params, law_state = np.zeros(0), np.zeros(0)
        problem = allocation_problem(np.zeros((6, 0)), np.zeros(0), np.zeros(6), np.zeros(0),
                                     np.zeros(0))  # fmt: skip
        filter_params, filter_state = np.zeros(0), np.zeros(0)
        noises, every, setpoint = np.zeros(5), np.ones(3, np.int64), np.zeros(7)
    size = plant.size
    return DpLoop(
        active=active,
        period_steps=max(round(period / simulation.plant_step), 1),
        law_params=law_params,
        law_state=law_state,
        first=np.ones(1, np.int64),
        setpoint=np.ascontiguousarray(setpoint, dtype=float),
        feedforward=dp.feedforward == "arm_reaction",
        filter_params=filter_params,
        filter_state=filter_state,
        problem=problem,
        status=np.zeros(nt, np.int64),
        slack=np.zeros(6),
        scratch=allocation_scratch(nt),
        noises=np.ascontiguousarray(noises, dtype=float),
        every=every,
        count=np.zeros(1, np.int64),
        cursor=np.zeros(1, np.int64),
        pose=np.zeros(7),
        twist=np.zeros(6),
        wrench=np.zeros(6),
        restoring=np.zeros(6),
        reaction=np.zeros(6),
        joints_start=np.ascontiguousarray(joints_start, dtype=float),
        joints=np.zeros(na),
        measured=np.zeros(na),
        rates=np.zeros(na),
        accel=np.zeros(na),
        nominal=model.tables,
        work=workspace(model.tables),
        q=np.zeros(nq),
        v=np.zeros(nv),
        still=np.zeros(3),
        thrust_command=np.zeros(nt),
        thrust=np.zeros(nt),
        thrust_rate=np.zeros(nt),
        spare_delayed=np.zeros(na),
        spare_rate=np.zeros(size),
        spare_torque=np.zeros(nv),
    )

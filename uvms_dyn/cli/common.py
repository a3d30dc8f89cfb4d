"""Arguments shared by several sub-commands, and the scenario they describe."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # for the annotation only: a command imports the experiment when it runs
    from uvms_dyn.experiment.scenario import Scenario


def add_arm_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--arm NAME|PATH``: a shipped arm (``uvms_arm``, ``pool``) or any URDF file.

    Every command turns it into the same overrides (:func:`uvms_dyn.assets.arm_overrides`).
    """
    parser.add_argument("--arm", metavar="NAME|PATH", help="a shipped arm (uvms_arm, the "
                        "default; pool) or a URDF file, replacing the scenario's [arm] urdf; "
                        "its overlay <stem>.toml (sensor, Ts) comes with it")


def add_vehicle_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--vehicle NAME|PATH``: put the arm on a shipped vehicle or a vehicle file."""
    parser.add_argument("--vehicle", metavar="NAME|PATH",
                        help="put the arm on a vehicle (a floating base): a shipped one (uvic1, "
                        "bluerov2_heavy) or a vehicle file; docs/vehicle.md")  # fmt: skip


def add_allow_large_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--allow-large``: lift the resource limits of :mod:`uvms_dyn.experiment.limits`."""
    parser.add_argument("--allow-large", action="store_true",
                        help="run even beyond the resource limits (memory, plant steps per "
                        "sample, dead-time FIFO; docs/errors.md)")  # fmt: skip


def add_scenario_arguments(parser: argparse.ArgumentParser, prefix: str = "") -> None:
    """Add ``--arm``, ``--vehicle``, ``--duration S``, ``--set KEY=VALUE``, ``--allow-large``.

    ``--set`` is repeatable. The help of ``--duration`` and ``--set`` starts with ``prefix``.
    """
    add_arm_argument(parser)
    add_vehicle_argument(parser)
    parser.add_argument("--duration", type=float, metavar="S", help=f"{prefix}simulated time [s]")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help=f"{prefix}scenario override, e.g. simulation.plant_step=0.0005 "
                        "(repeatable)")  # fmt: skip
    add_allow_large_argument(parser)


def scenario_of(target: str, args: argparse.Namespace, record_every: int = 1) -> Scenario:
    """The scenario ``target`` (a file or a shipped name) with ``--set`` and ``--duration``.

    Its run is checked against the resource limits (unless ``--allow-large``), storing every
    ``record_every``-th sample.

    Raises:
        ScenarioError: a missing file, an invalid value or override, or a run beyond a limit.
    """
    from uvms_dyn.assets import arm_overrides, vehicle_overrides
    from uvms_dyn.experiment.limits import check_limits
    from uvms_dyn.experiment.scenario import load_scenario, with_duration

    overrides = [*arm_overrides(args.arm), *vehicle_overrides(args.vehicle), *args.set]
    scenario = load_scenario(target, overrides)
    if args.duration is not None:
        scenario = with_duration(scenario, args.duration)
    check_limits(scenario, args.allow_large, record_every)
    return scenario

"""Arguments shared by several sub-commands, and the scenario they describe."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # for the annotation only: a command imports the experiment when it runs
    from uvms_dyn.experiment.scenario import Scenario


def add_arm_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--arm NAME|PATH``: a shipped arm (``uvms_arm``, ``pool``) or any URDF file."""
    parser.add_argument("--arm", metavar="NAME|PATH", help="a shipped arm (uvms_arm, the "
                        "default; pool) or a URDF file, replacing the scenario's [arm] urdf")


def arm_overrides(arm: str | None) -> list[str]:
    """The scenario overrides of ``--arm`` (none without it): the URDF and its overlay.

    Raises:
        ModelError: not a shipped arm nor a URDF file, or a malformed overlay.
    """
    if arm is None:
        return []
    from uvms_dyn import assets

    path = assets.arm_path(arm)
    overlay = [f"{key}={json.dumps(value)}" for key, value in assets.arm_overlay(path).items()]
    return [f"arm.urdf={json.dumps(str(path))}", *overlay]


def add_scenario_arguments(parser: argparse.ArgumentParser, prefix: str = "") -> None:
    """Add ``--arm``, ``--duration S`` and the repeatable ``--set KEY=VALUE``.

    The help of ``--duration`` and ``--set`` starts with ``prefix``.
    """
    add_arm_argument(parser)
    parser.add_argument("--duration", type=float, metavar="S", help=f"{prefix}simulated time [s]")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help=f"{prefix}scenario override, e.g. simulation.plant_step=0.0005 "
                        "(repeatable)")  # fmt: skip


def scenario_of(target: str, args: argparse.Namespace) -> Scenario:
    """The scenario ``target`` (a file or a shipped name) with ``--set`` and ``--duration``.

    Raises:
        ScenarioError: a missing file, an invalid value or override.
    """
    from uvms_dyn.experiment.scenario import load_scenario, with_duration

    scenario = load_scenario(target, [*arm_overrides(args.arm), *args.set])
    return scenario if args.duration is None else with_duration(scenario, args.duration)

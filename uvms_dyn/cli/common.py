"""Arguments shared by several sub-commands, and the scenario they describe."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # for the annotation only: a command imports the experiment when it runs
    from uvms_dyn.experiment.scenario import Scenario


def add_scenario_arguments(parser: argparse.ArgumentParser, prefix: str = "") -> None:
    """Add ``--duration S`` and the repeatable ``--set KEY=VALUE`` (help starts with ``prefix``)."""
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

    scenario = load_scenario(target, args.set)
    return scenario if args.duration is None else with_duration(scenario, args.duration)

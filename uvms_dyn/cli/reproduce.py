"""``uvms reproduce``: the paper's Tables 2-5 and Figs. 3-5 in simulation, beside the paper's."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from uvms_dyn.cli.common import add_allow_large_argument, add_arm_argument, add_vehicle_argument


def add_parser(commands: Any) -> None:
    """Add the ``reproduce`` sub-command (``commands``: what ``add_subparsers`` returned)."""
    parser = commands.add_parser(
        "reproduce", help="the paper's Tables 2-5 and Figs. 3-5 in simulation, beside the paper's"
    )
    parser.add_argument("--out", default="reproduce", metavar="DIR",
                        help="new folder for report.md, figures and runs (default ./reproduce)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    parser.add_argument("--quick", action="store_true",
                        help="seconds-long runs: a smoke test of the pipeline, not results")
    parser.add_argument("--jobs", type=int, metavar="N",
                        help="worker processes (default: one per CPU core, at most 4)")
    parser.add_argument("--bound-figures", action="store_true",
                        help="also draw every run's bound figures into bounds/ (twice the "
                        "time; uvms bounds RUN_DIR draws one run's)")
    add_arm_argument(parser)
    add_vehicle_argument(parser)
    add_allow_large_argument(parser)
    parser.set_defaults(execute=execute)  # fmt: skip


def execute(args: argparse.Namespace) -> int:
    """Check every run's limits, run the experiments, write the report folder, print it."""
    from uvms_dyn.assets import arm_overrides, vehicle_overrides
    from uvms_dyn.experiment.atomic import check_target
    from uvms_dyn.experiment.limits import check_limits
    from uvms_dyn.reproduce.experiments import PAPER_SCENARIOS, methods_for_arm, paper_scenario
    from uvms_dyn.reproduce.report import reproduce

    check_target(Path(args.out), args.force)
    fixed = arm_overrides(args.arm)
    overrides = [*fixed, *vehicle_overrides(args.vehicle)]
    for name in PAPER_SCENARIOS:
        scenario = paper_scenario(name, args.quick, overrides)
        check_limits(scenario, args.allow_large)
    text, _ = reproduce(
        args.out, quick=args.quick, force=args.force, jobs=args.jobs,
        overrides=overrides, methods=methods_for_arm(args.arm),
        fixed_overrides=None if args.vehicle is None else fixed,
        vehicle=None if args.vehicle is None else scenario.base.model.name,
        bound_figures=args.bound_figures,
    )  # fmt: skip
    print(text)
    print(f"report written to {Path(args.out) / 'report.md'}")
    return 0

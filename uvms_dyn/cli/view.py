"""``uvms view TARGET``: replay a run directory, or run a scenario live, in the browser.

The viewer itself is :mod:`uvms_dyn.viz.command`; Ctrl-C stops it with exit status 130.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from uvms_dyn.cli.common import add_scenario_arguments, scenario_of
from uvms_dyn.errors import InputError, SimulationInterrupted


def add_parser(commands: Any) -> None:
    """Add the ``view`` sub-command (``commands``: what ``add_subparsers`` returned)."""
    parser = commands.add_parser(
        "view", help="watch the arm in the browser: replay a run directory, or run a scenario live"
    )
    parser.add_argument("target", help="run directory (playback) or scenario file/name (live)")
    parser.add_argument("-c", "--controller", help="controller of a live run (default: the "
                        "scenario's first)")
    parser.add_argument("--speed", default="1", help="simulated seconds per second, or 'max' "
                        "(live: as fast as possible); default 1")
    parser.add_argument("--html", metavar="FILE", help="write a standalone page that plays "
                        "offline (playback: instead of serving)")
    parser.add_argument("--out", metavar="DIR", help="live: keep the run in this new directory")
    parser.add_argument("--force", action="store_true", help="live: replace an existing --out")
    add_scenario_arguments(parser, "live: ")
    parser.add_argument("--no-wait", action="store_true",
                        help="live: start without waiting for a browser")
    parser.add_argument("--port", type=int, default=7000,
                        help="first HTTP port to try (busy ports are skipped); default 7000")
    parser.set_defaults(execute=execute)  # fmt: skip


def parse_speed(text: str) -> float | None:
    """``--speed`` value: a number > 0 (× real time), or ``max`` (as fast as possible → None).

    Raises:
        InputError: anything else.
    """
    if text.strip().lower() == "max":
        return None
    try:
        speed = float(text)
    except ValueError:
        speed = float("nan")
    if not (math.isfinite(speed) and speed > 0.0):
        raise InputError(f"--speed: expected a number > 0 or 'max', got {text!r}")
    return speed


def execute(args: argparse.Namespace) -> int:
    """Replay a run directory, or simulate the scenario live; 130 on Ctrl-C."""
    from uvms_dyn.viz.command import view_live, view_run

    speed = parse_speed(args.speed)
    try:
        if Path(args.target).is_dir():
            return view_run(args.target, args.html, speed, args.port)
        scenario = scenario_of(args.target, args)
        if args.out is not None:
            from uvms_dyn.experiment.atomic import check_target

            check_target(Path(args.out), args.force)
        return view_live(scenario, args.controller, speed, html=args.html, out=args.out,
                         force=args.force, wait=not args.no_wait, port=args.port)  # fmt: skip
    except SimulationInterrupted as exc:
        print(f"uvms view: {exc}; the viewer is stopped", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("uvms view: interrupted; the viewer is stopped", file=sys.stderr)
        return 130

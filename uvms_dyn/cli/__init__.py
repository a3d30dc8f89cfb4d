"""The ``uvms`` command: one sub-command per module, and argument parsing nowhere else.

``uvms model [URDF] [--json]`` summarises an arm (:mod:`.model`); ``uvms run SCENARIO -c
NAME …`` runs controllers on a scenario and prints their metrics (:mod:`.run`);
``uvms reproduce`` runs the paper's experiments and prints its tables beside ours
(:mod:`.reproduce`); ``uvms bounds SCENARIO -c NAME`` holds the FAT estimate and its
error bound against the true H (:mod:`.bounds`); ``uvms view`` replays a run or runs a
scenario live in the browser (:mod:`.view`); ``uvms campaign FILE`` runs a Monte Carlo
study or sweep on Dask with paired statistics (:mod:`.campaign`). Each module adds its sub-parser
(``add_parser``) and runs it (``execute``); options shared by several are in
:mod:`.common`. Every sub-command turns a
:class:`~uvms_dyn.errors.UvmsError` into a one-line message on stderr and exit status 2;
anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from uvms_dyn.cli import bounds, calibrate, campaign, model, reproduce, run, view
from uvms_dyn.errors import UvmsError

COMMANDS = (model, run, reproduce, bounds, campaign, calibrate, view)
"""The sub-command modules, in the order ``uvms --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``uvms`` command."""
    parser = argparse.ArgumentParser(prog="uvms", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``uvms`` command; return its exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.execute(args))
    except UvmsError as exc:
        print(f"uvms {args.command}: error: {exc}", file=sys.stderr)
        return 2

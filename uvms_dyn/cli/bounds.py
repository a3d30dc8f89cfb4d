"""``uvms bounds TARGET``: the true H against the FAT estimate Ĥ and its bound ρ̂.

TARGET is a saved run directory, or a scenario (file or shipped name) simulated here with
``-c NAME`` (default: its first controller); the analysis
(:func:`uvms_dyn.analysis.bounds.analyse`) goes into a new folder with ``bounds.json``, the
figures and, for a simulated run, the run itself (``run/``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uvms_dyn.cli.common import add_scenario_arguments, scenario_of
from uvms_dyn.errors import InputError, RunRecordError, SimulationDiverged

if TYPE_CHECKING:  # for the annotation only: the analysis is imported when the command runs
    from uvms_dyn.experiment.record import RunRecord


def add_parser(commands: Any) -> None:
    """Add the ``bounds`` sub-command (``commands``: what ``add_subparsers`` returned)."""
    parser = commands.add_parser(
        "bounds", help="true H vs the FAT estimate H_hat and its bound rho_hat; best-fit floor"
    )
    parser.add_argument("target", help="scenario file/name (simulated) or a saved run directory")
    parser.add_argument("-c", "--controller", metavar="NAME",
                        help="controller to simulate (default: the scenario's first)")
    parser.add_argument("--preset", help="controller parameter preset (e.g. paper, sim)")
    parser.add_argument("--orders", default="1..12", metavar="M",
                        help="Legendre orders of the best-fit sweep: 1..12, 2,4,6 or 4")
    parser.add_argument("--omegas", metavar="W", help="basis frequencies of the sweep [rad/s], "
                        "e.g. 0.1,0.2 (default: pi/100, 2pi/100, 0.1, 0.2, 0.5, 1)")
    parser.add_argument("--transient", type=float, metavar="S", help="leave out t < S [s] "
                        "(default: the metric window start, else a quarter of the run)")
    parser.add_argument("--out", metavar="DIR", help="new folder for bounds.json, figures and "
                        "the simulated run (default ./bounds_<scenario>_<controller>)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    add_scenario_arguments(parser)
    parser.set_defaults(execute=execute)  # fmt: skip


def execute(args: argparse.Namespace) -> int:
    """Analyse the run, write the folder, print the summary."""
    from uvms_dyn.analysis.bounds import DEFAULT_OMEGAS, analyse
    from uvms_dyn.analysis.output import write_bounds
    from uvms_dyn.analysis.summary import summary_text
    from uvms_dyn.experiment.atomic import check_target, safe_name

    orders = parse_orders(args.orders)
    omegas = parse_omegas(args.omegas) if args.omegas is not None else list(DEFAULT_OMEGAS)
    if args.out is not None:
        check_target(Path(args.out), args.force)
    record, simulated = obtain_run(args)
    analysis = analyse(record, args.transient, orders, omegas)
    out = args.out or safe_name(f"bounds_{analysis.scenario}_{analysis.controller}")
    path = write_bounds(analysis, out, force=args.force, record=record if simulated else None)
    print(summary_text(analysis))
    print(f"bounds written to {path}")
    return 0


MAX_ORDER = 30
"""Highest Legendre order of the best-fit sweep."""
MAX_OMEGAS = 16
"""Most basis frequencies of the best-fit sweep."""


def parse_orders(text: str) -> list[int]:
    """Orders from ``"1..12"`` (inclusive range), ``"2,4,6"`` or ``"4"``, each 0 … MAX_ORDER.

    Raises:
        InputError: anything else, or an order out of range.
    """
    try:
        if ".." in text:
            low, high = (int(part) for part in text.split(".."))
            orders = [low, high] if low <= high else []  # the ends bound the whole range
        else:
            orders = [int(part) for part in text.split(",")]
    except ValueError:
        raise InputError(
            f"--orders {text!r}: expected FIRST..LAST, a list 2,4,6 or one order"
        ) from None
    if not orders or min(orders) < 0 or max(orders) > MAX_ORDER:
        raise InputError(
            f"--orders {text!r}: expected at least one order, each from 0 to {MAX_ORDER}"
        )
    if ".." in text:
        orders = list(range(orders[0], orders[1] + 1))
    return orders


def parse_omegas(text: str) -> list[float]:
    """Basis frequencies [rad/s] from ``"0.1,0.2"`` (at most :data:`MAX_OMEGAS`).

    Raises:
        InputError: not a comma-separated list of positive numbers (an empty one neither).
    """
    try:
        omegas = [float(part) for part in text.split(",")]
    except ValueError:
        raise InputError(f"--omegas {text!r}: expected numbers [rad/s] such as 0.1,0.2") from None
    if not all(math.isfinite(w) and w > 0.0 for w in omegas):
        raise InputError(f"--omegas {text!r}: every ω must be a finite number > 0 [rad/s]")
    if len(omegas) > MAX_OMEGAS:
        raise InputError(f"--omegas {text!r}: {len(omegas)} frequencies, at most {MAX_OMEGAS}")
    return omegas


def obtain_run(args: argparse.Namespace) -> tuple[RunRecord, bool]:
    """The run to analyse: the run directory ``args.target``, or a simulation of the scenario.

    A given ``-c NAME`` must match the run directory's controller; a scenario is simulated
    with ``-c NAME`` (default: its first controller), ``--preset``, ``--duration`` and
    ``--set``.

    Returns:
        (record, simulated): a diverged simulation gives its partial record.

    Raises:
        RunRecordError: an unreadable run directory, or one of another controller.
        ScenarioError, ControllerError: a bad scenario or controller.
    """
    from uvms_dyn.experiment.loop import simulate
    from uvms_dyn.experiment.record import load_run

    if Path(args.target).is_dir():
        record = load_run(args.target)
        if args.controller is not None and args.controller != record.controller:
            raise RunRecordError(
                f"{args.target}: is a run of {record.controller!r}, not of -c {args.controller!r}"
            )
        if record.record_every != 1:
            raise RunRecordError(
                f"{args.target}: stores every {record.record_every}th sample only; the bound "
                "analysis needs every controller sample (run it without --record-every)"
            )
        return record, False
    scenario = scenario_of(args.target, args)
    name = args.controller or scenario.controller_names()[0]
    try:
        return simulate(scenario, name, preset=args.preset), True
    except SimulationDiverged as exc:
        if exc.record is None or exc.record.samples < 2:
            raise
        return exc.record, True

"""The ``uvms`` command: one sub-command per job.

``uvms model [URDF] [--json]`` summarises an arm; ``uvms run SCENARIO -c NAME …`` runs
controllers on a scenario and prints their metrics; ``uvms reproduce`` runs the paper's
experiments and prints its tables beside ours; ``uvms bounds SCENARIO -c NAME`` holds the
FAT estimate and its error bound against the true H; ``uvms campaign FILE`` runs a Monte Carlo
study or sweep on Dask with paired statistics. Every sub-command turns a
:class:`~uvms_dyn.errors.UvmsError` into a one-line message on stderr and exit
status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from uvms_dyn.errors import UvmsError
from uvms_dyn.plant.arm import ArmModel, load_arm


def model_summary(arm: ArmModel) -> dict[str, Any]:
    """Per-link and per-joint summary of an arm, as plain JSON-ready data.

    Returns:
        ``{"robot", "file", "environment", "links": [...], "joints": [...]}``;
        each link and joint is a dict with a ``name`` field. Links: rigid mass
        [kg], envelope length [m], displaced volume [m³], buoyancy ρgV [N], net
        weight in water (m − ρV)g [N], added-mass diagonal in the hydro frame.
        Joints: limits in paper degrees, angle map and actuator parameters.
    """
    env = arm.environment
    links = []
    for link in arm.links:
        buoyancy = env.density * env.gravity * link.volume
        links.append(
            {
                "name": link.link,
                "joint": link.joint,
                "mass_kg": link.link_mass,
                "length_m": link.length,
                "radius_m": link.radius,
                "volume_m3": link.volume,
                "buoyancy_N": buoyancy,
                "net_weight_in_water_N": link.link_mass * env.gravity - buoyancy,
                "added_mass_diagonal": [float(x) for x in link.added_mass.diagonal()],
                "source": link.source,
            }
        )
    joints = []
    for joint in arm.joints:
        low, high = joint.paper_limits
        actuator = joint.actuator
        joints.append(
            {
                "name": joint.name,
                "index": joint.index,
                "paper_limits_deg": [low, high],
                "angle_map": {"sign": joint.angle_map.sign, "offset_deg": joint.angle_map.offset},
                "actuator": {
                    "model": actuator.model,
                    "voltage_max_V": actuator.voltage_max,
                    "deadband_V": actuator.deadband,
                    "dead_time_s": actuator.dead_time,
                    "spool_time_constant_s": actuator.spool_time_constant,
                    "no_load_speed_rad_s": actuator.no_load_speed,
                    "pressure_gain_Nms_rad": actuator.pressure_gain,
                    "torque_max_Nm": actuator.torque_max,
                    "viscous_Nms_rad": actuator.viscous,
                    "coulomb_Nm": actuator.coulomb,
                    "gain_Nm_per_V": actuator.gain,
                },
            }
        )
    return {
        "robot": arm.name,
        "file": str(arm.path),
        "environment": {
            "density_kg_m3": env.density,
            "gravity_m_s2": env.gravity,
            "current_m_s": [float(x) for x in env.current],
        },
        "links": links,
        "joints": joints,
    }


def _print_model_summary(summary: dict[str, Any]) -> None:
    env = summary["environment"]
    print(f"{summary['robot']}  ({summary['file']})")
    print(
        f"water {env['density_kg_m3']:g} kg/m^3, g {env['gravity_m_s2']:g} m/s^2, "
        f"current {env['current_m_s']} m/s"
    )
    print()
    print(
        f"{'link':<12}{'mass kg':>9}{'len m':>8}{'vol L':>8}{'buoy N':>9}{'net N':>8}"
        "   added-mass diagonal [kg kg kg kgm2 kgm2 kgm2]"
    )
    for link in summary["links"]:
        diagonal = " ".join(f"{x:6.3f}" for x in link["added_mass_diagonal"])
        print(
            f"{link['name']:<12}{link['mass_kg']:9.3f}{link['length_m']:8.3f}"
            f"{1000 * link['volume_m3']:8.3f}{link['buoyancy_N']:9.2f}"
            f"{link['net_weight_in_water_N']:8.2f}   {diagonal}"
        )
    print()
    print(
        f"{'joint':<10}{'paper range deg':>18}{'map':>12}{'model':>7}{'Umax V':>8}{'U0 V':>6}"
        f"{'Td s':>6}{'Ts s':>6}{'Kv r/s':>8}{'Bh':>8}{'tmax Nm':>9}{'lam Nm/V':>9}"
    )
    for joint in summary["joints"]:
        low, high = joint["paper_limits_deg"]
        mapping = f"{joint['angle_map']['sign']:+.0f}q{joint['angle_map']['offset_deg']:+g}"
        a = joint["actuator"]
        print(
            f"{joint['name']:<10}{f'[{low:g}, {high:g}]':>18}{mapping:>12}{a['model']:>7}"
            f"{a['voltage_max_V']:8g}{a['deadband_V']:6g}{a['dead_time_s']:6g}"
            f"{a['spool_time_constant_s']:6g}{a['no_load_speed_rad_s']:8g}"
            f"{a['pressure_gain_Nms_rad']:8g}{a['torque_max_Nm']:9g}{a['gain_Nm_per_V']:9.3f}"
        )


def _command_model(args: argparse.Namespace) -> int:
    summary = model_summary(load_arm(args.urdf))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_model_summary(summary)
    return 0


def _command_run(args: argparse.Namespace) -> int:
    from uvms_dyn.errors import SimulationDiverged, SimulationInterrupted
    from uvms_dyn.experiment.record import write_run
    from uvms_dyn.experiment.scenario import load_scenario, with_duration
    from uvms_dyn.experiment.simulate import simulate
    from uvms_dyn.reproduce.report import metrics_table, playback_page, run_figure

    scenario = load_scenario(args.scenario, args.set)
    if args.duration is not None:
        scenario = with_duration(scenario, args.duration)
    controllers = args.controller or [choice.name for choice in scenario.controllers]
    if not controllers:
        raise UvmsError(f"{scenario.path}: names no controllers; give one with -c NAME")
    out = Path(args.out) if args.out else None
    if args.html and out is None:
        raise UvmsError("--html writes playback.html into each run directory: give --out DIR")
    diverged = False
    for name in controllers:
        try:
            record = simulate(scenario, name, preset=args.preset)
        except SimulationDiverged as exc:
            diverged = True
            print(f"{name}: {exc}", file=sys.stderr)
            record = exc.record
        except SimulationInterrupted as exc:
            kept = ""
            if out is not None and exc.record is not None:
                partial = write_run(exc.record, out / name, force=args.force)
                kept = f"; partial run written to {partial.path}"
            print(f"{name}: {exc}{kept}", file=sys.stderr)
            return 130
        if out is not None and record is not None:
            record = write_run(record, out / name, force=args.force, figures=run_figure)
            print(f"{name}: run written to {record.path}")
            if args.html:
                print(f"{name}: {playback_page(record.path)}")
        if record is not None and not record.diverged:
            print(metrics_table(record))
    return 1 if diverged else 0


def _command_reproduce(args: argparse.Namespace) -> int:
    from uvms_dyn.reproduce.report import reproduce

    text, _ = reproduce(args.out, quick=args.quick, force=args.force, jobs=args.jobs)
    print(text)
    print(f"report written to {Path(args.out) / 'report.md'}")
    return 0


def _command_bounds(args: argparse.Namespace) -> int:
    from uvms_dyn.analysis import bounds

    orders = bounds.parse_orders(args.orders)
    omegas = bounds.parse_omegas(args.omegas) if args.omegas else list(bounds.DEFAULT_OMEGAS)
    record, simulated = bounds.obtain_run(
        args.target, args.controller, args.preset, args.duration, args.set
    )
    analysis = bounds.analyse(record, args.transient, orders, omegas)
    out = args.out or f"bounds_{analysis.scenario}_{analysis.controller}"
    saved = record if simulated else None
    path = bounds.write_bounds(analysis, out, force=args.force, record=saved)
    print(bounds.summary_text(analysis))
    print(f"bounds written to {path}")
    return 0


def _command_campaign(args: argparse.Namespace) -> int:
    from uvms_dyn.campaign import run_campaign
    from uvms_dyn.errors import CampaignInterrupted

    out = args.out or f"campaign_{Path(args.file).stem}"
    try:
        result = run_campaign(
            args.file, out, jobs=args.jobs, scheduler=args.scheduler, resume=args.resume,
            keep_records=args.keep_records, arm=args.arm,
        )  # fmt: skip
    except CampaignInterrupted as exc:
        print(f"uvms campaign: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:  # before the runs started or while the report was written
        print(f"uvms campaign: interrupted; continue with --resume --out {out}", file=sys.stderr)
        return 130
    tally = result.tally
    print(
        f"{tally.total} runs: {tally.ok} ok, {tally.diverged} diverged, {tally.failed} failed "
        f"({tally.skipped} stored before)"
    )
    print(f"table: {result.table} (and .csv); statistics: {result.statistics}")
    print(f"report: {result.report}")
    return 1 if tally.failed else 0


def _command_view(args: argparse.Namespace) -> int:
    from uvms_dyn.errors import SimulationInterrupted
    from uvms_dyn.viz.command import parse_speed, view_live, view_run

    speed = parse_speed(args.speed)
    try:
        if Path(args.target).is_dir():
            return view_run(args.target, args.html, speed, args.port)
        return view_live(
            args.target, args.controller, speed, html=args.html, out=args.out,
            force=args.force, overrides=args.set, duration=args.duration,
            wait=not args.no_wait, port=args.port,
        )
    except SimulationInterrupted as exc:
        print(f"uvms view: {exc}; the viewer is stopped", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("uvms view: interrupted; the viewer is stopped", file=sys.stderr)
        return 130


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``uvms`` command."""
    parser = argparse.ArgumentParser(prog="uvms", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    model = commands.add_parser("model", help="summarise an arm (links, joints, actuators)")
    model.add_argument("urdf", nargs="?", default=None, help="URDF file (default: the shipped arm)")
    model.add_argument("--json", action="store_true", help="print JSON with keys links and joints")
    model.set_defaults(handler=_command_model)

    run = commands.add_parser("run", help="run a scenario with one or more controllers")
    run.add_argument("scenario", help="scenario file, or the name of a shipped one (paper_sine)")
    run.add_argument("-c", "--controller", action="append", metavar="NAME",
                     help="controller (repeatable; default: the scenario's controllers)")
    run.add_argument("--preset", help="parameter preset for every controller (e.g. paper, sim)")
    run.add_argument("--out", metavar="DIR", help="write one run directory per controller here")
    run.add_argument("--force", action="store_true", help="replace existing run directories")
    run.add_argument("--html", action="store_true",
                     help="also write playback.html, a standalone page, into each run directory")
    run.add_argument("--duration", type=float, metavar="S", help="simulated time [s]")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="scenario override, e.g. simulation.plant_step=0.0005 (repeatable)")
    run.set_defaults(handler=_command_run)

    reproduce = commands.add_parser(
        "reproduce", help="the paper's Tables 2-5 and Figs. 3-5 in simulation, beside the paper's"
    )
    reproduce.add_argument("--out", default="reproduce", metavar="DIR",
                           help="new folder for report.md, figures and runs (default ./reproduce)")
    reproduce.add_argument("--force", action="store_true", help="replace an existing --out")
    reproduce.add_argument("--quick", action="store_true",
                           help="seconds-long runs: a smoke test of the pipeline, not results")
    reproduce.add_argument("--jobs", type=int, metavar="N",
                           help="worker processes (default: one per CPU core, at most 4)")
    reproduce.set_defaults(handler=_command_reproduce)

    bounds = commands.add_parser(
        "bounds", help="true H vs the FAT estimate H_hat and its bound rho_hat; best-fit floor"
    )
    bounds.add_argument("target", help="scenario file/name (simulated) or a saved run directory")
    bounds.add_argument("-c", "--controller", metavar="NAME",
                        help="controller to simulate (default: the scenario's first)")
    bounds.add_argument("--preset", help="controller parameter preset (e.g. paper, sim)")
    bounds.add_argument("--orders", default="1..12", metavar="M",
                        help="Legendre orders of the best-fit sweep: 1..12, 2,4,6 or 4")
    bounds.add_argument("--omegas", metavar="W", help="basis frequencies of the sweep [rad/s], "
                        "e.g. 0.1,0.2 (default: pi/100, 2pi/100, 0.1, 0.2, 0.5, 1)")
    bounds.add_argument("--transient", type=float, metavar="S", help="leave out t < S [s] "
                        "(default: the metric window start, else a quarter of the run)")
    bounds.add_argument("--out", metavar="DIR", help="new folder for bounds.json, figures and "
                        "the simulated run (default ./bounds_<scenario>_<controller>)")
    bounds.add_argument("--force", action="store_true", help="replace an existing --out")
    bounds.add_argument("--duration", type=float, metavar="S", help="simulated time [s]")
    bounds.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="scenario override (repeatable)")
    bounds.set_defaults(handler=_command_bounds)

    campaign = commands.add_parser(
        "campaign", help="a Monte Carlo study or parameter sweep on Dask, with paired statistics"
    )
    campaign.add_argument("file", help="campaign file, or the name of a shipped one (demo)")
    campaign.add_argument("--out", metavar="DIR", help="new folder for the rows, tables, "
                          "statistics and report (default ./campaign_<file stem>)")
    campaign.add_argument("--jobs", type=int, metavar="N",
                          help="worker processes of the local cluster (default: one per core)")
    campaign.add_argument("--scheduler", metavar="ADDRESS",
                          help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    campaign.add_argument("--resume", action="store_true",
                          help="continue the campaign in --out: run only what is missing")
    campaign.add_argument("--keep-records", action="store_true",
                          help="also keep every run's record under DIR/records/")
    campaign.add_argument("--arm", metavar="NAME|PATH",
                          help="a shipped arm or a URDF replacing the scenarios' arm")
    campaign.set_defaults(handler=_command_campaign)

    view = commands.add_parser(
        "view", help="watch the arm in the browser: replay a run directory, or run a scenario live"
    )
    view.add_argument("target", help="run directory (playback) or scenario file/name (live)")
    view.add_argument("-c", "--controller", help="controller of a live run (default: the "
                      "scenario's first)")
    view.add_argument("--speed", default="1", help="simulated seconds per second, or 'max' "
                      "(live: as fast as possible); default 1")
    view.add_argument("--html", metavar="FILE", help="write a standalone page that plays "
                      "offline (playback: instead of serving)")
    view.add_argument("--out", metavar="DIR", help="live: keep the run in this new directory")
    view.add_argument("--force", action="store_true", help="live: replace an existing --out")
    view.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                      help="live: scenario override (repeatable)")
    view.add_argument("--duration", type=float, help="live: simulated time [s]")
    view.add_argument("--no-wait", action="store_true",
                      help="live: start without waiting for a browser")
    view.add_argument("--port", type=int, default=7000,
                      help="first HTTP port to try (busy ports are skipped); default 7000")
    view.set_defaults(handler=_command_view)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``uvms`` command; return its exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except UvmsError as exc:
        print(f"uvms {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

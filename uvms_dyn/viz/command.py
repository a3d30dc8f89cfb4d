"""``uvms view``: replay a run directory, or simulate a scenario and watch it live.

* ``uvms view RUN_DIR`` serves the run's playback on 127.0.0.1 until Ctrl-C;
  ``--html FILE`` writes the standalone page instead (no server).
* ``uvms view SCENARIO -c NAME [--speed X|max]`` starts the server, waits for
  a browser (unless ``--no-wait``), simulates while drawing at real time × X
  (``max``: as fast as it can), then loads the run's playback into the open
  page and exits. ``--out DIR`` keeps the run; if the viewer fails, the run is
  kept anyway (in ``--out`` or a new ``runs/view-…`` directory) and the
  command says where.

With a vehicle (``--vehicle``, ``base.vehicle``; a run directory of a floating run) the
scene is the arm mounted on it, in the run's pool, the camera on the vehicle's start; a
vehicle in dynamic positioning shows its thrusters' arrows and its set-point's ghost
(:mod:`uvms_dyn.viz.station`).

The server stops when the command ends, on Ctrl-C and on errors.
"""

from __future__ import annotations

import datetime
import sys
import time
from pathlib import Path

import numpy as np
from uvms_control import registered

from uvms_dyn.errors import InputError, SimulationInterrupted, SimulationStopped, ViewerError
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.record import write_run
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.viz.live import LiveView
from uvms_dyn.viz.playback import (
    load_playback,
    playback_from_record,
    playback_html,
    record_playback,
    write_html,
)
from uvms_dyn.viz.scene import ArmScene
from uvms_dyn.viz.server import DEFAULT_PORT, MeshcatServer
from uvms_dyn.viz.station import StationScene


def view_run(run_dir: str | Path, html: str | Path | None, speed: float | None,
             port: int = DEFAULT_PORT) -> int:
    """Replay a run directory: write ``html``, or serve the playback until Ctrl-C.

    Raises:
        RunRecordError: ``run_dir`` is not a run.
        ViewerError: meshcat is missing, no free port, or the server failed.
        InputError: ``speed`` is None (``max`` only applies to live views).
    """
    if speed is None:
        raise InputError("--speed max applies to live views; give a playback speed factor")
    playback, scene = load_playback(run_dir)
    if html is not None:
        path = write_html(html, playback_html(scene, playback, speed))
        print(f"wrote {path} (open it in a browser; it plays offline)")
        return 0
    with MeshcatServer(port=port) as server:
        scene.draw(server.visualizer)
        record_playback(server.visualizer, scene, playback, speed)
        print(f"open {server.web_url} to watch {playback.caption}", flush=True)
        print("serving the playback; press Ctrl-C to stop", flush=True)
        while server.running:
            time.sleep(0.5)
        raise ViewerError(f"meshcat server {server.web_url} exited unexpectedly")


def view_live(
    scenario: Scenario,
    controller: str | None,
    speed: float | None,
    html: str | Path | None = None,
    out: str | Path | None = None,
    force: bool = False,
    wait: bool = True,
    port: int = DEFAULT_PORT,
) -> int:
    """Simulate a scenario with one controller and draw it live.

    Args:
        scenario: The scenario.
        controller: Controller name; default: the scenario's first controller.
        speed: Simulated seconds per wall-clock second, or None (as fast as possible).
        html: Also write the run's standalone playback page here.
        out: Keep the run in this new directory.
        force: Replace an existing ``out``.
        wait: Wait for a browser before simulating.
        port: First HTTP port to try.

    Returns:
        0, or 2 when the viewer failed (the run is kept; the message says where).

    Raises:
        ScenarioError: no controller given and the scenario names none.
        ControllerError: an unknown controller.
        SimulationDiverged: the run diverged (kept when ``out`` is given).
        SimulationInterrupted: Ctrl-C during the run (the partial run is kept, in ``out``
            or a new ``runs/view-…`` directory).
        ViewerError: meshcat is missing, no free port, or the server did not start.
    """
    controller = controller or scenario.controller_names()[0]
    registered(controller)  # an unknown name fails before the server starts
    current = scenario.water.current.build()
    scene = _scene(scenario, current.velocity(0.0))
    stopped: SimulationStopped | None = None
    with MeshcatServer(port=port) as server:
        vis = server.visualizer
        scene.draw(vis)
        print(f"open {server.web_url} to watch {scenario.name} / {controller}", flush=True)
        if wait:
            print("waiting for a browser (press Ctrl-C to stop) ...", flush=True)
            server.wait_for_browser(timeout=None)
        setpoint = scenario.base.dp.setpoint.configuration if scenario.base.holding else None
        live = LiveView(scene, vis, speed=speed, current=current.velocity, setpoint=setpoint)
        try:
            record = simulate(scenario, controller, observer=live)
        except SimulationStopped as exc:
            if exc.record is None:
                raise
            stopped, record = exc, exc.record
        finally:
            live.finish()
        playback = playback_from_record(record, f"{scenario.name} / {controller}")
        failure = live.failure
        if failure is None:
            try:  # let the open page replay the run
                scene.clear_trails(vis)
                record_playback(vis, scene, playback, speed or 1.0, play=False)
            except ViewerError as exc:
                failure = exc
    if out is None and (failure is not None or isinstance(stopped, SimulationInterrupted)):
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
        out = Path("runs") / f"view-{scenario.name}-{controller}-{stamp}"
    if out is not None:
        saved = write_run(record, out, force=force)
        print(f"run kept in {saved.path}")
    if html is not None:
        path = write_html(html, playback_html(scene, playback, speed or 1.0))
        print(f"wrote {path}")
    if stopped is not None:
        raise stopped
    if failure is not None:
        print(f"uvms view: error: the viewer failed ({failure}); the simulation "
              f"completed and was kept in {out}", file=sys.stderr)
        return 2
    print(f"{scenario.name} / {controller}: {record.status}; {live.frames} frames drawn; "
          "the page can replay the run (Open Controls → Animations → play)")
    return 0


def _scene(scenario: Scenario, current: np.ndarray) -> ArmScene:
    """The scene of a scenario's arm, on its vehicle if it floats; ``current`` [m/s], (3,).

    A vehicle in dynamic positioning's is a :class:`~uvms_dyn.viz.station.StationScene`.
    """
    base = scenario.base
    if not base.floating:
        return ArmScene(scenario.system, current=current)
    kind = StationScene if base.holding else ArmScene
    return kind(scenario.system, current=current, pool=base.pool,
                vehicle_start=base.initial.configuration)  # fmt: skip

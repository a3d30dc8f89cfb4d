"""Live view: draw the arm in a running meshcat server while the simulation runs.

:class:`LiveView` is the simulator's observer (:data:`uvms_dyn.experiment.loop.Observer`):
``simulate(..., observer=LiveView(...))`` calls it at every controller sample
with ``(t, q, q_des)``, and on a floating base with the vehicle's pose as well
(``vehicle_pose=``), so that the vehicle moves with the arm and draws its trail; a vehicle in
dynamic positioning adds its thrusters' thrusts (``thrust=``), which a
:class:`~uvms_dyn.viz.station.StationScene` draws as arrows, with the ghost of the set-point
the view is given. It paces the simulation to real time × ``speed`` (or lets it run as fast
as it can) and makes at most ``fps`` frames per wall-clock second. A frame's transforms go to
the server from a background thread, which sends only what changed and skips to the newest
frame when the server is slower than the simulation, so the simulation does not wait for the
server. If the viewer fails (server gone), it logs one warning and stops
drawing; the simulation goes on and its result is kept. Call :meth:`LiveView.finish`
after the simulation (also when it fails) before using the visualizer again.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from uvms_dyn.errors import InputError, ViewerError
from uvms_dyn.viz.playback import TRAIL_PIECE_FRAMES
from uvms_dyn.viz.scene import ArmScene, send_poses, unit_pose
from uvms_dyn.viz.station import StationScene

logger = logging.getLogger(__name__)

DEFAULT_FPS = 30.0

Piece = tuple[str, int, np.ndarray]
"""A trail piece to draw: (trail name, piece index, world points [m] of shape (k, 3))."""


class _Sample(NamedTuple):
    """One observed sample (see :meth:`LiveView.__call__`)."""

    t: float
    q: np.ndarray
    q_des: np.ndarray
    vehicle_pose: np.ndarray | None
    thrust: np.ndarray | None


class _Sender:
    """Sends frames to a visualizer, inline or from a thread that keeps only the newest frame."""

    def __init__(self, scene: ArmScene, vis: Any, background: bool):
        self._scene = scene
        self._vis = vis
        self._sent: dict[str, np.ndarray] = {}
        self._poses: dict[str, np.ndarray] | None = None
        self._pieces: list[Piece] = []
        self._closing = False
        self._wake = threading.Condition()
        self.frames = 0
        self.failure: ViewerError | None = None
        self._thread: threading.Thread | None = None
        if background:
            self._thread = threading.Thread(target=self._loop, name="uvms-live-view", daemon=True)
            self._thread.start()

    def submit(self, poses: dict[str, np.ndarray] | None, pieces: list[Piece]) -> None:
        if self._thread is None:
            self._send(poses, pieces)
            return
        with self._wake:
            if poses is not None:
                self._poses = poses  # an unsent older frame is dropped
            self._pieces.extend(pieces)
            self._wake.notify()

    def close(self) -> None:
        """Send what is pending, then stop the thread."""
        if self._thread is None:
            return
        with self._wake:
            self._closing = True
            self._wake.notify()
        self._thread.join()
        self._thread = None

    def _loop(self) -> None:
        while True:
            with self._wake:
                while self._poses is None and not self._pieces and not self._closing:
                    self._wake.wait()
                poses, pieces = self._poses, self._pieces
                self._poses, self._pieces = None, []
                closing = self._closing
            self._send(poses, pieces)
            if closing:
                return

    def _send(self, poses: dict[str, np.ndarray] | None, pieces: list[Piece]) -> None:
        if self.failure is not None:
            return
        try:
            if poses is not None:
                send_poses(self._vis, poses, self._sent)
                self._sent.update(poses)
                self.frames += 1
            for trail, index, points in pieces:
                self._scene.draw_trail(self._vis, index, points, trail)
        except ViewerError as exc:
            self.failure = exc
            logger.warning("viewer stopped, the simulation goes on: %s", exc)


class LiveView:
    """Simulation observer that draws into a meshcat visualizer.

    Args:
        scene: The arm's scene; :meth:`ArmScene.draw` must have been called on ``vis``.
        vis: A ``meshcat.Visualizer`` connected to a server.
        speed: Simulated seconds per wall-clock second (e.g. 1 for real time),
            or None to run as fast as possible.
        fps: Most frames per wall-clock second.
        current: World current velocity [m/s] at a time [s], shape (3,), to
            turn the current arrow (e.g. the scenario's current model's
            ``velocity``), or None to keep the arrow still.
        setpoint: The DP's set-point in the world [x y z [m], quaternion (x, y, z, w)],
            shape (7,) (e.g. ``scenario.base.dp.setpoint.configuration``), where a
            :class:`~uvms_dyn.viz.station.StationScene` draws the vehicle's ghost; None: no
            ghost.
        background: Send from a background thread (False: send each frame
            before returning, e.g. into a command recorder).
        clock: Monotonic wall clock [s] (``time.monotonic``).
        sleep: Sleeps a number of seconds (``time.sleep``).

    Raises:
        InputError: a non-positive speed or frame rate, or a set-point that is not a pose
            (7 finite numbers, a quaternion not zero) or whose scene draws no station keeping.
    """

    def __init__(
        self,
        scene: ArmScene,
        vis: Any,
        speed: float | None = 1.0,
        fps: float = DEFAULT_FPS,
        current: Callable[[float], np.ndarray] | None = None,
        setpoint: np.ndarray | None = None,
        background: bool = True,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ):
        if speed is not None and not (np.isfinite(speed) and speed > 0.0):
            raise InputError(f"speed: expected a finite number > 0 or None, got {speed}")
        if not (np.isfinite(fps) and fps > 0.0):
            raise InputError(f"fps: expected a finite number > 0, got {fps}")
        self.scene = scene
        self.speed = speed
        self.period = 1.0 / fps
        self.current = current
        self.setpoint = None
        if setpoint is not None:
            if not isinstance(scene, StationScene):
                raise InputError("setpoint: the scene draws no station keeping; a vehicle in "
                                 "dynamic positioning is drawn in a StationScene")
            self.setpoint = unit_pose("setpoint", setpoint)
        self._clock = clock
        self._sleep = sleep
        self._sender = _Sender(scene, vis, background)
        self._start: tuple[float, float] | None = None
        self._last_frame: float | None = None
        self._latest: _Sample | None = None
        self._drawn_latest = False
        self._piece: dict[str, list[np.ndarray]] = {trail: [] for trail in scene.trails}
        self._pieces = dict.fromkeys(scene.trails, 0)

    @property
    def frames(self) -> int:
        """Frames sent to the viewer so far."""
        return self._sender.frames

    @property
    def failure(self) -> ViewerError | None:
        """The viewer error that stopped the drawing, or None."""
        return self._sender.failure

    def __call__(
        self,
        t: float,
        q: np.ndarray,
        q_des: np.ndarray,
        vehicle_pose: np.ndarray | None = None,
        thrust: np.ndarray | None = None,
    ) -> None:
        """Observe one controller sample.

        Args:
            t: Simulated time [s].
            q: Joint positions [rad], shape (nv,).
            q_des: Desired joint positions [rad], shape (nv,).
            vehicle_pose: The vehicle's body frame in the world [x y z [m], quaternion
                (x, y, z, w)], shape (7,): given on a floating base, None on a fixed one.
            thrust: Each thruster's thrust [N], shape (nt,), in the vehicle file's order:
                given in dynamic positioning (the scene a
                :class:`~uvms_dyn.viz.station.StationScene`), else None.

        Raises:
            InputError: thrusts for a scene that draws no thrusters.
        """
        if thrust is not None and not isinstance(self.scene, StationScene):
            raise InputError("thrust: the scene draws no thrusters; a vehicle in dynamic "
                             "positioning is drawn in a StationScene")
        self._latest = _Sample(
            float(t), np.array(q, dtype=float), np.array(q_des, dtype=float),
            None if vehicle_pose is None else np.array(vehicle_pose, dtype=float),
            None if thrust is None else np.array(thrust, dtype=float),
        )  # fmt: skip
        self._drawn_latest = False
        if self.failure is not None:
            return
        now = self._clock()
        if self._start is None:
            self._start = (now, float(t))
        if self.speed is not None:
            wall_start, sim_start = self._start
            due = wall_start + (float(t) - sim_start) / self.speed
            if due > now:
                self._sleep(due - now)
                now = due
        if self._last_frame is None or now - self._last_frame >= self.period:
            self._last_frame = now
            self._frame()

    def finish(self) -> None:
        """Draw the last observed sample and the trails' ends; stop the sender (call once, last)."""
        if self.failure is None and self._latest is not None and not self._drawn_latest:
            self._frame()
        ends = [(trail, self._pieces[trail], np.array(points))
                for trail, points in self._piece.items() if len(points) >= 2]  # fmt: skip
        if ends:
            self._sender.submit(None, ends)
        self._sender.close()

    def _frame(self) -> None:
        if self._latest is None:
            return
        t, q, q_des, vehicle_pose, thrust = self._latest
        self._drawn_latest = True
        if isinstance(self.scene, StationScene):
            poses = self.scene.poses(q, q_des, vehicle_pose=vehicle_pose, thrust=thrust,
                                     setpoint=self.setpoint)  # fmt: skip
        else:
            poses = self.scene.poses(q, q_des, vehicle_pose=vehicle_pose)
        if self.current is not None:
            poses.update(self.scene.current_arrow(self.current(t)))
        pieces = []
        for trail, point in self.scene.trail_points(q, vehicle_pose).items():
            piece = self._piece[trail]
            piece.append(point)
            if len(piece) > TRAIL_PIECE_FRAMES:
                pieces.append((trail, self._pieces[trail], np.array(piece)))
                self._pieces[trail] += 1
                self._piece[trail] = [piece[-1]]
        self._sender.submit(poses, pieces)

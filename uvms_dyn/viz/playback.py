"""Recorded playback: a meshcat animation of a motion, and the standalone page that plays it.

A :class:`Playback` holds plain arrays (times, configurations, desired
configurations, optionally the vehicle's poses, the current and per-link forces, and of a
vehicle in dynamic positioning its thrusters' thrusts and its set-point); build one with
:func:`make_playback`, from a run record with :func:`playback_from_record`, or read a run
directory and its scene with :func:`load_playback`.
:func:`record_playback` resamples it at up to ``rate`` frames per simulated
second and turns the scene's node transforms into meshcat keyframes (the
browser interpolates between them), so the page plays at real time × ``speed``
with the trails (the claw tip's, and the vehicle origin's on a floating base) growing
as the arm and the vehicle move; a vehicle in DP's thrust arrows and set-point ghost
(:class:`~uvms_dyn.viz.station.StationScene`) follow the recorded thrusts and set-points.
:func:`playback_html`
returns a page that plays from ``file://`` with no server
(:func:`uvms_dyn.viz.backend.standalone_html`); :func:`write_run_html` writes it for a
run directory, and :func:`playback_page` (the one call of ``uvms run … --html`` and
``uvms reproduce``) turns a viewer failure into a line of the log.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from uvms_dyn import assets
from uvms_dyn.errors import InputError, ModelError, RunRecordError, UvmsError, ViewerError
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.system import mount_arm, placement_matrix
from uvms_dyn.plant.urdf import load_arm
from uvms_dyn.plant.vehicle_urdf import load_vehicle
from uvms_dyn.viz.backend import CommandRecorder, import_meshcat, standalone_html
from uvms_dyn.viz.scene import ArmScene, send_poses
from uvms_dyn.viz.station import StationScene

DEFAULT_RATE = 30.0
DEFAULT_MAX_FRAMES = 3000
#: Frames per trail piece; a piece grows from its first point while the arm draws it.
TRAIL_PIECE_FRAMES = 10
_DECIMALS = 6


@dataclass(frozen=True)
class Playback:
    """A motion to replay (validated by :func:`make_playback`).

    Attributes:
        t: Sample times [s], strictly increasing, shape (N,).
        q: Joint positions [rad], shape (N, nv).
        q_des: Desired joint positions [rad] (the ghost arm), shape (N, nv), or None.
        current: Water current in the world frame [m/s], shape (N, 3), or None
            for the scene's constant current.
        link_forces: Link name → hydrodynamic force on it in the world frame
            [N], shape (N, 3); links left out have no arrow.
        caption: One line shown on the page (scenario, controller, status).
        vehicle_pose: The vehicle's body frame in the world, [x y z [m], quaternion
            (x, y, z, w)], shape (N, 7), for an arm on a vehicle; None on a fixed base.
        thrust: Each thruster's thrust [N], shape (N, nt), in the vehicle file's order, for
            a vehicle in dynamic positioning; None without.
        dp_setpoint: The DP's set-point in the world [x y z [m], quaternion (x, y, z, w)],
            shape (N, 7), for a vehicle in dynamic positioning; None without.
    """

    t: np.ndarray
    q: np.ndarray
    q_des: np.ndarray | None = None
    current: np.ndarray | None = None
    link_forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    caption: str = ""
    vehicle_pose: np.ndarray | None = None
    thrust: np.ndarray | None = None
    dp_setpoint: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.t[-1] - self.t[0])


def _floats(name: str, value: Any) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers, got {type(value).__name__} ({exc})") from None


def _samples(name: str, value: Any, count: int, width: int | None) -> np.ndarray:
    array = _floats(name, value)
    expected = (count,) if width is None else (count, width)
    if array.shape != expected:
        raise InputError(f"{name}: expected shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        row = int(np.flatnonzero(~np.isfinite(array.reshape(count, -1)).all(axis=1))[0])
        raise InputError(f"{name}: non-finite value in sample {row}")
    return array


def make_playback(
    t: Any,
    q: Any,
    q_des: Any = None,
    current: Any = None,
    link_forces: Mapping[str, Any] | None = None,
    caption: str = "",
    vehicle_pose: Any = None,
    thrust: Any = None,
    dp_setpoint: Any = None,
) -> Playback:
    """Validate arrays into a :class:`Playback`.

    Args:
        t: Sample times [s], strictly increasing, shape (N,), N ≥ 1.
        q: Joint positions [rad], shape (N, nv).
        q_des: Desired joint positions [rad], shape (N, nv), or None (no ghost).
        current: World current velocity [m/s], shape (N, 3), or None.
        link_forces: Link name → world force [N], shape (N, 3).
        caption: One line shown on the page.
        vehicle_pose: The vehicle's poses in the world [x y z [m], quaternion (x, y, z,
            w)], shape (N, 7), or None (a fixed base). Quaternions are normalised when drawn.
        thrust: Each thruster's thrust [N], shape (N, nt), or None (no DP); needs
            ``vehicle_pose`` and ``dp_setpoint``.
        dp_setpoint: The DP's set-point in the world [x y z [m], quaternion (x, y, z, w)],
            shape (N, 7), or None (no DP); needs ``thrust``.

    Raises:
        InputError: a wrong shape, a non-finite value, times not increasing, or thrusts
            without the vehicle's poses or without the set-point (or the set-point alone).
    """
    times = _floats("t", t)
    if times.ndim != 1 or times.size == 0:
        raise InputError(f"t: expected a non-empty 1-D array of times [s], got shape {times.shape}")
    count = times.size
    times = _samples("t", times, count, None)
    if np.any(np.diff(times) <= 0.0):
        index = int(np.flatnonzero(np.diff(times) <= 0.0)[0])
        raise InputError(f"t: times must increase; t[{index + 1}] = {times[index + 1]} "
                         f"after t[{index}] = {times[index]}")
    positions = _floats("q", q)
    if positions.ndim != 2:
        raise InputError(f"q: expected shape ({count}, nv), got {positions.shape}")
    nv = positions.shape[1]
    forces = {
        str(link): _samples(f"link_forces[{link!r}]", value, count, 3)
        for link, value in (link_forces or {}).items()
    }
    given = {"thrust": thrust, "dp_setpoint": dp_setpoint, "vehicle_pose": vehicle_pose}
    if thrust is not None or dp_setpoint is not None:
        missing = [name for name, value in given.items() if value is None]
        if missing:
            raise InputError(f"{', '.join(missing)}: a vehicle in dynamic positioning needs "
                             "thrust, dp_setpoint and vehicle_pose")
    thrusts = None
    if thrust is not None:
        thrusts = _floats("thrust", thrust)
        if thrusts.ndim != 2:
            raise InputError(f"thrust: expected shape ({count}, nt), got {thrusts.shape}")
        thrusts = _samples("thrust", thrusts, count, thrusts.shape[1])
    return Playback(
        t=times,
        q=_samples("q", positions, count, nv),
        q_des=None if q_des is None else _samples("q_des", q_des, count, nv),
        current=None if current is None else _samples("current", current, count, 3),
        link_forces=forces,
        caption=caption,
        vehicle_pose=None if vehicle_pose is None else _samples("vehicle_pose", vehicle_pose,
                                                                count, 7),
        thrust=thrusts,
        dp_setpoint=None if dp_setpoint is None else _samples("dp_setpoint", dp_setpoint,
                                                              count, 7),
    )


def playback_from_record(record: Any, where: str = "run") -> Playback:
    """The playback of a run record (:class:`uvms_dyn.experiment.record.RunRecord`).

    A diverged run is replayed up to its last finite sample. The current is
    rebuilt from the run's scenario (``water.current``), so that the arrow
    turns as it did in the simulation. A floating run's playback holds the vehicle's
    poses, and its caption says how far the vehicle's origin got from its start; a run in
    dynamic positioning's holds the thrusts and the set-points too, and its caption says
    how far the origin got from the set-point's.

    Args:
        record: The run.
        where: The run's name in error messages (e.g. its directory).

    Raises:
        RunRecordError: no finite sample, or a current that cannot be rebuilt.
    """
    from uvms_dyn.plant.water import make_current

    finite = np.isfinite(record.q).all(axis=1) & np.isfinite(record.q_des).all(axis=1)
    for array in (record.vehicle_pose, record.thrust, record.dp_setpoint):
        if array is not None:
            finite &= np.isfinite(array).all(axis=1)
    count = int(np.argmin(finite)) if not finite.all() else finite.size
    if count == 0:
        raise RunRecordError(f"{where}: no sample with a finite configuration to replay")
    current_table = dict(record.scenario.get("water", {}).get("current", {}))
    current = None
    if current_table:
        model_name = str(current_table.pop("model", "constant"))
        try:
            model = make_current(model_name, current_table)
        except UvmsError as exc:
            raise RunRecordError(f"{where}: scenario water.current: {exc}") from None
        current = np.array([model.velocity(float(time)) for time in record.t[:count]])
    status = record.status if count == record.samples else (
        f"{record.status} (replayed up to t = {record.t[count - 1]:.3f} s)"
    )
    caption = f"{record.scenario_name} · {record.controller} · {status}"
    poses = thrust = setpoint = None
    if record.floating:
        poses = record.vehicle_pose[:count]
        drift = float(np.max(np.linalg.norm(poses[:, :3] - poses[0, :3], axis=1)))
        caption += f" · vehicle drift up to {drift:.3f} m"
        if record.thrust is not None:
            thrust, setpoint = record.thrust[:count], record.dp_setpoint[:count]
            error = float(np.max(np.linalg.norm(poses[:, :3] - setpoint[:, :3], axis=1)))
            caption += f" · off its set-point up to {error:.3f} m"
    return make_playback(
        record.t[:count], record.q[:count], record.q_des[:count], current,
        caption=caption, vehicle_pose=poses, thrust=thrust, dp_setpoint=setpoint,
    )


def load_playback(run_dir: str | Path) -> tuple[Playback, ArmScene]:
    """Read a run directory (see :mod:`uvms_dyn.experiment.record`) for playback.

    Returns:
        The playback (see :func:`playback_from_record`) and the scene of the arm the run
        used (the URDF named by the run's scenario); on a floating run that arm is
        mounted on the run's vehicle (``base.vehicle``, ``base.mount``), in the run's pool
        (``base.pool``), the camera on the vehicle's first recorded pose; on a run in
        dynamic positioning the scene is a :class:`~uvms_dyn.viz.station.StationScene`.

    Raises:
        RunRecordError: not a run directory, missing or malformed fields, no
            finite sample, an arm, vehicle, pool or current that cannot be rebuilt, or
            thrusts of another number of thrusters than the vehicle's.
    """
    from uvms_dyn.experiment.record import load_run

    record = load_run(run_dir)
    where = Path(run_dir)
    arm_file = record.scenario.get("arm", {}).get("urdf") or None
    try:
        arm = load_arm(arm_file)
    except UvmsError as exc:
        raise RunRecordError(f"{where / 'scenario.toml'}: arm.urdf: {exc}") from None
    names = tuple(str(name) for name in record.joint_names)
    if names != arm.joint_names:
        raise RunRecordError(f"{where / 'trajectory.npz'}: joint_names {list(names)} differ from "
                             f"the joints of {arm.path}: {list(arm.joint_names)}")
    playback = playback_from_record(record, str(where))
    if playback.vehicle_pose is None:
        return playback, ArmScene(arm)
    base = record.scenario.get("base", {})
    place = {"pool": base.get("pool"), "vehicle_start": playback.vehicle_pose[0]}
    try:
        system = _mounted(arm, base)
        if playback.thrust is None:
            return playback, ArmScene(system, **place)
        scene = StationScene(system, **place)
    except UvmsError as exc:
        raise RunRecordError(f"{where / 'scenario.toml'}: base: {exc}") from None
    if playback.thrust.shape[1] != len(scene.thrusters):
        raise RunRecordError(f"{where / 'trajectory.npz'}: thrust has {playback.thrust.shape[1]} "
                             f"columns; the vehicle {scene.vehicle.name!r} "
                             f"({scene.vehicle.path}) has {len(scene.thrusters)} thrusters")
    return playback, scene


def _mounted(arm: ArmModel, base: Mapping[str, Any]) -> ArmModel:
    """The arm on the vehicle of a run's ``[base]`` table, at its mount.

    Raises:
        ModelError: no vehicle named, a mount that is not two triples of numbers, or a
            vehicle that cannot be loaded or mounted.
    """
    if not base.get("vehicle"):
        raise ModelError("the run recorded a vehicle's poses but base.vehicle names none")
    mount = base.get("mount", {})
    try:
        placement = None if not mount else placement_matrix(mount["xyz"], mount["rpy"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelError(f"mount: expected xyz [m] and rpy [rad], three numbers each, got "
                         f"{mount!r} ({exc})") from None
    return mount_arm(arm, load_vehicle(assets.vehicle_path(base["vehicle"])), placement)


def frame_times(playback: Playback, rate: float, max_frames: int) -> np.ndarray:
    """Times of the animation's frames [s]: every 1/rate s, at most ``max_frames`` + 1 frames.

    The last frame is the last sample's time; a single sample gives one frame.
    """
    if rate <= 0.0 or not np.isfinite(rate) or max_frames < 1:
        raise InputError(
            f"rate: expected > 0 frames/s and max_frames >= 1, got {rate}, {max_frames}"
        )
    duration = playback.duration
    count = int(np.ceil(duration * min(rate, max_frames / duration))) if duration > 0 else 0
    return np.linspace(playback.t[0], playback.t[-1], count + 1)


def _resample(t: np.ndarray, values: np.ndarray, times: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(times, t, values[:, j]) for j in range(values.shape[1])])


def _continuous(quaternion: np.ndarray) -> np.ndarray:
    """Quaternions (K, 4) with signs flipped so that each lies on the side of the one before."""
    flips = np.cumprod(np.where(np.sum(quaternion[1:] * quaternion[:-1], axis=1) < 0, -1.0, 1.0))
    out = quaternion.copy()
    out[1:] *= flips[:, None]
    return out


def _resample_poses(t: np.ndarray, poses: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Poses [x y z, qx qy qz qw] (N, 7) at ``times`` (K,), shape (K, 7).

    Positions and quaternions are interpolated linearly (the scene normalises), the
    quaternions made continuous first.
    """
    return _resample(t, np.column_stack([poses[:, :3], _continuous(poses[:, 3:])]), times)


def _keyframes(values: np.ndarray, frames: np.ndarray) -> tuple[list[float], list[list[float]]]:
    """Frames and values with the inner samples of constant runs dropped (shape (K, d))."""
    same_as_previous = np.zeros(len(values), dtype=bool)
    same_as_previous[1:] = np.all(values[1:] == values[:-1], axis=1)
    same_as_next = np.zeros(len(values), dtype=bool)
    same_as_next[:-1] = same_as_previous[1:]
    keep = ~(same_as_previous & same_as_next)
    return frames[keep].tolist(), values[keep].tolist()


def _decompose(matrices: np.ndarray) -> dict[str, np.ndarray]:
    """Position (K, 3), quaternion [x, y, z, w] (K, 4) and scale (K, 3) of transforms (K, 4, 4)."""
    scale = np.linalg.norm(matrices[:, :3, :3], axis=1)
    rotation = matrices[:, :3, :3] / scale[:, None, :]
    # Keep the sign continuous so that the browser interpolates the short way.
    quaternion = _continuous(Rotation.from_matrix(rotation).as_quat())
    return {
        "position": np.round(matrices[:, :3, 3], _DECIMALS),
        "quaternion": np.round(quaternion, _DECIMALS),
        "scale": np.round(scale, _DECIMALS),
    }


_JS_TYPES = {"position": "vector3", "quaternion": "quaternion", "scale": "vector3"}


def _piece_transform(start: np.ndarray, scale: float) -> np.ndarray:
    """Transform that scales a trail piece by ``scale`` about its first point ``start``."""
    matrix = np.diag([scale, scale, scale, 1.0])
    matrix[:3, 3] = (1.0 - scale) * start
    return matrix


def record_playback(
    vis: Any,
    scene: ArmScene,
    playback: Playback,
    speed: float = 1.0,
    rate: float = DEFAULT_RATE,
    max_frames: int = DEFAULT_MAX_FRAMES,
    play: bool = True,
) -> np.ndarray:
    """Send a playback to a visualizer: first poses, trail pieces and the animation.

    Every frame's transforms come from the system configuration at the frame's time
    (:meth:`ArmScene.poses`): the joint angles, after the vehicle's pose on a floating
    base; in dynamic positioning with the thrusts and the set-point
    (:meth:`StationScene.poses <uvms_dyn.viz.station.StationScene.poses>`), resampled
    linearly like the rest. Each trail of the scene (:attr:`ArmScene.trails`) is drawn
    whole, in pieces of :data:`TRAIL_PIECE_FRAMES` frames, each growing from its first
    point while its frames play.

    Args:
        vis: A ``meshcat.Visualizer`` on which ``scene.draw`` was called.
        scene: The scene of the playback's arm (on its vehicle, if the playback has
            vehicle poses; a :class:`~uvms_dyn.viz.station.StationScene` if it has thrusts).
        playback: The motion.
        speed: Simulated seconds per second of playback (> 0).
        rate: Frames per simulated second (fewer for long runs, see ``max_frames``).
        max_frames: Most frames in the animation.
        play: Start playing as soon as a browser shows it.

    Returns:
        The frame times [s], shape (K,).

    Raises:
        InputError: a non-positive speed or rate, or a playback whose shapes
            do not fit the scene's arm (or that has vehicle poses where the scene has
            no vehicle, or none where it has one; or thrusts where the scene draws none,
            or of another number of thrusters).
    """
    if not (np.isfinite(speed) and speed > 0.0):
        raise InputError(f"speed: expected a finite number > 0, got {speed}")
    nv = scene.arm.nv
    if playback.q.shape[1] != nv:
        raise InputError(f"playback q has {playback.q.shape[1]} joints per sample; "
                         f"the arm {scene.arm.name!r} has {nv}")
    if playback.thrust is not None:
        if not isinstance(scene, StationScene):
            raise InputError("playback thrust: the scene draws no thrusters; draw a vehicle "
                             "in dynamic positioning in a StationScene")
        if playback.thrust.shape[1] != len(scene.thrusters):
            raise InputError(f"playback thrust has {playback.thrust.shape[1]} thrusters per "
                             f"sample; the vehicle {scene.vehicle.name!r} has "
                             f"{len(scene.thrusters)}")
    mc = import_meshcat()
    times = frame_times(playback, rate, max_frames)
    q = _resample(playback.t, playback.q, times)
    q_des = None if playback.q_des is None else _resample(playback.t, playback.q_des, times)
    forces = {link: _resample(playback.t, f, times) for link, f in playback.link_forces.items()}
    poses = [None] * times.size if playback.vehicle_pose is None else list(
        _resample_poses(playback.t, playback.vehicle_pose, times)
    )
    thrust, setpoint = playback.thrust, playback.dp_setpoint  # both or neither
    station = {} if thrust is None or setpoint is None else {
        "thrust": _resample(playback.t, thrust, times),
        "setpoint": _resample_poses(playback.t, setpoint, times),
    }
    frames = [
        scene.poses(
            q[k],
            None if q_des is None else q_des[k],
            {link: force[k] for link, force in forces.items()},
            vehicle_pose=poses[k],
            **{name: values[k] for name, values in station.items()},
        )
        for k in range(times.size)
    ]
    if playback.current is not None:
        current = _resample(playback.t, playback.current, times)
        for frame, velocity in zip(frames, current, strict=True):
            frame.update(scene.current_arrow(velocity))
    send_poses(vis, frames[0])
    if times.size < 2:
        return times
    # Frame k shows time times[k]; the clip runs at `fps` frames per second.
    frame_numbers = np.arange(times.size, dtype=float)
    fps = (times.size - 1) / (times[-1] - times[0]) * speed
    animation = mc.animation.Animation(default_framerate=fps)
    for path in frames[0]:
        matrices = np.array([frame[path] for frame in frames])
        _add_clip(mc, vis, animation, path, matrices, frame_numbers, fps)
    points = [scene.trail_points(qk, pose) for qk, pose in zip(q, poses, strict=True)]
    for trail in scene.trails:
        path = np.array([point[trail] for point in points])
        for index, start in enumerate(range(0, times.size - 1, TRAIL_PIECE_FRAMES)):
            stop = min(start + TRAIL_PIECE_FRAMES, times.size - 1)
            scene.draw_trail(vis, index, path[start:stop + 1], trail)
            growth = np.array([_piece_transform(path[start], 1e-6),
                               _piece_transform(path[start], 1.0)])  # fmt: skip
            _add_clip(mc, vis, animation, scene.trail_path(index, trail), growth,
                      frame_numbers[[start, stop]], fps)
    vis.set_animation(animation, play=play, repetitions=1)
    return times


def _add_clip(mc: Any, vis: Any, animation: Any, path: str, matrices: np.ndarray,
              frame_numbers: np.ndarray, fps: float) -> None:
    """Add keyframe tracks for the parts of a node's transform that change."""
    clip = mc.animation.AnimationClip(fps=fps)
    for name, values in _decompose(matrices).items():
        if np.all(values == values[0]):
            continue
        keys, kept = _keyframes(values, frame_numbers)
        clip.tracks[name] = mc.animation.AnimationTrack(name, _JS_TYPES[name], keys, kept)
    if clip.tracks:
        animation.clips[vis[path].path] = clip


def playback_html(
    scene: ArmScene,
    playback: Playback,
    speed: float = 1.0,
    rate: float = DEFAULT_RATE,
    max_frames: int = DEFAULT_MAX_FRAMES,
) -> str:
    """Return a standalone page that plays ``playback`` offline (see :func:`record_playback`)."""
    recorder = CommandRecorder()
    vis = import_meshcat().meshcat.Visualizer(window=recorder)
    scene.draw(vis)
    times = record_playback(vis, scene, playback, speed, rate, max_frames, play=True)
    return standalone_html(
        recorder.commands, playback.caption or scene.arm.name, animated=times.size > 1,
        t0=float(times[0]), speed=speed,
    )


def write_html(path: str | Path, html: str) -> Path:
    """Write a page to ``path`` (parent folders created); return the path.

    Raises:
        ViewerError: the file cannot be written.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(html, encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"{target}: cannot write the page: {exc}") from None
    return target


def write_run_html(run_dir: str | Path, html_path: str | Path, speed: float = 1.0) -> Path:
    """Write the standalone playback page of a run directory; return its path.

    Raises:
        RunRecordError: ``run_dir`` is not a readable run.
        ViewerError: meshcat is missing or the page cannot be written.
    """
    playback, scene = load_playback(run_dir)
    return write_html(html_path, playback_html(scene, playback, speed))


def playback_page(run_dir: Path) -> str:
    """Write ``run_dir/playback.html`` (:func:`write_run_html`) and say what happened.

    A viewer failure (e.g. meshcat missing) is reported in the returned line and the run
    directory is kept as it is.

    Returns:
        One line for the log: the page's path, or why there is none.
    """
    try:
        return f"playback page {write_run_html(run_dir, run_dir / 'playback.html')}"
    except ViewerError as exc:
        return f"no playback page ({exc})"

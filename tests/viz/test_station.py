"""A vehicle in dynamic positioning in the viewer: thrust arrows and the set-point's ghost.

Against the vehicle file (each arrow from its thruster's position along ±d, |f| times the
scale, in its sign's colour, riding the vehicle's node) and Pinocchio (the ghost's shapes
where the system model places the vehicle's geometry at the set-point); against a DP run's
record (the playback's keyframes, the live view as the simulator's observer); and a DP run's
standalone page in a real headless Chromium (the arrows' colours where their thrusters
project, the ghost where only it is).
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from tests.support import headless
from tests.support.vehicles import system_by_name
from tests.viz.render import (
    assert_arm_drawn,
    colour_mask,
    footprint,
    hull_surface,
    pose_matrix,
    project,
)
from uvms_dyn.errors import InputError
from uvms_dyn.viz import (
    ArmScene,
    LiveView,
    StationScene,
    load_playback,
    make_playback,
    playback_from_record,
    record_playback,
)
from uvms_dyn.viz import station as station_module
from uvms_dyn.viz.backend import CommandRecorder, import_meshcat
from uvms_dyn.viz.playback import write_run_html
from uvms_dyn.viz.scene import GHOST_INFLATE, HIDDEN, VEHICLE_PATH

needs_chromium = pytest.mark.skipif(
    headless.chromium() is None,
    reason="chromium is not installed (.ci/run installs Debian's chromium with apt-get)",
)
SETPOINT = ['base.dp.setpoint.xyz=[0.4, -0.3, 0.1]', "base.dp.setpoint.rpy=[0.0, 0.0, 0.3]"]
"""dp_station with the set-point 0.51 m from the start: the thrusters push hard at once."""


def rgb(color: int) -> tuple[float, float, float]:
    return tuple(((color >> shift) & 0xFF) / 255 for shift in (16, 8, 0))


FORWARD_RGB, REVERSE_RGB = rgb(station_module.FORWARD_COLOR), rgb(station_module.REVERSE_COLOR)


@pytest.fixture(scope="module")
def uvic1():
    return system_by_name("uvic1")


@pytest.fixture(scope="module")
def dp_run(tmp_path_factory):
    """1.2 s of dp_station, the set-point 0.51 m away: thrusts of 5 to 60 N."""
    from uvms_dyn.experiment.loop import simulate
    from uvms_dyn.experiment.record import write_run
    from uvms_dyn.experiment.scenario import load_scenario, with_duration

    scenario = with_duration(load_scenario("dp_station", SETPOINT), 1.2)
    record = simulate(scenario, "pid", progress=False)
    return write_run(record, tmp_path_factory.mktemp("runs") / "dp")


def recording_visualizer():
    recorder = CommandRecorder()
    return import_meshcat().meshcat.Visualizer(window=recorder), recorder


def decoded(recorder):
    unpack = import_meshcat().umsgpack.unpackb
    return [unpack(command) for command in recorder.commands]


def matrix_of(command) -> np.ndarray:
    return np.array(command["matrix"]).reshape(4, 4).T


def arrow_ends(shaft: np.ndarray, head: np.ndarray, head_length: float):
    """Tail and tip [m], shape (3,) each, of an arrow drawn with a shaft and a head transform."""
    tail = shaft[:3, 3] - 0.5 * shaft[:3, 1]  # a unit-height cylinder centred on its node
    tip = head[:3, 3] + 0.5 * head_length * head[:3, 1]  # a cone of height head_length
    return tail, tip


def random_pose(rng) -> np.ndarray:
    return np.concatenate([rng.uniform(-1.0, 1.0, 3),
                           pin.Quaternion(pin.exp3(rng.uniform(-1.0, 1.0, 3))).coeffs()])


# --------------------------------------------------------------------------- the scene


def test_the_scale_makes_a_full_thrust_two_hull_lengths(uvic1):
    scene = StationScene(uvic1)
    assert scene.hull_length == pytest.approx(1.8, abs=1e-12)  # the capsule, 1.3 m + 2 × 0.25
    assert scene.full_thrust == 100.0
    assert scene.thrust_scale == pytest.approx(0.036, abs=1e-15)
    rov = StationScene(system_by_name("bluerov2_heavy"))
    assert rov.hull_length == pytest.approx(0.457, abs=1e-12)  # its frame box
    assert rov.thrust_scale == pytest.approx(2 * 0.457 / 51.4, rel=1e-12)
    assert [t.name for t in scene.thrusters] == [t.name for t in uvic1.vehicle.thrusters]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_arrow_is_the_force_of_its_thrust_on_the_vehicle(uvic1, seed):
    rng = np.random.default_rng(seed)
    scene = StationScene(uvic1)
    thrust = rng.uniform(-75.0, 100.0, 8)
    thrust[:2] = [0.0, 0.5]  # no thrust; one shorter than twice the head (1.8 cm)
    pose = random_pose(rng)
    poses = scene.poses(np.zeros(5), vehicle_pose=pose, thrust=thrust)
    body = poses[VEHICLE_PATH]
    np.testing.assert_allclose(body, pose_matrix(pose), atol=1e-12)
    for thruster, force in zip(uvic1.vehicle.thrusters, thrust, strict=True):
        for sign, side in (("forward", 1.0), ("reverse", -1.0)):
            path = scene.arrow_path(thruster.name, sign)
            assert path.startswith(f"{VEHICLE_PATH}/")  # it rides the vehicle's node
            shaft, head = (body @ poses[f"{path}/{part}"] for part in ("shaft", "head"))
            tail, tip = arrow_ends(shaft, head, scene.head_length)
            np.testing.assert_allclose(tail, body[:3, :3] @ thruster.position + pose[:3],
                                       atol=1e-12)  # fmt: skip
            length = scene.thrust_scale * max(side * force, 0.0)
            if length == 0.0:  # collapsed on the thruster: nothing to see
                assert np.abs(shaft[:3, :3]).max() < 2e-6 and np.abs(head[:3, :3]).max() < 2e-6
                continue
            np.testing.assert_allclose(tip - tail, length * side * body[:3, :3]
                                       @ thruster.direction, atol=1e-12)  # fmt: skip
            # full-size radii from twice the head's length on, scaled down below
            radius = min(1.0, length / (2 * scene.head_length))
            np.testing.assert_allclose(np.linalg.norm(shaft[:3, [0, 2]], axis=0), radius,
                                       rtol=1e-12)  # fmt: skip


def test_the_arrows_colours_say_the_sign_and_show_through_the_hull(uvic1):
    scene = StationScene(uvic1)
    vis, recorder = recording_visualizer()
    scene.draw(vis)
    objects = {c["path"]: c["object"] for c in decoded(recorder) if c["type"] == "set_object"}
    transforms = {c["path"]: matrix_of(c) for c in decoded(recorder)
                  if c["type"] == "set_transform"}  # fmt: skip
    for thruster in uvic1.vehicle.thrusters:
        for sign, color in (("forward", station_module.FORWARD_COLOR),
                            ("reverse", station_module.REVERSE_COLOR)):  # fmt: skip
            for part in ("shaft", "head"):
                path = f"{scene.arrow_path(thruster.name, sign)}/{part}"
                (material,) = objects[path]["materials"]
                assert material["color"] == color and material.get("transparent") is not True
                (xray,) = objects[f"{path}/xray"]["materials"]
                assert xray["color"] == color and xray["depthTest"] is False
                assert xray["opacity"] == station_module.XRAY_OPACITY
                assert np.abs(transforms[path][:3, :3]).max() < 2e-6  # drawn collapsed
    np.testing.assert_array_equal(transforms[station_module.SETPOINT_PATH], HIDDEN)


def test_the_ghost_is_the_vehicle_at_the_set_point(uvic1):
    rng = np.random.default_rng(7)
    scene = StationScene(uvic1)
    setpoint, pose = random_pose(rng), random_pose(rng)
    q = rng.uniform(uvic1.model.lowerPositionLimit[7:], uvic1.model.upperPositionLimit[7:])
    unnormalised = np.concatenate([setpoint[:3], 2.0 * setpoint[3:]])
    poses = scene.poses(q, vehicle_pose=pose, setpoint=unnormalised)
    ghost = poses[station_module.SETPOINT_PATH]
    np.testing.assert_allclose(ghost, pose_matrix(setpoint), atol=1e-12)
    np.testing.assert_array_equal(
        scene.poses(q, vehicle_pose=pose)[station_module.SETPOINT_PATH], HIDDEN)
    vis, recorder = recording_visualizer()
    scene.draw(vis)
    local = {c["path"]: matrix_of(c) for c in decoded(recorder) if c["type"] == "set_transform"}
    # Pinocchio places the vehicle's geometry with the vehicle at the set-point
    data = pin.GeometryData(uvic1.visual_model)
    pin.updateGeometryPlacements(uvic1.model, uvic1.create_data(), uvic1.visual_model, data,
                                 np.concatenate([setpoint, q]))  # fmt: skip
    drawn = set()
    for index, geometry_object in enumerate(uvic1.visual_model.geometryObjects):
        path = f"{station_module.SETPOINT_PATH}/{geometry_object.name}"
        if geometry_object.parentJoint != 1 or not geometry_object.name.startswith("uvic1/"):
            assert path not in local  # neither the arm nor its base
            continue
        drawn.add(geometry_object.name)
        world = ghost @ local[path]
        np.testing.assert_allclose(world[:3, 3], data.oMg[index].translation, atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(world[:3, :3]), GHOST_INFLATE**3, rtol=1e-12)
    assert len(drawn) == 12


def test_a_station_scene_refuses_what_holds_no_station(uvic1):
    scene = StationScene(uvic1)
    from uvms_dyn import load_arm

    with pytest.raises(InputError, match="a fixed base holds no station"):
        StationScene(load_arm())
    with pytest.raises(InputError, match=r"vehicle 'bare_base' .* has no thrusters"):
        StationScene(system_by_name("bare_base"))
    pose = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    with pytest.raises(InputError, match=r"thrust: expected shape \(8,\), got shape \(6,\)"):
        scene.poses(np.zeros(5), vehicle_pose=pose, thrust=np.zeros(6))
    with pytest.raises(InputError, match=r"setpoint: the quaternion .* has no direction"):
        scene.poses(np.zeros(5), vehicle_pose=pose, setpoint=np.zeros(7))
    with pytest.raises(InputError, match="thrust, dp_setpoint and vehicle_pose"):
        make_playback([0.0, 1.0], np.zeros((2, 5)), vehicle_pose=np.tile(pose, (2, 1)),
                      thrust=np.zeros((2, 8)))  # fmt: skip
    with pytest.raises(InputError, match=r"^vehicle_pose: a vehicle in dynamic positioning"):
        make_playback([0.0, 1.0], np.zeros((2, 5)), thrust=np.zeros((2, 8)),
                      dp_setpoint=np.tile(pose, (2, 1)))  # fmt: skip
    held = make_playback([0.0, 1.0], np.zeros((2, 5)), vehicle_pose=np.tile(pose, (2, 1)),
                         thrust=np.zeros((2, 8)), dp_setpoint=np.tile(pose, (2, 1)))  # fmt: skip
    vis, _ = recording_visualizer()
    passive = ArmScene(uvic1)
    with pytest.raises(InputError, match="playback thrust: the scene draws no thrusters"):
        record_playback(vis, passive, held)
    with pytest.raises(InputError, match="thrust has 6 thrusters per sample; the vehicle "
                       "'uvic1' has 8"):  # fmt: skip
        record_playback(vis, scene, make_playback(
            [0.0, 1.0], np.zeros((2, 5)), vehicle_pose=np.tile(pose, (2, 1)),
            thrust=np.zeros((2, 6)), dp_setpoint=np.tile(pose, (2, 1))))  # fmt: skip
    with pytest.raises(InputError, match="setpoint: the scene draws no station keeping"):
        LiveView(passive, vis, setpoint=pose)
    with pytest.raises(InputError, match="thrust: the scene draws no thrusters"):
        LiveView(passive, vis, background=False)(0.0, np.zeros(5), np.zeros(5), pose,
                                                 thrust=np.zeros(8))  # fmt: skip


# --------------------------------------------------------------------------- playback


def animation_clips(recorder) -> dict:
    (command,) = [c for c in decoded(recorder) if c["type"] == "set_animation"]
    return {entry["path"]: entry["clip"] for entry in command["animations"]}


def track(clip, name: str) -> dict[int, np.ndarray]:
    found = [t for t in clip["tracks"] if t["name"] == name]
    return {int(key["time"]): np.array(key["value"]) for t in found for key in t["keys"]}


def at_frames(clip, name: str, frames: int, initial: np.ndarray) -> np.ndarray:
    """A track's value at every frame (K, d), as the browser interpolates its keyframes.

    A node without the track keeps ``initial`` (the transform sent before the animation).
    """
    keys = {} if clip is None else track(clip, name)
    if not keys:
        return np.tile(initial, (frames, 1))
    times = sorted(keys)
    values = np.array([keys[time] for time in times])
    return np.column_stack([np.interp(np.arange(frames), times, values[:, j])
                            for j in range(values.shape[1])])  # fmt: skip


def test_playback_arrows_follow_the_recorded_thrust(dp_run):
    record = dp_run
    assert record.thrust.shape == (record.samples, 8)
    playback, scene = load_playback(record.path)
    assert isinstance(scene, StationScene)
    np.testing.assert_array_equal(playback.thrust, record.thrust)
    np.testing.assert_array_equal(playback.dp_setpoint, record.dp_setpoint)
    error = np.linalg.norm(record.vehicle_pose[:, :3] - record.dp_setpoint[:, :3], axis=1).max()
    assert error == pytest.approx(0.51, abs=0.01)
    assert playback.caption.endswith(f" · off its set-point up to {error:.3f} m")
    vis, recorder = recording_visualizer()
    scene.draw(vis)
    times = record_playback(vis, scene, playback, rate=10.0)
    samples = np.searchsorted(record.t, times - 1e-9)  # frame k shows sample 10 k
    np.testing.assert_allclose(record.t[samples], times, atol=1e-9)
    commands = decoded(recorder)
    first = {}
    for command in commands:  # the transforms of frame 0 (after draw's collapsed arrows)
        if command["type"] == "set_transform":
            first[command["path"]] = matrix_of(command)
    clips = animation_clips(recorder)
    assert max(np.abs(record.thrust[samples]).max(axis=0)) > 50.0  # long arrows, both signs
    assert (record.thrust[samples] < -5.0).any() and (record.thrust[samples] > 5.0).any()
    for column, thruster in enumerate(scene.thrusters):
        for sign, side in (("forward", 1.0), ("reverse", -1.0)):
            path = f"{scene.arrow_path(thruster.name, sign)}/shaft"
            clip = clips.get(path)
            scale = np.linalg.norm(first[path][:3, :3], axis=0)
            rotation = first[path][:3, :3] / scale
            np.testing.assert_allclose(rotation[:, 1], side * thruster.direction, atol=1e-9)
            assert clip is None or not track(clip, ".quaternion")  # fixed on the hull
            positions = at_frames(clip, ".position", times.size, first[path][:3, 3])
            scales = at_frames(clip, ".scale", times.size, scale)
            length = scene.thrust_scale * np.maximum(side * record.thrust[samples, column], 0)
            tail = positions - 0.5 * scales[:, 1:2] * rotation[:, 1]
            np.testing.assert_allclose(tail, np.tile(thruster.position, (times.size, 1)),
                                       atol=3e-6)  # fmt: skip
            drawn = scales[:, 1] + scales[:, 0] * scene.head_length  # the shaft, the head
            np.testing.assert_allclose(drawn, length, atol=2e-6, err_msg=path)
    # The set-point is constant: the ghost's node holds it, with no keyframes.
    assert station_module.SETPOINT_PATH not in clips
    np.testing.assert_allclose(first[station_module.SETPOINT_PATH],
                               pose_matrix(record.dp_setpoint[0]), atol=1e-12)  # fmt: skip


def test_a_moving_set_point_moves_the_ghost(uvic1):
    t = np.linspace(0.0, 2.0, 21)
    poses = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], (21, 1))
    setpoint = poses.copy()
    setpoint[:, 0] = 0.5 * t
    setpoint[:, 3:] = [pin.Quaternion(pin.exp3(np.array([0.0, 0.0, 0.2 * s]))).coeffs()
                       for s in t]  # fmt: skip
    playback = make_playback(t, np.zeros((21, 5)), vehicle_pose=poses,
                             thrust=np.zeros((21, 8)), dp_setpoint=setpoint)  # fmt: skip
    scene = StationScene(uvic1)
    vis, recorder = recording_visualizer()
    scene.draw(vis)
    record_playback(vis, scene, playback, rate=10.0)
    clip = animation_clips(recorder)[station_module.SETPOINT_PATH]
    positions, quaternions = track(clip, ".position"), track(clip, ".quaternion")
    assert sorted(positions) == list(range(21))
    for frame in range(21):
        np.testing.assert_allclose(positions[frame], setpoint[frame, :3], atol=1e-6)
        assert abs(np.dot(quaternions[frame], setpoint[frame, 3:])) == pytest.approx(1, abs=1e-6)


def test_a_passive_run_plays_without_thrusters(dp_run):
    import dataclasses

    passive = dataclasses.replace(dp_run, thrust=None, dp_wrench=None, dp_setpoint=None)
    playback = playback_from_record(passive)
    assert playback.thrust is None and playback.dp_setpoint is None
    assert "set-point" not in playback.caption


# --------------------------------------------------------------------------- live view


def test_live_view_draws_the_thrust_the_simulator_reports():
    """The observer of a run in DP gets ``thrust``; the live view draws it and the ghost."""
    from uvms_dyn.experiment.loop import simulate
    from uvms_dyn.experiment.scenario import load_scenario, with_duration

    scenario = with_duration(load_scenario("dp_station", SETPOINT), 0.3)
    base = scenario.base
    scene = StationScene(scenario.system, pool=base.pool,
                         vehicle_start=base.initial.configuration)  # fmt: skip
    vis, recorder = recording_visualizer()
    ticks = itertools.count()  # a clock a second ahead at each call: every sample a frame
    live = LiveView(scene, vis, speed=None, background=False, clock=lambda: next(ticks),
                    setpoint=base.dp.setpoint.configuration)  # fmt: skip
    seen = []

    def observer(t, q, q_des, vehicle_pose, thrust):
        seen.append(thrust)
        live(t, q, q_des, vehicle_pose=vehicle_pose, thrust=thrust)

    record = simulate(scenario, "pid", observer=observer, progress=False)
    live.finish()
    np.testing.assert_array_equal(np.array(seen), record.thrust)
    assert np.abs(record.thrust).max() > 30.0
    assert live.frames == record.samples
    # Replay the commands: after each frame the arrows are those of that sample's thrust.
    state, frame = {}, -1
    for command in decoded(recorder):
        if command["type"] != "set_transform":
            continue
        if command["path"] == VEHICLE_PATH and frame >= 0:  # the vehicle moves every frame
            expected = scene.thrust_arrows(record.thrust[frame])
            for path, matrix in expected.items():
                np.testing.assert_allclose(state[path], matrix, atol=1e-12, err_msg=path)
        if command["path"] == VEHICLE_PATH:
            frame += 1
        state[command["path"]] = matrix_of(command)
    assert frame == record.samples - 1
    for path, matrix in scene.thrust_arrows(record.thrust[-1]).items():
        np.testing.assert_allclose(state[path], matrix, atol=1e-12, err_msg=path)
    np.testing.assert_allclose(state[station_module.SETPOINT_PATH],
                               pose_matrix(record.dp_setpoint[-1]), atol=1e-12)  # fmt: skip


# --------------------------------------------------------------------------- in a browser


def in_hull(points: np.ndarray, body: np.ndarray, radius: float = 0.25 * GHOST_INFLATE) -> bool:
    """Whether world points (k, 3) lie in uvic1's capsule hull (its ghost's size) at ``body``."""
    local = (np.linalg.inv(body) @ np.column_stack([points, np.ones(len(points))]).T).T[:, :3]
    axis = np.clip(local[:, 0], -0.65, 0.65)
    return bool(np.any(np.linalg.norm(local - np.column_stack([axis, 0 * axis, 0 * axis]),
                                      axis=1) < radius))  # fmt: skip


def colour_near(mask: np.ndarray, where: np.ndarray, radius: int = 5) -> int:
    column, row = np.round(where).astype(int)
    return int(mask[row - radius:row + radius + 1, column - radius:column + radius + 1].sum())


@pytest.mark.browser
@needs_chromium
def test_standalone_page_of_a_dp_run_shows_the_thrust_arrows_and_the_ghost(dp_run, tmp_path):
    record = dp_run
    page = write_run_html(record.path, tmp_path / "dp.html")
    _, scene = load_playback(record.path)
    k = int(np.searchsorted(record.t, 0.8 - 1e-9))  # 15 to 25 N on most thrusters
    image = headless.screenshot(f"{page.as_uri()}#t={record.t[k]}")
    pose, body = record.vehicle_pose[k], pose_matrix(record.vehicle_pose[k])
    ghost = pose_matrix(record.dp_setpoint[k])
    camera = scene.camera_target + scene.camera_offset
    masks = {"forward": colour_mask(image, FORWARD_RGB, within_deg=18.0),
             "reverse": colour_mask(image, REVERSE_RGB, within_deg=18.0)}  # fmt: skip
    shown = 0
    for thruster, force in zip(scene.thrusters, record.thrust[k], strict=True):
        length = scene.thrust_scale * abs(force)
        if length < 0.3:
            continue
        sign, other = ("forward", "reverse") if force > 0 else ("reverse", "forward")
        # a point of the shaft short of the head, where the camera sees it past the hull (the
        # ghost may tint it)
        point = thruster.position + np.sign(force) * (length - 1.5 * scene.head_length) \
            * thruster.direction
        world = (body @ np.append(point, 1.0))[:3]
        sight = camera + np.linspace(0.0, 1.0, 200)[:, None] * (world - camera)
        if in_hull(sight[:-2], body):
            continue
        where = project(world, image.shape, scene)[0]
        ours, theirs = colour_near(masks[sign], where), colour_near(masks[other], where)
        assert ours > 8, f"{thruster.name}: no {sign} arrow at {where}"
        assert ours > theirs, f"{thruster.name}: more {other} than {sign} colour at {where}"
        shown += 1
    assert shown >= 3
    # the arm is drawn where it is; the hull's pixels (its yellow is the forearm's) left out
    ignore = footprint(hull_surface(pose), image.shape, scene, radius_px=6)
    assert_arm_drawn(image, scene.arm, np.concatenate([pose, record.q[k]]), tolerance_px=30.0,
                     scene=scene, ignore=ignore)  # fmt: skip
    # the ghost at the set-point, where the camera sees past the vehicle: pale over the
    # background of the same row (the background's gradient runs down the page)
    seen = 0
    for x, z in itertools.product(np.linspace(0.45, 0.75, 7), (0.0, 0.15)):
        point = (ghost @ [x, 0.0, z, 1.0])[:3]
        ray = camera + np.linspace(0.0, 3.0, 600)[:, None] * (point - camera)
        if in_hull(ray, body, radius=0.3):
            continue
        column, row = np.round(project(point, image.shape, scene)[0]).astype(int)
        pale = image[row - 2:row + 3, column - 2:column + 3].reshape(-1, 3).mean(axis=0)
        background = image[row - 2:row + 3, -60:-40].reshape(-1, 3).mean(axis=0)
        assert np.abs(pale - background).max() > 12, f"no ghost at ({column}, {row})"
        seen += 1
    assert seen >= 2

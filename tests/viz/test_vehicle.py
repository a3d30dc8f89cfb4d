"""The vehicle in the viewer: an arm on a floating base, drawn from the system configuration.

Against Pinocchio (every drawn shape of the vehicle and the arm where the system model
places it), against a floating run's record (playback keyframes, the vehicle's trail, the
live view as the simulator's observer), a fixed base's commands against those of the code
before the vehicle (``tests/viz/fixed_scene.py``), a passive floating scene's against those
before the thrusters (``tests/viz/floating_scene.py``), and a floating run's standalone page
in a real headless Chromium.
"""

from __future__ import annotations

import base64
import dataclasses
import itertools
import json

import numpy as np
import pinocchio as pin
import pytest

from tests.support import headless
from tests.viz import floating_scene
from tests.viz.fixed_scene import STORED, fingerprints
from tests.viz.render import (
    assert_arm_drawn,
    colour_mask,
    footprint,
    hull_surface,
    pose_matrix,
    project,
)
from uvms_dyn import assets, load_arm
from uvms_dyn.errors import InputError, RunRecordError
from uvms_dyn.plant.system import mount_arm
from uvms_dyn.plant.vehicle_urdf import load_vehicle
from uvms_dyn.viz import (
    ArmScene,
    LiveView,
    load_playback,
    make_playback,
    playback_from_record,
    record_playback,
)
from uvms_dyn.viz import scene as scene_module
from uvms_dyn.viz.backend import CommandRecorder, import_meshcat
from uvms_dyn.viz.playback import TRAIL_PIECE_FRAMES, write_run_html

needs_chromium = pytest.mark.skipif(
    headless.chromium() is None,
    reason="chromium is not installed (.ci/run installs Debian's chromium with apt-get)",
)
HULL_RGB = (0.95, 0.80, 0.15)  # vehicles/uvic1.urdf, hull_yellow
DOT_RGB = np.array([(scene_module.VEHICLE_TRAIL_COLOR >> s) & 0xFF for s in (16, 8, 0)])


@pytest.fixture(scope="module")
def system():
    return mount_arm(load_arm(), load_vehicle(assets.vehicle_path("uvic1")))


@pytest.fixture(scope="module")
def floating_run(tmp_path_factory):
    """3 s of paper_sine on uvic1 with a 6 s period: the arm swings, the vehicle drifts ~8 cm."""
    from uvms_dyn.experiment.loop import simulate
    from uvms_dyn.experiment.record import write_run
    from uvms_dyn.experiment.scenario import load_scenario, with_duration

    scenario = load_scenario(
        "paper_sine", ['base.vehicle="uvic1"', 'base.kind="floating"', "reference.period=6.0"]
    )
    record = simulate(with_duration(scenario, 3.0), "pid", progress=False)
    return write_run(record, tmp_path_factory.mktemp("runs") / "floating")


def recording_visualizer():
    recorder = CommandRecorder()
    return import_meshcat().meshcat.Visualizer(window=recorder), recorder


def decoded(recorder):
    unpack = import_meshcat().umsgpack.unpackb
    return [unpack(command) for command in recorder.commands]


def line_points(command) -> np.ndarray:
    """World points (k, 3) of a meshcat line's ``set_object`` command."""
    position = command["object"]["geometries"][0]["data"]["attributes"]["position"]
    return np.frombuffer(position["array"].data, dtype=np.float32).reshape(-1, 3)


def animation_clips(recorder) -> dict:
    (command,) = [c for c in decoded(recorder) if c["type"] == "set_animation"]
    return {entry["path"]: entry["clip"] for entry in command["animations"]}


def keys(clip, track: str) -> dict[int, np.ndarray]:
    (found,) = [t for t in clip["tracks"] if t["name"] == track]
    return {int(key["time"]): np.array(key["value"]) for key in found["keys"]}


# --------------------------------------------------------------------------- the scene


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_vehicle_and_arm_shapes_sit_where_the_system_model_places_them(system, seed):
    rng = np.random.default_rng(seed)
    pose = np.concatenate([rng.uniform(-1.0, 1.0, 3), pin.Quaternion(
        pin.exp3(rng.uniform(-1.0, 1.0, 3))).coeffs()])  # fmt: skip
    q = rng.uniform(system.model.lowerPositionLimit[7:], system.model.upperPositionLimit[7:])
    scene = ArmScene(system)
    poses = scene.poses(q, vehicle_pose=pose)
    configuration = np.concatenate([pose, q])
    geometry_data = pin.GeometryData(system.visual_model)
    pin.updateGeometryPlacements(system.model, system.create_data(), system.visual_model,
                                 geometry_data, configuration)  # fmt: skip
    for index, geometry_object in enumerate(system.visual_model.geometryObjects):
        joint = geometry_object.parentJoint
        shape = next(s for s in scene.shapes[joint] if s.path == geometry_object.name)
        world = poses[scene.body_path(joint)] @ shape.local
        expected = geometry_data.oMg[index].homogeneous
        np.testing.assert_allclose(world[:3, 3], expected[:3, 3], rtol=0, atol=1e-12)
        axis = 1 if shape.kind == "cylinder" else slice(None)
        expected_axis = 2 if shape.kind == "cylinder" else slice(None)
        np.testing.assert_allclose(world[:3, axis], expected[:3, expected_axis], rtol=0,
                                   atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(poses["/uvms/vehicle"], pose_matrix(pose), rtol=0, atol=1e-12)
    assert len(scene.shapes[1]) == 13  # the vehicle's 12 shapes and the arm's base
    assert scene.moving_joints == [2, 3, 4, 5, 6]  # no ghost of the vehicle


def test_the_ghost_arm_rides_the_vehicle_where_it_is(system):
    scene = ArmScene(system)
    pose = np.array([0.3, -0.2, 0.1, 0.0, 0.0, np.sin(0.4), np.cos(0.4)])
    q, q_des = np.zeros(5), np.full(5, 0.3)
    poses = scene.poses(q, q_des, vehicle_pose=pose)
    ghost = scene.poses(q_des, vehicle_pose=pose)
    for joint in scene.moving_joints:
        np.testing.assert_allclose(poses[scene.body_path(joint, ghost=True)],
                                   ghost[scene.body_path(joint)], atol=1e-12)  # fmt: skip


def test_draw_of_a_floating_scene(system):
    start = np.array([1.0, -0.5, -1.0, 0.0, 0.0, np.sin(np.pi / 8), np.cos(np.pi / 8)])
    pool = [[-3.0, -2.0, -3.0], [5.0, 3.0, 1.0]]
    scene = ArmScene(system, pool=pool, vehicle_start=start)
    vis, recorder = recording_visualizer()
    scene.draw(vis)
    commands = decoded(recorder)
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    vehicle = {f"/uvms/vehicle/{g.name}" for g in system.visual_model.geometryObjects
               if g.parentJoint == 1}  # fmt: skip
    assert "/uvms/vehicle/uvic1/hull_0" in vehicle and "/uvms/vehicle/base_link_0" in vehicle
    assert vehicle | {"/uvms/vehicle/origin", "/uvms/vehicle_start"} <= objects
    assert "/uvms/auv" not in objects  # the fixed base's decorative hull
    assert not any(path.startswith("/uvms/ghost/uvic1") for path in objects)
    # The camera frames the arm's base at the start as on a fixed base, turned by the yaw.
    body = pose_matrix(start)
    mount = system.vehicle.mount
    np.testing.assert_allclose(
        scene.camera_target, (body @ mount @ [*scene_module.CAMERA_TARGET, 1])[:3], atol=1e-12)
    np.testing.assert_allclose(scene.camera_offset, body[:3, :3] @ scene_module.CAMERA_OFFSET,
                               atol=1e-12)  # fmt: skip
    transforms = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T
                  for c in commands if c["type"] == "set_transform"}  # fmt: skip
    np.testing.assert_allclose(transforms["/uvms"][:3, 3], -scene.camera_target, atol=1e-12)
    np.testing.assert_allclose(transforms["/uvms/vehicle_start"][:3, 3], start[:3], atol=1e-12)
    np.testing.assert_allclose(transforms["/uvms/pool/floor"][:3, 3], [1.0, 0.5, -3.0],
                               atol=1e-12)  # fmt: skip
    (edges,) = [c for c in commands if c["path"] == "/uvms/pool/edges"]
    corners = line_points(edges)
    np.testing.assert_allclose([corners.min(axis=0), corners.max(axis=0)], pool, atol=1e-6)


def test_scene_rejects_a_vehicle_pose_that_does_not_belong(system):
    scene, fixed = ArmScene(system), ArmScene(load_arm())
    pose = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    with pytest.raises(InputError, match="vehicle_pose: the arm rides the vehicle 'uvic1'"):
        scene.poses(np.zeros(5))
    with pytest.raises(InputError, match=r"vehicle_pose: expected shape \(7,\), got shape \(6,"):
        scene.poses(np.zeros(5), vehicle_pose=pose[:6])
    with pytest.raises(InputError, match=r"vehicle_pose: the quaternion .* has no direction"):
        scene.poses(np.zeros(5), vehicle_pose=np.zeros(7))
    with pytest.raises(InputError, match=r"q: expected shape \(5,\), got shape \(12,\)"):
        scene.poses(np.zeros(12), vehicle_pose=pose)
    with pytest.raises(InputError, match="vehicle_pose: the arm 'uvms_arm' has a fixed base"):
        fixed.poses(np.zeros(5), vehicle_pose=pose)
    with pytest.raises(InputError, match="vehicle_start: the arm 'uvms_arm' has a fixed base"):
        ArmScene(load_arm(), vehicle_start=pose)
    with pytest.raises(InputError, match="pool: expected finite corners"):
        ArmScene(system, pool=[[0, 0, 0], [1, -1, 1]])
    with pytest.raises(InputError, match=r"vehicle_pose: expected shape \(2, 7\)"):
        make_playback([0.0, 1.0], np.zeros((2, 5)), vehicle_pose=np.zeros((2, 6)))
    vis, _ = recording_visualizer()
    with pytest.raises(InputError, match="vehicle_pose: the arm rides the vehicle"):
        record_playback(vis, scene, make_playback([0.0, 1.0], np.zeros((2, 5))))


def test_a_fixed_base_scene_sends_the_same_commands_as_before_the_vehicle():
    """Draw, playback and live view of the shipped arm: bit-identical to commit 0a22c64."""
    assert fingerprints() == json.loads(STORED.read_text())


def test_a_passive_floating_scene_sends_the_same_commands_as_before_the_thrusters():
    """Draw, playback and live view of the arm on uvic1 without DP: identical to 59a62ef."""
    assert floating_scene.fingerprints() == json.loads(floating_scene.STORED.read_text())


# --------------------------------------------------------------------------- playback


def test_floating_playback_follows_the_recorded_pose(floating_run):
    record = floating_run
    playback, scene = load_playback(record.path)
    np.testing.assert_array_equal(playback.vehicle_pose, record.vehicle_pose)
    np.testing.assert_allclose(scene.vehicle_start, record.vehicle_pose[0], atol=1e-12)
    drift = np.linalg.norm(record.vehicle_pose[:, :3] - record.vehicle_pose[0, :3], axis=1).max()
    assert 0.02 < drift < 0.5  # centimetres to decimetres
    assert playback.caption.endswith(f" · vehicle drift up to {drift:.3f} m")
    vis, recorder = recording_visualizer()
    scene.draw(vis)
    times = record_playback(vis, scene, playback, rate=10.0)
    samples = np.searchsorted(record.t, times - 1e-9)  # frame k shows sample 10 k
    np.testing.assert_allclose(record.t[samples], times, atol=1e-9)
    clips = animation_clips(recorder)
    vehicle = clips["/uvms/vehicle"]
    claw = clips["/uvms/arm/claw"]
    data = scene.arm.create_data()
    claw_joint = scene.arm.model.getJointId("claw")
    checked = 0
    for frame, position in keys(vehicle, ".position").items():
        pose = record.vehicle_pose[samples[frame]]
        np.testing.assert_allclose(position, pose[:3], atol=2e-6)
        checked += 1
    for frame, quaternion in keys(vehicle, ".quaternion").items():
        expected = record.vehicle_pose[samples[frame], 3:]
        assert abs(np.dot(quaternion, expected)) == pytest.approx(1.0, abs=2e-6)
    for frame, position in keys(claw, ".position").items():
        k = samples[frame]
        pin.forwardKinematics(scene.arm.model, data,
                              np.concatenate([record.vehicle_pose[k], record.q[k]]))  # fmt: skip
        np.testing.assert_allclose(position, data.oMi[claw_joint].translation, atol=2e-6)
    assert checked == times.size  # the vehicle moves in every frame


def test_vehicle_trail_holds_the_recorded_positions(floating_run):
    record = floating_run
    playback, scene = load_playback(record.path)
    assert scene.trails == ("tip", "vehicle")
    vis, recorder = recording_visualizer()
    scene.draw(vis)
    times = record_playback(vis, scene, playback, rate=10.0)
    samples = np.searchsorted(record.t, times - 1e-9)
    pieces = [c for c in decoded(recorder) if c["type"] == "set_object"
              and c["path"].startswith("/uvms/vehicle_trail/")]  # fmt: skip
    assert [c["path"] for c in pieces] == [
        f"/uvms/vehicle_trail/{k:05d}" for k in range(len(pieces))]
    points = [line_points(c) for c in pieces]
    for before, after in itertools.pairwise(points):
        np.testing.assert_array_equal(before[-1], after[0])  # the pieces join
    path = np.concatenate([points[0], *(p[1:] for p in points[1:])])
    np.testing.assert_allclose(path, record.vehicle_pose[samples, :3], atol=1e-6)
    material = pieces[0]["object"]["materials"][0]
    assert material["depthTest"] is False and material["color"] == scene_module.VEHICLE_TRAIL_COLOR
    # Each piece is revealed while its frames play: it grows from its first point.
    clips = animation_clips(recorder)
    for index, piece in enumerate(pieces):
        scale = keys(clips[piece["path"]], ".scale")
        assert sorted(scale) == [TRAIL_PIECE_FRAMES * index,
                                 min(TRAIL_PIECE_FRAMES * (index + 1), times.size - 1)]
        assert [value[0] for _, value in sorted(scale.items())] == [1e-6, 1.0]


def test_a_floating_run_without_its_vehicle_file_is_refused(floating_run, tmp_path):
    from uvms_dyn.experiment.record import write_run

    scenario = dict(floating_run.scenario)
    scenario["base"] = {**scenario["base"], "vehicle": str(tmp_path / "gone.urdf")}
    write_run(dataclasses.replace(floating_run, scenario=scenario), tmp_path / "moved")
    with pytest.raises(RunRecordError, match=r"scenario.toml: base: .*gone.urdf"):
        load_playback(tmp_path / "moved")


def test_a_fixed_run_plays_without_a_vehicle(floating_run):
    fixed = dataclasses.replace(floating_run, vehicle_pose=None, vehicle_twist=None,
                                vehicle_acceleration=None)  # fmt: skip
    playback = playback_from_record(fixed)
    assert playback.vehicle_pose is None and "vehicle" not in playback.caption


# --------------------------------------------------------------------------- live view


def test_live_view_draws_the_vehicle_the_simulator_reports(tmp_path):
    """The observer of a passive floating run gets ``vehicle_pose``; the live view draws it."""
    from uvms_dyn.experiment.loop import simulate
    from uvms_dyn.experiment.scenario import load_scenario, with_duration

    scenario = with_duration(load_scenario("paper_sine", ['base.vehicle="uvic1"',
                                                          'base.kind="floating"',
                                                          "reference.period=2.0"]), 0.5)
    scene = ArmScene(scenario.system, pool=scenario.base.pool,
                     vehicle_start=scenario.base.initial.configuration)  # fmt: skip
    vis, recorder = recording_visualizer()
    ticks = itertools.count()  # a clock a second ahead at each call: every sample a frame
    live = LiveView(scene, vis, speed=None, background=False, clock=lambda: next(ticks))
    seen = []

    def observer(t, q, q_des, vehicle_pose):
        seen.append(vehicle_pose)
        live(t, q, q_des, vehicle_pose=vehicle_pose)

    record = simulate(scenario, "pid", observer=observer, progress=False)
    live.finish()
    np.testing.assert_array_equal(np.array(seen), record.vehicle_pose)
    commands = decoded(recorder)
    moves = [np.array(c["matrix"]).reshape(4, 4).T for c in commands
             if c["type"] == "set_transform" and c["path"] == "/uvms/vehicle"]  # fmt: skip
    assert len(moves) == record.samples == live.frames
    for matrix, pose in zip(moves, record.vehicle_pose, strict=True):
        np.testing.assert_allclose(matrix, pose_matrix(pose), atol=1e-12)
    trail = [line_points(c) for c in commands if c["type"] == "set_object"
             and c["path"].startswith("/uvms/vehicle_trail/")]  # fmt: skip
    path = np.concatenate([trail[0], *(p[1:] for p in trail[1:])])
    np.testing.assert_allclose(path, record.vehicle_pose[:, :3], atol=1e-6)


# --------------------------------------------------------------------------- in a browser


def dot_pixels(image: np.ndarray, where: np.ndarray, radius: int = 4) -> int:
    """Pixels of the vehicle trail's colour within ``radius`` px of ``where`` (column, row)."""
    column, row = np.round(where).astype(int)
    window = image[row - radius:row + radius + 1, column - radius:column + radius + 1]
    return int(np.all(np.abs(window.astype(int) - DOT_RGB) < 40, axis=2).sum())


@pytest.mark.browser
@needs_chromium
def test_standalone_page_of_a_floating_run_shows_the_vehicle_arm_and_trail(floating_run,
                                                                          tmp_path):
    record = floating_run
    page = write_run_html(record.path, tmp_path / "floating.html")
    _, scene = load_playback(record.path)
    images = {}
    for name, k in (("start", 0), ("end", record.samples - 1)):
        image = headless.screenshot(f"{page.as_uri()}#t={record.t[k]}")
        images[name] = image
        pose = record.vehicle_pose[k]
        # The forearm's yellow is the hull's: the hull's pixels are left out; the links
        # near the hull are partly hidden by it (their colour's centre shifts outwards).
        hull_pixels = footprint(hull_surface(pose), image.shape, scene, radius_px=6)
        assert_arm_drawn(image, scene.arm, np.concatenate([pose, record.q[k]]),
                         tolerance_px=30.0, scene=scene, ignore=hull_pixels)  # fmt: skip
        body = pose_matrix(pose)
        yellow = colour_mask(image, HULL_RGB, within_deg=15.0)  # lit, its red clips
        for x in (-0.4, 0.5):  # on the hull's axis, clear of the trail's dot and the thrusters
            column, row = np.round(project((body @ [x, 0, 0, 1])[:3], image.shape, scene)[0])
            share = yellow[int(row) - 4:int(row) + 5, int(column) - 4:int(column) + 5].mean()
            assert share > 0.6, f"{name}: hull at x = {x} m not drawn ({share:.2f} yellow)"
        # The trail's dots, drawn over the hull: where the origin started and where it is.
        for point in (record.vehicle_pose[0, :3], pose[:3]):
            (where,) = project(point, image.shape, scene)
            assert dot_pixels(image, where) > 10, f"{name}: no trail dot at {where}"
    start, end = (project(record.vehicle_pose[k, :3], images["end"].shape, scene)[0]
                  for k in (0, -1))  # fmt: skip
    assert np.linalg.norm(start - end) > 6  # the vehicle drifted visibly
    assert dot_pixels(images["start"], end, radius=1) == 0  # no dot there at t = 0
    moved = np.abs(images["start"].astype(int) - images["end"]).sum(axis=2).astype(bool)
    assert moved.mean() > 0.005


def test_uvms_view_draws_the_vehicle_live_and_in_the_run_s_page(tmp_path, capsys):
    from uvms_dyn.cli import main

    out, live_page, page = tmp_path / "live", tmp_path / "live.html", tmp_path / "run.html"
    assert main(["view", "paper_sine", "--vehicle", "uvic1", "-c", "pid", "--duration", "0.3",
                 "--speed", "max", "--no-wait", "--out", str(out), "--html",
                 str(live_page)]) == 0  # fmt: skip
    assert "completed" in capsys.readouterr().out
    assert main(["view", str(out), "--html", str(page)]) == 0
    unpack = import_meshcat().umsgpack.unpackb
    for html in (live_page, page):
        text = html.read_text()
        assert "vehicle drift up to" in text  # the caption of a floating run
        encoded = json.loads(text.split("var uvmsCommands = ", 1)[1].split(";\n", 1)[0])
        commands = [unpack(base64.b64decode(command)) for command in encoded]
        objects = {c["path"] for c in commands if c["type"] == "set_object"}
        assert {"/uvms/vehicle/uvic1/hull_0", "/uvms/vehicle_trail/00000"} <= objects
        # DP, the default of a vehicle with thrusters: its thrust arrows and set-point's ghost
        assert {"/uvms/vehicle/thrusters/surge_port/forward/shaft",
                "/uvms/setpoint/uvic1/hull_0"} <= objects  # fmt: skip
        (animation,) = [c for c in commands if c["type"] == "set_animation"]
        assert "/uvms/vehicle" in {entry["path"] for entry in animation["animations"]}

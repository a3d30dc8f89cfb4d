"""Fingerprints of the meshcat commands of a passive floating scene: draw, playback, live view.

The arm on the UVIC-I (a vehicle with thrusters) with no dynamic positioning: no thruster
arrows and no set-point ghost. ``tests/data/floating_scene_fingerprints.json`` holds
:func:`fingerprints` computed on the commit before the thrusters entered the viewer
(59a62ef, on this machine's CPU); the test
``test_a_passive_floating_scene_sends_the_same_commands_as_before_the_thrusters`` compares
them. uuids are replaced as in :mod:`tests.viz.fixed_scene`. Write the file again (only for
a deliberate change of the passive floating scene) with ``python -m tests.viz.floating_scene``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin

from tests.viz.fixed_scene import digest
from uvms_dyn import assets, load_arm
from uvms_dyn.plant.system import mount_arm
from uvms_dyn.plant.vehicle_urdf import load_vehicle
from uvms_dyn.viz import ArmScene, LiveView, make_playback, record_playback
from uvms_dyn.viz.backend import CommandRecorder, import_meshcat

STORED = Path(__file__).parents[1] / "data" / "floating_scene_fingerprints.json"


def _visualizer():
    recorder = CommandRecorder()
    return import_meshcat().meshcat.Visualizer(window=recorder), recorder


def fingerprints() -> dict[str, str]:
    """Digests of the arm on uvic1: drawn, a 2 s playback, and 40 live samples."""
    arm = load_arm()
    system = mount_arm(arm, load_vehicle(assets.vehicle_path("uvic1")))
    t = np.linspace(0.0, 2.0, 201)
    eta = np.column_stack([90 + 5 * t, 60 + 20 * t, 170 - 10 * t, 170 + 0 * t, 90 + 0 * t])
    q = arm.to_joint(eta)
    q_des = arm.to_joint(np.column_stack([eta[:, :1], 140 + 0 * t, eta[:, 2:]]))
    yaw = 0.2 * t
    pose = np.column_stack([0.1 * t, 0.05 * np.sin(t), -0.02 * t,
                            [pin.Quaternion(pin.exp3(np.array([0.0, 0.0, a]))).coeffs()
                             for a in yaw]])  # fmt: skip
    scene = ArmScene(system, pool=[[-3.0, -2.0, -3.0], [5.0, 3.0, 1.0]], vehicle_start=pose[0])
    vis, recorder = _visualizer()
    scene.draw(vis)
    out = {"draw": digest(recorder.commands)}
    start = len(recorder.commands)
    playback = make_playback(t, q, q_des, caption="floating", vehicle_pose=pose)
    record_playback(vis, scene, playback, speed=2.0, rate=10.0)
    out["playback"] = digest(recorder.commands[start:])
    vis, recorder = _visualizer()
    live = LiveView(scene, vis, speed=None, background=False)
    for k in range(40):
        live(0.05 * k, q[5 * k], q_des[5 * k], vehicle_pose=pose[5 * k])
    live.finish()
    out["live"] = digest(recorder.commands)
    return out


if __name__ == "__main__":
    STORED.write_text(json.dumps(fingerprints(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {STORED}")

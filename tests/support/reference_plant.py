"""Plain reference implementation of the underwater plant, for tests only.

The model of :mod:`uvms_dyn.plant.dynamics`, written independently of the
compiled kernel: Pinocchio kinematics (``forwardKinematics``, ``oMi``,
LOCAL joint Jacobians), each link's wrench computed in its own hydro frame H
with ``pin.Motion``/``pin.Force`` algebra and the link's H-frame parameters
(no congruence to J), moved to the joint frame with ``jMh.act`` and passed to
``rnea`` as ``fext``. Slow and obvious on purpose. Also the arms the tests
run on and small helpers to modify them.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from uvms_dyn import load_arm
from uvms_dyn.assets import example_robot_urdf, shipped_arms
from uvms_dyn.errors import UvmsWarning
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.hydro import LinkHydro
from uvms_dyn.testing import random_states


class ReferenceParts(NamedTuple):
    added_mass: list[pin.Force]
    drag: list[pin.Force]
    buoyancy: list[pin.Force]
    relative_twist: list[pin.Motion]


class ReferencePlant:
    """M q̈ + b = τ by rnea with per-link external wrenches (slow)."""

    def __init__(self, arm: ArmModel, density: float, gravity: float, declared_scale: float = 1.0):
        self.arm = arm
        self.density = density
        self.gravity = gravity
        self.scale = declared_scale
        self.model = pin.Model(arm.model)
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity, 0.0, 0.0, 0.0]))
        self.data = self.model.createData()

    def _link_parts(
        self, link: LinkHydro, current: np.ndarray
    ) -> tuple[pin.Force, pin.Force, pin.Force, pin.Motion]:
        """Wrenches on one link, in its joint frame: (−w_A, w_D, w_B), and ν_r in H."""
        j = link.joint_id
        joint_M_hydro = pin.SE3(np.asarray(link.joint_M_hydro))
        world_R_hydro = self.data.oMi[j].rotation @ joint_M_hydro.rotation
        nu = joint_M_hydro.actInv(self.data.v[j])
        acc = joint_M_hydro.actInv(self.data.a[j])
        current_h = world_R_hydro.T @ current
        nu_r = pin.Motion(nu.linear - current_h, nu.angular)
        acc_r = pin.Motion(acc.linear + np.cross(nu.angular, current_h), acc.angular)
        added = self.scale * np.asarray(link.added_mass)
        momentum = pin.Force(added @ nu_r.vector)
        w_added = pin.Force(added @ acc_r.vector) + nu_r.cross(momentum)
        # drag: linear, axial at the centroid, cross-flow per strip (midpoint rule) along the H axis
        axis = np.asarray(link.axis)
        damping = self.scale * np.asarray(link.linear_damping)
        force = -damping[:3] * nu_r.linear
        moment = -damping[3:] * nu_r.angular
        axial_speed = float(axis @ nu_r.linear)  # the centroid is the H origin
        force = (
            force
            - 0.5
            * self.density
            * link.cd_axial
            * np.pi
            * link.radius**2
            * abs(axial_speed)
            * axial_speed
            * axis
        )
        ds = link.length / link.drag_strips
        for k in range(link.drag_strips):
            point = (-0.5 * link.length + (k + 0.5) * ds) * axis
            velocity = nu_r.linear + np.cross(nu_r.angular, point)
            normal = velocity - (axis @ velocity) * axis
            strip = (
                -0.5
                * self.density
                * link.cd_normal
                * 2.0
                * link.radius
                * ds
                * np.linalg.norm(normal)
                * normal
            )
            force = force + strip
            moment = moment + np.cross(point, strip)
        w_drag = pin.Force(force, moment)
        # buoyancy at the centre of buoyancy, expressed in H
        lift = (
            self.density
            * self.gravity
            * link.volume
            * (world_R_hydro.T @ np.array([0.0, 0.0, 1.0]))
        )
        cob_h = joint_M_hydro.actInv(np.asarray(link.center_of_buoyancy))
        w_buoyancy = pin.Force(lift, np.cross(cob_h, lift))
        return (
            joint_M_hydro.act(-w_added),
            joint_M_hydro.act(w_drag),
            joint_M_hydro.act(w_buoyancy),
            nu_r,
        )

    def parts(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, current: np.ndarray
    ) -> ReferenceParts:
        """Per-link wrenches in their joint frames (added mass without −M_A·a_joint when a = 0)."""
        pin.forwardKinematics(self.model, self.data, q, v, a)
        out: ReferenceParts = ReferenceParts([], [], [], [])
        for link in self.arm.links:
            for bucket, value in zip(out, self._link_parts(link, current), strict=True):
                bucket.append(value)
        return out

    def _fext(self, parts: ReferenceParts, which: tuple[str, ...]) -> list[pin.Force]:
        fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        for i, link in enumerate(self.arm.links):
            for name in which:
                fext[link.joint_id] = fext[link.joint_id] + getattr(parts, name)[i]
        return fext

    def inverse_dynamics(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, current: np.ndarray
    ) -> np.ndarray:
        """τ = rnea(q, q̇, q̈, fext_full), fext including −M_A,i a_r,i."""
        parts = self.parts(q, v, a, current)
        fext = self._fext(parts, ("added_mass", "drag", "buoyancy"))
        return pin.rnea(self.model, self.data, q, v, a, fext).copy()

    def bias(self, q: np.ndarray, v: np.ndarray, current: np.ndarray) -> np.ndarray:
        return self.inverse_dynamics(q, v, np.zeros_like(q), current)

    def generalized(
        self, q: np.ndarray, v: np.ndarray, current: np.ndarray
    ) -> dict[str, np.ndarray]:
        """−Σ Jᵀ w per part (added_mass, drag, buoyancy) from LOCAL Jacobians."""
        parts = self.parts(q, v, np.zeros_like(q), current)
        pin.computeJointJacobians(self.model, self.data, q)
        out = {}
        for name in ("added_mass", "drag", "buoyancy"):
            total = np.zeros(self.model.nv)
            for i, link in enumerate(self.arm.links):
                jacobian = pin.getJointJacobian(self.model, self.data, link.joint_id, pin.LOCAL)
                total -= jacobian.T @ getattr(parts, name)[i].vector
            out[name] = total
        return out

    def added_mass_matrix(self, q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(self.model, self.data, q)
        total = np.zeros((self.model.nv, self.model.nv))
        for link in self.arm.links:
            jacobian = pin.getJointJacobian(self.model, self.data, link.joint_id, pin.LOCAL)
            x = pin.SE3(np.asarray(link.joint_M_hydro)).inverse().action  # ν_H = X ν_J
            total += jacobian.T @ x.T @ (self.scale * np.asarray(link.added_mass)) @ x @ jacobian
        return total

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        rigid = pin.crba(self.model, self.data, q).copy()
        rigid = np.triu(rigid) + np.triu(rigid, 1).T
        return rigid + self.added_mass_matrix(q)

    def forward_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, current: np.ndarray
    ) -> np.ndarray:
        return np.linalg.solve(self.mass_matrix(q), tau - self.bias(q, v, current))


# --------------------------------------------------------------------------- test arms

ARM_NAMES = ("uvms_arm", "ur5", "panda", "mixed_arm")
"""The shipped arm, two example-robot-data arms, and the shipped arm with every joint type
(continuous, prismatic, revolute, fixed with massless frames; urdf/mixed_arm.urdf)."""


@functools.cache
def arm_by_name(name: str) -> ArmModel:
    """A shipped arm or an example-robot-data arm (hydrodynamics from its collision geometry)."""
    shipped = shipped_arms()
    if name in shipped:
        return load_arm(shipped[name])
    with warnings.catch_warnings():  # panda's mimic finger: simulated independently
        warnings.simplefilter("ignore", UvmsWarning)
        return load_arm(example_robot_urdf(name))


def with_links(arm: ArmModel, **changes: object) -> ArmModel:
    """The arm with every LinkHydro field in ``changes`` replaced."""
    return dataclasses.replace(
        arm, links=tuple(dataclasses.replace(link, **changes) for link in arm.links)
    )


def without_drag(arm: ArmModel) -> ArmModel:
    """The arm with all drag coefficients and linear damping set to zero."""
    return with_links(arm, cd_normal=0.0, cd_axial=0.0, linear_damping=np.zeros(6))


def random_state(
    arm: ArmModel, rng: np.random.Generator, speed: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """A configuration within the limits (±π without) and velocities of typical size ``speed``."""
    ((q, v),) = random_states(arm, rng, 1, speed)
    return q, v

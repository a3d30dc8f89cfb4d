"""The underwater arm plant: rigid body from Pinocchio, hydrodynamics compiled.

Joint-space model (q, q̇ in Pinocchio's velocity order; SI units; frames as in
:mod:`uvms_dyn.plant.arm`)::

    M(q) q̈ + b(q, q̇, t) = τ
    M = M_RB(q) + M_A(q),          M_A = Σ_i J_iᵀ M_A,i J_i
    b = C_RB q̇ + g(q) + b_A + b_D + b_B
    b_A = Σ_i J_iᵀ [M_A,i â_r,i + ν_r,i ×* (M_A,i ν_r,i)]      â_r,i = J̇_i q̇ + [ω_i × R_iᵀv_c; 0]
    b_D = −Σ_i J_iᵀ w_D,i(ν_r,i)                              drag, relative to the water
    b_B = −Σ_i J_iᵀ w_B,i(q)                                  buoyancy ρgV_i at the CoB

J_i is the LOCAL Jacobian of the joint that carries link i, ν_r,i = J_i q̇ −
[R_iᵀ v_c; 0] the link's twist relative to the water. Added mass is part of M,
so the acceleration is solved implicitly (never an external force computed from
a previous acceleration, which is unstable for links whose added mass exceeds
their rigid mass). M_RB, C_RB q̇ + g and g come from Pinocchio (``crba``,
``nonLinearEffects``, ``computeGeneralizedGravity``); the link kinematics, the
hydrodynamic terms and the Cholesky solve run in one compiled kernel
(:mod:`uvms_dyn.plant.kernels`). Any tree of 1-DOF revolute/prismatic joints works.
A payload (:mod:`uvms_dyn.plant.payload`) enters as data: its point mass in the rigid
body of the link that holds it, its buoyancy as one more hydrodynamic link.

Public methods validate their arguments (:class:`~uvms_dyn.errors.InputError`
naming the argument); :meth:`Plant.acceleration` is the unvalidated hot path for the
simulator. The plant driven by its actuators and thrusters, one ODE on the state y, is
:class:`~uvms_dyn.plant.actuated.ActuatedPlant`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numba import njit
from numpy.typing import ArrayLike

from uvms_dyn import validate
from uvms_dyn.errors import InputError, ModelError
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.hydro import LINK_ADDED, LinkHydro, link_table
from uvms_dyn.plant.kernels import dynamics as dynamics_kernels
from uvms_dyn.plant.kernels import hydro as hydro_kernels
from uvms_dyn.plant.kernels import kinematics
from uvms_dyn.plant.payload import Payload, payload_body
from uvms_dyn.plant.rigid import rigid_tables
from uvms_dyn.plant.vehicle import with_vehicle
from uvms_dyn.plant.water import Water


def chain_layout(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """Joint placements and axes of a Pinocchio model packed for the kernel.

    Args:
        model: A model whose joints are all 1-DOF revolute or prismatic, but for a
            free-flyer root (joint 1, child of the world) on a floating base.

    Returns:
        chain, shape (n, 16), and tree, shape (n, 4) (layout in :mod:`uvms_dyn.plant.kernels`).

    Raises:
        ModelError: a joint that is neither a pure rotation nor a pure translation, or a
            free flyer that is not the root.
    """
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    n = model.njoints - 1
    chain = np.zeros((n, 16))
    tree = np.zeros((n, 4), dtype=np.int64)
    for j in range(n):
        joint = model.joints[j + 1]
        placement = model.jointPlacements[j + 1]
        chain[j, :9] = placement.rotation.ravel()
        chain[j, 9:12] = placement.translation
        tree[j] = (model.parents[j + 1] - 1, joint.idx_v, joint.idx_q, joint.nv)
        if joint.shortname() == "JointModelFreeFlyer" and model.parents[j + 1] == 0:
            chain[j, 15] = kinematics.FREE
            continue
        if joint.nq != 1 or joint.nv != 1:
            raise ModelError(
                f"joint {model.names[j + 1]!r} ({joint.shortname()}) is not a 1-DOF joint"
            )
        motion = pin.getJointJacobian(model, data, j + 1, pin.LOCAL)[:, joint.idx_v]
        linear, angular = motion[:3], motion[3:]
        if np.allclose(linear, 0.0, atol=1e-12) and math.isclose(np.linalg.norm(angular), 1.0):
            axis, kind = angular, kinematics.REVOLUTE
        elif np.allclose(angular, 0.0, atol=1e-12) and math.isclose(np.linalg.norm(linear), 1.0):
            axis, kind = linear, kinematics.PRISMATIC
        else:
            raise ModelError(
                f"joint {model.names[j + 1]!r} ({joint.shortname()}): motion subspace "
                f"{motion.round(6).tolist()} "
                "is neither a unit rotation nor a unit translation"
            )
        chain[j, 12:15] = axis
        chain[j, 15] = kind
    return chain, tree


class DynamicsTerms(NamedTuple):
    """The separate terms of M q̈ + b = τ at one state; forces [N m | N], shape (nv,).

    :meth:`Plant.terms_along` returns the same fields along a trajectory, each with a leading
    sample axis.

    Attributes:
        mass_rigid: M_RB(q), shape (nv, nv).
        mass_added: M_A(q) = Σ JᵢᵀM_A,iJᵢ, shape (nv, nv).
        coriolis_rigid: Rigid Coriolis/centripetal C_RB(q, q̇) q̇.
        gravity: g(q) = ∂U_g/∂q.
        buoyancy: b_B(q) = ∂U_B/∂q (the buoyancy *torque* is −b_B).
        added_mass: b_A: M_A J̇q̇, the Munk/Coriolis terms ν_r ×* (M_A ν_r) and the
            current terms.
        drag: b_D: linear, axial and cross-flow drag relative to the water (the
            drag torque is −b_D).
    """

    mass_rigid: np.ndarray
    mass_added: np.ndarray
    coriolis_rigid: np.ndarray
    gravity: np.ndarray
    buoyancy: np.ndarray
    added_mass: np.ndarray
    drag: np.ndarray

    @property
    def mass(self) -> np.ndarray:
        """M = M_RB + M_A, shape (nv, nv)."""
        return self.mass_rigid + self.mass_added

    @property
    def bias(self) -> np.ndarray:
        """B = C_RB q̇ + g + b_B + b_A + b_D, shape (nv,)."""
        return self.coriolis_rigid + self.gravity + self.buoyancy + self.added_mass + self.drag


class LinkWrenches(NamedTuple):
    """Hydrodynamic state of every link, LOCAL frame of its joint, shape (nl, 6) each.

    Attributes:
        relative_twist: ν_r = J q̇ − [Rᵀv_c; 0] [m/s, rad/s].
        added_mass: −(M_A â_r + ν_r ×* (M_A ν_r)) [N, N m]: the fluid's added-mass
            wrench on the link apart from the acceleration term −M_A ν̇ (which
            lives in the mass matrix).
        drag: Drag wrench on the link [N, N m].
        buoyancy: Buoyancy wrench on the link [N, N m].
    """

    relative_twist: np.ndarray
    added_mass: np.ndarray
    drag: np.ndarray
    buoyancy: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """Sum of the three wrenches, shape (nl, 6)."""
        return self.added_mass + self.drag + self.buoyancy


class Energy(NamedTuple):
    """Mechanical energy of the arm and the water it carries [J].

    Attributes:
        kinetic_rigid: ½ q̇ᵀ M_RB q̇.
        kinetic_added: ½ q̇ᵀ M_A q̇ (kinetic energy of the water, at rest far away).
        potential_gravity: U_g = Σ m_i g z_CoM,i.
        potential_buoyancy: U_B = −Σ ρ g V_i z_CoB,i.
    """

    kinetic_rigid: float
    kinetic_added: float
    potential_gravity: float
    potential_buoyancy: float

    @property
    def kinetic(self) -> float:
        """Kinetic energy, rigid plus added [J]."""
        return self.kinetic_rigid + self.kinetic_added

    @property
    def total(self) -> float:
        """Kinetic plus potential energy [J]."""
        return self.kinetic + self.potential_gravity + self.potential_buoyancy


@njit(cache=True)
def _hydro_along(
    chain, tree, link_ints, link_values, strips, q, v, currents, added, b_added, b_drag, b_buoyancy
):
    """:func:`~uvms_dyn.plant.kernels.hydro.hydro_terms` at every sample k, into row k of outputs.

    q, v: shape (N, nv); currents: shape (N, 3); added: shape (N, nv, nv); b_added, b_drag,
    b_buoyancy: shape (N, nv). One compiled loop: the per-call dispatch, which costs more
    than the arithmetic on a 5-joint arm, is paid once.
    """
    for k in range(q.shape[0]):
        terms = hydro_kernels.hydro_terms(
            chain, tree, link_ints, link_values, strips, q[k], v[k], currents[k]
        )
        added[k] = terms[0]
        b_added[k] = terms[1]
        b_drag[k] = terms[2]
        b_buoyancy[k] = terms[3]


def _samples(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a finite, C-contiguous float array of ``shape`` (None: any length)."""
    try:
        array = np.ascontiguousarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers, got {type(value).__name__} ({exc})") from None
    fits = array.ndim == len(shape) and all(
        n is None or n == m for n, m in zip(shape, array.shape, strict=True)
    )
    if not fits:
        parts = ["N" if n is None else str(n) for n in shape]
        expected = "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"
        raise InputError(f"{name}: expected shape {expected}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        index = tuple(int(i[0]) for i in np.nonzero(~np.isfinite(array)))
        raise InputError(f"{name}: entry {list(index)} is {array[index]}, expected a finite number")
    return array


def _time(t: object) -> float:
    try:
        value = float(t)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"t: expected a time in seconds, got {t!r}") from None
    if not math.isfinite(value):
        raise InputError(f"t: expected a finite time in seconds, got {t!r}")
    return value


class Plant:
    """Forward and inverse dynamics of an arm in water, on a fixed or a floating base.

    On a fixed base q, v and τ have the arm's size nv. On a floating base (``arm.vehicle``)
    they have the system's sizes: q is ``model.nq`` = 7 + nv (the vehicle's position [m] in
    the world and its quaternion (x, y, z, w), then the joints), v and τ ``model.nv`` = 6 + nv
    (the vehicle's LOCAL twist [v_b; ω_b] = Fossen's ν and the body wrench on it [f; n]
    [N, N m], then the joints). A quaternion must have unit length within 1e-6 (it is
    normalised).

    Args:
        arm: The arm (its Pinocchio model is copied, never modified).
        water: Density, gravity and current; default ``arm.water``.
        links: The arm's hydrodynamic links to use instead of ``arm.links`` (the same links
            with other coefficients, e.g. :func:`~uvms_dyn.plant.hydro.override_link`).
        payload: A payload held by the arm (:mod:`uvms_dyn.plant.payload`), or None.

    Attributes:
        arm: The arm.
        water: The water.
        payload: The payload, or None.
        vehicle: The vehicle (``arm.vehicle``), or None on a fixed base.
        nv: Number of arm joints.
        links: Every hydrodynamic link of the plant: the arm's (``links`` or ``arm.links``),
            then the payload's buoyancy link when there is a payload. (The vehicle's
            hydrodynamics come after them in the per-link arrays of :meth:`link_wrenches`.)
        model: Pinocchio model with gravity −g ẑ (a copy of ``arm.model``, with the
            payload's point mass added to the body that holds it).
        data: Pinocchio data used by every call (a plant is not thread-safe).
        sizes: (nq, nv, na): ``model.nq``, ``model.nv`` and the number of arm joints, int64.
    """

    def __init__(
        self,
        arm: ArmModel,
        water: Water | None = None,
        links: Sequence[LinkHydro] | None = None,
        payload: Payload | None = None,
    ):
        self.arm = arm
        self.water = arm.water if water is None else water
        self.payload = payload
        self.vehicle = arm.vehicle
        self.nv = arm.nv
        self.model = pin.Model(arm.model)
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -self.water.gravity, 0.0, 0.0, 0.0]))
        self.links = tuple(arm.links if links is None else links)
        if payload is not None:
            body = payload_body(self.model, payload)
            self.model.appendBodyToJoint(body.joint_id, body.inertia, pin.SE3.Identity())
            self.links = (*self.links, body.buoyancy)
        self.data = self.model.createData()
        self.sizes = np.array([self.model.nq, self.model.nv, arm.nv], dtype=np.int64)
        self._chain, self._tree = chain_layout(self.model)
        density = arm.water.density
        scale = self.water.density / density if density > 0.0 else 1.0
        self._links = link_table(self.links, self.water.density, self.water.gravity, scale)
        if self.vehicle is not None:
            self._links = with_vehicle(
                self._links, self.vehicle, self.water.density, self.water.gravity, scale
            )
        self._zeros = np.zeros(self.model.nv)
        # data.M and data.nle are numpy views of Pinocchio's storage, updated in place by
        # crba / nonLinearEffects: taken once, they save two conversions per evaluation.
        self._mass_view = self.data.M
        self._nle_view = self.data.nle
        links = self._links
        self._constants = (self._chain, self._tree, links.ints, links.values, links.strips)
        self._check_kinematics()

    @property
    def floating(self) -> bool:
        """Whether the arm rides a vehicle (a free-flyer root)."""
        return self.vehicle is not None

    def _check_kinematics(self) -> None:
        """Compare the kernel's joint poses with Pinocchio's at a fixed configuration."""
        q = pin.neutral(self.model)
        q[self.model.nq - self.nv :] = np.linspace(-0.7, 0.9, self.nv)
        if self.floating:
            q[:7] = (0.3, -0.2, 0.1, 0.1, -0.2, 0.3, 0.9)
            q[3:7] /= np.linalg.norm(q[3:7])
        rotation, position, *_ = kinematics.chain_kinematics(
            self._chain, self._tree, q, self._zeros, self.model.nv
        )
        pin.forwardKinematics(self.model, self.data, q)
        for j in range(self.model.njoints - 1):
            placement = self.data.oMi[j + 1]
            if not (
                np.allclose(rotation[j], placement.rotation, atol=1e-9)
                and np.allclose(position[j], placement.translation, atol=1e-9)
            ):
                raise ModelError(
                    f"{self.arm.path}: joint {self.model.names[j + 1]!r}: its motion is not "
                    "a rotation "
                    "about or translation along a fixed axis as the plant assumes"
                )

    # ------------------------------------------------------------------ validation helpers

    def _vector(self, name: str, value: ArrayLike | None, size: int | None = None) -> np.ndarray:
        """A velocity-sized vector (or ``size``), validated, writable and contiguous."""
        array = validate.vector(name, value, self.model.nv if size is None else size)
        # the kernels take writable contiguous arrays (one compiled signature)
        if not (array.flags.writeable and array.flags.c_contiguous):
            array = array.copy()
        return array

    def _configuration(self, q: ArrayLike) -> np.ndarray:
        """The configuration validated, shape (nq,); a vehicle's quaternion checked, normalised."""
        q = self._vector("q", q, self.model.nq)
        if self.floating:
            norm = float(np.linalg.norm(q[3:7]))
            if abs(norm - 1.0) > 1e-6:
                raise InputError(
                    f"q: the vehicle's quaternion q[3:7] = {q[3:7].tolist()} has norm {norm:.9g}, "
                    "expected a unit quaternion (x, y, z, w)"
                )
            q = q.copy()
            q[3:7] /= norm
        return q

    def _current(self, t: object) -> np.ndarray:
        return np.array(self.water.current.velocity(_time(t)), dtype=float)

    def _hydro(self, q: np.ndarray, v: np.ndarray, current: np.ndarray) -> tuple[np.ndarray, ...]:
        return hydro_kernels.hydro_terms(*self._constants, q, v, current)

    # ------------------------------------------------------------------ hot path

    def acceleration(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, current: np.ndarray
    ) -> np.ndarray:
        """v̇ [rad/s² | m/s²], shape (model.nv,), WITHOUT argument validation (the hot path).

        Args:
            q: Configuration [rad | m], float64 array of shape (model.nq,) (a unit
                quaternion on a floating base).
            v: Velocity [rad/s | m/s], float64 array of shape (model.nv,).
            tau: Generalized forces [N m | N], float64 array of shape (model.nv,).
            current: World current velocity [m/s], float64 array of shape (3,).

        Returns:
            The accelerations; NaN entries if the state made M singular.
        """
        pin.crba(self.model, self.data, q)
        pin.nonLinearEffects(self.model, self.data, q, v)
        return dynamics_kernels.forward_dynamics(
            *self._constants, q, v, current, self._mass_view, self._nle_view, tau
        )

    # ------------------------------------------------------------------ validated API

    def forward_dynamics(
        self, q: ArrayLike, v: ArrayLike, tau: ArrayLike, t: float = 0.0
    ) -> np.ndarray:
        """v̇ = M⁻¹(τ − b) [rad/s² | m/s²], shape (model.nv,).

        Args:
            q: Configuration [rad | m], shape (model.nq,).
            v: Velocity [rad/s | m/s], shape (model.nv,).
            tau: Generalized forces [N m | N], shape (model.nv,).
            t: Time [s] (for the current).

        Raises:
            InputError: wrong shape or non-finite entry (names the argument).
        """
        q, v, tau = self._configuration(q), self._vector("v", v), self._vector("tau", tau)
        return self.acceleration(q, v, tau, self._current(t))

    def terms(self, q: ArrayLike, v: ArrayLike, t: float = 0.0) -> DynamicsTerms:
        """Every term of M v̇ + b = τ separately (see :class:`DynamicsTerms`).

        Args:
            q: Configuration [rad | m], shape (model.nq,).
            v: Velocity [rad/s | m/s], shape (model.nv,).
            t: Time [s] (for the current).
        """
        q, v = self._configuration(q), self._vector("v", v)
        current = self._current(t)
        mass_rigid = pin.crba(self.model, self.data, q).copy()
        mass_rigid = np.triu(mass_rigid) + np.triu(mass_rigid, 1).T
        nonlinear = pin.nonLinearEffects(self.model, self.data, q, v).copy()
        gravity = pin.computeGeneralizedGravity(self.model, self.data, q).copy()
        added, b_added, b_drag, b_buoyancy, *_ = self._hydro(q, v, current)
        return DynamicsTerms(
            mass_rigid, added, nonlinear - gravity, gravity, b_buoyancy, b_added, b_drag
        )

    def terms_along(
        self, q: ArrayLike, v: ArrayLike, t: ArrayLike, currents: ArrayLike | None = None
    ) -> DynamicsTerms:
        """:meth:`terms` at every sample of a trajectory, each field with a leading sample axis.

        The arguments are validated once; the loop then calls Pinocchio (``crba``,
        ``nonLinearEffects``, ``computeGeneralizedGravity``) into preallocated arrays and the
        compiled hydrodynamics once for all samples, so sample k equals
        ``terms(q[k], v[k], t[k])``.

        Args:
            q: Configurations [rad | m], shape (N, model.nq) (unit quaternions on a floating
                base, normalised).
            v: Velocities [rad/s | m/s], shape (N, model.nv).
            t: Sample times [s], shape (N,) (for the current).
            currents: World current velocities [m/s], shape (N, 3), instead of the water's
                current at ``t`` (zeros: the same states in still water).

        Returns:
            The terms: mass_rigid and mass_added of shape (N, model.nv, model.nv), the forces
            of shape (N, model.nv).

        Raises:
            InputError: wrong shape or non-finite entry (names the argument and the sample).
        """
        model, data = self.model, self.data
        nv = model.nv
        q = _samples("q", q, (None, model.nq))
        count = q.shape[0]
        v = _samples("v", v, (count, nv))
        times = _samples("t", t, (count,))
        if currents is None:
            currents = self.water.current.velocities(times)
        currents = _samples("currents", currents, (count, 3))
        if self.floating:
            q = q.copy()
            q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
        mass_rigid = np.empty((count, nv, nv))
        nonlinear = np.empty((count, nv))
        gravity = np.empty((count, nv))
        mass_view, nle_view, gravity_view = self._mass_view, self._nle_view, data.g
        for k in range(count):
            pin.crba(model, data, q[k])
            mass_rigid[k] = mass_view
            pin.nonLinearEffects(model, data, q[k], v[k])
            nonlinear[k] = nle_view
            pin.computeGeneralizedGravity(model, data, q[k])
            gravity[k] = gravity_view
        mass_rigid = np.triu(mass_rigid) + np.swapaxes(np.triu(mass_rigid, 1), 1, 2)
        added = np.empty((count, nv, nv))
        b_added, b_drag, b_buoyancy = (np.empty((count, nv)) for _ in range(3))
        _hydro_along(*self._constants, q, v, currents, added, b_added, b_drag, b_buoyancy)
        return DynamicsTerms(
            mass_rigid, added, nonlinear - gravity, gravity, b_buoyancy, b_added, b_drag
        )

    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """M(q) = M_RB + M_A [kg m² | kg], shape (model.nv, model.nv), symmetric, PD."""
        return self.terms(q, self._zeros).mass

    def bias(self, q: ArrayLike, v: ArrayLike, t: float = 0.0) -> np.ndarray:
        """b(q, v, t) [N m | N], shape (model.nv,): everything but τ in M v̇ + b = τ."""
        return self.terms(q, v, t).bias

    def inverse_dynamics(
        self, q: ArrayLike, v: ArrayLike, qdd: ArrayLike, t: float = 0.0
    ) -> np.ndarray:
        """τ = M v̇ + b [N m | N], shape (model.nv,), for accelerations ``qdd``, (model.nv,)."""
        qdd = self._vector("qdd", qdd)
        terms = self.terms(q, v, t)
        return terms.mass @ qdd + terms.bias

    def link_wrenches(self, q: ArrayLike, v: ArrayLike, t: float = 0.0) -> LinkWrenches:
        """Relative twist and hydrodynamic wrenches of every link in :attr:`links` order.

        On a floating base one more row follows the links: the vehicle's, in its body frame.
        """
        q, v = self._configuration(q), self._vector("v", v)
        *_, nu_r, w_added, w_drag, w_buoyancy = self._hydro(q, v, self._current(t))
        return LinkWrenches(nu_r, -w_added, w_drag, w_buoyancy)

    def energy(self, q: ArrayLike, v: ArrayLike) -> Energy:
        """Kinetic (rigid + added, water at rest) and potential (gravity + buoyancy) energy [J].

        The buoyancy's potential sums over the links and, on a floating base, the vehicle.
        """
        q, v = self._configuration(q), self._vector("v", v)
        terms = self.terms(q, v)
        potential_gravity = pin.computePotentialEnergy(self.model, self.data, q)
        pin.forwardKinematics(self.model, self.data, q)
        bodies = [(link.joint_id, link.center_of_buoyancy, link.volume) for link in self.links]
        if self.vehicle is not None:
            bodies.append((1, self.vehicle.center_of_buoyancy, self.vehicle.volume))
        heights = [self.data.oMi[joint].act(np.asarray(center))[2] for joint, center, _ in bodies]
        volumes = np.array([volume for *_, volume in bodies])
        potential_buoyancy = (
            -self.water.density * self.water.gravity * float(np.dot(volumes, heights))
        )
        return Energy(
            0.5 * float(v @ terms.mass_rigid @ v),
            0.5 * float(v @ terms.mass_added @ v),
            float(potential_gravity),
            potential_buoyancy,
        )

    def momentum(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """The system's momentum in the world frame, rigid plus added, water at rest [N s, N m s].

        h_W = Σ_j X_Wj* (I_j + Σ_i M_A,i) ν_j over the bodies j (the vehicle's included):
        linear momentum, then angular momentum about the world origin, shape (6,). On a
        floating base this is [R p_lin; R p_ang + p × R p_lin] with p_b = (M v)[0:6] the
        vehicle's generalized momentum in its body frame; it is conserved when the only
        forces are internal (joint torques), the water is ideal (no drag, no current) and
        g = 0.

        Args:
            q: Configuration [rad | m], shape (model.nq,).
            v: Velocity [rad/s | m/s], shape (model.nv,).
        """
        q, v = self._configuration(q), self._vector("v", v)
        rotation, position, twist, _, _ = kinematics.chain_kinematics(
            self._chain, self._tree, q, v, self.model.nv
        )
        inertia = rigid_tables(self.model).inertia.reshape(-1, 6, 6)
        for i, joint in enumerate(self._links.ints[:, 0]):
            inertia[joint] += self._links.values[i, LINK_ADDED : LINK_ADDED + 36].reshape(6, 6)
        total = np.zeros(6)
        for j in range(len(twist)):
            local = inertia[j] @ twist[j]
            linear = rotation[j] @ local[:3]
            total[:3] += linear
            total[3:] += rotation[j] @ local[3:] + np.cross(position[j], linear)
        return total

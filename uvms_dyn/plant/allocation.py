"""Thrust allocation: a demanded body wrench τ_d → thrusts f within their limits, and the slack.

Fossen (2021, eqs. 11.35 and 11.38): min fᵀWf + sᵀQs subject to T f = τ_d + s and
f_min <= f <= f_max, with T the vehicle's configuration matrix (``Vehicle.configuration_matrix``,
columns [d_i; r_i × d_i]), W (m,) and Q (6,) diagonal positive weights, the wrench
[X Y Z K M N] in the body frame (FLU) [N | N m]. Without the bounds the solution is
f = W⁻¹Tᵀ(TW⁻¹Tᵀ + Q⁻¹)⁻¹ τ_d, whose limit for Q → ∞ is the weighted pseudo-inverse
W⁻¹Tᵀ(TW⁻¹Tᵀ)⁻¹ τ_d. A finite Q lets the slack take a small part of every demand, about
τ_d/(1 + q σ²) along a direction in which the thrusters give σ² = eigenvalue of TW⁻¹Tᵀ; a
large part only of a demand outside the attainable set, where the thrusters saturate. The
QP is solved exactly, by an active-set method compiled in
:mod:`uvms_dyn.plant.kernels.allocation` (its docstring gives the method and why it ends).

Passive DOFs (``Vehicle.passive``) are not allocated: their weight in Q is 0, so the
thrusters do nothing for them, their demand is ignored, and their slack is whatever wrench
the thrust gives there.

:func:`check_allocatable` refuses a layout that cannot produce a commanded (non-passive)
DOF; :class:`Allocator` checks it on construction.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from uvms_dyn import validate
from uvms_dyn.errors import InputError, ModelError, UvmsError
from uvms_dyn.plant.kernels import allocation as kernels
from uvms_dyn.plant.vehicle import VEHICLE_DOFS, Vehicle

DEFAULT_WRENCH_WEIGHT = 1e4
"""q of every commanded DOF unless given [1/N² | 1/(N m)²], with w = 1 [1/N²]. Where no bound
binds, s = −(I + q TTᵀ)⁻¹ τ_d, so |s| <= |τ_d|/(1 + q λ_min(TTᵀ)) (2-norms): 1.7e-3 of the
demand on the BlueROV2 Heavy (λ_min = 0.057, its short lever arms), 2.8e-4 on UVIC-I."""

REACH_TOLERANCE = 1e-9
"""Relative tolerance of :func:`check_allocatable`: of the largest entry of T (a row below it
reaches nothing), of the largest singular value (rank) and of the thrusters' largest
wrench (reach in a direction)."""


def commanded_dofs(vehicle: Vehicle) -> tuple[str, ...]:
    """The DOFs the vehicle does not declare passive, in the order of ``VEHICLE_DOFS``."""
    return tuple(dof for dof in VEHICLE_DOFS if dof not in vehicle.passive)


def check_allocatable(vehicle: Vehicle) -> None:
    """Check that the vehicle's thrusters can produce every commanded DOF, alone and both ways.

    Three conditions, each on T restricted to the commanded rows and to the thrusters with
    f_max > f_min (the others cannot push), checked in this order:

    1. every commanded row has an entry (some thruster reaches that DOF);
    2. the rows are independent (rank = their number): adding the DOFs one by one in the
       order of :data:`~uvms_dyn.plant.vehicle.VEHICLE_DOFS`, each raises the rank;
    3. for each commanded DOF and each sign, some thrust within the limits gives a wrench
       along that DOF alone (zero on the other commanded DOFs). With 3 holding for all, the
       attainable wrenches hold a neighbourhood of 0: every direction can be produced. It
       fails with rank 6 too, e.g. with thrusters that push one way only.

    Args:
        vehicle: The vehicle (its file is named in the error).

    Raises:
        ModelError: the first condition that fails, in one line naming the vehicle file and
            the DOF, unless the file declares that DOF passive.
    """
    commanded = commanded_dofs(vehicle)
    if not commanded:
        return
    rows = [VEHICLE_DOFS.index(dof) for dof in commanded]
    thrusters = vehicle.thrusters
    usable = [i for i, th in enumerate(thrusters) if th.f_max > th.f_min]
    matrix = vehicle.configuration_matrix[np.ix_(rows, usable)]
    hint = "declare it in <passive dofs=...> or add a thruster that reaches it"
    scale = float(np.abs(matrix).max(initial=0.0))
    for row, dof in zip(matrix, commanded, strict=True):
        if not np.abs(row).max(initial=0.0) > REACH_TOLERANCE * scale:
            raise ModelError(f"{vehicle.path}: no thruster reaches {dof}; {hint}")
    unit = matrix / np.linalg.norm(matrix, axis=1, keepdims=True)
    for count in range(2, len(commanded) + 1):
        values = np.linalg.svd(unit[:count], compute_uv=False)
        if values[-1] <= REACH_TOLERANCE * values[0]:
            dof = commanded[count - 1]
            others = ", ".join(commanded[: count - 1])
            raise ModelError(
                f"{vehicle.path}: the thrusters cannot produce {dof} independently of {others} "
                f"(the configuration matrix over those DOFs has rank {count - 1}); {hint}"
            )
    from scipy.optimize import linprog  # 0.3 s to import: only a vehicle in DP pays it

    lower = np.array([thrusters[i].f_min for i in usable])
    upper = np.array([thrusters[i].f_max for i in usable])
    largest = float(np.abs(matrix).sum(axis=1).max() * np.maximum(-lower, upper).max())
    n = len(commanded)
    for index, dof in enumerate(commanded):
        for sign in (1.0, -1.0):
            direction = np.zeros((n, 1))
            direction[index] = -sign
            reach = linprog(
                c=np.concatenate([np.zeros(len(usable)), [-1.0]]),
                A_eq=np.hstack([matrix, direction]),
                b_eq=np.zeros(n),
                bounds=[*zip(lower, upper, strict=True), (0.0, None)],
                method="highs",
            )
            if not reach.status == 0 or -reach.fun <= REACH_TOLERANCE * largest:
                way = "+" if sign > 0 else "-"
                raise ModelError(
                    f"{vehicle.path}: no thrust within the limits gives {way}{dof} with zero "
                    f"on the other commanded DOFs; {hint}"
                )


class Allocation(NamedTuple):
    """One allocation's result.

    Attributes:
        thrust: f, each thruster's thrust [N], shape (m,), within [f_min, f_max].
        slack: s = T f − τ_d, body frame [N | N m], shape (6,) (on a passive DOF: the wrench
            the thrust gives there).
        solves: The active-set method's Cholesky solves (its iterations).
        saturated: How many thrusters sit on a bound (f_min or f_max).
        status: Each thruster's bound, shape (m,), int64: −1 at f_min, 0 between, +1 at
            f_max (pass it as ``start`` to warm-start the next allocation).
    """

    thrust: np.ndarray
    slack: np.ndarray
    solves: int
    saturated: int
    status: np.ndarray


class Allocator:
    """The thrust allocation of one vehicle (module docstring).

    Args:
        vehicle: A vehicle with thrusters; checked by :func:`check_allocatable`.
        thrust_weight: w, the diagonal of W [1/N²], shape (m,), each > 0 (default 1).
        wrench_weight: q, the diagonal of Q [1/N² | 1/(N m)²], shape (6,), each commanded
            DOF's > 0 (default :data:`DEFAULT_WRENCH_WEIGHT`); a passive DOF's entry is
            replaced by 0.

    Raises:
        ModelError: a layout :func:`check_allocatable` refuses.
        InputError: a weight of the wrong shape, not finite, or not > 0 (named).

    Attributes:
        vehicle: The vehicle.
        commanded: The commanded DOFs (:func:`commanded_dofs`).
        problem: The packed problem (an ``AllocationProblem`` of
            :mod:`uvms_dyn.plant.kernels.allocation`), read-only; its ``wrench_weight`` is 0
            on the passive DOFs.
        thrust_weight: w, shape (m,), read-only.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        thrust_weight: ArrayLike | None = None,
        wrench_weight: ArrayLike | None = None,
    ):
        check_allocatable(vehicle)
        self.vehicle = vehicle
        self.commanded = commanded_dofs(vehicle)
        m = len(vehicle.thrusters)
        w = (
            np.ones(m)
            if thrust_weight is None
            else validate.vector("thrust_weight", thrust_weight, m)
        )
        if np.any(w <= 0.0):
            index = int(np.flatnonzero(w <= 0.0)[0])
            raise InputError(
                f"thrust_weight entry {index} ({vehicle.thrusters[index].name}) is {w[index]:g}, "
                "expected > 0"
            )
        q = (
            np.full(6, DEFAULT_WRENCH_WEIGHT)
            if wrench_weight is None
            else validate.vector("wrench_weight", wrench_weight, 6).copy()
        )
        for index, dof in enumerate(VEHICLE_DOFS):
            if dof in vehicle.passive:
                q[index] = 0.0
            elif not q[index] > 0.0:
                raise InputError(
                    f"wrench_weight entry {index} ({dof}) is {q[index]:g}, expected > 0 "
                    "(a DOF that is not allocated is declared passive in the vehicle file)"
                )
        self.thrust_weight = w.copy()
        self.thrust_weight.setflags(write=False)
        self.problem = kernels.allocation_problem(
            vehicle.configuration_matrix,
            w,
            q,
            np.array([th.f_min for th in vehicle.thrusters]).reshape(m),
            np.array([th.f_max for th in vehicle.thrusters]).reshape(m),
        )
        for array in self.problem:
            array.setflags(write=False)
        self._scratch = kernels.allocation_scratch(m)

    @property
    def size(self) -> int:
        """The number of thrusters m."""
        return self.problem.lower.shape[0]

    def allocate(self, demand: ArrayLike, start: ArrayLike | None = None) -> Allocation:
        """The thrusts for a demanded wrench: the exact optimum of the QP.

        Args:
            demand: τ_d, the body wrench [X Y Z K M N] [N | N m], FLU, shape (6,) (its
                passive DOFs' entries are ignored).
            start: The working set to start from, shape (m,), entries −1, 0 or +1 (the
                ``status`` of a previous allocation, a warm start); default all 0. The
                optimum does not depend on it, only the number of solves.

        Raises:
            InputError: a demand or start of the wrong shape or not finite, a start entry
                other than −1, 0, +1.
            UvmsError: the method did not end in ``MAX_ITERATIONS`` solves (never seen; it
                would be a defect, named with the demand).
        """
        tau = validate.vector("demand", demand, 6)
        status = np.zeros(self.size, dtype=np.int64)
        if start is not None:
            given = validate.vector("start", start, self.size)
            if not np.all(np.isin(given, (-1.0, 0.0, 1.0))):
                raise InputError(f"start: entries must be -1, 0 or +1, got {given.tolist()}")
            status[:] = given
        thrust = np.empty(self.size)
        slack = np.empty(6)
        solves, saturated = kernels.allocate_into(
            self.problem, tau, status, thrust, slack, self._scratch
        )
        if solves < 0:
            raise UvmsError(
                f"allocation for {self.vehicle.path.name}: no optimum after "
                f"{kernels.MAX_ITERATIONS} solves for the demand {tau.tolist()}"
            )
        return Allocation(thrust, slack, int(solves), int(saturated), status)

    def cost(self, allocation: Allocation) -> float:
        """fᵀWf + sᵀQs of an allocation (the objective it minimizes)."""
        f, s = allocation.thrust, allocation.slack
        return float(f @ (self.thrust_weight * f) + s @ (self.problem.wrench_weight * s))

"""The actuated plant linearized about a point: ẏ ≈ A (y − y*) + B (U − U*), continuous time.

Fixed base only (a floating base is refused by :meth:`ActuatedPlant.linearize
<uvms_dyn.plant.actuated.ActuatedPlant.linearize>`). State y = [q, v, x_act] (na joints each:
[rad | m], [rad/s | m/s] and the actuators' state, :mod:`uvms_dyn.plant.actuator`), input U the
delayed command voltages [V], shape (na,). With M = M_RB + M_A the TOTAL mass matrix (rigid plus
added, as the plant assembles it), a = M⁻¹(τ_act − b) the acceleration at the point and
ID(q, v, a) = M(q) a + b(q, v) its inverse dynamics::

    ∂a/∂q = −M⁻¹ (∂τ_RNEA/∂q + ∂h/∂q)
    ∂a/∂v = −M⁻¹ (∂τ_RNEA/∂v + ∂h/∂v − ∂τ_act/∂v)
    ∂a/∂x = M⁻¹ ∂τ_act/∂x,   ∂a/∂U = M⁻¹ ∂τ_act/∂U
    h(q, v) = M_A(q) a + b_A(q, v) + b_D(q, v) + b_B(q, v)      (a held at the point)

because ID(q, v, a(q, v, x, U)) = τ_act(x, U, v) for all arguments. The rigid part is
Pinocchio's ``computeRNEADerivatives`` at that a (analytic; gravity included, the model's
gravity is the water's). ``computeABADerivatives`` is not used: it inverts M_RB alone and
knows nothing of the added mass. The hydrodynamic part h (added-mass bias, drag, buoyancy: the
compiled :func:`~uvms_dyn.plant.kernels.hydro.hydro_terms`) and the actuators' torque and state
rate (the compiled :func:`~uvms_dyn.plant.kernels.actuator.actuator_output`) are
differentiated by central differences.

Finite differences. Step h_i = ε^(1/3)·max(s_i, |p_i|) ≈ 6.06e-6·max(s_i, |p_i|) for the
coordinate p_i (ε = 2.2e-16), with s_i the scale over which f changes near 0: 1 for q [rad],
q̇ in the hydrodynamics, x and U [V]; for q̇ in a valve's friction its smoothing speeds,
min(q̇_s, v_s) (0.002 rad/s on the pool arm, whose tanh(q̇/q̇_s) has a third derivative of
~10⁹ per (rad/s)³; :func:`friction_scale`). This is the step that balances the truncation
error h²|f‴|/6 of a central difference against its rounding error ≈ ε|f|/h: both are then
≈ ε^(2/3) ≈ 4e-11 relative for a function whose derivatives are of the size of the function over
changes of s in p. The error of every differenced entry is estimated as

    |D(2h) − D(h)|/3  +  ε·|f|/h

(the first term is Richardson's estimate of the h² truncation term of D(h), the second the
rounding of the two evaluations, |f| their largest entry: of the whole vector for the
hydrodynamics, of the joint's own for an actuator) and carried through M⁻¹ by |M⁻¹|;
:attr:`Linearization.error_A` and :attr:`~Linearization.error_B` hold it entry by entry, zero
where the entry is exact (the q̇ = v rows). At a kink of the actuator (the deadband edge
|U| = U₀, the saturation |U| = U_max, the torque clip |B_h (K_v x − q̇)| = τ_max) within a step
of the point, the central difference is the mean of the two one-sided slopes and the estimate
does not see it: linearize away from them. Joint j's actuator depends on joint j's x, U and q̇
only, so the actuators are differenced for all joints at once (:func:`diagonal_difference`,
four evaluations per argument).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from uvms_dyn.errors import OptionalDependencyError
from uvms_dyn.plant.kernels import actuator as actuator_kernels
from uvms_dyn.plant.kernels import dynamics as dynamics_kernels
from uvms_dyn.plant.kernels import hydro as hydro_kernels
from uvms_dyn.plant.kernels.actuator import A_MODEL, A_STICTION, A_STRIBECK_SPEED, A_VELOCITY_SCALE

EPSILON = float(np.finfo(float).eps)
"""Machine epsilon of float64."""
STEP = EPSILON ** (1.0 / 3.0)
"""Relative central-difference step (≈ 6.06e-6), times max(s, |p|) for coordinate p of scale s."""
HydroTables = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(chain, tree, link_ints, link_values, strips): the plant's tables for the compiled kernels."""
INSTALL_HINT = "python-control is not installed: pip install 'uvms-dyn[analysis]'"
"""The one-line message when :meth:`Linearization.to_statespace` cannot import ``control``."""


class Difference(NamedTuple):
    """A Jacobian by central differences and its error estimate (module docstring).

    Attributes:
        jacobian: ∂f/∂p, shape (m, k).
        error: Estimated absolute error of each entry, shape (m, k), >= 0.
    """

    jacobian: np.ndarray
    error: np.ndarray


class Linearization(NamedTuple):
    """ẏ ≈ A (y − y*) + B (U − U*) about one point of a fixed-base actuated plant.

    Attributes:
        A: ∂ẏ/∂y, shape (3 na, 3 na): rows and columns [q, v, x_act] [1/s | 1/s² | ...].
        B: ∂ẏ/∂U, shape (3 na, na), per volt of the delayed command.
        error_A: Estimated absolute error of every entry of A, shape of A (module docstring).
        error_B: Estimated absolute error of every entry of B, shape of B.
        state: The point y*, shape (3 na,).
        command: The delayed command U* [V], shape (na,).
        time: The time t [s] (the current is the water's at t).
        state_names: ``q_<joint>``, ``v_<joint>``, ``x_<joint>`` in the order of y.
        input_names: ``U_<joint>``.
    """

    A: np.ndarray
    B: np.ndarray
    error_A: np.ndarray
    error_B: np.ndarray
    state: np.ndarray
    command: np.ndarray
    time: float
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]

    def to_statespace(self) -> Any:
        """The linearization as python-control's continuous-time ``StateSpace``.

        Outputs are the states (C = I, D = 0), named as the states; inputs the commands.

        Raises:
            OptionalDependencyError: python-control is not installed (the ``analysis`` extra).
        """
        control = import_control()
        n, m = self.B.shape
        return control.ss(
            self.A, self.B, np.eye(n), np.zeros((n, m)),
            states=list(self.state_names), inputs=list(self.input_names),
            outputs=list(self.state_names), name="actuated_plant",
        )  # fmt: skip


def import_control() -> Any:
    """The ``control`` module (python-control), imported on first use.

    Raises:
        OptionalDependencyError: it is not installed.
    """
    try:
        import control
    except ImportError:
        raise OptionalDependencyError(INSTALL_HINT) from None
    return control


def central_difference(function: Any, point: np.ndarray) -> Difference:
    """∂f/∂p at ``point`` by central differences with the module's step and error estimate.

    Args:
        function: p ↦ f(p), shape (k,) → (m,).
        point: p*, shape (k,).
    """
    columns, errors = [], []
    for i in range(point.size):
        h = STEP * max(1.0, abs(float(point[i])))
        values = []
        for offset in (h, -h, 2.0 * h, -2.0 * h):
            shifted = point.copy()
            shifted[i] += offset
            values.append(np.asarray(function(shifted), dtype=float))
        near = (values[0] - values[1]) / (2.0 * h)
        far = (values[2] - values[3]) / (4.0 * h)
        size = float(np.abs(np.concatenate(values[:2])).max(initial=0.0))
        columns.append(near)
        errors.append(np.abs(far - near) / 3.0 + EPSILON * size / h)
    return Difference(np.array(columns).T, np.array(errors).T)


def diagonal_difference(
    function: Any, point: np.ndarray, scale: np.ndarray | float = 1.0
) -> Difference:
    """Central differences of an f whose column j depends on p_j alone, and their error.

    Every coordinate is stepped at once (four evaluations in all), with the module's step.

    Args:
        function: p ↦ f(p), shape (k,) → (r, k).
        point: p*, shape (k,).
        scale: s of each coordinate (module docstring), shape (k,) or a number.

    Returns:
        jacobian[:, j] = ∂f[:, j]/∂p_j and its error estimate, shape (r, k) each.
    """
    h = STEP * np.maximum(scale, np.abs(point))
    values = [np.asarray(function(point + s * h), dtype=float) for s in (1.0, -1.0, 2.0, -2.0)]
    near = (values[0] - values[1]) / (2.0 * h)
    far = (values[2] - values[3]) / (4.0 * h)
    size = np.maximum(np.abs(values[0]), np.abs(values[1]))
    return Difference(near, np.abs(far - near) / 3.0 + EPSILON * size / h)


def friction_scale(actuators: np.ndarray) -> np.ndarray:
    """The speed scale s of each joint's actuator [rad/s | m/s], shape (na,) (module docstring).

    min(1, q̇_s, v_s) for a valve (v_s only with stiction), 1 for the other models.
    """
    scale = np.ones(actuators.shape[0])
    valve = actuators[:, A_MODEL] == 2.0
    scale[valve] = np.minimum(1.0, actuators[valve, A_VELOCITY_SCALE])
    sticky = valve & (actuators[:, A_STICTION] > 0.0)
    scale[sticky] = np.minimum(scale[sticky], actuators[sticky, A_STRIBECK_SPEED])
    return scale


def linearize(
    model: pin.Model,
    data: pin.Data,
    hydro_tables: HydroTables,
    actuators: np.ndarray,
    current: np.ndarray,
    point: tuple[np.ndarray, np.ndarray, float],
    names: tuple[str, ...],
) -> Linearization:
    """The linearization of a fixed-base actuated plant at (y*, U*, t) (module docstring).

    Arguments are trusted (:meth:`ActuatedPlant.linearize
    <uvms_dyn.plant.actuated.ActuatedPlant.linearize>` validates them).

    Args:
        model: The plant's Pinocchio model (nq = nv = na), gravity the water's.
        data: Its data (overwritten).
        hydro_tables: (chain, tree, link_ints, link_values, strips) of the plant's kernels.
        actuators: The actuator bank's packed parameters, shape (na, ACTUATOR_WIDTH).
        current: The world current velocity at t [m/s], shape (3,).
        point: (y*, U*, t): the state, shape (3 na,), the delayed command [V], shape (na,),
            and the time [s].
        names: The joint names in velocity order, na of them.
    """
    y, command, t = point
    n = model.nv
    q, v, x = y[:n].copy(), y[n : 2 * n].copy(), y[2 * n : 3 * n].copy()
    torque, _ = actuator_kernels.actuator_output(actuators, x, command, v)
    pin.crba(model, data, q)
    pin.nonLinearEffects(model, data, q, v)
    acceleration = dynamics_kernels.forward_dynamics(
        *hydro_tables, q, v, current, data.M, data.nle, torque
    )
    rigid = np.triu(data.M) + np.triu(data.M, 1).T
    dtau_dq, dtau_dv, _ = (
        np.array(d) for d in pin.computeRNEADerivatives(model, data, q, v, acceleration)
    )

    def hydro(q_: np.ndarray, v_: np.ndarray) -> np.ndarray:
        added, b_added, b_drag, b_buoyancy, *_ = hydro_kernels.hydro_terms(
            *hydro_tables, q_, v_, current
        )
        return added @ acceleration + b_added + b_drag + b_buoyancy

    by_q = central_difference(lambda p: hydro(p, v), q)
    by_v = central_difference(lambda p: hydro(q, p), v)
    added, *_ = hydro_kernels.hydro_terms(*hydro_tables, q, v, current)
    inverse = np.linalg.inv(rigid + added)
    bound = np.abs(inverse)

    def actuator(x_: np.ndarray, u_: np.ndarray, v_: np.ndarray) -> np.ndarray:
        """τ [N m | N] and ẋ of every joint, rows of shape (2, na)."""
        return np.array(actuator_kernels.actuator_output(actuators, x_, u_, v_))

    (tau_x, rate_x), (etau_x, erate_x) = diagonal_difference(lambda p: actuator(p, command, v), x)
    (tau_u, rate_u), (etau_u, erate_u) = diagonal_difference(lambda p: actuator(x, p, v), command)
    (tau_v, rate_v), (etau_v, erate_v) = diagonal_difference(
        lambda p: actuator(x, command, p), v, friction_scale(actuators)
    )

    A = np.zeros((3 * n, 3 * n))
    B = np.zeros((3 * n, n))
    error_A = np.zeros_like(A)
    error_B = np.zeros_like(B)
    A[:n, n : 2 * n] = np.eye(n)
    A[n : 2 * n, :n] = -inverse @ (dtau_dq + by_q.jacobian)
    A[n : 2 * n, n : 2 * n] = -inverse @ (dtau_dv + by_v.jacobian - np.diag(tau_v))
    A[n : 2 * n, 2 * n :] = inverse * tau_x
    A[2 * n :, n : 2 * n] = np.diag(rate_v)
    A[2 * n :, 2 * n :] = np.diag(rate_x)
    B[n : 2 * n] = inverse * tau_u
    B[2 * n :] = np.diag(rate_u)
    error_A[n : 2 * n, :n] = bound @ by_q.error
    error_A[n : 2 * n, n : 2 * n] = bound @ (by_v.error + np.diag(etau_v))
    error_A[n : 2 * n, 2 * n :] = bound * etau_x
    error_A[2 * n :, n : 2 * n] = np.diag(erate_v)
    error_A[2 * n :, 2 * n :] = np.diag(erate_x)
    error_B[n : 2 * n] = bound * etau_u
    error_B[2 * n :] = np.diag(erate_u)
    state_names = tuple(f"{kind}_{name}" for kind in ("q", "v", "x") for name in names)
    state, command = y.copy(), command.copy()
    for array in (A, B, error_A, error_B, state, command):
        array.setflags(write=False)
    inputs = tuple(f"U_{name}" for name in names)
    return Linearization(A, B, error_A, error_B, state, command, float(t), state_names, inputs)

"""Fixed-step integrators on a flat state vector: classical RK4 and the ROS34PW2 Rosenbrock-W step.

The derivative is any callable ``derivative(t, y, *args) -> ẏ`` with y and ẏ
float64 vectors of the same shape (n,); extra arguments (e.g. the delayed actuator
command, held over the step) are passed unchanged to all stages. For the arm,
:meth:`uvms_dyn.plant.actuated.ActuatedPlant.derivative` is such a callable. These
are the validated Python references of the compiled plant steps in
:mod:`uvms_dyn.plant.kernels.advance`; the RK4 stage combinations run compiled
(:func:`uvms_dyn.plant.kernels.integrate.axpy`,
:func:`~uvms_dyn.plant.kernels.integrate.rk4_combine`): in numpy they would cost ~1 µs
per operation, about 8 µs of a ~35 µs plant step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from uvms_dyn import validate
from uvms_dyn.errors import InputError
from uvms_dyn.plant.kernels import integrate as kernels
from uvms_dyn.plant.kernels import rosenbrock

Derivative = Callable[..., np.ndarray]
StiffPart = Callable[..., tuple[np.ndarray, np.ndarray]]
"""``stiff_part(y, *args) -> (M, D)`` for a state y = [q, v, x] of shape (n,): the mass
matrix M, shape (m, m), and the damping D, shape (m,), of the velocity rows v = y[m:2m]
(the stiff Jacobian block ∂v̇/∂v ≈ −M⁻¹ diag(D))."""


Project = Callable[[np.ndarray], np.ndarray]
"""``normalise(y) -> y``: the projection after a step of a state on an embedding (the vehicle's
quaternion divided by its norm: :meth:`uvms_dyn.plant.actuated.ActuatedPlant.normalise`)."""


def rk4_step(
    derivative: Derivative,
    t: float,
    y: np.ndarray,
    h: float,
    *args: Any,
    normalise: Project | None = None,
) -> np.ndarray:
    """One RK4 step of size h [s] from (t, y); returns y(t + h), a new array.

    No argument validation (hot path): y and every ẏ must be float64 vectors of
    shape (n,), h > 0. ``normalise`` projects the new state (a floating base's quaternion).
    """
    half = 0.5 * h
    k1 = derivative(t, y, *args)
    k2 = derivative(t + half, kernels.axpy(y, half, k1), *args)
    k3 = derivative(t + half, kernels.axpy(y, half, k2), *args)
    k4 = derivative(t + h, kernels.axpy(y, h, k3), *args)
    out = kernels.rk4_combine(y, h, k1, k2, k3, k4)
    return out if normalise is None else normalise(out)


def rosenbrock_step(
    derivative: Derivative,
    stiff_part: StiffPart,
    t: float,
    y: np.ndarray,
    h: float,
    *args: Any,
    velocity_rows: slice | None = None,
    normalise: Project | None = None,
) -> np.ndarray:
    """One ROS34PW2 Rosenbrock-W step of size h [s] from (t, y); returns y(t + h), a new array.

    W acts on the velocity rows only, W = −M⁻¹ diag(D) with (M, D) = ``stiff_part(y, *args)``
    at the start of the step; the scheme and its coefficients are those of
    :mod:`uvms_dyn.plant.kernels.rosenbrock`. No argument validation (hot path).
    ``velocity_rows`` are the rows of the velocity in y (default m … 2m for an m × m mass
    matrix: y = [q, v, x] with q and v of one size); ``normalise`` projects the new state.
    """
    mass, damping = stiff_part(y, *args)
    m = mass.shape[0]
    velocity = slice(m, 2 * m) if velocity_rows is None else velocity_rows
    factor = np.linalg.cholesky(mass + h * rosenbrock.GAMMA * np.diag(damping))
    k = np.zeros((4, y.shape[0]))
    for i in range(4):
        force = derivative(t + rosenbrock.STAGE_TIMES[i] * h, y + rosenbrock.ALPHA[i] @ k, *args)
        k[i] = h * force
        coupled = rosenbrock.GAMMAS[i] @ k[:, velocity]
        rhs = h * (mass @ force[velocity]) - h * damping * coupled
        k[i, velocity] = np.linalg.solve(factor.T, np.linalg.solve(factor, rhs))
    out = y + rosenbrock.WEIGHTS @ k
    return out if normalise is None else normalise(out)


def rk4_solve(
    derivative: Derivative,
    y0: object,
    h: float,
    steps: int,
    t0: float = 0.0,
    args: tuple[Any, ...] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate ``steps`` RK4 steps of size h [s] from y0 at t0 [s].

    Args:
        derivative: ``derivative(t, y, *args) -> ẏ``.
        y0: Initial state, shape (n,).
        h: Step [s], > 0.
        steps: Number of steps, >= 0.
        t0: Initial time [s].
        args: Extra arguments of ``derivative``, constant over the run.

    Returns:
        (times, states): shape (steps + 1,) [s] and (steps + 1, n), including the start.

    Raises:
        InputError: non-finite y0, h <= 0 or a negative number of steps.
    """
    y = np.array(y0, dtype=float)
    y = np.array(validate.vector("y0", y.ravel(), y.size))
    h = validate.positive("h", h)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
        raise InputError(f"steps: expected an integer >= 0, got {steps!r}")
    states = np.empty((steps + 1, y.size))
    states[0] = y
    for k in range(steps):
        y = rk4_step(derivative, t0 + k * h, y, h, *args)
        states[k + 1] = y
    return t0 + h * np.arange(steps + 1), states

"""The water around the arm: density, gravity, viscosity and the current.

A current model gives the irrotational, spatially uniform current velocity
v_c(t) [m/s], shape (3,), in the world frame (``base_link``, z up) at time
t [s]. Every model is deterministic: the same parameters and seed give the
same velocities, whatever the order or spacing of the queries. The plant uses
v_c through the velocity of each link relative to the water and treats the
current as quasi-steady: the forces of the *fluid's* acceleration
(Froude–Krylov and added-mass terms in v̇_c) are not modelled.

Models (:data:`CURRENT_MODELS`, built by name with :func:`make_current`):

* ``constant``: a fixed vector.
* ``gauss_markov``: speed V, azimuth ψ and elevation θ, each a bounded
  first-order Gauss–Markov process ẋ = −μ(x − x̄) + σw (w unit white noise),
  discretised exactly about its mean x̄ every ``sample_time``,
  x_{k+1} = x̄ + e^{−μΔt}(x_k − x̄) + σ√((1 − e^{−2μΔt})/(2μ))·N(0,1), then
  clamped to [minimum, maximum]; v_c = V (cos ψ cos θ, sin ψ cos θ, sin θ),
  linearly interpolated between samples so that it is continuous in t.
  Its unclamped stationary law is N(x̄, σ²/(2μ)).
* ``piecewise``: linear interpolation through (time, velocity) knots, held
  constant before the first and after the last.
* ``sinusoidal``: v_c = mean + amplitude · sin(2π t/period + phase).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, Protocol

import numpy as np

from uvms_dyn import validate
from uvms_dyn.errors import InputError

#: Names accepted by :func:`make_current`.
CURRENT_MODELS = ("constant", "gauss_markov", "piecewise", "sinusoidal")


class CurrentModel(Protocol):
    """Anything that gives the world current velocity at a time."""

    def velocity(self, t: float) -> np.ndarray:
        """World current velocity v_c(t) [m/s], shape (3,), for time t [s]."""
        ...

    def velocities(self, times: np.ndarray) -> np.ndarray:
        """World current velocities [m/s], shape (k, 3), at the times [s] of shape (k,)."""
        ...


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


class ConstantCurrent:
    """A current that never changes.

    Args:
        velocity: World current velocity [m/s], shape (3,).
    """

    def __init__(self, velocity: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0)):
        self._velocity = _readonly(validate.vector("current velocity", velocity, 3).copy())

    def velocity(self, t: float) -> np.ndarray:
        """World current velocity [m/s], shape (3,) (a fresh copy; the same at every t [s])."""
        return self._velocity.copy()

    def velocities(self, times: np.ndarray) -> np.ndarray:
        """World current velocities [m/s], shape (k, 3), at the times [s] of shape (k,)."""
        return np.tile(self._velocity, (np.shape(times)[0], 1))

    def __repr__(self) -> str:
        return f"ConstantCurrent({self._velocity.tolist()})"


@dataclass(frozen=True)
class GaussMarkovParams:
    """One bounded first-order Gauss–Markov process ẋ = −μ(x − mean) + σ w.

    Attributes:
        mean: Mean x̄ (m/s for the speed, rad for the angles).
        sigma: Noise intensity σ [unit/√s]; the stationary standard deviation
            of the unclamped process is σ/√(2μ).
        mu: Inverse correlation time μ [1/s], > 0.
        minimum: Lower clamp.
        maximum: Upper clamp.
        initial: Value at t = 0 (default: the mean).
    """

    mean: float = 0.0
    sigma: float = 0.0
    mu: float = 0.1
    minimum: float = -math.inf
    maximum: float = math.inf
    initial: float | None = None

    def __post_init__(self) -> None:
        for name in ("mean", "sigma", "mu", "initial"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise InputError(f"Gauss-Markov {name}: expected a finite number, got {value!r}")
        if self.sigma < 0.0:
            raise InputError(f"Gauss-Markov sigma: expected >= 0, got {self.sigma!r}")
        if self.mu <= 0.0:
            raise InputError(f"Gauss-Markov mu: expected > 0, got {self.mu!r}")
        if not self.minimum <= self.start <= self.maximum:
            raise InputError(
                f"Gauss-Markov: initial value {self.start!r} (mean {self.mean!r}) lies outside "
                f"[minimum, maximum] = [{self.minimum!r}, {self.maximum!r}]"
            )

    @property
    def start(self) -> float:
        """The value at t = 0."""
        return self.mean if self.initial is None else self.initial

    @property
    def stationary_std(self) -> float:
        """Standard deviation σ/√(2μ) of the unclamped stationary process."""
        return self.sigma / math.sqrt(2.0 * self.mu)

    def step_coefficients(self, dt: float) -> tuple[float, float]:
        """Exact discretisation over dt [s]: (e^{−μΔt}, noise std σ√((1 − e^{−2μΔt})/(2μ)))."""
        decay = math.exp(-self.mu * dt)
        return decay, self.sigma * math.sqrt(-math.expm1(-2.0 * self.mu * dt) / (2.0 * self.mu))


class GaussMarkovCurrent:
    """Speed and direction as bounded first-order Gauss–Markov processes (module docstring).

    Samples are drawn in order, in fixed-size blocks, from
    ``np.random.default_rng(seed)`` (one standard normal per process per
    sample), so the sequence depends only on the parameters and the seed.

    Args:
        speed: Speed process V [m/s]; its clamp should keep V >= 0.
        azimuth: Horizontal direction ψ [rad] from world x towards y.
        elevation: Vertical angle θ [rad] above the horizontal plane.
        sample_time: Sampling period Δt of the exact discretisation [s].
        seed: Seed of the random generator.
    """

    _BLOCK = 1024

    def __init__(
        self,
        speed: GaussMarkovParams,
        azimuth: GaussMarkovParams | None = None,
        elevation: GaussMarkovParams | None = None,
        sample_time: float = 0.1,
        seed: int = 0,
    ):
        self.processes = (speed, azimuth or GaussMarkovParams(), elevation or GaussMarkovParams())
        self.sample_time = validate.positive("sample_time", sample_time)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise InputError(f"seed: expected an integer, got {seed!r}")
        self.seed = int(seed)
        self._rng = np.random.default_rng(self.seed)
        coefficients = [p.step_coefficients(self.sample_time) for p in self.processes]
        self._decay = np.array([c[0] for c in coefficients])
        self._noise = np.array([c[1] for c in coefficients])
        self._mean = np.array([p.mean for p in self.processes])
        self._low = np.array([p.minimum for p in self.processes])
        self._high = np.array([p.maximum for p in self.processes])
        self._states = np.array([[p.start for p in self.processes]])
        self._velocities = self._to_velocity(self._states)

    @staticmethod
    def _to_velocity(states: np.ndarray) -> np.ndarray:
        speed, azimuth, elevation = states[:, 0], states[:, 1], states[:, 2]
        return np.column_stack(
            [
                speed * np.cos(azimuth) * np.cos(elevation),
                speed * np.sin(azimuth) * np.cos(elevation),
                speed * np.sin(elevation),
            ]
        )

    def _extend(self, count: int) -> None:
        """Draw samples until at least ``count`` exist."""
        while len(self._states) < count:
            noise = self._rng.standard_normal((self._BLOCK, 3))
            block = np.empty((self._BLOCK, 3))
            x = self._states[-1]
            for k in range(self._BLOCK):
                x = np.clip(
                    self._mean + self._decay * (x - self._mean) + self._noise * noise[k],
                    self._low,
                    self._high,
                )
                block[k] = x
            self._states = np.concatenate([self._states, block])
            self._velocities = np.concatenate([self._velocities, self._to_velocity(block)])

    def samples(self, count: int) -> np.ndarray:
        """The first ``count`` samples of (V, ψ, θ), at t = k·sample_time, shape (count, 3)."""
        self._extend(count)
        return self._states[:count].copy()

    def velocity(self, t: float) -> np.ndarray:
        """World current velocity [m/s], shape (3,), at time t [s] (clamped to t >= 0)."""
        return self.velocities(np.array([t]))[0]

    def velocities(self, times: np.ndarray) -> np.ndarray:
        """World current velocities [m/s], shape (k, 3), at the times [s] of shape (k,)."""
        position = np.maximum(np.asarray(times, dtype=float), 0.0) / self.sample_time
        k = position.astype(np.int64)
        if k.size and int(k.max()) + 1 >= len(self._states):
            self._extend(int(k.max()) + 2)
        frac = (position - k)[:, None]
        return self._velocities[k] + frac * (self._velocities[k + 1] - self._velocities[k])


class PiecewiseCurrent:
    """Linear interpolation through knots (t_k, v_k), constant outside them.

    Args:
        times: Strictly increasing knot times [s], shape (K,), K >= 1.
        velocities: World current velocities at the knots [m/s], shape (K, 3).

    Attributes:
        knot_times: The knot times [s], shape (K,), read-only.
        knot_velocities: The knot velocities [m/s], shape (K, 3), read-only.
    """

    def __init__(
        self,
        times: Sequence[float] | np.ndarray,
        velocities: Sequence[Sequence[float]] | np.ndarray,
    ):
        self.knot_times = np.asarray(times, dtype=float)
        knots = self.knot_times
        if knots.ndim != 1 or knots.size == 0 or not np.all(np.isfinite(knots)):
            raise InputError(f"times: expected a non-empty 1-D list of finite times, got {times!r}")
        if np.any(np.diff(self.knot_times) <= 0.0):
            raise InputError(f"times: must increase strictly, got {self.knot_times.tolist()}")
        self.knot_velocities = np.asarray(velocities, dtype=float)
        if self.knot_velocities.shape != (self.knot_times.size, 3) or not np.all(
            np.isfinite(self.knot_velocities)
        ):
            raise InputError(
                f"velocities: expected {self.knot_times.size} finite 3-vectors "
                f"(shape ({self.knot_times.size}, 3)), "
                f"got shape {self.knot_velocities.shape}"
            )
        _readonly(self.knot_times)
        _readonly(self.knot_velocities)

    def velocity(self, t: float) -> np.ndarray:
        """World current velocity [m/s], shape (3,), at time t [s]."""
        return self.velocities(np.array([t]))[0]

    def velocities(self, times: np.ndarray) -> np.ndarray:
        """World current velocities [m/s], shape (k, 3), at the times [s] of shape (k,)."""
        return np.column_stack(
            [np.interp(times, self.knot_times, self.knot_velocities[:, i]) for i in range(3)]
        )


class SinusoidalCurrent:
    """v_c(t) = mean + amplitude · sin(2π t/period + phase), per world axis.

    Args:
        mean: Mean world velocity [m/s], shape (3,).
        amplitude: Amplitude per axis [m/s], shape (3,).
        period: Period [s], > 0.
        phase: Phase [rad].
    """

    def __init__(
        self,
        mean: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
        amplitude: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
        period: float = 60.0,
        phase: float = 0.0,
    ):
        self.mean = _readonly(validate.vector("mean", mean, 3).copy())
        self.amplitude = _readonly(validate.vector("amplitude", amplitude, 3).copy())
        self.period = validate.positive("period", period)
        self.phase = float(validate.vector("phase", [phase], 1)[0])
        self._omega = 2.0 * math.pi / self.period

    def velocity(self, t: float) -> np.ndarray:
        """World current velocity [m/s], shape (3,), at time t [s]."""
        return self.velocities(np.array([t]))[0]

    def velocities(self, times: np.ndarray) -> np.ndarray:
        """World current velocities [m/s], shape (k, 3), at the times [s] of shape (k,)."""
        phase = self._omega * np.asarray(times, dtype=float) + self.phase
        return self.mean + self.amplitude * np.sin(phase)[:, None]


def _gauss_markov(params: Mapping[str, Any]) -> GaussMarkovCurrent:
    processes: dict[str, Any] = {}
    for name in ("speed", "azimuth", "elevation"):
        entry = params.get(name, {})
        if isinstance(entry, GaussMarkovParams):
            processes[name] = entry
            continue
        if not isinstance(entry, Mapping):
            raise InputError(
                f"gauss_markov {name}: expected a table of process parameters, got {entry!r}"
            )
        valid = [f.name for f in fields(GaussMarkovParams)]
        unknown = sorted(set(entry) - set(valid))
        if unknown:
            raise InputError(f"gauss_markov {name}: unknown parameter(s) {unknown}; valid: {valid}")
        for key, value in entry.items():
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"gauss_markov {name}.{key}: expected a number, got {value!r}")
        processes[name] = GaussMarkovParams(**{k: float(v) for k, v in entry.items()})
    rest = {k: v for k, v in params.items() if k not in processes}
    return GaussMarkovCurrent(**processes, **rest)


_FACTORIES: dict[str, tuple[Callable[..., CurrentModel], tuple[str, ...]]] = {
    "constant": (ConstantCurrent, ("velocity",)),
    "gauss_markov": (_gauss_markov, ("speed", "azimuth", "elevation", "sample_time", "seed")),
    "piecewise": (PiecewiseCurrent, ("times", "velocities")),
    "sinusoidal": (SinusoidalCurrent, ("mean", "amplitude", "period", "phase")),
}


def make_current(name: str, params: Mapping[str, Any] | None = None) -> CurrentModel:
    """Build a current model by name, e.g. from a scenario table.

    Args:
        name: One of :data:`CURRENT_MODELS`.
        params: Keyword parameters of that model (``gauss_markov`` takes
            ``speed``/``azimuth``/``elevation`` as tables of
            :class:`GaussMarkovParams` fields, plus ``sample_time`` and ``seed``).

    Raises:
        InputError: unknown model name or parameter (the message lists the
            valid ones), or an invalid parameter value.
    """
    if name not in _FACTORIES:
        raise InputError(
            f"current model {name!r} does not exist; valid models: {list(CURRENT_MODELS)}"
        )
    factory, valid = _FACTORIES[name]
    params = dict(params or {})
    unknown = sorted(set(params) - set(valid))
    if unknown:
        raise InputError(
            f"current model {name!r}: unknown parameter(s) {unknown}; valid: {list(valid)}"
        )
    try:
        return factory(**params) if name != "gauss_markov" else factory(params)
    except TypeError as exc:
        raise InputError(f"current model {name!r}: invalid parameters {params!r} ({exc})") from None


@dataclass(frozen=True)
class Water:
    """The fluid the arm moves in; ``Water()`` is fresh water at rest under standard gravity.

    An arm declares its water (``ArmModel.water``, read from the URDF's
    ``<hydro_environment>``, with a constant current); a scenario changes it with
    :meth:`replace`, e.g. ``arm.water.replace(density=1025.0, current=model)``.

    Attributes:
        density: Fluid density ρ [kg/m³]. Drag and buoyancy use it; the plant
            scales the arm's declared added mass and linear damping by ρ/ρ_arm
            (both are proportional to the density), ρ_arm being
            ``arm.water.density``.
        gravity: Gravitational acceleration g [m/s²], acting along world −z on
            the rigid bodies; buoyancy ρgV acts along +z.
        current: The current model (world velocity at a time); default none.
        kinematic_viscosity: ν [m²/s] (for Reynolds numbers; the drag
            coefficients are fixed).

    Raises:
        InputError: a density, gravity or viscosity that is not a finite number
            >= 0, or a current without ``velocity(t)``.
    """

    density: float = 1000.0
    gravity: float = 9.81
    current: CurrentModel = field(default_factory=ConstantCurrent)
    kinematic_viscosity: float = 1.0e-6

    def __post_init__(self) -> None:
        for name in ("density", "gravity", "kinematic_viscosity"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or value < 0.0
            ):
                raise InputError(f"water {name}: expected a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not callable(getattr(self.current, "velocity", None)):
            raise InputError(
                f"water current: expected a current model with velocity(t), got {self.current!r}"
            )

    def replace(
        self,
        *,
        density: float | None = None,
        gravity: float | None = None,
        current: CurrentModel | Sequence[float] | np.ndarray | None = None,
        kinematic_viscosity: float | None = None,
    ) -> Water:
        """This water with some of its values replaced; an argument left None keeps its value.

        Args:
            density: ρ [kg/m³].
            gravity: g [m/s²].
            current: A current model, or a constant world velocity [m/s] of shape (3,).
            kinematic_viscosity: ν [m²/s].

        Raises:
            InputError: an invalid value (as the constructor), or a velocity that is
                not 3 finite numbers.
        """
        if current is not None and not callable(getattr(current, "velocity", None)):
            current = ConstantCurrent(current)  # type: ignore[arg-type]
        return Water(
            density=self.density if density is None else density,
            gravity=self.gravity if gravity is None else gravity,
            current=self.current if current is None else current,  # type: ignore[arg-type]
            kinematic_viscosity=(
                self.kinematic_viscosity if kinematic_viscosity is None else kinematic_viscosity
            ),
        )

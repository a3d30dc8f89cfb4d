"""Vehicle files written for the tests, and the systems built from them through the loader.

:func:`write_vehicle` writes a one-link vehicle file (the format of
:mod:`uvms_dyn.plant.vehicle_urdf`) from numbers, every float in full precision, so that a test
vehicle goes through the same reader (:func:`~uvms_dyn.plant.vehicle_urdf.load_vehicle`) and
the same Pinocchio model (:func:`~uvms_dyn.plant.system.mount_arm`,
:func:`~uvms_dyn.plant.system.lone_vehicle`) as a shipped one. :func:`vehicle_copy` writes a
shipped vehicle's numbers with some of them changed (a neutral copy, a scaled copy).
Turning off every dissipation of a system (the vehicle's damping, the links' drag) for the
conservation laws is :func:`uvms_dyn.testing.without_dissipation`.
:func:`system_by_name` loads the systems the tests run on (each once).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pinocchio as pin

from uvms_dyn import load_arm
from uvms_dyn.assets import URDF_DIR
from uvms_dyn.plant.arm import ArmModel
from uvms_dyn.plant.vehicle import Vehicle
from uvms_dyn.plant.vehicle_urdf import load_vehicle

TESTS_DATA = Path(__file__).resolve().parents[1] / "data"
BARE_BASE = TESTS_DATA / "bare_base.urdf"
"""A neutral free body with no added mass and no damping (``tests/data/bare_base.urdf``)."""
SYSTEMS = {
    "uvic1": (None, "uvic1"),
    "bluerov2_heavy": (URDF_DIR / "reach_alpha5.urdf", "bluerov2_heavy"),
    "bare_base": (None, BARE_BASE),
}
"""The systems by name: (arm, vehicle) of :func:`uvms_dyn.load_arm`: the shipped arm on the
UVIC-I AUV, the Reach Alpha 5 on the BlueROV2 Heavy, and the shipped arm on a bare free base."""


@functools.cache
def system_by_name(name: str) -> ArmModel:
    """The system ``name`` of :data:`SYSTEMS`, loaded once (an immutable model)."""
    arm, vehicle = SYSTEMS[name]
    return load_arm(arm, vehicle=vehicle)


def _numbers(values: object) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(values))


def write_vehicle(
    path: Path,
    *,
    name: str,
    mass: float,
    inertia: np.ndarray,
    volume: float,
    center_of_gravity: np.ndarray | None = None,
    center_of_buoyancy: np.ndarray | None = None,
    added_mass: np.ndarray | None = None,
    damping_linear: np.ndarray | None = None,
    damping_quadratic: np.ndarray | None = None,
    mount: np.ndarray | None = None,
    added_mass_origin: np.ndarray | None = None,
) -> Path:
    """Write a one-link vehicle file and return its path.

    Args:
        path: The file to write.
        name: The robot (vehicle) name.
        mass: m [kg].
        inertia: About the CG, body axes [kg m²], shape (3, 3).
        volume: V [m³].
        center_of_gravity: Body frame [m], shape (3,); default the origin.
        center_of_buoyancy: Body frame [m], shape (3,); default the origin.
        added_mass: About the body origin, body axes, shape (6, 6); default zero.
        damping_linear: Shape (6, 6); default zero.
        damping_quadratic: Shape (6,); default zero.
        mount: The arm's base in the body frame, homogeneous, shape (4, 4), default the
            identity; its rotation is written as URDF roll-pitch-yaw.
        added_mass_origin: The frame the added mass is about, in the body frame, homogeneous,
            shape (4, 4), default the body frame (written as ``origin_xyz``/``origin_rpy``).
    """
    center_of_gravity = np.zeros(3) if center_of_gravity is None else center_of_gravity
    center_of_buoyancy = np.zeros(3) if center_of_buoyancy is None else center_of_buoyancy
    added_mass = np.zeros((6, 6)) if added_mass is None else added_mass
    damping_linear = np.zeros((6, 6)) if damping_linear is None else damping_linear
    damping_quadratic = np.zeros(6) if damping_quadratic is None else damping_quadratic
    mount = np.eye(4) if mount is None else mount
    origin = np.eye(4) if added_mass_origin is None else np.asarray(added_mass_origin)
    origin_rpy = pin.rpy.matrixToRpy(origin[:3, :3])
    i = np.asarray(inertia, dtype=float).tolist()  # Python floats: repr is a plain number
    rpy = pin.rpy.matrixToRpy(np.asarray(mount)[:3, :3])
    text = f"""<?xml version="1.0"?>
<robot name="{name}">
  <link name="hull">
    <inertial>
      <origin xyz="{_numbers(center_of_gravity)}" rpy="0 0 0"/>
      <mass value="{float(mass)!r}"/>
      <inertia ixx="{i[0][0]!r}" ixy="{i[0][1]!r}" ixz="{i[0][2]!r}"
               iyy="{i[1][1]!r}" iyz="{i[1][2]!r}" izz="{i[2][2]!r}"/>
    </inertial>
  </link>
  <vehicle_extension>
    <added_mass origin_xyz="{_numbers(origin[:3, 3])}" origin_rpy="{_numbers(origin_rpy)}">
      {_numbers(added_mass)}
    </added_mass>
    <damping linear="{_numbers(damping_linear)}" quadratic="{_numbers(damping_quadratic)}"/>
    <buoyancy volume="{float(volume)!r}" center="{_numbers(center_of_buoyancy)}"/>
    <mount xyz="{_numbers(np.asarray(mount)[:3, 3])}" rpy="{_numbers(rpy)}"/>
  </vehicle_extension>
</robot>
"""
    path.write_text(text, encoding="utf-8")
    return path


def vehicle_copy(vehicle: Vehicle, path: Path, **changes: object) -> Vehicle:
    """A vehicle file with ``vehicle``'s numbers but ``changes`` (keywords of
    :func:`write_vehicle`), loaded; the thrusters are left out (nothing here uses them)."""
    fields = {
        "name": vehicle.name,
        "mass": vehicle.mass,
        "inertia": vehicle.inertia,
        "volume": vehicle.volume,
        "center_of_gravity": vehicle.center_of_gravity,
        "center_of_buoyancy": vehicle.center_of_buoyancy,
        "added_mass": vehicle.added_mass,
        "damping_linear": vehicle.damping_linear,
        "damping_quadratic": vehicle.damping_quadratic,
        "mount": vehicle.mount,
    }
    if not np.array_equal(vehicle.added_mass_origin, np.eye(4)):
        raise ValueError(f"{vehicle.name}: the copy keeps the added mass at the body origin")
    fields.update(changes)
    return load_vehicle(write_vehicle(path, **fields))  # type: ignore[arg-type]


def neutral_copy(vehicle: Vehicle, path: Path, density: float, scale: float = 1.0) -> Vehicle:
    """The vehicle made neutral (V = m/ρ, CB at the CG), its mass, inertia, added mass, volume
    and damping multiplied by ``scale``."""
    return vehicle_copy(
        vehicle,
        path,
        mass=scale * vehicle.mass,
        inertia=scale * np.asarray(vehicle.inertia),
        volume=scale * vehicle.mass / density,
        center_of_buoyancy=vehicle.center_of_gravity,
        added_mass=scale * np.asarray(vehicle.added_mass),
        damping_linear=scale * np.asarray(vehicle.damping_linear),
        damping_quadratic=scale * np.asarray(vehicle.damping_quadratic),
    )


def run_compiled(plant, q0, v0, step, seconds, substeps=10, torque=None):
    """The compiled RK4 (``CompiledPlant.advance``, method ``rk4``) from (q0, v0), ideal actuators.

    Args:
        plant: A :class:`~uvms_dyn.plant.dynamics.Plant`.
        q0: Configuration, shape (model.nq,).
        v0: Velocity, shape (model.nv,).
        step: The plant step h [s].
        seconds: Duration [s] (a whole number of samples of ``substeps`` steps).
        substeps: Plant steps per sample.
        torque: Joint torques τ(t) [N m | N], shape (nv,), held over each sample from its start
            time t (sent as the ideal actuators' command τ/λ), or None (no torque).

    Returns:
        (times [s], shape (N,); states y = [q, v, x_act], shape (N, size)), the start included.
    """
    from uvms_dyn.plant.actuated import ActuatedPlant
    from uvms_dyn.plant.actuator import ActuatorBank
    from uvms_dyn.plant.compiled import CompiledPlant

    bank = ActuatorBank(plant.arm, step, "ideal")
    actuated = ActuatedPlant(plant, bank)
    compiled = CompiledPlant(actuated, "rk4")
    y = actuated.state(q0, v0)
    fifo = bank.delay_line()
    samples = round(seconds / (step * substeps))
    period = step * substeps
    states = [y.copy()]
    idle = np.zeros(plant.nv)
    for k in range(samples):
        t = k * period
        command = idle if torque is None else torque(t) / bank.gains
        result = compiled.advance(y, command, fifo, compiled.current_table(t, substeps), substeps)
        if result.status != 0:
            raise ArithmeticError(f"the compiled RK4 stopped at sample {k}: a non-finite state")
        states.append(y.copy())
    return period * np.arange(samples + 1), np.array(states)

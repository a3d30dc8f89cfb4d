"""Closed-loop speed beside its peers, in one run: our loop, MuJoCo, a Pinocchio-aba RK4 loop.

Printed, all on this machine under its current load (shown):

* **our loop**: 300 s of ``paper_sine`` with ``asmc_pid_fat`` preset ``sim`` at the scenario's
  default rates, wall time of ``simulate`` in this process after a warm-up (numba caches
  loaded), and its real-time factor (RTF); the same for every built-in method with ``--all``;
* **our floating loop**: 300 s of ``passive_vehicle_sine`` (the arm on the passive UVIC-I, 11
  DOF) with ``asmc_pid_fat@sim``, at the default rates and with RK4 at 1.25 ms, and of
  ``dp_current`` (the same in DP in a current: 8 thruster states, the DP and the allocation
  every 10 ms);
* **MuJoCo**: ``mj_step`` on the same URDF (its extension elements stripped), RK4 at
  1.25 ms (its accurate setting for this arm), contacts off, its ellipsoid fluid model
  (``opt.density = 1000``, ``geom_fluid[:, 0] = 1``), the same simulated time, the control
  set every 10 ms (``mj_step(..., nstep=8)``), and at our plant step when it differs; and the
  same on the floating system: the vehicle's and the arm's URDFs joined at the mount, the
  vehicle's root on a free joint (``floating`` in the URDF), with their collision geometry;
* **Pinocchio aba**: a Python RK4 loop of ``pin.aba`` on the dry rigid arm at 1.25 ms;
* the cost of one compiled plant step [µs] (RK4 and the Rosenbrock step).

The start-up of a whole ``uvms run`` process is ``benchmarks/bench_startup.py``'s.

The binding figure is the ratio our loop / MuJoCo in the same run. Usage:

    python benchmarks/bench_closed_loop.py [--duration 300] [--repeat 3] [--all]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from uvms_dyn.assets import SHIPPED_ARM
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration
from uvms_dyn.plant.compiled import CompiledPlant
from uvms_dyn.plant.urdf import load_arm
from uvms_dyn.reproduce.experiments import METHODS

EXTENSIONS = ("hydro_environment", "hydrodynamics", "joint_extension")
MUJOCO_STEP = 0.00125


def best(function, repeat):
    """The least disturbed wall time [s] of ``repeat`` calls."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def our_loop(duration, repeat, methods):
    rows = []
    for method in methods:
        scenario = with_duration(load_scenario("paper_sine"), duration)
        simulate(with_duration(scenario, 2.0), method.controller, preset=method.preset)
        wall = best(lambda s=scenario, m=method: _run(s, m), repeat)
        rows.append((method.label, wall, duration / wall))
    return rows


def _run(scenario, method):
    try:
        simulate(scenario, method.controller, preset=method.preset, progress=False)
    except Exception as exc:  # a diverging run counts the time it ran
        print(f"  ({method.label}: {type(exc).__name__})", file=sys.stderr)


def floating_urdf():
    """The arm on UVIC-I as one URDF for MuJoCo: both with geometry, a free joint at the root."""
    arm = load_arm(vehicle="uvic1")
    vehicle = arm.vehicle
    hull = etree.parse(str(vehicle.path)).getroot()
    root = etree.parse(str(SHIPPED_ARM)).getroot()
    for element in [*hull.findall("vehicle_extension"), *(e for t in EXTENSIONS
                                                           for e in root.findall(t))]:
        element.getparent().remove(element)
    children = {joint.find("child").get("link") for joint in hull.findall("joint")}
    hull_root = "uvic1__" + next(
        link.get("name") for link in hull.findall("link") if link.get("name") not in children
    )
    system = etree.Element("robot", name="uvms_arm_on_uvic1")
    etree.SubElement(system, "link", name="world")
    for element in list(hull):  # appending moves an element out of its tree
        if element.tag in ("link", "joint"):
            for tag in ("parent", "child"):
                end = element.find(tag)
                if end is not None:
                    end.set("link", "uvic1__" + end.get("link"))
            element.set("name", "uvic1__" + element.get("name"))
            system.append(element)
    system.extend(element for element in list(root) if element.tag in ("link", "joint"))
    mount = np.asarray(vehicle.mount)
    joint = etree.SubElement(system, "joint", name="mount", type="fixed")
    etree.SubElement(joint, "parent", link=hull_root)
    etree.SubElement(joint, "child", link="base_link")
    etree.SubElement(joint, "origin", xyz=" ".join(str(x) for x in mount[:3, 3]),
                     rpy=" ".join(str(x) for x in pin.rpy.matrixToRpy(mount[:3, :3])))
    free = etree.SubElement(system, "joint", name="free", type="floating")
    etree.SubElement(free, "parent", link="world")
    etree.SubElement(free, "child", link=hull_root)
    return etree.tostring(system)


def mujoco_loop(duration, step, repeat, text=None):
    """Wall time [s] of MuJoCo's loop; ``text``: a URDF (default: the fixed-base arm's)."""
    import mujoco

    if text is None:
        root = etree.parse(str(SHIPPED_ARM)).getroot()
        for tag in EXTENSIONS:
            for element in root.findall(tag):
                root.remove(element)
        text = etree.tostring(root)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "arm.urdf"
        path.write_bytes(text)
        model = mujoco.MjModel.from_xml_path(str(path))
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = step
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    model.opt.density = 1000.0
    model.geom_fluid[:, 0] = 1.0
    data = mujoco.MjData(model)
    per_sample = round(0.01 / step)
    samples = round(duration / 0.01)
    joints = slice(model.nv - 5, model.nv)  # the arm's five (after a free joint's six)

    def run():
        mujoco.mj_resetData(model, data)
        for k in range(samples):
            data.qfrc_applied[joints] = np.sin(0.01 * k)
            mujoco.mj_step(model, data, nstep=per_sample)

    return best(run, repeat)


def floating_loop(duration, repeat):
    """(label, wall [s], RTF) of the floating loops.

    passive_vehicle_sine at the default rates and at RK4 1.25 ms, and dp_current (the vehicle
    in DP: 8 thrusters, allocation and DP every 10 ms).
    """
    rows = []
    settings = {
        "floating, default": ("passive_vehicle_sine", []),
        "floating, RK4 1.25 ms": (
            "passive_vehicle_sine",
            ['simulation.integrator="rk4"', "simulation.plant_step=0.00125"],
        ),
        "in DP (dp_current), default": ("dp_current", []),
    }
    for label, (name, overrides) in settings.items():
        scenario = with_duration(load_scenario(name, overrides), duration)
        simulate(with_duration(scenario, 2.0), "asmc_pid_fat", preset="sim", progress=False)
        wall = best(lambda s=scenario: simulate(s, "asmc_pid_fat", preset="sim",
                                                progress=False), repeat)  # fmt: skip
        rows.append((label, wall, duration / wall))
    return rows


def aba_loop(duration, repeat):
    model = pin.Model(load_arm().model)
    data = model.createData()
    h = 0.00125
    steps = round(duration / h)
    tau = np.zeros(model.nv)

    def f(y):
        q, v = y[: model.nq], y[model.nq :]
        return np.concatenate([v, pin.aba(model, data, q, v, tau)])

    def run():
        y = np.zeros(2 * model.nv)
        for _ in range(steps):
            k1 = f(y)
            k2 = f(y + 0.5 * h * k1)
            k3 = f(y + 0.5 * h * k2)
            k4 = f(y + h * k3)
            y = y + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)

    return best(run, repeat)


def plant_step_us():
    rows = {}
    scenario = load_scenario("paper_sine")
    plant = build_plant(scenario)
    nv = plant.nv
    y = plant.state(np.full(nv, 0.3), np.full(nv, 0.1))
    command = np.full(nv, 5.0)
    for method in ("rk4", "rosenbrock"):
        compiled = CompiledPlant(plant, method)
        fifo = plant.actuators.delay_line()
        table = compiled.current_table(0.0, 1000)
        state = y.copy()
        compiled.advance(state, command, fifo, table, 1000)
        wall = best(lambda c=compiled, f=fifo, t=table: c.advance(y.copy(), command, f, t, 1000), 5)
        rows[method] = wall / 1000 * 1e6
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=300.0, help="simulated time [s]")
    parser.add_argument("--repeat", type=int, default=3, help="runs per figure (best kept)")
    parser.add_argument("--all", action="store_true", help="every built-in method, not one")
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f}; {args.duration:g} s simulated, best of {args.repeat}")  # fmt: skip
    methods = [m for m in METHODS if args.all or m.label == "asmc_pid_fat-sim"]
    scenario = load_scenario("paper_sine")
    ours_step = scenario.simulation.plant_step
    print(f"our default plant step {ours_step * 1e3:g} ms ({scenario.simulation.integrator}), "
          f"Ts {scenario.simulation.control_period * 1e3:g} ms")  # fmt: skip
    rows = our_loop(args.duration, args.repeat, methods)
    mujoco_wall = mujoco_loop(args.duration, MUJOCO_STEP, args.repeat)
    print(f"{'':28}{'wall s':>9}{'RTF':>9}{'/ MuJoCo':>10}")
    for label, wall, rtf in rows:
        print(f"{'ours ' + label:<28}{wall:9.3f}{rtf:9.0f}{wall / mujoco_wall:10.2f}")
    print(f"{'MuJoCo RK4 1.25 ms':<28}{mujoco_wall:9.3f}{args.duration / mujoco_wall:9.0f}"
          f"{1.0:10.2f}")  # fmt: skip
    if abs(ours_step - MUJOCO_STEP) > 1e-12:
        at_ours = mujoco_loop(args.duration, ours_step, args.repeat)
        print(f"{f'MuJoCo RK4 {ours_step * 1e3:g} ms':<28}{at_ours:9.3f}"
              f"{args.duration / at_ours:9.0f}{at_ours / mujoco_wall:10.2f}")  # fmt: skip
    floating = floating_loop(args.duration, args.repeat)
    mujoco_floating = mujoco_loop(args.duration, MUJOCO_STEP, args.repeat, floating_urdf())
    for label, wall, rtf in floating:
        print(f"{'ours ' + label:<28}{wall:9.3f}{rtf:9.0f}{wall / mujoco_floating:10.2f}"
              "   (/ MuJoCo floating)")  # fmt: skip
    print(f"{'MuJoCo floating RK4 1.25 ms':<28}{mujoco_floating:9.3f}"
          f"{args.duration / mujoco_floating:9.0f}{1.0:10.2f}   (/ MuJoCo floating)")  # fmt: skip
    aba = aba_loop(args.duration, 1)
    print(f"{'Pinocchio aba RK4 (Python)':<28}{aba:9.3f}{args.duration / aba:9.0f}"
          f"{aba / mujoco_wall:10.2f}")  # fmt: skip
    steps = plant_step_us()
    print("one compiled plant step: " + ", ".join(f"{k} {v:.2f} µs" for k, v in steps.items()))


if __name__ == "__main__":
    main()

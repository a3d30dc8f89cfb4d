"""Closed-loop speed beside its peers, in one run: our loop, MuJoCo, a Pinocchio-aba RK4 loop.

Printed, all on this machine under its current load (shown):

* **our loop**: 300 s of ``paper_sine`` with ``asmc_pid_fat`` preset ``sim`` at the scenario's
  default rates, wall time of ``simulate`` in this process after a warm-up (numba caches
  loaded), and its real-time factor (RTF); the same for every built-in method with ``--all``;
* **MuJoCo**: ``mj_step`` on the same URDF (its extension elements stripped), RK4 at
  1.25 ms (its accurate setting for this arm), contacts off, its ellipsoid fluid model
  (``opt.density = 1000``, ``geom_fluid[:, 0] = 1``), the same simulated time, the control
  set every 10 ms (``mj_step(..., nstep=8)``), and at our plant step when it differs;
* **Pinocchio aba**: a Python RK4 loop of ``pin.aba`` on the dry rigid arm at 1.25 ms;
* the cost of one compiled plant step [µs] (RK4 and the Rosenbrock step);
* the start-up of a whole ``uvms run paper_sine -c asmc_pid_fat --duration 1`` process.

The binding figure is the ratio our loop / MuJoCo in the same run. Usage:

    python benchmarks/bench_closed_loop.py [--duration 300] [--repeat 3] [--all]
"""

from __future__ import annotations

import argparse
import os
import subprocess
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


def mujoco_loop(duration, step, repeat):
    import mujoco

    root = etree.parse(str(SHIPPED_ARM)).getroot()
    for tag in EXTENSIONS:
        for element in root.findall(tag):
            root.remove(element)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "arm.urdf"
        path.write_bytes(etree.tostring(root))
        model = mujoco.MjModel.from_xml_path(str(path))
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = step
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    model.opt.density = 1000.0
    model.geom_fluid[:, 0] = 1.0
    data = mujoco.MjData(model)
    per_sample = round(0.01 / step)
    samples = round(duration / 0.01)

    def run():
        mujoco.mj_resetData(model, data)
        for k in range(samples):
            data.qfrc_applied[:] = np.sin(0.01 * k)
            mujoco.mj_step(model, data, nstep=per_sample)

    return best(run, repeat)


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


def startup(repeat):
    command = [sys.executable, "-m", "uvms_dyn.cli", "run", "paper_sine", "-c", "asmc_pid_fat",
               "--duration", "1"]  # fmt: skip
    subprocess.run(command, check=True, capture_output=True)
    return best(lambda: subprocess.run(command, check=True, capture_output=True), repeat)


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
    aba = aba_loop(args.duration, 1)
    print(f"{'Pinocchio aba RK4 (Python)':<28}{aba:9.3f}{args.duration / aba:9.0f}"
          f"{aba / mujoco_wall:10.2f}")  # fmt: skip
    steps = plant_step_us()
    print("one compiled plant step: " + ", ".join(f"{k} {v:.2f} µs" for k, v in steps.items()))
    print(f"start-up + 1 s run as a whole process: {startup(args.repeat):.2f} s")


if __name__ == "__main__":
    main()

"""Where the start-up of ``uvms run paper_sine -c asmc_pid_fat --duration 1`` goes.

Printed, in one run on this machine under its current load (shown), each figure the best of
``--repeat`` fresh processes (wall and CPU = user + system [s]; the whole processes take turns):

* **whole processes, side by side**: an empty interpreter, ``import numpy``, ``import
  pinocchio, numba``, the same plus numba's first dispatch (a trivial cached kernel: numba
  builds its compiler target on the first call of any compiled function, whether it then
  compiles or loads from the cache), and the whole ``uvms run`` (the start-up target is <= 0.9 s),
  also with the interpreter's shutdown collecting every object (``uvms_dyn.cli.console``
  freezes them instead);
* **inside one ``uvms run``** (a fresh process, timed where the time goes): the imports
  before numba's, numba's import, the package's imports, then every first dispatch of a
  compiled entry point (the first one carries numba's target set-up), and the rest of the
  command (scenario, plant, the 1 s run, metrics, printing);
* **explicit signatures**: the first dispatch of the plant's kinematics kernel lazily and
  with its signature given (``njit(signature, cache=True)`` loads the same cache entry when
  it is decorated), each after numba's target set-up, to see whether signatures cut the
  load of a cached kernel.

The numba cache must be warm (run any ``uvms`` command once after an install). Usage:

    python benchmarks/bench_startup.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RUN = ["run", "paper_sine", "-c", "asmc_pid_fat", "--duration", "1"]
"""The command of the start-up target (``uvms`` and these arguments)."""

TRIVIAL = '''
from numba import njit


@njit(cache=True)
def trivial(x):
    return x + 1.0
'''
"""A cached kernel of one addition: its first call costs numba's target set-up and a load."""

PROCESSES = {
    "python -c pass": "pass",
    "import numpy": "import numpy",
    "import pinocchio, numba": "import pinocchio, numba",
    "... + numba's first dispatch": "import pinocchio, numba, trivial; trivial.trivial(1.0)",
    "uvms run (whole)": f"import sys; sys.argv[1:] = {RUN!r}; from uvms_dyn.cli import console; "
    "console()",
    "uvms run, shutdown collecting": f"import gc; gc.freeze = lambda: None; import sys; "
    f"sys.argv[1:] = {RUN!r}; from uvms_dyn.cli import console; console()",
}
"""Whole processes: label → the Python source one fresh interpreter runs."""

INSIDE = '''
import json, sys, time
marks = []
def mark(label):
    marks.append((label, time.perf_counter(), time.process_time()))
mark("start")
import numpy, pinocchio
mark("import numpy, pinocchio")
import numba.core.dispatcher as dispatcher
mark("import numba")
first = dispatcher.Dispatcher._compile_for_args
dispatches = []
def timed(self, *args, **kws):
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        return first(self, *args, **kws)
    finally:
        name = self.py_func.__module__ + "." + self.py_func.__name__
        dispatches.append((name, time.perf_counter() - wall, time.process_time() - cpu))
dispatcher.Dispatcher._compile_for_args = timed
import uvms_dyn.cli, uvms_dyn.experiment.loop, uvms_dyn.experiment.record
mark("import uvms_dyn (cli, loop, record)")
uvms_dyn.cli.main(RUN)
mark("uvms run")
print(json.dumps({"marks": marks, "dispatches": dispatches}))
'''
"""One ``uvms run`` timed inside: stage marks and every first dispatch (to stdout, as JSON)."""

SIGNATURE = '''
import sys, time
import numba, trivial
from numba import float64, int64, njit
trivial.trivial(1.0)
from uvms_dyn.plant.kernels import kinematics
import numpy as np
chain, tree = np.zeros((5, 16)), np.zeros((5, 4), dtype=np.int64)
wall, cpu = time.perf_counter(), time.process_time()
if sys.argv[1] == "signature":
    signature = (float64[:, ::1], int64[:, ::1], float64[::1], float64[::1], int64)
    njit(signature, cache=True)(kinematics.chain_kinematics.py_func)
else:
    kinematics.chain_kinematics.compile(
        (numba.typeof(chain), numba.typeof(tree), numba.typeof(np.zeros(5)),
         numba.typeof(np.zeros(5)), numba.typeof(5))
    )
print(time.perf_counter() - wall, time.process_time() - cpu)
'''
"""The kinematics kernel's first dispatch lazily or with its signature (argv[1]), timed."""


def python(source: str, folder: Path, *args: str) -> subprocess.CompletedProcess:
    """Run ``source`` in a fresh interpreter with ``folder`` (the trivial kernel) on its path."""
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(folder), *filter(None, [os.environ.get("PYTHONPATH")])]
    )}  # fmt: skip
    return subprocess.run(
        [sys.executable, "-c", source, *args], check=True, capture_output=True, text=True,
        env=environment,
    )  # fmt: skip


def process_times(folder: Path, repeat: int) -> dict[str, tuple[float, float]]:
    """Label → the best wall and CPU time [s] of ``repeat`` fresh processes of its source.

    The processes take turns (one of each label per round), so that a change of the
    machine's load during the benchmark falls on every label alike.
    """
    walls: dict[str, list[float]] = {label: [] for label in PROCESSES}
    cpus: dict[str, list[float]] = {label: [] for label in PROCESSES}
    for _ in range(repeat):
        for label, source in PROCESSES.items():
            before, wall = os.times(), time.perf_counter()
            python(source, folder)
            walls[label].append(time.perf_counter() - wall)
            after = os.times()
            cpus[label].append(
                after.children_user - before.children_user
                + after.children_system - before.children_system
            )
    return {label: (min(walls[label]), min(cpus[label])) for label in PROCESSES}


def inside(folder: Path, repeat: int) -> dict:
    """The stage marks and first dispatches of the ``uvms run`` with the least CPU time."""
    runs = [
        json.loads(python(f"RUN = {RUN!r}\n{INSIDE}", folder).stdout.strip().splitlines()[-1])
        for _ in range(repeat)
    ]
    return min(runs, key=lambda run: run["marks"][-1][2] - run["marks"][0][2])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="processes per figure (best kept)")
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f}; best of {args.repeat} fresh processes")  # fmt: skip
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        (folder / "trivial.py").write_text(TRIVIAL)
        python("import trivial; trivial.trivial(1.0)", folder)  # compile and cache it once
        python(f"from uvms_dyn.cli import main; main({RUN!r})", folder)  # warm uvms' cache
        print(f"{'whole process':<36}{'wall s':>8}{'CPU s':>8}")
        for label, (wall, cpu) in process_times(folder, args.repeat).items():
            print(f"{label:<36}{wall:8.3f}{cpu:8.3f}")
        run = inside(folder, args.repeat)
        print(f"\n{'inside one uvms run':<60}{'wall s':>8}{'CPU s':>8}")
        marks = run["marks"]
        for (_, wall0, cpu0), (label, wall1, cpu1) in itertools.pairwise(marks):
            print(f"{label:<60}{wall1 - wall0:8.3f}{cpu1 - cpu0:8.3f}")
        print("of which the first dispatches:")
        for dispatch, wall, cpu in run["dispatches"]:
            print(f"  {dispatch:<58}{wall:8.3f}{cpu:8.3f}")
        print(f"\n{'chain_kinematics first dispatch, after set-up':<60}{'wall s':>8}{'CPU s':>8}")
        for way in ("lazy", "signature"):
            best = min(
                (tuple(map(float, python(SIGNATURE, folder, way).stdout.split()))
                 for _ in range(args.repeat)),
                key=lambda times: times[1],
            )  # fmt: skip
            print(f"{way:<60}{best[0]:8.3f}{best[1]:8.3f}")


if __name__ == "__main__":
    main()

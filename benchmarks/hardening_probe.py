"""Hardening probe: feed uvms-dyn bad input, signals and kills as a new user would; count outcomes.

Input classes (``--only`` picks some):

* ``scenario-fuzz``: mutations of ``scenarios/paper_step1.toml`` (``tests/support/mutations.py``)
  fed in process to ``load_scenario``;
* ``campaign-fuzz``: mutations of ``campaigns/demo.toml`` fed in process to ``load_campaign``;
* ``cli``: ``uvms`` command lines with bad scenario values, bad arguments and bad files, each
  in a subprocess with a time limit;
* ``signals``: Ctrl-C at start-up, in the loop, while the figure is written, in ``reproduce``;
  SIGKILL while the run directory is staged; ``--out EXISTING``;
* ``paths``: a scenario name with ``../``; the mode of a run directory.

Each case is one of: ``clean`` (a one-line error, no traceback), ``traceback`` (any other
exception), ``silent`` (a bad input accepted, or a promise broken without an error), ``hang``
(past the time limit), ``ok`` (a good input that worked, or a fault handled as promised).
Exact counts are printed per class (``--json FILE`` writes them with every case).

Usage (a few minutes; run from the repository root with the package on ``PYTHONPATH``)::

    python benchmarks/hardening_probe.py [--only cli signals] [--inputs 1030] [--json out.json]
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import importlib.util
import json
import os
import random
import resource
import signal
import stat
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parent.parent
OUTCOMES = ("clean", "traceback", "silent", "hang", "ok")
TIMEOUT = 60.0
"""Seconds a command line may take before it counts as a hang."""
MEMORY_CAP = 6 * 2**30
"""Address space [bytes] of each command (``RLIMIT_AS``): a run that would take the machine's
memory fails to allocate instead."""


SIGINT_IGNORED = False
"""Start the commands with SIGINT ignored, as a shell's background job is (``--sigint-ignored``);
else with the default disposition, as a terminal's foreground command is."""


def _capped() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))
    signal.signal(signal.SIGINT, signal.SIG_IGN if SIGINT_IGNORED else signal.SIG_DFL)


def _mutations():
    spec = importlib.util.spec_from_file_location("mutations", ROOT / "tests/support/mutations.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class _Alarm(Exception):
    pass


def _on_alarm(signum, frame):
    raise _Alarm


def fuzz(kind: str, inputs: int, seed: int) -> list[dict]:
    """Mutated files fed in process to the reader; each case's outcome."""
    from uvms_dyn.errors import UvmsError

    mutations = _mutations()
    if kind == "scenario":
        from uvms_dyn.experiment.scenario import load_scenario as reader

        source, extras = ROOT / "scenarios/paper_step1.toml", mutations.SCENARIO_EXTRAS
    else:
        from uvms_dyn.campaign.schema import load_campaign as reader

        source, extras = ROOT / "campaigns/demo.toml", mutations.CAMPAIGN_EXTRAS
    text = source.read_text()
    rng = random.Random(seed)
    cases = []
    signal.signal(signal.SIGALRM, _on_alarm)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / source.name
        for index in range(inputs):
            path.write_bytes(mutations.mutate(text, rng, extras))
            signal.alarm(20)
            try:
                reader(path)
                outcome, detail = "ok", ""
            except _Alarm:
                outcome, detail = "hang", ""
            except UvmsError as exc:
                detail = str(exc)
                outcome = "clean" if "\n" not in detail else "traceback"
            except Exception as exc:
                outcome, detail = "traceback", f"{type(exc).__name__}: {exc}"
            finally:
                signal.alarm(0)
            cases.append({"case": index, "outcome": outcome, "detail": detail[:300]})
    return cases


# --------------------------------------------------------------------------- command lines


def _command(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "uvms_dyn.cli", *arguments]


def _bad_set(key: str, value: str) -> tuple[str, list[str], str]:
    return (f"--set {key}={value}", ["run", "paper_step1", "--duration", "0.5", "--set",
                                     f"{key}={value}"], "bad")  # fmt: skip


NUMERIC_KEYS = (
    "simulation.duration", "simulation.plant_step", "simulation.control_period",
    "simulation.seed", "simulation.divergence_margin", "simulation.saturation_time",
    "actuator.dead_time", "actuator.deadband", "actuator.spool_time_constant",
    "actuator.voltage_max", "water.density", "water.gravity", "sensor.noise",
    "sensor.rate_noise", "sensor.quantisation", "metrics.steady_window", "reference.step_time",
    "hold.gain",
)  # fmt: skip
OTHER_KEYS = (
    "simulation.integrator", "actuator.model", "water.current.velocity", "metrics.window",
    "reference.initial", "reference.target", "arm.controlled", "controllers.names",
    "water.current.model",
)  # fmt: skip


def cli_cases(folder: Path) -> list[tuple[str, list[str], str]]:
    """(label, arguments, "bad" | "good") of every command line of the probe."""
    files = {
        "latin1.toml": (ROOT / "scenarios/paper_step1.toml").read_bytes() + b"# caf\xe9\n",
        "empty.toml": b"",
        "binary.toml": bytes(range(256)),
        "not_toml.toml": b"[simulation\nduration = \n",
    }
    for name, content in files.items():
        (folder / name).write_bytes(content)
    (folder / "a_directory.toml").mkdir(exist_ok=True)
    cases = [
        ("plant_step = 1e-300", ["run", "paper_step1", "--duration", "1", "--set",
                                 "simulation.plant_step=1e-300"], "bad"),
        ("plant_step = 1e-9", ["run", "paper_step1", "--duration", "1", "--set",
                               "simulation.plant_step=1e-9"], "bad"),
        ("dead_time = 1e6", ["run", "paper_step1", "--duration", "1", "--set",
                             "actuator.dead_time=1e6"], "bad"),
        ("--duration 1e9", ["run", "paper_step1", "--duration", "1e9"], "bad"),
        ("sample_time = 5e-324", ["run", "sine_current", "--duration", "1", "--set",
                                  "water.current.sample_time=5e-324"], "bad"),
        ("control_period = 1e9", ["run", "paper_step1", "--set",
                                  "simulation.control_period=1e9"], "bad"),
        ("quantisation = 1e308", ["run", "paper_step1", "--duration", "1", "--set",
                                  "sensor.quantisation=1e308"], "bad"),
        ("GM bound a string", ["run", "sine_current", "--duration", "1", "--set",
                               'water.current.speed.maximum="x"'], "bad"),
        ("GM sample_time a string", ["run", "sine_current", "--duration", "1", "--set",
                                     'water.current.sample_time="x"'], "bad"),
        ("preset = [1, 2]", ["run", "paper_step1", "--duration", "1", "--set",
                             "controllers.options.asmc_pid_fat.preset=[1, 2]"], "bad"),
        ("--duration 0.005 (under two samples)", ["run", "paper_step1", "--duration", "0.005"],
         "bad"),
        ("misspelt metrics.steady_windw", ["run", "paper_step1", "--duration", "1", "--set",
                                           "metrics.steady_windw=1"], "bad"),
        ("--duration -1", ["run", "paper_step1", "--duration", "-1"], "bad"),
        ("--duration nan", ["run", "paper_step1", "--duration", "nan"], "bad"),
        ("--duration inf", ["run", "paper_step1", "--duration", "inf"], "bad"),
        ("--duration abc", ["run", "paper_step1", "--duration", "abc"], "bad"),
        ("-c nosuch", ["run", "paper_step1", "--duration", "1", "-c", "nosuch"], "bad"),
        ("--preset nosuch", ["run", "paper_step1", "--duration", "1", "--preset", "nosuch"], "bad"),
        ("--set without =", ["run", "paper_step1", "--set", "simulation.duration"], "bad"),
        ("--set through a value", ["run", "paper_step1", "--set", "kind.x=1"], "bad"),
        ("missing scenario file", ["run", str(folder / "nothing.toml")], "bad"),
        ("scenario is a directory", ["run", str(folder / "a_directory.toml")], "bad"),
        ("non-UTF-8 scenario", ["run", str(folder / "latin1.toml"), "--duration", "1"], "bad"),
        ("empty scenario", ["run", str(folder / "empty.toml")], "bad"),
        ("binary scenario", ["run", str(folder / "binary.toml")], "bad"),
        ("malformed TOML", ["run", str(folder / "not_toml.toml")], "bad"),
        ("--out is a file", ["run", "paper_step1", "--duration", "0.5", "--out",
                             str(folder / "empty.toml")], "bad"),
        ("--figure without --out", ["run", "paper_step1", "--duration", "0.5", "--figure"], "bad"),
        ("bounds --orders 1..100000", ["bounds", "paper_sine", "--duration", "2", "--orders",
                                       "1..100000", "--out", str(folder / "b1")], "bad"),
        ("bounds --omegas ''", ["bounds", "paper_sine", "--duration", "2", "--omegas", "",
                                "--out", str(folder / "b2")], "bad"),
        ("bounds --orders abc", ["bounds", "paper_sine", "--orders", "abc"], "bad"),
        ("bounds --orders 5..1", ["bounds", "paper_sine", "--orders", "5..1"], "bad"),
        ("bounds --omegas 0,-1", ["bounds", "paper_sine", "--omegas", "0,-1"], "bad"),
        ("bounds --transient -1", ["bounds", "paper_sine", "--duration", "2", "--transient",
                                   "-1", "--out", str(folder / "b3")], "bad"),
        ("bounds --transient 1e9", ["bounds", "paper_sine", "--duration", "2", "--transient",
                                    "1e9", "--out", str(folder / "b4")], "bad"),
        ("bounds of a non-run directory", ["bounds", str(folder)], "bad"),
        ("view --speed 0", ["view", "paper_step1", "--speed", "0"], "bad"),
        ("view --port 99999", ["view", "paper_step1", "--duration", "0.5", "--port", "99999",
                               "--no-wait", "--html", str(folder / "v.html")], "bad"),
        ("view of a non-run directory", ["view", str(folder), "--html", str(folder / "w.html")],
         "bad"),
        ("campaign missing file", ["campaign", str(folder / "nothing.toml")], "bad"),
        ("campaign non-UTF-8", ["campaign", str(folder / "latin1.toml")], "bad"),
        ("model of a missing URDF", ["model", str(folder / "nothing.urdf")], "bad"),
        ("reproduce --jobs 0", ["reproduce", "--jobs", "0", "--out", str(folder / "r0")], "bad"),
        ("reproduce --jobs -3", ["reproduce", "--jobs", "-3", "--out", str(folder / "r1")], "bad"),
        ("campaign --jobs 0", ["campaign", "demo", "--jobs", "0", "--out", str(folder / "c0")],
         "bad"),
        ("good: run paper_step1 1 s", ["run", "paper_step1", "--duration", "1"], "good"),
        ("good: a gauss_markov current", ["run", "sine_current", "--duration", "1"], "good"),
        ("good: bounds of 3 s", ["bounds", "paper_sine", "--duration", "3", "--out",
                                 str(folder / "b5")], "good"),
        ("good: model", ["model"], "good"),
    ]  # fmt: skip
    for key in NUMERIC_KEYS:
        cases += [_bad_set(key, value) for value in ("nan", '"abc"', "-1")]
    for key in OTHER_KEYS:
        cases += [_bad_set(key, value) for value in ("nan", "-1", "[1, 2]")]
    cases += [_bad_set("simulation.seed", "1.5"), _bad_set("simulation.duration", "inf"),
              _bad_set("hold.angles.claw", "1e9"), _bad_set("hold.angles.nosuch", "1"),
              *(_bad_set("water.current.velocity", v) for v in ('["a", 0, 0]', "[1e308, 0, 0]"))]
    return cases


def run_command(arguments: list[str], cwd: Path, timeout: float = TIMEOUT) -> dict:
    """Run ``uvms ARGUMENTS``; its exit status, stderr, stdout and wall time (None: a hang)."""
    start = time.perf_counter()
    with subprocess.Popen(
        _command(*arguments), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL, text=True, errors="replace", start_new_session=True,
        preexec_fn=_capped,
    ) as process:  # fmt: skip
        try:
            out, err = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            out, err = process.communicate()
            return {"status": None, "stderr": err, "stdout": out, "seconds": timeout}
    return {"status": process.returncode, "stderr": err, "stdout": out,
            "seconds": time.perf_counter() - start}  # fmt: skip


def classify(result: dict, expected: str) -> str:
    """The outcome of a command line expected to fail (``bad``) or to work (``good``)."""
    if result["status"] is None:
        return "hang"
    if "Traceback (most recent call last)" in result["stderr"]:
        return "traceback"
    if expected == "good":
        return "ok" if result["status"] == 0 else "silent"
    if result["status"] in (0, 1):
        return "silent"
    error_lines = [line for line in result["stderr"].splitlines() if "error" in line.lower()]
    return "clean" if len(error_lines) >= 1 else "silent"


def probe_cli(folder: Path) -> list[dict]:
    """Every command line of :func:`cli_cases`, run in a fresh folder."""
    cases = []
    for label, arguments, expected in cli_cases(folder):
        work = Path(tempfile.mkdtemp(dir=folder))
        result = run_command(arguments, work)
        outcome = classify(result, expected)
        last = result["stderr"].strip().splitlines()[-1:] or [""]
        cases.append({"case": label, "outcome": outcome, "status": result["status"],
                      "seconds": round(result["seconds"], 2), "detail": last[0][:300]})
        print(f"  {outcome:<9} {label}: {last[0][:150]}", flush=True)
    return cases


# --------------------------------------------------------------------------- signals, paths


def _start(arguments: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        _command(*arguments), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL, text=True, errors="replace", preexec_fn=_capped,
    )  # fmt: skip


def _wait_for(condition, timeout: float, interval: float = 0.01) -> bool:
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        if condition():
            return True
        time.sleep(interval)
    return False


def _finish(process: subprocess.Popen) -> tuple[int | None, str]:
    try:
        _, err = process.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        process.kill()
        _, err = process.communicate()
        return None, err
    return process.returncode, err


def _interrupt_outcome(status: int | None, err: str, kept: bool = True) -> str:
    if status is None:
        return "hang"
    if "Traceback" in err:
        return "traceback"
    lines = [line for line in err.strip().splitlines() if line.strip()]
    return "ok" if status == 130 and len(lines) == 1 and kept else "silent"


def _loadable(directory: Path) -> bool:
    from uvms_dyn.errors import UvmsError
    from uvms_dyn.experiment.record import load_run

    try:
        load_run(directory)
    except UvmsError:
        return False
    return True


def probe_signals(folder: Path) -> list[dict]:
    """Ctrl-C at several stages, SIGKILL while staging, ``--out EXISTING``."""
    cases = []

    def record(label: str, outcome: str, detail: str) -> None:
        cases.append({"case": label, "outcome": outcome, "detail": detail[:300]})
        print(f"  {outcome:<9} {label}: {detail[:150]}", flush=True)

    # Ctrl-C during start-up (imports, scenario, compilation check)
    work = Path(tempfile.mkdtemp(dir=folder))
    process = _start(["run", "paper_step1", "--duration", "1"], work)
    time.sleep(1.0)  # in the imports and the scenario, before the loop
    process.send_signal(signal.SIGINT)
    status, err = _finish(process)
    record("Ctrl-C at start-up", _interrupt_outcome(status, err), f"{status}: {err.strip()[-200:]}")

    # Ctrl-C in the loop: the partial record is kept
    work = Path(tempfile.mkdtemp(dir=folder))
    process = _start(["run", "paper_sine", "-c", "pid", "--duration", "5000", "--out", "out"],
                     work)  # fmt: skip
    time.sleep(15.0)  # well into the loop, also on a loaded machine
    process.send_signal(signal.SIGINT)
    status, err = _finish(process)
    kept = _loadable(work / "out" / "pid")
    record("Ctrl-C in the loop", _interrupt_outcome(status, err, kept),
           f"{status}, partial record kept: {kept}: {err.strip()[-200:]}")

    # Ctrl-C while the figure is written: the finished run is kept
    work = Path(tempfile.mkdtemp(dir=folder))
    process = _start(["run", "paper_step1", "--duration", "20", "--out", "out", "--figure"], work)
    run_dir = work / "out" / "asmc_pid_fat"
    _wait_for(lambda: (run_dir / "run.json").exists(), TIMEOUT, 0.002)
    process.send_signal(signal.SIGINT)
    status, err = _finish(process)
    kept = _loadable(run_dir)
    record("Ctrl-C while the figure is written", _interrupt_outcome(status, err, kept),
           f"{status}, finished run kept: {kept}: {err.strip()[-200:]}")

    # Ctrl-C in reproduce --quick
    work = Path(tempfile.mkdtemp(dir=folder))
    process = _start(["reproduce", "--quick", "--jobs", "1"], work)
    time.sleep(8.0)
    process.send_signal(signal.SIGINT)
    status, err = _finish(process)
    detail = f"{status}: {err.strip()[-200:]}"
    record("Ctrl-C in reproduce", _interrupt_outcome(status, err), detail)

    # SIGKILL while the run directory is staged, 4 times; then one more run into the parent
    left = 0
    work = Path(tempfile.mkdtemp(dir=folder))
    out = work / "out"
    for attempt in range(4):
        process = _start(["run", "paper_step1", "--duration", "20", "--out", "out", "--figure"],
                         work)  # fmt: skip

        def staging(before: int = left) -> bool:
            hidden = [p for p in out.iterdir() if p.name.startswith(".")] if out.is_dir() else []
            return len(hidden) > before

        _wait_for(staging, TIMEOUT, 0.001)
        process.kill()
        process.communicate()
        left = sum(1 for p in out.iterdir() if p.name.startswith(".")) if out.is_dir() else 0
        print(f"    kill {attempt}: {left} hidden directories left", flush=True)
    record("SIGKILL while staging leaves hidden directories", "silent" if left else "ok",
           f"{left} hidden directories after 4 kills")
    result = run_command(["run", "paper_step1", "--duration", "0.5", "--out", "out", "-c", "pid"],
                         work)  # fmt: skip
    left = sum(1 for p in out.iterdir() if p.name.startswith("."))
    record("the next write removes the dead writers' staging", "silent" if left else "ok",
           f"{left} hidden directories after the next run (status {result['status']})")

    # --out EXISTING: refused before the simulation?
    work = Path(tempfile.mkdtemp(dir=folder))
    (work / "out" / "pid").mkdir(parents=True)
    result = run_command(["run", "paper_sine", "-c", "pid", "--duration", "300", "--out", "out"],
                         work)  # fmt: skip
    quick = result["seconds"] < 8.0
    outcome = classify(result, "bad")
    record("--out EXISTING refused before the simulation",
           outcome if outcome != "clean" or quick else "silent",
           f"status {result['status']} after {result['seconds']:.1f} s")
    return cases


def probe_paths(folder: Path) -> list[dict]:
    """A scenario name with ``../`` and the default output of ``uvms bounds``; directory modes."""
    cases = []
    work = Path(tempfile.mkdtemp(dir=folder)) / "inner"
    work.mkdir()
    data = tomllib.loads((ROOT / "scenarios/paper_sine.toml").read_text())
    data["name"] = "x/../../escaped"
    (work / "escape.toml").write_text(tomli_w.dumps(data))
    result = run_command(["bounds", "escape.toml", "--duration", "3"], work)
    escaped = any("escaped" in p.name for p in work.parent.iterdir())
    outcome = "silent" if escaped else classify(result, "good")
    cases.append({"case": "scenario name 'x/../../escaped' and uvms bounds", "outcome": outcome,
                  "detail": f"status {result['status']}, written outside: {escaped}"})
    previous = os.umask(0o022)
    try:
        work = Path(tempfile.mkdtemp(dir=folder))
        result = run_command(["run", "paper_step1", "--duration", "0.5", "--out", "out"], work)
    finally:
        os.umask(previous)
    mode = stat.S_IMODE((work / "out" / "asmc_pid_fat").stat().st_mode)
    cases.append({"case": "run directory mode under umask 022", "outcome":
                  "ok" if mode == 0o755 else "silent", "detail": f"mode {mode:o}"})  # fmt: skip
    for case in cases:
        print(f"  {case['outcome']:<9} {case['case']}: {case['detail']}", flush=True)
    return cases


def tally(cases: list[dict]) -> dict[str, int]:
    """Counts by outcome, and the number tried."""
    counts = collections.Counter(case["outcome"] for case in cases)
    return {"tried": len(cases), **{outcome: counts.get(outcome, 0) for outcome in OUTCOMES}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    classes = ("scenario-fuzz", "campaign-fuzz", "cli", "signals", "paths")
    parser.add_argument("--only", nargs="+", choices=classes, default=list(classes))
    parser.add_argument("--inputs", type=int, default=1030, help="scenario mutations")
    parser.add_argument("--campaign-inputs", type=int, default=300, help="campaign mutations")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="write every case here")
    parser.add_argument("--sigint-ignored", action="store_true",
                        help="start every command with SIGINT ignored (a background job)")
    args = parser.parse_args()
    global SIGINT_IGNORED
    SIGINT_IGNORED = args.sigint_ignored
    results = {}
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        for name in args.only:
            print(f"{name}:", flush=True)
            if name == "scenario-fuzz":
                cases = fuzz("scenario", args.inputs, args.seed)
            elif name == "campaign-fuzz":
                cases = fuzz("campaign", args.campaign_inputs, args.seed)
            elif name == "cli":
                cases = probe_cli(folder)
            elif name == "signals":
                cases = probe_signals(folder)
            else:
                cases = probe_paths(folder)
            results[name] = {"counts": tally(cases), "cases": cases}
            print(f"  {name}: {tally(cases)}", flush=True)
            if name.endswith("fuzz"):
                kinds = collections.Counter(
                    c["detail"].split(":")[0] for c in cases if c["outcome"] == "traceback"
                )
                print(f"  tracebacks by exception: {dict(kinds)}", flush=True)
    print(f"\n{'class':<15}" + "".join(f"{h:>11}" for h in ("tried", *OUTCOMES)))
    for name, result in results.items():
        counts = result["counts"]
        print(f"{name:<15}" + "".join(f"{counts[h]:>11}" for h in ("tried", *OUTCOMES)))
    if args.json is not None:
        with contextlib.suppress(OSError):
            args.json.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()

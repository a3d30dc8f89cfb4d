"""Every URDF of example-robot-data underwater: load, ``uvms check``, any_sine, bounds, view.

    python benchmarks/any_arm_sweep.py [--duration S] [--only TEXT] [--no-view]

For every URDF example-robot-data ships: does it load (and with ``--strict``)? For every
fixed-base arm among them (root not a floating joint, at least two actuated joints; read from
the XML): does it pass ``uvms check``, and do ``uvms run any_sine --arm PATH -c pid``,
``uvms bounds any_sine --arm PATH -c pid`` and ``uvms view any_sine --arm PATH -c pid --html``
complete without divergence (each ``--duration S``, default 10 s)? The commands run in this
process through ``uvms_dyn.cli.main``. Prints one line per URDF, the tracking RMS of each run
(median and largest over the joints), the counts, and every failure with its reason.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import time
import warnings
from importlib import metadata
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.support.example_robots import example_robot_urdfs, fixed_base_arm, label
from uvms_dyn import load_arm
from uvms_dyn.cli import main
from uvms_dyn.errors import UvmsError, UvmsWarning
from uvms_dyn.experiment.record import load_run
from uvms_dyn.testing import check_dynamics_identities


def quiet(argv: list[str]) -> tuple[int, str]:
    """``uvms ARGV`` in this process: (exit status, the last line it printed on stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    lines = [line for line in err.getvalue().splitlines() if "warning:" not in line]
    return status, lines[-1] if lines else ""


def sweep_one(path: Path, folder: Path, duration: float, view: bool) -> dict:
    """Everything about one URDF: a dict of outcomes and reasons."""
    result: dict = {"label": label(path), "fixed_base_arm": fixed_base_arm(path)}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UvmsWarning)
        try:
            arm = load_arm(path)
        except UvmsError as exc:
            result["load"] = f"error: {exc}"
            return result
    result["load"] = "ok"
    result["warnings"] = len(caught)
    result["nv"] = arm.nv
    try:
        load_arm(path, strict=True)
        result["strict"] = "ok"
    except UvmsError as exc:
        result["strict"] = f"error: {exc}"
    if not result["fixed_base_arm"]:
        return result
    report = check_dynamics_identities(arm)
    result["check"] = "ok" if report.passed else "FAIL: " + ", ".join(
        f"{row.name} ({row.value:.2e})" for row in report.failures
    )
    result["not_run"] = [f"{row.name}: {row.note}" for row in report.identities
                         if row.passed is None]  # fmt: skip
    common = ["any_sine", "--arm", str(path), "-c", "pid", "--duration", str(duration)]
    run_dir = folder / "runs"
    status, reason = quiet(["run", *common, "--out", str(run_dir), "--force"])
    result["run"] = "ok" if status == 0 else f"exit {status}: {reason}"
    if status == 0:
        rms = sorted(load_run(run_dir / "pid").metrics["rmse_deg"])
        result["rms"] = (rms[len(rms) // 2], rms[-1])
    status, reason = quiet(["bounds", *common, "--orders", "2,4", "--out",
                            str(folder / "bounds"), "--force"])  # fmt: skip
    result["bounds"] = "ok" if status == 0 else f"exit {status}: {reason}"
    if view:
        status, reason = quiet(["view", *common, "--speed", "max", "--no-wait", "--html",
                                str(folder / "view.html")])  # fmt: skip
        result["view"] = "ok" if status == 0 else f"exit {status}: {reason}"
    return result


def main_sweep(argv: list[str] | None = None) -> int:
    """Run the sweep; print the lines, the counts and the failures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--only", help="only URDFs whose path contains this text")
    parser.add_argument("--no-view", action="store_true", help="skip uvms view")
    args = parser.parse_args(argv)
    paths = [p for p in example_robot_urdfs() if args.only is None or args.only in str(p)]
    version = metadata.version("example-robot-data")
    print(f"example-robot-data {version}: {len(paths)} URDFs; any_sine {args.duration:g} s")
    results = []
    for path in paths:
        start = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder:
            result = sweep_one(path, Path(folder), args.duration, not args.no_view)
        results.append(result)
        keys = ("load", "check", "run", "bounds", "view")
        steps = [f"{k} {'ok' if result[k] == 'ok' else 'FAIL'}" for k in keys if k in result]
        rms = " rms median {:.3g} max {:.3g} deg".format(*result["rms"]) if "rms" in result else ""
        print(f"{result['label']:<62} {', '.join(steps)}{rms} "
              f"({time.perf_counter() - start:.0f} s)", flush=True)
    arms = [r for r in results if r["fixed_base_arm"]]
    loaded_arms = [r for r in arms if r["load"] == "ok"]

    def count(rows: list[dict], key: str) -> int:
        return sum(r.get(key) == "ok" for r in rows)

    print()
    print(f"URDFs: {len(results)}; load: {count(results, 'load')}; "
          f"load with --strict: {count(results, 'strict')}")
    print(f"fixed-base arms: {len(arms)}; load: {len(loaded_arms)}; pass uvms check: "
          f"{count(arms, 'check')}; any_sine run: {count(arms, 'run')}; bounds: "
          f"{count(arms, 'bounds')}" + ("" if args.no_view else f"; view: {count(arms, 'view')}"))
    rms = sorted(r["rms"][0] for r in arms if "rms" in r)
    if rms:
        print(f"tracking RMS (per arm, median over its joints): median {rms[len(rms) // 2]:.3g} "
              f"deg, range {rms[0]:.3g}-{rms[-1]:.3g} deg")
    print("\nfailures:")
    for r in results:
        for key in ("load", "check", "run", "bounds", "view"):
            if key in r and r[key] != "ok":
                print(f"  {r['label']}: {key}: {r[key]}")
    print("\nidentities not run:")
    for r in arms:
        for note in sorted(set(r.get("not_run", []))):
            print(f"  {r['label']}: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main_sweep())

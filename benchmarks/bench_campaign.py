"""Campaign throughput: runs per minute at 1 and 2 workers, and the per-task overhead.

A campaign of ``--samples`` perturbed plants of ``paper_step1`` × (asmc_pid_fat@sim, pid)
runs through the engine (plan → Dask LocalCluster → store), each run ``--duration``
simulated seconds. Workers are warmed first (one run each: imports, numba caches), so the
throughput counts the runs, not the cluster's start, which is printed apart. The
per-task overhead compares the engine's wall time per run at one worker with the same
runs as bare in-process ``simulate`` calls (the adapter's :func:`simulate_run`: scenario
load with the overrides + ``simulate``; the faster of a pass before and one after the
1-worker campaign), and apart from that, the engine's wall time per
run with the evaluation's own time in the worker (scheduling, transfer, the row write).
Targets (campaign issue): >= 1.8x throughput at 2 workers on a 2-core machine; overhead
<= 5 % for a 300 s run. On a shared machine the wall-clock figures depend on the load:
compare the ratios.

Usage:

    python benchmarks/bench_campaign.py [--duration 10] [--samples 6]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from uvms_dyn.campaign import load_campaign, plan
from uvms_dyn.campaign.adapter import simulate_run
from uvms_dyn.campaign.engine import dask_client, run_tasks
from uvms_dyn.campaign.evaluation import evaluate_run
from uvms_dyn.campaign.store import ResultStore

CAMPAIGN = """
name = "bench"
scenario = "paper_step1"
duration = {duration}
controllers = ["asmc_pid_fat@sim", "pid"]
samples = {samples}
seed = {seed}
[perturb]
"actuator.deadband" = {{ relative = 0.2, shared = true }}
"sensor.noise" = {{ uniform = [0.0, 0.05] }}
"water.current.velocity" = {{ normal = [[0.1, 0.0, 0.0], [0.05, 0.05, 0.0]] }}
"""


def bare_seconds(tasks):
    """Wall time [s] of every task's run as a bare in-process call (after one warm-up)."""
    simulate_run(tasks[0].payload.request)
    start = time.perf_counter()
    for task in tasks:
        simulate_run(task.payload.request)
    return time.perf_counter() - start


def engine_seconds(tasks, warm_up, jobs, folder):
    """(cluster start [s], wall time of all tasks on warm workers [s], mean in-worker time [s]).

    ``warm_up`` are other tasks (other keys: Dask would hand back a result it still holds).
    """
    start = time.perf_counter()
    with dask_client(jobs) as client:
        client.wait_for_workers(jobs)
        started = time.perf_counter() - start
        warm = ResultStore.open(folder / f"warm{jobs}", {"hash": "warm"})
        run_tasks(client, warm_up[:jobs], evaluate_run, warm, progress=False)
        store = ResultStore.open(folder / f"timed{jobs}", {"hash": "timed"})
        start = time.perf_counter()
        run_tasks(client, tasks, evaluate_run, store, progress=False)
        elapsed = time.perf_counter() - start
    inside = [row["wall_time_s"] for row in store.rows(t.key for t in tasks)]
    return started, elapsed, sum(inside) / len(inside)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--samples", type=int, default=6)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        file = folder / "bench.toml"
        file.write_text(CAMPAIGN.format(duration=args.duration, samples=args.samples, seed=11))
        tasks = plan.tasks(load_campaign(file))
        other = folder / "warm.toml"
        other.write_text(CAMPAIGN.format(duration=args.duration, samples=2, seed=12))
        warm_up = plan.tasks(load_campaign(other))
        count = len(tasks)
        print(f"{count} runs of {args.duration:g} s (paper_step1, 2 controllers, perturbed)")
        bare = bare_seconds(tasks)
        throughput = {}
        for jobs in (1, 2):
            started, elapsed, inside = engine_seconds(tasks, warm_up, jobs, folder)
            throughput[jobs] = 60.0 * count / elapsed
            print(
                f"  {jobs} worker(s): {throughput[jobs]:6.1f} runs/min ({elapsed:.1f} s; "
                f"cluster start {started:.1f} s; {inside:.3f} s per run inside the worker)"
            )
            if jobs == 1:
                bare = min(bare, bare_seconds(tasks))  # the less disturbed of before and after
                print(f"  bare simulate, in process: {bare / count:.3f} s per run")
                overhead = elapsed / bare - 1.0
                scheduling = elapsed / count / inside - 1.0
                print(
                    f"  per-task overhead at 1 worker vs bare: {100 * overhead:+.1f} % "
                    f"(Dask and store beyond the worker's evaluation: {100 * scheduling:+.1f} %)"
                )
        print(f"  speed-up at 2 workers: {throughput[2] / throughput[1]:.2f}x")


if __name__ == "__main__":
    main()

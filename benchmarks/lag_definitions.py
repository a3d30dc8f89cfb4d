"""Which reading of the paper's "motion lag time" fits its lag and its MATE together?

Table 4 (proposed method) reports lags of 3.0/2.9/4.4/3.2 s with MATE 1.97/2.72/2.66/2.25°
on the sinusoid of eq. 32 (A = 50/30/50/30°, T = 100 s). A pure delay τ has MATE 2A·sin(πτ/T),
9.4/5.5/13.8/6.0° at those lags. This script builds synthetic followers of eq. 32 (no plant,
no controller), each with one parameter, and for every lag definition of ``uvms_dyn.metrics``
finds, per joint, the parameter at which that definition gives the paper's lag, then reports
the follower's MATE there beside the paper's. Followers:

* ``delay``: η(t) = η_d(t − τ), at rest before τ.
* ``hold``: tracks η_d, holds still for d after each reversal of η_d, then catches up at
  ``--catch-up`` deg/s.
* ``stiction``: at rest, sticks until |η_d − η| > δ (at the start and after each reversal),
  then catches up and tracks.
* ``play``: a deadband (backlash) of half-width δ: holds until |η_d − η| reaches δ, then
  follows δ behind.
* ``startup``: at rest for τ0 at the start, then catches up and tracks.
* ``delay+hold``: a pure delay τ_p plus a hold d at each reversal, τ_p giving the paper's
  MATE and d its lag under the reversal dwell.

Metrics as in ``uvms_dyn.metrics.tracking_metrics`` over the window [100, 300] s of a 300 s
run sampled at 10 ms, with the offset as the crossing level; the onset delay and "MATE run"
are over the whole run. Usage (about a minute on one core):

    python benchmarks/lag_definitions.py [--catch-up 10]
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from uvms_dyn import metrics
from uvms_dyn.paper import paper_data

SINE = paper_data()["experiments"]["sine"]
AMPLITUDE = np.array(SINE["amplitude"])
OFFSET = np.array(SINE["offset"])
PERIOD = float(SINE["period"])
OMEGA = 2.0 * np.pi / PERIOD
TABLE4 = paper_data()["tables"]["table4"]
PAPER_LAG = np.array(TABLE4["lag_time"]["proposed"])
PAPER_MATE = np.array(TABLE4["mate"]["proposed"])
PAPER_SDE = np.array(TABLE4["sde"]["proposed"])
T = np.arange(0.0, 300.0 + 0.005, 0.01)
WINDOW = (100.0, 300.0)
TURNS = PERIOD / 4.0 + PERIOD / 2.0 * np.arange(6)  # reversals of η_d: max, min, max, ...

DEFINITIONS = ("sine fit", "xcorr", "reversal dwell", "crossing delay", "onset delay")


def reference(t: np.ndarray) -> np.ndarray:
    """η_d of eq. 32 [deg], shape t.shape + (4,)."""
    return OFFSET + AMPLITUDE * np.sin(OMEGA * np.asarray(t))[..., None]


def hold_and_catch_up(tracked: np.ndarray, holds, catch_up: float) -> np.ndarray:
    """Follow ``tracked`` (N, 4), but hold still over each hold, then close the gap at a rate.

    Args:
        tracked: The signal followed outside the holds [deg], shape (N, 4).
        holds: (start (4,), end (4,), direction) per hold [s]; direction +1 when ``tracked``
            rises after the hold, −1 when it falls.
        catch_up: Speed at which the follower closes the gap after a hold [deg/s].
    """
    eta = tracked.copy()
    for start, end, direction in holds:
        for joint in range(eta.shape[1]):
            value = np.interp(start[joint], T, tracked[:, joint])
            held = (start[joint] <= T) & (T < end[joint])
            eta[held, joint] = value
            after = T >= end[joint]
            ramp = value + direction * catch_up * (T[after] - end[joint])
            pick = np.minimum if direction > 0 else np.maximum
            eta[after, joint] = pick(eta[after, joint], ramp)
    return eta


def delay(tau: np.ndarray, catch_up: float) -> np.ndarray:
    """η_d delayed by τ (4,) [s], at rest at the offset before τ."""
    del catch_up  # a delay follows at the reference's own speed
    return OFFSET + AMPLITUDE * np.sin(OMEGA * np.maximum(T[:, None] - tau, 0.0))


def reversal_holds(turns: np.ndarray, lengths: np.ndarray) -> list:
    """Holds of ``lengths`` (4,) [s] after each reversal time in ``turns`` (k, 4)."""
    return [(turn, turn + lengths, 1 if k % 2 else -1) for k, turn in enumerate(turns)]


def hold(dwell: np.ndarray, catch_up: float) -> np.ndarray:
    turns = np.repeat(TURNS[:, None], 4, axis=1)
    return hold_and_catch_up(reference(T), reversal_holds(turns, dwell), catch_up)


def stiction(width: np.ndarray, catch_up: float) -> np.ndarray:
    """Sticks until the error exceeds δ = ``width`` (4,) [deg], δ < A."""
    fraction = width / AMPLITUDE
    start = np.arcsin(fraction) / OMEGA  # η_d leaves the rest angle by δ
    after_turn = np.arccos(1.0 - fraction) / OMEGA  # η_d falls back δ from its extreme
    turns = np.repeat(TURNS[:, None], 4, axis=1)
    holds = [(np.zeros(4), start, 1), *reversal_holds(turns, after_turn)]
    return hold_and_catch_up(reference(T), holds, catch_up)


def play(width: np.ndarray, catch_up: float) -> np.ndarray:
    """A backlash of half-width δ = ``width`` (4,) [deg], starting at the rest angle."""
    del catch_up  # a play follows at the reference's own speed
    desired = reference(T)
    eta = np.empty_like(desired)
    edges = np.concatenate([[0.0], TURNS, [np.inf]])
    held = OFFSET.copy()
    for k in range(edges.size - 1):
        segment = (edges[k] <= T) & (T < edges[k + 1])
        if k % 2 == 0:  # rising towards a maximum
            eta[segment] = np.maximum(held, desired[segment] - width)
        else:
            eta[segment] = np.minimum(held, desired[segment] + width)
        held = eta[segment][-1]
    return eta


def startup(tau: np.ndarray, catch_up: float) -> np.ndarray:
    return hold_and_catch_up(reference(T), [(np.zeros(4), tau, 1)], catch_up)


def delay_and_hold(tau: np.ndarray, dwell: np.ndarray, catch_up: float) -> np.ndarray:
    tracked = delay(tau, catch_up)
    turns = TURNS[:, None] + tau
    return hold_and_catch_up(tracked, reversal_holds(turns, dwell), catch_up)


FOLLOWERS: dict[str, tuple[Callable[[np.ndarray, float], np.ndarray], str, np.ndarray]] = {
    # name: (follower, parameter label, parameter grid)
    "delay": (delay, "τ [s]", np.linspace(0.0, 10.0, 21)),
    "hold": (hold, "d [s]", np.linspace(0.0, 20.0, 41)),
    "stiction": (stiction, "δ [deg]", np.linspace(0.0, 0.5, 41)),
    "play": (play, "δ [deg]", np.linspace(0.0, 0.4, 41)),
    "startup": (startup, "τ0 [s]", np.linspace(0.0, 10.0, 21)),
}
SCALED = {"stiction", "play"}  # grids in units of the amplitude A


def evaluate(eta: np.ndarray) -> dict[str, np.ndarray]:
    """Every lag definition and the MATE/SDE of one follower, each shape (4,)."""
    desired = reference(T)
    tracking = metrics.tracking_metrics(T, eta, desired, PERIOD, *WINDOW, level=OFFSET)
    return {
        "sine fit": tracking.lag_time,
        "xcorr": tracking.lag_time_xcorr,
        "reversal dwell": tracking.reversal_dwell.mean,
        "crossing delay": tracking.crossing_delay.mean,
        "onset delay": tracking.onset_delay,
        "MATE": tracking.mate,
        "SDE": tracking.sde,
        "MATE run": metrics.mate(desired - eta),
    }


def first_crossing(grid: np.ndarray, values: np.ndarray, target: float) -> float:
    """Where ``values`` over ``grid`` first reaches ``target`` (linear); NaN if it never does."""
    gap = np.nan_to_num(values - target, nan=-np.inf)
    for i in range(grid.size - 1):
        if gap[i] == 0.0:
            return float(grid[i])
        if np.sign(gap[i]) != np.sign(gap[i + 1]) and np.isfinite(gap[i] + gap[i + 1]):
            return float(grid[i] + (grid[i + 1] - grid[i]) * gap[i] / (gap[i] - gap[i + 1]))
    return np.nan


def matched_rows(catch_up: float) -> list[tuple]:
    """The rows of the table, one per (follower, definition).

    Each holds the parameter per joint at which the definition gives the paper's lag,
    whether it is reached, the follower's metrics there, and the largest lag over the grid.
    """
    rows = []
    for name, (follower, label, grid) in FOLLOWERS.items():
        scale = AMPLITUDE if name in SCALED else np.ones(4)
        sweep = [evaluate(follower(value * scale, catch_up)) for value in grid]
        for definition in DEFINITIONS:
            lags = np.array([result[definition] for result in sweep])  # (grid, 4)
            found = np.array(
                [first_crossing(grid * scale[j], lags[:, j], PAPER_LAG[j]) for j in range(4)]
            )
            reachable = np.isfinite(found)
            parameter = np.where(reachable, found, grid[-1] * scale)
            result = evaluate(follower(parameter, catch_up))
            best = np.nanmax(lags, axis=0)
            rows.append((name, label, definition, parameter, reachable, result, best))
    return rows


def fit_delay_and_hold(catch_up: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """(τ_p, d) per joint: the delay gives the paper's MATE, the hold its reversal dwell.

    A delay's error 2A·sin(πτ_p/T) peaks mid-swing and a hold's at the reversals, so
    the MATE is the larger of the two: τ_p = (T/π)·asin(MATE/2A) whenever the hold's
    A(1 − cos ωd) stays below it (checked by the printed MATE).
    """
    tau = PERIOD / np.pi * np.arcsin(PAPER_MATE / (2.0 * AMPLITUDE))
    grid = np.linspace(0.0, 8.0, 33)
    sweep = np.array(
        [evaluate(delay_and_hold(tau, np.full(4, d), catch_up))["reversal dwell"] for d in grid]
    )
    dwell = np.array([first_crossing(grid, sweep[:, j], PAPER_LAG[j]) for j in range(4)])
    return tau, dwell, evaluate(delay_and_hold(tau, dwell, catch_up))


def joints(values: np.ndarray, digits: int = 2) -> str:
    return "/".join("—" if not np.isfinite(v) else f"{v:.{digits}f}" for v in values)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--catch-up", type=float, default=10.0, help="speed after a hold [deg/s] (default 10)"
    )
    args = parser.parse_args()
    print(
        f"Paper (Table 4, proposed): lag {joints(PAPER_LAG, 1)} s, MATE {joints(PAPER_MATE)} deg,"
        f" SDE/MATE {joints(PAPER_SDE / PAPER_MATE)}"
    )
    print(
        f"Pure-delay MATE at the paper's lags: 2A·sin(πτ/T) = "
        f"{joints(2.0 * AMPLITUDE * np.sin(np.pi * PAPER_LAG / PERIOD))} deg"
    )
    print(
        f"Lag settings: reversal smoothing {metrics.REVERSAL_SMOOTHING} s, hysteresis "
        f"{metrics.REVERSAL_HYSTERESIS} deg; crossing band ±{metrics.CROSSING_HYSTERESIS} deg;"
        f" onset {metrics.ONSET_THRESHOLD} deg; catch-up {args.catch_up} deg/s\n"
    )
    print(
        "Each row: the follower's parameter set per joint so that the definition gives the\n"
        "paper's lag; the MATE there (window [100, 300] s, and the whole run); 'fits' when the\n"
        "window MATE is within [0.7, 1.3] x the paper's, 'room' when below 0.7 x (other errors\n"
        "may add the rest), 'too large' above 1.3 x; '—' where no parameter reaches the lag\n"
        "(the largest lag reached is shown instead).\n"
    )
    print(
        "| follower | definition | parameter | lag [s] | MATE [deg] | MATE run [deg] "
        "| SDE/MATE | verdict |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, label, definition, parameter, reachable, result, best in matched_rows(args.catch_up):
        if not reachable.any():
            print(f"| {name} | {definition} | — | max {joints(best)} | — | — | — | unreachable |")
            continue
        ratio = result["MATE"] / PAPER_MATE
        verdicts = np.where(~reachable, "—", np.where(
            ratio > 1.3, "too large", np.where(ratio < 0.7, "room", "fits")))  # fmt: skip
        shown = np.where(reachable, parameter, np.nan)
        print(
            f"| {name} | {definition} | {label} {joints(shown)} | "
            f"{joints(np.where(reachable, result[definition], np.nan))} | "
            f"{joints(np.where(reachable, result['MATE'], np.nan))} | "
            f"{joints(np.where(reachable, result['MATE run'], np.nan))} | "
            f"{joints(result['SDE'] / np.maximum(result['MATE'], 1e-12))} | "
            f"{'/'.join(verdicts)} |"
        )
    tau, dwell, result = fit_delay_and_hold(args.catch_up)
    print(
        f"\ndelay+hold, τ_p for the paper's MATE and d for its lag (reversal dwell):\n"
        f"  τ_p {joints(tau)} s, d {joints(dwell)} s -> reversal dwell "
        f"{joints(result['reversal dwell'])} s, MATE {joints(result['MATE'])} deg, "
        f"SDE/MATE {joints(result['SDE'] / result['MATE'])}\n"
        f"  its other lags: sine fit {joints(result['sine fit'])} s, xcorr "
        f"{joints(result['xcorr'])} s, crossing delay {joints(result['crossing delay'])} s"
    )


if __name__ == "__main__":
    main()

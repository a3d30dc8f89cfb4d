"""The ``uvms`` command: one sub-command per module, and argument parsing nowhere else.

``uvms model [URDF] [--json]`` summarises an arm (:mod:`.model`); ``uvms run SCENARIO -c
NAME …`` runs controllers on a scenario and prints their metrics (:mod:`.run`);
``uvms reproduce`` runs the paper's experiments and prints its tables beside ours
(:mod:`.reproduce`); ``uvms bounds SCENARIO -c NAME`` holds the FAT estimate and its
error bound against the true H (:mod:`.bounds`); ``uvms view`` replays a run or runs a
scenario live in the browser (:mod:`.view`); ``uvms campaign FILE`` runs a Monte Carlo
study or sweep on Dask with paired statistics (:mod:`.campaign`); ``uvms calibrate FILE`` fits
the plant to published results (:mod:`.calibrate`). Each module adds its sub-parser
(``add_parser``) and runs it (``execute``); options shared by several are in
:mod:`.common`. ``uvms check URDF`` runs the dynamics identities on any arm (:mod:`.check`).
Every sub-command turns a :class:`~uvms_dyn.errors.UvmsError` (and a bad argument, and memory
that runs out) into a one-line message on stderr and exit status 2, prints each
:class:`~uvms_dyn.errors.UvmsWarning` as one line ``uvms: warning: …``, and turns Ctrl-C,
wherever it comes, into one line and exit status 130; anything else is a bug and keeps its
traceback. Ctrl-C works even when the parent process ignores SIGINT: :func:`main` restores
Python's handler first.

The ``uvms`` executable (and ``python -m uvms_dyn.cli``) is :func:`console`: :func:`main`, then
an exit that leaves the objects alive to the process's end (:func:`console`).
"""

from __future__ import annotations

import argparse
import gc
import signal
import sys
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from uvms_dyn.cli import bounds, calibrate, campaign, check, model, reproduce, run, view
from uvms_dyn.errors import CampaignInterrupted, SimulationInterrupted, UvmsError, UvmsWarning

COMMANDS = (model, check, run, reproduce, bounds, campaign, calibrate, view)
"""The sub-command modules, in the order ``uvms --help`` lists them."""
INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT)."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and a pointer to ``--help``)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``uvms`` command."""
    parser = _Parser(prog="uvms", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(commands)
    return parser


def _one_line_warnings(previous: Any) -> Any:
    """A ``warnings.showwarning`` that prints a UvmsWarning as one line, others as ``previous``."""

    def show(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
        if issubclass(category, UvmsWarning):
            print(f"uvms: warning: {message}", file=sys.stderr)
        else:
            previous(message, category, *args, **kwargs)

    return show


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``uvms`` command; return its exit status."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    name = "uvms"
    previous = warnings.showwarning
    warnings.showwarning = _one_line_warnings(previous)
    try:
        args = build_parser().parse_args(argv)
        name = f"uvms {args.command}"
        return int(args.execute(args))
    except (SimulationInterrupted, CampaignInterrupted) as exc:  # Ctrl-C, the work kept
        print(f"{name}: interrupted (Ctrl-C): {exc}", file=sys.stderr)
        return INTERRUPTED
    except UvmsError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"{name}: error: out of memory (see --allow-large and the limits in "
              "docs/errors.md)", file=sys.stderr)  # fmt: skip
        return 2
    except KeyboardInterrupt:
        print(f"{name}: interrupted (Ctrl-C)", file=sys.stderr)
        return INTERRUPTED
    finally:
        warnings.showwarning = previous


def console() -> NoReturn:
    """The ``uvms`` executable: exit with :func:`main`'s status.

    Before it exits, the objects alive are frozen (``gc.freeze``), so that the interpreter's
    shutdown does not collect them: after a command that loaded numba's kernels (some 130 000
    objects) that collection cost about 0.5 s of the process (``benchmarks/bench_startup.py``
    shows the whole process with and without it). Files and streams are closed and flushed as
    in any exit; only the memory the process is about to give back is left alone.
    """
    status = main()
    gc.freeze()
    sys.exit(status)

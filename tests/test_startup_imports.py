"""A fixed-base ``uvms run`` imports only what it uses: the heavy optional imports stay lazy.

``scipy.optimize`` (about 0.3 s to import) serves only the allocation's layout check of a
vehicle in DP, and matplotlib only the figures; neither may come with the loop, the record
or the CLI (``benchmarks/bench_startup.py`` profiles the start-up).
"""

import subprocess
import sys

LAZY = ("scipy.optimize", "matplotlib")
"""Modules a fixed-base run must not import."""


def test_the_run_path_imports_no_lazy_module():
    source = (
        "import sys, uvms_dyn.cli, uvms_dyn.cli.run, uvms_dyn.experiment.loop, "
        "uvms_dyn.experiment.record\n"
        f"print(sorted(name for name in {LAZY!r} if name in sys.modules))"
    )
    command = [sys.executable, "-c", source]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


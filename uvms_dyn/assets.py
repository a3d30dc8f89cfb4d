"""Where the project's data files live: the shipped arm, scenarios, campaigns, example-robot-data.

The project is installed from its checkout (``pip install -e .``); the data
folders ``urdf/``, ``scenarios/`` and ``campaigns/`` sit beside the ``uvms_dyn`` package.
"""

from __future__ import annotations

import sys
from pathlib import Path

from uvms_dyn.errors import ModelError

PROJECT_ROOT = Path(__file__).resolve().parent.parent
URDF_DIR = PROJECT_ROOT / "urdf"
SCENARIO_DIR = PROJECT_ROOT / "scenarios"
CAMPAIGN_DIR = PROJECT_ROOT / "campaigns"
SHIPPED_ARM = URDF_DIR / "uvms_arm.urdf"

#: URDFs of example-robot-data used to show that any arm can go underwater,
#: relative to ``<prefix>/share/example-robot-data/robots``.
EXAMPLE_ROBOTS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
}


def example_robot_data_share() -> Path:
    """Return the ``share`` folder that holds example-robot-data (its package dir).

    example-robot-data >= 4.4 installs its robots under
    ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``; Pinocchio
    resolves ``package://`` mesh paths against this ``share`` folder.

    Raises:
        ModelError: example-robot-data is not installed.
    """
    for entry in map(Path, sys.path):
        candidate = entry / "cmeel.prefix" / "share"
        if (candidate / "example-robot-data" / "robots").is_dir():
            return candidate
    raise ModelError(
        "example-robot-data not found under any sys.path entry "
        "(expected <site-packages>/cmeel.prefix/share/example-robot-data); "
        "install it with `pip install example-robot-data`"
    )


def example_robot_urdf(name: str) -> Path:
    """Return the URDF path of an example-robot-data arm, e.g. ``"ur5"``.

    Raises:
        ModelError: unknown name (the message lists the known ones) or missing file.
    """
    if name not in EXAMPLE_ROBOTS:
        raise ModelError(f"unknown example robot {name!r}; known: {sorted(EXAMPLE_ROBOTS)}")
    path = example_robot_data_share() / "example-robot-data" / "robots" / EXAMPLE_ROBOTS[name]
    if not path.is_file():
        raise ModelError(f"example robot {name!r}: file not found: {path}")
    return path

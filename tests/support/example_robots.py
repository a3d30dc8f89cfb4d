"""example-robot-data's URDFs, and which of them are fixed-base arms (for the any-arm tests).

A fixed-base arm here is a URDF whose root link is not moved by a ``floating`` joint and that
has at least two actuated (revolute, continuous or prismatic) joints, hands included. Read
from the XML, so that a file the loader rejects is still classified.
"""

from __future__ import annotations

from pathlib import Path

from lxml import etree

from uvms_dyn.assets import example_robot_data_share

ACTUATED = ("revolute", "continuous", "prismatic")


def example_robot_urdfs() -> list[Path]:
    """Every ``.urdf`` file example-robot-data ships, sorted by path."""
    return sorted((example_robot_data_share() / "example-robot-data" / "robots").rglob("*.urdf"))


def label(path: Path) -> str:
    """``package/…/file.urdf`` relative to example-robot-data's robots folder."""
    return str(path.relative_to(example_robot_data_share() / "example-robot-data" / "robots"))


def fixed_base_arm(path: Path) -> bool:
    """Whether the URDF's root is not a floating joint and it has >= 2 actuated joints."""
    try:
        root = etree.parse(str(path)).getroot()
    except etree.XMLSyntaxError:
        return False
    joints = root.findall("joint")
    children = {j.find("child").get("link") for j in joints if j.find("child") is not None}
    roots = [link.get("name") for link in root.findall("link") if link.get("name") not in children]
    floating = any(
        j.get("type") == "floating" and j.find("parent") is not None
        and j.find("parent").get("link") in roots
        for j in joints
    )  # fmt: skip
    return not floating and sum(j.get("type") in ACTUATED for j in joints) >= 2

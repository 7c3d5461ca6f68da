"""The industrial arms the project builds FMUs for besides its 3-link arm: their URDF (from the
example-robot-data package in the venv) and their side file (robots/<name>.toml at the repository
root: drive data URDF does not carry and the plant's reference configuration).

    manipulator-fd robots NAME OUT_DIR     # prints the URDF's path, then the TOML's

(``export``; ``manipulator-fd robots --help`` lists the options, ``python -m manipulator_fd.robots``
is the same), which the FMU build takes as ``cargo build-fmu --robot URDF --robot-config TOML``.

- ``ur5``: Universal Robots UR5, 6 revolute joints, the URDF as shipped.
- ``panda``: Franka Emika Panda, 7 revolute joints; its two prismatic finger joints made fixed
  (the second mimics the first, and a serial chain has one tip): the fingers are then rigid
  parts of the hand.
"""

from __future__ import annotations

import shutil
import tomllib
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

#: The robots ``export`` knows.
ROBOTS = ("ur5", "panda")

REPO = Path(__file__).resolve().parents[2]
#: The side files, one per robot.
SIDE_FILES = REPO / "robots"

# example-robot-data 6 ships its URDFs without a Python module: locate them in the package.
ERD = Path(metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"))

_SHIPPED = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
}


def _check(name: str) -> None:
    if name not in ROBOTS:
        raise ValueError(f"unknown robot {name!r}: one of {', '.join(ROBOTS)}")


def fix_joints(src: Path, out: Path, prefix: str) -> Path:
    """Write the URDF ``src`` to ``out`` with the joints whose names start with ``prefix`` fixed
    (and so no mimic): a serial chain has one tip, a gripper becomes a rigid part of the hand."""
    tree = ET.parse(src)
    for joint in tree.getroot().iter("joint"):
        if joint.get("name", "").startswith(prefix):
            joint.set("type", "fixed")
            for tag in ("mimic", "axis", "limit", "dynamics"):
                for child in joint.findall(tag):
                    joint.remove(child)
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out


def write_urdf(name: str, out_dir: Path | str) -> Path:
    """Write robot ``name``'s serial-chain URDF as ``out_dir/<name>.urdf``; its path."""
    _check(name)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    src, out = ERD / _SHIPPED[name], out_dir / f"{name}.urdf"
    if name == "panda":
        return fix_joints(src, out, "panda_finger_joint")
    shutil.copyfile(src, out)
    return out


def side_file(name: str) -> dict:
    """Robot ``name``'s side file, parsed."""
    _check(name)
    with open(SIDE_FILES / f"{name}.toml", "rb") as f:
        return tomllib.load(f)


def export(name: str, out_dir: Path | str) -> tuple[Path, Path]:
    """Write robot ``name``'s URDF and side file into ``out_dir``: (urdf_path, toml_path)."""
    urdf = write_urdf(name, out_dir)
    toml = Path(out_dir) / f"{name}.toml"
    shutil.copyfile(SIDE_FILES / f"{name}.toml", toml)
    return urdf, toml


if __name__ == "__main__":
    import sys

    from manipulator_fd.cli import main
    raise SystemExit(main(["robots", *sys.argv[1:]]))

"""``manipulator-fd robots NAME OUT_DIR``: a shipped robot's URDF and side file written into
OUT_DIR, their paths printed (``manipulator_fd.robots.export``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import robots


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd robots", description=robots.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("name", choices=robots.ROBOTS)
    ap.add_argument("out_dir", type=Path)
    return ap


def run(args) -> int:
    for path in robots.export(args.name, args.out_dir):
        print(path)
    return 0

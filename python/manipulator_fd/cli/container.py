"""``manipulator-fd container``: the plant and FD FMUs of --dist in one container FMU (built by
fmucontainer, its path printed), optionally run with FMPy (``manipulator_fd.container``)."""

from __future__ import annotations

import argparse

from .. import container


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd container", description=container.__doc__.split("\n\n")[0])
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--out", default="out/container")
    ap.add_argument("--sequential", action="store_true")
    ap.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                    help="start value, e.g. plant.fault_kind=1 or fd.law=2 (repeatable)")
    ap.add_argument("--stop-time", type=float, metavar="S",
                    help="also run the container for S seconds with FMPy and print the latched fault")
    return ap


def run(args) -> int:
    bad = [s for s in args.start if "=" not in s]
    if bad:
        parser().error(f"--start {bad[0]!r}: expected NAME=VALUE")
    start = dict(s.split("=", 1) for s in args.start)
    fmu = container.build(args.dist, args.out, start, args.sequential)
    print(fmu)
    if args.stop_time is not None:
        log = container.ContainerLog(container.schedule_line(fmu))
        res = container.simulate(fmu, log, stop_time=args.stop_time, output=["fault", "t_fault"])
        print(f"{container.schedule_line(fmu)} fault {res['fault'][-1]}, t_fault {res['t_fault'][-1]:g} s")
        if log.problems():
            return 1
    return 0

"""``manipulator-fd demo``: the paper's scenarios with both laws through the coupled FMUs of
--dist, the detection and FS/FT tables printed, the plots written to --out (``manipulator_fd.demo``)."""

from __future__ import annotations

import argparse
import os
import time

from .. import demo, plots


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd demo", description=demo.__doc__)
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--out", default="out")
    return ap


def run(args) -> int:
    plant = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd = os.path.join(args.dist, "ManipulatorFD.fmu")
    out = plots.ensure(args.out)
    t0 = time.time()
    outcomes, runs = demo.run_scenarios(plant, fd)
    print(f"{len(outcomes)} coupled runs in {time.time() - t0:.1f} s\n")
    print(demo.report(outcomes, runs))
    demo.write_plots(runs, out)
    print(f"\nplots written to {out}/")
    # The table is the result; the acceptance of each experiment is asserted by the tests.
    return 0

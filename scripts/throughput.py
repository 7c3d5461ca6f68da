#!/usr/bin/env python3
"""Co-simulation throughput: plant + FD, 10 s at 1 kHz, through the FMPy Python master.

    .venv/bin/python scripts/throughput.py [--t-end 10] [--repeat 3] [--law 1]

Prints, as medians over `--repeat` runs (with min-max):

* the real-time factor of python/manipulator_fd/master.py `simulate` (simulated s / wall s),
  the master exactly as ./run and the tests use it (it also records 40 signals per step);
* the same master loop with both FMUs replaced by stubs that do no work (FMPy's FMU2Slave
  swapped for an object with the same methods returning zeros): the wall time of the master
  itself; the difference is the share of wall time in the FMU calls (FMPy's ctypes wrappers +
  the FMUs' code);
* the share of the FMUs' own code: per communication step the plant step and the FD's
  fmi2SetReal + fmi2DoStep + fmi2GetReal round trip as measured by `cargo bench` (criterion's
  medians in target/criterion, written by scripts/bench), times the number of steps, over the
  master's wall time. Skipped if scripts/bench has not been run.

and the same 10 s through the other engines of the tests: ManipulatorFDSystem.fmu and an
fmucontainer container of the two FMUs, each run by FMPy's `simulate_fmu` (recording 2 outputs
per step), and libcosim (python/manipulator_fd/libcosim.py, recording 5 FD outputs).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

import manipulator_fd.master as master  # noqa: E402
from manipulator_fd.fmu import Fmu  # noqa: E402


class StubSlave:
    """FMU2Slave's interface as the master uses it, doing nothing."""

    def instantiate(self, *a, **k):
        pass

    def setupExperiment(self, *a, **k):
        pass

    def enterInitializationMode(self):
        pass

    def exitInitializationMode(self):
        pass

    def setReal(self, vr, values):
        pass

    def setInteger(self, vr, values):
        pass

    def setBoolean(self, vr, values):
        pass

    def getReal(self, vr):
        return [0.0] * len(vr)

    def getBoolean(self, vr):
        return [False] * len(vr)

    def getInteger(self, vr):
        return [0] * len(vr)

    def doStep(self, *a, **k):
        pass

    def terminate(self):
        pass

    def freeInstance(self):
        pass


class StubFmu(Fmu):
    """The master's Fmu wrapper (model description, names, value references) on a StubSlave."""

    def __post_init__(self):
        super().__post_init__()
        self.slave = StubSlave()


def run_master(plant, fd, t_end, law, stub):
    saved = master.Fmu
    master.Fmu = StubFmu if stub else Fmu
    try:
        t0 = time.perf_counter()
        master.simulate(plant, fd, t_end=t_end, fd_params={"law": law})
        return time.perf_counter() - t0
    finally:
        master.Fmu = saved


def criterion_median_ns(*parts):
    path = ROOT.joinpath("target", "criterion", *parts, "new", "estimates.json")
    if not path.is_file():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--law", type=int, default=1, choices=(1, 2))
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    a = ap.parse_args()
    plant, fd = f"{a.dist}/ManipulatorPlant.fmu", f"{a.dist}/ManipulatorFD.fmu"
    n = int(round(a.t_end / 1e-3))
    # Startup (extraction, dlopen) is part of every run; a first run warms the file cache.
    run_master(plant, fd, 0.1, a.law, stub=False)
    full, stub = [], []
    for _ in range(a.repeat):
        full.append(run_master(plant, fd, a.t_end, a.law, stub=False))
        stub.append(run_master(plant, fd, a.t_end, a.law, stub=True))
    med = statistics.median
    w_full, w_stub = med(full), med(stub)
    law_name = {1: "super_twisting", 2: "suboptimal"}[a.law]
    print(f"FMPy master, plant + FD ({law_name}, FD h default), {a.t_end:g} s at 1 kHz "
          f"({n} steps), median of {a.repeat} (min-max):")
    print(f"  wall time            {w_full:7.3f} s  ({min(full):.3f}-{max(full):.3f})   "
          f"real-time factor {a.t_end / w_full:6.1f}x  ({a.t_end / max(full):.1f}-{a.t_end / min(full):.1f})")
    print(f"  same loop, stub FMUs {w_stub:7.3f} s  ({min(stub):.3f}-{max(stub):.3f})   "
          f"({1e6 * w_stub / n:.1f} us per step of master alone)")
    share_calls = (w_full - w_stub) / w_full
    print(f"  in the FMU calls (FMPy ctypes wrappers + FMU code): {100 * share_calls:5.1f} % "
          f"of the wall time ({1e6 * (w_full - w_stub) / n:.1f} us per step)")
    plant_ns = criterion_median_ns("plant", "step_1ms")
    fd_ns = criterion_median_ns("abi_set_step_get", law_name, "h=0.25ms")
    if plant_ns is None or fd_ns is None:
        print("  FMU code alone: run scripts/bench first (criterion medians of the plant step "
              "and of the FD C-ABI round trip)")
    else:
        code = n * (plant_ns + fd_ns) * 1e-9
        print(f"  FMU code alone (criterion: plant step {plant_ns / 1e3:.2f} us + FD set/step/get "
              f"{fd_ns / 1e3:.2f} us per step): {100 * code / w_full:5.1f} % of the wall time "
              f"(target <= 10 %)")
    others(a, law_name, plant, fd)


def others(a, law_name, plant, fd):
    """Real-time factors of the other engines, median of `a.repeat` runs."""
    import tempfile

    from fmpy import simulate_fmu

    from manipulator_fd import container, libcosim

    def timed(f):
        times = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            f()
            times.append(time.perf_counter() - t0)
        return statistics.median(times), min(times), max(times)

    kw = dict(stop_time=a.t_end, step_size=1e-3, output_interval=1e-3, output=["fault", "dtau_hat[1]"])
    with tempfile.TemporaryDirectory() as tmp:
        box = container.build(a.dist, tmp, {"fd.law": a.law})
        runs = {
            "ManipulatorFDSystem.fmu, fmpy simulate_fmu": lambda: simulate_fmu(
                f"{a.dist}/ManipulatorFDSystem.fmu", start_values={"law": a.law}, **kw),
            # container.simulate: simulate_fmu with a logger that takes the runtime's fixed
            # preamble for what it is and prints any other message.
            "fmucontainer (parallel), fmpy simulate_fmu": lambda: container.simulate(box, **kw),
            "libcosim (libcosimpy), plant + FD": lambda: libcosim.run(plant, fd, {}, a.law, a.t_end),
        }
        print(f"other engines, {law_name}, {a.t_end:g} s at 1 kHz, median of {a.repeat} (min-max):")
        for name, f in runs.items():
            med, lo, hi = timed(f)
            print(f"  {name:44s} {med:7.3f} s  ({lo:.3f}-{hi:.3f})   real-time factor {a.t_end / med:6.1f}x")


if __name__ == "__main__":
    main()

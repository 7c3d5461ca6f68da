"""ManipulatorPlant.fmu and ManipulatorFD.fmu coupled by an FMU container of
fmu-manipulation-toolbox (`fmucontainer`), the tool users reach for to ship a system of FMUs as
one FMU:

    python -m manipulator_fd.container [--dist dist] [--out out/container] [--sequential]
        [--start plant.fault_kind=1 ...]

writes the container's description (`ManipulatorFDContainer.csv`: one LINK per coupled
signal, the diagnoser's outputs and the plant's ground truth as OUTPUTs, START values for the
scenario) next to copies of the two FMUs and runs `fmucontainer` on it.

Scheduling: in its default (parallel) mode the container steps both FMUs from t to t + h with
the inputs they had at t and then copies outputs to inputs, so each connection carries one
communication step of delay relative to a sequential (Gauss-Seidel) scheme. That is the
project's master (python/manipulator_fd/master.py): the FD sees the plant's tau and q_meas of t
over [t, t + h], and the container's numbers are the master's bit for bit. With `-sequential`
the plant steps first and the FD then sees tau, q_meas of t + h over [t, t + h]: no delay, one
step ahead of what the plant's controller held over that interval.

The container does not set parameters after it is built (its `-auto-parameter` cannot expose
our scalar elements such as `m[1]`, which it takes for FMI 3 arrays), so the scenario is given
as START values, and a container is built per scenario.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

from .fmu import vector

PLANT, FD = "ManipulatorPlant.fmu", "ManipulatorFD.fmu"
#: The diagnoser's inputs and the plant outputs of the same name that drive them (Fig. 1).
COUPLED = vector("tau") + vector("q_meas")
FD_OUTPUTS = vector("dtau_hat") + vector("r_tau") + vector("r_q") + ["fault", "t_fault"]
PLANT_OUTPUTS = vector("q") + vector("dtau_applied") + vector("dq_applied")
NAME = "ManipulatorFDContainer"


def rules(start: dict[str, float | int]) -> str:
    """The container description (fmucontainer's CSV rules). `start` maps `plant.<name>` or
    `fd.<name>` to a start value. Container outputs are named `plant.<name>` and `<name>` for the
    FD's, as in ManipulatorFDSystem.fmu."""
    rows = ["rule;from_fmu;from_port;to_fmu;to_port", f"FMU;{PLANT};;;", f"FMU;{FD};;;"]
    rows += [f"LINK;{PLANT};{n};{FD};{n}" for n in COUPLED]
    rows += [f"OUTPUT;{FD};{n};;{n}" for n in FD_OUTPUTS]
    rows += [f"OUTPUT;{PLANT};{n};;plant.{n}" for n in PLANT_OUTPUTS]
    fmus = {"plant": PLANT, "fd": FD}
    for name, value in start.items():
        component, variable = name.split(".", 1)
        rows.append(f"START;{fmus[component]};{variable};{value};")
    return "\n".join(rows) + "\n"


def build(dist: str | os.PathLike, out: str | os.PathLike, start: dict, sequential: bool = False) -> Path:
    """Write the description and the container FMU into `out`; return the FMU's path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for f in (PLANT, FD):
        shutil.copyfile(Path(dist) / f, out / f)
    (out / f"{NAME}.csv").write_text(rules(start))
    fmucontainer = Path(sys.executable).parent / "fmucontainer"
    cmd = [str(fmucontainer), "-container", f"{NAME}.csv:0.001", "-no-auto-input", "-no-auto-output",
           "-fmu-directory", str(out)]
    if sequential:
        cmd.append("-sequential")
    r = subprocess.run(cmd, cwd=out, capture_output=True, text=True, timeout=300)
    fmu = out / f"{NAME}.fmu"
    if r.returncode != 0 or not fmu.is_file():
        raise RuntimeError(f"fmucontainer failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return fmu


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--out", default="out/container")
    ap.add_argument("--sequential", action="store_true")
    ap.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                    help="start value, e.g. plant.fault_kind=1 or fd.law=2 (repeatable)")
    a = ap.parse_args(argv)
    start = dict(s.split("=", 1) for s in a.start)
    print(build(a.dist, a.out, start, a.sequential))


if __name__ == "__main__":
    main()

"""ManipulatorPlant.fmu and ManipulatorFD.fmu coupled by an FMU container of
fmu-manipulation-toolbox (`fmucontainer`), the tool users reach for to ship a system of FMUs as
one FMU:

    manipulator-fd container [--dist DIR] [--out DIR] [--sequential] [--start plant.fault_kind=1 ...]
        [--stop-time S]

(``manipulator-fd container --help`` lists the options; ``python -m manipulator_fd.container`` is
the same)
writes the container's description (`ManipulatorFDContainer.csv`: one LINK per coupled signal,
the diagnoser's outputs and the plant's ground truth as OUTPUTs, START values for the scenario)
next to copies of the two FMUs and runs `fmucontainer` on it (`build`); with `--stop-time` it
then runs the container (`simulate`) and prints the latched fault (exit status 1 if the
container logged any warning or error other than the runtime's preamble, see Log below).

Scheduling: in its default (parallel) mode the container steps both FMUs from t to t + h with
the inputs they had at t and then copies outputs to inputs, so each connection carries one
communication step of delay relative to a sequential (Gauss-Seidel) scheme. That is the
project's master (python/manipulator_fd/master.py): the FD sees the plant's tau and q_meas of t
over [t, t + h], and the container's numbers are the master's bit for bit. With `-sequential`
the plant steps first and the FD then sees tau, q_meas of t + h over [t, t + h]: no delay, one
step ahead of what the plant's controller held over that interval.

The container does not set parameters after it is built (its `-auto-parameter` cannot expose
our scalar elements such as `m[1]`, which it takes for FMI 3 arrays), so the scenario is given
as START values, and a container is built per scenario. It is built with `-no-auto-link`: the
LINK rows name every coupled scalar, and fmucontainer's auto-link would add a second route for
the aggregates `tau` and `q_meas` (and log an ERROR that it cannot expose them in FMI 2).

Log: the runtime of fmu-manipulation-toolbox 2.0 (the container's binary) logs three lines
through the FMI logger on every instantiation, whatever the description and options say:

* `FMUContainer 'V2.0'` at fmi2Warning (its version banner, container_configure);
* `Solver configure....` at fmi2Error: a trace left in solver_new (container/solver.c), which
  container_configure calls unconditionally, before container.txt is read, to set up the
  Model-Exchange solver; this container embeds two Co-Simulation FMUs and no ME FMU
  (container.txt: `2 0`), so that solver has nothing to do. No option and no rule can avoid
  the line; it reports no failure (instantiation and every later call succeed);
* `Container use PARALLEL mode with MONO thread.` (with `-sequential`: `Container use
  SEQUENTIAL mode.`) at fmi2Warning: read_flags logs the schedule it read at that level in
  every mode. It names the schedule wanted here: Jacobi, one thread.

An importer of your own shows them as it shows warnings and errors (FMPy's default logger
prints `[WARNING] ...`, `[ERROR] ...`): read them as the information above. `simulate` runs
the container through FMPy with a logger that records these exact lines as INFO (the schedule
line only for the schedule the container was built with) and prints every other message with
its own status, so a normal run prints nothing and a real warning or error still shows.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from .fmu import vector

PLANT, FD = "ManipulatorPlant.fmu", "ManipulatorFD.fmu"
#: The diagnoser's inputs and the plant outputs of the same name that drive them (Fig. 1).
COUPLED = vector("tau") + vector("q_meas")
FD_OUTPUTS = vector("dtau_hat") + vector("r_tau") + vector("r_q") + ["fault", "t_fault"]
PLANT_OUTPUTS = vector("q") + vector("dtau_applied") + vector("dq_applied")
NAME = "ManipulatorFDContainer"
#: The container's communication step (s), the FMUs' own.
STEP = 1e-3

#: FMI 2.0 status names, as FMPy prints them.
STATUS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
#: (status, message) the container runtime of fmu-manipulation-toolbox 2.0 logs when it is
#: instantiated, whatever its description (see the module docstring).
RUNTIME_PREAMBLE = frozenset({("WARNING", "FMUContainer 'V2.0'"), ("ERROR", "Solver configure....")})
#: The line its read_flags logs (at WARNING) for the schedule flags of container.txt,
#: keyed by (multi-threaded, sequential).
SCHEDULE_LINE = {
    (False, False): "Container use PARALLEL mode with MONO thread.",
    (True, False): "Container use PARALLEL mode with MULTI thread",
    (False, True): "Container use SEQUENTIAL mode.",
    (True, True): "Container use SEQUENTIAL mode.",
}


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
    out = Path(out).resolve()  # fmucontainer runs in `out` and is given it: a relative path would not resolve there
    out.mkdir(parents=True, exist_ok=True)
    for f in (PLANT, FD):
        shutil.copyfile(Path(dist) / f, out / f)
    (out / f"{NAME}.csv").write_text(rules(start))
    fmucontainer = Path(sys.executable).parent / "fmucontainer"
    cmd = [str(fmucontainer), "-container", f"{NAME}.csv:{STEP}", "-no-auto-input", "-no-auto-output",
           "-no-auto-link", "-fmu-directory", str(out)]
    if sequential:
        cmd.append("-sequential")
    r = subprocess.run(cmd, cwd=out, capture_output=True, text=True, timeout=300)
    fmu = out / f"{NAME}.fmu"
    if r.returncode != 0 or not fmu.is_file():
        raise RuntimeError(f"fmucontainer failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return fmu


def schedule_line(fmu: str | os.PathLike) -> str:
    """The line the runtime logs for the schedule a built container runs (from the flags line
    `<MT> <Profiling> <Sequential>` of its resources/container.txt)."""
    with zipfile.ZipFile(fmu) as z:
        lines = z.read("resources/container.txt").decode().splitlines()
    flags = lines[lines.index("# Container flags <MT> <Profiling> <Sequential>") + 1].split()
    mt, _, sequential = (int(f) != 0 for f in flags)
    return SCHEDULE_LINE[(mt, sequential)]


class ContainerLog:
    """An FMI logger for a container FMU: records (status, message) in `records`, the runtime's
    preamble and `schedule` line as INFO, and prints every other message as FMPy does."""

    def __init__(self, schedule: str):
        self.expected = RUNTIME_PREAMBLE | {("WARNING", schedule)}
        self.records: list[tuple[str, str]] = []

    def __call__(self, component, instance_name, status, category, message):
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        if (label, text) in self.expected:
            label = "INFO"
        else:
            print(f"[{label}] {text}", flush=True)
        self.records.append((label, text))

    def problems(self) -> list[tuple[str, str]]:
        """Every message that is not the runtime's known preamble or schedule line."""
        return [r for r in self.records if r[0] != "INFO"]


def simulate(fmu: str | os.PathLike, log: ContainerLog | None = None, **kwargs):
    """fmpy.simulate_fmu on a container FMU at its step, its FMI log in `log` (a ContainerLog
    for the container's own schedule when None). Keyword arguments go to simulate_fmu."""
    from fmpy import simulate_fmu

    log = ContainerLog(schedule_line(fmu)) if log is None else log
    kwargs.setdefault("step_size", STEP)
    kwargs.setdefault("output_interval", STEP)
    try:
        return simulate_fmu(str(fmu), logger=log, **kwargs)
    finally:
        _restore_fmpy_logger()


_fmpy_print = None


def _restore_fmpy_logger():
    """FMPy's native logger proxy (fmpy/logging, needed to format the variadic messages) calls
    one global callback: the last one passed to simulate_fmu(logger=...), also from FMPy's
    default callbacks. Point it back at FMPy's printLogMessage, or a later run with the default
    logger calls ours after it is freed (a segmentation fault)."""
    from ctypes import byref

    from fmpy.fmi1 import printLogMessage
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    global _fmpy_print
    if _fmpy_print is None:
        _fmpy_print = fmi2CallbackLoggerTYPE(printLogMessage)  # lives as long as the proxy uses it
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _fmpy_print
    addLoggerProxy(byref(callbacks))


if __name__ == "__main__":
    from manipulator_fd.cli import main
    raise SystemExit(main(["container", *sys.argv[1:]]))

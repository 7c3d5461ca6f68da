"""FMPy masters that couple ManipulatorPlant.fmu and ManipulatorFD.fmu in the orders other
importers use to initialize, connect and step (all Jacobi at 1 ms once running):

- ``master``: the project's own (python/manipulator_fd/master.py): the plant is initialized
  first, its outputs are set as the FD's inputs in the FD's Initialization Mode.
- ``omsimulator``: OMSimulator 2.1.3 (weakly coupled system): both FMUs in Initialization Mode,
  the plant's outputs (InitialUnknowns read there) copied to the FD's inputs, both exit, the
  outputs are copied again before the first step.
- ``zero_inputs``: the FD's inputs set to 0.0 in Initialization Mode (an importer that
  propagates its own initial values).
- ``initialize_first``: libcosim: every FMU initialized with its start values before any
  connection; the connections are applied before each step, the first included.
- ``ssp``: FMPy's SSP runner (fmpy/ssp/simulation.py): initialized before connecting, every
  connector at 0.0 over the first step, then the values after each step.
- ``fmusim``: the Modelica Association's fmusim (Reference-FMUs), which runs one FMU with its
  inputs from a file: NULL allocateMemory and freeMemory (the FMUs declare
  canNotUseMemoryManagementFunctions), start values and inputs set in the Instantiated state,
  before fmi2SetupExperiment (no stop time), Initialization Mode entered and left with nothing
  set, the inputs applied before each step. The plant runs so first; the FD is given its
  outputs as fmusim's input file would.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from manipulator_fd.fmu import Fmu, vector
from manipulator_fd.master import joints, simulate

ORDERS = ("master", "omsimulator", "zero_inputs", "initialize_first", "ssp", "fmusim")


@dataclass
class Verdict:
    """What a user reads off a run: the latched code at the end, its detection time, every
    change of the code (time, new code), the fault estimate over the last second and the first
    time any residual was raised."""

    code: int
    t_fault: float
    changes: list
    dtau_hat_last_s: np.ndarray
    t_first_flag: float

    @staticmethod
    def of(t, code, t_fault, dtau_hat, flags) -> "Verdict":
        last = t >= t[-1] - 1.0
        raised = np.flatnonzero(flags.any(axis=1))
        changed = np.flatnonzero(np.diff(code)) + 1
        return Verdict(int(code[-1]), float(t_fault[-1]), [(float(t[k]), int(code[k])) for k in changed],
                       dtau_hat[last].mean(axis=0), float(t[raised[0]]) if raised.size else np.inf)


def couple(order: str, plant_fmu: str, fd_fmu: str, t_end: float, plant_params: dict,
           fd_params: dict, h: float = 1e-3) -> Verdict:
    """Run the pair from 0 to `t_end` initialized and connected as `order` does (any number of
    joints: the FD's)."""
    nj = joints(fd_fmu)
    coupling = vector("tau", nj) + vector("q_meas", nj)
    fd_reals = vector("dtau_hat", nj) + ["t_fault"]
    fd_flags = vector("r_tau", nj) + vector("r_q", nj)
    if order == "master":
        run = simulate(plant_fmu, fd_fmu, t_end, plant_params=plant_params, fd_params=fd_params, h=h)
        return Verdict.of(run.t, run["fault"], run["t_fault"], run.stack("dtau_hat"),
                          np.column_stack([run[n] for n in fd_flags]))
    memory = order != "fmusim"
    plant, fd = Fmu(plant_fmu, name="plant", memory=memory), Fmu(fd_fmu, name="fd", memory=memory)
    try:
        p, f = plant.slave, fd.slave
        out, inp = plant.vrs(coupling), fd.vrs(coupling)
        if order == "fmusim":
            # fmusim runs one FMU, its inputs from a file: here the plant, then the FD with the
            # plant's outputs as that file (an output cannot be read before initialization).
            for m, params in ((plant, plant_params), (fd, fd_params)):
                m.slave.instantiate(callbacks=m._callbacks)
                m.set_many(params)
                if m is fd:
                    f.setReal(inp, p.getReal(out))
                m.slave.setupExperiment(startTime=0.0)
                m.slave.enterInitializationMode()
                if m is plant:
                    p.exitInitializationMode()
            f.exitInitializationMode()
        else:
            for m in (plant, fd):
                m.slave.instantiate(callbacks=m._callbacks)
                m.slave.setupExperiment(startTime=0.0, stopTime=t_end)
                m.slave.enterInitializationMode()
            plant.set_many(plant_params)
            fd.set_many(fd_params)
            if order == "omsimulator":
                f.setReal(inp, p.getReal(out))
            elif order == "zero_inputs":
                f.setReal(inp, [0.0] * len(inp))
            for m in (plant, fd):
                m.slave.exitInitializationMode()
        n = int(round(t_end / h))
        t = np.arange(n + 1) * h
        reals = np.empty((n + 1, len(fd_reals)))
        codes = np.empty(n + 1, dtype=int)
        flags = np.empty((n + 1, len(fd_flags)), dtype=bool)
        vr_r, vr_f, vr_c = fd.vrs(fd_reals), fd.vrs(fd_flags), fd.vrs(["fault"])
        connectors = [0.0] * len(out)  # the SSP runner's connector values
        for k in range(n + 1):
            if order == "ssp":
                f.setReal(inp, connectors)
            else:
                f.setReal(inp, p.getReal(out))
            reals[k], flags[k], codes[k] = f.getReal(vr_r), f.getBoolean(vr_f), f.getInteger(vr_c)[0]
            if k == n:
                break
            p.doStep(currentCommunicationPoint=t[k], communicationStepSize=h)
            f.doStep(currentCommunicationPoint=t[k], communicationStepSize=h)
            connectors = p.getReal(out)
        return Verdict.of(t, codes, reals[:, nj], reals[:, :nj], flags)
    finally:
        plant.close()
        fd.close()

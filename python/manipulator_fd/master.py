"""The co-simulation master: ManipulatorPlant.fmu drives ManipulatorFD.fmu at 1 ms (or a robot's
pair from `cargo build-fmu --robot`: the number of joints N is read from the FD).

Each communication step at time t: the plant's outputs `tau`, `q_meas` at t are passed to the
FD's inputs, both FMUs' outputs at t are recorded, then both step to t + h (a Jacobi scheme with
no extra delay: the plant's outputs at t are computed at the end of its previous step).
`replay` drives the FD alone with recorded `tau`, `q_meas` in the same order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .fmu import Fmu, vector



def coupling(n: int = 3) -> list[str]:
    """The FD's inputs, which are the plant's outputs of the same names, for n joints."""
    return vector("tau", n) + vector("q_meas", n)


def plant_record(n: int = 3) -> list[str]:
    """The plant's signals a run records."""
    return (vector("tau", n) + vector("q_meas", n) + vector("q", n) + vector("qd", n)
            + vector("dtau_applied", n) + vector("dq_applied", n))


def fd_real_record(n: int = 3) -> list[str]:
    """The FD's Real outputs a run records."""
    return (vector("dtau_hat", n) + [f"rho[{i},{j}]" for i in range(1, n + 1) for j in range(1, n + 1)]
            + vector("q_hat", n) + vector("qd_hat", n) + ["t_fault"] + vector("T_tau_eff", n) + vector("T_q_eff", n)
            + vector("kink_slope", n))


def fd_bool_record(n: int = 3) -> list[str]:
    """The FD's Boolean outputs a run records."""
    return vector("r_tau", n) + vector("r_q", n)


def joints(fmu_path: str) -> int:
    """The number of joints N of an FD or plant FMU: its number of `tau[k]` variables."""
    from fmpy import read_model_description
    names = {v.name for v in read_model_description(fmu_path).modelVariables}
    n = 0
    while f"tau[{n + 1}]" in names:
        n += 1
    return n


# The 3-link arm's (ManipulatorFD.fmu, ManipulatorPlant.fmu).
COUPLING = coupling()
PLANT_RECORD = plant_record()
FD_REAL_RECORD = fd_real_record()
FD_BOOL_RECORD = fd_bool_record()
FD_INT_RECORD = ["fault"]


@dataclass
class Run:
    """Recorded signals of one coupled run: ``run["dtau_hat[1]"]`` is an array over ``run.t``."""

    t: np.ndarray
    signals: dict[str, np.ndarray]
    plant_log: list = field(default_factory=list)
    fd_log: list = field(default_factory=list)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def joints(self) -> int:
        """N, the number of joints of the recorded FD."""
        n = 0
        while f"dtau_hat[{n + 1}]" in self.signals:
            n += 1
        return n

    def stack(self, name: str, n: int | None = None) -> np.ndarray:
        """``run.stack("dtau_hat")`` is an array of shape (len(t), N)."""
        return np.column_stack([self.signals[v] for v in vector(name, n or self.joints or 3)])


def simulate(plant_path: str, fd_path: str, t_end: float, plant_params: dict | None = None,
             fd_params: dict | None = None, h: float = 1e-3, fd_logging: bool = False,
             inputs=None) -> Run:
    """Run plant + FD from 0 to `t_end` with communication step `h`.

    `inputs(t, plant, fd)` may set extra inputs each step (e.g. a NaN torque, a fault input)."""
    n = int(round(t_end / h))
    nj = joints(fd_path)
    records = (plant_record(nj), fd_real_record(nj), fd_bool_record(nj), FD_INT_RECORD)
    plant = Fmu(plant_path, name="plant").start(plant_params or {}, stop_time=t_end)
    fd = Fmu(fd_path, name="fd", logging=fd_logging)
    try:
        p, f = plant.slave, fd.slave
        vr_out = plant.vrs(coupling(nj))
        vr_in = fd.vrs(coupling(nj))
        vr_pr, vr_fr, vr_fb, vr_fi = (fd.vrs(r) if i else plant.vrs(r) for i, r in enumerate(records))
        # The FD initializes its observers from the measurement at t = 0: set its inputs in
        # initialization mode.
        f.instantiate(callbacks=fd._callbacks, loggingOn=fd_logging)
        f.setupExperiment(startTime=0.0, stopTime=t_end)
        f.enterInitializationMode()
        if fd_params:
            fd.set_many(fd_params)
        f.setReal(vr_in, p.getReal(vr_out))
        f.exitInitializationMode()
        t = np.arange(n + 1) * h
        rec_p = np.empty((n + 1, len(vr_pr)))
        rec_r = np.empty((n + 1, len(vr_fr)))
        rec_b = np.empty((n + 1, len(vr_fb)), dtype=bool)
        rec_i = np.empty((n + 1, len(vr_fi)), dtype=int)
        for k in range(n + 1):
            tk = k * h
            if inputs is not None:
                inputs(tk, plant, fd)
            f.setReal(vr_in, p.getReal(vr_out))
            rec_p[k] = p.getReal(vr_pr)
            rec_r[k] = f.getReal(vr_fr)
            rec_b[k] = f.getBoolean(vr_fb)
            rec_i[k] = f.getInteger(vr_fi)
            if k == n:
                break
            p.doStep(currentCommunicationPoint=tk, communicationStepSize=h)
            f.doStep(currentCommunicationPoint=tk, communicationStepSize=h)
        signals = {}
        for names, rec in zip(records, (rec_p, rec_r, rec_b, rec_i)):
            for j, name in enumerate(names):
                signals[name] = rec[:, j]
        return Run(t=t, signals=signals, plant_log=list(plant.log), fd_log=list(fd.log))
    finally:
        plant.close()
        fd.close()


def replay(fd_path: str, tau: np.ndarray, q_meas: np.ndarray, fd_params: dict | None = None, h: float = 1e-3,
           booleans: list[str] = ()) -> Run:
    """The FD driven by a recorded log: sample k of `tau`, `q_meas` (arrays of shape (n, 3), at
    t = k h) is its input over [k h, (k + 1) h), as in `simulate` (the first one also in
    initialization mode). Records the FD's outputs (no plant signals), and the Boolean outputs
    `booleans` besides r_tau and r_q (e.g. q_kink[1])."""
    tau = np.asarray(tau, dtype=float)
    q_meas = np.asarray(q_meas, dtype=float)
    n = len(tau) - 1
    nj = joints(fd_path)
    records = (fd_real_record(nj), fd_bool_record(nj) + list(booleans), FD_INT_RECORD)
    inputs = np.hstack([tau, q_meas])
    fd = Fmu(fd_path, name="fd")
    try:
        f = fd.slave
        vr_in = fd.vrs(coupling(nj))
        vr_fr, vr_fb, vr_fi = (fd.vrs(r) for r in records)
        f.instantiate(callbacks=fd._callbacks, loggingOn=False)
        f.setupExperiment(startTime=0.0, stopTime=n * h)
        f.enterInitializationMode()
        if fd_params:
            fd.set_many(fd_params)
        f.setReal(vr_in, list(inputs[0]))
        f.exitInitializationMode()
        rec_r = np.empty((n + 1, len(vr_fr)))
        rec_b = np.empty((n + 1, len(vr_fb)), dtype=bool)
        rec_i = np.empty((n + 1, len(vr_fi)), dtype=int)
        for k in range(n + 1):
            f.setReal(vr_in, list(inputs[k]))
            rec_r[k] = f.getReal(vr_fr)
            rec_b[k] = f.getBoolean(vr_fb)
            rec_i[k] = f.getInteger(vr_fi)
            if k == n:
                break
            f.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        signals = {}
        for names, rec in zip(records, (rec_r, rec_b, rec_i)):
            for j, name in enumerate(names):
                signals[name] = rec[:, j]
        return Run(t=np.arange(n + 1) * h, signals=signals, fd_log=list(fd.log))
    finally:
        fd.close()

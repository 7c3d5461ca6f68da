"""The coupled MuJoCo + FD run of `manipulator_fd.mujoco_plant.simulate`, recording more of the
FD's outputs (qd_hat, kink_slope, T_tau_eff, rho, q_jump, q_kink) for the stiction study, with a
disk cache (STUDY_CACHE, default /tmp/stiction_cache) keyed by the run's set-up.

The loop is `simulate`'s, sample for sample: the arm, the controller, the sensor and the fault
injection are mujoco_plant's own objects.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

import mujoco
import numpy as np

from manipulator_fd import mujoco_plant as mp
from manipulator_fd.fmu import Fmu, vector

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
FD_FMU = REPO / "dist" / "ManipulatorFD_ur5.fmu"
CACHE = Path(os.environ.get("STUDY_CACHE", "/tmp/stiction_cache"))

_ARM = {}


def arm(friction_scale: float = 1.0) -> mp.Arm:
    if friction_scale not in _ARM:
        _ARM[friction_scale] = mp.load_robot("ur5", friction_scale=friction_scale)
    return _ARM[friction_scale]


def run(fd_params: dict, t_end: float, noise_seed: int = 1, fault: mp.Fault | None = None,
        friction_scale: float = 1.0, noise_std: float = mp.NOISE_STD, verbose: bool = True) -> dict:
    """One coupled run (cached): arrays t, q, qd, q_meas, tau, the dry-friction torque MuJoCo
    applied over the last step before the sample (qfrc_constraint: the arm has no other
    constraint), and the FD's outputs."""
    key = json.dumps({"fd": fd_params, "t_end": t_end, "seed": noise_seed, "fs": friction_scale,
                      **({} if noise_std == mp.NOISE_STD else {"noise": noise_std}),
                      "fault": None if fault is None else [fault.kind, fault.joint, fault.value, fault.time,
                                                           fault.ramp],
                      "fmu": os.path.getmtime(FD_FMU)}, sort_keys=True)
    path = CACHE / (hashlib.sha1(key.encode()).hexdigest()[:16] + ".npz")
    if path.exists():
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    t0 = time.perf_counter()
    a = arm(friction_scale)
    n, steps = a.n, int(round(t_end / mp.TS))
    ref = mp.sine_reference(a)
    sensor = mp.Sensor(n, noise_std, seed=noise_seed)
    ctrl = mp.ComputedTorque(a)
    m, d = a.model, mujoco.MjData(a.model)
    q0, qd0, _ = ref(0.0)
    d.qpos[:], d.qvel[:] = q0, qd0
    mujoco.mj_forward(m, d)
    real = (vector("dtau_hat", n) + vector("qd_hat", n) + vector("kink_slope", n) + vector("T_tau_eff", n)
            + [f"rho[{i},{j}]" for i in range(1, n + 1) for j in range(1, n + 1)] + ["t_fault"])
    boolean = vector("r_tau", n) + vector("r_q", n) + vector("q_jump", n) + vector("q_kink", n)
    fd = Fmu(str(FD_FMU), name="fd")
    vr_in, vr_real, vr_bool, vr_int = (fd.vrs(vector("tau", n) + vector("q_meas", n)), fd.vrs(real),
                                       fd.vrs(boolean), fd.vrs(["fault"]))
    rows = steps + 1
    rec = {k: np.zeros((rows, n)) for k in ("q", "qd", "q_meas", "tau", "friction")}
    rr, rb, ri = np.zeros((rows, len(real))), np.zeros((rows, len(boolean)), bool), np.zeros(rows, int)
    f = fd.slave
    try:
        for k in range(rows):
            tk = k * mp.TS
            q_ref, qd_ref, qdd_ref = ref(tk)
            dq, dtau = np.zeros(n), np.zeros(n)
            if fault is not None:
                (dtau if fault.kind == "actuator" else dq)[fault.joint - 1] = fault.at(tk)
            q_meas = sensor(d.qpos) + dq
            tau = ctrl(q_meas, q_ref, qd_ref, qdd_ref)
            for name, v in (("q", d.qpos), ("qd", d.qvel), ("q_meas", q_meas), ("tau", tau),
                            ("friction", d.qfrc_constraint)):
                rec[name][k] = v
            u = list(tau) + list(q_meas)
            if k == 0:
                f.instantiate(callbacks=fd._callbacks, loggingOn=False)
                f.setupExperiment(startTime=0.0, stopTime=steps * mp.TS)
                f.enterInitializationMode()
                fd.set_many(fd_params)
                f.setReal(vr_in, u)
                f.exitInitializationMode()
            f.setReal(vr_in, u)
            rr[k], rb[k], ri[k] = f.getReal(vr_real), f.getBoolean(vr_bool), f.getInteger(vr_int)[0]
            if k == steps:
                break
            d.qfrc_applied[:] = tau + dtau
            for _ in range(mp.SUBSTEPS):
                mujoco.mj_step(m, d)
            f.doStep(currentCommunicationPoint=tk, communicationStepSize=mp.TS)
    finally:
        fd.close()
    out = dict(rec, t=np.arange(rows) * mp.TS, fault=ri,
               dtau_hat=rr[:, :n], qd_hat=rr[:, n:2 * n], kink_slope=rr[:, 2 * n:3 * n], T_tau_eff=rr[:, 3 * n:4 * n],
               rho=rr[:, 4 * n:4 * n + n * n].reshape(rows, n, n), t_fault=rr[:, -1],
               r_tau=rb[:, :n], r_q=rb[:, n:2 * n], q_jump=rb[:, 2 * n:3 * n], q_kink=rb[:, 3 * n:])
    CACHE.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **out)
    if verbose:
        print(f"    run {t_end:g} s seed {noise_seed} law {fd_params.get('law')} "
              f"{'' if fault is None else fault.describe()}: {time.perf_counter() - t0:.1f} s", flush=True)
    return out

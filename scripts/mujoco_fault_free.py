"""Fault-free runs of the UR5 and the Panda in MuJoCo (manipulator_fd.mujoco_plant) coupled with
their FD FMUs as built, and the same FD on the project's own plant FMU for comparison
(docs/mujoco.md, "The FD as built, fault-free"; measured: reports/mujoco-fault-free-49fad58.md).

Per robot and law, 10 s on the side file's sines, default sensor (2e-5 rad, 20 bits):
- `mujoco, friction off`: frictionloss 0, the FD's default start values (its model keeps the
  side file's Fc: a model error of Fc on every joint);
- `mujoco, friction off, FD Fc = 0`: the same with the FD's Fc set to 0 (plant and model agree);
- `mujoco, frictionloss = fc`: MuJoCo's dry friction at the side file's fc, FD defaults;
- `project plant`: ManipulatorPlant_<robot>.fmu (its defaults: tanh friction, 5e-6 rad noise).

Printed per run: the code latched at the end, when the first code appeared, the first residual
flag after t_settle (which), the first jump/kink flag of q̄ (MuJoCo runs), max |Δτ̂_j| after 1 s per
joint, the largest tracking error after the start ramp (MuJoCo runs) and the wall time.

    PYTHONPATH=python .venv/bin/python scripts/mujoco_fault_free.py [--dist dist] [--t-end 10]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from manipulator_fd import master
from manipulator_fd import mujoco_plant as mp
from manipulator_fd.scenarios import LAWS


def first_flags(t, r_tau, r_q, t_settle):
    """'r_tau[j] at t' of the first residual raised after t_settle, or '-'."""
    flags = np.hstack([r_tau, r_q]) & (t > t_settle)[:, None]
    if not flags.any():
        return "-"
    k = int(np.argmax(flags.any(1)))
    n = r_tau.shape[1]
    which = [f"r_tau[{j + 1}]" if j < n else f"r_q[{j - n + 1}]" for j in np.nonzero(flags[k])[0]]
    return f"{' '.join(which)} at {t[k]:.3f}"


def row(what, law, code, first_code, flag, kink, dtau_max, track, wall):
    fmt = lambda x: "-" if x is None else f"{x:.3f}"  # noqa: E731
    return (f"| {what} | {law} | {code} | {fmt(first_code)} | {flag} | {fmt(kink)} | "
            f"{' '.join(f'{x:.2f}' for x in dtau_max)} | {'-' if track is None else f'{track:.1e}'} | {wall:.1f} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--t-end", type=float, default=10.0)
    args = ap.parse_args(argv)
    print("| run | law | code | first code [s] | first residual [s] | first jump/kink [s] | "
          "max abs dtau_hat after 1 s [N.m] | max abs(q - q_r) [rad] | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for robot in ("ur5", "panda"):
        fd = Path(args.dist) / f"ManipulatorFD_{robot}.fmu"
        plant = Path(args.dist) / f"ManipulatorPlant_{robot}.fmu"
        for law, code in LAWS.items():
            for what, scale, fc_zero in (("friction off", 0.0, False), ("friction off, FD Fc = 0", 0.0, True),
                                         ("frictionloss = fc", 1.0, False)):
                arm = mp.load_robot(robot, friction_scale=scale)
                params = {"law": code}
                if fc_zero:
                    params.update({f"Fc[{j}]": 0.0 for j in range(1, arm.n + 1)})
                r = mp.simulate(arm, args.t_end, fd_fmu=fd, fd_params=params)
                v = mp.verdict(r)
                print(row(f"{robot} mujoco, {what}", law, v.code, v.first_code,
                          first_flags(r.t, r.fd["r_tau"], r.fd["r_q"], r.t_settle), v.first_jump_or_kink,
                          v.dtau_hat_max, r.tracking_error.max(), r.wall_time), flush=True)
            t0 = time.perf_counter()
            run = master.simulate(str(plant), str(fd), args.t_end, fd_params={"law": code})
            wall = time.perf_counter() - t0
            n = run.joints
            after = run.t > mp.T_SETTLE
            fault = run["fault"]
            r_tau = np.column_stack([run[f"r_tau[{j}]"] for j in range(1, n + 1)]).astype(bool)
            r_q = np.column_stack([run[f"r_q[{j}]"] for j in range(1, n + 1)]).astype(bool)
            # master.simulate records neither q_ref nor the jump/kink flags: '-' there.
            print(row(f"{robot} project plant", law, int(fault[-1]),
                      float(run.t[np.argmax(fault != 0)]) if (fault != 0).any() else None,
                      first_flags(run.t, r_tau, r_q, mp.T_SETTLE), None,
                      np.abs(run.stack("dtau_hat")[after]).max(0), None,
                      wall), flush=True)


if __name__ == "__main__":
    main()

"""``manipulator-fd calibrate``: the 3-link FD's thresholds from fault-free runs of its plant, the
maxima and thresholds printed, optionally written as JSON (``manipulator_fd.calibrate.thresholds``)."""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from .. import calibrate


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd calibrate", description=calibrate.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--margin", type=float, default=calibrate.MARGIN)
    ap.add_argument("--write", metavar="FILE", help="also write the thresholds and maxima as JSON")
    ap.add_argument("--actuator-observer", type=int, choices=(1, 2), default=1,
                    help="1 the paper's UIO (default), 2 the generalized-momentum observer: T_tau of that observer")
    return ap


def run(args) -> int:
    plant = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd = os.path.join(args.dist, "ManipulatorFD.fmu")
    if args.actuator_observer != 1:
        print(f"actuator observer {args.actuator_observer} (generalized momentum): T_tau of its Δτ̂; T_q of the GOS")
    out = calibrate.thresholds(plant, fd, args.margin, verbose=True, actuator_observer=args.actuator_observer)
    results = {law: (np.array(v["max_dtau_hat"]), np.array(v["max_rho"])) for law, v in out["per_law"].items()}
    print()
    fmt = lambda v, p: np.array2string(v, precision=p, floatmode="fixed")  # noqa: E731
    for law, (tau, rho) in results.items():
        print(f"{law:<15} fault-free max |dtau_hat| = {fmt(tau, 2)} N.m   max |rho| = {fmt(rho, 3)} rad/s2")
        print(f"{'':<15} x {args.margin}: T_tau = {fmt(args.margin * tau, 2)} N.m   T_q = {fmt(args.margin * rho, 3)} rad/s2")
    tau = np.maximum(*[r[0] for r in results.values()])
    rho = np.maximum(*[r[1] for r in results.values()])
    print(f"{'both laws':<15} T_tau = {fmt(args.margin * tau, 2)} N.m   T_q = {fmt(args.margin * rho, 3)} rad/s2")
    if args.write:
        with open(args.write, "w") as f:
            json.dump(out, f, indent=2)
        print(f"written to {args.write}")
    return 0

"""Threshold mode 1 (fixed T_tau) against mode 2 (thresholds that follow the configuration) after
commissioning, on held-out drawn plants (issue 13, deliverable 4; never part of ./test).

    PYTHONPATH=python .venv/bin/python scripts/threshold_mode_eval.py [--calibrate 1 2 3 4 5]
           [--held-out 6 7 8 9 10] [--dist dist] [--fault-free 30]

Per draw (identify.drawn_plant(seed), +-20 %): 60 s of trajectory = 2, commissioned with either
mode (both laws, one set). Fault-free runs of the default trajectory (--fault-free s, both laws)
give per mode the ratio max |dtau_hat| / threshold after t_settle. Equal false alarms: each mode's
thresholds are scaled by k = max(1, the largest ratio over the calibration draws), so that neither
raises r_tau on them; the held-out draws then give the false alarms of that k and, with actuator
steps of FRACTIONS x the paper's sizes (50, 20, 10 N.m), either sign, at 4 s, the smallest size
from which every larger step of the ladder is latched as its actuator (the `fault` code at the
end of a 6.5 s run), per joint, law and mode.

Mode 2 is what `commission` writes, its fit already × commission.CONFIGURATION_HEADROOM; the
figures of docs/calibration.md were taken at commit 03efd39, before that factor, with the scale
from the calibration draws (x 1.015) and with --scale 1 1.25.
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

from manipulator_fd import commission as com
from manipulator_fd import identify as idf
from manipulator_fd.master import simulate

T_SETTLE = 1.0
PAPER = (50.0, 20.0, 10.0)
FRACTIONS = (0.02, 0.04, 0.06, 0.08, 0.12, 0.2)
T_FAULT, T_END = 4.0, 6.5
SCALED = [f"{n}[{i}]" for n in ("T_tau",) + com.LOAD_COEFFICIENTS for i in (1, 2, 3)]


def scaled(out: dict, k: float) -> dict:
    return {n: (v * k if n in SCALED else v) for n, v in out.items()}


def ratio(run) -> np.ndarray:
    after = run.t > T_SETTLE
    return np.max(np.abs(run.stack("dtau_hat")[after]) / run.stack("T_tau_eff")[after], axis=0)


def flags(run) -> bool:
    after = run.t > T_SETTLE
    f = np.column_stack([run[f"r_tau[{i}]"] for i in (1, 2, 3)] + [run[f"r_q[{i}]"] for i in (1, 2, 3)])
    return bool(f[after].any() or run["fault"][after].any())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calibrate", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--held-out", type=int, nargs="+", default=[6, 7, 8, 9, 10])
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--fault-free", type=float, default=30.0)
    ap.add_argument("--scale", type=float, nargs=2, metavar=("K1", "K2"),
                    help="the scales of modes 1 and 2 instead of the calibration draws' (then only the held-out draws run)")
    args = ap.parse_args(argv)
    plant_fmu = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd_fmu = os.path.join(args.dist, "ManipulatorFD.fmu")
    sets = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in (args.held_out if args.scale else args.calibrate + args.held_out):
            plant = idf.drawn_plant(seed)
            log = idf.read_log(idf.record_excitation(plant_fmu, os.path.join(tmp, f"d{seed}.csv"), plant))
            sets[seed] = {m: com.commission(log, fd_fmu, mode=m)[0] for m in (1, 2)}
    ratios = {m: {} for m in (1, 2)}
    for seed, outs in (() if args.scale else sets.items()):
        for m, out in outs.items():
            r = np.zeros(3)
            for law in (1, 2):
                run = simulate(plant_fmu, fd_fmu, args.fault_free, plant_params=idf.drawn_plant(seed),
                               fd_params={**out, "law": law})
                r = np.maximum(r, ratio(run))
            ratios[m][seed] = r
            t = [out[f"T_tau[{i}]"] for i in (1, 2, 3)]
            extra = "" if m == 1 else "  " + "  ".join(
                f"{c} {np.array2string(np.array([out[f'{c}[{i}]'] for i in (1, 2, 3)]), precision=3)}"
                for c in com.LOAD_COEFFICIENTS)
            print(f"draw {seed} mode {m}: T_tau {np.array2string(np.array(t), precision=2)}{extra}  "
                  f"fault-free max|dtau_hat|/T_tau_eff {np.array2string(r, precision=2)}", flush=True)
    if args.scale:
        k = dict(zip((1, 2), args.scale))
    else:
        k = {m: max(1.0, max(float(ratios[m][s].max()) for s in args.calibrate)) for m in (1, 2)}
    print(f"scale for 0 alarms on the calibration draws: mode 1 x{k[1]:.3f}, mode 2 x{k[2]:.3f}")
    smallest = {}
    modes = (2,) if args.scale else (1, 2)
    for seed in args.held_out:
        plant = idf.drawn_plant(seed)
        for m in modes:
            out = scaled(sets[seed][m], k[m])
            alarm = False
            teff = []
            for law in (1, 2):
                run = simulate(plant_fmu, fd_fmu, args.fault_free, plant_params=plant, fd_params={**out, "law": law})
                alarm |= flags(run)
                teff.append(np.median(run.stack("T_tau_eff")[run.t > T_SETTLE], axis=0))
                for j in (1, 2, 3):
                    ok = []
                    for frac in FRACTIONS:
                        good = True
                        for sign in (1, -1):
                            fault = {"fault_kind": 1, "fault_joint": j, "fault_value": sign * frac * PAPER[j - 1],
                                     "fault_time": T_FAULT}
                            fr = simulate(plant_fmu, fd_fmu, T_END, plant_params={**plant, **fault},
                                          fd_params={**out, "law": law})
                            good &= bool(fr["fault"][-1] == j)
                        ok.append(good)
                    # The smallest size from which every larger one of the ladder is isolated.
                    s = next((FRACTIONS[i] * PAPER[j - 1] for i in range(len(ok)) if all(ok[i:])), np.inf)
                    smallest[(seed, m, law, j)] = s
            print(f"held-out draw {seed} mode {m} (x{k[m]:.3f}): fault-free alarm {'YES' if alarm else 'no'}; "
                  f"median T_tau_eff law 1 {np.array2string(teff[0], precision=2)} law 2 "
                  f"{np.array2string(teff[1], precision=2)}; smallest isolated step [N.m] law 1 "
                  f"{[smallest[(seed, m, 1, j)] for j in (1, 2, 3)]} law 2 {[smallest[(seed, m, 2, j)] for j in (1, 2, 3)]}",
                  flush=True)
    for m in modes:
        for law in (1, 2):
            med = [np.median([smallest[(s, m, law, j)] for s in args.held_out]) for j in (1, 2, 3)]
            print(f"mode {m} law {law}: median smallest isolated actuator step over the held-out draws {med} N.m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Threshold mode 1 (fixed T_tau) against mode 2 (thresholds that follow the configuration) after
commissioning, at equal room against fault-free peaks, on held-out drawn plants (issue 13,
deliverable 4; never part of ./test).

    PYTHONPATH=python .venv/bin/python scripts/threshold_mode_eval.py [--calibrate 1 2 3 4 5]
           [--held-out 31 32 33 34 35] [--dist dist] [--fault-free 600] [--noise 2] [--workers 2]
           [--fixed-headroom H] [--modes 1 2] [--cache FILE.json]

Per draw (identify.drawn_plant(seed), +-20 %): 60 s of trajectory = 2, commissioned with
`commission` in either mode (both laws, one set, its defaults otherwise: mode 2 with
CONFIGURATION_HEADROOM, mode 1 margin x the log's maxima without FIXED_HEADROOM). One fault-free run per law of
--fault-free s on the default trajectory with noise x --noise, in mode 2: dtau_hat does not depend
on the threshold mode (only r_tau and the latch read the thresholds), so the same run gives mode
1's ratio max |dtau_hat_j| / T_tau_j and mode 2's max |dtau_hat_j| / T_tau_eff_j after t_settle.

Equal false alarms: per joint, mode 1's T_tau_j is scaled by k_j = R1_j / R2_j, R_m the largest
ratio of mode m over the calibration draws and both laws, so that both modes keep the same room
against the calibration draws' fault-free peaks (mode 2 as commissioned). The held-out draws then
give each mode's fault-free alarms (a ratio above 1, or an r_q or a code in the run) and, with
actuator steps of FRACTIONS x the paper's sizes (50, 20, 10 N.m), either sign, at 4 s, the
smallest size from which every larger step of the ladder is latched as its actuator (the `fault`
code at the end of a 6.5 s run), per joint, law and mode. With --fixed-headroom H, mode 1's
T_tau is H x on every joint instead (what `commission` does with FIXED_HEADROOM); --cache keeps
the commissionings and fault-free ratios for another run; --modes picks the ladders to run.

Figures: reports/threshold-mode-f43b779.md.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))

from manipulator_fd import commission as com  # noqa: E402
from manipulator_fd import identify as idf  # noqa: E402
from manipulator_fd.master import simulate  # noqa: E402

T_SETTLE = 1.0
NOISE_STD = 5e-6
PAPER = (50.0, 20.0, 10.0)
FRACTIONS = (0.01, 0.02, 0.03, 0.04, 0.06, 0.08, 0.12, 0.2)
T_FAULT, T_END = 4.0, 6.5


def commissioned(seed: int, dist: str) -> dict:
    """{mode: FD start values} of drawn plant `seed`."""
    plant_fmu, fd_fmu = (os.path.join(dist, f) for f in ("ManipulatorPlant.fmu", "ManipulatorFD.fmu"))
    with tempfile.TemporaryDirectory() as tmp:
        log = idf.read_log(idf.record_excitation(plant_fmu, os.path.join(tmp, "log.csv"), idf.drawn_plant(seed)))
        # Mode 1 without its FIXED_HEADROOM: the scale is what this script measures.
        return {m: com.commission(log, fd_fmu, mode=m, headroom=1.0 if m == 1 else None)[0] for m in (1, 2)}


def fault_free(seed: int, sets: dict, dist: str, duration: float, noise: float) -> dict:
    """{mode: ratio per joint (max over both laws)} and whether r_q or a code was raised."""
    plant_fmu, fd_fmu = (os.path.join(dist, f) for f in ("ManipulatorPlant.fmu", "ManipulatorFD.fmu"))
    nz = {f"noise_std[{i}]": noise * NOISE_STD for i in (1, 2, 3)}
    r = {1: np.zeros(3), 2: np.zeros(3)}
    other = False
    t1 = np.array([sets[1][f"T_tau[{i}]"] for i in (1, 2, 3)])
    for law in (1, 2):
        run = simulate(plant_fmu, fd_fmu, duration, plant_params={**idf.drawn_plant(seed), **nz},
                       fd_params={**sets[2], "law": law})
        after = run.t > T_SETTLE
        d = np.abs(run.stack("dtau_hat")[after])
        r[2] = np.maximum(r[2], np.max(d / run.stack("T_tau_eff")[after], axis=0))
        r[1] = np.maximum(r[1], d.max(axis=0) / t1)
        other |= bool(run.stack("r_q")[after].any() or ((run["fault"][after] != 0).any()
                      and not run.stack("r_tau")[after].any()))
    return {"ratio": r, "other": other}


def phase1(args) -> tuple:
    seed, dist, duration, noise = args
    sets = commissioned(seed, dist)
    return seed, sets, fault_free(seed, sets, dist, duration, noise)


def ladder(args) -> tuple:
    """The smallest isolated actuator step per (law, joint) of one draw and mode."""
    seed, mode, out, dist = args
    plant_fmu, fd_fmu = (os.path.join(dist, f) for f in ("ManipulatorPlant.fmu", "ManipulatorFD.fmu"))
    plant = idf.drawn_plant(seed)
    smallest = {}
    for law in (1, 2):
        for j in (1, 2, 3):
            ok = []
            for frac in FRACTIONS:
                good = True
                for sign in (1, -1):
                    fault = {"fault_kind": 1, "fault_joint": j, "fault_value": sign * frac * PAPER[j - 1],
                             "fault_time": T_FAULT}
                    run = simulate(plant_fmu, fd_fmu, T_END, plant_params={**plant, **fault},
                                   fd_params={**out, "law": law})
                    good &= bool(run["fault"][-1] == j)
                ok.append(good)
            # The smallest size from which every larger one of the ladder is isolated.
            smallest[(law, j)] = next((FRACTIONS[i] * PAPER[j - 1] for i in range(len(ok)) if all(ok[i:])), np.inf)
    return seed, mode, smallest


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calibrate", type=int, nargs="*", default=[1, 2, 3, 4, 5])
    ap.add_argument("--held-out", type=int, nargs="+", default=[31, 32, 33, 34, 35])
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--fault-free", type=float, default=600.0)
    ap.add_argument("--noise", type=float, default=2.0, help="noise std of the fault-free runs, x the plant's")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fixed-headroom", type=float, metavar="H",
                    help="scale mode 1's T_tau by H on every joint instead of the equal-room factors")
    ap.add_argument("--modes", type=int, nargs="+", default=[1, 2], help="the modes whose ladder runs")
    ap.add_argument("--cache", help="JSON file keeping the commissionings and fault-free ratios between runs")
    args = ap.parse_args(argv)
    seeds = args.calibrate + args.held_out
    sets, ff = {}, {}
    cache = {}
    if args.cache and os.path.exists(args.cache):
        with open(args.cache) as fh:
            cache = json.load(fh)
    todo = [s for s in seeds if str(s) not in cache]
    with ProcessPoolExecutor(args.workers) as pool:
        for seed, s, f in pool.map(phase1, [(s, args.dist, args.fault_free, args.noise) for s in todo]):
            cache[str(seed)] = {"sets": {str(m): v for m, v in s.items()},
                                "ratio": {str(m): v.tolist() for m, v in f["ratio"].items()}, "other": f["other"]}
            if args.cache:
                with open(args.cache, "w") as fh:
                    json.dump(cache, fh)
        for seed in seeds:
            c = cache[str(seed)]
            s = {int(m): v for m, v in c["sets"].items()}
            f = {"ratio": {int(m): np.array(v) for m, v in c["ratio"].items()}, "other": c["other"]}
            sets[seed], ff[seed] = s, f
            t1 = np.array([s[1][f"T_tau[{i}]"] for i in (1, 2, 3)])
            t2 = np.array([s[2][f"T_tau[{i}]"] for i in (1, 2, 3)])
            print(f"draw {seed}: mode 1 T_tau {np.round(t1, 3)}, mode 2 T_tau {np.round(t2, 3)} T_rev "
                  f"{np.round([s[2][f'T_rev[{i}]'] for i in (1, 2, 3)], 3)}; fault-free {args.fault_free:g} s "
                  f"noise x{args.noise:g}: ratio mode 1 {np.round(f['ratio'][1], 3)} mode 2 "
                  f"{np.round(f['ratio'][2], 3)}{'; r_q or a code raised' if f['other'] else ''}", flush=True)
        if args.fixed_headroom is None:
            room = {m: np.max([ff[s]["ratio"][m] for s in args.calibrate], axis=0) for m in (1, 2)}
            k1 = room[1] / room[2]
            print(f"calibration draws' largest ratio: mode 1 {np.round(room[1], 3)}, mode 2 {np.round(room[2], 3)}; "
                  f"mode 1's T_tau x {np.round(k1, 3)} for equal room")
        else:
            k1 = np.full(3, args.fixed_headroom)
        runs = []
        for seed in args.held_out:
            scaled = {**sets[seed][1], **{f"T_tau[{i}]": sets[seed][1][f"T_tau[{i}]"] * k1[i - 1] for i in (1, 2, 3)}}
            runs += [r for r in ((seed, 1, scaled, args.dist), (seed, 2, sets[seed][2], args.dist)) if r[1] in args.modes]
            alarm1 = bool((ff[seed]["ratio"][1] / k1 > 1).any() or ff[seed]["other"])
            alarm2 = bool((ff[seed]["ratio"][2] > 1).any() or ff[seed]["other"])
            print(f"held-out draw {seed}: fault-free alarm mode 1 (x k) {'YES' if alarm1 else 'no'} "
                  f"(ratio {np.round(ff[seed]['ratio'][1] / k1, 3)}), mode 2 {'YES' if alarm2 else 'no'} "
                  f"(ratio {np.round(ff[seed]['ratio'][2], 3)})", flush=True)
        smallest = {}
        for seed, mode, sm in pool.map(ladder, runs):
            smallest[(seed, mode)] = sm
            print(f"held-out draw {seed} mode {mode}: smallest isolated step [N.m] law 1 "
                  f"{[sm[(1, j)] for j in (1, 2, 3)]} law 2 {[sm[(2, j)] for j in (1, 2, 3)]}", flush=True)
    for m in args.modes:
        for law in (1, 2):
            med = [float(np.median([smallest[(s, m)][(law, j)] for s in args.held_out])) for j in (1, 2, 3)]
            worst = [float(np.max([smallest[(s, m)][(law, j)] for s in args.held_out])) for j in (1, 2, 3)]
            print(f"mode {m} law {law}: smallest isolated actuator step over the held-out draws, median {med}, "
                  f"largest {worst} N.m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Issue 13's targets, measured on commissioned drawn plants (never part of ./test).

    PYTHONPATH=python .venv/bin/python scripts/commissioned_targets.py [--draws 10] [--first 1]
           [--fault-free 600] [--no-faults] [--only TEXT] [--dist dist] [--fd FMU] [--laws 1,2]
           [--noise-margin 1] [--set NAME=VALUE ...] [--json OUT.json]

For each draw (identify.drawn_plant(seed): m, lc, I, Jm, Fv, Fc each off by an independent uniform
+-20 %): 60 s of trajectory = 2 with the plant's noise, commissioned (both laws, one threshold
set); then, on the default trajectory with the commissioned FD, both laws:

- fault-free, --fault-free seconds with the plant's noise and with noise x 2: any residual or code
  after t_settle is a false alarm; max |dtau_hat| against the nominal model's on the same plant;
- actuator steps of 0.2 x the paper's size (10, 4, 2 N.m) and sensor steps of 2 deg, both signs,
  every joint: the correct code latched within 300 ms of the onset;
- the paper's six faults: within 150 ms;
- simultaneous actuator steps of 0.8 x the paper's size on joints 1 and 3 with
  actuator_faults_only: code 7 within 300 ms;
- ramps over 1 s of the paper's size, every kind and joint: within 1.5 s;
- actuator steps: |mean dtau_hat_j - dtau_j| / |dtau_j| over the last second (the identified
  value) below 5 %, healthy joints' r_tau not raised there (|dtau_hat| below T_tau_eff); the mean of
  |dtau_hat_j - dtau_j| (which adds the law's chattering) is reported beside it.

Onsets are drawn per draw in [2.5, 5.5] s (numpy default_rng(1000 + seed)); every run lasts 3 s
past its onset. "latch" is the first time the `fault` output holds the injected fault's code
(after a wrong code, the time it was replaced); a run passes if the code at the end is the
injected one, nothing was raised before the onset and the latch is within the deadline.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import asdict, dataclass

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))

from manipulator_fd import commission as com  # noqa: E402
from manipulator_fd import identify as idf  # noqa: E402
from manipulator_fd.thresholds import residual_maxima  # noqa: E402
from manipulator_fd.master import simulate  # noqa: E402
from manipulator_fd.scenarios import PAPER  # noqa: E402

T_SETTLE = 1.0
NOISE_STD = 5e-6
SMALL_ACT = {1: 10.0, 2: 4.0, 3: 2.0}
SMALL_SENSOR_DEG = 2.0


@dataclass
class Case:
    name: str
    code: int
    onset: float
    deadline: float
    plant: dict
    #: (joint, N.m) steps added on the plant's dtau input from the onset (simultaneous faults)
    dtau_inputs: tuple = ()
    fd: dict | None = None
    #: actuator step (joint, value) whose identification error is checked
    identify: tuple | None = None


@dataclass
class Result:
    draw: int
    law: int
    case: str
    code: int
    fault: int
    false_alarm: bool
    first_flag: float | None
    latch: float | None
    deadline: float
    passed: bool
    dtau_error: float | None = None
    dtau_mae: float | None = None
    healthy_ok: bool | None = None


def fault_params(kind: int, joint: int, value: float, onset: float, **extra) -> dict:
    return {"fault_kind": kind, "fault_joint": joint, "fault_value": value, "fault_time": onset, **extra}


def cases(onset: float) -> list[Case]:
    out = []
    for j in (1, 2, 3):
        for s in (-1, 1):
            v = s * SMALL_ACT[j]
            out.append(Case(f"act{j} {v:+g} N.m", j, onset, 0.3, fault_params(1, j, v, onset), identify=(j, v)))
    for j in (1, 2, 3):
        for s in (-1, 1):
            d = s * SMALL_SENSOR_DEG
            out.append(Case(f"sen{j} {d:+g} deg", 3 + j, onset, 0.3, fault_params(2, j, math.radians(d), onset)))
    for sc in PAPER:
        kind = 1 if sc.kind == "actuator" else 2
        out.append(Case(f"paper {sc.name}", sc.code, onset, 0.15, fault_params(kind, sc.joint, sc.value, onset),
                        identify=(sc.joint, sc.value) if kind == 1 else None))
    out.append(Case("act1 -40 + act3 -8 N.m", 7, onset, 0.3, {}, dtau_inputs=((1, -40.0), (3, -8.0)),
                    fd={"actuator_faults_only": True}))
    for sc in PAPER:
        kind = 1 if sc.kind == "actuator" else 2
        out.append(Case(f"ramp 1 s {sc.name}", sc.code, onset, 1.5,
                        fault_params(kind, sc.joint, sc.value, onset, fault_profile=2, fault_ramp_time=1.0)))
    return out


def flags_after(run, t_from: float) -> np.ndarray:
    after = run.t > t_from
    flags = np.column_stack([run[f"r_tau[{i}]"] for i in (1, 2, 3)] + [run[f"r_q[{i}]"] for i in (1, 2, 3)])
    return flags[after].any(axis=1) | (run["fault"][after] != 0)


def run_case(plant_fmu, fd_fmu, plant, noise, fd_params, case: Case, law: int, draw: int) -> Result:
    t_end = case.onset + 3.0

    def inputs(t, p, f):
        if case.dtau_inputs and t >= case.onset:
            p.set_many({f"dtau[{j}]": v for j, v in case.dtau_inputs})

    run = simulate(plant_fmu, fd_fmu, t_end, plant_params={**plant, **noise, **case.plant},
                   fd_params={**fd_params, **(case.fd or {}), "law": law},
                   inputs=inputs if case.dtau_inputs else None)
    t, fault = run.t, run["fault"]
    before = (t > T_SETTLE) & (t < case.onset)
    flags = np.column_stack([run[f"r_tau[{i}]"] for i in (1, 2, 3)] + [run[f"r_q[{i}]"] for i in (1, 2, 3)])
    false_alarm = bool(flags[before].any() or (fault[before] != 0).any())
    raised = np.nonzero(flags.any(axis=1) & (t >= case.onset))[0]
    first_flag = float(t[raised[0]] - case.onset) if raised.size else None
    hit = np.nonzero((fault == case.code) & (t >= case.onset))[0]
    latch = float(t[hit[0]] - case.onset) if hit.size else None
    final = int(fault[-1])
    passed = final == case.code and not false_alarm and latch is not None and latch <= case.deadline + 1e-9
    res = Result(draw, law, case.name, case.code, final, false_alarm, first_flag, latch, case.deadline, passed)
    if case.identify:
        j, v = case.identify
        last = t > t_end - 1.0
        est = run[f"dtau_hat[{j}]"][last]
        res.dtau_error = float(abs(np.mean(est) - v) / abs(v))
        res.dtau_mae = float(np.mean(np.abs(est - v)) / abs(v))
        # r_tau is |dtau_hat| against T_tau_eff (T_tau, or with threshold mode 2 the bound).
        res.healthy_ok = not any(run[f"r_tau[{k}]"][last].any() for k in (1, 2, 3) if k != j)
        res.passed = res.passed and res.dtau_error < 0.05 and res.healthy_ok
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--draws", type=int, default=10)
    ap.add_argument("--first", type=int, default=1, help="seed of the first draw")
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--fd", help="the FD FMU (default: DIST/ManipulatorFD.fmu)")
    ap.add_argument("--fault-free", type=float, default=600.0, help="fault-free run length [s] (0: none)")
    ap.add_argument("--laws", default="1,2")
    ap.add_argument("--only", help="run only the faulty cases whose name contains this")
    ap.add_argument("--no-faults", action="store_true", help="only the fault-free runs")
    ap.add_argument("--nominal", action="store_true",
                    help="the 'before': diagnose with the FD's defaults (nominal model and thresholds), no commissioning")
    ap.add_argument("--noise-margin", type=float, default=com.NOISE_MARGIN,
                    help="commission's --noise-margin: thresholds that hold up to k x the log's sensor noise")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="an FD start value on top of the commissioned ones (repeatable)")
    ap.add_argument("--json", help="write every result row as JSON")
    args = ap.parse_args(argv)
    plant_fmu = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd_fmu = args.fd or os.path.join(args.dist, "ManipulatorFD.fmu")
    laws = [int(x) for x in args.laws.split(",")]
    noise = {f"noise_std[{i}]": NOISE_STD for i in (1, 2, 3)}
    noise2 = {f"noise_std[{i}]": 2 * NOISE_STD for i in (1, 2, 3)}
    rows, ff, started = [], [], time.time()
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.first, args.first + args.draws):
            plant = idf.drawn_plant(seed)
            path = idf.record_excitation(plant_fmu, os.path.join(tmp, f"draw{seed}.csv"), plant)
            out, result, _ = com.commission(idf.read_log(path), fd_fmu, noise_margin=args.noise_margin)
            truth = idf.base_parameters({**idf.nominal_model(), **plant})
            base_err = float(np.max(np.abs(result.base - truth) / np.abs(truth)))
            if args.nominal:
                out = {f"T_tau[{i}]": com.fd_start(fd_fmu, f"T_tau[{i}]") for i in (1, 2, 3)}
            for item in args.set:
                name, value = item.split("=", 1)
                out[name] = json.loads(value)
            onset = round(float(np.random.default_rng(1000 + seed).uniform(2.5, 5.5)), 3)
            t_tau = [round(out[f"T_tau[{i}]"], 2) for i in (1, 2, 3)]
            print(f"draw {seed}: base-parameter error max {100 * base_err:.3f} %, T_tau = {t_tau}, onset {onset} s",
                  flush=True)
            if args.fault_free > 0:
                for law in laws:
                    for label, nz in (("noise x1", noise), ("noise x2", noise2)):
                        run = simulate(plant_fmu, fd_fmu, args.fault_free, plant_params={**plant, **nz},
                                       fd_params={**out, "law": law})
                        alarm = bool(flags_after(run, T_SETTLE).any())
                        com_max = residual_maxima(run, T_SETTLE)[0]
                        nominal = simulate(plant_fmu, fd_fmu, min(args.fault_free, 60.0), plant_params={**plant, **nz},
                                           fd_params={"law": law})
                        nom_max = residual_maxima(nominal, T_SETTLE)[0]
                        ff.append({"draw": seed, "law": law, "noise": label, "alarm": alarm,
                                   "max_dtau_hat": com_max.tolist(), "nominal_max_dtau_hat": nom_max.tolist()})
                        print(f"  law {law} fault-free {args.fault_free:g} s {label}: alarm {'YES' if alarm else 'no'}, "
                              f"max|dtau_hat| {np.array2string(com_max, precision=2)} (nominal model "
                              f"{np.array2string(nom_max, precision=2)})", flush=True)
            for case in [] if args.no_faults else cases(onset):
                if args.only and args.only not in case.name:
                    continue
                for law in laws:
                    r = run_case(plant_fmu, fd_fmu, plant, noise, out, case, law, seed)
                    rows.append(r)
                    if not r.passed:
                        extra = "" if r.dtau_error is None else f" dtau err {100 * r.dtau_error:.1f} % healthy {r.healthy_ok}"
                        lat = "-" if r.latch is None else f"{1e3 * r.latch:.0f} ms"
                        ff_ = "-" if r.first_flag is None else f"{1e3 * r.first_flag:.0f} ms"
                        print(f"  FAIL law {law} {case.name}: code {r.fault} (want {r.code}), false alarm "
                              f"{r.false_alarm}, first flag {ff_}, latch {lat}{extra}", flush=True)
    print(f"\n{len(rows)} faulty runs, {time.time() - started:.0f} s")
    groups = {}
    for r in rows:
        key = (r.law, r.case.split(" ")[0] if not r.case.startswith(("paper", "ramp")) else " ".join(r.case.split(" ")[:2]))
        groups.setdefault(key, []).append(r)
    for (law, g), rs in sorted(groups.items()):
        lat = [r.latch for r in rs if r.latch is not None]
        p50 = f"{1e3 * np.median(lat):.0f}" if lat else "-"
        p90 = f"{1e3 * np.percentile(lat, 90):.0f}" if lat else "-"
        errs = [r.dtau_error for r in rs if r.dtau_error is not None]
        maes = [r.dtau_mae for r in rs if r.dtau_mae is not None]
        e = f" dtau err max {100 * max(errs):.1f} % (mean |err| max {100 * max(maes):.1f} %)" if errs else ""
        print(f"law {law} {g:<14} passed {sum(r.passed for r in rs):>3}/{len(rs):<3} latch p50 {p50} ms p90 {p90} ms{e}")
    if ff:
        print(f"fault-free: {sum(f['alarm'] for f in ff)} alarms in {len(ff)} runs of {args.fault_free:g} s")
        ratio = np.array([np.array(f["nominal_max_dtau_hat"]) / np.array(f["max_dtau_hat"]) for f in ff])
        print(f"nominal / commissioned max|dtau_hat|: min {np.array2string(ratio.min(0), precision=2)}, "
              f"median {np.array2string(np.median(ratio, 0), precision=2)}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"faulty": [asdict(r) for r in rows], "fault_free": ff}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

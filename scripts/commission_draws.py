"""Commissioning measured on drawn plants (issue 13's figures; never part of ./test).

    PYTHONPATH=python .venv/bin/python scripts/commission_draws.py [--draws 10] [--dist dist]
           [--fd FMU] [--fault-free 60] [--noise-scale 1]

For each draw (identify.drawn_plant(seed), seeds 1..N: m, lc, I, Jm, Fv, Fc each off by an
independent uniform +-20 %): 60 s of trajectory = 2 recorded with the plant's noise x
--noise-scale, identified and commissioned (both laws, one threshold set); then --fault-free
seconds of the default trajectory diagnosed with the FD's nominal model (its defaults) and with the
commissioned set. Prints per draw: the largest base-parameter error (and which), the thresholds,
max |dtau_hat| after t_settle (nominal vs commissioned, the larger of the two laws) and whether the
commissioned FD raised any residual or code; then the ratios nominal / commissioned.
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

from manipulator_fd import commission as com
from manipulator_fd import identify as idf
from manipulator_fd.thresholds import residual_maxima
from manipulator_fd.master import simulate

T_SETTLE = 1.0


def flags_raised(run) -> bool:
    after = run.t > T_SETTLE
    flags = np.column_stack([run[f"r_tau[{i}]"] for i in (1, 2, 3)] + [run[f"r_q[{i}]"] for i in (1, 2, 3)])
    return bool(flags[after].any() or run["fault"][after].any())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--draws", type=int, default=10)
    ap.add_argument("--dist", default="dist", help="folder of ManipulatorPlant.fmu (and of the FD unless --fd)")
    ap.add_argument("--fd", help="the FD FMU (default: DIST/ManipulatorFD.fmu)")
    ap.add_argument("--fault-free", type=float, default=60.0, help="length of the fault-free diagnosis runs [s]")
    ap.add_argument("--noise-scale", type=float, default=1.0, help="x the plant's noise, recording and diagnosis")
    args = ap.parse_args(argv)
    plant_fmu = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd_fmu = args.fd or os.path.join(args.dist, "ManipulatorFD.fmu")
    noise = {f"noise_std[{i}]": 5e-6 * args.noise_scale for i in (1, 2, 3)}
    ratios, worst_err, alarms = [], 0.0, 0
    print(f"{'draw':>4} {'max base err':>20} {'T_tau [N.m]':>22} {'T_q [rad/s2]':>22} "
          f"{'nominal max|dtau_hat|':>24} {'commissioned':>22} alarm")
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(1, args.draws + 1):
            plant = idf.drawn_plant(seed)
            path = idf.record_excitation(plant_fmu, os.path.join(tmp, f"draw{seed}.csv"), plant,
                                         noise_scale=args.noise_scale)
            # Fixed thresholds: the figures of reports/commission-draws-7623e09.md.
            out, result, _ = com.commission(idf.read_log(path), fd_fmu, mode=1, headroom=1.0)
            truth = idf.base_parameters({**idf.nominal_model(), **plant})
            err = np.abs(result.base - truth) / np.abs(truth)
            k = int(np.argmax(err))
            worst_err = max(worst_err, err[k])
            nominal, commissioned, alarm = np.zeros(3), np.zeros(3), False
            for law in (1, 2):
                run = simulate(plant_fmu, fd_fmu, args.fault_free, plant_params={**plant, **noise}, fd_params={"law": law})
                nominal = np.maximum(nominal, residual_maxima(run, T_SETTLE)[0])
                run = simulate(plant_fmu, fd_fmu, args.fault_free, plant_params={**plant, **noise},
                               fd_params={**out, "law": law})
                commissioned = np.maximum(commissioned, residual_maxima(run, T_SETTLE)[0])
                alarm |= flags_raised(run)
            alarms += alarm
            ratios.append(nominal / commissioned)
            t_tau = np.array([out[f"T_tau[{i}]"] for i in (1, 2, 3)])
            t_q = np.array([out[f"T_q[{i}]"] for i in (1, 2, 3)])
            fmt = lambda v, p: np.array2string(v, precision=p, floatmode="fixed")  # noqa: E731
            print(f"{seed:>4} {f'{100 * err[k]:.3f} % ({idf.BASE[k]})':>20} {fmt(t_tau, 2):>22} {fmt(t_q, 3):>22} "
                  f"{fmt(nominal, 2):>24} {fmt(commissioned, 2):>22} {'YES' if alarm else 'no'}", flush=True)
    r = np.array(ratios)
    print(f"\nlargest base-parameter error {100 * worst_err:.3f} %; draws with an alarm fault-free: {alarms} of {args.draws}")
    print(f"nominal / commissioned max |dtau_hat|: min {np.array2string(r.min(0), precision=2)}, "
          f"median {np.array2string(np.median(r, 0), precision=2)} per joint")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Δτ̂ of one actuator fault for the three diagnosers on one figure (issue 14; like Figs. 4-5).

    PYTHONPATH=python .venv/bin/python scripts/observers_figure.py [--seed 7] [--joint 1]
           [--size-rel 0.5] [--onset 4] [--t-end 7] [--t-settle 1.5] [--commission-laws own|both]
           [--dist dist] [--out out/observers]

One plant drawn with identify.drawn_plant(seed) (m, lc, I, Jm, Fv, Fc each ±20 %), 60 s of its
excitation trajectory recorded once (default noise); the FD commissioned on that log for each
diagnoser: the UIO with super-twisting, the UIO with the suboptimal law, the generalized-momentum
observer (GOS suboptimal); with ``--commission-laws own`` each with the thresholds of its own law
(``commission --law``), with ``both`` one set for both laws per observer (as campaigns do by
default). Then the same fault run (actuator `joint`, `size-rel` × the paper's fault, a step at
`onset`, noise seed 1, default trajectory, residuals from `t-settle`, past the reference's fade-in
as in campaigns/comparison.toml) through the master with each, and one figure: Δτ and
Δτ̂_j of the three on every joint, ± T_tau_eff of the faulty joint. Writes
OUT/observers_dtau_hat.png and prints the latched code, t_fault − onset and Δτ̂'s mean over the
last second per diagnoser.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))

from manipulator_fd import commission as com  # noqa: E402
from manipulator_fd import identify as idf  # noqa: E402
from manipulator_fd.campaign.report import COLOURS, diagnoser  # noqa: E402
from manipulator_fd.campaign.spec import PAPER_SIZE  # noqa: E402
from manipulator_fd.master import simulate  # noqa: E402
from manipulator_fd.scenarios import LAWS  # noqa: E402

#: (actuator_observer, law) of the three diagnosers compared.
DIAGNOSERS = ((1, "super_twisting"), (1, "suboptimal"), (2, "suboptimal"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=7, help="identify.drawn_plant seed (default 7, the tests' plant)")
    ap.add_argument("--joint", type=int, choices=(1, 2, 3), default=1)
    ap.add_argument("--size-rel", type=float, default=0.5, help="x the paper's fault of that joint (default 0.5)")
    ap.add_argument("--onset", type=float, default=4.0)
    ap.add_argument("--t-end", type=float, default=7.0)
    ap.add_argument("--t-settle", type=float, default=1.5, help="the FD's t_settle in the fault run (default 1.5 s)")
    ap.add_argument("--commission-laws", choices=("own", "both"), default="own")
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--out", default=os.path.join("out", "observers"))
    args = ap.parse_args(argv)
    plant_fmu = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd_fmu = os.path.join(args.dist, "ManipulatorFD.fmu")
    plant = idf.drawn_plant(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        log = idf.read_log(idf.record_excitation(plant_fmu, os.path.join(tmp, "log.csv"), plant))
    j, value = args.joint, args.size_rel * PAPER_SIZE[("actuator", args.joint)]
    fault = {"fault_kind": 1, "fault_joint": j, "fault_value": value, "fault_time": args.onset, "noise_seed": 1}
    runs, sets = {}, {}
    for observer, law in DIAGNOSERS:
        name = diagnoser(observer, law)
        own = LAWS[law] if args.commission_laws == "own" else None
        fd_params, _, _ = com.commission(log, fd_fmu, law=own, actuator_observer=observer)
        fd_params = {**fd_params, "law": LAWS[law], "t_settle": args.t_settle}
        sets[name] = fd_params
        runs[name] = simulate(plant_fmu, fd_fmu, args.t_end, plant_params={**plant, **fault}, fd_params=fd_params)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True, constrained_layout=True)
    any_run = next(iter(runs.values()))
    for ax, k in zip(axes, (1, 2, 3)):
        ax.plot(any_run.t, any_run[f"dtau_applied[{k}]"], "k--", lw=1.2, label=r"$\Delta\tau_%d$" % k)
        for name, run in runs.items():
            ax.plot(run.t, run[f"dtau_hat[{k}]"], color=COLOURS[name], lw=0.9, label=name)
            if k == j:
                ax.plot(run.t, run[f"T_tau_eff[{k}]"], color=COLOURS[name], lw=0.6, ls=":")
                ax.plot(run.t, -run[f"T_tau_eff[{k}]"], color=COLOURS[name], lw=0.6, ls=":")
        ax.set_ylabel(r"$\widehat{\Delta\tau}_%d$ [N m]" % k)
        ax.grid(alpha=0.3)
        ax.axvline(args.onset, color="grey", lw=0.8, ls=":")
    axes[0].legend(loc="upper left", fontsize=8, ncol=2)
    axes[-1].set_xlabel("t [s]")
    lo, hi = min(value, 0.0), max(value, 0.0)
    axes[j - 1].set_ylim(lo - 0.6 * abs(value), hi + 0.6 * abs(value))
    fig.suptitle(f"Actuator {j} step of {value:g} N·m at {args.onset:g} s, plant drawn ±20 % (seed {args.seed}), "
                 f"commissioned ({args.commission_laws} thresholds; dotted: ±T_tau_eff of joint {j})", fontsize=10)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "observers_dtau_hat.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    last = any_run.t > args.t_end - 1.0
    for name, run in runs.items():
        code = int(run["fault"][-1])
        delay = float(run["t_fault"][-1]) - args.onset if code else float("nan")
        mean = float(np.mean(run[f"dtau_hat[{j}]"][last]))
        before = (run.t > args.t_settle) & (run.t < args.onset)
        rms = float(np.sqrt(np.mean(run[f"dtau_hat[{j}]"][before] ** 2)))
        print(f"{name:<26} code {code}  t_fault - onset {1e3 * delay:6.0f} ms  mean dtau_hat_{j} over the last second "
              f"{mean:8.3f} N.m ({100 * abs(mean - value) / abs(value):.1f} % off)  RMS before the onset {rms:.3f} N.m  "
              f"T_tau[{j}] {sets[name][f'T_tau[{j}]']:.3f}")
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Two refinements of a chain FD beyond the paper, measured on the project's chain plant with the
tuning seeds of `scripts/heldout_targets.py` (default 13000; never its held-out set):

1. T_q's reversal allowance (`c_q_rev`): on the Panda, with the plant equal to the FD's
   commissioned model, the suboptimal law's largest |rho_7^(i)|, i != 7, over joint 7's sine of
   several amplitudes and frequencies against its acceleration at the reversal; then max over
   components of |rho|/T_q_eff over 25 s of the side file's sines, both laws, with T_q fixed
   (`commission --fixed-t-q`) and with the fitted allowance (`commission`'s default).
2. `st_coulomb_v_hat`: on the Z1 (example-robot-data, gripper fixed), the super-twisting Delta-tau-hat
   error over the last second of the twelve 5 %-of-effort actuator steps of the held-out script,
   with and without it (the same commissioning).

    PYTHONPATH=python .venv/bin/python scripts/friction_refinements.py [--seed 13000]
           [--work target/friction] [--report reports]

Writes REPORT/friction-refinements-<commit>.md; nothing there is edited by hand. Never part of
./test (about 10 min on two cores).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "python"))
sys.path.insert(0, str(REPO / "scripts"))

import heldout_targets as ht  # noqa: E402
from fmpy import read_model_description  # noqa: E402

from manipulator_fd import master  # noqa: E402
from manipulator_fd.arm import chain_error  # noqa: E402
from manipulator_fd.commission import commission_chain, read_fd_log  # noqa: E402

#: Joint 7's sine (amplitude [rad], frequency [Hz]) in the sweep; the side file's is (0.4, 0.5).
SWEEP = ((0.4, 0.5), (0.4, 0.25), (0.1, 0.5), (0.4, 1.0), (0.1, 1.0), (0.8, 0.25))
T_SWEEP, T_SINES = 8.0, 25.0


def arm_seed(seed: int, arm: str) -> int:
    """The chain plant's seed of `arm` as `heldout_targets` derives it."""
    return seed + 100 * ("ur5", "panda", "z1").index(arm) + 1000


def rho_over_t_q(run, n: int, t_from: float = 1.0) -> list[float]:
    """Per component k, max over samples after t_from and observers i != k of |rho_k^(i)| / T_q_eff,k."""
    s = run.t > t_from
    t_q = run.stack("T_q_eff")[s]
    return [float(np.max(np.max([np.abs(run[f"rho[{i},{k}]"][s]) for i in range(1, n + 1) if i != k], axis=0)
                         / t_q[:, k - 1])) for k in range(1, n + 1)]


def t_q_part(files: ht.ArmFiles, seed: int, work: Path, lines: list[str]) -> None:
    n = master.joints(files.fd)
    fitted = ht.commission(files, "chain", seed, work)
    log = read_fd_log(str(work / files.name / "chain" / "log.csv"), files.fd)
    fixed, _, _ = commission_chain(log, files.fd, q_reversal=False)
    thresholds = lambda p: {k: v for k, v in p.items() if k.startswith(("T_q[", "c_q_rev["))}  # noqa: E731
    plant_params = {v.name for v in read_model_description(files.plant).modelVariables if v.causality == "parameter"}
    drawn = {**chain_error(files.plant, ht.ERROR, seed), "noise_seed": seed + 10}
    model = {k: v for k, v in fitted.items() if k in plant_params}
    lines += ["## T_q's reversal allowance (the Panda)", "",
              f"Plant = the FD's commissioned model (seed {seed}), suboptimal law, joint 7 on q_offset + A sin(2π f t):",
              "", "| A [rad] | f [Hz] | \\|q̈_7\\| at the reversal [rad/s²] | max \\|ρ̃_7\\| [rad/s²] | ratio |",
              "|---|---|---|---|---|"]
    for amp, f in SWEEP:
        run = master.simulate(files.plant, files.fd, T_SWEEP, {**drawn, **model, "q_amp[7]": amp, "q_freq[7]": f},
                              {**fitted, "law": 2})
        s = run.t > 1.5
        r = np.max([np.abs(run[f"rho[{i},7]"][s]) for i in range(1, n)], axis=0).max()
        a = amp * (2 * np.pi * f) ** 2
        lines.append(f"| {amp:g} | {f:g} | {a:.2f} | {r:.3f} | {r / a:.3f} |")
    lines += ["", f"The drawn plant (±{100 * ht.ERROR:g} %, seed {seed}) on the side file's sines, {T_SINES:g} s, "
              "max over samples after 1 s of |ρ̃_k^(i)| / T_q_eff,k per component k:", "",
              "| law | T_q | " + " | ".join(f"k = {k}" for k in range(1, n + 1)) + " |",
              "|---|---|" + "---|" * n]
    for law in ht.LAWS:
        for name, params in (("fixed (`--fixed-t-q`)", {**fitted, **thresholds(fixed),
                                                      **{f"c_q_rev[{j}]": 0.0 for j in range(1, n + 1)}}),
                             ("with c_q_rev (default)", fitted)):
            run = master.simulate(files.plant, files.fd, T_SINES, drawn, {**params, "law": law})
            lines.append(f"| {ht.LAWS[law]} | {name} | " + " | ".join(f"{x:.2f}" for x in rho_over_t_q(run, n)) + " |")
    lines += ["", "T_q and c_q_rev as commissioned: " + ", ".join(
        f"T_q[{j}] {fitted[f'T_q[{j}]']:.3g} (fixed {fixed[f'T_q[{j}]']:.3g}), c_q_rev[{j}] {fitted[f'c_q_rev[{j}]']:.3g}"
        for j in range(1, n + 1)), ""]


def st_part(files: ht.ArmFiles, seed: int, work: Path, lines: list[str]) -> None:
    fitted = ht.commission(files, "chain", seed, work)
    jobs = [j for j in ht.jobs_of(files.name, "chain", files, seed, fitted, 0.0)
            if j.fault and j.fault[0] == "actuator" and j.law == 1]
    lines += ["## st_coulomb_v_hat (the Z1)", "",
              f"Super-twisting, the chain plant (±{100 * ht.ERROR:g} %, seed {seed}), the held-out script's actuator "
              "steps; error = |mean Δτ̂_j over the last second − Δτ| / |Δτ|:", "",
              "| step | onset [s] | without | with (commission's) |", "|---|---|---|---|"]
    worst = {False: 0.0, True: 0.0}
    for job in jobs:
        _, j, v, onset = job.fault
        plant = {**chain_error(files.plant, ht.ERROR, seed), "noise_seed": job.noise_seed,
                 "fault_kind": 1, "fault_joint": j, "fault_value": v, "fault_time": onset}
        errs = []
        for on in (False, True):
            run = master.simulate(files.plant, files.fd, job.t_end, plant, {**fitted, "law": 1, "st_coulomb_v_hat": on})
            last = run.t > run.t[-1] - 1.0
            e = abs(run[f"dtau_hat[{j}]"][last].mean() - v) / abs(v)
            worst[on] = max(worst[on], e)
            errs.append(f"{100 * e:.1f} %")
        lines.append(f"| actuator {j} {v:+.3g} N·m | {onset:.2f} | {errs[0]} | {errs[1]} |")
    lines += ["", f"Largest: {100 * worst[False]:.1f} % without, {100 * worst[True]:.1f} % with.", ""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=13000, help="base of the seeds (a tuning set of heldout_targets)")
    ap.add_argument("--work", default=str(REPO / "target" / "friction"))
    ap.add_argument("--report", default=str(REPO / "reports"))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    commit = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"], cwd=REPO, capture_output=True,
                            text=True, timeout=60).stdout.strip()
    work = Path(args.work)
    lines = [f"# Friction refinements of a chain FD, commit {commit}", "",
             "Written by `scripts/friction_refinements.py` (its docstring has the method); nothing here is edited "
             "by hand.", ""]
    t_q_part(ht.arm_files("panda", work), arm_seed(args.seed, "panda"), work, lines)
    st_part(ht.arm_files("z1", work), arm_seed(args.seed, "z1"), work, lines)
    lines.append(f"Wall time {(time.perf_counter() - t0) / 60:.0f} min.")
    text = "\n".join(lines) + "\n"
    print(text)
    out = Path(args.report)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"friction-refinements-{commit}.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

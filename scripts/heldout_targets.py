"""Issue 18's held-out targets: arms in MuJoCo with dry friction and model error, and on the
project's chain plant, each commissioned through the CLI from its own 60 s fault-free log, then
diagnosed on runs none of it was tuned on. Never part of ./test (about 40 min on two cores).

    PYTHONPATH=python .venv/bin/python scripts/heldout_targets.py [--arms ur5,panda,z1]
           [--plants mujoco,chain] [--fault-free 600] [--workers 2]
           [--work target/heldout] [--report reports] [--quick]

The arms: the UR5 and the Panda (robots/), and the Unitree Z1 of example-robot-data
(scripts/heldout/z1.toml; its gripper joint made fixed), which is in none of the project's tests:
Every arm's FMUs are built here into WORK/dist with `cargo build-fmu --robot`, from this checkout.

Per arm and plant (`mujoco`: manipulator_fd.mujoco_plant, frictionloss = the side file's F_c
(a constraint that sticks), every body's mass and inertia and every joint's armature, damping and
frictionloss ±10 % off the URDF (its own seed); `chain`: the arm's plant FMU with every body's
m, com, I and every joint's Jm, Fv, Fc ±10 % off):

1. a 60 s fault-free log (MuJoCo: `mujoco_plant record`, its excitation; chain: `commission
   --plant`, trajectory = 2), commissioned with `python -m manipulator_fd.commission LOG --fd
   FD.fmu --out fd.json` (both laws, one threshold set);
2. fault-free, --fault-free seconds on the side file's sines, both laws, the sensor's noise × 1
   and × 2: any residual or code after t_settle is an alarm;
3. every joint, both signs: actuator steps of 5 % of its effort limit and 2° sensor steps, both
   laws, onset uniform in 2.5-5.5 s, each run ending 3 s after it: right if the FD's `fault` code
   holds the injected code from at most 300 ms after the onset to the end and nothing was raised
   before the onset; Δτ̂ error = |mean Δτ̂_j over the last second − Δτ| / |Δτ|.

Seeds (plants, noise, onsets, the excitation) are this script's own, used for nothing else.
The report, `REPORT/heldout-<commit>.md` (and .json), is written by this script only.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "python"))

from manipulator_fd import master  # noqa: E402
from manipulator_fd import mujoco_plant as mp  # noqa: E402
from manipulator_fd.arm import chain_error, noise_scaled, start_values  # noqa: E402
from manipulator_fd.robots import ERD, fix_joints, write_urdf  # noqa: E402

PYTHON = sys.executable
#: The model error of every plant, and the commissioning log's length [s].
ERROR, LOG_SECONDS = 0.10, 60.0
#: Fault sizes: this share of each joint's effort limit; sensor steps [deg].
ACTUATOR_SHARE, SENSOR_DEG = 0.05, 2.0
#: Onsets uniform in this range [s]; runs end this long after the onset [s].
ONSETS, AFTER = (2.5, 5.5), 3.0
#: The right code within this long after the onset [s]; share of runs; Δτ̂ error.
DEADLINE, SHARE, DTAU_ERROR = 0.3, 0.98, 0.05
LAWS = {1: "super-twisting", 2: "suboptimal"}
#: Base of every seed of an arm (its index times 100 is added; 1000 for the chain plant). Used:
#: 7000 (tuning), 9000 (held out at f1ef6ce, then tuning), 11000 (stopped at c177507, tuning),
#: 13000 (held out at 87127fb), 15000 (held out at dcf9586, then tuning), 17000 (held out at
#: 4b1bcf0 and 98930b0). The default is the next set none of them touched.
SEED = 19000


@dataclass(frozen=True)
class ArmFiles:
    name: str
    urdf: str
    side: str
    fd: str
    plant: str


def arm_files(name: str, work: Path) -> ArmFiles:
    """The URDF, side file and FMUs of `name`, the FMUs built into WORK/dist from this checkout
    (cargo's own cache makes a rebuild of unchanged sources cheap), so the report's commit is the
    code that ran."""
    if name in ("ur5", "panda"):
        urdf = write_urdf(name, work / name)
        side = REPO / "robots" / f"{name}.toml"
    elif name == "z1":
        (work / "z1").mkdir(parents=True, exist_ok=True)
        urdf = fix_joints(ERD / "z1_description/urdf/z1.urdf", work / "z1" / "z1.urdf", "jointGripper")
        side = REPO / "scripts" / "heldout" / "z1.toml"
    else:
        raise SystemExit(f"heldout_targets: unknown arm {name!r}: ur5, panda or z1")
    out = work / "dist"
    subprocess.run(["cargo", "build-fmu", "--out", str(out), "--robot", str(urdf), "--robot-config", str(side)],
                   cwd=REPO, check=True, timeout=1800, stdout=subprocess.DEVNULL)
    stem = ET.parse(urdf).getroot().get("name")  # build-fmu names the FMUs by the URDF's robot
    return ArmFiles(name, str(urdf), str(side), str(out / f"ManipulatorFD_{stem}.fmu"),
                    str(out / f"ManipulatorPlant_{stem}.fmu"))


def run_cli(args: list[str], log_path: Path) -> None:
    """A CLI of the package, its output kept in `log_path`; a failure stops the script."""
    env = {**os.environ, "PYTHONPATH": str(REPO / "python")}
    with open(log_path, "w") as f:
        done = subprocess.run([PYTHON, "-m", *args], cwd=REPO, env=env, stdout=f, stderr=subprocess.STDOUT,
                              timeout=1800)
    if done.returncode != 0:
        raise SystemExit(f"heldout_targets: {' '.join(args[:2])} failed ({done.returncode}), see {log_path}")


def commission(files: ArmFiles, plant: str, seed: int, work: Path, reuse: bool = False) -> dict:
    """Record the arm's 60 s fault-free log and commission its FD through the CLI; the FD start
    values it wrote (with `reuse`, those of an earlier run of the same seed if there are)."""
    d = work / files.name / plant
    d.mkdir(parents=True, exist_ok=True)
    log, out = d / "log.csv", d / "fd.json"
    stamp = d / "seed"
    if reuse and out.exists() and stamp.exists() and stamp.read_text() == str(seed):
        return json.loads(out.read_text())
    stamp.unlink(missing_ok=True)
    if plant == "mujoco":
        run_cli(["manipulator_fd.mujoco_plant", "record", "--urdf", files.urdf, "--side", files.side,
                 "--error", str(100 * ERROR), "--error-seed", str(seed), "--noise-seed", str(seed + 1),
                 "--trajectory-seed", str(seed + 2), "--duration", str(LOG_SECONDS), "--out", str(log)],
                d / "record.txt")
        run_cli(["manipulator_fd.commission", str(log), "--fd", files.fd, "--out", str(out)], d / "commission.txt")
    else:
        params = d / "plant.json"
        params.write_text(json.dumps({**chain_error(files.plant, ERROR, seed), "noise_seed": seed + 1}))
        run_cli(["manipulator_fd.commission", str(log), "--fd", files.fd, "--out", str(out), "--plant", files.plant,
                 "--plant-params", str(params), "--duration", str(LOG_SECONDS)], d / "commission.txt")
    stamp.write_text(str(seed))
    return json.loads(out.read_text())


@dataclass
class Job:
    arm: str
    plant: str
    files: ArmFiles
    seed: int
    fd_params: dict
    law: int
    noise: float
    noise_seed: int
    t_end: float
    #: (kind, joint, value [N m or rad], onset [s]) or None.
    fault: tuple | None = None


@dataclass
class Outcome:
    arm: str
    plant: str
    law: int
    noise: float
    fault: tuple | None
    injected: int
    code: int
    #: First sample after t_settle with a residual raised or a code, before the onset [s].
    alarm_at: float | None
    alarm_what: str
    #: From when the code is the injected one through the end, after the onset [s].
    right_from: float | None
    dtau_last: float | None
    #: max over joints and samples of |Δτ̂_j| / T_τ_eff,j after t_settle, before the onset.
    dtau_ratio: float
    wall: float
    #: max over samples after t_settle, before the onset, of `mujoco_plant.rho_ratio`.
    rho_ratio: float = 0.0

    @property
    def right(self) -> bool:
        return (self.alarm_at is None and self.code == self.injected
                and (self.fault is None or (self.right_from is not None and self.right_from - self.fault[3] <= DEADLINE)))


def evaluate(job: Job, t, fault, flags, names, dtau_hat, t_settle, t_tau_eff, wall, rho_ratio) -> Outcome:
    n = dtau_hat.shape[1]
    onset = job.fault[3] if job.fault else math.inf
    injected = 0 if job.fault is None else (job.fault[1] if job.fault[0] == "actuator" else n + job.fault[1])
    before = (t > t_settle) & (t < onset)
    raised = (flags.any(1) | (fault != 0)) & before
    alarm_at, what = None, ""
    if raised.any():
        k = int(np.argmax(raised))
        alarm_at = float(t[k])
        what = " ".join(names[i] for i in np.nonzero(flags[k])[0]) or f"code {int(fault[k])}"
    right_from = None
    if job.fault is not None and fault[-1] == injected:
        wrong = np.nonzero(fault != injected)[0]
        right_from = float(t[wrong[-1] + 1]) if len(wrong) else float(t[0])
    dtau_last = None
    if job.fault is not None and job.fault[0] == "actuator":
        j, v = job.fault[1] - 1, job.fault[2]
        dtau_last = float(abs(dtau_hat[t > t[-1] - 1.0, j].mean() - v) / abs(v))
    ratio = float((np.abs(dtau_hat[before]) / t_tau_eff[before]).max()) if before.any() else 0.0
    q_ratio = float(rho_ratio[before].max()) if before.any() else 0.0
    return Outcome(job.arm, job.plant, job.law, job.noise, job.fault, injected, int(fault[-1]), alarm_at, what,
                   right_from, dtau_last, ratio, wall, q_ratio)


def run_job(job: Job) -> Outcome:
    """One run; a run that fails (an FMI call, MuJoCo diverging) is an outcome that missed, with the
    error as its alarm."""
    t0 = time.perf_counter()
    try:
        return _run_job(job, t0)
    except Exception as e:  # noqa: BLE001 - reported as the run's outcome, not lost with the pool
        return Outcome(job.arm, job.plant, job.law, job.noise, job.fault, -99, -99, math.nan,
                       f"{type(e).__name__}: {e}".replace("\n", " ")[:300], None, None, 0.0, time.perf_counter() - t0)


def _run_job(job: Job, t0: float) -> Outcome:
    fd_params = {**job.fd_params, "law": job.law}
    n = master.joints(job.files.fd)
    t_settle = float(fd_params.get("t_settle", start_values(job.files.fd)["t_settle"]))
    names = [f"r_tau[{j}]" for j in range(1, n + 1)] + [f"r_q[{j}]" for j in range(1, n + 1)]
    if job.plant == "mujoco":
        arm = mp.load_urdf(job.files.urdf, job.files.side, error=ERROR, seed=job.seed)
        fault = mp.Fault(*job.fault) if job.fault else None
        sensor = mp.Sensor(n, job.noise * mp.NOISE_STD, mp.ENCODER_BITS, job.noise_seed)
        r = mp.simulate(arm, job.t_end, mp.sine_reference(arm), fault, job.files.fd, fd_params, sensor=sensor)
        flags = np.hstack([r.fd["r_tau"], r.fd["r_q"]])
        return evaluate(job, r.t, r.fd["fault"], flags, names, r.fd["dtau_hat"], t_settle, r.fd["T_tau_eff"],
                        time.perf_counter() - t0, r.fd["rho_ratio"])
    plant = {**chain_error(job.files.plant, ERROR, job.seed), "noise_seed": job.noise_seed}
    if job.noise != 1.0:
        plant.update(noise_scaled(job.files.plant, job.noise))
    if job.fault:
        kind, joint, value, onset = job.fault
        plant.update(fault_kind=1 if kind == "actuator" else 2, fault_joint=joint, fault_value=value, fault_time=onset)
    run = master.simulate(job.files.plant, job.files.fd, job.t_end, plant, fd_params)
    flags = np.column_stack([run[name] for name in names]).astype(bool)
    dtau_hat = np.column_stack([run[f"dtau_hat[{j}]"] for j in range(1, n + 1)])
    rho = np.stack([[run[f"rho[{i},{k}]"] for k in range(1, n + 1)] for i in range(1, n + 1)]).transpose(2, 0, 1)
    return evaluate(job, run.t, run["fault"].astype(int), flags, names, dtau_hat, t_settle, run.stack("T_tau_eff"),
                    time.perf_counter() - t0, mp.rho_ratio(rho, run.stack("T_q_eff")))


def jobs_of(arm: str, plant: str, files: ArmFiles, seed: int, fd_params: dict, fault_free: float) -> list[Job]:
    n = master.joints(files.fd)
    start = start_values(files.plant)
    tau_max = np.array([start[f"tau_max[{j}]"] for j in range(1, n + 1)])
    rng = np.random.default_rng(seed + 50)
    jobs = []
    for law in LAWS:
        for k, noise in enumerate((1.0, 2.0)):
            jobs.append(Job(arm, plant, files, seed, fd_params, law, noise, seed + 10 + k, fault_free))
    for j in range(1, n + 1):
        for kind, size in (("actuator", ACTUATOR_SHARE * tau_max[j - 1]), ("sensor", math.radians(SENSOR_DEG))):
            for sign in (1.0, -1.0):
                onset = round(float(rng.uniform(*ONSETS)), 3)
                noise_seed = int(rng.integers(10_000, 20_000))
                for law in LAWS:
                    jobs.append(Job(arm, plant, files, seed, fd_params, law, 1.0, noise_seed, round(onset + AFTER, 3),
                                    (kind, j, sign * size, onset)))
    return jobs


def describe(o: Outcome) -> str:
    if o.fault is None:
        return f"fault-free, noise x {o.noise:g}"
    kind, j, v, onset = o.fault
    size = f"{v:+.3g} N.m" if kind == "actuator" else f"{math.degrees(v):+g} deg"
    return f"{kind} {j} {size} at {onset:.2f} s"


def pct(xs, q) -> str:
    return f"{np.percentile(xs, q):.0f}" if len(xs) else "-"


def report(outcomes: list[Outcome], fault_free: float, commit: str, wall: float) -> tuple[str, bool]:
    lines = [f"# Held-out targets of issue 18, commit {commit}", "",
             "Written by `scripts/heldout_targets.py` (its docstring has the method); nothing here is edited by hand.",
             f"Fault-free runs: {fault_free:g} s each. Wall time {wall / 60:.0f} min on two shared cores.", "",
             "| plant | arm | law | fault-free alarms | faulty runs right in time | code after the onset p50 / p90 / max [ms] "
             "| max Δτ̂ error (actuator steps) | fault-free max \\|Δτ̂\\| / T_τ_eff | fault-free max \\|ρ̃\\| / T_q_eff |",
             "|---|---|---|---|---|---|---|---|---|"]
    quiet = accurate = True
    total = right = 0
    for plant in dict.fromkeys(o.plant for o in outcomes):
        for arm in dict.fromkeys(o.arm for o in outcomes if o.plant == plant):
            for law in LAWS:
                group = [o for o in outcomes if o.plant == plant and o.arm == arm and o.law == law]
                free = [o for o in group if o.fault is None]
                faulty = [o for o in group if o.fault is not None]
                good = [o for o in faulty if o.right]
                delays = [1e3 * (o.right_from - o.fault[3]) for o in good]
                errs = [o.dtau_last for o in faulty if o.dtau_last is not None]
                alarms = sum(o.alarm_at is not None or o.code != 0 for o in free)
                quiet &= alarms == 0
                accurate &= not errs or max(errs) <= DTAU_ERROR
                total, right = total + len(faulty), right + len(good)
                lines.append(f"| {plant} | {arm} | {LAWS[law]} | {alarms} of {len(free)} | {len(good)} of {len(faulty)} "
                             f"| {pct(delays, 50)} / {pct(delays, 90)} / {pct(delays, 100)} "
                             f"| {f'{100 * max(errs):.1f} %' if errs else '-'} "
                             f"| {max((o.dtau_ratio for o in free), default=math.nan):.2f} "
                             f"| {max((o.rho_ratio for o in free), default=math.nan):.2f} |")
    share = right / total if total else 1.0
    in_time = share >= SHARE
    ok = quiet and accurate and in_time
    verdict = lambda met: "met" if met else "NOT met"  # noqa: E731
    lines += ["", f"Faulty runs right in time: {right} of {total} ({100 * share:.1f} %). Targets: 0 fault-free alarms "
              f"{verdict(quiet)}; ≥ {100 * SHARE:g} % right within {1e3 * DEADLINE:.0f} ms {verdict(in_time)}; "
              f"Δτ̂ within {100 * DTAU_ERROR:g} % {verdict(accurate)}.", ""]
    wrong = [o for o in outcomes if not o.right or (o.dtau_last or 0) > DTAU_ERROR]
    if wrong:
        lines += ["Runs that missed a target:", "", "| plant | arm | law | run | code | alarm before the onset "
                  "| code right from [ms after onset] | Δτ̂ error |", "|---|---|---|---|---|---|---|---|"]
        for o in wrong:
            alarm = f"{o.alarm_at:.3f} s ({o.alarm_what})" if o.alarm_at is not None else "-"
            since = f"{1e3 * (o.right_from - o.fault[3]):.0f}" if o.right_from is not None and o.fault else "-"
            err = f"{100 * o.dtau_last:.1f} %" if o.dtau_last is not None else "-"
            lines.append(f"| {o.plant} | {o.arm} | {LAWS[o.law]} | {describe(o)} | {o.code} (of {o.injected}) "
                         f"| {alarm} | {since} | {err} |")
    return "\n".join(lines) + "\n", ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--arms", default="ur5,panda,z1")
    ap.add_argument("--plants", default="mujoco,chain")
    ap.add_argument("--fault-free", type=float, default=600.0, help="length of each fault-free run [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--work", default=str(REPO / "target" / "heldout"))
    ap.add_argument("--report", default=str(REPO / "reports"))
    ap.add_argument("--quick", action="store_true", help="fault-free runs of 20 s, no report (a smoke run)")
    ap.add_argument("--reuse", action="store_true", help="keep the commissioning of an earlier run (same seeds)")
    ap.add_argument("--seed", type=int, default=SEED, help=f"base of the seeds (default {SEED}, the held-out set)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    # The code measured is the code at the start ("-dirty": with changes not committed).
    commit = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"], cwd=REPO, capture_output=True,
                            text=True, timeout=60).stdout.strip()
    work = Path(args.work)
    fault_free = 20.0 if args.quick else args.fault_free
    jobs = []
    for a, arm in enumerate(args.arms.split(",")):
        files = arm_files(arm, work)
        for p, plant in enumerate(args.plants.split(",")):
            seed = args.seed + 100 * a + 1000 * p
            fd_params = commission(files, plant, seed, work, args.reuse)
            print(f"{arm} / {plant}: commissioned (seed {seed})", flush=True)
            jobs += jobs_of(arm, plant, files, seed, fd_params, fault_free)
    # The long runs first, so that the two workers end together.
    jobs.sort(key=lambda j: -j.t_end)
    outcomes = []
    with ProcessPoolExecutor(args.workers) as pool:
        for o in pool.map(run_job, jobs):
            outcomes.append(o)
            mark = "ok " if o.right and (o.dtau_last or 0) <= DTAU_ERROR else "MISS"
            print(f"{mark} {o.plant:6} {o.arm:6} {LAWS[o.law]:14} {describe(o):36} code {o.code:3} "
                  f"alarm {o.alarm_at} {o.alarm_what} right from {o.right_from} dtau {o.dtau_last} {o.wall:.1f} s",
                  flush=True)
    text, ok = report(outcomes, fault_free, commit, time.perf_counter() - t0)
    print(text)
    if not args.quick:
        out = Path(args.report)
        out.mkdir(parents=True, exist_ok=True)
        (out / f"heldout-{commit}.md").write_text(text)
        (out / f"heldout-{commit}.json").write_text(json.dumps([asdict(o) | {"right": o.right} for o in outcomes],
                                                               indent=1, default=str))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())

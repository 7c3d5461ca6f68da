"""Calibration and diagnosis of any arm's FMUs (`cargo build-fmu --robot`, N joints).

    manipulator-fd arm calibrate --fd FD.fmu --plant PLANT.fmu [--gains GAINS.json]
                                 [--error SHARE] [--draws N] [--write fd_params.json]
    manipulator-fd arm diagnose  --fd FD.fmu --plant PLANT.fmu --fd-params fd_params.json
                                 [--actuator SHARE] [--sensor DEG] [--ramp DEG]

(``calibrate``, ``held_out_cases`` and ``diagnose``; ``manipulator-fd arm calibrate --help`` and
``manipulator-fd arm diagnose --help`` list the options; ``python -m manipulator_fd.arm`` is the
same.)

The gains are the FD FMU's own (`cargo build-fmu --robot` designs them: the bounds of the unknown
input of the observers measured on that arm's plant with the design faults and the model error,
turned into gains by the rules (8) and (11), tools/build-fmu/src/design.rs), or those of `--gains
GAINS.json` (`cargo build-fmu design --robot URDF --json GAINS.json` writes them). The thresholds are calibrated here as for the 3-link
arm (`calibrate.py`): margin x the largest fault-free residual after t_settle, over a tuning set
of fault-free runs of plants whose per-body masses, inertias, rotor inertias and viscous
frictions are each off by an independent uniform draw in +-`error` (seeded), with both laws, at
the plant's sensor noise and at `--noise-margin` x it (2, as `commission`);
T_kink as `commission` sets it (KINK_MARGIN x the largest kink statistic of q_meas, here the
FD's own `kink_slope` output with T_kink probed at KINK_PROBE); the result, gains and
thresholds, is a JSON object of FD start values.

`diagnose` runs the held-out set: other model-error draws, other noise seeds and other onsets
than the tuning set; for every joint an actuator step of `--actuator` x the joint's torque limit
(`tau_max[j]` of the plant) of either sign, and a sensor step of `--sensor` degrees, both laws,
and fault-free runs. It prints one line per run and the share correctly isolated.
"""

from __future__ import annotations

import sys
import json
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from .thresholds import KINK_PROBE, MARGIN, NOISE_MARGIN, T_SETTLE, kink_maxima, residual_maxima, scaled, t_kink
from .fmu import start_values  # noqa: F401 - part of this module's interface
from .master import joints, simulate
from .scenarios import LAWS

#: Plant parameters a model error scales per body: one factor per body and name (the six
#: entries of a body's inertia I[i,1..6] share it, so the inertia stays positive definite).
ERROR_PARAMS = ("m", "I", "Jm", "Fv")
#: Default model error of the tuning and held-out plants: +- this share per body parameter.
LEVEL = 0.02
#: Default number of model-error plants of the tuning set (`fault_free_set`).
DRAWS = 4
#: Default held-out faults (`held_out_cases`): actuator steps of this share of tau_max[j], sensor
#: steps of this many degrees.
ACTUATOR = 0.1
SENSOR_DEG = 2.0


def model_error(plant_fmu: str, rng: np.random.Generator, level: float) -> dict[str, float]:
    """Plant parameters with m[i], I[i,k], Jm[i], Fv[i] of every body i scaled by its own
    factor, uniform in [1 - level, 1 + level]."""
    start = start_values(plant_fmu)
    n = joints(plant_fmu)
    out = {}
    for name in ERROR_PARAMS:
        for i in range(1, n + 1):
            f = 1.0 + rng.uniform(-level, level)
            keys = [f"{name}[{i}]"] if name != "I" else [f"I[{i},{k}]" for k in range(1, 7)]
            for key in keys:
                out[key] = start[key] * f
    return out


def chain_error(plant_fmu: str, spread: float, seed: int) -> dict[str, float]:
    """Chain plant parameters with every body's m, com (each entry), I (its six entries together,
    so that it stays positive definite) and every joint's Jm, Fv, Fc scaled by its own factor,
    uniform in [1 - spread, 1 + spread] (numpy default_rng(seed)): the plant a commissioning
    identifies."""
    start = start_values(plant_fmu)
    rng = np.random.default_rng(seed)
    out = {}
    for i in range(1, joints(plant_fmu) + 1):
        for name in ("m", "Jm", "Fv", "Fc"):
            out[f"{name}[{i}]"] = start[f"{name}[{i}]"] * rng.uniform(1 - spread, 1 + spread)
        f = rng.uniform(1 - spread, 1 + spread)
        out.update({f"I[{i},{k}]": start[f"I[{i},{k}]"] * f for k in range(1, 7)})
        out.update({f"com[{i},{k}]": start[f"com[{i},{k}]"] * rng.uniform(1 - spread, 1 + spread) for k in (1, 2, 3)})
    return out


def noise_scaled(plant_fmu: str, factor: float) -> dict[str, float]:
    """Plant parameters with every joint's sensor noise std `factor` x its start value."""
    start = start_values(plant_fmu)
    return {f"noise_std[{j}]": factor * start[f"noise_std[{j}]"] for j in range(1, joints(plant_fmu) + 1)}


def fault_free_set(plant_fmu: str, seed: int, draws: int, level: float) -> list[tuple[str, dict]]:
    """(name, plant parameters): the nominal plant with noise seeds seed+1, seed+2, then `draws`
    plants with model errors of `level` drawn with numpy default_rng(seed), noise seeds
    seed+10...; a different `seed` gives a disjoint set."""
    rng = np.random.default_rng(seed)
    cases = [(f"nominal, noise seed {seed + s}", {"noise_seed": seed + s}) for s in (1, 2)]
    for k in range(draws):
        cases.append((f"model error #{k + 1} (seed {seed})",
                      {**model_error(plant_fmu, rng, level), "noise_seed": seed + 10 + k}))
    return cases



#: Bound on one coupled run of `run_all` [s]: a 10 s run of a 7-joint arm takes about 2 s.
RUN_TIMEOUT = 300.0


def _run(job):
    """One coupled run: (plant, fd, t_end, plant parameters, FD parameters) -> Run."""
    plant, fd, t_end, plant_params, fd_params = job
    return simulate(plant, fd, t_end, plant_params=plant_params, fd_params=fd_params)


def run_all(jobs: list[tuple], workers: int = 1) -> list:
    """The runs of `jobs` (see `_run`) in order, on `workers` processes (spawned, so that no
    FMU instance crosses a fork); each result waited for at most RUN_TIMEOUT, a hang raising
    TimeoutError."""
    if workers <= 1:
        return [_run(j) for j in jobs]
    from concurrent.futures import TimeoutError as FutureTimeout

    from .campaign.runner import _kill
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = [pool.submit(_run, j) for j in jobs]
        budget = RUN_TIMEOUT * (len(jobs) / workers + 1)
        return [f.result(timeout=budget) for f in futures]
    except FutureTimeout:
        _kill(pool)
        raise TimeoutError(f"arm.run_all: {len(jobs)} runs on {workers} processes took longer than {budget:.0f} s")
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def read_json(path: str) -> dict:
    with open(path) as f:
        return json.load(f)


def calibrate(plant: str, fd: str, gains: dict, level: float = LEVEL, draws: int = DRAWS, seed: int = 100,
              margin: float = MARGIN, t_end: float = 10.0, verbose: bool = True, workers: int = 1,
              noise_margin: float = NOISE_MARGIN) -> dict:
    """FD start values: `gains` and T_tau[j], T_q[k] = margin x the larger of the two laws'
    fault-free maxima over `fault_free_set(plant, seed, draws, level)`, run at the plant's sensor
    noise and, with `noise_margin` > 1, again at `noise_margin` x it (`noise_scaled`); T_kink[j] =
    KINK_MARGIN x the largest kink statistic of q_meas[j] over the same runs, at least KINK_FLOOR.
    As in `commission`: the first kink of a run opens an episode, so a T_kink set at the plant's
    noise alone latches a sensor fault on a noisier sensor with no residual raised."""
    n = joints(fd)
    tau_max, rho_max, kink_max = np.zeros(n), np.zeros(n), np.zeros(n)
    probe = {f"T_kink[{j + 1}]": KINK_PROBE for j in range(n)}
    tuning = fault_free_set(plant, seed, draws, level)
    if noise_margin > 1.0:
        tuning += [(f"{name}, noise x {noise_margin:g}", {**params, **noise_scaled(plant, noise_margin)})
                   for name, params in tuning]
    cases = [(law, name, params) for law in LAWS for name, params in tuning]
    runs = run_all([(plant, fd, t_end, params, {**gains, **probe, "law": LAWS[law]}) for law, _, params in cases],
                   workers)
    for (law, name, _), run in zip(cases, runs):
        tau, rho = residual_maxima(run)
        kink = kink_maxima(run, T_SETTLE)
        tau_max, rho_max, kink_max = np.maximum(tau_max, tau), np.maximum(rho_max, rho), np.maximum(kink_max, kink)
        if verbose:
            print(f"  {law:<15} {name:<32} max|dtau_hat| = {np.array2string(tau, precision=3)}"
                  f"  max|rho| = {np.array2string(rho, precision=3)}"
                  f"  max kink = {np.array2string(kink, precision=2)}", flush=True)
    return {**gains, **scaled(tau_max, rho_max, margin), **t_kink(kink_max)}


@dataclass
class Case:
    """One held-out run: a plant set-up and the fault code the FD must latch."""

    name: str
    plant: dict
    code: int
    t_fault: float


def held_out_cases(plant: str, actuator: float = ACTUATOR, sensor_deg: float = SENSOR_DEG, level: float = LEVEL,
                   seed: int = 200, ramp_deg: float = 0.0) -> list[Case]:
    """For every joint j: an actuator step of `actuator` x tau_max[j] and a sensor step of
    `sensor_deg` degrees, signs alternating with j, each on its own model-error draw (numpy
    default_rng(seed)) with its own noise seed and onset in 3-5 s; two fault-free runs, and the
    same two at NOISE_MARGIN x the sensor noise;
    with `ramp_deg` > 0, then a sensor ramp of that size over 1 s on every joint (drawn after the
    rest, so the other cases do not change). Fault codes: j actuator j, N + j sensor j, 0 none."""
    n = joints(plant)
    start = start_values(plant)
    rng = np.random.default_rng(seed)
    cases = []
    for j in range(1, n + 1):
        sign = 1.0 if j % 2 else -1.0
        for kind, value, code in (
                (1, sign * actuator * start[f"tau_max[{j}]"], j),
                (2, -sign * math.radians(sensor_deg), n + j)):
            t_fault = float(rng.uniform(3.0, 5.0))
            what = "actuator" if kind == 1 else "sensor"
            unit = "N.m" if kind == 1 else "rad"
            cases.append(Case(
                name=f"{what} {j} {value:+.4g} {unit} at {t_fault:.2f} s",
                plant={**model_error(plant, rng, level), "noise_seed": int(rng.integers(1000, 2000)),
                       "fault_kind": kind, "fault_joint": j, "fault_value": value, "fault_time": t_fault},
                code=code, t_fault=t_fault))
    for k in range(2):
        cases.append(Case(name=f"fault-free #{k + 1}",
                          plant={**model_error(plant, rng, level), "noise_seed": int(rng.integers(1000, 2000))},
                          code=0, t_fault=math.inf))
    # The same plants at the noise the thresholds hold at (calibrate's noise_margin), other seeds;
    # no draw of rng, so that the other cases do not change.
    cases += [Case(name=f"{c.name}, noise x {NOISE_MARGIN:g}",
                   plant={**c.plant, **noise_scaled(plant, NOISE_MARGIN), "noise_seed": c.plant["noise_seed"] + 1},
                   code=0, t_fault=math.inf) for c in cases[-2:]]
    for j in range(1, n + 1) if ramp_deg > 0 else ():
        value = (-1.0 if j % 2 else 1.0) * math.radians(ramp_deg)
        t_fault = float(rng.uniform(3.0, 5.0))
        cases.append(Case(
            name=f"sensor {j} ramp {value:+.4g} rad over 1 s at {t_fault:.2f} s",
            plant={**model_error(plant, rng, level), "noise_seed": int(rng.integers(1000, 2000)),
                   "fault_kind": 2, "fault_joint": j, "fault_value": value, "fault_time": t_fault,
                   "fault_profile": 2, "fault_ramp_time": 1.0},
            code=n + j, t_fault=t_fault))
    return cases


@dataclass
class Verdict:
    """What the FD said about a held-out case."""

    case: Case
    law: str
    fault: int
    #: Time from the onset to the latched code [s] (None when nothing was latched).
    latched_after: float | None
    #: A residual raised or a code latched between t_settle and the onset.
    false_alarm: bool

    @property
    def correct(self) -> bool:
        return self.fault == self.case.code and not self.false_alarm


def diagnose(plant: str, fd: str, fd_params: dict, cases: list[Case], t_end: float = 8.0,
             verbose: bool = True, workers: int = 1) -> list[Verdict]:
    """Run every case with both laws; the verdicts."""
    out = []
    jobs = [(law, c) for law in LAWS for c in cases]
    runs = run_all([(plant, fd, t_end, c.plant, {**fd_params, "law": LAWS[law]}) for law, c in jobs], workers)
    for (law, c), run in zip(jobs, runs):
        n = run.joints
        before = (run.t > T_SETTLE) & (run.t < c.t_fault)
        flags = np.column_stack([run[f"r_tau[{j}]"] for j in range(1, n + 1)]
                                + [run[f"r_q[{j}]"] for j in range(1, n + 1)])
        false_alarm = bool(flags[before].any() or (run["fault"][before] != 0).any())
        latched = np.nonzero((run["fault"] != 0) & (run.t >= c.t_fault))[0]
        after = float(run.t[latched[0]] - c.t_fault) if latched.size else None
        v = Verdict(c, law, int(run["fault"][-1]), after, false_alarm)
        out.append(v)
        if verbose:
            when = f"{1e3 * after:6.0f} ms" if after is not None else "     -   "
            print(f"  {law:<15} {c.name:<40} code {v.fault:>3} (want {c.code:>3}) {when}"
                  f"{'  FALSE ALARM' if false_alarm else ''}{'' if v.correct else '  WRONG'}", flush=True)
    return out


if __name__ == "__main__":
    from manipulator_fd.cli import main
    raise SystemExit(main(["arm", *sys.argv[1:]]))

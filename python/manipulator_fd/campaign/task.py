"""One campaign task: a scenario dict -> its result row, through the coupled FMUs.

The same function runs in the local process pool and on Dask workers. It never raises for a
failing run: an exception becomes ``status = "error"`` with its message and the messages the
FMUs logged with status error or fatal (e.g. "fmi2SetReal: noise_std[1] = 5 is outside its range
[0, 0.1]").
"""

from __future__ import annotations

import functools
import math
import os
import time

import numpy as np
from fmpy import read_model_description

from ..calibrate import model_error
from ..fmu import Fmu, vector
from ..master import simulate
from ..metrics import evaluate, residual_maxima, sensor_fs_ft
from ..scenarios import LAWS, Scenario, actuator, fault_free, sensor
from .fmucache import fmu_file
from .spec import PROFILES

#: Test hook: a worker that gets this run id exits at once (a crashed worker process).
CRASH_ENV = "MANIPULATOR_FD_CAMPAIGN_CRASH"
#: Test hook: a worker that gets this run id sleeps for an hour (a run that does not end).
HANG_ENV = "MANIPULATOR_FD_CAMPAIGN_HANG"


@functools.lru_cache(maxsize=8)
def start_values(path: str) -> dict:
    """Start values of an FMU's variables by name (floats where numeric)."""
    out = {}
    for v in read_model_description(path).modelVariables:
        if v.start is not None and v.type in ("Real", "Integer", "Enumeration"):
            out[v.name] = float(v.start)
    return out


def scenario_of(sc: dict) -> Scenario:
    """The metrics' Scenario (fault code, onset) of a campaign scenario, with its fault params."""
    if sc["kind"] == "none":
        return fault_free(t_end=sc["t_end"])
    extra = {"fault_profile": PROFILES[sc["profile"]]}
    if sc["profile"] == "ramp":
        extra["fault_ramp_time"] = sc["ramp_time"]
    elif sc["profile"] == "intermittent":
        extra.update(fault_period=sc["period"], fault_on_time=sc["on_time"])
    make = actuator if sc["kind"] == "actuator" else sensor
    return make(sc["joint"], sc["size"], sc["onset"], sc["t_end"], **extra)


def plant_parameters(sc: dict, base: Scenario, starts: dict) -> dict:
    """Plant parameters: the fault, noise, model error, trajectory, then the set's raw ones."""
    p = dict(base.plant)
    p["noise_seed"] = sc["noise_seed"]
    for j in (1, 2, 3):
        p[f"noise_std[{j}]"] = sc["noise_scale"] * starts[f"noise_std[{j}]"]
        p[f"q_amp[{j}]"] = sc["amp_scale"] * starts[f"q_amp[{j}]"]
        p[f"q_freq[{j}]"] = sc["freq_scale"] * starts[f"q_freq[{j}]"]
    if sc["factors"]:
        p.update(model_error(sc["factors"]))
    p.update(sc["plant"])
    return p


def _fmu_errors(fmus, plant_path, fd_path, plant_params, fd_params) -> list[str]:
    """Messages with status error/fatal the FMUs logged; if the run failed before the master
    handed them over (while setting parameters), start fresh instances to get the message."""
    if not fmus:
        fmus = []
        for path, params in ((plant_path, plant_params), (fd_path, fd_params)):
            f = Fmu(path, name="diagnose")
            fmus.append(f)
            try:
                f.start(params)
            except Exception:
                pass
            finally:
                f.close()
    return [r.message for f in fmus for r in f.log if r.status >= 3]


def run_scenario(sc: dict, plant, fd) -> dict:
    """Simulate one scenario and evaluate it: the result columns of its row (see ``table``).
    `plant`, `fd`: the FMUs' paths or content names (``fmucache``)."""
    if os.environ.get(CRASH_ENV) == sc["run_id"]:
        os._exit(70)
    if os.environ.get(HANG_ENV) == sc["run_id"]:
        time.sleep(3600)
    plant_path, fd_path = fmu_file(plant), fmu_file(fd)
    base = scenario_of(sc)
    plant_params = plant_parameters(sc, base, start_values(plant_path))
    fd_params = {"law": LAWS[sc["law"]], **sc["fd"]}
    fmus = []

    def keep(t, p, f):  # the master's Fmu objects, for their logs if a step fails
        if not fmus:
            fmus.extend((p, f))

    try:
        run = simulate(plant_path, fd_path, sc["t_end"], plant_params=plant_params, fd_params=fd_params, inputs=keep)
        return evaluate_run(run, sc, base, fd_path)
    except Exception as e:  # noqa: BLE001: every failure is a row
        msgs = [f"{type(e).__name__}: {e}"] + _fmu_errors(fmus, plant_path, fd_path, plant_params, fd_params)
        return {"status": "error", "error": " | ".join(msgs)}


def evaluate_run(run, sc: dict, base: Scenario, fd_path: str) -> dict:
    """The result columns of a finished run."""
    starts = start_values(fd_path)
    fdp = {**starts, **sc["fd"]}
    t_settle = fdp["t_settle"]
    t_tau, t_q = [fdp[v] for v in vector("T_tau")], [fdp[v] for v in vector("T_q")]
    o = evaluate(run, base, sc["law"], t_settle)
    row = {
        "status": "ok", "error": "", "code": base.code, "fault": o.fault,
        "detected": o.fault != 0, "correct": o.correct, "t_detect": o.detected_at,
        "delay": o.delay, "false_alarm": o.false_alarm, "dtau_error": o.dtau_error, "fs": o.fs,
        "ft": None,
    }
    if base.kind == "sensor":
        row["fs"], row["ft"] = sensor_fs_ft(run, base, t_settle)
    onset = base.t_fault if math.isfinite(base.t_fault) else math.inf
    flags = np.column_stack([run[v] for v in vector("r_tau") + vector("r_q")])
    row["residual_after"] = bool(flags[run.t > onset].any()) if math.isfinite(onset) else None
    for name, window in (("before", (t_settle, onset)), ("after", (onset, math.inf))):
        m = residual_maxima(run, *window, t_tau, t_q)
        for j in (1, 2, 3):
            row[f"{name}_tau[{j}]"] = None if m is None else float(m.tau[j - 1])
            row[f"{name}_q[{j}]"] = None if m is None else float(m.q[j - 1])
        row[f"{name}_k"] = None if m is None else m.k_max
    return row

"""One campaign task: a scenario dict -> its result row, through the coupled FMUs.

The same function runs in the local process pool and on Dask workers. It never raises for a
failing run: an exception becomes ``status = "error"`` with its message and the messages the
FMUs logged with status error or fatal (e.g. "fmi2SetReal: noise_std[1] = 5 is outside its range
[0, 0.1]").

A scenario with ``commission = true`` is diagnosed by an FD commissioned on its own plant
(``commissioned``): a fault-free excitation log of the drawn plant, identified and calibrated by
``commission.commission`` for the scenario's actuator observer (and its law with
``commission_laws = "own"``). A failing identification is an error row with the IdentificationError's
message; the nominal model is never used instead.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import tempfile
import time

import numpy as np
from fmpy import read_model_description, simulate_fmu

from .. import commission as com
from .. import identify as ident
from ..fmu import Fmu, vector
from ..master import simulate
from ..metrics import dtau_rms, evaluate, residual_maxima, sensor_fs_ft
from ..scenarios import LAWS, Scenario, actuator, fault_free, sensor
from .fmucache import fmu_file
from .spec import PROFILES

#: Test hook: a worker that gets this run id exits at once (a crashed worker process).
CRASH_ENV = "MANIPULATOR_FD_CAMPAIGN_CRASH"
#: Test hook: a worker that gets this run id sleeps for an hour (a run that does not end).
HANG_ENV = "MANIPULATOR_FD_CAMPAIGN_HANG"
#: Key of a scenario dict (set by the caller, not part of the scenario) naming a folder where the
#: commissioned parameters are kept, so that the processes of a pool commission a plant once.
CACHE_DIR_KEY = "commission_cache"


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


def model_error(factors: dict[str, list[float]]) -> dict:
    """Plant parameters: each drawn parameter's nominal value (the FD's, ``identify.nominal_model``)
    times its factor."""
    nominal = ident.nominal_model()
    return {f"{name}[{j}]": nominal[f"{name}[{j}]"] * f for name, fs in factors.items()
            for j, f in enumerate(fs, start=1)}


def plant_parameters(sc: dict, base: Scenario, starts: dict) -> dict:
    """Plant parameters: the fault, noise, model error, trajectory, then the set's raw ones."""
    p = dict(base.plant)
    p["noise_seed"] = sc["noise_seed"]
    for j in (1, 2, 3):
        p[f"noise_std[{j}]"] = sc["noise_scale"] * starts[f"noise_std[{j}]"]
        p[f"q_amp[{j}]"] = sc["amp_scale"] * starts[f"q_amp[{j}]"]
        p[f"q_freq[{j}]"] = sc["freq_scale"] * starts[f"q_freq[{j}]"]
    p.update(model_error(sc["factors"]))
    p.update(sc["plant"])
    return p


# -- commissioning on the scenario's own plant ----------------------------------------------------


#: Keys of a commissioning key that choose what is commissioned, not the log it is commissioned on.
DIAGNOSER_KEYS = ("actuator_observer", "law", "threshold_mode")


def _canonical(key: dict) -> str:
    return json.dumps(key, sort_keys=True, separators=(",", ":"), allow_nan=False)


def commission_key(sc: dict) -> str:
    """What the commissioning of a scenario depends on, as canonical JSON: the drawn plant (model
    error, raw plant parameters), its noise (scale, and the scenario's seed unless the plant is one
    of a pool: then every scenario of that plant shares it) and the log's length; the actuator
    observer when not the UIO, the law with ``commission_laws = "own"``, the threshold mode when 1. Not the fault or the
    reference trajectory; not the law by default: both laws of a scenario share it."""
    key = {k: sc[k] for k in ("factors", "plant", "noise_scale", "commission_duration")}
    if sc.get("plant_index") is None:
        key["noise_seed"] = sc["noise_seed"]
    if sc.get("actuator_observer", 1) != 1:
        key["actuator_observer"] = sc["actuator_observer"]
    if sc.get("commission_laws", "both") == "own":
        key["law"] = sc["law"]
    if sc.get("commission_threshold_mode", 2) != 2:
        key["threshold_mode"] = sc["commission_threshold_mode"]
    return _canonical(key)


def commission_seed(key: str) -> int:
    """The noise seed of the commissioning log: from the key's plant part, so another draw than
    the diagnosis run's (a new recording of the same robot), the same log for every observer and
    law of the plant, and the same on every machine."""
    plant = _canonical({k: v for k, v in json.loads(key).items() if k not in DIAGNOSER_KEYS})
    return 1 + int(hashlib.sha256(b"commission " + plant.encode()).hexdigest()[:8], 16) % (2**31 - 2)


@functools.lru_cache(maxsize=4)
def _digest(path: str) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


@functools.lru_cache(maxsize=64)
def commissioned(plant_path: str, fd_path: str, key: str, cache_dir: str | None = None) -> dict:
    """The commissioning of the plant of `key` (``commission_key``): {"fd": FD start values,
    "seed": the log's noise seed, "ident_err": largest relative error of an identified base
    parameter against the plant's}, or {"error": the IdentificationError}: the thresholds of the
    key's actuator observer, of its law or (no law in the key) of both laws. Kept in this process
    and, if `cache_dir` is a folder here, in a file there named by the key and the FMUs' digests
    (both laws of a plant may run in different processes; a race computes it twice, identically)."""
    path = None
    if cache_dir and os.path.isdir(cache_dir):
        name = hashlib.sha256(f"{key} {_digest(plant_path)} {_digest(fd_path)}".encode()).hexdigest()[:24]
        path = os.path.join(cache_dir, f"{name}.json")
        if os.path.exists(path):
            with open(path) as f:
                return json.load(f)
    k = json.loads(key)
    robot = {**model_error(k["factors"]), **k["plant"]}
    starts = start_values(plant_path)
    seed = commission_seed(key)
    params = {**{f"noise_std[{j}]": k["noise_scale"] * starts[f"noise_std[{j}]"] for j in (1, 2, 3)},
              "noise_seed": seed, **robot, "trajectory": 2}
    r = simulate_fmu(plant_path, stop_time=k["commission_duration"], step_size=ident.TS, output_interval=ident.TS,
                     start_values=params, output=ident.COLUMNS[1:])
    log = ident.Log(t=r["time"], tau=np.column_stack([r[f"tau[{j}]"] for j in (1, 2, 3)]),
                    q_meas=np.column_stack([r[f"q_meas[{j}]"] for j in (1, 2, 3)]))
    try:
        law = LAWS[k["law"]] if "law" in k else None
        fd, result, _ = com.commission(ident.check_log(log, "commissioning log"), fd_path, law=law,
                                       actuator_observer=k.get("actuator_observer", 1),
                                       mode=k.get("threshold_mode", 2))
        truth = ident.base_parameters({**ident.nominal_model(), **robot})
        out = {"fd": fd, "seed": seed, "ident_err": float(np.max(np.abs(result.base - truth) / np.abs(truth)))}
    except ident.IdentificationError as e:
        out = {"error": f"IdentificationError: {e}", "seed": seed}
    if path is not None:
        fd_, tmp = tempfile.mkstemp(dir=cache_dir, suffix=".tmp")
        with os.fdopen(fd_, "w") as f:
            json.dump(out, f)
        os.replace(tmp, path)
    return out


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
    observer = sc.get("actuator_observer", 1)
    # actuator_observer only when not the default: the scenarios of the UIO set what they set before.
    fd_params = {"law": LAWS[sc["law"]], **({"actuator_observer": observer} if observer != 1 else {}), **sc["fd"]}
    setup = None
    if sc.get("commission"):
        try:
            setup = commissioned(plant_path, fd_path, commission_key(sc), sc.get(CACHE_DIR_KEY))
        except Exception as e:  # noqa: BLE001: every failure is a row
            return {"status": "error", "error": f"commissioning: {type(e).__name__}: {e}"}
        if "error" in setup:
            return {"status": "error", "error": setup["error"], "commission_seed": setup["seed"]}
        fd_params = {**setup["fd"], **fd_params}
    fmus = []

    def keep(t, p, f):  # the master's Fmu objects, for their logs if a step fails
        if not fmus:
            fmus.extend((p, f))

    try:
        run = simulate(plant_path, fd_path, sc["t_end"], plant_params=plant_params, fd_params=fd_params, inputs=keep)
        return evaluate_run(run, sc, base, fd_path, fd_params, setup)
    except Exception as e:  # noqa: BLE001: every failure is a row
        msgs = [f"{type(e).__name__}: {e}"] + _fmu_errors(fmus, plant_path, fd_path, plant_params, fd_params)
        return {"status": "error", "error": " | ".join(msgs)}


def evaluate_run(run, sc: dict, base: Scenario, fd_path: str, fd_params: dict | None = None,
                 setup: dict | None = None) -> dict:
    """The result columns of a finished run; `fd_params` the FD's parameters of the run (default
    the set's raw ones), `setup` its commissioning (``commissioned``) if any."""
    starts = start_values(fd_path)
    fdp = {**starts, **(sc["fd"] if fd_params is None else fd_params)}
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
    # When the injected fault's code was first latched: Table II's isolation, where t_fault is the
    # first residual (often the GOS's, whichever actuator observer runs).
    hit = np.nonzero((run["fault"] == base.code) & (run.t >= onset))[0] if math.isfinite(onset) else []
    row["isolation_delay"] = float(run.t[hit[0]] - onset) if len(hit) else None
    for name, window in (("before", (t_settle, onset)), ("after", (onset, math.inf))):
        m = residual_maxima(run, *window, t_tau, t_q)
        for j in (1, 2, 3):
            row[f"{name}_tau[{j}]"] = None if m is None else float(m.tau[j - 1])
            row[f"{name}_q[{j}]"] = None if m is None else float(m.q[j - 1])
        row[f"{name}_k"] = None if m is None else m.k_max
    rms = dtau_rms(run, t_settle, onset)
    for j in (1, 2, 3):
        row[f"dtau_rms[{j}]"] = None if rms is None else float(rms[j - 1])
    row["commissioned"] = setup is not None
    for j in (1, 2, 3):
        row[f"T_tau[{j}]"], row[f"T_q[{j}]"] = t_tau[j - 1], t_q[j - 1]
    row["commission_seed"] = None if setup is None else setup["seed"]
    row["ident_err"] = None if setup is None else setup["ident_err"]
    return row

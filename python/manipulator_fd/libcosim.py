"""ManipulatorPlant.fmu and ManipulatorFD.fmu coupled by libcosim, the Open Simulation
Platform's co-simulation engine, through its Python binding libcosimpy (pinned in
tests/python/requirements.txt): `run(plant_fmu, fd_fmu, plant_params, law, t_end)`.

What differs from FMPy (libcosimpy 0.0.6):
- Times and step sizes are integer nanoseconds (1 ms = 1_000_000).
- Its fixed-step algorithm steps every slave from t, then copies the connected outputs to the
  inputs: one communication step of delay on each connection, the master's Jacobi scheme.
- Its C API knows Real, Integer, Boolean and String variables only: an FMI 2.0 Enumeration is
  not listed by `slave_variables` and cannot be set or connected. That is why the FMUs'
  switches (`law`, `fault_kind`, ...) are Integers with a range; they are set with
  `integer_initial_value` (`connect_integer_variables` is its Integer connection call; this
  system connects Reals only).
- Parameters are set through `*_initial_value` before the first step, by value reference.
- It initializes the slaves before any connection is copied: the FD is initialized with
  q_meas = 0 (its start value) while the arm is at q = (0.3, -0.6, 0.5) rad, and the
  connections are applied before the first step. The FD starts its observers again from the
  first q_meas it steps on (more than 0.05 rad from its start value), so the numbers are the master's bit for bit
  (tests/python/test_libcosim.py, the paper's 12 experiments).
- The time-series observer returns (time, step number, value) samples from a step number on,
  and drops every sample whose step number is 0 (the initial values): the first sample read
  here is the value after the first step.
"""

from __future__ import annotations

import numpy as np
from fmpy import read_model_description
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from .master import COUPLING

NS = 1_000_000_000
STEP = NS // 1000  # 1 ms


def _check(ok, what: str):
    """libcosimpy reports failures as False (or a non-zero code): raise with what failed."""
    if ok is False or (not isinstance(ok, bool) and ok != 0):
        raise RuntimeError(f"libcosim: {what} failed")


def run(plant_fmu: str, fd_fmu: str, plant_params: dict, law: int, t_end: float) -> dict[str, np.ndarray]:
    """Plant + FD in libcosim from 0 to `t_end` at 1 ms, the plant set up by `plant_params` and
    the FD's `law` (1 or 2): {name: values after each step} for dtau_hat[1..3], t_fault, fault
    and "time"."""
    log_output_level(CosimLogLevel.WARNING)
    pv = {v.name: v for v in read_model_description(plant_fmu).modelVariables}
    fv = {v.name: v for v in read_model_description(fd_fmu).modelVariables}
    ex = CosimExecution.from_step_size(step_size=STEP)
    plant = ex.add_local_slave(CosimLocalSlave(fmu_path=plant_fmu, instance_name="plant"))
    fd = ex.add_local_slave(CosimLocalSlave(fmu_path=fd_fmu, instance_name="fd"))
    for name, value in plant_params.items():
        v = pv[name]
        ok = (ex.integer_initial_value(plant, v.valueReference, int(value)) if v.type == "Integer"
              else ex.real_initial_value(plant, v.valueReference, float(value)))
        _check(ok, f"initial value plant.{name} = {value}")
    _check(ex.integer_initial_value(fd, fv["law"].valueReference, law), f"initial value fd.law = {law}")
    for name in COUPLING:
        _check(ex.connect_real_variables(plant, pv[name].valueReference, fd, fv[name].valueReference),
               f"connection plant.{name} -> fd.{name}")
    observer = CosimObserver.create_time_series(buffer_size=int(t_end * 1000) + 10)
    ex.add_observer(observer)
    reals = [f"dtau_hat[{j}]" for j in (1, 2, 3)] + ["t_fault"]
    for name in reals:
        _check(observer.start_time_series(fd, fv[name].valueReference, CosimVariableType.REAL), f"observing {name}")
    _check(observer.start_time_series(fd, fv["fault"].valueReference, CosimVariableType.INTEGER), "observing fault")
    _check(ex.simulate_until(int(round(t_end * NS))), f"simulation to {t_end} s")
    n = int(round(t_end * 1000))
    out = {}
    for name in reals:
        t, steps, values = observer.time_series_real_samples(fd, fv[name].valueReference, 1, n)
        out[name] = np.array(values)
    t, steps, values = observer.time_series_integer_samples(fd, fv["fault"].valueReference, 1, n)
    out["fault"] = np.array(values)
    out["time"] = np.array(t) / NS
    if steps != list(range(1, n + 1)):
        raise RuntimeError(f"libcosim: expected samples of steps 1..{n}, got {len(steps)}")
    return out

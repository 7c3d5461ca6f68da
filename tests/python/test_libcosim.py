"""ManipulatorPlant.fmu and ManipulatorFD.fmu coupled by libcosim, the Open Simulation
Platform's co-simulation engine (through its Python binding libcosimpy): a second engine,
independent of FMPy and of this project, reproduces the detection and isolation of an actuator
and a sensor experiment with each law.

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
- It initializes the slaves before any connection is copied: the FD starts its observers from
  q_meas = 0 (its start value) while the arm is at q = (0.3, -0.6, 0.5) rad. The observers
  converge within t_settle = 1 s, but the sliding-mode chattering then differs from the
  master's (dtau_hat within 3-13 N.m of it after 1 s, measured), so the comparison is of the
  diagnosis, not of the numbers.
- The time-series observer returns (time, step number, value) samples from a step number on,
  and drops every sample whose step number is 0 (the initial values): the first sample read
  here is the value after the first step.
"""

import numpy as np
import pytest
from fmpy import read_model_description

from manipulator_fd.master import COUPLING, simulate
from manipulator_fd.scenarios import LAWS, T_END, actuator, sensor

libcosim = pytest.importorskip("libcosimpy")  # pinned in requirements.txt: never skipped in ./test
from libcosimpy.CosimEnums import CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

NS = 1_000_000_000
STEP = NS // 1000  # 1 ms
CASES = [(sc, law) for law in LAWS for sc in (actuator(2, -20.0), sensor(1, +8.0))]


def run_libcosim(plant_fmu, fd_fmu, scenario, law):
    """The experiment in libcosim: {name: samples after each step} for the FD's outputs."""
    log_output_level(CosimLogLevel.WARNING)
    pv = {v.name: v for v in read_model_description(plant_fmu).modelVariables}
    fv = {v.name: v for v in read_model_description(fd_fmu).modelVariables}
    ex = CosimExecution.from_step_size(step_size=STEP)
    plant = ex.add_local_slave(CosimLocalSlave(fmu_path=plant_fmu, instance_name="plant"))
    fd = ex.add_local_slave(CosimLocalSlave(fmu_path=fd_fmu, instance_name="fd"))
    for name, value in scenario.plant.items():
        v = pv[name]
        ok = (ex.integer_initial_value(plant, v.valueReference, int(value)) if v.type == "Integer"
              else ex.real_initial_value(plant, v.valueReference, float(value)))
        assert ok, name
    assert ex.integer_initial_value(fd, fv["law"].valueReference, LAWS[law])
    for name in COUPLING:
        assert ex.connect_real_variables(plant, pv[name].valueReference, fd, fv[name].valueReference) == 0
    observer = CosimObserver.create_time_series(buffer_size=int(T_END * 1000) + 10)
    ex.add_observer(observer)
    reals = [f"dtau_hat[{j}]" for j in (1, 2, 3)] + ["t_fault"]
    for name in reals:
        assert observer.start_time_series(fd, fv[name].valueReference, CosimVariableType.REAL)
    assert observer.start_time_series(fd, fv["fault"].valueReference, CosimVariableType.INTEGER)
    assert ex.simulate_until(int(scenario.t_end * NS))
    n = int(round(scenario.t_end * 1000))
    out = {}
    for name in reals:
        t, steps, values = observer.time_series_real_samples(fd, fv[name].valueReference, 1, n)
        out[name] = np.array(values)
    t, steps, values = observer.time_series_integer_samples(fd, fv["fault"].valueReference, 1, n)
    out["fault"] = np.array(values)
    out["time"] = np.array(t) / NS
    assert steps == list(range(1, n + 1)) and len(out["time"]) == n
    return out


@pytest.mark.parametrize("scenario,law", CASES, ids=[f"{s.name}-{law}" for s, law in CASES])
def test_libcosim_reproduces_the_diagnosis(plant_fmu, fd_fmu, scenario, law):
    res = run_libcosim(plant_fmu, fd_fmu, scenario, law)
    ref = simulate(plant_fmu, fd_fmu, scenario.t_end, plant_params=scenario.plant, fd_params={"law": LAWS[law]})
    np.testing.assert_allclose(res["time"], ref.t[1:], rtol=0, atol=1e-12)
    assert (res["fault"][res["time"] < scenario.t_fault] == 0).all(), "an alarm before the fault"
    assert res["fault"][-1] == scenario.code
    assert scenario.t_fault <= res["t_fault"][-1] <= scenario.t_fault + 0.3
    # Its different start (below) changes the observers' chattering, not the diagnosis: the
    # detection times agree within 10 ms (measured: equal in three cases, 3 ms in one).
    assert abs(res["t_fault"][-1] - ref["t_fault"][-1]) <= 0.01
    if scenario.kind == "actuator":
        last = res["time"] > scenario.t_end - 1.0
        estimate = np.mean(res[f"dtau_hat[{scenario.joint}]"][last])
        assert abs(estimate - scenario.value) <= 0.1 * abs(scenario.value)

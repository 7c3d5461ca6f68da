"""dist/ManipulatorFD.ssp, the coupled system as an SSP 1.0 package, read and run by FMPy's SSP
support (`fmpy.ssp`), an engine of its own and not the project's master.

What differs from the master (fmpy/ssp/simulation.py of FMPy 0.3.32): every connector starts at
0.0 and the FMUs are initialized before any connection is applied, so the FD sees zero inputs
over its first step while the arm is at its reference; the jump of q_meas at the second step
restarts its observers (crates/fd/src/diagnoser/mod.rs, Start), 1 ms later than the master's. It applies a parameter set
only when given one (the bound set is read from the SSD here and passed on), and it records
the values after each step under the step's start time."""

import math
import zipfile

import numpy as np
import pytest
from lxml import etree
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

from manipulator_fd.master import simulate
from manipulator_fd.scenarios import PAPER, T_END

T_SETTLE = 1.0


@pytest.fixture(scope="module")
def ssp(dist):
    path = dist / "ManipulatorFD.ssp"
    assert path.is_file(), "run cargo build-fmu first"
    return str(path)


def flags(res):
    return np.column_stack([res[f"fd.r_tau[{j}]"] for j in (1, 2, 3)] + [res[f"fd.r_q[{j}]"] for j in (1, 2, 3)])


def test_the_package_holds_the_two_fmus_and_a_valid_ssd(ssp, dist):
    ssd = read_ssd(ssp)  # validates SystemStructure.ssd against the SSP 1.0 schema
    components = {c.name: c.source for c in ssd.system.elements}
    assert components == {"plant": "resources/ManipulatorPlant.fmu", "fd": "resources/ManipulatorFD.fmu"}
    with zipfile.ZipFile(ssp) as z:
        for name in ("ManipulatorPlant", "ManipulatorFD"):
            assert z.read(f"resources/{name}.fmu") == (dist / f"{name}.fmu").read_bytes()
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert pairs == {("plant", f"{n}[{j}]", "fd", f"{n}[{j}]") for n in ("tau", "q_meas") for j in (1, 2, 3)}
    # FMPy does not read the DefaultExperiment: check it in the XML.
    with zipfile.ZipFile(ssp) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    (experiment,) = root.findall("{http://ssp-standard.org/SSP1/SystemStructureDescription}DefaultExperiment")
    assert float(experiment.get("stopTime")) == T_END


def bound_set(ssp):
    return read_ssd(ssp).system.parameterBindings[0].parameterValues[0]


def test_the_ssp_as_shipped_runs_the_papers_actuator_1_experiment(ssp, plant_fmu, fd_fmu):
    """The bound parameter set is the paper's first experiment: -50 N.m on joint 1 at 4 s."""
    res = simulate_ssp(ssp, stop_time=T_END, step_size=1e-3, parameter_set=bound_set(ssp))
    t = res["time"] + 1e-3  # the values after the step from `time`
    before = (t > T_SETTLE) & (t < 4.0)
    assert not flags(res)[before].any()
    assert res["fd.fault"][-1] == 1
    ref = simulate(plant_fmu, fd_fmu, T_END, plant_params=PAPER[0].plant, fd_params={"law": 1})
    # The start 1 ms later changes the chattering's phase, not the diagnosis (the tolerance of
    # test_importers.py: measured here 4.132 s, the master's).
    assert abs(res["fd.t_fault"][-1] - ref["t_fault"][-1]) <= 0.025
    last = t > T_END - 1.0
    assert abs(np.mean(res["fd.dtau_hat[1]"][last]) + 50.0) <= 5.0
    # The plant does not see the FD: its trajectory is the master's.
    np.testing.assert_array_equal(res["plant.q[1]"], ref["q[1]"][1:])


def test_another_parameter_set_runs_a_sensor_experiment(ssp):
    """An importer's own parameter set: sensor 2 -12 deg at 4 s, suboptimal law."""
    ps = ParameterSet(name="sensor2")
    for name, kind, value in [("fd.law", "Integer", 2), ("plant.fault_kind", "Integer", 2),
                              ("plant.fault_joint", "Integer", 2), ("plant.fault_value", "Real", math.radians(-12.0)),
                              ("plant.fault_time", "Real", 4.0)]:
        ps.parameters.append(Parameter(name=name, type=kind, value=str(value)))
    res = simulate_ssp(ssp, stop_time=T_END, step_size=1e-3, parameter_set=ps)
    t = res["time"] + 1e-3
    assert not flags(res)[(t > T_SETTLE) & (t < 4.0)].any()
    assert res["fd.fault"][-1] == 5
    assert 4.0 <= res["fd.t_fault"][-1] <= 4.3

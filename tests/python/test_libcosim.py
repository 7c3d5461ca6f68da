"""ManipulatorPlant.fmu and ManipulatorFD.fmu coupled by libcosim (python/manipulator_fd/libcosim.py,
where the differences from FMPy are listed): a second co-simulation engine, independent of FMPy
and of this project, which initializes the FMUs before it connects them, gives the master's
numbers bit for bit on the paper's 12 experiments (the FD starts again from the first q_meas it
steps on, more than 0.05 rad from the zeros it was initialized with)."""

import numpy as np
import pytest

from manipulator_fd.libcosim import run
from manipulator_fd.master import simulate
from manipulator_fd.scenarios import LAWS, PAPER

CASES = [(sc, law) for law in LAWS for sc in PAPER]

@pytest.mark.parametrize("scenario,law", CASES, ids=[f"{s.name}-{law}" for s, law in CASES])
def test_libcosim_reproduces_the_diagnosis(plant_fmu, fd_fmu, scenario, law):
    res = run(plant_fmu, fd_fmu, scenario.plant, LAWS[law], scenario.t_end)
    ref = simulate(plant_fmu, fd_fmu, scenario.t_end, plant_params=scenario.plant, fd_params={"law": LAWS[law]})
    np.testing.assert_allclose(res["time"], ref.t[1:], rtol=0, atol=1e-12)
    assert (res["fault"][res["time"] < scenario.t_fault] == 0).all(), "an alarm before the fault"
    assert res["fault"][-1] == scenario.code
    assert scenario.t_fault <= res["t_fault"][-1] <= scenario.t_fault + 0.3
    # The same start, the same coupling: every output the master's, bit for bit.
    for name in ("fault", "t_fault", "dtau_hat[1]", "dtau_hat[2]", "dtau_hat[3]"):
        np.testing.assert_array_equal(res[name], ref[name][1:], err_msg=name)
    if scenario.kind == "actuator":
        last = res["time"] > scenario.t_end - 1.0
        estimate = np.mean(res[f"dtau_hat[{scenario.joint}]"][last])
        assert abs(estimate - scenario.value) <= 0.1 * abs(scenario.value)

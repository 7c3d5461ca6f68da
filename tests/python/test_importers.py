"""Every importer gets the same diagnosis: the paper's 12 experiments and the fault-free run of
both laws, coupled in the initialization orders of the project's master, OMSimulator, an
importer that starts the FD from zeros, libcosim, FMPy's SSP runner and fmusim (importer_orders.py).

The FD starts its observers again from q̄ when it jumps (from its initial value at the first step) within
t_settle, so what it was given at initialization cannot matter: the same latched code, no
residual before the onset, t_fault within 2 ms and Δτ̂ over the last second within 1 % of the
fault's size (1 % of T_tau on a healthy joint).

The SSP runner is the exception by construction: its FD steps once on zeros and restarts 1 ms
later than the others, from q̄(1 ms) instead of q̄(0). The suboptimal law's detection time is
sensitive to its start (its chattering phase): measured with the master, 12 starts within
±10 µrad of q_offset[2] spread t_fault over 20 ms (actuator 1 +70 N.m at 2.6 s), 16 ms (the
paper's actuator 1) and 4 ms (actuator 2); so the SSP runner's t_fault is allowed 25 ms
(measured: at most 17 ms; ≤ 1 ms with super-twisting)."""

import numpy as np
import pytest
from fmpy import read_model_description

from importer_orders import ORDERS, couple
from manipulator_fd.scenarios import LAWS, PAPER, actuator, fault_free, sensor

CASES = PAPER + [fault_free()]
#: Not tuned on: other sizes, signs and onsets, another noise draw and a plant 3 % heavier
#: than the FD's model. Only the agreement of the orders is asserted on them (not whether the
#: default thresholds isolate them right).
HELD_OUT = [
    actuator(1, +70.0, t_fault=2.6, noise_seed=7),
    actuator(3, +4.0, t_fault=5.3),
    sensor(2, +6.0, t_fault=3.1, **{"m[2]": 20.6}),
    fault_free(t_end=8.0, noise_seed=11, **{"m[1]": 30.9, "m[2]": 20.6}),
]
T_FAULT_TOL = {"ssp": 25e-3}


@pytest.fixture(scope="module")
def t_tau(fd_fmu):
    """The FD's actuator thresholds T_tau [N.m], the scale of "1 %" on a healthy joint."""
    start = {v.name: v.start for v in read_model_description(fd_fmu).modelVariables}
    return np.array([float(start[f"T_tau[{j}]"]) for j in (1, 2, 3)])


@pytest.fixture(scope="module")
def verdicts(plant_fmu, fd_fmu):
    """(law, case name) -> {order: Verdict}; one run per order, shared by the tests."""
    out = {}
    for law_name, law in LAWS.items():
        for case in CASES + HELD_OUT:
            out[law_name, case.name] = {
                order: couple(order, plant_fmu, fd_fmu, case.t_end, case.plant, {"law": law})
                for order in ORDERS
            }
    return out


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_every_initialization_order_gives_the_masters_diagnosis(verdicts, t_tau, law, case):
    runs = verdicts[law, case.name]
    ref = runs["master"]
    assert ref.code == case.code, f"master: {ref}"
    assert ref.t_first_flag >= case.t_fault, f"master: false alarm at {ref.t_first_flag}"
    scale = t_tau.copy()
    if case.kind == "actuator":
        scale[case.joint - 1] = abs(case.value)
    for order, v in runs.items():
        assert v.code == ref.code, f"{order}: code {v.code}, master {ref.code}"
        # The same codes in the same order (not only the last: sensor 1 latched first and
        # replaced by actuator 1 later is another diagnosis for whoever reads it at the time).
        assert [c for _, c in v.changes] == [c for _, c in ref.changes], f"{order}: {v.changes} vs {ref.changes}"
        if ref.code != 0:
            tol = T_FAULT_TOL.get(order, 2e-3)
            assert abs(v.t_fault - ref.t_fault) <= tol + 1e-9, f"{order}: {v.t_fault} vs {ref.t_fault}"
        assert v.t_first_flag >= case.t_fault, f"{order}: a residual before the onset at {v.t_first_flag}"
        err = np.abs(v.dtau_hat_last_s - ref.dtau_hat_last_s)
        assert np.all(err <= 0.01 * scale), f"{order}: Δτ̂ {v.dtau_hat_last_s} vs {ref.dtau_hat_last_s}"


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("case", HELD_OUT, ids=lambda c: c.name)
def test_held_out_scenarios_give_one_diagnosis_in_every_order(verdicts, law, case):
    runs = verdicts[law, case.name]
    ref = runs["master"]
    for order, v in runs.items():
        assert [c for _, c in v.changes] == [c for _, c in ref.changes], f"{order}: {v.changes} vs {ref.changes}"
        if ref.code != 0:
            tol = T_FAULT_TOL.get(order, 2e-3)
            assert abs(v.t_fault - ref.t_fault) <= tol + 1e-9, f"{order}: {v.t_fault} vs {ref.t_fault}"
        assert (v.t_first_flag >= case.t_fault) == (ref.t_first_flag >= case.t_fault), order


def test_orders_that_set_the_same_inputs_at_the_first_step_are_bit_identical(verdicts):
    # Everything but the SSP runner steps the FD first on the plant's outputs at t = 0: the
    # start then depends on nothing else.
    for runs in verdicts.values():
        ref = runs["master"]
        for order in ("omsimulator", "zero_inputs", "initialize_first"):
            v = runs[order]
            assert (v.code, v.t_fault, v.changes) == (ref.code, ref.t_fault, ref.changes), order
            assert np.array_equal(v.dtau_hat_last_s, ref.dtau_hat_last_s), order

"""ManipulatorFD coupled with ManipulatorPlant through the project's FMPy master (1 ms steps):
the acceptance of the diagnoser against injected faults, read like the paper's experiments."""

import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from manipulator_fd.calibrate import fault_free_set
from manipulator_fd.master import simulate
from manipulator_fd.metrics import evaluate, fs, fs_ft_table
from manipulator_fd.scenarios import LAWS, PAPER, T_FAULT, actuator, sensor

T_SETTLE = 1.0  # the FMU's default t_settle
#: Detection delay bound of the issue; the filter (12) alone takes ~150 ms to reach 63 %.
MAX_DELAY = 0.3
#: The fault code of the paper's experiments within this of the onset [s] (issue 13's target).
MAX_CODE_DELAY = 0.15
#: Identification tolerance: |dtau_hat - dtau| <= 10 % of |dtau|, mean over the last second.
MAX_ID_ERROR = 0.10

FAULT_FREE = fault_free_set()


def test_the_fd_fmu_validates(fd_fmu):
    assert validate_fmu(fd_fmu) == []


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("case", FAULT_FREE, ids=[c[0] for c in FAULT_FREE])
def test_no_alarm_without_fault(plant_fmu, fd_fmu, law, case):
    """10 s fault-free with noise, nominal and with model error: no flag after t_settle."""
    _, plant = case
    run = simulate(plant_fmu, fd_fmu, 10.0, plant_params=plant, fd_params={"law": LAWS[law]})
    after = run.t > T_SETTLE
    for name in [f"r_tau[{j}]" for j in (1, 2, 3)] + [f"r_q[{j}]" for j in (1, 2, 3)]:
        assert not run[name][after].any(), f"{name} raised at t = {run.t[after][run[name][after]][0]:.3f} s"
    assert (run["fault"] == 0).all()


@pytest.fixture(scope="module")
def paper_runs(plant_fmu, fd_fmu):
    """The six experiments with both laws, run once for the tests below: {(law, name): run}."""
    return {
        (law, sc.name): simulate(plant_fmu, fd_fmu, sc.t_end, plant_params=sc.plant, fd_params={"law": code})
        for law, code in LAWS.items()
        for sc in PAPER
    }


def _cases():
    for law in LAWS:
        for sc in PAPER:
            yield pytest.param(law, sc, id=f"{sc.name}-{law}")


@pytest.mark.parametrize("law,scenario", list(_cases()))
def test_the_papers_experiments(paper_runs, law, scenario):
    run = paper_runs[(law, scenario.name)]
    o = evaluate(run, scenario, law, T_SETTLE)
    assert not o.false_alarm, "a residual was raised before the fault"
    assert o.fault == scenario.code, f"isolated as {o.fault}, injected {scenario.code}"
    assert 0.0 <= o.delay < MAX_DELAY, f"detected after {o.delay * 1e3:.0f} ms"
    # The code itself, not only t_fault, within 150 ms of the onset (latch rule 2: a unanimous
    # pattern latches t_confirm after the first flag).
    assert o.isolated_at - scenario.t_fault < MAX_CODE_DELAY, f"code after {(o.isolated_at - scenario.t_fault) * 1e3:.0f} ms"
    print(f"{scenario.name} {law}: detected after {o.delay * 1e3:.0f} ms, fault = {o.fault}")
    if scenario.kind == "actuator":
        assert o.dtau_error <= MAX_ID_ERROR, f"identification error {100 * o.dtau_error:.1f} %"


#: Faults outside the paper's set: other sizes (down to 2-3 x the thresholds), onset times, ramp
#: profiles and noise seeds. Minimum sizes that the defaults isolate: |dtau| > T_tau (42, 14.2,
#: 1.1 N.m), sensor steps of about 4, 5, 8 deg (crates/fd/src/defaults.rs, "What the defaults achieve").
OTHERS = [
    actuator(1, -80.0, 3.3, 6.3),
    actuator(1, +58.0, 2.654, 6.0, fault_profile=2, fault_ramp_time=0.56),
    actuator(2, +30.0, 2.7, 5.7, noise_seed=7),
    actuator(2, -31.3, 4.868, 7.9, fault_profile=2, fault_ramp_time=0.5),
    actuator(3, +3.0, 4.0, 7.0),
    actuator(3, -4.9, 3.771, 6.8, fault_profile=2, fault_ramp_time=0.41),
    sensor(1, -10.0, 5.384, 8.4),
    sensor(2, +6.0, 5.5, 8.5),
    sensor(2, -14.6, 5.158, 8.2, noise_seed=3),
    sensor(3, -15.0, 3.3, 6.3),
    # Ramps make no jump of q_meas; their start is a kink of its slope (q_kink, latch rule 1).
    sensor(1, +7.4, 4.67, 7.7, fault_profile=2, fault_ramp_time=0.49),
    sensor(3, +13.7, 3.21, 6.3, fault_profile=2, fault_ramp_time=0.29),
]


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("scenario", OTHERS, ids=[f"{s.name} at {s.t_fault} s{' ramp' if s.plant.get('fault_profile') == 2 else ''}" for s in OTHERS])
def test_faults_outside_the_papers_set(plant_fmu, fd_fmu, law, scenario):
    """Detected without an alarm before, isolated as the injected fault at the end of the run,
    with the first latched code from the detection episode of the fault."""
    run = simulate(plant_fmu, fd_fmu, scenario.t_end, plant_params=scenario.plant, fd_params={"law": LAWS[law]})
    o = evaluate(run, scenario, law, T_SETTLE)
    assert not o.false_alarm, "a residual was raised before the fault"
    assert o.fault == scenario.code, f"isolated as {o.fault}, injected {scenario.code}"
    ramp = scenario.plant.get("fault_ramp_time", 0.0)
    assert 0.0 <= o.delay < MAX_DELAY + ramp, f"detected after {o.delay * 1e3:.0f} ms"
    assert scenario.t_fault <= run["t_fault"][-1] < scenario.t_fault + MAX_DELAY + ramp


@pytest.mark.parametrize("law", LAWS)
def test_two_simultaneous_actuator_faults(plant_fmu, fd_fmu, law):
    """-50 N.m on actuator 1 (built-in) and -10 N.m on actuator 3 (the plant's dtau input) from
    t = 4 s, with actuator_faults_only: both flags, both estimates, fault = 7."""
    sc = actuator(1, -50.0)

    def second_fault(t, plant, fd):
        if t >= T_FAULT - 1e-9:
            plant.set_many({"dtau[3]": -10.0})

    run = simulate(plant_fmu, fd_fmu, sc.t_end, plant_params=sc.plant,
                   fd_params={"law": LAWS[law], "actuator_faults_only": True}, inputs=second_fault)
    assert run["fault"][-1] == 7
    last = run.t > sc.t_end - 1.0
    assert run["r_tau[1]"][-1] and run["r_tau[3]"][-1] and not run["r_tau[2]"][-1]
    assert np.mean(np.abs(run["dtau_hat[1]"][last] + 50.0)) <= 5.0
    assert np.mean(np.abs(run["dtau_hat[3]"][last] + 10.0)) <= 1.0


def test_fault_is_logged_under_log_fault(plant_fmu, fd_fmu):
    sc = PAPER[0]
    run = simulate(plant_fmu, fd_fmu, 5.0, plant_params=sc.plant, fd_params={"law": 1}, fd_logging=True)
    faults = [r.message for r in run.fd_log if r.category == "logFault"]
    assert any("isolated" in m and "fault = 1" in m for m in faults), faults


def test_reset_diagnosis_clears_the_latch(plant_fmu, fd_fmu):
    sc = actuator(1, -50.0, t_end=5.0)

    def reset_at_end(t, plant, fd):
        fd.set_many({"reset_diagnosis": t > 4.9})

    run = simulate(plant_fmu, fd_fmu, sc.t_end, plant_params=sc.plant, inputs=reset_at_end)
    assert run["fault"][int(4.8 / 1e-3)] == 1
    assert run["fault"][int(4.95 / 1e-3)] == 0


def test_a_nan_torque_is_rejected_and_the_diagnosis_carries_on(plant_fmu, fd_fmu):
    def nan_at_2s(t, plant, fd):
        if abs(t - 2.0) < 1e-9:
            fd.slave.setReal(fd.vrs(["tau[1]"]), [math.nan])  # status fmi2Warning: FMPy carries on

    ref = simulate(plant_fmu, fd_fmu, 3.0)
    run = simulate(plant_fmu, fd_fmu, 3.0, inputs=nan_at_2s)
    warnings = [r for r in run.fd_log if r.status == 1]
    assert any("tau[1] = NaN" in r.message and "t = 2" in r.message for r in warnings), warnings
    # The master sets tau again right after the hook, so nothing was lost: same results.
    assert np.array_equal(ref["dtau_hat[1]"], run["dtau_hat[1]"])


def test_fmu_state_round_trip_mid_run(plant_fmu, fd_fmu):
    from manipulator_fd.fmu import Fmu, vector

    plant = Fmu(plant_fmu, name="p").start({"fault_kind": 1, "fault_joint": 2, "fault_value": -20.0, "fault_time": 1.5})
    fd = Fmu(fd_fmu, name="f")
    fd.slave.instantiate(callbacks=fd._callbacks)
    fd.slave.setupExperiment(startTime=0.0)
    fd.slave.enterInitializationMode()
    io = vector("tau") + vector("q_meas")
    fd.slave.setReal(fd.vrs(io), plant.slave.getReal(plant.vrs(io)))
    fd.slave.exitInitializationMode()
    out = fd.vrs(vector("dtau_hat") + vector("q_hat"))

    def advance(k0, k1):
        rows = []
        for k in range(k0, k1):
            fd.slave.setReal(fd.vrs(io), plant.slave.getReal(plant.vrs(io)))
            plant.slave.doStep(k * 1e-3, 1e-3)
            fd.slave.doStep(k * 1e-3, 1e-3)
            rows.append(fd.slave.getReal(out))
        return np.array(rows)

    advance(0, 1000)
    sp, sf = plant.slave.getFMUstate(), fd.slave.getFMUstate()
    first = advance(1000, 2500)
    plant.slave.setFMUstate(sp)
    fd.slave.setFMUstate(sf)
    again = advance(1000, 2500)
    assert np.array_equal(first, again)
    data = fd.slave.serializeFMUstate(sf)
    plant.slave.setFMUstate(sp)
    fd.slave.setFMUstate(fd.slave.deSerializeFMUstate(data))
    assert np.array_equal(advance(1000, 2500), first)
    plant.close()
    fd.close()


def test_fs_and_ft_indices_in_the_layout_of_tables_iii_to_v(paper_runs):
    """FS (22) of each actuator experiment is positive (the fault is visible above the fault-free
    level, the paper's criterion); Tables IV/V are printed for both laws (run pytest -s)."""
    print("\nTable III: FS of the actuator FD (22) [N.m]\n" + f"{'':<16}{'suboptimal':>12}{'super-twisting':>16}")
    for sc in PAPER[:3]:
        cells = []
        for law in ("suboptimal", "super_twisting"):
            run = paper_runs[(law, sc.name)]
            after, before = fs(run[f"dtau_hat[{sc.joint}]"], run.t, sc.t_fault, T_SETTLE)
            assert after - before > 0, f"{sc.name} {law}: FS = {after:.2f} - {before:.2f}"
            cells.append(f"{after:.1f}-{before:.1f}={after - before:.1f}")
        print(f"FS(dtau_hat_{sc.joint}){'':<4}{cells[0]:>12}{cells[1]:>16}")
    for law in ("suboptimal", "super_twisting"):
        print(f"\nTable {'IV' if law == 'suboptimal' else 'V'} ({law}): FS/FT of the sensor FD (23)-(24) [rad/s2]")
        for sc in PAPER[3:]:
            table = fs_ft_table(paper_runs[(law, sc.name)], sc, T_SETTLE)
            print(f"  {sc.name}: " + " | ".join("  ".join(f"{c:>17}" for c in row) for row in table))

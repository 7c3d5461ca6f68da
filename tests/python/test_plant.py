"""ManipulatorPlant.fmu driven by FMPy as a user would: validation, a default run, an independent
check of the arm's dynamics, faults through parameters and inputs, several instances, FMU
states, and how the FMU reports bad calls.

Run `cargo build-fmu` first, then `python -m pytest tests/python/test_plant.py`.
"""

import math
from ctypes import c_double, c_uint

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error, fmi2OK, fmi2Warning
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from reference_arm import ReferenceArm

TS = 1e-3  # the plant's controller sample and default internal step [s]

#: Every output of the plant.
OUTPUTS = [f"{b}[{i}]" for b in ("tau", "q_meas", "q", "qd", "q_ref", "dtau_applied", "dq_applied")
           for i in (1, 2, 3)]

#: The sensor model off: the measurement is q + dq_applied exactly.
EXACT_SENSOR = {
    **{f"noise_std[{i}]": 0.0 for i in (1, 2, 3)},
    **{f"quant_step[{i}]": 0.0 for i in (1, 2, 3)},
}


def names(*bases):
    return [f"{b}[{i}]" for b in bases for i in (1, 2, 3)]


def vec(result, base):
    """The three columns base[1..3] of a result as an (n, 3) array."""
    return np.column_stack([result[f"{base}[{i}]"] for i in (1, 2, 3)])


def sample_index(time):
    """Sample number k of each output time t = k * 1 ms."""
    return np.rint(np.asarray(time) / TS).astype(int)


def simulate(plant_fmu, stop_time, outputs, **kwargs):
    """simulate_fmu with one output row per 1 ms sample."""
    return simulate_fmu(plant_fmu, stop_time=stop_time, output_interval=TS, output=outputs,
                        **kwargs)


def initialize(fmu, md, values=(), start_time=0.0):
    """setupExperiment, parameters by name (typed as in the model description), initialization."""
    var = {v.name: v for v in md.modelVariables}
    fmu.setupExperiment(startTime=start_time)
    for name, x in dict(values).items():
        v = var[name]
        if v.type == "Real":
            fmu.setReal([v.valueReference], [x])
        elif v.type == "Boolean":
            fmu.setBoolean([v.valueReference], [x])
        else:  # Integer, Enumeration
            fmu.setInteger([v.valueReference], [x])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()


def run(fmu, vrs, t0, t1, h=TS):
    """doStep from t0 to t1 on steps of h; the values of `vrs` after each step, one row per step."""
    n0, n1 = round(t0 / h), round(t1 / h)
    rows = []
    for k in range(n0, n1):
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        rows.append(fmu.getReal(vrs))
    return np.array(rows)


def bitwise_equal(a, b):
    a, b = np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


# ---- the FMU as a file -------------------------------------------------------------------------


def test_validate_fmu(plant_fmu):
    problems = validate_fmu(plant_fmu)
    assert problems == [], "\n".join(problems)


# ---- a default run -----------------------------------------------------------------------------


def test_default_run_tracks_the_reference(plant_fmu):
    result = simulate(plant_fmu, 3.0, OUTPUTS)
    assert len(result) == 3001
    for name in result.dtype.names:
        assert np.all(np.isfinite(result[name])), name
    error = np.abs(vec(result, "q") - vec(result, "q_ref"))
    # The PD (about 4 Hz closed-loop bandwidth, no integral action, no acceleration feed-forward)
    # lags the sine reference by about (B_ii qdd_ref + Fv_i qd_ref + Fc_i) / Kp_i:
    # (49 * 0.99 + 30 * 0.63 + 10) / 20000 = 0.004, (7.2 * 2.4 + 10 * 1.1 + 5) / 4000 = 0.008,
    # (0.2 * 5.9 + 1 * 1.9 + 0.5) / 150 = 0.024 rad. Measured after the smooth start (t >= 1.25 s):
    # 0.0033, 0.0080, 0.0223 rad; over the whole run, the start included (the fade-in's s' peaks
    # at 1.875 / t_ramp at t = 0.5 s): 0.0092, 0.0183, 0.0406 rad.
    after_start = result["time"] >= 1.25
    assert np.all(error[after_start].max(axis=0) < [0.005, 0.010, 0.030])
    assert np.all(error.max(axis=0) < [0.015, 0.030, 0.060])
    # The commanded torques stay inside the motor limits (no saturation in the default run).
    assert np.all(np.abs(vec(result, "tau")).max(axis=0) < [1825.0, 528.0, 71.0])


# ---- the arm's dynamics against an independent model -------------------------------------------


@pytest.fixture(scope="module")
def free_motion(plant_fmu, plant_md):
    """The arm falling under gravity (external controller, tau_ext = 0, exact sensor) for 2 s,
    from the FMU at internal steps of 1 ms and 0.1 ms and from the sympy model with DOP853."""
    params = {v.name: float(v.start) for v in plant_md.modelVariables
              if v.causality == "parameter" and v.type == "Real"}
    arm = ReferenceArm(params)
    q0 = np.array([params[f"q_offset[{i}]"] for i in (1, 2, 3)])  # the reference at t = 0
    out = names("q", "qd")
    fmu_runs = {}
    for h in (1e-3, 1e-4):
        start = {"controller": 2, "internal_step": h, **EXACT_SENSOR}
        r = simulate(plant_fmu, 2.0, out, start_values=start)
        fmu_runs[h] = (r["time"], np.column_stack([r[n] for n in out]))
    t = fmu_runs[1e-3][0]
    # rtol = 1e-13: at rtol = 1e-11 the reference's own error (2.5e-11 in q) would hide the RK4
    # error at 0.1 ms (1.9e-12).
    sol = solve_ivp(arm.rhs(), (0.0, 2.0), np.concatenate([q0, np.zeros(3)]), method="DOP853",
                    rtol=1e-13, atol=1e-14, t_eval=t)
    assert sol.success, sol.message
    return fmu_runs, sol.y.T


def test_free_motion_matches_the_lagrangian_model(free_motion):
    runs, reference = free_motion
    _, x = runs[1e-3]
    # A real test of the dynamics: the arm swings far (q1 from 0.3 to -1.77 rad, |qd1| up to
    # 3.5 rad/s).
    assert np.ptp(reference[:, 0]) > 1.5
    err = np.abs(x - reference).max(axis=0)
    # Classical RK4 on h = 1 ms: measured 1.94e-8 rad in q, 2.1e-7 rad/s in qd.
    assert err[:3].max() < 5e-8, err
    assert err[3:].max() < 5e-7, err


def test_rk4_error_shrinks_by_ten_thousand_at_a_tenth_of_the_step(free_motion):
    runs, reference = free_motion
    e3 = np.abs(runs[1e-3][1] - reference).max(axis=0)
    e4 = np.abs(runs[1e-4][1] - reference).max(axis=0)
    # Fourth order: 10^4 smaller. Measured 1.86e-12 rad in q (ratio 1.04e4), 1.82e-11 rad/s in qd
    # (ratio 1.16e4).
    assert e4[:3].max() < 5e-12 and e4[3:].max() < 5e-11, e4
    ratio_q, ratio_qd = e3[:3].max() / e4[:3].max(), e3[3:].max() / e4[3:].max()
    assert 3e3 < ratio_q < 3e4 and 3e3 < ratio_qd < 3e4, (ratio_q, ratio_qd)


# ---- faults ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kind, joint, value, output",
    [(2, 2, 0.1, "dq_applied"), (1, 3, -10.0, "dtau_applied")],
    ids=["sensor fault joint 2 +0.1 rad", "actuator fault joint 3 -10 N.m"],
)
def test_a_builtin_fault_appears_at_fault_time(plant_fmu, kind, joint, value, output):
    start = {"fault_kind": kind, "fault_joint": joint, "fault_value": value, "fault_time": 0.5,
             **EXACT_SENSOR}
    result = simulate(plant_fmu, 1.0, names("dtau_applied", "dq_applied", "q", "q_meas"),
                      start_values=start)
    k = sample_index(result["time"])
    expected = np.zeros((len(k), 3))
    expected[k >= 500, joint - 1] = value
    other = "dtau_applied" if output == "dq_applied" else "dq_applied"
    assert bitwise_equal(vec(result, output), expected)
    assert bitwise_equal(vec(result, other), np.zeros((len(k), 3)))
    # Noise and quantisation off: q_meas = q + dq_applied to the last bit. (q_meas - q == dq_applied
    # is not an identity of floating-point arithmetic: it is off by up to an ulp of q.)
    assert bitwise_equal(vec(result, "q_meas"), vec(result, "q") + vec(result, "dq_applied"))


@pytest.mark.parametrize(
    "fault_time",
    [0.5, 0.3, 1.1, 1.026],
)
def test_the_onset_is_the_first_sample_at_or_after_fault_time(plant_fmu, fault_time):
    start = {"fault_kind": 1, "fault_joint": 1, "fault_value": -50.0, "fault_time": fault_time}
    result = simulate(plant_fmu, 1.2, ["dtau_applied[1]"], start_values=start)
    k = sample_index(result["time"])
    first = k[result["dtau_applied[1]"] != 0][0]
    expected = math.ceil(round(fault_time / TS, 9))
    assert first == expected, f"fault from {first} ms on, fault_time = {fault_time} s"


def test_a_ramp_fault(plant_fmu):
    start = {"fault_kind": 1, "fault_joint": 1, "fault_value": -50.0, "fault_time": 0.5,
             "fault_profile": 2, "fault_ramp_time": 0.5}
    result = simulate(plant_fmu, 1.5, ["dtau_applied[1]"], start_values=start)
    at = dict(zip(sample_index(result["time"]), result["dtau_applied[1]"]))
    # 0 until 0.5 s, linear to -50 N.m at 1.0 s, then held.
    for ms, value in [(499, 0.0), (500, 0.0), (600, -10.0), (750, -25.0), (1000, -50.0), (1400, -50.0)]:
        assert at[ms] == pytest.approx(value, abs=1e-9), ms


def test_an_intermittent_fault(plant_fmu):
    start = {"fault_kind": 2, "fault_joint": 3, "fault_value": 0.05, "fault_time": 0.5,
             "fault_profile": 3, "fault_period": 0.2, "fault_on_time": 0.05, "fault_duration": 1.0}
    result = simulate(plant_fmu, 2.0, names("dq_applied"), start_values=start)
    at = dict(zip(sample_index(result["time"]), result["dq_applied[3]"]))
    # On for 50 ms in every 200 ms from 0.5 s, for 1 s; values away from the switching instants.
    for ms, value in [(490, 0.0), (510, 0.05), (540, 0.05), (560, 0.0), (690, 0.0), (720, 0.05),
                      (800, 0.0), (1310, 0.05), (1400, 0.0), (1510, 0.0), (1720, 0.0)]:
        assert at[ms] == value, ms
    assert np.all(vec(result, "dq_applied")[:, :2] == 0.0)


def test_an_intermittent_fault_is_on_for_exactly_on_time_in_every_period(plant_fmu):
    start = {"fault_kind": 2, "fault_joint": 3, "fault_value": 0.05, "fault_time": 0.5,
             "fault_profile": 3, "fault_period": 0.2, "fault_on_time": 0.05}
    result = simulate(plant_fmu, 3.0, ["dq_applied[3]"], start_values=start)
    k = sample_index(result["time"])
    on = set(k[result["dq_applied[3]"] != 0])
    expected = {500 + 200 * p + j for p in range(13) for j in range(50) if 500 + 200 * p + j <= 3000}
    assert on == expected, f"late: {sorted(expected - on)[:5]}, extra: {sorted(on - expected)[:5]}"


def test_faults_through_the_inputs_add_to_the_builtin_one(plant_fmu):
    # Built-in: -10 N.m on actuator 3 from 0.5 s. Inputs: +4 N.m on actuator 3 and +0.02 rad on
    # sensor 1 from 1.0 s (a step: two rows at t = 1.0).
    inputs = names("dtau", "dq", "tau_ext")
    signals = np.zeros(4, dtype=[("time", float)] + [(n, float) for n in inputs])
    signals["time"] = [0.0, 1.0, 1.0, 2.0]
    signals["dtau[3]"][2:] = 4.0
    signals["dq[1]"][2:] = 0.02
    start = {"fault_kind": 1, "fault_joint": 3, "fault_value": -10.0, "fault_time": 0.5,
             **EXACT_SENSOR}
    outputs = names("dtau_applied", "dq_applied", "q", "q_meas", "dtau", "dq")
    result = simulate(plant_fmu, 1.5, outputs, start_values=start, input=signals)
    k = sample_index(result["time"])
    dtau, dq = vec(result, "dtau_applied"), vec(result, "dq_applied")
    # An input set at the communication point t = 1.0 s acts on the arm from 1.0 s on; the output
    # dtau_applied at 1.0 s was read before the master set it, so it shows the new sum from the
    # next output on. The built-in fault, a function of time, is in the output at 0.5 s itself.
    assert np.all(dtau[(k >= 500) & (k <= 1000), 2] == -10.0)
    assert np.allclose(dtau[k > 1000, 2], -6.0, rtol=0, atol=1e-14)
    assert np.all(dq[k <= 1000] == 0.0)
    assert np.allclose(dq[k > 1000, 0], 0.02, rtol=0, atol=1e-15)
    assert np.all(dtau[:, :2] == 0.0) and np.all(dq[:, 1:] == 0.0)
    # Exactly: the recorded input (read after the step, so the value FMPy set before it) plus the
    # built-in fault. (FMPy's linear interpolation of the table gives 0.02 to within an ulp.)
    builtin = np.where(k >= 500, -10.0, 0.0)
    assert bitwise_equal(dtau[:, 2], vec(result, "dtau")[:, 2] + builtin)
    assert bitwise_equal(dq, vec(result, "dq"))
    assert bitwise_equal(vec(result, "q_meas"), vec(result, "q") + dq)


# ---- instances and FMU states ------------------------------------------------------------------

OTHER = {"fault_kind": 1, "fault_joint": 1, "fault_value": -50.0, "fault_time": 0.2,
         "noise_seed": 7, "q_amp[2]": 0.3, "ctrl_Kp[3]": 200.0}


def test_two_instances_share_nothing(new_plant, plant_md, vr):
    vrs = [vr[n] for n in OUTPUTS]
    alone = []
    for i, values in enumerate([{}, OTHER]):
        fmu, _ = new_plant(f"alone{i}")
        initialize(fmu, plant_md, values)
        alone.append(run(fmu, vrs, 0.0, 1.0))
    assert not np.array_equal(alone[0], alone[1])

    a, _ = new_plant("a")
    b, _ = new_plant("b")
    initialize(a, plant_md)
    initialize(b, plant_md, OTHER)
    rows_a, rows_b = [], []
    for k in range(1000):
        a.doStep(currentCommunicationPoint=k * TS, communicationStepSize=TS)
        b.doStep(currentCommunicationPoint=k * TS, communicationStepSize=TS)
        rows_b.append(b.getReal(vrs))
        rows_a.append(a.getReal(vrs))
    assert bitwise_equal(rows_a, alone[0])
    assert bitwise_equal(rows_b, alone[1])


def test_get_and_set_fmu_state_replays_bit_exactly(new_plant, plant_md, vr):
    vrs = [vr[n] for n in OUTPUTS]
    fmu, _ = new_plant()
    initialize(fmu, plant_md,
               {"fault_kind": 2, "fault_joint": 2, "fault_value": 0.01, "fault_time": 1.5})
    run(fmu, vrs, 0.0, 1.0)
    state = fmu.getFMUstate()
    first = run(fmu, vrs, 1.0, 2.0)
    fmu.setFMUstate(state)
    again = run(fmu, vrs, 1.0, 2.0)
    # Noise on (default): the generator's state is part of the FMU state.
    assert bitwise_equal(first, again)

    # Serialized, into a new instance that was never initialized.
    data = fmu.serializeFMUstate(state)
    fmu.freeFMUstate(state)
    other, _ = new_plant("restored")
    restored = other.deSerializeFMUstate(data)
    other.setFMUstate(restored)
    other.freeFMUstate(restored)
    assert bitwise_equal(run(other, vrs, 1.0, 2.0), first)


# ---- how the FMU reports bad calls -------------------------------------------------------------


def test_a_nan_input_is_a_warning_and_the_last_value_is_held(new_plant, plant_md, vr):
    fmu, log = new_plant()
    initialize(fmu, plant_md)
    fmu.setReal([vr["dtau[1]"]], [5.0])
    run(fmu, [], 0.0, 0.1)
    # FMPy raises only on fmi2Error and fmi2Fatal; call the C function to see the warning status.
    status = fmu.fmi2SetReal(fmu.component, (c_uint * 1)(vr["dtau[1]"]), 1, (c_double * 1)(math.nan))
    assert status == fmi2Warning
    (warning,) = [m for m in log.messages if m[0] == fmi2Warning]
    assert warning[1] == "logStatusWarning"
    assert "dtau[1]" in warning[2] and "t = 0.1" in warning[2], warning
    # The instance carries on with the last valid value.
    rows = run(fmu, [vr["dtau_applied[1]"], vr["q[1]"]], 0.1, 0.2)
    assert np.all(rows[:, 0] == 5.0) and np.all(np.isfinite(rows))


def test_an_unknown_value_reference_is_an_error_naming_it(new_plant, plant_md):
    fmu, log = new_plant()
    initialize(fmu, plant_md)
    with pytest.raises(FMICallException) as e:
        fmu.getReal([10_000])
    assert e.value.status == fmi2Error
    status, category, message = log.messages[-1]
    assert (status, category) == (fmi2Error, "logStatusError")
    assert "fmi2GetReal" in message and "10000" in message, message


def test_setting_a_fixed_parameter_after_initialization_is_an_error_naming_it(new_plant, plant_md, vr):
    fmu, log = new_plant()
    initialize(fmu, plant_md)
    with pytest.raises(FMICallException) as e:
        fmu.setReal([vr["m[1]"]], [25.0])
    assert e.value.status == fmi2Error
    status, _, message = log.messages[-1]
    assert status == fmi2Error
    assert "fmi2SetReal" in message and "m[1]" in message and "StepComplete" in message, message
    # The value was not applied.
    assert fmu.getReal([vr["m[1]"]]) == [30.0]


def test_debug_logging_reports_the_initialization(new_plant, plant_md):
    fmu, log = new_plant(logging_on=True)
    initialize(fmu, plant_md)
    events = [m for s, c, m in log.messages if c == "logEvents"]
    assert any("plant initialized at q = [0.3, -0.6, 0.5]" in m for m in events), events
    assert all(s == fmi2OK for s, _, _ in log.messages)

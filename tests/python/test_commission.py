"""Commissioning (python/manipulator_fd/commission.py): the replay equals the coupled run, the
thresholds are the margin times the replayed fault-free maxima, and the FD commissioned on 60 s of
trajectory = 2 of a drawn +-20 % plant diagnoses that plant on the default trajectory: no alarm
fault-free, an actuator-2 step of 8 N.m (0.4 x the paper's) and a sensor-1 step of 3 degrees
detected and isolated."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from manipulator_fd import cli
from manipulator_fd import commission as com
from manipulator_fd import identify as idf
from manipulator_fd.calibrate import residual_maxima
from manipulator_fd.master import replay, simulate

ROOT = Path(__file__).resolve().parents[2]
T_SETTLE = 1.0
#: The diagnosis runs start their residuals at 1.5 s, past the default trajectory's fade-in over
#: t_ramp = 1 s. The plant's cosine fade-in before commit 1f420c3 stepped the reference's
#: acceleration at 1 s, a transient the excitation log has not got (with fixed thresholds set by
#: the suboptimal law's floor it raised r_tau2 for 5 samples at 1.044 s; reports/threshold-mode-momentum-68bdd30.md,
#: "t_settle = 1 s"); the quintic fade-in has no step, and the tests keep the margin.
T_DIAGNOSE = 1.5
THRESHOLDS = [f"T_{x}[{i}]" for x in ("tau", "q", "kink") for i in (1, 2, 3)]
#: The FMU's default thresholds, calibrated for the nominal model with +-10 % errors.
DEFAULT_T_TAU = [40.94, 14.20, 1.09]


@pytest.mark.timeout(120)
def test_the_replay_of_a_coupled_runs_inputs_gives_the_same_diagnosis(plant_fmu, fd_fmu):
    run = simulate(plant_fmu, fd_fmu, 3.0, plant_params={"fault_kind": 1, "fault_joint": 2, "fault_value": -20,
                                                         "fault_time": 2.0}, fd_params={"law": 2})
    again = replay(fd_fmu, run.stack("tau"), run.stack("q_meas"), {"law": 2})
    assert np.array_equal(again.t, run.t)
    for name in ("dtau_hat[1]", "dtau_hat[2]", "rho[1,3]", "rho[3,2]", "fault", "t_fault", "r_tau[2]"):
        assert np.array_equal(again[name], run[name]), name
    assert run["fault"][-1] != 0


@pytest.fixture(scope="module")
def commissioned(excitation_log, fd_fmu):
    """(FD start values, Identification, residual maxima per law) of the drawn plant, both laws,
    fixed thresholds (threshold mode 2: test_threshold_mode.py), on the log alone (noise margin 1:
    the thresholds are margin (x FIXED_HEADROOM for T_tau) x the maxima of one replay)."""
    return com.commission(idf.read_log(excitation_log), fd_fmu, mode=1, noise_margin=1.0)


@pytest.fixture(scope="module")
def deployed(excitation_log, fd_fmu):
    """What `commission` writes by default (fixed thresholds x FIXED_HEADROOM 2.0, noise margin 2,
    both laws' refinements): the start values the diagnosis tests run with. `commissioned` (noise
    margin 1: one replay) is for the arithmetic: since the suboptimal pre-filter, thresholds of the
    log alone leave that law no room on the default trajectory (the filter lowers its floor on the
    excitation log, T_tau1 3.5 -> 1.7 N.m at headroom 1, more than on the default trajectory, and
    r_tau2 rose for 35 samples in 20 s: measured)."""
    return com.commission(idf.read_log(excitation_log), fd_fmu)[0]


@pytest.mark.timeout(120)
def test_the_output_is_the_identified_model_and_margin_times_the_replayed_maxima(commissioned, excitation_log):
    out, result, maxima = commissioned
    assert set(out) == set(idf.MODEL_NAMES) | set(THRESHOLDS) | set(com.SAMPLING)
    assert {k: out[k] for k in idf.MODEL_NAMES} == result.fd_params
    assert {k: out[k] for k in com.SAMPLING} == {"st_extrapolate_q": True, "st_chatter_cutoff": 30.0,
                                                 "st_velocity_cutoff": 0.5, "so_chatter_cutoff": 15.0}
    tau = np.max([m[0] for m in maxima.values()], axis=0)
    rho = np.max([m[1] for m in maxima.values()], axis=0)
    assert [out[f"T_tau[{i}]"] for i in (1, 2, 3)] == pytest.approx(com.MARGIN * com.FIXED_HEADROOM * tau, rel=1e-12)
    assert [out[f"T_q[{i}]"] for i in (1, 2, 3)] == pytest.approx(com.MARGIN * rho, rel=1e-12)
    assert set(maxima) == {"super_twisting", "suboptimal"}
    # T_kink from what the identified model and the noise leave of q_meas: 3 x the largest
    # kink statistic, a slope change of a few mrad/s (measured 2.5e-6-1.1e-5 rad per sample).
    log = idf.read_log(excitation_log)
    s = com.kink_statistic(log.tau, log.q_meas, result.fd_params)[1000:].max(axis=0)
    assert np.all((1e-7 < s) & (s < 3e-5))
    assert [out[f"T_kink[{i}]"] for i in (1, 2, 3)] == pytest.approx(com.KINK_MARGIN * s, rel=1e-12)
    # The identified model takes the model error out of the floor: T_tau well below the defaults
    # even with FIXED_HEADROOM (measured 3.5, 0.92, 0.33 N.m).
    assert np.all(np.array([out[f"T_tau[{i}]"] for i in (1, 2, 3)]) < 0.6 * np.array(DEFAULT_T_TAU))


@pytest.mark.timeout(120)
def test_t_kink_holds_at_the_noise_margin(deployed, excitation_log):
    """A run's first kink opens an episode (crates/fd/src/latch/evidence.rs), so a kink of the noise
    alone is a false alarm: T_kink covers the log replayed with its noise x NOISE_MARGIN, as T_tau
    and T_q do. Set on the log alone it let a run of 600 s at noise x 2 latch sensor 3 (drawn
    plant 36)."""
    log = idf.read_log(excitation_log)
    model = {k: deployed[k] for k in idf.MODEL_NAMES}
    s = [com.kink_statistic(lg.tau, lg.q_meas, model)[1000:].max(axis=0)
         for lg in (log, com.noisier(log, com.NOISE_MARGIN))]
    # The noisier replay sets T_kink on some joint, else this test could not fail (measured: on
    # every joint, 1.9-2.4 x the log's).
    assert np.any(s[1] > 1.2 * s[0])
    assert [deployed[f"T_kink[{i}]"] for i in (1, 2, 3)] == pytest.approx(com.KINK_MARGIN * np.maximum(*s), rel=1e-12)


@pytest.mark.timeout(60)
def test_the_fd_kinks_where_the_commissioned_kink_statistic_exceeds_t_kink(commissioned, excitation_log, fd_fmu):
    """The log with a sensor-2 ramp of 0.02 rad/s added from 20 s (not what the plant would have
    done, but the kink test reads q_meas and τ only), replayed into the FD: q_kink[j] is raised
    exactly where commission's statistic exceeds T_kink[j], kink.WA = 25 samples (and one step)
    later, and at the ramp's start."""
    out = commissioned[0]
    log = idf.read_log(excitation_log)
    q = log.q_meas.copy()
    k0 = 20000
    q[k0:, 1] += 0.02 * idf.TS * np.arange(len(q) - k0)
    t_kink = np.array([out[f"T_kink[{j}]"] for j in (1, 2, 3)])
    expected = com.kink_statistic(log.tau, q, out) > t_kink
    expected[:999] = False  # centres before t_settle (the sample ending at it is the first): held
    kinks = [f"q_kink[{j}]" for j in (1, 2, 3)]
    run = replay(fd_fmu, log.tau, q, out, booleans=kinks)
    got = np.column_stack([run[k] for k in kinks])
    lag = com.KINK_WA + 1
    assert np.array_equal(np.argwhere(got[lag:]), np.argwhere(expected[:-lag]))
    at = np.nonzero(expected[:, 1])[0]
    assert at.size and k0 <= at[0] <= k0 + 8, at


@pytest.mark.timeout(60)
def test_the_fds_kink_slope_with_a_probe_threshold_is_the_commissioned_kink_statistic(commissioned, excitation_log,
                                                                                      fd_fmu):
    """With T_kink = 1e-9 (its smallest value) the FD's kink_slope output carries the statistic of
    every sample, the one `arm calibrate` sets T_kink from: on the excitation log it is commission's
    Python statistic, kink.WA + 1 samples later, at the same samples and with the same values (to
    rounding: the two sum in different orders; measured 1e-8 relative at most)."""
    out = commissioned[0]
    log = idf.read_log(excitation_log)
    expected = com.kink_statistic(log.tau, log.q_meas, out)
    probe = {**out, **{f"T_kink[{j}]": 1e-9 for j in (1, 2, 3)}}
    run = replay(fd_fmu, log.tau, log.q_meas, probe)
    lag = com.KINK_WA + 1
    # The FD evaluates no kink whose centre sample ends before t_settle (1000 samples): its
    # decision, WA samples later, is held as well.
    got = np.abs(run.stack("kink_slope"))
    assert not got[:1000 + com.KINK_WA].any()
    got = got[1000 + com.KINK_WA:]
    expected = np.where(expected > 1e-9, expected, 0.0)[1000 + com.KINK_WA - lag:-lag]
    assert np.array_equal(got > 0, expected > 0)
    assert (got > 0).sum() > 1000
    assert np.allclose(got, expected, rtol=1e-6, atol=0.0)


@pytest.mark.timeout(60)
def test_the_noise_margin_replay_doubles_the_logs_sensor_noise(excitation_log):
    """With --noise-margin 2 the thresholds cover a second replay whose q_meas noise is twice the
    log's: the estimate reads the plant's noise std (5e-6 rad) from the log, and the noisier copy's
    noise is twice it (tolerances: the estimator's spread over 60 000 samples, ~0.5 %)."""
    log = idf.read_log(excitation_log)
    sigma = com.sensor_noise(log.q_meas)
    assert sigma == pytest.approx([5e-6] * 3, rel=0.05)
    noisier = com.noisier(log, 2.0)
    assert com.sensor_noise(noisier.q_meas) == pytest.approx(2.0 * sigma, rel=0.03)
    assert np.array_equal(noisier.tau, log.tau)


def diagnose(plant_fmu, fd_fmu, plant, fd_params, law, t_end, fault=None):
    return simulate(plant_fmu, fd_fmu, t_end, plant_params={**plant, **(fault or {})},
                    fd_params={**fd_params, "law": law, "t_settle": T_DIAGNOSE})


@pytest.mark.timeout(120)
@pytest.mark.parametrize("law", [1, 2], ids=["super_twisting", "suboptimal"])
def test_the_commissioned_fd_raises_no_alarm_fault_free_on_the_default_trajectory(plant_fmu, fd_fmu, drawn_plant,
                                                                                  deployed, law):
    run = diagnose(plant_fmu, fd_fmu, drawn_plant, deployed, law, 20.0)
    after = run.t > T_DIAGNOSE
    flags = np.column_stack([run[f"r_tau[{i}]"] for i in (1, 2, 3)] + [run[f"r_q[{i}]"] for i in (1, 2, 3)])
    assert not flags[after].any() and not run["fault"].any()
    _, rho = residual_maxima(run, T_DIAGNOSE)
    # Thresholds calibrated on the excitation hold on trajectory 1 with room (measured: |dtau_hat|
    # at most 0.07-0.42 of T_tau per joint, |rho| at most 0.78 of T_q).
    ratio = [np.max(np.abs(run[f"dtau_hat[{i}]"][after]) / run[f"T_tau_eff[{i}]"][after]) for i in (1, 2, 3)]
    print(f"law {law}: max |dtau_hat| / T_tau_eff {np.round(ratio, 2)}, max |rho| / T_q "
          f"{np.round(rho / np.array([deployed[f'T_q[{i}]'] for i in (1, 2, 3)]), 2)}")
    assert np.all(np.array(ratio) < 1 / 1.1)
    assert np.all(rho < np.array([deployed[f"T_q[{i}]"] for i in (1, 2, 3)]) / 1.1)


T_FAULT = 4.0
FAULTS = {
    "actuator 2 +8 N.m": ({"fault_kind": 1, "fault_joint": 2, "fault_value": 8.0, "fault_time": T_FAULT}, 2),
    "actuator 2 -8 N.m": ({"fault_kind": 1, "fault_joint": 2, "fault_value": -8.0, "fault_time": T_FAULT}, 2),
    "sensor 1 +3 deg": ({"fault_kind": 2, "fault_joint": 1, "fault_value": math.radians(3), "fault_time": T_FAULT}, 4),
    # A ramp makes no jump: isolated by the kink of its start (T_kink from the log's noise).
    "sensor 3 +11 deg ramp 1 s": ({"fault_kind": 2, "fault_joint": 3, "fault_value": math.radians(11), "fault_time": T_FAULT,
                                   "fault_profile": 2, "fault_ramp_time": 1.0}, 6),
    # 2 deg/s: a kink of 3.5e-5 rad, below the model-free test's reach (T_kink about 9e-5).
    "sensor 1 -2 deg ramp 1 s": ({"fault_kind": 2, "fault_joint": 1, "fault_value": math.radians(-2), "fault_time": T_FAULT,
                                  "fault_profile": 2, "fault_ramp_time": 1.0}, 4),
}


@pytest.fixture(scope="module")
def fault_runs(plant_fmu, fd_fmu, drawn_plant, deployed):
    runs = {}
    for law in (1, 2):
        for name, (fault, _) in FAULTS.items():
            runs[(law, name)] = diagnose(plant_fmu, fd_fmu, drawn_plant, deployed, law, 7.0, fault)
    return runs


@pytest.mark.timeout(120)
@pytest.mark.parametrize("law", [1, 2], ids=["super_twisting", "suboptimal"])
@pytest.mark.parametrize("name", list(FAULTS))
def test_the_commissioned_fd_detects_a_small_fault_without_false_alarm(fault_runs, law, name):
    run = fault_runs[(law, name)]
    before = (run.t > T_DIAGNOSE) & (run.t < T_FAULT)
    assert not run["fault"][before].any()
    latched = np.nonzero(run["fault"] != 0)[0]
    assert latched.size and run["fault"][-1] != 0, "not detected"
    # A ramp of the light link 3 may raise residuals only once its offset has grown (1.41-1.51 s
    # after its start before the kink of its start opened the episode; its code now comes with
    # that kink, 30-36 ms after the onset on drawn plants 1-5).
    late = 0.0 if "ramp" not in name else 0.3 + FAULTS[name][0]["fault_ramp_time"]
    assert T_FAULT <= run["t_fault"][-1] < T_FAULT + 0.3 + late
    assert run.t[latched[0]] < T_FAULT + 0.6 + late


@pytest.mark.timeout(120)
@pytest.mark.parametrize("law", [1, 2], ids=["super_twisting", "suboptimal"])
@pytest.mark.parametrize("name", list(FAULTS))
def test_the_commissioned_fd_isolates_a_small_fault(fault_runs, law, name):
    run, code = fault_runs[(law, name)], FAULTS[name][1]
    assert run["fault"][-1] == code
    if FAULTS[name][0]["fault_kind"] == 1:
        # Δτ̂ of the faulty joint within 5 % of the step over the last second (issue 13's target;
        # measured 0.1-0.6 % before the suboptimal pre-filter; both laws with their refinements).
        last = run.t > run.t[-1] - 1.0
        value = FAULTS[name][0]["fault_value"]
        error = abs(np.mean(run["dtau_hat[2]"][last]) - value) / abs(value)
        print(f"law {law} {name}: identification error {100 * error:.2f} %")
        assert error < 0.05


@pytest.mark.timeout(120)
def test_the_super_twisting_refinements_lower_the_commissioned_floor(commissioned, excitation_log, fd_fmu):
    """The excitation log replayed into the commissioned super-twisting FD with and without
    st_extrapolate_q, st_chatter_cutoff and st_velocity_cutoff: without them the floor after t_settle is the chattering
    of z2 and the velocity-dependent bias of a held q_meas (measured 6.3-8.7 N.m on joint 1 on
    +-20 % plants); with them it falls several-fold (measured here: printed)."""
    out = commissioned[0]
    log = idf.read_log(excitation_log)
    plain = {**out, "law": 1, "st_extrapolate_q": False, "st_chatter_cutoff": 0.0, "st_velocity_cutoff": 0.0}
    floor = {label: residual_maxima(replay(fd_fmu, log.tau, log.q_meas, params), T_SETTLE)[0]
             for label, params in (("paper", plain), ("refined", {**out, "law": 1}))}
    print(f"super-twisting, fault-free max |dtau_hat| on the log: {floor['paper']} -> {floor['refined']} N.m")
    assert np.all(floor["refined"] < 0.5 * floor["paper"])


@pytest.mark.timeout(120)
def test_the_suboptimal_refinement_lowers_the_commissioned_floor_at_the_reversals(commissioned, excitation_log,
                                                                                   fd_fmu):
    """The excitation log, with white noise added to q_meas (2 x the plant's default noise, as the
    targets' fault-free runs at noise x 2), replayed into the commissioned suboptimal FD with and
    without so_chatter_cutoff: without it B z2 wanders on the noise near the velocity reversals and
    the filter (12) lets a few per cent of that through (measured on joint 1 on +-20 % plants at
    noise x 2: 3.4-4.0 N.m over 120 s of the default trajectory); with it joint 1's floor falls by
    about a third or more (measured here: printed)."""
    out = commissioned[0]
    log = idf.read_log(excitation_log)
    noisy = log.q_meas + np.random.default_rng(7).normal(0.0, 2 * 5e-6, log.q_meas.shape)
    plain = {**out, "law": 2, "so_chatter_cutoff": 0.0}
    floor = {label: residual_maxima(replay(fd_fmu, log.tau, noisy, params), T_SETTLE)[0]
             for label, params in (("paper", plain), ("refined", {**out, "law": 2}))}
    print(f"suboptimal, fault-free max |dtau_hat| on the noisy log: {floor['paper']} -> {floor['refined']} N.m")
    assert floor["refined"][0] < 0.7 * floor["paper"][0]
    assert np.all(floor["refined"] < floor["paper"])


@pytest.mark.timeout(120)
def test_the_command_records_the_plant_and_writes_one_law(plant_fmu, fd_fmu, drawn_plant, tmp_path):
    (tmp_path / "plant.json").write_text(json.dumps(drawn_plant))
    log, out = tmp_path / "log.csv", tmp_path / "fd.json"
    cmd = [sys.executable, "-m", "manipulator_fd.commission", str(log), "--out", str(out), "--law", "1",
           "--fd", fd_fmu, "--plant", plant_fmu, "--plant-params", str(tmp_path / "plant.json"), "--duration", "15"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=110, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 0, p.stderr
    assert log.stat().st_size > 0 and "super_twisting" in p.stdout and "suboptimal" not in p.stdout
    values = json.loads(out.read_text())
    # The default threshold mode 1: fixed T_tau, no coefficients of mode 2 (the FD's default mode).
    assert values["law"] == 1 and set(values) == set(idf.MODEL_NAMES) | set(THRESHOLDS) | {"law"} | set(com.SAMPLING)
    # A log the identification refuses: exit status 2 and the reason, no file.
    p = subprocess.run(cmd[:4] + ["--out", str(tmp_path / "none.json"), "--fd", fd_fmu, "--plant", plant_fmu,
                                  "--duration", "5"], capture_output=True, text=True, timeout=110, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 2 and "too short" in p.stderr and not (tmp_path / "none.json").exists()


@pytest.mark.timeout(120)
def test_the_momentum_observer_is_commissioned_with_its_own_t_tau(commissioned, excitation_log, fd_fmu, tmp_path):
    """`commission --actuator-observer 2`: the log replayed with the generalized-momentum observer
    making Δτ̂; T_tau is margin x its fault-free maxima (not the UIO's), T_q the GOS's as with the
    UIO (the GOS does not depend on the actuator observer), and the file says actuator_observer 2."""
    out = tmp_path / "momentum.json"
    assert cli.main(["commission", str(excitation_log), "--out", str(out), "--fd", fd_fmu, "--law", "2",
                     "--threshold-mode", "1", "--actuator-observer", "2", "--noise-margin", "1"]) == 0
    values = json.loads(out.read_text())
    assert values["actuator_observer"] == 2 and values["law"] == 2
    log = idf.read_log(excitation_log)
    run = replay(fd_fmu, log.tau, log.q_meas, {**{k: values[k] for k in idf.MODEL_NAMES}, "actuator_observer": 2, "law": 2})
    tau, rho = residual_maxima(run, T_SETTLE)
    assert [values[f"T_tau[{i}]"] for i in (1, 2, 3)] == pytest.approx(com.MARGIN * com.FIXED_HEADROOM * tau, rel=1e-12)
    uio_tau, uio_rho = commissioned[2]["suboptimal"]
    assert not np.allclose(tau, uio_tau, rtol=0.05), (tau, uio_tau)
    assert [values[f"T_q[{i}]"] for i in (1, 2, 3)] == pytest.approx(com.MARGIN * uio_rho, rel=1e-9)


def test_the_fixed_threshold_covers_what_the_allowances_leave_and_the_sliding_floor():
    """T_tau from a replay, after t_settle: the larger of |dtau_hat| less T_tau_eff - T_tau (a slow
    joint's T_rev in threshold mode 2) and |dtau_hat| where the allowance is at most 5 % of its
    largest (the joint slides); without allowances it is max |dtau_hat|."""
    from manipulator_fd.master import Run

    t = np.arange(6) * 0.5
    dtau = {"dtau_hat[1]": [9.0, 0.2, -0.9, 0.3, 0.1, 0.0], "dtau_hat[2]": [0.0, 0.1, -0.4, 0.2, 0.0, 0.0],
            "dtau_hat[3]": [0.0, 0.09, -0.6, 0.02, 0.01, 0.0]}
    # Joint 1 reverses at t = 1 s (allowance 0.8), joint 2 has none, joint 3's covers its Δτ̂ but
    # where it slides (t >= 1.5 s).
    eff = {"T_tau_eff[1]": [1.0, 1.0, 1.8, 1.0, 1.0, 1.0], "T_tau_eff[2]": [0.5] * 6,
           "T_tau_eff[3]": [0.1, 0.2, 1.1, 0.102, 0.1, 0.1]}
    run = Run(t=t, signals={k: np.array(v) for k, v in {**dtau, **eff}.items()})
    assert com.fixed_part(run, 0.25, [1.0, 0.5, 0.1]) == pytest.approx([0.3, 0.4, 0.02])


def test_an_fd_that_is_not_there_or_no_fmu_is_refused_naming_it(excitation_log, tmp_path, capsys):
    out = tmp_path / "fd.json"
    assert cli.main(["commission", excitation_log, "--fd", str(tmp_path / "none.fmu"), "--out", str(out)]) == 2
    assert f"--fd {tmp_path / 'none.fmu'}: no such FMU" in capsys.readouterr().err
    (tmp_path / "text.fmu").write_text("not a zip")
    assert cli.main(["commission", excitation_log, "--fd", str(tmp_path / "text.fmu"), "--out", str(out)]) == 2
    assert "not an FMU FMPy can read (BadZipFile" in capsys.readouterr().err
    assert not out.exists()

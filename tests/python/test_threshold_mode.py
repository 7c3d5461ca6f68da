"""Threshold mode 2 of the FD (thresholds that follow the configuration) and its fit in
commissioning: T_tau_eff is T_tau plus the filtered c_g |g(q_bar)| of an independent model (the
identification's regressor), mode 1 keeps T_tau, and the fit bounds margin x |dtau_hat| with the
smallest mean threshold."""

import numpy as np
import pytest
from scipy.signal import lfilter

from manipulator_fd import commission as com
from manipulator_fd import identify as idf
from manipulator_fd.master import simulate

T_END = 4.0
C_G = np.array([0.1, 0.2, 0.4])


def filter_12(x, fd_fmu):
    a, b = com.fd_start(fd_fmu, "filter_a"), com.fd_start(fd_fmu, "filter_b")
    return lfilter([b], [1.0, -a, -a, -a, -a, -a], x, axis=0)


@pytest.mark.timeout(60)
def test_t_tau_eff_follows_the_gravity_torque(plant_fmu, fd_fmu):
    t_tau = np.array([com.fd_start(fd_fmu, f"T_tau[{i}]") for i in (1, 2, 3)])
    coeffs = {f"c_g[{i}]": float(C_G[i - 1]) for i in (1, 2, 3)}
    fixed = simulate(plant_fmu, fd_fmu, T_END, fd_params={"law": 2, **coeffs})
    moving = simulate(plant_fmu, fd_fmu, T_END, fd_params={"law": 2, "threshold_mode": 2, **coeffs})
    # Mode 1 ignores the coefficients.
    assert np.array_equal(fixed.stack("T_tau_eff"), np.tile(t_tau, (len(fixed.t), 1)))
    # Mode 2: the FD's sample k + 1 saw q_bar(t_k), held over its internal steps.
    q_bar = moving.stack("q_meas")[:-1]
    p = idf.nominal_model()
    zeros = np.zeros_like(q_bar)
    g = idf.regressor(q_bar, zeros, zeros, idf.vec(p, "l"), p["g"], p["coulomb_velocity"]) @ idf.base_parameters(p)
    expected = t_tau + filter_12(C_G * np.abs(g), fd_fmu)
    got = moving.stack("T_tau_eff")[1:]
    assert np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max()
    # It follows the load: joint 1 carries 100-300 N.m of gravity along the default trajectory.
    assert np.ptp(got[moving.t[1:] > 1.0, 0]) > 5.0
    # The threshold changes the residual, not the observers.
    assert np.array_equal(fixed["dtau_hat[1]"], moving["dtau_hat[1]"])
    assert np.array_equal(moving["r_tau[1]"][1:], np.abs(moving["dtau_hat[1]"][1:]) > got[:, 0])


def test_the_fit_recovers_an_envelope_and_bounds_every_sample():
    rng = np.random.default_rng(1)
    n = 4000
    features = np.abs(rng.normal(size=(n, 3, 3)))
    # |dtau| reaches 2 + 3 f_g exactly at some samples, stays below it elsewhere, on every joint.
    envelope = 2.0 + 3.0 * features[:, :, 0]
    dtau = envelope * np.where(rng.uniform(size=(n, 3)) < 0.3, 1.0, rng.uniform(size=(n, 3)))
    fit = com.configuration_fit(dtau, features, margin=1.25)
    for j in range(3):
        t_eff = fit[j, 0] + features[:, j, :] @ fit[j, 1:]
        assert np.all(t_eff >= 1.25 * np.abs(dtau[:, j]) - 1e-9)
        assert fit[j] == pytest.approx([2.5, 3.75, 0.0, 0.0], abs=0.05)


def test_the_reversal_fit_of_t_q_recovers_its_envelope_and_bounds_every_sample():
    rng = np.random.default_rng(2)
    n = 4000
    features = np.abs(rng.normal(size=(n, 2)))
    # |rho_k| reaches 0.1 + 0.4 f_k at some samples, stays below it elsewhere.
    rho = (0.1 + 0.4 * features) * np.where(rng.uniform(size=(n, 2)) < 0.3, 1.0, rng.uniform(size=(n, 2)))
    fit = com.reversal_fit(rho, features, margin=1.25)
    for k in range(2):
        assert np.all(fit[k, 0] + fit[k, 1] * features[:, k] >= 1.25 * rho[:, k] - 1e-9)
        assert fit[k] == pytest.approx([0.125, 0.5], abs=0.01)


MODE_2 = ["threshold_mode"] + [f"{c}[{i}]" for c in com.LOAD_COEFFICIENTS for i in (1, 2, 3)]
T_FAULT = 4.0
#: An actuator-1 step of 0.05 x the paper's -50 N.m (super-twisting): below the fixed T_tau1 of the
#: commissioned drawn plant (3.5 N.m, set by the suboptimal law's floor: the super-twisting
#: refinements took its own from 9 to 1.4 N.m), above its mode-2 threshold away from the
#: reversals (constant part 0.0, T_rev 2.3 N.m). Measured: -3 N.m is isolated in both modes,
#: -2 N.m in neither.
STEP_1 = -2.5


@pytest.fixture(scope="module")
def both_modes(excitation_log, fd_fmu):
    """The drawn plant commissioned with threshold mode 2, and the fixed thresholds of the same
    replay (margin x the maxima of both laws, what mode 1 writes). On the log's own noise, with
    mode 2's fit at 1.25 x margin: the room the fixed thresholds have on the default trajectory
    (commission's defaults, noise margin 2 and headroom 3.0, buy both laws 10 minutes at twice
    the noise: reports/threshold-mode-f43b779.md). Without the suboptimal pre-filter (so_sampling False): its
    floor at the velocity reversals is what mode 2's T_rev carries and fixed thresholds cannot
    (with the pre-filter that floor is flat, and on this plant the fixed thresholds then isolate
    as small a step as mode 2: reports/so-prefilter-3814250.md)."""
    out, _, maxima = com.commission(idf.read_log(excitation_log), fd_fmu, mode=2, noise_margin=1.0, headroom=1.25,
                                    so_sampling=False)
    tau = np.max([m[0] for m in maxima.values()], axis=0)
    fixed = {k: v for k, v in out.items() if k not in MODE_2}
    fixed.update({f"T_tau[{i + 1}]": float(com.MARGIN * tau[i]) for i in range(3)})
    return fixed, out


@pytest.mark.timeout(120)
def test_commissioning_writes_the_fitted_mode(both_modes):
    fixed, out = both_modes
    assert out["threshold_mode"] == 2 and set(out) == set(fixed) | set(MODE_2)
    # The reversal allowance carries joint 1's floor (the suboptimal law's, at the reversals): its
    # constant part is a fraction of the fixed threshold (here 0.0 against 3.5 N.m).
    assert out["T_tau[1]"] < 0.5 * fixed["T_tau[1]"] and out["T_rev[1]"] > 0


@pytest.mark.timeout(120)
@pytest.mark.parametrize("law", [1, 2], ids=["super_twisting", "suboptimal"])
def test_mode_2_raises_no_alarm_fault_free(plant_fmu, fd_fmu, drawn_plant, both_modes, law):
    run = simulate(plant_fmu, fd_fmu, 20.0, plant_params=drawn_plant, fd_params={**both_modes[1], "law": law})
    after = run.t > 1.0
    flags = np.column_stack([run[f"r_tau[{i}]"] for i in (1, 2, 3)] + [run[f"r_q[{i}]"] for i in (1, 2, 3)])
    assert not flags[after].any() and not run["fault"].any()


@pytest.mark.timeout(120)
def test_mode_2_isolates_an_actuator_1_step_the_fixed_thresholds_miss(plant_fmu, fd_fmu, drawn_plant, both_modes):
    fault = {"fault_kind": 1, "fault_joint": 1, "fault_value": STEP_1, "fault_time": T_FAULT}
    codes = []
    for fd_params in both_modes:
        run = simulate(plant_fmu, fd_fmu, 6.5, plant_params={**drawn_plant, **fault}, fd_params={**fd_params, "law": 1})
        assert not run["fault"][run.t < T_FAULT].any()
        codes.append(int(run["fault"][-1]))
    assert codes[1] == 1, codes
    assert codes[0] != 1, codes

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
    p = idf.DATA_SHEET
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

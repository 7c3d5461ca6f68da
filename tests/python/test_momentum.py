"""The generalized-momentum observer (actuator_observer = 2) identifies an actuator step.

With the exact model (the FD's nominal is the plant's default arm) and exact measurements (plant
noise_std = 0, quant_step = 0: no resolver quantisation), r obeys r' = K_O (dtau - r), so after a
step of dtau its mean over a later second is dtau. The FD runs coupled with the plant through the
master, the reference held (q_amp = 0): the arm is at rest before the fault and again once the
controller has absorbed it.

Measured at commit 68bdd30 (the FMU, default K_O = 20 1/s, r unfiltered, steps of -20 and -10 N.m
on joints 2 and 3 at 1 s, mean over (2, 3] s): errors of 0.03 % on joint 2 and 0.05 % on joint 3,
1e-3 N.m on the healthy joint 1, so the 0.5 % bound has a margin of 10. On the default moving
trajectory the same 1 s means are off by up to 1.27 % on joint 2 and 0.44 N.m on joint 1 (windows
ending at 3, 4, 5, 6, 7 s): the differentiator's v_hat lags tau, and the mean of r over a window
carries B (v_hat - qd) at its two ends (in NumPy with the plant's true velocity in place of v_hat:
0.04 %). That is the velocity estimate's error, not the observer's, hence the arm at rest.
"""

from __future__ import annotations

import numpy as np
from fmpy import read_model_description

from manipulator_fd.master import simulate

#: The paper's actuator faults on joints 2 and 3 [N.m], together from T_ON.
FAULT = np.array([0.0, -20.0, -10.0])
T_ON, T_END = 1.0, 3.0
#: Exact measurements, reference held at q_offset.
EXACT_AT_REST = {**{f"noise_std[{i}]": 0.0 for i in (1, 2, 3)},
                 **{f"quant_step[{i}]": 0.0 for i in (1, 2, 3)},
                 **{f"q_amp[{i}]": 0.0 for i in (1, 2, 3)}}


def actuator_step(t, plant, fd):
    plant.set_many({f"dtau[{i + 1}]": (FAULT[i] if t >= T_ON - 1e-9 else 0.0) for i in range(3)})


def test_momentum_observer_identifies_an_actuator_step(plant_fmu, fd_fmu):
    run = simulate(plant_fmu, fd_fmu, t_end=T_END, plant_params=EXACT_AT_REST,
                   fd_params={"actuator_observer": 2}, inputs=actuator_step)
    assert np.allclose(run.stack("dtau_applied")[-1], FAULT)
    last_second = run.t > T_END - 1.0 + 1e-9
    mean = run.stack("dtau_hat")[last_second].mean(axis=0)
    print(f"\nmean dtau_hat over the last second {mean}")
    faulty = FAULT != 0
    assert np.all(np.abs(mean[faulty] - FAULT[faulty]) < 0.005 * np.abs(FAULT[faulty])), mean
    # The healthy joint stays at 0 within 0.5 % of the smaller fault.
    assert np.all(np.abs(mean[~faulty]) < 0.005 * np.abs(FAULT[faulty]).min()), mean


def test_numpy_oracle_momentum_observer_on_its_own_model(fd_fmu):
    """The oracle's observer (numpy_fd.py) on an exact trajectory of its own model,
    q(t) = q0 + A sin(w t) with its exact velocity: the tau given at t_j is the mean over the coming
    step [t_j, t_j + h] of the torque the model needs, minus dtau, as a zero-order-held torque
    acts (the mean by the trapezoid, like the observer's beta, so that the Coulomb term's
    reversals, sharper than h, cancel); so r -> dtau up to the O(h^2) of the quadrature
    (measured 7.3e-5 N.m from 0.25 s at h = 0.25 ms, mostly what is left of the step response,
    20 e^(-12.5) = 7.5e-5; with the current step's tau in place of the previous one's: 0.25 N.m).
    And C^T qd = dT/dq, T = 1/2 qd^T B qd, by central differences (measured 4e-8 of 6)."""
    from numpy_fd import Arm, MomentumObserver, Params

    p = Params.from_model_description(read_model_description(fd_fmu))
    arm, h = Arm(p), p.internal_step
    rng = np.random.default_rng(1)
    q, qd = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    eps = 1e-6

    def kinetic(q_):
        return 0.5 * np.einsum("bi,bij,bj->b", qd, arm.inertia_matrix(q_), qd)

    dT = np.stack([(kinetic(q + eps * e) - kinetic(q - eps * e)) / (2 * eps) for e in np.eye(3)], axis=1)
    assert np.allclose(arm.coriolis_transpose_times_qd(q, qd), dT, rtol=0, atol=1e-6)

    dtau = np.array([-5.0, -20.0, -10.0])
    q0, amp, omega = np.array([0.3, -0.5, 0.8]), np.array([0.4, 0.5, 0.6]), 2 * np.pi * np.array([0.5, 0.7, 1.1])

    def state(t):
        return (q0 + amp * np.sin(omega * t))[None], (amp * omega * np.cos(omega * t))[None]

    def needed(t):
        q_t, qd_t = state(t)
        B, c_qd, _, g = arm.evaluate(q_t, qd_t)
        return B[0] @ (-amp * omega ** 2 * np.sin(omega * t)) + c_qd[0] + g[0] + arm.friction(qd_t[0])

    observer = MomentumObserver(arm, np.full(3, 50.0), h)
    r = []
    for t in np.arange(int(round(0.5 / h))) * h:
        tau = (needed(t) + needed(t + h)) / 2 - dtau
        q_t, qd_t = state(t)
        B, _, ct_qd, g = arm.evaluate(q_t, qd_t)
        r.append(observer.step(tau, qd_t[0], B[0], ct_qd[0], g[0]).copy())
    r = np.array(r)
    # From 0.25 s the step response's e^(-K_O t) is below 4e-6 of dtau.
    print(f"\nmax |r - dtau| from 0.25 s: {np.abs(r[len(r) // 2:] - dtau).max():.2e}")
    assert np.abs(r[len(r) // 2:] - dtau).max() < 1e-3

"""The FD FMU against the independent NumPy implementation (numpy_fd.py): the UIO for both laws,
and the generalized-momentum observer (actuator_observer = 2) beside the GOS of each law.

The inputs (tau, q_meas at every 1 ms communication point) are recorded from a coupled fault run
of the FMPy master (python/manipulator_fd/master.py): the default plant with the paper's
-20 N.m actuator-2 fault at 3 s and a +11 deg sensor-3 fault (the plant's dq input) from 4.5 s.
They are fed to a fresh FD FMU through FMPy, stepped on the FD's own internal step h (so every
output is compared after every internal step), and to NumPy; every parameter of both comes from
the FMU's modelDescription start values (the FMU's defaults), except those the case sets (law,
threshold mode 2's coefficients, actuator_observer, momentum_filter).

Compared: q_hat, qd_hat, dtau_hat, rho[i,j] within 1e-9 relative to the signal's largest
magnitude over the run (|fmu - numpy| <= 1e-9 * max_t |numpy|; a pointwise relative error means
nothing where a signal crosses 0), and the residual flags r_tau, r_q exactly, except at samples
where the filtered value lies within that same tolerance of its threshold (a flag is a
comparison of a float with its threshold, so it can flip with the last bits; the test bounds
where that may happen). Not compared: `fault` and `t_fault` (the latch logic is not part of
the oracle). Both threshold modes: fixed T_tau, and threshold_mode 2 with coefficients that make
T_tau_eff (compared like the other reals) move with the configuration. With the momentum
observer q_hat = q_bar and qd_hat = v_hat (the differentiator), dtau_hat its r, unfiltered and
through (12) (momentum_filter).

Measured at commit 68bdd30 (6 s, 24 000 internal steps per case, 5-8 s per case on a shared
machine): the UIO at most 7.5e-14 relative (rho[2,2], suboptimal; last-bit differences of the
model evaluation and of the Cholesky vs LU solve, which the sliding-mode laws do not amplify on
this run); the momentum observer at most 9.5e-15 on dtau_hat (7.5e-14 on rho[2,2] of its GOS);
no flag differs. The oracle sees the discretisation: with the trapezoid on tau of an earlier
version of the contract, (tau + tau_prev) / 2 in place of tau_prev, dtau_hat is off by up to
1.7e-2 relative (0.16 N.m).

The FMU replay is also checked bit-identical to the master's own 1 ms recording of the FD
outputs: the FMU gives the same results however the importer cuts time.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description

from manipulator_fd.fmu import Fmu, vector
from manipulator_fd.master import simulate
from numpy_fd import TS, NumpyFD, Params

T_END = 6.0
REL = 1e-9
REALS = vector("dtau_hat") + [f"rho[{i},{j}]" for i in range(1, 4) for j in range(1, 4)] \
    + vector("q_hat") + vector("qd_hat") + vector("T_tau_eff") + vector("T_q_eff")
BOOLS = vector("r_tau") + vector("r_q")
PLANT = {"fault_kind": 1, "fault_joint": 2, "fault_value": -20.0, "fault_time": 3.0}
SENSOR_3 = (4.5, np.deg2rad(11.0))
#: Threshold mode 2: a few N.m of configuration-dependent threshold on joints 1 and 2 (the faults
#: still raise r_tau), every term of the bound non-zero.
CONFIGURATION = {"threshold_mode": 2, **{f"c_g[{i}]": c for i, c in zip((1, 2, 3), (0.02, 0.03, 0.05))},
                 **{f"c_b[{i}]": c for i, c in zip((1, 2, 3), (0.05, 0.05, 0.1))},
                 **{f"T_rev[{i}]": c for i, c in zip((1, 2, 3), (2.0, 1.0, 0.1))}}
MOMENTUM = {"actuator_observer": 2}
#: The super-twisting refinements commission turns on (law 1 only).
ST_SAMPLING = {"st_extrapolate_q": True, "st_chatter_cutoff": 30.0, "st_velocity_cutoff": 0.2}
#: The suboptimal refinement commission turns on (law 2 only).
SO_SAMPLING = {"so_chatter_cutoff": 15.0}
#: Beyond the paper for a chain FD (commission sets them there): T_q's reversal allowance, every
#: coefficient non-zero and large enough to move r_q, and the super-twisting Coulomb term at v_hat.
FRICTION = {**{f"c_q_rev[{i}]": c for i, c in zip((1, 2, 3), (0.5, 1.0, 2.0))}, "st_coulomb_v_hat": True}
#: The paper profile (fd::FdParams::paper_profile): every extension beyond the paper off, the UIO
#: (4) without its refinements, the fixed thresholds (13), (19)-(20), the kink test without its
#: stick band. The FMU's defaults are this profile (test_the_fmu_defaults_are_the_paper_profile);
#: it is written out so that the paper cases stay the paper's FD if a default changes.
PAPER_PROFILE = {"actuator_observer": 1, "threshold_mode": 1, "st_extrapolate_q": False, "st_chatter_cutoff": 0.0,
                 "st_velocity_cutoff": 0.0, "st_coulomb_v_hat": False, "so_chatter_cutoff": 0.0,
                 **{f"c_q_rev[{i}]": 0.0 for i in (1, 2, 3)}, "v_stick": 0.0}
#: The paper profile with both laws; the UIO in both threshold modes, super-twisting with its refinements; generalized
#: momentum: each law with r unfiltered and filtered, each of these once in each threshold mode.
CASES = [
    pytest.param({"law": 1, **PAPER_PROFILE}, id="paper-super_twisting"),
    pytest.param({"law": 1, **CONFIGURATION}, id="uio-super_twisting-configuration"),
    pytest.param({"law": 2, **PAPER_PROFILE}, id="paper-suboptimal"),
    pytest.param({"law": 2, **CONFIGURATION}, id="uio-suboptimal-configuration"),
    pytest.param({"law": 1, **ST_SAMPLING}, id="uio-super_twisting-refined"),
    pytest.param({"law": 2, **SO_SAMPLING}, id="uio-suboptimal-refined"),
    pytest.param({"law": 1, **ST_SAMPLING, **FRICTION}, id="uio-super_twisting-friction"),
    pytest.param({"law": 2, **SO_SAMPLING, **FRICTION}, id="uio-suboptimal-friction"),
    pytest.param({**MOMENTUM, "law": 1, "momentum_filter": False}, id="momentum-super_twisting-unfiltered-fixed"),
    pytest.param({**MOMENTUM, "law": 1, "momentum_filter": True, **CONFIGURATION},
                 id="momentum-super_twisting-filtered-configuration"),
    pytest.param({**MOMENTUM, "law": 2, "momentum_filter": False, **CONFIGURATION},
                 id="momentum-suboptimal-unfiltered-configuration"),
    pytest.param({**MOMENTUM, "law": 2, "momentum_filter": True}, id="momentum-suboptimal-filtered-fixed"),
]


def sensor_fault(t, plant, fd):
    """Sensor 3 fault through the plant's dq input (enters the next measurement)."""
    t_on, dq = SENSOR_3
    plant.set_many({"dq[3]": dq if t >= t_on - 1e-9 else 0.0})


def numpy_reals(fd: NumpyFD) -> np.ndarray:
    return np.concatenate([fd.dtau_hat, fd.rho_filtered.ravel(), fd.q_hat, fd.qd_hat, fd.t_tau_eff, fd.t_q_eff])


def numpy_bools(fd: NumpyFD) -> np.ndarray:
    return np.concatenate([fd.r_tau, fd.r_q])


def test_the_fmu_defaults_are_the_paper_profile(fd_fmu):
    """The start values of the FD FMU switch every extension off (crates/fd/src/params tests the
    same of fd::defaults::params with FdParams::is_paper)."""
    def value(v):
        return v.start == "true" if v.type == "Boolean" else float(v.start)

    start = {v.name: value(v) for v in read_model_description(fd_fmu).modelVariables if v.name in PAPER_PROFILE}
    assert start == PAPER_PROFILE


@pytest.mark.parametrize("fd_params", CASES)
def test_fmu_matches_numpy(plant_fmu, fd_fmu, fd_params):
    run = simulate(plant_fmu, fd_fmu, t_end=T_END, plant_params=PLANT, fd_params=fd_params,
                   inputs=sensor_fault)
    tau, q_meas = run.stack("tau"), run.stack("q_meas")
    n = len(run.t) - 1

    md = read_model_description(fd_fmu)
    params = Params.from_model_description(md, fd_params)
    h, m = params.internal_step, int(round(TS / params.internal_step))
    assert m * h == pytest.approx(TS)

    ref = NumpyFD(params, q_meas[0])
    fmu = Fmu(fd_fmu, name="oracle")
    s = fmu.slave
    vr_in = fmu.vrs(vector("tau") + vector("q_meas"))
    vr_r, vr_b = fmu.vrs(REALS), fmu.vrs(BOOLS)
    got_r = np.empty((n * m, len(REALS)))
    got_b = np.empty((n * m, len(BOOLS)), dtype=bool)
    exp_r = np.empty_like(got_r)
    exp_b = np.empty_like(got_b)
    at_sample = np.empty((n, len(REALS)))
    try:
        s.instantiate(callbacks=fmu._callbacks, loggingOn=False)
        s.setupExperiment(startTime=0.0, stopTime=T_END)
        s.enterInitializationMode()
        fmu.set_many(fd_params)
        s.setReal(vr_in, list(np.concatenate([tau[0], q_meas[0]])))
        s.exitInitializationMode()
        t = 0.0
        for k in range(n):
            u = list(np.concatenate([tau[k], q_meas[k]]))
            for i in range(m):
                s.setReal(vr_in, u)
                s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                t += h
                j = k * m + i
                got_r[j] = s.getReal(vr_r)
                got_b[j] = s.getBoolean(vr_b)
                ref.step(tau[k], q_meas[k])
                exp_r[j] = numpy_reals(ref)
                exp_b[j] = numpy_bools(ref)
            at_sample[k] = got_r[k * m + m - 1]
    finally:
        fmu.close()

    # The replay on h is the master's 1 ms run, bit for bit (outputs at t_{k+1}).
    master = np.column_stack([run[name] for name in REALS])[1:]
    assert np.array_equal(at_sample, master), "FMU results depend on how the importer cuts time"

    scale = np.max(np.abs(exp_r), axis=0)
    err = np.abs(got_r - exp_r)
    rel = err / np.where(scale > 0, scale, 1.0)
    worst = np.argmax(rel.max(axis=0))
    label = ", ".join(f"{k} {fd_params[k]}" for k in ("actuator_observer", "law", "momentum_filter", "threshold_mode",
                                                            "st_chatter_cutoff", "so_chatter_cutoff")
                      if k in fd_params)
    print(f"\n{label}: {n} samples, {n * m} internal steps; worst relative error "
          f"{rel.max():.2e} on {REALS[worst]}, "
          + ", ".join(f"{REALS[c]} {rel[:, c].max():.1e}" for c in (0, 1, 3, 12, 15, 18)))
    for c, name in enumerate(REALS):
        assert err[:, c].max() <= REL * scale[c], (
            f"{name}: max |fmu - numpy| = {err[:, c].max():.3e} > {REL} x {scale[c]:.3e} "
            f"at step {np.argmax(err[:, c])}")

    # Flags: equal except where the filtered value sits within the tolerance of its threshold.
    flips = got_b != exp_b
    if flips.any():
        dtau = exp_r[:, 0:3]
        rho = exp_r[:, 3:12].reshape(-1, 3, 3)  # [step, observer i, component k]
        t_tau_eff = exp_r[:, 18:21]
        near_tau = np.abs(np.abs(dtau) - t_tau_eff) <= REL * np.maximum(scale[0:3], scale[18:21])
        near_q = np.any(np.abs(np.abs(rho) - params.T_q[None, None, :])
                        <= REL * scale[3:12].reshape(3, 3)[None], axis=(1, 2))
        near = np.concatenate([near_tau, np.repeat(near_q[:, None], 3, axis=1)], axis=1)
        assert not (flips & ~near).any(), \
            f"flags differ away from the thresholds at steps {np.nonzero((flips & ~near).any(axis=1))[0][:10]}"
    # The run must exercise the flags: both faults raise residuals.
    assert exp_b[:, :3].any() and exp_b[:, 3:].any(), "the run raised no residual"
    if params.threshold_mode == 2:
        # The threshold moved with the configuration (by several N.m on joint 1).
        bound = exp_r[:, 18:21] - params.T_tau
        assert bound[:, 0].max() - bound[:, 0].min() > 1.0, bound[:, 0].max()

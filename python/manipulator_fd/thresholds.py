"""The threshold method behind `commission`, `calibrate` and `arm` (readings 6, and beyond the
paper the allowances of threshold mode 2 and of T_q): a threshold is a margin times the largest
fault-free residual after t_settle, over fault-free runs of the FD (replays of a log, or coupled
runs of a plant), with

- FIXED_HEADROOM on a fixed T_tau set from a short log, and `fixed_part` under mode 2's allowances;
- `configuration_fit`: threshold mode 2's T_tau, c_g, c_b, T_rev;
- `reversal_fit`: T_q with its reversal allowance c_q_rev;
- T_kink from the FD's own kink statistic (its `kink_slope` output with T_kink = KINK_PROBE).

The front ends choose the runs; this module parses no arguments and runs nothing.
"""

from __future__ import annotations

import numpy as np

#: Residuals are held at 0 this long after the start (the FMU's default t_settle) [s].
T_SETTLE = 1.0

#: Default margin on the fault-free residual maxima (the one of the FMU's defaults).
MARGIN = 1.25
#: T_kink = KINK_MARGIN x the log's largest kink statistic over 60 s. What the model leaves near a
#: light link's velocity reversal (the Coulomb switch within a sample) reaches that maximum; an
#: actuator fault that sharpens the reversal reached 1.5 x it, all of a 1.5 x threshold
#: (scripts/kink_designs.py, plants 3-5), so 3.
KINK_MARGIN = 3.0
#: The smallest T_kink set [rad] (a log without noise would otherwise make the test flag
#: rounding).
KINK_FLOOR = 1e-6
#: T_kink of the replays that read the FD's kink statistic from its kink_slope output (a chain FD:
#: `thresholds(probe_kink=True)`), its smallest value, as `arm calibrate`'s KINK_PROBE.
KINK_PROBE = 1e-9

#: With NOISE_MARGIN k > 1 the residual thresholds hold for up to k x the log's sensor noise: the
#: log is also replayed with white noise added to q_meas (its own noise estimated by
#: `sensor_noise`) so that its std is k x the log's, and the thresholds cover both replays. The
#: default is 2. Between the super-twisting refinements (ST_SAMPLING) and SO_SAMPLING the one
#: threshold set was the suboptimal law's, whose floor grew with the noise (joint 1: 2.9 to
#: 3.5-4.5 N.m over 600 s at noise x 2); with k = 1 it raised r_tau in 12 of 20 runs of 600 s (2 at
#: the log's own noise) on drawn plants 1-10 (reports/commissioned-targets-6851a10.md).
NOISE_MARGIN = 2.0

#: Extra factor on the fitted thresholds of mode 2. The fit is tight on the excitation log (the
#: bound touches margin x |dtau_hat| at its peaks), and the default trajectory's reversals reach
#: higher, the more so over 10 minutes: with 1.25 (and NOISE_MARGIN 2) the suboptimal law's max
#: |dtau_hat| / T_tau_eff over 600 s at noise x 2 reached 1.28 on drawn plant 1 (1.00 with 1.6);
#: 2.0 left it 20 % of room (tuned on drawn plants 1-5). Since SO_SAMPLING halved that law's floor
#: the one threshold set halved too, and what the 60 s log does not contain then shows: the
#: super-twisting UIO's rare loss of sliding at a high joint speed (drawn plant 15, joint 3 at
#: -1.8 rad/s, once in 600 s at noise x 2: max |dtau_hat_3| / T_tau_eff 1.17 with 2.0, code 3
#: latched). The fit scales linearly with this factor: 3.0 leaves that event 22 % of room and the
#: suboptimal law on plants 1-5 47 % (reports/so-prefilter-3814250.md).
CONFIGURATION_HEADROOM = 3.0
#: Extra factor on the fixed thresholds of mode 1, which `commission` writes by default: the 60 s
#: log holds fewer and lower peaks than 10 minutes of the default trajectory at noise x 2 (there
#: max |dtau_hat_j| / (margin x the log's max) reached 1.03, 1.31, 0.71 on drawn plants 1-5). 2.0
#: leaves the worst joint the room mode 2's CONFIGURATION_HEADROOM leaves it (0.65 against 0.67);
#: at that room fixed thresholds isolate smaller actuator steps on joints 1 and 2 than mode 2 (4.0
#: and 1.2 against 6.0 and 2.4 N.m, medians over held-out plants 31-35: reports/threshold-mode-f43b779.md).
FIXED_HEADROOM = 2.0
#: Extra factor on the fitted T_q and c_q_rev of a chain FD (`reversal_fit`), for the same reason:
#: the fit touches margin x |rho| at the log's peaks, and another trajectory at twice the noise
#: reaches higher. On the held-out sines (scripts/heldout_targets.py) max |rho| / T_q_eff reached
#: 1.03 on the Panda's joint 7 with a fixed T_q (87127fb, seed 14100; 0.67 with the allowance) and
#: 1.42 on the UR5's joint 6 at noise x 2 with the allowance (dcf9586, seed 16000: its reversals
#: there are harder than the log's, whose fit left c_q_rev[6] at 0.14). With it, on fresh seeds
#: 17000/18000: no fault-free alarm in 24 runs of 600 s (reports/heldout-4b1bcf0.log, heldout-98930b0.md).
T_Q_HEADROOM = 2.0
#: The coefficients of threshold mode 2 besides T_tau, in the order of `configuration_fit`.
LOAD_COEFFICIENTS = ("c_g", "c_b", "T_rev")
#: T_tau of the feature replays: the smallest the FD accepts is > 0; subtracted again [N.m].
T_PROBE = 1e-6


def residual_maxima(run, t_settle: float = T_SETTLE) -> tuple[np.ndarray, np.ndarray]:
    """max |dtau_hat_j| and max over i != k of |rho_k^(i)| per component k, after t_settle (any
    number of joints: the run's)."""
    after = run.t > t_settle
    tau = np.array([np.abs(run[f"dtau_hat[{j}]"][after]).max() for j in range(1, run.joints + 1)])
    return tau, rho_per_sample(run, after).max(axis=0)


def kink_maxima(run, t_settle: float = T_SETTLE) -> np.ndarray:
    """max |kink_slope_j| after t_settle: the FD's kink statistic where the run probed T_kink at
    KINK_PROBE."""
    return np.abs(run.stack("kink_slope")[run.t > t_settle]).max(axis=0)


def t_kink(kink: np.ndarray, margin: float = KINK_MARGIN) -> dict:
    """{"T_kink[j]": margin x kink[j - 1], at least KINK_FLOOR}."""
    return {f"T_kink[{j + 1}]": float(max(margin * k, KINK_FLOOR)) for j, k in enumerate(kink)}


def scaled(tau: np.ndarray, rho: np.ndarray, margin: float = MARGIN, headroom: float = 1.0) -> dict:
    """{"T_tau[j]": margin x headroom x tau[j - 1], "T_q[k]": margin x rho[k - 1]}."""
    out = {f"T_tau[{j + 1}]": float(margin * headroom * t) for j, t in enumerate(tau)}
    out.update({f"T_q[{k + 1}]": float(margin * r) for k, r in enumerate(rho)})
    return out


def configuration_fit(dtau: np.ndarray, features: np.ndarray, margin: float = MARGIN) -> np.ndarray:
    """Per joint j, (T_tau, c_g, c_b, T_rev) >= 0 minimising the mean of T_tau + features[:, j] @ c
    over the samples subject to T_tau + features[:, j] @ c >= margin |dtau[:, j]| at every sample.

    `dtau` (n, N); `features` (n, N, 3): the filtered |g|, |B v'|, exp(-|v|/v_rev) per sample and
    joint. Returns (N, 4). T_tau is kept >= 1e-3 of the fixed threshold (the FD needs T_tau > 0)."""
    from scipy.optimize import linprog

    out = np.zeros((dtau.shape[1], 1 + features.shape[2]))
    for j in range(dtau.shape[1]):
        a = np.column_stack([np.ones(len(dtau)), features[:, j, :]])
        need = margin * np.abs(dtau[:, j])
        floor = 1e-3 * need.max()
        res = linprog(a.mean(axis=0), A_ub=-a, b_ub=-need, bounds=[(floor, None)] + [(0, None)] * features.shape[2],
                      method="highs")
        if not res.success:
            raise RuntimeError(f"threshold fit of joint {j + 1}: {res.message}")
        out[j] = res.x
    return out


def reversal_fit(rho: np.ndarray, features: np.ndarray, margin: float = MARGIN) -> np.ndarray:
    """Per component k, (T_q, c_q_rev) >= 0 minimising the mean of T_q + c_q_rev features[:, k]
    over the samples subject to T_q + c_q_rev features[:, k] >= margin rho[:, k] at every sample.

    `rho` (n, N): max over observers i != k of |rho_k^(i)| per sample; `features` (n, N): the
    filtered |v'_k| exp(-|v_k|/v_rev) (the FD's T_q_eff - T_q with c_q_rev = 1). Returns (N, 2);
    T_q is kept >= 1e-3 of the fixed threshold (the FD needs T_q > 0)."""
    from scipy.optimize import linprog

    out = np.zeros((rho.shape[1], 2))
    for k in range(rho.shape[1]):
        a = np.column_stack([np.ones(len(rho)), features[:, k]])
        need = margin * rho[:, k]
        res = linprog(a.mean(axis=0), A_ub=-a, b_ub=-need, bounds=[(1e-3 * need.max(), None), (0, None)],
                      method="highs")
        if not res.success:
            raise RuntimeError(f"T_q fit of component {k + 1}: {res.message}")
        out[k] = res.x
    return out


def rho_per_sample(run, after) -> np.ndarray:
    """(samples, N): max over observers i != k of |rho_k^(i)| after t_settle."""
    n = run.joints
    return np.column_stack([np.max([np.abs(run[f"rho[{i},{k}]"][after]) for i in range(1, n + 1) if i != k], axis=0)
                            for k in range(1, n + 1)])


#: A joint slides where its allowance is at most this share of its largest on the log.
SLIDING_SHARE = 0.05


def fixed_part(run, t_settle: float, t_tau) -> np.ndarray:
    """The share of |Δτ̂_j| the fixed threshold T_τ,j must cover, per joint, over the samples after
    t_settle: the larger of max (|Δτ̂_j| less what T_τ_eff,j adds there to the run's fixed T_τ,j,
    threshold mode 2's allowances: a slow joint's dry friction T_rev, the configuration terms)
    and max |Δτ̂_j| where the joint slides (its allowance at most SLIDING_SHARE of its largest):
    the allowance covers the stick band, not the model error of a sliding joint, which another
    trajectory meets at other velocities. Without allowances (threshold mode 1, or mode 2 with
    T_rev = c_g = c_b = 0) it is max |Δτ̂_j|."""
    after = run.t > t_settle
    dtau = np.abs(run.stack("dtau_hat")[after])
    allowance = run.stack("T_tau_eff")[after] - np.asarray(t_tau)
    beyond = np.maximum(dtau - allowance, 0.0).max(axis=0)
    sliding = allowance <= SLIDING_SHARE * allowance.max(axis=0)
    floor = np.array([dtau[sliding[:, j], j].max() if sliding[:, j].any() else dtau[:, j].max()
                      for j in range(dtau.shape[1])])
    return np.maximum(beyond, floor)

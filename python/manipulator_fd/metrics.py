"""What a run says about the diagnosis: detection, isolation, identification, FS/FT (22)-(24)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .master import Run
from .scenarios import Scenario


@dataclass
class Outcome:
    """The diagnosis of one run against the injected fault."""

    scenario: Scenario
    law: str
    #: Latched fault code at the end of the run.
    fault: int
    #: Detection time reported by the FD (t_fault) [s], None if nothing was latched.
    detected_at: float | None
    #: Time of the first latched isolation [s].
    isolated_at: float | None
    #: A residual or a latched fault between t_settle and the fault onset.
    false_alarm: bool
    #: Mean |dtau_hat_j - dtau_j| / |dtau_j| over the last second (actuator faults).
    dtau_error: float | None
    #: FS (22) of dtau_hat_j for an actuator fault on j [N.m].
    fs: float | None

    @property
    def delay(self) -> float | None:
        if self.detected_at is None or not math.isfinite(self.scenario.t_fault):
            return None
        return self.detected_at - self.scenario.t_fault

    @property
    def correct(self) -> bool:
        return self.fault == self.scenario.code and not self.false_alarm


def fs(signal: np.ndarray, t: np.ndarray, t_fault: float, t_settle: float) -> tuple[float, float]:
    """(max after, max before) of |signal|, the two terms of (22)/(23). The 'before' window starts
    at t_settle: the observers' start transient is not a property of the fault."""
    after = np.abs(signal[t > t_fault]).max()
    before = np.abs(signal[(t > t_settle) & (t < t_fault)]).max()
    return float(after), float(before)


def evaluate(run: Run, scenario: Scenario, law: str, t_settle: float) -> Outcome:
    t = run.t
    fault = run["fault"]
    latched = np.nonzero(fault != 0)[0]
    isolated_at = float(t[latched[0]]) if latched.size else None
    detected_at = float(run["t_fault"][-1]) if fault[-1] != 0 else None
    before = (t > t_settle) & (t < scenario.t_fault)
    flags = np.column_stack([run[f"r_tau[{i}]"] for i in (1, 2, 3)] + [run[f"r_q[{i}]"] for i in (1, 2, 3)])
    false_alarm = bool(flags[before].any() or (fault[before] != 0).any())
    dtau_error = fs_value = None
    if scenario.kind == "actuator":
        j = scenario.joint
        last = t > scenario.t_end - 1.0
        est = run[f"dtau_hat[{j}]"]
        dtau_error = float(np.mean(np.abs(est[last] - scenario.value)) / abs(scenario.value))
        a, b = fs(est, t, scenario.t_fault, t_settle)
        fs_value = a - b
    return Outcome(scenario, law, int(fault[-1]), detected_at, isolated_at, false_alarm, dtau_error, fs_value)


def fs_ft_table(run: Run, scenario: Scenario, t_settle: float) -> list[list[str]]:
    """Tables IV/V for one sensor experiment: rows FS(rho_j^(i)), columns Obs. (i). Off-diagonal
    cells 'after-before=FS' (23); the column of the faulty sensor's observer gives FT (24) as its
    first value; the diagonal (the local feedback (18)) is '='."""
    rows = []
    for j in (1, 2, 3):
        row = []
        for i in (1, 2, 3):
            if i == j:
                row.append("=")
                continue
            a, b = fs(run[f"rho[{i},{j}]"], run.t, scenario.t_fault, t_settle)
            row.append(f"{a:.2f}-{b:.2f}={a - b:.2f}")
        rows.append(row)
    return rows


def sensor_fs_ft(run: Run, scenario: Scenario, t_settle: float) -> tuple[float, float]:
    """(FS, FT) of a sensor-j fault in one number each, for tables of many runs.

    FS: the smallest over the other observers i != j of their largest FS(rho_k^(i)) (23), k != i:
    positive when every other observer sees the fault in some component (the "rho^(i) != 0"
    entries of column j of Table I). FT (24): the largest max |rho_k^(j)|, k != j, after the
    fault, the tolerance of observer j to its own sensor's fault (lower is better)."""
    j = scenario.joint
    others = []
    for i in (1, 2, 3):
        if i == j:
            continue
        others.append(max(a - b for a, b in (fs(run[f"rho[{i},{k}]"], run.t, scenario.t_fault, t_settle)
                                             for k in (1, 2, 3) if k != i)))
    after = run.t > scenario.t_fault
    ft = max(float(np.abs(run[f"rho[{j},{k}]"][after]).max()) for k in (1, 2, 3) if k != j)
    return float(min(others)), ft


def dtau_rms(run: Run, t_from: float, t_to: float) -> np.ndarray | None:
    """RMS of dtau_hat[j] per joint over t_from < t < t_to (None if no sample): with no fault
    there, Δτ̂'s chattering, noise and model-error floor in one number (its error, Δτ being 0)."""
    w = (run.t > t_from) & (run.t < t_to)
    if not w.any():
        return None
    return np.sqrt(np.mean(run.stack("dtau_hat")[w] ** 2, axis=0))


@dataclass
class ResidualMaxima:
    """Per-window maxima of the residuals normalised by their thresholds, from which the flags at
    any threshold scale factor k (thresholds k T_tau, k T_q) can be bounded without re-running.

    tau[j] = max |dtau_hat_j| / T_tau_eff,j (T_tau_j if not recorded): r_tau_j is raised at scale k somewhere in the window iff
    k < tau[j] (exact). For the sensor residuals let A_i = max_{k != i} |rho_k^(i)| / T_q,k be
    observer i's activity: r_q,i is raised at scale k at a sample iff A_i < k < min_{l != i} A_l
    (observer i quiet (20), the others active (19)). q[i] = the largest min_{l != i} A_l over the
    samples where it exceeds A_i: no r_q,i at any k >= q[i] (exact), and some r_q,i for k just
    below q[i]. k_max = max(tau, q), the largest scale at which some residual is raised."""

    tau: np.ndarray
    q: np.ndarray

    @property
    def k_max(self) -> float:
        return float(max(self.tau.max(), self.q.max()))


def residual_maxima(run: Run, t_from: float, t_to: float, t_tau, t_q) -> ResidualMaxima | None:
    """ResidualMaxima over t_from < t < t_to (None if the window has no sample); `t_tau`, `t_q`
    are the thresholds the FD ran with."""
    w = (run.t > t_from) & (run.t < t_to)
    if not w.any():
        return None
    t_tau, t_q = np.asarray(t_tau, float), np.asarray(t_q, float)
    # r_tau compares with T_tau_eff (threshold mode 2 adds the model-error bound to T_tau): where
    # it was recorded, normalise by it sample by sample.
    eff = [run.signals.get(f"T_tau_eff[{j}]") for j in (1, 2, 3)]
    tau = np.array([np.max(np.abs(run[f"dtau_hat[{j}]"][w]) / (t_tau[j - 1] if e is None else e[w]))
                    for j, e in zip((1, 2, 3), eff)])
    act = np.column_stack([
        np.max(np.column_stack([np.abs(run[f"rho[{i},{k}]"][w]) / t_q[k - 1] for k in (1, 2, 3) if k != i]), axis=1)
        for i in (1, 2, 3)
    ])
    q = np.zeros(3)
    for i in range(3):
        others = np.min(act[:, [l for l in range(3) if l != i]], axis=1)
        fits = others > act[:, i]
        q[i] = others[fits].max() if fits.any() else 0.0
    return ResidualMaxima(tau, q)

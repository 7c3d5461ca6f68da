"""A Python port of the FD's kink test (crates/fd/src/kink.rs, `KinkDetector::push`), to try variants of
its model f̂ on recorded runs without a Rust change. f̂ is the FD's forward dynamics
B⁻¹(τ − C q̇ − g − F_v q̇ − F_c tanh(q̇ / v_c)), evaluated here with MuJoCo on the arm's nominal
model (the URDF's values; B, C q̇ + g agree with the FD's chain to 1e-15, docs/mujoco.md), so the
port reproduces the FMU's `kink_slope` (checked in study.py) and a variant differs only in the
friction term of f̂.
"""

from __future__ import annotations

import mujoco
import numpy as np

WB, WA, D, RHO_MIN = 40, 25, 3, 0.8
W = WB + 1 + WA
TS = 1e-3


def _basis():
    t = np.arange(W) - WB
    nuis = []
    for p in range(3):
        col = (t / W) ** p
        for _ in range(2):
            for u in nuis:
                col = col - (col @ u) * u
        nuis.append(col / np.linalg.norm(col))

    def orth(x):
        for _ in range(2):
            for u in nuis:
                x = x - (x @ u) * u
        return x

    h = orth(np.maximum(t, 0.0).astype(float))
    hh = h @ h
    acc = []
    for k in range(2 * D + 1):
        d = k - D
        u = orth(np.maximum(t - d, 0.0) ** 2)
        acc.append(u / np.linalg.norm(u))
    return h / hh, hh, np.array(acc)


SLOPE, HH, ACC = _basis()


class Model:
    """f̂(q, q̇, τ) on the arm's nominal MuJoCo model with friction term `friction(q̇)`."""

    def __init__(self, arm, friction):
        self.m = arm.nominal
        self.d = mujoco.MjData(self.m)
        self.friction = friction
        self.M = np.zeros((self.m.nv, self.m.nv))

    def __call__(self, q, qd, tau):
        m, d = self.m, self.d
        d.qpos[:], d.qvel[:] = q, qd
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, self.M)
        # qfrc_bias = C q̇ + g; qfrc_passive = −F_v q̇; M includes the armature kr² jm.
        rhs = tau - d.qfrc_bias + d.qfrc_passive - self.friction(qd)
        return np.linalg.solve(self.M, rhs)


def tanh_friction(arm, v_c=None):
    fc, vc = arm.fc.copy(), arm.coulomb_velocity if v_c is None else v_c
    return lambda qd: fc * np.tanh(qd / vc)


def no_friction(arm):
    return lambda qd: np.zeros_like(qd)


def statistic(q_meas: np.ndarray, tau: np.ndarray, f_hat, settle: int = 1000) -> np.ndarray:
    """Per sample k and joint, the kink statistic the FD would output as kink_slope[k] with
    T_kink = 1e-9: the slope change ĉ at centre k − WA where ρ > RHO_MIN, 0 elsewhere (and 0 for
    the first `settle` samples, as the FD holds it over t_settle)."""
    rows, n = q_meas.shape
    out = np.zeros((rows, n))
    ring = np.zeros((W, n))
    head, seen, since = W - 1, 0, 0
    qs = [np.zeros(n), np.zeros(n)]
    tau_prev = np.zeros(n)
    x, v = np.zeros(n), np.zeros(n)
    for k in range(rows):
        qb = q_meas[k]
        seen += 1
        if seen >= 3:
            qd = (qb - qs[1]) / (2 * TS)
            a = f_hat(qs[0], qd, tau_prev)
            x = x + v * TS + a * (0.5 * TS * TS)
            v = v + a * TS
        qs = [qb.copy(), qs[0]]
        tau_prev = tau[k].copy()
        if seen < 2:
            continue
        head = (head + 1) % W
        ring[head] = qb - x
        since += 1
        if since >= W:
            back = np.arange(W)
            idx = (head - back) % W
            ring[idx] += x - np.outer(TS * back, v)
            x, v, since = np.zeros(n), np.zeros(n), 0
        if seen < W + 1:
            continue
        oldest = (head + 1) % W
        r = np.roll(ring, -oldest, axis=0)
        c = SLOPE @ r
        s = c * c * HH
        a = ((ACC @ r) ** 2).max(0)
        ok = (s > 0) & (1.0 - a / np.where(s > 0, s, 1.0) > RHO_MIN) & (np.abs(c) > 1e-9)
        if k >= settle:
            out[k] = np.where(ok, c, 0.0)
    return out


class KarnoppModel(Model):
    """f̂ with a stick-aware friction (Karnopp): a joint with |q̇_j| < v_stick is held by what the
    torque asks of it, up to ±F_c (its holding torque τ_j − (C q̇ + g + F_v q̇)_j, the coupling
    of the other joints' accelerations neglected); a sliding joint gets F_c sign(q̇_j)."""

    def __init__(self, arm, v_stick):
        super().__init__(arm, None)
        self.fc, self.vs = arm.fc.copy(), v_stick

    def __call__(self, q, qd, tau):
        m, d = self.m, self.d
        d.qpos[:], d.qvel[:] = q, qd
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, self.M)
        free = tau - d.qfrc_bias + d.qfrc_passive
        f = np.where(np.abs(qd) < self.vs, np.clip(free, -self.fc, self.fc), self.fc * np.sign(qd))
        return np.linalg.solve(self.M, free - f)

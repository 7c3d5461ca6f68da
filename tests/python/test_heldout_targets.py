"""The verdicts of scripts/heldout_targets.py (issue 18's held-out targets, run by hand, never
here): what counts as an alarm, a right code in time and the Δτ̂ error, on hand-made series."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("heldout_targets", ROOT / "scripts" / "heldout_targets.py")
ht = sys.modules.setdefault("heldout_targets", importlib.util.module_from_spec(spec))
spec.loader.exec_module(ht)

T = np.arange(0, 5.001, 0.001)
NAMES = ["r_tau[1]", "r_tau[2]", "r_q[1]", "r_q[2]"]


def outcome(fault, code, flags=None, dtau_hat=None):
    """Two joints, t_settle 1 s, T_tau_eff 1; `code` (t_from, value) pairs set the fault output."""
    job = ht.Job("arm", "mujoco", None, 0, {}, 1, 1.0, 0, 5.0, fault)
    series = np.zeros(len(T), dtype=int)
    for t_from, value in code:
        series[T >= t_from] = value
    flags = np.zeros((len(T), 4), dtype=bool) if flags is None else flags
    dtau_hat = np.zeros((len(T), 2)) if dtau_hat is None else dtau_hat
    return ht.evaluate(job, T, series, flags, NAMES, dtau_hat, 1.0, np.ones((len(T), 2)), 0.0, np.zeros(len(T)))


def test_an_actuator_step_latched_in_time_with_its_estimate_is_right():
    dtau_hat = np.zeros((len(T), 2))
    dtau_hat[T >= 3.1, 1] = -1.47
    o = outcome(("actuator", 2, -1.5, 3.0), [(3.2, 2)], dtau_hat=dtau_hat)
    assert o.right and o.right_from == pytest.approx(3.2) and o.dtau_last == pytest.approx(0.02)


def test_a_code_replaced_by_the_right_one_counts_from_the_replacement():
    late = outcome(("sensor", 1, 0.035, 3.0), [(3.05, 2), (3.35, 3)])
    assert late.code == 3 and late.right_from == pytest.approx(3.35) and not late.right
    wrong = outcome(("sensor", 1, 0.035, 3.0), [(3.05, 3), (3.1, 4)])
    assert wrong.right_from is None and not wrong.right


def test_a_residual_before_the_onset_is_an_alarm_named_after_it_but_not_before_t_settle():
    flags = np.zeros((len(T), 4), dtype=bool)
    flags[T < 0.9, 0] = True
    assert outcome(None, []).right and outcome(None, [], flags).right
    flags[(T > 2.0) & (T < 2.01), 3] = True
    o = outcome(None, [], flags)
    assert not o.right and o.alarm_at == pytest.approx(2.001) and o.alarm_what == "r_q[2]"


def test_a_group_whose_runs_all_failed_is_reported_as_missed():
    """Every run of a cell an error (an FMI call refused, as a c_q_rev beyond its range once did):
    the report still renders, with the cell and the runs as misses."""
    failed = [ht.Outcome("arm", "mujoco", law, 1.0, fault, -99, -99, float("nan"), "FMICallException: refused", None,
                         None, 0.0, 0.0) for law in ht.LAWS for fault in (None, ("actuator", 1, 1.5, 3.0))]
    text, ok = ht.report(failed, 600.0, "abc1234", 60.0)
    assert not ok
    assert "| mujoco | arm | super-twisting | 1 of 1 | 0 of 1 | - / - / - | - |" in text
    assert text.count("FMICallException: refused") == 4

"""Diagnosis on 6- and 7-joint arms: the UR5 and the Franka Panda FMUs of `cargo build-fmu
--robot` (scripts/robot-fmus), commissioned as a user would, then judged on held-out runs.

For each robot, the workflow of docs/robots.md ("Your own arm"):
1. gains: the FD FMU's own, designed by `cargo build-fmu --robot` from the bounds of the
   observers' unknown input with 10 %-of-rated-torque actuator steps on plants 2 % off, turned
   into gains by the rules (8) and (11) (tools/build-fmu/src/design.rs);
2. thresholds: `python -m manipulator_fd.arm calibrate`, 1.25 x the largest fault-free residual
   over a tuning set (2 nominal plants and 8 plants with every body's m, I, Jm, Fv independently
   off by up to +-2 %, seed 100), both laws, at the plant's sensor noise and at twice it;
3. judged on the held-out set (`arm.held_out_cases`, seed 200: other model-error draws, noise
   seeds and onsets in 3-5 s): for every joint an actuator step of 10 % of its torque limit
   (UR5 15 N.m on the three big joints, 2.8 N.m on the wrist; Panda 8.7 and 1.2 N.m) and a
   2 degree sensor step, plus fault-free runs at the plant's noise and at twice it, with both
   laws (without the noise margin of step 2 the UR5 raised a residual in one of the latter).

Every faulty run must latch the injected fault's code (j actuator j, N + j sensor j) within
300 ms of its onset, and no run may raise a residual or a code before it (fault-free: at all).
"""

from __future__ import annotations

import pytest

from manipulator_fd import arm
from manipulator_fd.thresholds import KINK_FLOOR

pytestmark = [pytest.mark.timeout(1200), pytest.mark.experiment]

ROBOTS = ("ur5", "panda")


@pytest.fixture(scope="module", params=ROBOTS)
def commissioned(request, dist):
    """(robot, FD path, plant path, FD start values) after steps 1 and 2."""
    robot = request.param
    fd, plant = dist / f"ManipulatorFD_{robot}.fmu", dist / f"ManipulatorPlant_{robot}.fmu"
    for f in (fd, plant):
        if not f.is_file():
            pytest.fail(f"{f} not found: run scripts/robot-fmus first", pytrace=False)
    params = arm.calibrate(str(plant), str(fd), {}, level=0.02, draws=8, seed=100, verbose=False,
                           workers=2)
    return robot, str(fd), str(plant), params


def assert_right_and_in_time(verdicts):
    """Every run latched its case's code, with no false alarm, within 300 ms of the onset."""
    wrong = [f"{v.law} {v.case.name}: code {v.fault}, want {v.case.code}"
             + (", false alarm" if v.false_alarm else "") for v in verdicts if not v.correct]
    assert not wrong, "\n".join(wrong)
    late = [f"{v.law} {v.case.name}: {v.latched_after:.3f} s" for v in verdicts
            if v.case.code and v.latched_after > 0.3]
    assert not late, "\n".join(late)


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_fd_as_built_isolates_every_joints_faults_and_raises_nothing_fault_free(dist, robot):
    """No calibration at all: the start values `cargo build-fmu --robot` designed for the arm
    (resources/fd.toml), on the same held-out set (seed 200; the design ran on other plants)."""
    fd, plant = str(dist / f"ManipulatorFD_{robot}.fmu"), str(dist / f"ManipulatorPlant_{robot}.fmu")
    cases = arm.held_out_cases(plant, actuator=0.1, sensor_deg=2.0, level=0.02, seed=200)
    verdicts = arm.diagnose(plant, fd, {}, cases, verbose=False, workers=2)
    assert_right_and_in_time(verdicts)


def test_the_commissioned_fd_isolates_every_joints_faults_and_raises_nothing_fault_free(commissioned):
    robot, fd, plant, params = commissioned
    cases = arm.held_out_cases(plant, actuator=0.1, sensor_deg=2.0, level=0.02, seed=200)
    n = arm.joints(fd)
    assert n == {"ur5": 6, "panda": 7}[robot]
    assert sorted(c.code for c in cases if c.code) == list(range(1, 2 * n + 1))
    # T_kink from the arm's own kink statistic at twice its noise (measured 1.0e-5 to 6.7e-5
    # rad), not the 3-link arm's default.
    assert all(KINK_FLOOR < params[f"T_kink[{j}]"] < 1e-4 for j in range(1, n + 1))
    verdicts = arm.diagnose(plant, fd, params, cases, verbose=False, workers=2)
    assert_right_and_in_time(verdicts)


def test_two_actuator_faults_at_once_are_latched_as_several_actuators(commissioned):
    """With `actuator_faults_only`: 10 % of the torque limit on joint 1 (the built-in fault) and
    −10 % on joint 3 (the input `dtau[3]`) from 3.5 s give code 2N + 1, with both laws."""
    import numpy as np
    from manipulator_fd import master
    robot, fd, plant, params = commissioned
    n = arm.joints(fd)
    start = arm.start_values(plant)
    rng = np.random.default_rng(300)
    f1, f3 = 0.1 * start["tau_max[1]"], -0.1 * start["tau_max[3]"]

    def dtau3(t, plant_fmu, fd_fmu):
        if t >= 3.5:
            plant_fmu.set_many({"dtau[3]": f3})

    for law, code in arm.LAWS.items():
        run = master.simulate(plant, fd, 6.0, inputs=dtau3, fd_params={**params, "law": code, "actuator_faults_only": True},
                              plant_params={**arm.model_error(plant, rng, 0.02), "fault_kind": 1, "fault_joint": 1,
                                            "fault_value": f1, "fault_time": 3.5})
        before = (run.t > arm.T_SETTLE) & (run.t < 3.5)
        assert not (run["fault"][before] != 0).any(), law
        assert run["fault"][-1] == 2 * n + 1, f"{robot} {law}: code {run['fault'][-1]}"

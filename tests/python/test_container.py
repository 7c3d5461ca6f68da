"""The two FMUs coupled by a container FMU of fmu-manipulation-toolbox (`fmucontainer`), the
component FMUs unchanged: in its parallel mode it is the project's master bit for bit (one
communication step of delay on each connection, as the master's Jacobi scheme); in sequential
mode the FD runs that one step ahead. Every run's log is checked: no warning or error beyond
the runtime's fixed preamble, neither through the FMI logger nor on the process's stdout/stderr."""

import ctypes
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from manipulator_fd.container import (
    FD_OUTPUTS,
    PLANT_OUTPUTS,
    SCHEDULE_LINE,
    ContainerLog,
    build,
    schedule_line,
    simulate,
)
from manipulator_fd.fmu import vector
from manipulator_fd.master import simulate as master
from manipulator_fd.scenarios import LAWS, actuator, sensor

CASES = [(actuator(2, -20.0), "super_twisting"), (sensor(3, +11.0), "suboptimal")]


def start_values(scenario, law):
    return {"fd.law": LAWS[law], **{f"plant.{k}": v for k, v in scenario.plant.items()}}


def run_clean(fmu, stop_time, capfd, sequential):
    """Run the container and fail on any warning or error it logs, through the FMI logger or
    printed by its native code (C stdio is flushed so capfd sees what it buffered)."""
    log = ContainerLog(schedule_line(fmu))
    res = simulate(fmu, log, stop_time=stop_time)
    ctypes.CDLL(None).fflush(None)
    out, err = capfd.readouterr()
    # The logger is wired (the runtime's schedule line reached it) and is the schedule asked for.
    assert ("INFO", SCHEDULE_LINE[(False, sequential)]) in log.records
    assert log.problems() == []
    lines = (out + err).upper().splitlines()
    assert [line for line in lines if "ERROR" in line or "WARNING" in line] == []
    return res


def test_the_log_keeps_every_message_but_the_runtime_preamble(capsys):
    log = ContainerLog(SCHEDULE_LINE[(False, False)])
    log(None, b"c", 3, b"Error", b"Solver configure....")
    log(None, b"c", 1, b"Error", b"Container use PARALLEL mode with MONO thread.")
    log(None, b"c", 1, b"Error", b"Container use SEQUENTIAL mode.")
    log(None, b"c", 3, b"Error", b"ManipulatorFD: any other error")
    assert [r[0] for r in log.records] == ["INFO", "INFO", "WARNING", "ERROR"]
    assert log.problems() == log.records[2:]
    assert capsys.readouterr().out.splitlines() == [
        "[WARNING] Container use SEQUENTIAL mode.",
        "[ERROR] ManipulatorFD: any other error",
    ]


def test_fmpy_s_default_logger_works_after_a_run(dist, tmp_path, capfd):
    """`simulate` gives FMPy's logger proxy back to FMPy's printLogMessage: a later run with
    the default logger prints the runtime's lines (it crashed when the proxy still called the
    freed logger of the previous run)."""
    from fmpy import simulate_fmu

    fmu = build(dist, tmp_path, {})
    simulate(fmu, stop_time=2e-3)
    simulate_fmu(str(fmu), stop_time=2e-3, step_size=1e-3)
    ctypes.CDLL(None).fflush(None)
    assert "[ERROR] Solver configure...." in capfd.readouterr().out.splitlines()


def test_the_command_builds_into_a_relative_out(dist, tmp_path, monkeypatch, capsys):
    """`manipulator-fd container` with its default, relative --out (fmucontainer runs inside it)."""
    from manipulator_fd import cli

    monkeypatch.chdir(tmp_path)
    assert cli.main(["container", "--dist", str(Path(dist).resolve()), "--out", "out/container"]) == 0
    fmu = Path(capsys.readouterr().out.strip())
    assert fmu.is_file() and fmu.parent == tmp_path / "out" / "container", fmu


@pytest.mark.parametrize("scenario,law", CASES, ids=[f"{s.name}-{l}" for s, l in CASES])
def test_a_parallel_container_is_the_master(dist, plant_fmu, fd_fmu, tmp_path, capfd, scenario, law):
    fmu = build(dist, tmp_path, start_values(scenario, law))
    assert validate_fmu(str(fmu)) == []
    res = run_clean(fmu, scenario.t_end, capfd, sequential=False)
    ref = master(plant_fmu, fd_fmu, scenario.t_end, plant_params=scenario.plant, fd_params={"law": LAWS[law]})
    assert len(res) == len(ref.t)
    for name in FD_OUTPUTS:
        assert np.array_equal(res[name], ref[name]), name
    for name in PLANT_OUTPUTS:
        assert np.array_equal(res[f"plant.{name}"], ref[name]), name
    assert res["fault"][-1] == scenario.code


def test_a_sequential_container_runs_the_fd_one_step_ahead(dist, plant_fmu, fd_fmu, tmp_path, capfd):
    """With -sequential the container steps the plant first and hands its outputs at t + h to
    the FD for its step from t: the FD's input sequence is the master's one step earlier. At
    t = 0 the arm rests at its reference with gravity compensated, so the master's first FD step
    leaves the observers where they started (to rounding): the FD's outputs at t are the
    master's at t + h (flags and fault exactly, dtau_hat to 1.4e-17 N.m measured), and the fault
    is reported 1 ms earlier."""
    scenario, law = CASES[0]
    fmu = build(dist, tmp_path, start_values(scenario, law), sequential=True)
    res = run_clean(fmu, scenario.t_end, capfd, sequential=True)
    ref = master(plant_fmu, fd_fmu, scenario.t_end, plant_params=scenario.plant, fd_params={"law": LAWS[law]})
    # The plant does not depend on the FD: the same in both.
    assert np.array_equal(res["plant.q[2]"], ref["q[2]"])
    for name in vector("r_tau") + vector("r_q") + ["fault"]:
        assert np.array_equal(res[name][:-1], ref[name][1:]), name
    for name in vector("dtau_hat"):
        np.testing.assert_allclose(res[name][:-1], ref[name][1:], rtol=0, atol=1e-12, err_msg=name)
    assert res["fault"][-1] == scenario.code
    assert res["t_fault"][-1] == pytest.approx(ref["t_fault"][-1] - 1e-3, abs=1e-9)

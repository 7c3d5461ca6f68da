"""The FD FMU warns at initialization when `internal_step` differs from the step its default
thresholds T_tau, T_q were calibrated at (0.25 ms, crates/fd/src/defaults.rs): fmi2ExitInitializationMode
returns fmi2Warning with a message naming the parameter, its value and the calibrated step."""

import pytest

from manipulator_fd.fmu import Fmu

OK, WARNING = 0, 1


def _exit_initialization(fd_fmu, params):
    """(status of fmi2ExitInitializationMode, the warnings logged) with `params` set."""
    fmu = Fmu(fd_fmu, name="fd")
    try:
        fmu.slave.instantiate(callbacks=fmu._callbacks, loggingOn=False)
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        fmu.set_many(params)
        status = fmu.slave.exitInitializationMode()
        return status, [r.message for r in fmu.log if r.status == WARNING]
    finally:
        fmu.close()


@pytest.mark.parametrize("h", [1e-3, 5e-4, 1e-4])
def test_another_internal_step_warns(fd_fmu, h):
    status, warnings = _exit_initialization(fd_fmu, {"internal_step": h})
    assert status == WARNING
    assert len(warnings) == 1, warnings
    assert f"internal_step = {h} s" in warnings[0] and "0.00025 s" in warnings[0], warnings[0]


@pytest.mark.parametrize("params", [{}, {"internal_step": 2.5e-4}, {"internal_step": 1e-3, "T_tau[1]": 50.0}],
                         ids=["defaults", "the calibrated step", "own thresholds"])
def test_no_warning_at_the_calibrated_step_or_with_own_thresholds(fd_fmu, params):
    assert _exit_initialization(fd_fmu, params) == (OK, [])

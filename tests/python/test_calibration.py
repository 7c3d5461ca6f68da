"""The FD FMU's default thresholds are the output of the calibration command on the default plant
(`python -m manipulator_fd.calibrate`), to the digits written in crates/fd/src/defaults.rs."""

import numpy as np
from fmpy import read_model_description

from manipulator_fd.calibrate import thresholds


def _defaults(fd_fmu, name):
    start = {v.name: v.start for v in read_model_description(fd_fmu).modelVariables}
    return np.array([float(start[f"{name}[{j}]"]) for j in (1, 2, 3)])


def test_default_thresholds_are_the_calibration_output(plant_fmu, fd_fmu):
    out = thresholds(plant_fmu, fd_fmu, margin=1.25)
    # defaults.rs rounds T_tau up to 0.01 N.m and T_q up to 0.001 rad/s2 (never below the
    # calibration: a rounded-down threshold would cut into the margin).
    for name, step in (("T_tau", 0.01), ("T_q", 0.001)):
        d = _defaults(fd_fmu, name) - np.array(out[name])
        assert ((d >= -1e-9) & (d <= step + 1e-9)).all(), f"{name}: default - calibrated = {d}"

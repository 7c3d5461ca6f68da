"""ManipulatorFDSystem.fmu, the plant and the diagnoser in one FMU, run as a user runs it: one
`fmpy simulate` with start values per experiment of the paper. Its numbers must be those of the
two FMUs coupled by the project's master (python/manipulator_fd/master.py), bit for bit: the
system steps the same two models in-process with the same Jacobi coupling at 1 ms."""

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from manipulator_fd.master import FD_BOOL_RECORD, FD_INT_RECORD, FD_REAL_RECORD, PLANT_RECORD, simulate
from manipulator_fd.scenarios import LAWS, PAPER

#: The system's names of the master's recorded signals: the FD's unchanged, the plant's prefixed.
SIGNALS = {n: n for n in FD_REAL_RECORD + FD_BOOL_RECORD + FD_INT_RECORD} | {f"plant.{n}": n for n in PLANT_RECORD}


def start_values(scenario, law):
    """The experiment as start values of the system FMU."""
    return {"law": LAWS[law], **{f"plant.{k}": v for k, v in scenario.plant.items()}}


def _cases():
    for law in LAWS:
        for sc in PAPER:
            yield pytest.param(law, sc, id=f"{sc.name}-{law}")


@pytest.mark.parametrize("law,scenario", list(_cases()))
def test_the_system_fmu_reproduces_the_master_bit_for_bit(plant_fmu, fd_fmu, system_fmu, law, scenario):
    ref = simulate(plant_fmu, fd_fmu, scenario.t_end, plant_params=scenario.plant, fd_params={"law": LAWS[law]})
    res = simulate_fmu(system_fmu, start_values=start_values(scenario, law), stop_time=scenario.t_end,
                       step_size=1e-3, output_interval=1e-3, output=list(SIGNALS))
    assert len(res) == len(ref.t)
    np.testing.assert_allclose(res["time"], ref.t, rtol=0, atol=1e-9)
    for name, master_name in SIGNALS.items():
        assert np.array_equal(res[name], ref[master_name]), f"{name} differs from the master's {master_name}"
    # And the experiment is the paper's: detected and isolated as injected.
    assert res["fault"][-1] == scenario.code
    assert scenario.t_fault <= res["t_fault"][-1] <= scenario.t_fault + 0.3


def test_the_readme_command(system_fmu, tmp_path):
    """The command docs/use-it-in-your-tool.md shows: the actuator-1 fault of -50 N.m at 4 s, suboptimal law."""
    out = tmp_path / "act1.csv"
    fmpy = Path(sys.executable).parent / "fmpy"
    subprocess.run([str(fmpy), "simulate", system_fmu, "--start-values", "law", "2", "plant.fault_kind", "1",
                    "plant.fault_joint", "1", "plant.fault_value", "-50", "plant.fault_time", "4",
                    "--stop-time", "7", "--output-interval", "0.001",
                    "--output-variables", "fault", "t_fault", "dtau_hat[1]", "--output-file", str(out)],
                   check=True, capture_output=True, timeout=120)
    rows = list(csv.DictReader(open(out)))
    last = rows[-1]
    assert int(last["fault"]) == 1
    assert 4.0 <= float(last["t_fault"]) <= 4.3
    last_second = [float(r["dtau_hat[1]"]) for r in rows if float(r["time"]) > 6.0]
    assert abs(np.mean(last_second) + 50.0) < 5.0  # within the 10 % identification tolerance


def test_the_coupling_does_not_depend_on_the_importers_step(system_fmu):
    """The models are coupled every 1 ms inside the FMU: an importer stepping by 10 ms gets, at
    its communication points, the values of the 1 ms run."""
    sc = PAPER[1]
    out = ["fault", "t_fault", "dtau_hat[2]", "plant.q[2]"]
    kw = dict(start_values=start_values(sc, "super_twisting"), stop_time=sc.t_end, output=out)
    fine = simulate_fmu(system_fmu, step_size=1e-3, output_interval=1e-3, **kw)
    coarse = simulate_fmu(system_fmu, step_size=1e-2, output_interval=1e-2, **kw)
    for name in out:
        assert np.array_equal(coarse[name], fine[name][::10]), name

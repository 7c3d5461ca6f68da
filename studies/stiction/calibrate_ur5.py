"""Step 1 of the study: `arm calibrate` of the UR5 as documented (docs/robots.md, "Your own arm"),
--draws 4, one process. `python -m manipulator_fd.arm calibrate` fails at HEAD (93f27b5) with
"AttributeError: 'tuple' object has no attribute 'command'": commit 2591320 added
`def _run(args)` (the CLI) below the module's `def _run(job)` (one coupled run), so `run_all`
calls the CLI function with a job. This script restores the job function and runs the same
`calibrate` with the CLI's defaults.

    PYTHONPATH=python .venv/bin/python studies/stiction/calibrate_ur5.py GAINS.json OUT.json
"""
import json
import sys

from manipulator_fd import arm
from manipulator_fd.master import simulate


def _run_job(job):
    plant, fd, t_end, plant_params, fd_params = job
    return simulate(plant, fd, t_end, plant_params=plant_params, fd_params=fd_params)


arm._run = _run_job
gains = json.load(open(sys.argv[1]))
out = arm.calibrate("dist/ManipulatorPlant_ur5.fmu", "dist/ManipulatorFD_ur5.fmu", gains, 0.02, 4, margin=1.25,
                    workers=1)
with open(sys.argv[2], "w") as f:
    f.write(json.dumps(out, indent=2) + "\n")
print(f"written to {sys.argv[2]}")

"""The FMUs of `cargo build-fmu --robot`: a robot's FD and plant read its URDF from their
resources at fmi2Instantiate, validate with no message, refuse resources edited after packaging,
and give one diagnosis in every importer's order. (That the chain FD and plant on the project's
own 3-link URDF are the closed-form ones is checked in-process: fmus/fd/tests/chain_fd.rs,
fmus/plant/tests/chain.rs.)

Built by `scripts/robot-fmus` (./test runs it) into dist/: the UR5 and the Panda.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from manipulator_fd import master
from manipulator_fd.fmu import Fmu

from conftest import LogCapture

pytestmark = pytest.mark.timeout(300)

UR5 = "ur5"


def robot_fmu(dist: Path, kind: str, robot: str) -> str:
    path = dist / f"Manipulator{kind}_{robot}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} not found: run scripts/robot-fmus first", pytrace=False)
    return str(path)


@pytest.fixture(scope="module")
def ur5_fd(dist):
    return robot_fmu(dist, "FD", UR5)


def test_the_robot_fd_validates_and_carries_its_robot(ur5_fd):
    assert validate_fmu(ur5_fd) == []
    md = read_model_description(ur5_fd)
    assert md.modelName == f"ManipulatorFD_{UR5}"
    assert md.coSimulation.modelIdentifier == f"ManipulatorFD_{UR5}"
    names = {v.name: v for v in md.modelVariables}
    assert names["robot"].start == UR5
    assert [n for n in names if n.startswith("tau[")] == [f"tau[{j}]" for j in range(1, 7)]
    with zipfile.ZipFile(ur5_fd) as z:
        assert {"resources/robot.urdf", "resources/robot.toml",
                f"binaries/linux64/ManipulatorFD_{UR5}.so"} <= set(z.namelist())
    # The start values are the URDF's and the side file's: body 2's (the upper arm's) mass,
    # joint 1's gear.
    assert float(names["m[2]"].start) == 8.393
    assert float(names["kr[1]"].start) == 101.0


def test_the_robot_fd_carries_the_start_values_designed_for_its_arm(ur5_fd):
    """resources/fd.toml (tools/build-fmu/src/design.rs) is what the modelDescription says, bit for
    bit: gains and thresholds of the UR5, not the 3-link's cycled over the joints."""
    import tomllib
    with zipfile.ZipFile(ur5_fd) as z:
        designed = tomllib.loads(z.read("resources/fd.toml").decode())
    start = {v.name: v.start for v in read_model_description(ur5_fd).modelVariables}
    assert {f"{g}[{j}]" for g in ("alpha", "lambda", "z_max", "U_M", "T_tau", "T_q", "T_kink", "T_rev")
            for j in range(1, 7)} | {"Kp", "Kd", "threshold_mode", "v_rev", "v_stick"} == set(designed)
    for name, x in designed.items():
        assert float(start[name]) == x, name
    # The 3-link's T_tau is [40.94, 14.20, 1.09]: the UR5's big joints need far less.
    assert all(0 < designed[f"T_tau[{j}]"] < 10 for j in range(1, 7))
    # Dry friction: the allowance of a slow joint is its Coulomb level (the side file's fc).
    assert [designed[f"T_rev[{j}]"] for j in range(1, 7)] == [float(start[f"Fc[{j}]"]) for j in range(1, 7)]
    assert designed["threshold_mode"] == 2 and designed["v_stick"] == 0.05


def instantiate_unpacked(fmu: str, edit) -> list[str]:
    """Unpack `fmu`, apply `edit(resources_dir)`, instantiate it with FMPy; the messages logged
    (fmi2Instantiate must fail: FMPy raises)."""
    d = extract(fmu)
    try:
        edit(Path(d) / "resources")
        md = read_model_description(fmu)
        log = LogCapture()
        slave = FMU2Slave(guid=md.guid, unzipDirectory=d,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
        with pytest.raises(Exception):
            slave.instantiate(callbacks=log.callbacks)
        return [m for _, _, m in log.messages]
    finally:
        shutil.rmtree(d, ignore_errors=True)


def test_an_edited_urdf_is_refused_at_instantiate(ur5_fd):
    """The GUID hashes the start values read from the resources: a URDF changed after
    packaging no longer matches the modelDescription, and the FMU says so."""
    def heavier(res: Path):
        urdf = res / "robot.urdf"
        urdf.write_text(urdf.read_text().replace('<mass value="8.393"', '<mass value="9.0"', 1))
    messages = instantiate_unpacked(ur5_fd, heavier)
    assert any("does not match" in m and "other resources" in m for m in messages), messages


def test_a_missing_or_foreign_urdf_is_an_error_naming_it(ur5_fd):
    messages = instantiate_unpacked(ur5_fd, lambda res: (res / "robot.urdf").unlink())
    assert any("robot.urdf not found" in m for m in messages), messages

    def five_joints(res: Path):
        urdf = res / "robot.urdf"
        text = urdf.read_text()
        # Fix the last wrist joint: the URDF now has 5 moving joints, the binary is built for 6.
        urdf.write_text(text.replace('name="wrist_3_joint" type="revolute"', 'name="wrist_3_joint" type="fixed"'))
        (res / "robot.toml").write_text((res / "robot.toml").read_text().split("[joints.wrist_3_joint]")[0])
    messages = instantiate_unpacked(ur5_fd, five_joints)
    assert any("has 5 moving joints" in m and "built for N = 6" in m for m in messages), messages


#: A revolute gripper joint as URDFs ship one: 3e-4 kg m² about its axis, damping and friction of
#: 1, no drive data. Its friction decays at about 3e5 1/s, which no 1 ms RK4 integrates.
GRIPPER = """<joint name="gripper_joint" type="revolute"><parent link="tool0"/><child link="finger"/>
    <origin xyz="0.05 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/>
    <dynamics damping="1.0" friction="1.0"/></joint>
  <link name="finger"><inertial><origin xyz="0.02 0 0"/><mass value="0.2"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="2e-4"/></inertial></link>
</robot>"""


@pytest.mark.parametrize("edit, expected", [
    (lambda t: t.replace('type="revolute"', 'type="floating"', 1), "floating"),
    (lambda t: t.replace('<mass value="20.0"', '<mass value="-1"', 1), "mass"),
    (lambda t: t.replace("</robot>", GRIPPER), 'joint "gripper_joint"'),
])
def test_a_bad_urdf_stops_the_build_naming_the_element(repo_root, tmp_path, edit, expected):
    src = repo_root / "crates/robot/robots/smart3_planar.urdf"
    bad = tmp_path / "bad.urdf"
    bad.write_text(edit(src.read_text()))
    out = subprocess.run(["cargo", "build-fmu", "--out", str(tmp_path), "--robot", str(bad)],
                         cwd=repo_root, capture_output=True, text=True, timeout=600)
    assert out.returncode == 1, out.stderr
    assert "--robot" in out.stderr and expected in out.stderr, out.stderr
    assert not list(tmp_path.glob("*.fmu"))


def test_robots_of_another_n_build_right_the_first_time(repo_root, tmp_path):
    """N = 6, 7, 6 in a row into one --out: each build's FMUs instantiate with their own URDF
    and step (a binary built for the previous N would refuse: "built for N = 7")."""
    from manipulator_fd import robots
    for robot, n in (("ur5", 6), ("panda", 7), ("ur5", 6)):
        urdf, side = robots.export(robot, tmp_path / "src" / robot)
        out = subprocess.run(["cargo", "build-fmu", "--out", str(tmp_path / "dist"), "--robot", str(urdf),
                              "--robot-config", str(side)],
                             cwd=repo_root, capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, out.stderr
        for kind in ("FD", "Plant"):
            f = Fmu(str(tmp_path / "dist" / f"Manipulator{kind}_{robot}.fmu"), name=kind)
            try:
                f.start()
                assert sum(name.startswith("tau[") for name in f.vars) == n
                for _ in range(10):
                    f.step(1e-3)
            except Exception as e:
                raise AssertionError(f"{kind} of {robot} (N = {n}): {e}; log {[r.message for r in f.log]}")
            finally:
                f.close()


ROBOT_FMUS = [(kind, robot) for robot in (UR5, "panda") for kind in ("FD", "Plant")]


@pytest.mark.parametrize("kind, robot", ROBOT_FMUS, ids=lambda x: str(x))
def test_every_robot_fmu_passes_both_checkers(dist, kind, robot):
    """FMPy's validation and an independent checker (fmu-manipulation-toolbox), no message."""
    import os
    import re
    import sys
    fmu = robot_fmu(dist, kind, robot)
    assert validate_fmu(fmu) == []
    fmutool = os.path.join(os.path.dirname(sys.executable), "fmutool")
    r = subprocess.run([fmutool, "-input", fmu, "-check"], capture_output=True, text=True, timeout=120)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out
    assert not re.search(r"^(ERROR|WARNING)", out, re.M), out


def test_the_ur5_pair_gives_one_diagnosis_in_every_importers_order(dist):
    """The orders of OMSimulator, libcosim, FMPy's SSP runner and a zero-input importer
    (tests/python/importer_orders.py) on the UR5's FMUs: the same codes at the same times."""
    from importer_orders import ORDERS, couple
    fd, plant = robot_fmu(dist, "FD", "ur5"), robot_fmu(dist, "Plant", "ur5")
    faults = {"fault_kind": 1, "fault_joint": 2, "fault_value": -15.0, "fault_time": 3.0}
    # Thresholds well above the fault-free residuals of the nominal plant (the defaults are the
    # 3-link arm's, in N.m of another robot): what is compared is the orders, not the tuning.
    fd_params = {**{f"T_tau[{j}]": 5.0 for j in range(1, 7)}, **{f"T_q[{j}]": 20.0 for j in range(1, 7)}}
    runs = {order: couple(order, plant, fd, 5.0, faults, fd_params) for order in ORDERS}
    ref = runs["master"]
    assert ref.code == 2, ref
    assert ref.t_first_flag >= 3.0, ref
    for order, v in runs.items():
        assert [c for _, c in v.changes] == [c for _, c in ref.changes], f"{order}: {v.changes} vs {ref.changes}"
        assert abs(v.t_fault - ref.t_fault) <= (25e-3 if order == "ssp" else 2e-3), order
        assert np.all(np.abs(v.dtau_hat_last_s - ref.dtau_hat_last_s) <= 0.15), order


def test_a_panda_fd_state_round_trips_bit_exactly(dist):
    """fmi2GetFMUstate, serialize, deserialize, set: the 7-joint FD continues bit for bit."""
    fd = Fmu(robot_fmu(dist, "FD", "panda"), name="fd").start({})
    try:
        s = fd.slave
        n = 7
        inputs = fd.vrs([f"tau[{j}]" for j in range(1, n + 1)] + [f"q_meas[{j}]" for j in range(1, n + 1)])
        outputs = fd.vrs(master.fd_real_record(n))
        t, h = 0.0, 1e-3

        def drive(k0, k1):
            rows = []
            for k in range(k0, k1):
                u = [10.0 * np.sin(0.01 * k + j) for j in range(n)] + [0.1 * np.cos(0.002 * k + j) for j in range(n)]
                s.setReal(inputs, u)
                s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
                rows.append(s.getReal(outputs))
            return np.array(rows)

        drive(0, 1500)
        state = s.getFMUstate()
        blob = s.serializeFMUstate(state)
        first = drive(1500, 2000)
        restored = s.deSerializeFMUstate(blob)
        s.setFMUstate(restored)
        again = drive(1500, 2000)
        assert np.array_equal(first.view(np.uint64), again.view(np.uint64))
        s.freeFMUstate(state)
        s.freeFMUstate(restored)
    finally:
        fd.close()

"""The Rust serial-chain model (robot::SerialChain, crates/robot/src/chain) against an independent
implementation: Pinocchio's crba, rnea, aba, computeGeneralizedGravity and computeCoriolisMatrix on
the same URDF, for 1000 seeded random states per robot, to 1e-9 relative (norm-wise per quantity);
the forward dynamics by the articulated-body algorithm also with rotors (Pinocchio's armature), to
1e-12 relative on UR5, Panda and xArm7.

Robots: the project's 3-link arm (crates/robot/robots/smart3_planar.urdf), from example-robot-data
the UR5 (6 joints) and the Franka Panda (7; its two finger joints made fixed, the fingers then part
of the hand: a serial chain has one tip), both as python/manipulator_fd/robots.py writes them, the
UFactory xArm7 (7) and the Kinova Jaco j2s6s200 (6, continuous joints, which Pinocchio
parametrizes by (cos q, sin q)), and a 3-joint arm written here with a prismatic joint, skewed
axes and products of inertia. Pinocchio's model has no rotor inertia or friction, so only the
rigid-body parts are compared (no side file).

The Rust side is the example crates/robot/examples/chain_dump.rs (built here with cargo), which
prints the states it drew and the chain's B, n = C q̇ + g, τ = rnea(q, q̇, q̈), g, Cᵀq̇ and
aba(q, q̇, τ).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from manipulator_fd.robots import ERD, ROBOTS, write_urdf

REPO = Path(__file__).resolve().parents[2]
STATES = 1000
TOL = 1e-9
# The chain's default smoothing velocity of the Coulomb terms (no side file).
COULOMB_VELOCITY = 0.01

# Revolute, prismatic along a skewed axis, revolute behind a rotated origin; full inertia tensors.
RPR_URDF = """<?xml version="1.0"?>
<robot name="rpr">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.3" rpy="0 0.2 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/></joint>
  <link name="l1"><inertial><origin xyz="0.05 0.01 0.1" rpy="0.3 0 0.1"/><mass value="3"/>
    <inertia ixx="0.05" ixy="0.004" ixz="-0.003" iyy="0.06" iyz="0.002" izz="0.04"/></inertial></link>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.1 0.2" rpy="1.2 0 0.4"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-0.5" upper="0.5" effort="200" velocity="1"/></joint>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.03" iyz="0.0005" izz="0.025"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0" rpy="0 -0.7 0.3"/><axis xyz="1 -1 0.5"/>
    <limit lower="-3" upper="3" effort="30" velocity="2"/></joint>
  <link name="l3"><inertial><origin xyz="0.03 0.02 0.08"/><mass value="0.8"/>
    <inertia ixx="0.002" ixy="0" ixz="0.0002" iyy="0.003" iyz="0" izz="0.0015"/></inertial></link>
</robot>
"""


@pytest.fixture(scope="module")
def chain_dump():
    """Path of the built chain_dump example (cargo builds it once, a no-op after cargo test)."""
    cmd = ["cargo", "build", "--quiet", "-p", "robot", "--example", "chain_dump",
           "--message-format=json"]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{' '.join(cmd)} failed: {r.stderr[-3000:]}"
    for line in r.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg["target"]["name"] == "chain_dump" \
                and msg.get("executable"):
            return msg["executable"]
    pytest.fail("cargo reported no chain_dump executable")


def urdf_of(name: str, tmp: Path) -> Path:
    if name == "smart3_planar":
        return REPO / "crates/robot/robots/smart3_planar.urdf"
    if name in ROBOTS:  # ur5 as shipped, the Panda with its fingers fixed
        return write_urdf(name, tmp)
    if name == "rpr":
        path = tmp / "rpr.urdf"
        path.write_text(RPR_URDF)
        return path
    return ERD / {
        "xarm7": "xarm_description/urdf/xarm7.urdf",
        "kinova": "kinova_description/robots/kinova.urdf",
    }[name]


def pin_configuration(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's q for joint angles q: continuous joints take (cos q, sin q)."""
    parts = []
    for i, qi in enumerate(q):
        nq = model.joints[i + 1].nq
        assert nq in (1, 2), model.joints[i + 1].shortname()
        parts.append([np.cos(qi), np.sin(qi)] if nq == 2 else [qi])
    return np.concatenate(parts)


def rel(a, b) -> float:
    """max |a − b| / max |b|."""
    return float(np.abs(a - b).max() / max(np.abs(b).max(), np.finfo(float).tiny))


@pytest.mark.timeout(120)
@pytest.mark.parametrize("robot,dof", [("smart3_planar", 3), ("ur5", 6), ("panda", 7),
                                       ("xarm7", 7), ("kinova", 6), ("rpr", 3)])
def test_chain_equals_pinocchio(chain_dump, tmp_path, robot, dof):
    urdf = urdf_of(robot, tmp_path)
    r = subprocess.run([chain_dump, str(urdf), "--states", str(STATES), "--seed", "15"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    dump = json.loads(r.stdout)
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    # The same joints in the same order; model.gravity is (0, 0, −9.81) as the chain's default.
    assert model.nv == dof == len(dump["joints"])
    assert list(model.names)[1:] == dump["joints"]
    assert len(dump["states"]) == STATES
    worst = dict.fromkeys(["B", "n", "tau", "g", "ctqd", "aba", "friction"], 0.0)
    for s in dump["states"]:
        q = pin_configuration(model, np.array(s["q"]))
        v, a = np.array(s["qd"]), np.array(s["qdd"])
        b = pin.crba(model, data, q)
        b = np.triu(b) + np.triu(b, 1).T  # crba fills the upper triangle
        want = {
            "B": b,
            "n": pin.rnea(model, data, q, v, np.zeros_like(v)),
            "tau": pin.rnea(model, data, q, v, a),
            "g": pin.computeGeneralizedGravity(model, data, q),
            # Cᵀq̇ is the same for every C with Ḃ = C + Cᵀ, which Pinocchio's satisfies.
            "ctqd": pin.computeCoriolisMatrix(model, data, q, v).T @ v,
            "aba": pin.aba(model, data, q, v, np.array(s["tau"])),
        }
        for key, w in want.items():
            worst[key] = max(worst[key], rel(np.array(s[key]), w))
        # No side file: no rotors; friction only from the URDF's <dynamics damping friction>,
        # which Pinocchio reads into model.damping and model.friction (and leaves out of rnea).
        assert not any(s["rotor"])
        friction = model.damping * v + model.friction * np.tanh(v / COULOMB_VELOCITY)
        worst["friction"] = max(worst["friction"], rel(np.array(s["friction"]), friction)
                                if friction.any() else np.abs(s["friction"]).max())
    bad = {k: e for k, e in worst.items() if not e <= TOL}
    assert not bad, f"{robot}: relative errors above {TOL}: {bad} (all: {worst})"


ABA_TOL = 1e-12


@pytest.mark.timeout(120)
@pytest.mark.parametrize("robot", ["ur5", "panda", "xarm7"])
def test_aba_with_rotors_equals_pinocchio(chain_dump, tmp_path, robot):
    """q̈ = aba(q, q̇, τ) with rotor inertias kr² J_m on every joint (a side file), against
    Pinocchio's aba with the same values as model.armature, at the chain_dump's random states."""
    urdf = urdf_of(robot, tmp_path)
    model = pin.buildModelFromUrdf(str(urdf))
    names = list(model.names)[1:]
    side = tmp_path / "rotors.toml"
    # Rotors of 0.05–1.7 kg m² joint side (kr² J_m), about the links' own inertias.
    side.write_text("".join(f"[joints.{name}]\nkr = {50 + 10 * k}\njm = {2e-5 * (k + 1)}\n"
                            for k, name in enumerate(names)))
    r = subprocess.run([chain_dump, str(urdf), str(side), "--states", str(STATES),
                        "--seed", "33"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    dump = json.loads(r.stdout)
    assert dump["joints"] == names
    data = model.createData()
    worst = 0.0
    for s in dump["states"]:
        model.armature = np.array(s["rotor"])
        assert model.armature.min() > 0.0
        q = pin_configuration(model, np.array(s["q"]))
        want = pin.aba(model, data, q, np.array(s["qd"]), np.array(s["tau"]))
        worst = max(worst, rel(np.array(s["aba"]), want))
    print(f"{robot}: aba against Pinocchio with rotors, largest relative error {worst:.1e}")
    assert worst <= ABA_TOL, f"{robot}: {worst:.2e}"


def test_chain_dump_rejects_the_panda_with_its_mimic_finger(chain_dump):
    """The unmodified Panda: its second finger mimics the first, which a chain cannot have; the
    message names the joint."""
    r = subprocess.run([chain_dump, str(ERD / "panda_description/urdf/panda.urdf")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and r.stdout == ""
    assert '"panda_finger_joint2" is a mimic joint' in r.stderr, r.stderr

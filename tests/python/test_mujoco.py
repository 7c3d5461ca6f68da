"""MuJoCo as an independent plant (python/manipulator_fd/mujoco_plant.py): the arm MuJoCo builds
from the URDF and the side file against Pinocchio, the side file's drive data on the right dofs,
the controller, sensor and faults, a fault-free UR5 run coupled with its FD FMU, the log the
commissioning reads, and the errors on bad input.

The FD FMU is dist/ManipulatorFD_ur5.fmu as built (scripts/robot-fmus), with the start values
`cargo build-fmu --robot` designed for the UR5 on the project's own plant (gains, thresholds,
the dry-friction parts), not commissioned on MuJoCo.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from manipulator_fd import cli, identify, mujoco_plant as mp
from manipulator_fd.robots import export

pytestmark = pytest.mark.timeout(120)

#: Relative tolerance of MuJoCo against Pinocchio (norm-wise per quantity).
RTOL = 1e-8
#: States per robot in the comparison.
STATES = 200


@pytest.fixture(scope="module")
def ur5_fd(dist):
    path = dist / "ManipulatorFD_ur5.fmu"
    if not path.is_file():
        pytest.fail(f"{path} not found: run scripts/robot-fmus first", pytrace=False)
    return path


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(urdf, toml) of each robot, exported once."""
    d = tmp_path_factory.mktemp("robots")
    return {name: export(name, d / name) for name in ("ur5", "panda")}


def mass_matrix(model, data):
    m = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, m)
    return m


def rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


# -- (a) the rigid-body dynamics against Pinocchio -----------------------------------------------


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_mass_matrix_bias_and_gravity_agree_with_pinocchio(robot, exported):
    """B(q) + diag(kr² jm), C(q, q̇) q̇ + g(q) and g(q) of MuJoCo's model of the URDF equal
    Pinocchio's (buildModelFromUrdf, which merges the fixed joints' links into the body above as
    MuJoCo's fusestatic does) on random states. Measured: at most 2.1e-15, 1.2e-15, 1.3e-15 (UR5),
    1.3e-15, 1.3e-15, 1.4e-15 (Panda)."""
    urdf, toml = exported[robot]
    arm = mp.load_urdf(urdf, toml)
    pm = pin.buildModelFromUrdf(str(urdf))
    pm.gravity.linear = np.array([0.0, 0.0, -arm.gravity])
    pd = pm.createData()
    assert list(pm.names)[1:] == arm.joints
    m, d = arm.model, mujoco.MjData(arm.model)
    rotors = np.diag(arm.kr ** 2 * arm.jm)
    rng = np.random.default_rng(7)
    worst = {"B": 0.0, "bias": 0.0, "g": 0.0}
    for _ in range(STATES):
        q = rng.uniform(-math.pi, math.pi, arm.n)
        v = rng.uniform(-2.0, 2.0, arm.n)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        b = pin.crba(pm, pd, q)
        b = np.triu(b) + np.triu(b, 1).T + rotors
        worst["B"] = max(worst["B"], rel(mass_matrix(m, d), b))
        worst["bias"] = max(worst["bias"], rel(d.qfrc_bias, pin.rnea(pm, pd, q, v, np.zeros(arm.n))))
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        worst["g"] = max(worst["g"], rel(d.qfrc_bias, pin.computeGeneralizedGravity(pm, pd, q)))
    assert max(worst.values()) < RTOL, worst


def test_massless_frame_links_on_fixed_joints_change_nothing(exported, tmp_path):
    """Frame links without <inertial> (a tool frame on the flange, a frame on the base) load and
    leave the dynamics as they were."""
    urdf, toml = exported["ur5"]
    root = ET.parse(urdf).getroot()
    for parent, name in (("wrist_3_link", "tool_frame"), ("base_link", "base_frame")):
        ET.SubElement(root, "link", name=name)
        j = ET.SubElement(root, "joint", name=f"{name}_joint", type="fixed")
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=name)
        ET.SubElement(j, "origin", xyz="0 0.1 0.05", rpy="0.3 0 0")
    path = tmp_path / "ur5_frames.urdf"
    ET.ElementTree(root).write(path)
    a, b = mp.load_urdf(urdf, toml), mp.load_urdf(path, toml)
    assert b.joints == a.joints
    q = np.array([0.3, -1.1, 1.4, -1.6, -1.5, 0.2])
    out = []
    for arm in (a, b):
        d = mujoco.MjData(arm.model)
        d.qpos[:], d.qvel[:] = q, 0.5
        mujoco.mj_forward(arm.model, d)
        out.append((mass_matrix(arm.model, d), d.qfrc_bias.copy()))
    assert rel(out[1][0], out[0][0]) < 1e-14 and rel(out[1][1], out[0][1]) < 1e-14


def test_an_mjcf_of_the_same_arm_gives_the_same_model(exported, tmp_path):
    """MJCF as the source: the UR5 MuJoCo compiled from its URDF, saved as MJCF and loaded back
    with the side file, has the same joints, torque limits and mass matrix (to the precision of
    the numbers MuJoCo writes: measured 3.6e-7)."""
    urdf, toml = exported["ur5"]
    a = mp.load_urdf(urdf, toml)
    path = tmp_path / "ur5.xml"
    mujoco.mj_saveLastXML(str(path), a.model)
    b = mp.load_mjcf(path, toml)
    assert b.joints == a.joints
    np.testing.assert_allclose(b.tau_max, a.tau_max)
    for arm in (a, b):
        d = mujoco.MjData(arm.model)
        d.qpos[:] = [0.3, -1.1, 1.4, -1.6, -1.5, 0.2]
        mujoco.mj_forward(arm.model, d)
        arm.m_at = mass_matrix(arm.model, d)
    assert rel(b.m_at, a.m_at) < 1e-6


# -- (b) the side file on the right dofs ----------------------------------------------------------


def test_drive_data_land_on_the_dof_of_each_named_joint(exported, tmp_path):
    """A side file with a different jm, kr, fv, fc on every joint: armature = kr² jm, damping = fv,
    frictionloss = friction_scale × fc on that joint's dof; gravity from the file; the nominal
    model (the controller's) has the URDF's values and no dry friction."""
    urdf, _ = exported["ur5"]
    names = mp.urdf_chain(ET.parse(urdf).getroot(), str(urdf))
    names = [j.name for j in names]
    lines = ["gravity = 9.7", "coulomb_velocity = 0.02"]
    want = {}
    for i, name in enumerate(reversed(names)):  # the file's order is not the chain's
        jm, kr, fv, fc = 1e-5 * (i + 1), 50.0 + 10 * i, 0.5 + i, 0.25 * (i + 1)
        lines += [f"[joints.{name}]", f"jm = {jm}", f"kr = {kr}", f"fv = {fv}", f"fc = {fc}"]
        want[name] = (kr * kr * jm, fv, fc)
    side = tmp_path / "drives.toml"
    side.write_text("\n".join(lines) + "\n")
    for scale in (1.0, 0.5, 0.0):
        arm = mp.load_urdf(urdf, side, friction_scale=scale)
        m = arm.model
        assert m.opt.gravity[2] == -9.7 and arm.coulomb_velocity == 0.02
        assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST and m.opt.timestep == mp.TS / mp.SUBSTEPS
        for name, (armature, damping, friction) in want.items():
            dof = m.joint(name).dofadr[0]
            assert m.dof_armature[dof] == pytest.approx(armature, rel=1e-14), name
            assert m.dof_damping[dof] == pytest.approx(damping, rel=1e-14), name
            assert m.dof_frictionloss[dof] == pytest.approx(scale * friction, rel=1e-14), name
            assert arm.nominal.dof_frictionloss[dof] == 0.0 and arm.nominal.dof_damping[dof] == damping


def test_the_model_error_perturbs_the_plant_only(exported):
    """error = 5 %: every body's mass and inertia, every dof's armature, damping and frictionloss
    scaled by its own seeded factor within ±5 % (and a different seed, other factors); the nominal
    model keeps the URDF's values."""
    urdf, toml = exported["ur5"]
    ref = mp.load_urdf(urdf, toml)
    arm = mp.load_urdf(urdf, toml, error=0.05, seed=3)
    again = mp.load_urdf(urdf, toml, error=0.05, seed=3)
    other = mp.load_urdf(urdf, toml, error=0.05, seed=4)
    for name, f in arm.error.items():
        assert ((0.95 <= f) & (f <= 1.05)).all() and np.ptp(f) > 0, name
        np.testing.assert_array_equal(f, again.error[name])
        assert not np.array_equal(f, other.error[name])
    np.testing.assert_allclose(arm.model.body_mass[1:], ref.model.body_mass[1:] * arm.error["body_mass"], rtol=1e-15)
    np.testing.assert_allclose(arm.model.dof_frictionloss, ref.model.dof_frictionloss * arm.error["dof_frictionloss"])
    np.testing.assert_array_equal(arm.nominal.body_mass, ref.model.body_mass)
    np.testing.assert_array_equal(arm.nominal.dof_armature, ref.model.dof_armature)


# -- references, sensor, faults -------------------------------------------------------------------


def test_references_start_from_rest_and_stay_inside_the_limits(exported):
    """The sines and the excitation start at q_offset at rest with zero acceleration (C² fade-in);
    the excitation stays 0.1 rad inside the joint limits, below half the velocity limits, and its
    torques at perfect tracking below 0.8 × the efforts; the sines' below the efforts."""
    urdf, toml = exported["panda"]
    arm = mp.load_urdf(urdf, toml)
    for ref in (mp.sine_reference(arm), mp.excitation_reference(arm, seed=5)):
        q, qd, qdd = ref(0.0)
        np.testing.assert_allclose(q, arm.q_offset)
        assert not qd.any() and not qdd.any()
        # Continuous acceleration at the end of the ramp.
        a, b = ref(mp.T_RAMP - 1e-6)[2], ref(mp.T_RAMP + 1e-6)[2]
        assert np.abs(a - b).max() < 1e-4
    ref = mp.excitation_reference(arm, seed=5)
    _, q, qd, _ = mp._envelope(ref, mp.T_RAMP + ref.period, 0.001)
    assert (q > arm.lower + 0.1 - 1e-9).all() and (q < arm.upper - 0.1 + 1e-9).all()
    assert (np.abs(qd) <= 0.5 * arm.velocity_max + 1e-9).all()
    assert np.abs(q - arm.q_offset).max() > 0.3  # it does excite
    assert mp.torque_check(arm, ref, mp.T_RAMP + ref.period).max() <= 0.8
    assert mp.torque_check(arm, mp.sine_reference(arm), 21.0).max() < 1.0


def test_sensor_quantizes_and_adds_seeded_noise():
    step = 2 * math.pi / 2 ** 20
    s = mp.Sensor(3, noise_std=0.0, bits=20)
    q = np.array([0.1, -1.234567, 2.0])
    out = s(q)
    np.testing.assert_allclose(out / step, np.round(out / step), atol=1e-6)
    assert np.abs(out - q).max() <= step / 2
    a, b = mp.Sensor(1, seed=3), mp.Sensor(1, seed=3)
    xa = np.array([a(np.zeros(1))[0] for _ in range(20000)])
    xb = np.array([b(np.zeros(1))[0] for _ in range(20000)])
    np.testing.assert_array_equal(xa, xb)
    assert xa.std() == pytest.approx(mp.NOISE_STD, rel=0.03)


def test_faults_enter_where_they_should(exported):
    """An actuator fault is in the applied torque, not in τ the FD gets; a sensor fault is in q̄
    (the controller sees it, so the arm moves away by −Δq); a ramp reaches its value at
    t_f + ramp."""
    urdf, toml = exported["ur5"]
    arm = mp.load_urdf(urdf, toml, friction_scale=0.0)
    r = mp.simulate(arm, 1.5, fault=mp.Fault("actuator", 2, 15.0, 0.6, ramp=0.2))
    free = mp.simulate(arm, 1.5)
    assert not r.dtau[r.t < 0.6].any() and (r.dtau[:, [0, 2, 3, 4, 5]] == 0).all()
    assert r.dtau[r.t >= 0.8, 1] == pytest.approx(15.0)
    assert r.dtau[np.isclose(r.t, 0.7), 1] == pytest.approx(7.5)
    np.testing.assert_array_equal(r.tau[r.t < 0.6], free.tau[free.t < 0.6])
    # The controller's feedback takes up the fault: the commanded torque is about −Δτ off the
    # fault-free run's once the loop has settled.
    late = r.t > 1.2
    assert (r.tau[late, 1] - free.tau[late, 1]).mean() == pytest.approx(-15.0, abs=1.5)
    dq = math.radians(2.0)
    r = mp.simulate(arm, 1.5, fault=mp.Fault("sensor", 3, dq, 0.6))
    late = r.t > 1.2
    assert np.abs(r.q_meas[late, 2] - r.q[late, 2] - dq).max() < 1e-4
    assert np.abs(r.q[late, 2] - r.q_ref[late, 2] + dq).max() < 5e-4
    with pytest.raises(mp.PlantError, match="joints 1..6"):
        mp.simulate(arm, 0.1, fault=mp.Fault("sensor", 7, dq, 0.0))


# -- (c), (d) a fault-free UR5 run with its FD FMU, and its log ------------------------------------


#: A fault-free run: at least identify.MIN_DURATION long, so the commissioning reads its log.
FAULT_FREE_T = 10.5


@pytest.fixture(scope="module")
def fault_free_ur5(exported, ur5_fd):
    """The UR5 with friction off on its side file's sines, coupled with its FD FMU (default start
    values, Fc = 0 so that the FD's model has the plant's friction)."""
    urdf, toml = exported["ur5"]
    arm = mp.load_urdf(urdf, toml, friction_scale=0.0)
    fd_params = {f"Fc[{j}]": 0.0 for j in range(1, arm.n + 1)}
    return mp.simulate(arm, FAULT_FREE_T, fd_fmu=ur5_fd, fd_params=fd_params)


def test_fault_free_ur5_tracks_its_reference(fault_free_ur5):
    """Tracking after the start ramp within 1e-3 rad (measured 2.0-3.3e-4), no torque clipped, and
    the FD's Δτ̂ within 2.5 % of every joint's effort limit (measured max |Δτ̂_j| after t_settle
    0.49, 1.80, 2.56, 0.45, 0.12, 0.18 N·m: 0.3-1.7 %; the project's own plant with the same FD
    gives 0.48, 1.87, 2.51, 0.43, 0.10, 0.18) and no sensor residual."""
    r = fault_free_ur5
    assert r.tracking_error.max() < 1e-3, r.tracking_error
    assert not r.saturated.any()
    v = mp.verdict(r)
    assert (v.dtau_hat_max < 0.025 * r.arm.tau_max).all(), v.dtau_hat_max
    assert not r.fd["r_q"][r.t > r.t_settle].any()


def test_fault_free_ur5_fd_raises_nothing_after_t_settle(fault_free_ur5):
    """The FD as built (its designed start values, super-twisting): no residual and no code
    (fault-free max |Δτ̂_j| 1.50, 1.54, 1.24, 0.27, 0.17, 0.10 N·m against T_tau 1.49, 2.90,
    1.42, 0.31, 0.19, 0.16 plus the reversal allowance)."""
    v = mp.verdict(fault_free_ur5)
    assert v.code == 0 and v.first_flag is None and not v.false_alarm, v


def test_actuator_fault_is_estimated_on_mujoco(exported, ur5_fd):
    """An actuator step of 10 % of the effort on joint 2 (15 N·m from 3 s): the FD's Δτ̂_2 over the
    last second within 5 % of it (measured 2.9 % with friction on) and Δτ̂ of the other joints
    below 1 N·m."""
    urdf, toml = exported["ur5"]
    arm = mp.load_urdf(urdf, toml)
    r = mp.simulate(arm, 5.0, fault=mp.Fault("actuator", 2, 15.0, 3.0), fd_fmu=ur5_fd)
    v = mp.verdict(r)
    assert v.dtau_hat_last[1] == pytest.approx(15.0, rel=0.05), v.dtau_hat_last
    assert np.abs(np.delete(v.dtau_hat_last, 1)).max() < 1.0, v.dtau_hat_last
    text = mp.table([r])
    assert "actuator 2 +15 N.m" in text.splitlines()[2]


def test_the_suboptimal_fd_raises_nothing_then_isolates_an_actuator_fault(exported, ur5_fd):
    """The suboptimal law (law = 2), friction off and the FD's Fc = 0, defaults otherwise: nothing
    raised between t_settle and an actuator step of 15 N·m on joint 2 at 3 s, then code 2 within
    100 ms (measured 53 ms, t_fault 44 ms after the onset), Δτ̂_2 within 5 % (measured 0.0 %)."""
    urdf, toml = exported["ur5"]
    arm = mp.load_urdf(urdf, toml, friction_scale=0.0)
    params = {"law": 2, **{f"Fc[{j}]": 0.0 for j in range(1, arm.n + 1)}}
    r = mp.simulate(arm, 4.5, fault=mp.Fault("actuator", 2, 15.0, 3.0), fd_fmu=ur5_fd, fd_params=params)
    v = mp.verdict(r)
    assert not v.false_alarm and v.code == 2, v
    assert 3.0 <= v.first_code < 3.1 and 3.0 <= v.t_fault < 3.1, v
    assert v.dtau_hat_last[1] == pytest.approx(15.0, rel=0.05), v.dtau_hat_last


@pytest.mark.parametrize("law", [1, 2])
def test_with_dry_friction_the_fd_as_built_raises_nothing(exported, ur5_fd, law):
    """MuJoCo's dry friction at the side file's fc: the wrist sticks at its reversals and breaks
    away (UR5 joint 6 near 1.955 s). With the FD's dry-friction parts as built (the reversal
    allowance T_rev = F_c, the kink test's stick gate v_stick = 0.05 rad/s) nothing is raised
    over 8 s; without them the kink alone latched sensor 4 at 2.839 s with either law."""
    urdf, toml = exported["ur5"]
    arm = mp.load_urdf(urdf, toml)
    v = mp.verdict(mp.simulate(arm, 8.0, fd_fmu=ur5_fd, fd_params={"law": law}))
    assert v.code == 0 and not v.false_alarm, v
    off = mp.verdict(mp.simulate(arm, 8.0, fd_fmu=ur5_fd, fd_params={"law": law, "v_stick": 0.0}))
    assert off.code != 0, off


def test_the_log_round_trips_through_the_commissioning_reader(fault_free_ur5, tmp_path):
    """write_log's CSV: quoted header time, tau[1..6], q_meas[1..6], 1 kHz, read back by
    identify.read_log (the commissioning's reader, which takes the columns it models: joints
    1-3) and by mujoco_plant.read_log (all joints), value for value."""
    r = fault_free_ur5
    path = mp.write_log(r, tmp_path / "log.csv")
    header = path.read_text().splitlines()[0]
    assert header == ",".join(f'"{c}"' for c in ["time"] + [f"tau[{j}]" for j in range(1, 7)]
                              + [f"q_meas[{j}]" for j in range(1, 7)])
    log = identify.read_log(str(path))
    np.testing.assert_array_equal(log.t, r.t)
    np.testing.assert_array_equal(log.tau, r.tau[:, :3])
    np.testing.assert_array_equal(log.q_meas, r.q_meas[:, :3])
    t, tau, q_meas = mp.read_log(path)
    np.testing.assert_array_equal(tau, r.tau)
    np.testing.assert_array_equal(q_meas, r.q_meas)


def test_record_cli_writes_a_log(tmp_path, capsys):
    out = tmp_path / "rec.csv"
    assert cli.main(["mujoco", "record", "--robot", "panda", "--out", str(out), "--duration", "0.3", "--no-friction"]) == 0
    t, tau, q_meas = mp.read_log(out)
    assert tau.shape == q_meas.shape == (301, 7) and t[-1] == pytest.approx(0.3)
    assert "effort limit" in capsys.readouterr().out


# -- (e) bad input --------------------------------------------------------------------------------


def test_a_side_file_joint_the_urdf_does_not_move_is_named(exported, tmp_path):
    urdf, _ = exported["ur5"]
    side = tmp_path / "typo.toml"
    side.write_text("[joints.elbow]\nfc = 1.0\n")
    with pytest.raises(mp.PlantError, match=r"typo\.toml: \[joints\.elbow\] is not a moving joint.*elbow_joint"):
        mp.load_urdf(urdf, side)
    side.write_text("[joints.elbow_joint]\nfriction = 1.0\n")
    with pytest.raises(mp.PlantError, match=r"typo\.toml: \[joints\.elbow_joint\] unknown key 'friction'"):
        mp.load_urdf(urdf, side)
    side.write_text("[joints.elbow_joint]\nfc = \"high\"\n")
    with pytest.raises(mp.PlantError, match=r"typo\.toml: \[joints\.elbow_joint\] fc = 'high' is not a finite number"):
        mp.load_urdf(urdf, side)
    with pytest.raises(mp.PlantError, match=r"missing\.toml: cannot read the side file"):
        mp.load_urdf(urdf, tmp_path / "missing.toml")


def test_joint_names_that_are_not_the_fd_fmus_are_named(exported, ur5_fd, tmp_path):
    urdf, toml = exported["ur5"]
    text = urdf.read_text().replace('"elbow_joint"', '"elbow"')
    renamed = tmp_path / "renamed.urdf"
    renamed.write_text(text)
    side = tmp_path / "renamed.toml"
    side.write_text(toml.read_text().replace("[joints.elbow_joint]", "[joints.elbow]"))
    arm = mp.load_urdf(renamed, side)
    with pytest.raises(mp.PlantError, match=r"renamed\.urdf and .*ManipulatorFD_ur5\.fmu: the joints do not match "
                                            r"\(joint 3: 'elbow' vs 'elbow_joint'\)"):
        mp.simulate(arm, 0.01, fd_fmu=ur5_fd)
    panda = mp.load_robot("panda")
    with pytest.raises(mp.PlantError, match="7 joints vs 6"):
        mp.check_fd(panda, ur5_fd)


def test_an_unknown_robot_and_a_missing_fmu_are_named(tmp_path, capsys):
    with pytest.raises(mp.PlantError, match="unknown robot 'ur10': one of ur5, panda"):
        mp.load_robot("ur10")
    assert cli.main(["mujoco", "run", "--robot", "ur10"]) == 2
    assert "unknown robot 'ur10'" in capsys.readouterr().err
    with pytest.raises(mp.PlantError, match=r"nothere\.fmu: no such FMU"):
        mp.fd_joints(tmp_path / "nothere.fmu")
    with pytest.raises(mp.PlantError, match="fault 'actuator:x:1'"):
        mp.parse_fault("actuator:x:1")


def test_a_moving_link_without_mass_and_a_branch_are_named(exported, tmp_path):
    urdf, toml = exported["ur5"]
    root = ET.parse(urdf).getroot()
    for link in root.findall("link"):
        if link.get("name") == "forearm_link":
            link.remove(link.find("inertial"))
    bad = tmp_path / "massless.urdf"
    ET.ElementTree(root).write(bad)
    with pytest.raises(mp.PlantError, match=r"massless\.urdf: MuJoCo refused the model.*forearm_link"):
        mp.load_urdf(bad, toml)
    root = ET.parse(urdf).getroot()
    ET.SubElement(root, "link", name="second_tool")
    j = ET.SubElement(root, "joint", name="second_tool_joint", type="revolute")
    ET.SubElement(j, "parent", link="wrist_2_link")
    ET.SubElement(j, "child", link="second_tool")
    bad = tmp_path / "branch.urdf"
    ET.ElementTree(root).write(bad)
    with pytest.raises(mp.PlantError, match=r"branch\.urdf: joints 'wrist_3_joint' and 'second_tool_joint' both move "
                                            r"the body of joint 'wrist_2_joint'"):
        mp.load_urdf(bad, toml)

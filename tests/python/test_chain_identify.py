"""Commissioning any serial arm from its log (python/manipulator_fd/chain_regressor.py,
chain_identify.py and commission.py's chain path):

- the NumPy regressor against Pinocchio's `computeJointTorqueRegressor` on the UR5, the Panda
  (fingers fixed), the Kinova j2s6s200 (continuous joints) and a 3-joint arm with a prismatic
  joint and skewed axes, and Y π against `rnea` plus the rotors and friction of the FD's model;
- the chain as read from the FD FMU's resources is the FMU's own start values;
- base parameters (count, rank gap, τ = Y_b K π);
- a round trip on the project's chain plant: 30 s of the UR5 plant's excitation (trajectory = 2)
  with its masses, centres of mass, inertias, rotor inertias and frictions each off by up to
  ±10 %: the identified model predicts the log's torques as well as the plant's own parameters
  and much better than the URDF's, and the FD start values it maps to have the identified base
  parameters exactly;
- `python -m manipulator_fd.commission LOG --fd ManipulatorFD_ur5.fmu`: thresholds of N joints
  from the replay; and the refusals: logs whose columns do not fit the FMU, non-finite values,
  logs that do not excite the arm.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from manipulator_fd import chain_identify as ci
from manipulator_fd import cli
from manipulator_fd import chain_regressor as cr
from manipulator_fd import commission as com
from manipulator_fd import identify as idf
from manipulator_fd.arm import chain_error, start_values
from manipulator_fd.thresholds import residual_maxima
from manipulator_fd.master import replay
from manipulator_fd.robots import ERD, write_urdf

pytestmark = pytest.mark.timeout(120)

#: Pinocchio's order of a body's dynamic parameters (m, mc, Ixx Ixy Iyy Ixz Iyz Izz) at ours
#: (m, mc, Ixx Iyy Izz Ixy Ixz Iyz).
PIN_ORDER = [0, 1, 2, 3, 4, 6, 9, 5, 7, 8]
TOL = 1e-9
#: The perturbed plant's spread and seed, and the log's length [s].
SPREAD, SEED, DURATION = 0.10, 31, 30.0

PRISMATIC_URDF = """<?xml version="1.0"?>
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
  <joint name="fix" type="fixed"><parent link="l2"/><child link="l2b"/><origin xyz="0.1 0 0.05" rpy="0.5 0 0"/></joint>
  <link name="l2b"><inertial><origin xyz="0 0.02 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0015"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2b"/><child link="l3"/>
    <origin xyz="0.4 0 0" rpy="0 -0.7 0.3"/><axis xyz="1 -1 0.5"/>
    <limit lower="-3" upper="3" effort="30" velocity="2"/></joint>
  <link name="l3"><inertial><origin xyz="0.03 0.02 0.08"/><mass value="0.8"/>
    <inertia ixx="0.002" ixy="0" ixz="0.0002" iyy="0.003" iyz="0" izz="0.0015"/></inertial></link>
  <joint name="tool" type="fixed"><parent link="l3"/><child link="flange"/><origin xyz="0 0 0.1"/></joint>
  <link name="flange"/>
</robot>
"""


def urdf_path(name: str, tmp: Path) -> Path:
    if name in ("ur5", "panda"):
        return write_urdf(name, tmp)
    if name == "kinova":
        return ERD / "kinova_description/robots/kinova.urdf"
    path = tmp / "rpr.urdf"
    path.write_text(PRISMATIC_URDF)
    return path


def pin_configuration(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's q for joint positions q: continuous joints take (cos q, sin q)."""
    parts = []
    for i, qi in enumerate(q):
        parts.append([np.cos(qi), np.sin(qi)] if model.joints[i + 1].nq == 2 else [qi])
    return np.concatenate(parts)


def rel(a, b) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), np.finfo(float).tiny))


@pytest.mark.parametrize("robot,dof", [("ur5", 6), ("panda", 7), ("kinova", 6), ("rpr", 3)])
def test_the_regressor_is_pinocchios(tmp_path, robot, dof):
    """Y against pin.computeJointTorqueRegressor (its dynamic parameters mapped to ours) and Y π
    against pin.rnea on 200 random states, to 1e-9 relative; the bodies (fixed joints merged) are
    Pinocchio's model.inertias (measured: 1e-15 relative, printed)."""
    path = urdf_path(robot, tmp_path)
    chain = cr.chain_from_urdf(path.read_text())
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    assert chain.n == model.nv == dof and [j.name for j in chain.joints] == list(model.names)[1:]
    pi = chain.parameters()
    mine = pi[:10 * dof].reshape(dof, 10)
    theirs = np.array([model.inertias[i + 1].toDynamicParameters()[PIN_ORDER] for i in range(dof)])
    assert rel(mine, theirs) < 1e-12
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-2, 2, (200, dof)) for _ in range(3))
    Y = chain.regressor(q, qd, qdd)
    worst_y = worst_tau = 0.0
    for k in range(len(q)):
        pq = pin_configuration(model, q[k])
        yp = pin.computeJointTorqueRegressor(model, data, pq, qd[k], qdd[k]).reshape(dof, dof, 10)
        ours = Y[k, :, :10 * dof].reshape(dof, dof, 10)
        worst_y = max(worst_y, rel(ours, yp[:, :, PIN_ORDER]))
        worst_tau = max(worst_tau, rel(Y[k, :, :10 * dof] @ pi[:10 * dof], pin.rnea(model, data, pq, qd[k], qdd[k])))
    print(f"{robot}: Y {worst_y:.2g}, Y pi {worst_tau:.2g} relative to Pinocchio")
    assert worst_y < TOL and worst_tau < TOL


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_y_pi_is_the_fds_model_with_rotors_and_friction(dist, robot):
    """The chain of the FD FMU's resources (URDF and side file): Y π = rnea + kr² J_m q̈ + F_v q̇
    + F_c tanh(q̇ / v_c), the FD's model, and the chain's m, com, I, Jm, kr, Fv, Fc, g,
    coulomb_velocity are the FMU's start values (the reader mirrors the Rust one's merging)."""
    fd = str(dist / f"ManipulatorFD_{robot}.fmu")
    chain = cr.read_fmu_chain(fd)
    start = start_values(fd)
    values = chain.fd_params()
    assert max(abs(values[k] - start[k]) / max(abs(start[k]), 1e-300) for k in values) < 1e-12
    import zipfile
    with zipfile.ZipFile(fd) as z:
        model = pin.buildModelFromXML(z.read(cr.URDF_RESOURCE).decode())
    model.gravity.linear = np.array([0.0, 0.0, -chain.g])
    data = model.createData()
    rng = np.random.default_rng(4)
    q, qd, qdd = (rng.uniform(-2, 2, (50, chain.n)) for _ in range(3))
    tau = chain.torque(q, qd, qdd)
    arm = np.array([j.kr**2 * j.jm for j in chain.joints])
    fv, fc = np.array([j.fv for j in chain.joints]), np.array([j.fc for j in chain.joints])
    assert arm.all() and fv.all() and fc.all()
    for k in range(len(q)):
        want = (pin.rnea(model, data, q[k], qd[k], qdd[k]) + arm * qdd[k] + fv * qd[k]
                + fc * np.tanh(qd[k] / chain.coulomb_velocity))
        assert rel(tau[k], want) < TOL


def test_the_reader_refuses_what_the_chain_fd_refuses():
    """A branching tree, a mimic joint, a moving body without an inertial: named."""
    branch = PRISMATIC_URDF.replace('<origin xyz="0 0 0.1"/></joint>\n  <link name="flange"/>',
                            '<origin xyz="0 0 0.1"/></joint>\n  <link name="flange"/>\n'
                            '  <joint name="j4" type="revolute"><parent link="l2b"/><child link="l4"/></joint>'
                            '<link name="l4"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>')
    with pytest.raises(cr.ChainError, match="'j3' and 'j4' both hang from the body of joint 'j2'"):
        cr.chain_from_urdf(branch)
    with pytest.raises(cr.ChainError, match="'j2' is a mimic joint"):
        cr.chain_from_urdf(PRISMATIC_URDF.replace('<axis xyz="0.6 0 0.8"/>', '<axis xyz="0.6 0 0.8"/><mimic joint="j1"/>'))
    # The massless flange behind a fixed joint adds nothing; a moving body with nothing is refused.
    empty = PRISMATIC_URDF.replace('<link name="l3"><inertial><origin xyz="0.03 0.02 0.08"/><mass value="0.8"/>\n'
                                   '    <inertia ixx="0.002" ixy="0" ixz="0.0002" iyy="0.003" iyz="0" izz="0.0015"/></inertial></link>',
                                   '<link name="l3"/>')
    with pytest.raises(cr.ChainError, match="the body of joint 'j3'.*has no inertial"):
        cr.chain_from_urdf(empty)


@pytest.mark.parametrize("robot,count,dropped", [("ur5", 52, 1e-12), ("panda", 62, 1e-12), ("kinova", 52, 1e-8),
                                                  ("xarm7", 62, 1e-5), ("rpr", 21, 1e-12)])
def test_the_base_parameters(dist, tmp_path, robot, count, dropped):
    """The pivoted QR's rank, with the tolerance RANK_TOL in a wide gap (kept |R_kk|/|R_11| above
    0.1, dropped below `dropped`: the Kinova's and the xArm7's largest dropped ones, 1.4e-9 and
    4e-6, are dependent combinations but for their URDFs' rounded angles), and τ = Y_b K π for any
    π on other random states (to the dropped size)."""
    if robot in ("ur5", "panda"):
        chain = cr.read_fmu_chain(str(dist / f"ManipulatorFD_{robot}.fmu"))
    else:
        path = ERD / "xarm_description/urdf/xarm7.urdf" if robot == "xarm7" else urdf_path(robot, tmp_path)
        chain = cr.chain_from_urdf(path.read_text())
    base = ci.base_set(chain)
    print(f"{robot}: {base.size} base parameters of {chain.n_parameters}, gap {base.gap}")
    assert base.size == count
    assert base.gap[0] > 0.1 and base.gap[1] < dropped and ci.RANK_TOL >= 10 * dropped
    rng = np.random.default_rng(8)
    q, qd, qdd = ci.random_states(chain, 100, seed=9, velocity=2.0, acceleration=3.0)
    Y = chain.regressor(q, qd, qdd)
    for pi in (chain.parameters(), rng.normal(size=chain.n_parameters)):
        assert rel(base.regressor(q, qd, qdd) @ base.of(pi), Y @ pi) < max(1e-10, 10 * dropped)
    # The friction parameters are base parameters of their own.
    assert set(range(11 * chain.n, 13 * chain.n)) <= set(base.columns)


# -- the round trip on the UR5 chain plant -------------------------------------------------------


def perturbed(plant: str, spread: float = SPREAD, seed: int = SEED) -> dict:
    """The plant ±spread off (m, com, I, Jm, Fv, Fc), as `arm.chain_error` draws it."""
    return chain_error(plant, spread, seed)


def chain_joints(fmu: str) -> int:
    from manipulator_fd.master import joints
    return joints(fmu)


@pytest.fixture(scope="module")
def ur5(dist):
    return str(dist / "ManipulatorFD_ur5.fmu"), str(dist / "ManipulatorPlant_ur5.fmu")


@pytest.fixture(scope="module")
def ur5_plant_params(ur5):
    return perturbed(ur5[1])


@pytest.fixture(scope="module")
def ur5_log(ur5, ur5_plant_params, tmp_path_factory):
    """30 s of the perturbed UR5 plant on its excitation (trajectory = 2), as commission --plant
    records it."""
    path = tmp_path_factory.mktemp("chain") / "ur5.csv"
    return idf.record_excitation(ur5[1], str(path), ur5_plant_params, duration=DURATION)


@pytest.fixture(scope="module")
def ur5_identified(ur5, ur5_log):
    return ci.identify_chain(com.read_fd_log(ur5_log, ur5[0]), cr.read_fmu_chain(ur5[0]))


def test_the_identified_model_predicts_the_logs_torques(ur5, ur5_log, ur5_plant_params, ur5_identified):
    """On the perturbed plant's log: the fit is excited (condition number, every base
    parameter's std well inside the refusal bounds), the identified base parameters are the
    plant's within a few std, the identified model's torque RMS per joint is the plant's own
    parameters' (the sensor noise and the filter's floor), the URDF's several times larger; the
    mapped FD parameters have the identified base parameters (exact) and are physical."""
    r = ur5_identified
    chain = r.base.chain
    print(r.summary())
    assert r.cond < ci.COND_MAX / 10 and r.share.max() < ci.REL_STD_MAX / 5
    # The equations of joints below STICTION_VELOCITY are left out (measured 15 % of them).
    log = com.read_fd_log(ur5_log, ur5[0])
    _, qd, _, _ = idf._filtered(log, r.cutoff)
    idx = np.nonzero((log.t >= log.t[0] + idf.T_SKIP) & (log.t <= log.t[-1] - 0.5))[0][::10]
    assert np.array_equal(r.excluded, np.abs(qd[idx]) < ci.STICTION_VELOCITY) and 0 < r.excluded.mean() < 0.3
    true = chain.with_fd_params(ur5_plant_params)
    z = (r.beta - r.base.of(true.parameters())) / r.std
    print(f"(beta_hat - beta_plant) / std: max {np.abs(z).max():.2f}, RMS {np.sqrt(np.mean(z**2)):.2f}")
    assert np.abs(z).max() < 6
    # The torques: identified as good as the plant's parameters, the URDF's several times worse.
    q, qd, qdd, tau = idf._filtered(log, r.cutoff)
    rms_true = np.sqrt(np.mean((tau[idx] - true.torque(q[idx], qd[idx], qdd[idx])) ** 2, axis=0))
    print(f"torque RMS [N.m] identified {r.rms}, plant's own {rms_true}, URDF {r.rms_urdf}")
    assert np.all(r.rms < 1.02 * rms_true) and np.all(r.rms <= r.rms_urdf)
    # The model error itself, against the plant's model on the log's motion (no noise): the
    # identified model's a small share of the URDF's on every joint.
    Yb = r.base.regressor(q[idx], qd[idx], qdd[idx])
    beta_true = r.base.of(true.parameters())
    err = np.sqrt(np.mean((Yb @ (r.beta - beta_true)) ** 2, axis=0))
    err_urdf = np.sqrt(np.mean((Yb @ (r.base.of(chain.parameters()) - beta_true)) ** 2, axis=0))
    print(f"model error RMS [N.m] identified {err}, URDF {err_urdf}")
    assert np.all(err < 0.1 * err_urdf)
    # Back to the FD's parameters: exact base parameters, physical bodies, Jm from kr.
    mapped = chain.with_fd_params(r.fd_params)
    assert rel(r.base.of(mapped.parameters()), r.beta) < 1e-9
    assert all(cr.consistent(mapped.parameters()[10 * i:10 * i + 10]) for i in range(chain.n))
    assert all(j.jm >= 0 and j.kr == k.kr for j, k in zip(mapped.joints, chain.joints))
    assert set(r.fd_params) == set(chain.fd_params())


def test_an_unphysical_smallest_correction_is_made_physical_in_the_null_space(dist, ur5):
    """The base parameters of a ±10 % plant (seed 1: the smallest correction of the URDF's
    parameters toward them makes body 3's inertia about its centre of mass indefinite; its
    smallest eigenvalue is 0.004 of the largest in the URDF): a step in the null space of K makes
    the set physical with the same base parameters (exact), and a note says so."""
    chain = cr.read_fmu_chain(ur5[0])
    base = ci.base_set(chain)
    beta = base.of(chain.with_fd_params(perturbed(ur5[1], SPREAD, 1)).parameters())
    notes = []
    theta = ci.physical_parameters(base, beta, np.full(base.size, 1e-3), chain.parameters(), notes)
    assert all(cr.consistent(theta[10 * i:10 * i + 10]) for i in range(chain.n))
    assert rel(base.of(theta), beta) < 1e-9
    assert len(notes) == 1 and "null space of K" in notes[0], notes


def test_an_unreachable_base_parameter_shrinks_the_correction_toward_the_urdf(ur5):
    """A base parameter no physical set has (the armature of joint 5, a base parameter of its own,
    negative): the correction is shrunk until every body and armature is physical, and a note
    says by how much and what it leaves of the base parameters."""
    chain = cr.read_fmu_chain(ur5[0])
    base = ci.base_set(chain)
    names = chain.parameter_names()
    pure = [k for k in range(base.size) if np.count_nonzero(base.K[k]) == 1 and names[base.columns[k]].startswith("Ia")]
    assert pure, "no armature is a base parameter of its own"
    beta = base.of(chain.parameters())
    beta[pure[0]] = -0.05
    notes = []
    theta = ci.physical_parameters(base, beta, np.full(base.size, 1e-3), chain.parameters(), notes)
    assert all(cr.consistent(theta[10 * i:10 * i + 10]) for i in range(chain.n)) and np.all(theta[60:66] >= 0)
    assert len(notes) == 1 and "of the smallest correction of the URDF's parameters is applied" in notes[0], notes


# -- the command ----------------------------------------------------------------------------------


def test_commission_writes_the_chain_fds_model_and_thresholds(ur5, ur5_log, ur5_identified, tmp_path):
    """`commission LOG --fd ManipulatorFD_ur5.fmu` (one law, the log alone, to keep it short):
    the identified model and T_tau, T_q with c_q_rev, T_kink for the 6 joints: T_tau margin x
    FIXED_HEADROOM x the maxima of the log replayed through the FD with that model (of |dtau_hat|
    less the FD's allowances), T_q with its reversal allowance bounding margin x T_Q_HEADROOM x |rho| at every
    sample of that replay, T_kink 3 x its kink_slope."""
    out = tmp_path / "fd.json"
    assert cli.main(["commission", ur5_log, "--fd", ur5[0], "--out", str(out), "--law", "2",
                     "--noise-margin", "1"]) == 0
    values = json.loads(out.read_text())
    n = 6
    thresholds = {f"{x}[{j}]" for x in ("T_tau", "T_q", "c_q_rev", "T_kink") for j in range(1, n + 1)}
    assert set(values) == set(ur5_identified.fd_params) | thresholds | set(com.SAMPLING) | set(com.CHAIN_ST) | {"law"}
    assert {k: values[k] for k in ur5_identified.fd_params} == ur5_identified.fd_params
    log = com.read_fd_log(ur5_log, ur5[0])
    model = {k: values[k] for k in ur5_identified.fd_params}
    t_q = {f"{x}[{j}]": values[f"{x}[{j}]"] for x in ("T_q", "c_q_rev") for j in range(1, n + 1)}
    sampling = {k: values[k] for k in {**com.SAMPLING, **com.CHAIN_ST}}
    run = replay(ur5[0], log.tau, log.q_meas, {**model, **sampling, "law": 2, **t_q,
                                               **{f"T_kink[{j}]": com.KINK_PROBE for j in range(1, n + 1)}})
    tau, rho = residual_maxima(run, 1.0)
    kink = np.abs(run.stack("kink_slope")[run.t > 1.0]).max(axis=0)
    # The FD as built has the reversal allowance T_rev = F_c (threshold mode 2): T_tau covers what
    # it leaves of |dtau_hat| and the sliding floor, less than the maxima near the reversals, never 0.
    fixed = com.fixed_part(run, 1.0, [com.fd_start(ur5[0], f"T_tau[{j}]") for j in range(1, n + 1)])
    assert np.all(fixed <= tau) and np.any(fixed < 0.9 * tau) and np.all(fixed > 0)
    assert [values[f"T_tau[{j}]"] for j in range(1, n + 1)] == pytest.approx(com.MARGIN * com.FIXED_HEADROOM * fixed, rel=1e-12)
    # T_q_eff bounds margin x headroom x |rho_k^(i)| at every sample, with a fixed part below the
    # fixed rule's at the same factor.
    after = run.t > 1.0
    rho_k = com.rho_per_sample(run, after)
    need = com.MARGIN * com.T_Q_HEADROOM * rho_k
    assert np.all(need <= run.stack("T_q_eff")[after] * (1 + 1e-9))
    base = np.array([values[f"T_q[{j}]"] for j in range(1, n + 1)])
    assert np.all(base > 0) and np.all(base <= com.MARGIN * com.T_Q_HEADROOM * rho * (1 + 1e-9))
    assert all(values[f"c_q_rev[{j}]"] >= 0 for j in range(1, n + 1))
    assert [values[f"T_kink[{j}]"] for j in range(1, n + 1)] == pytest.approx(com.KINK_MARGIN * kink, rel=1e-12)
    # The identified model takes the URDF's error out of the replay's floor (measured: printed).
    urdf = replay(ur5[0], log.tau, log.q_meas, {**{k: values[k] for k in com.SAMPLING}, "law": 2})
    before = residual_maxima(urdf, 1.0)[0]
    print(f"max |dtau_hat| on the log [N.m]: URDF model {np.round(before, 3)}, identified {np.round(tau, 3)}")
    # Measured: joint 1's floor is the FD's own on this draw (0.133 both at 8ba42ea; 0.144 against
    # 0.128 with the ABA's arithmetic); joints 2, 3: 0.95, 0.74 -> 0.16, 0.20.
    assert np.all(tau < 1.2 * before) and np.all(tau[1:3] < 0.5 * before[1:3])


def _write(path: Path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return str(path)


def _refused(capsys, argv) -> str:
    assert cli.main(["commission", *argv]) == 2
    return capsys.readouterr().err


def test_a_log_that_does_not_fit_the_fmu_is_refused_naming_n_and_the_columns(ur5, ur5_log, dist, tmp_path, capsys):
    """The 6-joint log against the 3-link FD, a 3-joint log against the UR5's, a missing and an
    extra column: exit code 2, no output, the FMU's N and the offending columns named."""
    fd3 = str(dist / "ManipulatorFD.fmu")
    out = tmp_path / "none.json"
    err = _refused(capsys, [ur5_log, "--fd", fd3, "--out", str(out)])
    assert "ManipulatorFD.fmu, whose N = 3 joints need exactly the columns time, tau[1..3], q_meas[1..3]" in err
    assert "unexpected tau[4..6], q_meas[4..6]" in err and "the log has time, tau[1..6], q_meas[1..6]" in err
    with open(ur5_log, newline="") as f:
        rows = list(csv.reader(f))[:12001]
    header = rows[0]
    three = _write(tmp_path / "three.csv", header[:4] + header[7:10], [r[:4] + r[7:10] for r in rows[1:]])
    err = _refused(capsys, [three, "--fd", ur5[0], "--out", str(out)])
    assert "ManipulatorFD_ur5.fmu, whose N = 6 joints" in err and "missing tau[4..6], q_meas[4..6]" in err
    cut = header.index("q_meas[3]")
    missing = _write(tmp_path / "missing.csv", header[:cut] + header[cut + 1:], [r[:cut] + r[cut + 1:] for r in rows[1:]])
    err = _refused(capsys, [missing, "--fd", ur5[0], "--out", str(out)])
    assert "N = 6" in err and "missing q_meas[3];" in err
    extra = _write(tmp_path / "extra.csv", header + ["q[1]"], [r + ["0"] for r in rows[1:]])
    err = _refused(capsys, [extra, "--fd", ur5[0], "--out", str(out)])
    assert "N = 6" in err and "unexpected q[1]" in err
    assert not out.exists()


def test_a_non_finite_value_is_refused_naming_its_row_and_column(ur5, ur5_log, tmp_path, capsys):
    with open(ur5_log, newline="") as f:
        rows = list(csv.reader(f))[:12001]
    rows[4321][rows[0].index("tau[5]")] = "nan"
    bad = _write(tmp_path / "nan.csv", rows[0], rows[1:])
    err = _refused(capsys, [bad, "--fd", ur5[0], "--out", str(tmp_path / "none.json")])
    assert "line 4322 (data row 4321): non-finite value nan in column tau[5]" in err


def _plant_log(plant: str, params: dict, duration: float) -> idf.Log:
    from fmpy import simulate_fmu

    n = chain_joints(plant)
    cols = idf.log_columns(n)[1:]
    r = simulate_fmu(plant, stop_time=duration, step_size=idf.TS, output_interval=idf.TS,
                     start_values={**params, "trajectory": 2}, output=cols)
    return idf.Log(t=r["time"], tau=np.column_stack([r[c] for c in cols[:n]]),
                   q_meas=np.column_stack([r[c] for c in cols[n:]]))


def test_a_log_that_does_not_excite_the_arm_is_refused(ur5, ur5_plant_params):
    """The wrist at rest (its excitation off): refused, the joints that do not move named. The
    whole excitation at 0.3 x its amplitude (every joint moves, over 0.15-0.2 rad): refused by
    the std of the worst base parameter against its scale, named with its value, its std and
    the log's duration and motion (measured: Ixx[2]-led, 2.2 % > 1 %)."""
    fd, plant = ur5
    chain = cr.read_fmu_chain(fd)
    start = start_values(plant)
    coeff = [f"exc_{ab}[{j},{k}]" for ab in "ab" for j in range(1, 7) for k in range(1, 6)]
    wrist = {c: 0.0 for c in coeff if int(c.split("[")[1].split(",")[0]) >= 4}
    with pytest.raises(idf.IdentificationError, match=r"joint\(s\) 4 \(0 of \d+ samples\), 5 .*, 6 .* move faster than 0.05"):
        ci.identify_chain(_plant_log(plant, {**ur5_plant_params, **wrist}, 15.0), chain)
    small = {c: 0.3 * start[c] for c in coeff}
    with pytest.raises(idf.IdentificationError) as e:
        ci.identify_chain(_plant_log(plant, {**ur5_plant_params, **small}, 30.0), chain)
    msg = str(e.value)
    print(msg)
    assert "does not excite the base parameters" in msg and "% of its scale" in msg and "the worst" in msg
    assert "the log is 30.0 s long and its joints move over" in msg

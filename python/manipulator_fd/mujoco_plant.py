"""MuJoCo as an independent plant: the arm, its 1 kHz controller, sensors and faults simulated by
another engine than the project's, driving a robot's FD FMU (``cargo build-fmu --robot``).

    manipulator-fd mujoco record --robot ur5 --out log.csv [--duration S]
    manipulator-fd mujoco run --robot ur5 [--fault actuator:2:-15:4] [--fault sensor:3:2:4]

(``manipulator-fd mujoco record --help`` and ``manipulator-fd mujoco run --help`` list the options;
``python -m manipulator_fd.mujoco_plant`` is the same.)

The project's plant (ManipulatorPlant_<robot>.fmu) and FD share one rigid-body code and one
friction law, so a diagnosis that holds on it may hold only for that reason. Here nothing of the
project's simulates the arm:

- **the arm**: MuJoCo's own URDF import (fixed joints fused into their parent body, no inertia
  from geometry) of the URDF ``cargo build-fmu --robot`` takes, with the TOML side file's drive
  data as MuJoCo's joint properties: armature = kr² jm, damping = fv and frictionloss = fc, the
  dry friction MuJoCo solves as a constraint (it sticks: no tanh(q̇ / v_c) as in the FD's model);
  or an MJCF file as it is. A seeded model error scales every body's mass and inertia and every
  joint's armature, damping and frictionloss (``load_urdf(error=...)``); the FD and the
  controller keep the URDF's values.
- **the controller** (not the plant FMU's PD + gravity): computed torque, τ = M̂(q̄)(q̈_r +
  K_d (q̇_r − v̂) + K_p (q_r − q̄)) + ĉ(q̄, v̂) + ĝ(q̄) + F̂_v v̂ on a second, unperturbed MuJoCo model,
  at 1 kHz with zero-order hold, clipped at the URDF's <limit effort>.
- **the sensor**: quantize(q + white noise) per joint, seeded.
- **the faults**: an actuator fault Δτ_j added to the applied torque, a sensor fault Δq_j added to
  the measurement (the controller sees it too), each a step or a ramp from t_f. The FD gets the
  commanded τ (without Δτ) and q̄.

Library: ``load_robot``, ``load_urdf``, ``load_mjcf`` (an ``Arm``), ``sine_reference``,
``excitation_reference``, ``torque_check``, ``ComputedTorque``, ``Sensor``, ``Fault``,
``simulate`` (a ``Result``, with the FD FMU or without), ``verdict``, ``write_log``, ``table``.
"""

from __future__ import annotations

import copy
import csv
import math
import os
import sys
import tempfile
import time
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

#: Sampling period of the controller, the sensors and the FD [s].
TS = 1e-3
#: MuJoCo steps per sample (timestep TS / SUBSTEPS = 0.25 ms).
SUBSTEPS = 4
#: Default sensor noise (standard deviation) [rad].
NOISE_STD = 2e-5
#: Default encoder resolution: bits per turn (2π) of the joint.
ENCODER_BITS = 20
#: Default closed-loop bandwidth of the computed-torque controller [Hz] and its damping ratio.
BANDWIDTH = 5.0
DAMPING = 1.0
#: Time constant of the first-order low-pass on the differenced measurement [s].
VELOCITY_FILTER = 2e-3
#: Length of the smooth start of every reference [s].
T_RAMP = 1.0
#: The side file's keys (crates/robot/src/chain/urdf.rs): the file's and a joint's.
SIDE_KEYS = {"gravity", "coulomb_velocity", "joints"}
SIDE_JOINT_KEYS = {"jm", "kr", "fv", "fc", "tau_max", "q_offset", "q_amp", "q_freq"}
#: Defaults of the reference where the side file gives none (the chain plant's): the largest
#: amplitude [rad] and the frequency range [Hz] spread from the first joint to the last.
Q_AMP_MAX = 0.3
Q_FREQ_SPREAD = (0.2, 0.5)
#: FD residuals are held at 0 for this long after the start (the FD's default t_settle) [s].
T_SETTLE = 1.0
#: Default length of a recorded fault-free log (``manipulator-fd mujoco record``) [s].
RECORD_DURATION = 60.0
#: Default length of a coupled run (``manipulator-fd mujoco run``) [s].
T_END = 8.0
#: Default seeds: of the model error (`perturb`), of the sensor noise (`Sensor`) and of the
#: excitation's phases (`excitation_reference`).
ERROR_SEED = 0
NOISE_SEED = 1
TRAJECTORY_SEED = 1

REPO = Path(__file__).resolve().parents[2]


class PlantError(ValueError):
    """Bad input: the message names the file, the element and the value."""


# -- the URDF and the side file -------------------------------------------------------------------


@dataclass
class UrdfJoint:
    """A moving joint of a URDF, with what MuJoCo's import does not keep."""

    name: str
    kind: str
    lower: float
    upper: float
    effort: float
    velocity: float
    damping: float
    friction: float


def _float(el, attr: str, default: float, what: str) -> float:
    text = None if el is None else el.get(attr)
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise PlantError(f"{what}: {attr}={text!r} is not a number") from None


def urdf_chain(root: ET.Element, path: str) -> list[UrdfJoint]:
    """The moving joints of the URDF `root` (read from `path`, for messages), root link first.

    Refused with the element named: a joint to an undefined link, a link with two parent joints,
    several roots, floating/planar joints, mimic joints, two moving joints on one body (a tree)."""
    links = [l.get("name") for l in root.findall("link")]
    joints = root.findall("joint")
    parent_of, children = {}, {name: [] for name in links}
    for j in joints:
        name = j.get("name")
        kind = j.get("type")
        if kind in ("floating", "planar"):
            raise PlantError(f"{path}: joint {name!r} is {kind}; a serial arm has revolute, continuous, "
                             "prismatic and fixed joints")
        if j.find("mimic") is not None and kind != "fixed":
            raise PlantError(f"{path}: joint {name!r} is a mimic joint (its motion is tied to another's)")
        p, c = j.find("parent").get("link"), j.find("child").get("link")
        for link in (p, c):
            if link not in children:
                raise PlantError(f"{path}: joint {name!r} names link {link!r}, which the URDF does not define")
        if c in parent_of:
            raise PlantError(f"{path}: link {c!r} is the child of joints {parent_of[c].get('name')!r} and {name!r}")
        parent_of[c] = j
        children[p].append(j)
    roots = [l for l in links if l not in parent_of]
    if len(roots) != 1:
        raise PlantError(f"{path}: {len(roots)} root links ({', '.join(map(repr, roots))}); a serial arm has one")
    out: list[UrdfJoint] = []
    # Depth first, carrying the moving joint whose body each link belongs to (None: the base).
    stack, owner_child = [(roots[0], None)], {}
    while stack:
        link, owner = stack.pop()
        for j in children[link]:
            name, kind = j.get("name"), j.get("type")
            child = j.find("child").get("link")
            if kind == "fixed":
                stack.append((child, owner))
                continue
            if owner in owner_child:
                body = "the fixed base" if owner is None else f"the body of joint {owner!r}"
                raise PlantError(f"{path}: joints {owner_child[owner]!r} and {name!r} both move {body}: "
                                 "a tree, not a serial chain")
            owner_child[owner] = name
            lim, dyn = j.find("limit"), j.find("dynamics")
            what = f"{path}, joint {name!r}"
            lower, upper = _float(lim, "lower", 0.0, what), _float(lim, "upper", 0.0, what)
            if kind == "continuous" or not upper > lower:
                lower, upper = -math.inf, math.inf
            effort = _float(lim, "effort", 0.0, what)
            velocity = _float(lim, "velocity", 0.0, what)
            out.append(UrdfJoint(name, kind, lower, upper, effort if effort > 0 else math.inf,
                                 velocity if velocity > 0 else math.inf,
                                 _float(dyn, "damping", 0.0, what), _float(dyn, "friction", 0.0, what)))
            stack.append((child, name))
    return out


def read_side_file(path: str | Path, joints: list[str]) -> dict:
    """The side file at `path`, checked against the URDF's moving joints `joints`: unknown keys,
    joints the URDF does not move and values that are not numbers are errors."""
    try:
        with open(path, "rb") as f:
            side = tomllib.load(f)
    except OSError as e:
        raise PlantError(f"{path}: cannot read the side file ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise PlantError(f"{path}: not TOML ({e})") from None
    for key in side:
        if key not in SIDE_KEYS:
            raise PlantError(f"{path}: unknown key {key!r} (one of {', '.join(sorted(SIDE_KEYS))})")
    for key in ("gravity", "coulomb_velocity"):
        if key in side and not isinstance(side[key], (int, float)):
            raise PlantError(f"{path}: {key} = {side[key]!r} is not a number")
    for name, entry in side.get("joints", {}).items():
        if name not in joints:
            raise PlantError(f"{path}: [joints.{name}] is not a moving joint of the URDF "
                             f"(its moving joints: {', '.join(joints)})")
        for key, value in entry.items():
            if key not in SIDE_JOINT_KEYS:
                raise PlantError(f"{path}: [joints.{name}] unknown key {key!r} "
                                 f"(one of {', '.join(sorted(SIDE_JOINT_KEYS))})")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise PlantError(f"{path}: [joints.{name}] {key} = {value!r} is not a finite number")
        for key in ("jm", "fv", "fc"):
            if entry.get(key, 0.0) < 0:
                raise PlantError(f"{path}: [joints.{name}] {key} = {entry[key]!r} is negative")
    return side


def mujoco_urdf(root: ET.Element) -> str:
    """The URDF text MuJoCo is given: visual and collision geometry removed (their meshes, named
    by package:// paths, cannot be found, and the plant needs no contacts), simulator plug-ins
    removed, and a <mujoco><compiler> that fuses the bodies of fixed joints into their parent,
    takes every inertia from <inertial> (none from geometry) and keeps no visual element."""
    root = copy.deepcopy(root)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for tag in ("gazebo", "transmission", "mujoco"):
        for el in root.findall(tag):
            root.remove(el)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", fusestatic="true", inertiafromgeom="false", discardvisual="true",
                  balanceinertia="false", angle="radian", autolimits="true")
    return ET.tostring(root, encoding="unicode")


# -- the arm --------------------------------------------------------------------------------------


@dataclass
class Arm:
    """An arm in MuJoCo: the simulated plant `model` and the unperturbed `nominal` model the
    controller computes with, the moving joints in chain order (index j - 1 is FD joint j), and
    what the reference, the controller and the FD need per joint."""

    name: str
    source: str
    model: mujoco.MjModel
    nominal: mujoco.MjModel
    joints: list[str]
    tau_max: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_max: np.ndarray
    q_offset: np.ndarray
    q_amp: np.ndarray
    q_freq: np.ndarray
    #: The nominal drive data: jm, kr, fv, fc per joint (as the FD's model has them).
    jm: np.ndarray
    kr: np.ndarray
    fv: np.ndarray
    fc: np.ndarray
    gravity: float = 9.81
    coulomb_velocity: float = 0.01
    #: Factors of the model error applied to `model` (name -> array), empty without.
    error: dict = field(default_factory=dict)
    friction_scale: float = 1.0

    @property
    def n(self) -> int:
        return len(self.joints)


def _moving_joints(model: mujoco.MjModel, what: str) -> list[str]:
    """Names of the model's joints, each one dof (hinge or slide), in dof order = chain order."""
    names = []
    for i in range(model.njnt):
        kind = model.jnt_type[i]
        name = model.joint(i).name
        if kind not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise PlantError(f"{what}: joint {name!r} is a {mujoco.mjtJoint(kind).name}; "
                             "a serial arm has hinge and slide joints only")
        names.append(name)
    # A serial chain: each joint's body hangs (through fused bodies) below the previous one's.
    for i in range(1, model.njnt):
        b, prev = model.jnt_bodyid[i], model.jnt_bodyid[i - 1]
        while b not in (prev, 0):
            b = model.body_parentid[b]
        if b != prev:
            raise PlantError(f"{what}: joint {names[i]!r} does not hang below joint {names[i - 1]!r}: not a serial chain")
    return names


def _one_line(e: Exception) -> str:
    return "; ".join(line.strip() for line in str(e).splitlines() if line.strip())


def _compile(xml: str, what: str) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as e:
        raise PlantError(f"{what}: MuJoCo refused the model: {_one_line(e)}") from None


def _set_drives(model: mujoco.MjModel, arm: Arm, friction_scale: float) -> None:
    """The side file's drive data as MuJoCo's joint properties, and the solver settings."""
    model.dof_armature[:] = arm.kr ** 2 * arm.jm
    model.dof_damping[:] = arm.fv
    model.dof_frictionloss[:] = friction_scale * arm.fc
    model.opt.gravity[:] = (0.0, 0.0, -arm.gravity)
    model.opt.timestep = TS / SUBSTEPS
    # Implicit in the velocity terms: the damping and the large armature of geared joints, with
    # the wrist's light links, would need a far smaller step with the explicit Euler.
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def perturb(model: mujoco.MjModel, level: float, seed: int) -> dict:
    """Scale `model` in place: every moving body's mass and inertia (one factor for the three
    principal moments, so the inertia stays physical), every dof's armature, damping and
    frictionloss, each by its own factor uniform in [1 - level, 1 + level] from
    numpy default_rng(seed). Returns the factors by name."""
    rng = np.random.default_rng(seed)
    bodies = np.arange(1, model.nbody)
    factors = {}
    for name in ("body_mass", "body_inertia", "dof_armature", "dof_damping", "dof_frictionloss"):
        n = len(bodies) if name.startswith("body") else model.nv
        f = 1.0 + rng.uniform(-level, level, n)
        factors[name] = f
        values = getattr(model, name)
        if name == "body_mass":
            values[bodies] *= f
        elif name == "body_inertia":
            values[bodies] *= f[:, None]
        else:
            values *= f
    # Derived constants (subtree masses, the constraint solver's weights) follow the new values.
    mujoco.mj_setConst(model, mujoco.MjData(model))
    return factors


def _with_nominal(arm: Arm, model: mujoco.MjModel, error: float, seed: int) -> Arm:
    """`arm` with the plant `model`, its nominal copy and the plant's model error applied."""
    mujoco.mj_setConst(model, mujoco.MjData(model))
    arm.nominal = copy.deepcopy(model)
    # The controller's model: the file's values, and no dry friction (computed torque does not
    # compensate it; an inverse of the friction constraint would chatter).
    arm.nominal.dof_frictionloss[:] = 0.0
    if error > 0:
        arm.error = perturb(model, error, seed)
    return arm


def load_urdf(urdf: str | Path, side: str | Path | None = None, *, friction_scale: float = 1.0,
              error: float = 0.0, seed: int = ERROR_SEED) -> Arm:
    """The arm of `urdf` with the side file `side` (the pair ``cargo build-fmu --robot`` takes).

    Per joint: armature kr² jm, damping fv, frictionloss `friction_scale` × fc (0 removes the dry
    friction), the side file's values over the URDF's <dynamics damping friction>; gravity along
    −z. `error` > 0: the plant `model` (not `nominal`) perturbed by `perturb(level=error, seed)`."""
    path = str(urdf)
    try:
        root = ET.parse(path).getroot()
    except OSError as e:
        raise PlantError(f"{path}: cannot read the URDF ({e.strerror})") from None
    except ET.ParseError as e:
        raise PlantError(f"{path}: not XML ({e})") from None
    if root.tag != "robot":
        raise PlantError(f"{path}: the root element is <{root.tag}>, not a URDF <robot>")
    chain = urdf_chain(root, path)
    names = [j.name for j in chain]
    sf = read_side_file(side, names) if side is not None else {}
    entry = [sf.get("joints", {}).get(n, {}) for n in names]
    model = _compile(mujoco_urdf(root), path)
    mj_names = _moving_joints(model, path)
    if mj_names != names:
        raise PlantError(f"{path}: MuJoCo's joints {mj_names} are not the URDF's moving joints {names}")
    n = len(names)
    col = lambda key, default: np.array([float(e.get(key, d)) for e, d in zip(entry, default)])  # noqa: E731
    lower = np.array([j.lower for j in chain])
    upper = np.array([j.upper for j in chain])
    limited = np.isfinite(lower) & np.isfinite(upper)
    span = np.where(limited, upper - lower, np.inf)
    freq = [Q_FREQ_SPREAD[0] + (Q_FREQ_SPREAD[1] - Q_FREQ_SPREAD[0]) * i / max(n - 1, 1) for i in range(n)]
    arm = Arm(
        name=root.get("name", Path(path).stem), source=path, model=model, nominal=None, joints=names,
        tau_max=col("tau_max", [j.effort for j in chain]), lower=lower, upper=upper,
        velocity_max=np.array([j.velocity for j in chain]),
        q_offset=col("q_offset", np.where(limited, 0.5 * (lower + upper), 0.0)),
        q_amp=col("q_amp", np.minimum(Q_AMP_MAX, 0.25 * span)), q_freq=col("q_freq", freq),
        jm=col("jm", [0.0] * n), kr=col("kr", [1.0] * n),
        fv=col("fv", [j.damping for j in chain]), fc=col("fc", [j.friction for j in chain]),
        gravity=float(sf.get("gravity", 9.81)), coulomb_velocity=float(sf.get("coulomb_velocity", 0.01)),
        friction_scale=friction_scale)
    _set_drives(model, arm, friction_scale)
    return _with_nominal(arm, model, error, seed)


def load_mjcf(path: str | Path, side: str | Path | None = None, *, friction_scale: float = 1.0,
              error: float = 0.0, seed: int = ERROR_SEED) -> Arm:
    """An arm from an MJCF file: its joints (hinge or slide, a serial chain), in the model's order,
    with the file's armature, damping and frictionloss (scaled by `friction_scale`), torque
    limits from the joints' actuatorfrcrange; a side file, if given, overrides the drive data and
    sets the reference as for a URDF. The MJCF's contacts are kept; its actuators are disabled
    (the torques are applied as qfrc_applied)."""
    path = str(path)
    try:
        model = mujoco.MjModel.from_xml_path(path)
    except ValueError as e:
        raise PlantError(f"{path}: MuJoCo refused the model: {_one_line(e)}") from None
    names = _moving_joints(model, path)
    sf = read_side_file(side, names) if side is not None else {}
    entry = [sf.get("joints", {}).get(n, {}) for n in names]
    n = len(names)
    col = lambda key, default: np.array([float(e.get(key, d)) for e, d in zip(entry, default)])  # noqa: E731
    limited = model.jnt_limited.astype(bool)
    lower = np.where(limited, model.jnt_range[:, 0], -np.inf)
    upper = np.where(limited, model.jnt_range[:, 1], np.inf)
    span = np.where(limited, upper - lower, np.inf)
    frc = model.jnt_actfrclimited.astype(bool)
    effort = np.where(frc, np.abs(model.jnt_actfrcrange).max(axis=1), np.inf)
    freq = [Q_FREQ_SPREAD[0] + (Q_FREQ_SPREAD[1] - Q_FREQ_SPREAD[0]) * i / max(n - 1, 1) for i in range(n)]
    # The file's armature stands for kr² jm: jm = armature / kr² where the side file gives no jm.
    kr = col("kr", [1.0] * n)
    label = model.names[:model.names.index(b"\0")].decode() if model.names else ""
    arm = Arm(
        name=label or Path(path).stem, source=path, model=model, nominal=None, joints=names,
        tau_max=col("tau_max", effort), lower=lower, upper=upper, velocity_max=np.full(n, np.inf),
        q_offset=col("q_offset", np.where(limited, 0.5 * (lower + upper), 0.0)),
        q_amp=col("q_amp", np.minimum(Q_AMP_MAX, 0.25 * span)), q_freq=col("q_freq", freq),
        jm=col("jm", model.dof_armature / kr ** 2), kr=kr,
        fv=col("fv", model.dof_damping.copy()), fc=col("fc", model.dof_frictionloss.copy()),
        gravity=float(sf.get("gravity", -model.opt.gravity[2])),
        coulomb_velocity=float(sf.get("coulomb_velocity", 0.01)), friction_scale=friction_scale)
    _set_drives(model, arm, friction_scale)
    # The torques enter as qfrc_applied: the file's actuators (position servos, say) would add
    # their own forces at ctrl = 0.
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    return _with_nominal(arm, model, error, seed)


def load_robot(name: str, **kwargs) -> Arm:
    """One of the project's robots (``manipulator_fd.robots``: ur5, panda) with its side file
    robots/<name>.toml; keyword arguments as `load_urdf`."""
    from . import robots

    if name not in robots.ROBOTS:
        raise PlantError(f"unknown robot {name!r}: one of {', '.join(robots.ROBOTS)} "
                         "(or give --urdf and --side, or --mjcf)")
    out = Path(tempfile.mkdtemp(prefix=f"mujoco_{name}_"))
    urdf, side = robots.export(name, out)
    return load_urdf(urdf, side, **kwargs)


# -- the FD FMU's robot ---------------------------------------------------------------------------


def fd_joints(fd_fmu: str | Path) -> list[str]:
    """The moving joints of the robot an FD FMU was built for (its resources/robot.urdf), in
    chain order: FD joint j is the j-th."""
    try:
        with zipfile.ZipFile(fd_fmu) as z:
            text = z.read("resources/robot.urdf")
    except FileNotFoundError:
        raise PlantError(f"{fd_fmu}: no such FMU (build it with cargo build-fmu --robot)") from None
    except KeyError:
        raise PlantError(f"{fd_fmu}: has no resources/robot.urdf, so it is not a robot's FD FMU "
                         "(cargo build-fmu --robot)") from None
    except zipfile.BadZipFile:
        raise PlantError(f"{fd_fmu}: not an FMU (not a zip archive)") from None
    return [j.name for j in urdf_chain(ET.fromstring(text), f"{fd_fmu}:resources/robot.urdf")]


def check_fd(arm: Arm, fd_fmu: str | Path) -> None:
    """The arm's joints are the FD FMU's, one for one and in order; else PlantError naming both."""
    theirs = fd_joints(fd_fmu)
    if theirs != arm.joints:
        diff = [f"joint {j + 1}: {a!r} vs {b!r}" for j, (a, b) in enumerate(zip(arm.joints, theirs)) if a != b]
        if len(theirs) != arm.n:
            diff.append(f"{arm.n} joints vs {len(theirs)}")
        raise PlantError(f"{arm.source} and {fd_fmu}: the joints do not match ({'; '.join(diff)}); "
                         f"the arm's: {arm.joints}, the FD's: {theirs}")


def default_fd(robot: str) -> Path:
    """dist/ManipulatorFD_<robot>.fmu (the robot's name as `cargo build-fmu` spells it)."""
    slug = "".join(c if c.isalnum() or c == "_" else "_" for c in robot)
    return Path(os.environ.get("FMU_DIST", REPO / "dist")) / f"ManipulatorFD_{slug}.fmu"


# -- references -----------------------------------------------------------------------------------


def start_ramp(t: float, t_ramp: float = T_RAMP) -> tuple[float, float, float]:
    """s(t), ṡ, s̈ of the quintic fade-in s = 10x³ − 15x⁴ + 6x⁵, x = t / t_ramp (then 1): ṡ and s̈
    vanish at both ends, so the reference starts from rest and its acceleration is continuous."""
    if t >= t_ramp or t_ramp <= 0:
        return 1.0, 0.0, 0.0
    x = max(t, 0.0) / t_ramp
    u = 1.0 - x
    return x ** 3 * (10 - 15 * x + 6 * x * x), 30 * x * x * u * u / t_ramp, 60 * x * u * (1 - 2 * x) / t_ramp ** 2


class Reference:
    """q_r(t) = q_offset + s(t) Δ(t), with s the start ramp: ``ref(t)`` is (q, q̇, q̈)."""

    def __init__(self, q_offset, t_ramp: float = T_RAMP):
        self.q_offset = np.asarray(q_offset, float)
        self.t_ramp = t_ramp
        self.scale = 1.0

    def delta(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def __call__(self, t: float):
        s, ds, dds = start_ramp(t, self.t_ramp)
        d, dd, ddd = (self.scale * x for x in self.delta(t))
        return self.q_offset + s * d, s * dd + ds * d, s * ddd + 2 * ds * dd + dds * d


class SineReference(Reference):
    """The side file's reference: Δ_j = q_amp_j sin(2π q_freq_j t)."""

    def __init__(self, q_offset, amp, freq, t_ramp: float = T_RAMP):
        super().__init__(q_offset, t_ramp)
        self.amp, self.w = np.asarray(amp, float), 2 * np.pi * np.asarray(freq, float)

    def delta(self, t):
        sn, cs = np.sin(self.w * t), np.cos(self.w * t)
        return self.amp * sn, self.amp * self.w * cs, -self.amp * self.w ** 2 * sn


class FourierReference(Reference):
    """An excitation: Δ_j = Σ_k c_jk sin(k ω_f t + φ_jk), k = 1..K, ω_f = 2π base_freq: a
    band-limited series with period 1 / base_freq."""

    def __init__(self, q_offset, coef, phase, base_freq: float, t_ramp: float = T_RAMP):
        super().__init__(q_offset, t_ramp)
        self.coef, self.phase = np.asarray(coef, float), np.asarray(phase, float)
        self.wk = 2 * np.pi * base_freq * np.arange(1, self.coef.shape[1] + 1)
        self.period = 1.0 / base_freq

    def delta(self, t):
        arg = self.wk * t + self.phase
        sn, cs = np.sin(arg), np.cos(arg)
        return ((self.coef * sn).sum(1), (self.coef * self.wk * cs).sum(1), -(self.coef * self.wk ** 2 * sn).sum(1))


def sine_reference(arm: Arm, t_ramp: float = T_RAMP) -> SineReference:
    """The side file's sines q_offset + q_amp sin(2π q_freq t), faded in over `t_ramp`."""
    return SineReference(arm.q_offset, arm.q_amp, arm.q_freq, t_ramp)


def _envelope(ref: Reference, t_end: float, dt: float = 0.01):
    t = np.arange(0.0, t_end + dt / 2, dt)
    q, qd, qdd = map(np.array, zip(*(ref(tk) for tk in t)))
    return t, q, qd, qdd


def excitation_reference(arm: Arm, seed: int = TRAJECTORY_SEED, base_freq: float = 0.1, harmonics: int = 5,
                         margin: float = 0.1, velocity_fraction: float = 0.5, max_amplitude: float = 1.0,
                         effort_fraction: float = 0.8, t_ramp: float = T_RAMP) -> FourierReference:
    """An excitation trajectory for identification: per joint `harmonics` harmonics of
    `base_freq` with amplitudes ∝ 1/k and random phases (numpy default_rng(seed)) around
    q_offset, scaled per joint so that over the fade-in and a whole period |q − q_offset| stays
    below `max_amplitude` and `margin` inside the joint limits, and |q̇| below
    `velocity_fraction` × the URDF's velocity limit; then scaled down together (bisection) until
    the torques at perfect tracking stay below `effort_fraction` × the effort limits."""
    rng = np.random.default_rng(seed)
    n = arm.n
    coef = np.tile(1.0 / np.arange(1, harmonics + 1), (n, 1))
    ref = FourierReference(arm.q_offset, coef, rng.uniform(0, 2 * np.pi, (n, harmonics)), base_freq, t_ramp)
    _, q, qd, _ = _envelope(ref, t_ramp + ref.period, 2e-3)
    dq = np.abs(q - arm.q_offset).max(0)
    room = np.minimum(arm.q_offset - arm.lower, arm.upper - arm.q_offset) - margin
    if (room <= 0).any():
        j = int(np.argmax(room <= 0))
        raise PlantError(f"{arm.source}: joint {arm.joints[j]!r}: q_offset {arm.q_offset[j]:g} is not {margin:g} rad "
                         f"inside its limits [{arm.lower[j]:g}, {arm.upper[j]:g}]")
    # 1 % below the bounds: they hold between the samples of the envelope too.
    scale = 0.99 * np.minimum.reduce([np.minimum(room, max_amplitude) / dq,
                                      velocity_fraction * arm.velocity_max / np.abs(qd).max(0)])
    ref.coef = coef * scale[:, None]
    lo, hi = 0.0, 1.0
    if torque_check(arm, ref, t_ramp + ref.period).max() > effort_fraction:
        for _ in range(12):
            ref.scale = 0.5 * (lo + hi)
            lo, hi = (ref.scale, hi) if torque_check(arm, ref, t_ramp + ref.period).max() <= effort_fraction else (lo, ref.scale)
        ref.scale = lo
        if lo == 0.0:
            raise PlantError(f"{arm.source}: no excitation keeps the torques below {effort_fraction:g} x the effort limits")
    return ref


def torque_check(arm: Arm, ref: Reference, t_end: float, dt: float = 0.01) -> np.ndarray:
    """Peak |τ_j| / τ_max,j over [0, t_end] of the torque the reference needs at perfect tracking
    on the nominal model: M q̈ + c + g + F_v q̇ + F_c (the dry friction's largest value)."""
    m, d = arm.nominal, mujoco.MjData(arm.nominal)
    _, q, qd, qdd = _envelope(ref, t_end, dt)
    tau = np.empty_like(q)
    out = np.empty(arm.n)
    for k in range(len(q)):
        d.qpos[:], d.qvel[:] = q[k], qd[k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        d.qacc[:] = qdd[k]
        mujoco.mj_rne(m, d, 1, out)
        tau[k] = out + m.dof_armature * qdd[k] + arm.fv * qd[k] + arm.friction_scale * arm.fc * np.sign(qd[k])
    return np.abs(tau).max(0) / arm.tau_max


# -- controller, sensor, faults -------------------------------------------------------------------


class ComputedTorque:
    """Computed torque on the arm's nominal model, a 1 kHz sample at a time:
    τ = M̂(q̄)(q̈_r + K_d (q̇_r − v̂) + K_p (q_r − q̄)) + ĉ(q̄, v̂) + ĝ(q̄) + F̂_v v̂, clipped at τ_max.

    With the nominal model right, every joint's error obeys ë + 2ζω ė + ω² e = 0: K_p = ω²,
    K_d = 2ζω, ω = 2π `bandwidth`, so the torque gains are M̂(q̄) ω² and M̂(q̄) 2ζω, taken from the
    nominal mass matrix (rotors included) at every sample, and every joint is equally damped
    whatever its inertia. v̂: the backward difference of q̄, low-passed (first order, `tv`)."""

    def __init__(self, arm: Arm, bandwidth: float = BANDWIDTH, damping: float = DAMPING, tv: float = VELOCITY_FILTER):
        self.arm, self.m = arm, arm.nominal
        self.d = mujoco.MjData(self.m)
        w = 2 * np.pi * bandwidth
        self.kp, self.kd = w * w, 2 * damping * w
        self.alpha = 1.0 - math.exp(-TS / tv)
        self.v = np.zeros(arm.n)
        self.q_prev = None
        self.rne = np.zeros(arm.n)
        self.saturated = np.zeros(arm.n, dtype=int)

    def __call__(self, q_meas: np.ndarray, q_ref, qd_ref, qdd_ref) -> np.ndarray:
        if self.q_prev is None:
            self.q_prev = q_meas.copy()
        self.v += self.alpha * ((q_meas - self.q_prev) / TS - self.v)
        self.q_prev = q_meas.copy()
        a = qdd_ref + self.kd * (qd_ref - self.v) + self.kp * (q_ref - q_meas)
        m, d = self.m, self.d
        d.qpos[:], d.qvel[:], d.qacc[:] = q_meas, self.v, a
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 1, self.rne)  # rigid bodies: M_rb a + c + g; the rotors and F_v below
        tau = self.rne + m.dof_armature * a + m.dof_damping * self.v
        over = np.abs(tau) > self.arm.tau_max
        self.saturated += over
        return np.clip(tau, -self.arm.tau_max, self.arm.tau_max)


class Sensor:
    """q̄ = step · round((q + n) / step), n white with standard deviation `noise_std`, step = 2π /
    2^`bits` (an absolute encoder on the joint); seeded."""

    def __init__(self, n: int, noise_std: float = NOISE_STD, bits: int | None = ENCODER_BITS, seed: int = NOISE_SEED):
        self.n, self.std = n, noise_std
        self.step = 2 * np.pi / 2 ** bits if bits else 0.0
        self.rng = np.random.default_rng(seed)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        x = q + self.std * self.rng.standard_normal(self.n) if self.std > 0 else q.copy()
        return self.step * np.round(x / self.step) if self.step > 0 else x


@dataclass(frozen=True)
class Fault:
    """An actuator (Δτ_j [N·m], on the applied torque) or sensor (Δq_j [rad], on the measured
    position) fault of joint `joint` (1..N) from `time`: a step, or with `ramp` > 0 a ramp to
    `value` over `ramp` seconds."""

    kind: str
    joint: int
    value: float
    time: float = 4.0
    ramp: float = 0.0

    def __post_init__(self):
        if self.kind not in ("actuator", "sensor"):
            raise PlantError(f"fault kind {self.kind!r}: actuator or sensor")

    def at(self, t: float) -> float:
        if t < self.time:
            return 0.0
        return self.value * (min(1.0, (t - self.time) / self.ramp) if self.ramp > 0 else 1.0)

    def code(self, n: int) -> int:
        """The FD's code of this fault: j actuator j, N + j sensor j."""
        return self.joint if self.kind == "actuator" else n + self.joint

    def describe(self) -> str:
        unit = "N.m" if self.kind == "actuator" else "deg"
        v = self.value if self.kind == "actuator" else math.degrees(self.value)
        ramp = f" ramp {self.ramp:g} s" if self.ramp > 0 else ""
        return f"{self.kind} {self.joint} {v:+g} {unit}{ramp}"


def parse_fault(text: str) -> Fault:
    """``actuator:J:VALUE[:TIME[:RAMP]]`` (N·m) or ``sensor:J:DEGREES[:TIME[:RAMP]]``."""
    parts = text.split(":")
    try:
        kind, joint, value = parts[0], int(parts[1]), float(parts[2])
        t, ramp = (float(parts[3]) if len(parts) > 3 else 4.0), (float(parts[4]) if len(parts) > 4 else 0.0)
    except (IndexError, ValueError):
        raise PlantError(f"fault {text!r}: KIND:JOINT:VALUE[:TIME[:RAMP]], e.g. actuator:2:-15:4 or sensor:3:2:4") from None
    if len(parts) > 5:
        raise PlantError(f"fault {text!r}: at most KIND:JOINT:VALUE:TIME:RAMP")
    return Fault(kind, joint, math.radians(value) if kind == "sensor" else value, t, ramp)


# -- the coupled run ------------------------------------------------------------------------------


@dataclass
class Result:
    """One run's time series at 1 kHz (row k at t_k = k TS): the arm's and, with an FD, its outputs.
    ``tau`` is the commanded torque (what the FD gets), ``dtau`` the actuator fault added to it;
    ``fd``: the FD's ``fault``, ``t_fault``, ``dtau_hat``, ``T_tau_eff``, ``r_tau``, ``r_q``, ``q_jump``, ``q_kink``
    (columns j - 1 of joint j) and ``rho_ratio`` (`rho_ratio`: the GOS injections against T_q_eff)."""

    arm: Arm
    fault: Fault | None
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    q_meas: np.ndarray
    dtau: np.ndarray
    dq: np.ndarray
    fd: dict = field(default_factory=dict)
    #: Samples with the torque clipped at τ_max, per joint.
    saturated: np.ndarray | None = None
    t_settle: float = T_SETTLE
    wall_time: float = 0.0

    @property
    def tracking_error(self) -> np.ndarray:
        """max |q − q_ref| per joint after the start ramp (over the whole run if it is shorter)."""
        w = self.t > T_RAMP
        if not w.any():
            w = np.ones_like(self.t, dtype=bool)
        return np.abs(self.q[w] - self.q_ref[w]).max(0)


def rho_ratio(rho: np.ndarray, t_q_eff: np.ndarray) -> np.ndarray:
    """Per sample, max over components k and observers i != k of |rho_k^(i)| / T_q_eff,k: r_q's
    closest approach to its thresholds. `rho` (samples, i, k), `t_q_eff` (samples, k)."""
    n = rho.shape[1]
    off = ~np.eye(n, dtype=bool)
    return np.max(np.where(off[None], np.abs(rho) / t_q_eff[:, None, :], 0.0), axis=(1, 2))


def simulate(arm: Arm, t_end: float, reference: Reference | None = None, fault: Fault | None = None,
             fd_fmu: str | Path | None = None, fd_params: dict | None = None, sensor: Sensor | None = None,
             controller: ComputedTorque | None = None) -> Result:
    """Run the arm from rest at q_r(0) for `t_end` seconds: every 1 ms sample the sensor measures,
    the controller computes τ, τ + Δτ is held for SUBSTEPS MuJoCo steps. With `fd_fmu`, the FD
    FMU gets (τ, q̄) of each sample (the first in its initialization mode, with `fd_params` as
    start values) and steps with the arm, as ``master.simulate`` couples the project's plant."""
    from .fmu import Fmu, vector

    t0 = time.perf_counter()
    n, steps = arm.n, int(round(t_end / TS))
    reference = reference or sine_reference(arm)
    sensor = sensor or Sensor(n)
    controller = controller or ComputedTorque(arm)
    if fault is not None and not 1 <= fault.joint <= n:
        raise PlantError(f"fault on joint {fault.joint}: the arm has joints 1..{n}")
    m, d = arm.model, mujoco.MjData(arm.model)
    q0, qd0, _ = reference(0.0)
    d.qpos[:], d.qvel[:] = q0, qd0
    mujoco.mj_forward(m, d)
    rows = steps + 1
    rec = {k: np.zeros((rows, n)) for k in ("q", "qd", "q_ref", "tau", "q_meas", "dtau", "dq")}
    fd = None
    fd_out = {}
    if fd_fmu is not None:
        check_fd(arm, fd_fmu)
        fd = Fmu(str(fd_fmu), name="fd")
        vr_in = fd.vrs(vector("tau", n) + vector("q_meas", n))
        rho_names = [f"rho[{i},{k}]" for i in range(1, n + 1) for k in range(1, n + 1)]
        real_names = vector("dtau_hat", n) + ["t_fault"] + vector("T_tau_eff", n) + vector("T_q_eff", n) + rho_names
        bool_names = vector("r_tau", n) + vector("r_q", n) + vector("q_jump", n) + vector("q_kink", n)
        vr_real, vr_bool, vr_int = fd.vrs(real_names), fd.vrs(bool_names), fd.vrs(["fault"])
        rec_real, rec_bool = np.zeros((rows, len(vr_real))), np.zeros((rows, len(vr_bool)), dtype=bool)
        rec_int = np.zeros(rows, dtype=int)
    try:
        for k in range(rows):
            tk = k * TS
            q_ref, qd_ref, qdd_ref = reference(tk)
            dq = np.zeros(n)
            dtau = np.zeros(n)
            if fault is not None:
                (dtau if fault.kind == "actuator" else dq)[fault.joint - 1] = fault.at(tk)
            q_meas = sensor(d.qpos) + dq
            tau = controller(q_meas, q_ref, qd_ref, qdd_ref)
            for key, v in (("q", d.qpos), ("qd", d.qvel), ("q_ref", q_ref), ("tau", tau), ("q_meas", q_meas),
                           ("dtau", dtau), ("dq", dq)):
                rec[key][k] = v
            if fd is not None:
                u = list(tau) + list(q_meas)
                f = fd.slave
                if k == 0:
                    # The FD starts its observers from the measurement at t = 0: its inputs are set
                    # in initialization mode.
                    f.instantiate(callbacks=fd._callbacks, loggingOn=False)
                    f.setupExperiment(startTime=0.0, stopTime=steps * TS)
                    f.enterInitializationMode()
                    if fd_params:
                        fd.set_many(fd_params)
                    f.setReal(vr_in, u)
                    f.exitInitializationMode()
                f.setReal(vr_in, u)
                rec_real[k] = f.getReal(vr_real)
                rec_bool[k] = f.getBoolean(vr_bool)
                rec_int[k] = f.getInteger(vr_int)[0]
            if k == steps:
                break
            d.qfrc_applied[:] = tau + dtau
            for _ in range(SUBSTEPS):
                mujoco.mj_step(m, d)
            if fd is not None:
                f.doStep(currentCommunicationPoint=tk, communicationStepSize=TS)
        if fd is not None:
            fd_out = {"fault": rec_int, "t_fault": rec_real[:, n], "dtau_hat": rec_real[:, :n],
                      "T_tau_eff": rec_real[:, n + 1:2 * n + 1],
                      "rho_ratio": rho_ratio(rec_real[:, 3 * n + 1:].reshape(-1, n, n), rec_real[:, 2 * n + 1:3 * n + 1]),
                      "r_tau": rec_bool[:, :n], "r_q": rec_bool[:, n:2 * n], "q_jump": rec_bool[:, 2 * n:3 * n],
                      "q_kink": rec_bool[:, 3 * n:]}
            t_settle = float((fd_params or {}).get("t_settle", fd.vars["t_settle"].start or T_SETTLE))
        else:
            t_settle = T_SETTLE
    finally:
        if fd is not None:
            fd.close()
    if not np.isfinite(rec["q"]).all():
        raise FloatingPointError(f"{arm.source}: the MuJoCo simulation diverged")
    return Result(arm=arm, fault=fault, t=np.arange(rows) * TS, fd=fd_out, saturated=controller.saturated.copy(),
                  t_settle=t_settle, wall_time=time.perf_counter() - t0, **rec)


@dataclass
class Verdict:
    """What the FD said in a run."""

    #: Latched fault code at the end: 0 none, j actuator j, N + j sensor j, 2N + 1 several
    #: actuators, −1 no row of Table II.
    code: int
    #: The FD's t_fault at the end (the first flag of the latched episode) [s], None if none.
    t_fault: float | None
    #: The first sample after t_settle with a residual raised [s], None if none.
    first_flag: float | None
    #: The first sample with a non-zero code [s], None if none.
    first_code: float | None
    #: The first sample after t_settle with a jump or kink of q̄ flagged (q_jump, q_kink) [s].
    first_jump_or_kink: float | None
    #: Mean Δτ̂_j over the last second, per joint [N·m].
    dtau_hat_last: np.ndarray
    #: max |Δτ̂_j| after t_settle, per joint [N·m].
    dtau_hat_max: np.ndarray
    #: A residual raised or a code latched between t_settle and the fault's onset.
    false_alarm: bool
    #: The injected fault's code (0 without).
    injected: int


def verdict(r: Result) -> Verdict:
    """The verdict of a run with the FD (`simulate(..., fd_fmu=...)`)."""
    if not r.fd:
        raise ValueError("the run had no FD (simulate with fd_fmu)")
    t, fd = r.t, r.fd
    after = t > r.t_settle
    flags = np.hstack([fd["r_tau"], fd["r_q"]]).any(1) & after
    code = int(fd["fault"][-1])
    onset = r.fault.time if r.fault is not None else math.inf
    before = after & (t < onset)
    first = lambda mask: float(t[np.argmax(mask)]) if mask.any() else None  # noqa: E731
    return Verdict(
        code=code, t_fault=float(fd["t_fault"][-1]) if code != 0 else None, first_flag=first(flags),
        first_code=first(fd["fault"] != 0),
        first_jump_or_kink=first(np.hstack([fd["q_jump"], fd["q_kink"]]).any(1) & after), dtau_hat_last=fd["dtau_hat"][t > t[-1] - 1.0].mean(0),
        dtau_hat_max=np.abs(fd["dtau_hat"][after]).max(0) if after.any() else np.zeros(r.arm.n),
        false_alarm=bool(flags[before].any() or (fd["fault"][before] != 0).any()),
        injected=r.fault.code(r.arm.n) if r.fault is not None else 0)


def table(results: list[Result]) -> str:
    """One row per run, as ``./run`` prints them: injected and isolated fault, detection time and
    delay, when the code appeared, false alarm, Δτ̂ error over the last second (actuator faults),
    and the samples with a torque clipped at its limit."""
    head = (f"{'run':<28} {'injected':>8} {'isolated':>8} {'detected at [s]':>15} {'delay [ms]':>10} "
            f"{'code [ms]':>9} {'false alarm':>11} {'dtau err':>8} {'clipped':>7} {'wall [s]':>8}")
    lines = [head, "-" * len(head)]
    for r in results:
        v = verdict(r)
        f = r.fault
        delay = coded = err = None
        # A code latched before the onset (a false alarm) has no delay to the fault.
        if f is not None and v.t_fault is not None and v.t_fault >= f.time:
            delay = 1e3 * (v.t_fault - f.time)
        if f is not None and v.first_code is not None and v.first_code >= f.time:
            coded = 1e3 * (v.first_code - f.time)
        if f is not None and f.kind == "actuator":
            err = 100 * abs(v.dtau_hat_last[f.joint - 1] - f.value) / abs(f.value)
        fmt = lambda x, spec: "-" if x is None else format(x, spec)  # noqa: E731
        lines.append(f"{f.describe() if f else 'fault-free':<28} {v.injected:>8} {v.code:>8} "
                     f"{fmt(v.t_fault, '15.3f')} {fmt(delay, '10.0f')} {fmt(coded, '9.0f')} "
                     f"{'yes' if v.false_alarm else 'no':>11} {fmt(err, '7.1f') + ('%' if err is not None else ''):>8} "
                     f"{int(r.saturated.sum()):>7} {r.wall_time:>8.2f}")
    return "\n".join(lines)


# -- the log --------------------------------------------------------------------------------------


def write_log(r: Result, path: str | Path) -> Path:
    """The run's `time`, `tau[1..N]` (commanded), `q_meas[1..N]` at 1 kHz as CSV with quoted header
    names, the format ``fmpy simulate --output-file`` writes and the commissioning reads."""
    n = r.arm.n
    names = ["time"] + [f"tau[{j}]" for j in range(1, n + 1)] + [f"q_meas[{j}]" for j in range(1, n + 1)]
    data = np.column_stack([r.t, r.tau, r.q_meas])
    with open(path, "w", newline="") as f:
        f.write(",".join(f'"{c}"' for c in names) + "\n")
        w = csv.writer(f, lineterminator="\n")
        for row in data:
            w.writerow([f"{x:.17g}" for x in row])
    return Path(path)


def read_log(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, tau, q_meas) of a log written by `write_log` (any number of joints)."""
    with open(path, newline="") as f:
        header = [h.strip() for h in next(csv.reader(f))]
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    n = sum(h.startswith("tau[") for h in header)
    idx = lambda names: [header.index(c) for c in names]  # noqa: E731
    return (data[:, header.index("time")], data[:, idx([f"tau[{j}]" for j in range(1, n + 1)])],
            data[:, idx([f"q_meas[{j}]" for j in range(1, n + 1)])])


if __name__ == "__main__":
    from manipulator_fd.cli import main
    raise SystemExit(main(["mujoco", *sys.argv[1:]]))

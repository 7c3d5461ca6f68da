"""The joint-torque regressor of any serial arm, τ = Y(q, q̇, q̈) π, in NumPy: the chain FD's
nominal model (crates/robot/src/chain) written linear in its parameters.

The chain is read as the FD FMU reads it at fmi2Instantiate, from the FMU's
``resources/robot.urdf`` and ``resources/robot.toml`` (`read_fmu_chain`), with the Rust reader's
rules (crates/robot/src/chain/urdf.rs): the moving joints (revolute, continuous = revolute,
prismatic) in chain order from the root link; fixed joints merged, their links' inertials added to
the body of the nearest moving joint above (the base's dropped) and their origins composed into
the next moving joint's; a link without an inertial (mass 0 and zero inertia) accepted and adding
nothing; URDF's roll-pitch-yaw R_z R_y R_x, the default axis (1, 0, 0); the side file's gravity,
coulomb_velocity and per joint jm, kr, fv, fc, tau_max (defaults 9.81, 0.01, 0, 1,
<dynamics damping>, <dynamics friction>, <limit effort>). Refused, naming the element
(`ChainError`): floating, planar, spherical or mimic joints, a loop, several roots, a joint to an
undefined link, two moving joints on one body, a moving body without an inertial, a mass <= 0 or
an inertia about the centre of mass not positive definite, a side-file joint that is not a moving
joint.

Model (the FD's): τ = B(q) q̈ + C(q, q̇) q̇ + g(q) + kr² J_m q̈ + F_v q̇ + F_c tanh(q̇ / v_c), gravity
along −z of the root link, the rotors on the diagonal of B only. Body i's frame is joint i's
(at q = 0 the joint's URDF origin in body i − 1's frame, moving with the joint).

Parameters π (`parameter_names`), 13 N of them: per body i the 10 inertial parameters in its
joint frame, m_i, m_i c_i (x, y, z) and the inertia about the joint-frame origin
I_O = I_c + m (|c|² 1 − c cᵀ) (xx, yy, zz, xy, xz, yz: the order of the FMU's I[i, 1..6]), then per
joint the armature I_a = kr² J_m, then F_v, then F_c. The Coulomb column is tanh(q̇_j / v_c) with
the FD's own v_c (``coulomb_velocity``), so the identified F_c is the FD's Fc.

Y by recursive Newton-Euler in the root frame as `SerialChain::rnea` (a_0 = the base accelerating
upwards at g): per body the spatial velocity and acceleration are taken into its joint frame,
where its wrench f = I a + v ×* I v is linear in its 10 parameters, brought back to the root
frame, and τ_j = S_jᵀ Σ_{i ≥ j} f_i. Vectorized over samples.
"""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field, replace

import numpy as np

#: Inertial parameters per body.
BODY_PARAMETERS = 10
#: Names of a body's 10 parameters, the order of its block of π.
BODY_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
#: (row, column) of the inertia entries 4..9 of a body's block (the FMU's I[i, 1..6] order).
INERTIA_ENTRIES = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
#: Defaults of the side file (crates/robot/src/chain/urdf.rs).
DEFAULT_G = 9.81
DEFAULT_COULOMB_VELOCITY = 0.01
SIDE_KEYS = {"jm", "kr", "fv", "fc", "tau_max", "q_offset", "q_amp", "q_freq"}


class ChainError(ValueError):
    """A URDF or side file the chain FD would refuse; the message names the element."""


@dataclass
class Joint:
    """One moving joint and the body it moves (its child link with every link fixed to it)."""

    name: str
    #: "revolute" (URDF revolute and continuous) or "prismatic".
    kind: str
    #: Orientation and origin of the joint frame in the previous body's frame at q = 0.
    rotation: np.ndarray
    translation: np.ndarray
    #: Unit joint axis in the joint frame.
    axis: np.ndarray
    mass: float
    #: Centre of mass in the joint frame [m].
    com: np.ndarray
    #: Inertia about the centre of mass, joint-frame axes [kg m²].
    inertia: np.ndarray
    jm: float = 0.0
    kr: float = 1.0
    fv: float = 0.0
    fc: float = 0.0
    tau_max: float = math.inf
    #: (lower, upper) of <limit> when it is a range (not for continuous joints), else None.
    limits: tuple[float, float] | None = None


@dataclass
class Chain:
    """A serial chain as the chain FD holds it."""

    name: str
    joints: list[Joint]
    g: float = DEFAULT_G
    coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY
    side: dict = field(default_factory=dict, repr=False)

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def n_parameters(self) -> int:
        return 13 * self.n

    def parameter_names(self) -> list[str]:
        """Names of π's entries: ``m[2]``, ``mcz[2]``, ``Iyz[2]``, ``Ia[2]``, ``Fv[2]``, ``Fc[2]``."""
        out = [f"{p}[{i + 1}]" for i in range(self.n) for p in BODY_NAMES]
        return out + [f"{p}[{i + 1}]" for p in ("Ia", "Fv", "Fc") for i in range(self.n)]

    def parameters(self) -> np.ndarray:
        """π of the chain's own values (13 N)."""
        body = [body_parameters(j.mass, j.com, j.inertia) for j in self.joints]
        drives = [[j.kr**2 * j.jm for j in self.joints], [j.fv for j in self.joints], [j.fc for j in self.joints]]
        return np.concatenate(body + [np.array(d, float) for d in drives])

    def with_parameters(self, pi: np.ndarray) -> "Chain":
        """The chain with the dynamic parameters π (J_m = I_a / kr² with the chain's kr)."""
        pi = np.asarray(pi, float)
        n = self.n
        joints = []
        for i, j in enumerate(self.joints):
            m, c, ic = body_from_parameters(pi[10 * i:10 * i + 10])
            joints.append(replace(j, mass=m, com=c, inertia=ic, jm=pi[10 * n + i] / j.kr**2,
                                  fv=pi[11 * n + i], fc=pi[12 * n + i]))
        return replace(self, joints=joints)

    def fd_params(self) -> dict:
        """The FD FMU's start values of the chain's model: m[i], com[i,k], I[i,k] (about the centre
        of mass, xx yy zz xy xz yz), Jm[i], kr[i], Fv[i], Fc[i], coulomb_velocity, g."""
        out = {}
        for i, j in enumerate(self.joints, start=1):
            out[f"m[{i}]"] = float(j.mass)
            for k in range(3):
                out[f"com[{i},{k + 1}]"] = float(j.com[k])
            for k, (r, c) in enumerate(INERTIA_ENTRIES):
                out[f"I[{i},{k + 1}]"] = float(j.inertia[r, c])
        for name, attr in (("Jm", "jm"), ("kr", "kr"), ("Fv", "fv"), ("Fc", "fc")):
            for i, j in enumerate(self.joints, start=1):
                out[f"{name}[{i}]"] = float(getattr(j, attr))
        out["coulomb_velocity"] = float(self.coulomb_velocity)
        out["g"] = float(self.g)
        return out

    def with_fd_params(self, values: dict) -> "Chain":
        """The chain with the FD start values `values` (FD names as `fd_params`; absent ones kept)."""
        joints = []
        for i, j in enumerate(self.joints, start=1):
            com = np.array([float(values.get(f"com[{i},{k + 1}]", j.com[k])) for k in range(3)])
            ic = j.inertia.copy()
            for k, (r, c) in enumerate(INERTIA_ENTRIES):
                ic[r, c] = ic[c, r] = float(values.get(f"I[{i},{k + 1}]", j.inertia[r, c]))
            joints.append(replace(j, mass=float(values.get(f"m[{i}]", j.mass)), com=com, inertia=ic,
                                  jm=float(values.get(f"Jm[{i}]", j.jm)), kr=float(values.get(f"kr[{i}]", j.kr)),
                                  fv=float(values.get(f"Fv[{i}]", j.fv)), fc=float(values.get(f"Fc[{i}]", j.fc))))
        return replace(self, joints=joints, g=float(values.get("g", self.g)),
                       coulomb_velocity=float(values.get("coulomb_velocity", self.coulomb_velocity)))

    def regressor(self, q, qd, qdd) -> np.ndarray:
        """Y of τ = Y π for samples of shape (n, N) (or (N,)): shape (n, N, 13 N)."""
        return regressor(self, q, qd, qdd)

    def torque(self, q, qd, qdd) -> np.ndarray:
        """τ of the chain's own parameters, shape (n, N)."""
        return self.regressor(q, qd, qdd) @ self.parameters()


# -- body parameters ------------------------------------------------------------------------------


def _skew(x: np.ndarray) -> np.ndarray:
    """[x]× for x of shape (..., 3): shape (..., 3, 3)."""
    z = np.zeros(x.shape[:-1])
    return np.stack([np.stack([z, -x[..., 2], x[..., 1]], -1),
                     np.stack([x[..., 2], z, -x[..., 0]], -1),
                     np.stack([-x[..., 1], x[..., 0], z], -1)], -2)


def body_parameters(mass: float, com, inertia_c) -> np.ndarray:
    """The 10 parameters (m, m c, I_O: xx yy zz xy xz yz) of a body with mass, centre of mass
    and inertia about it (parallel-axis theorem)."""
    c = np.asarray(com, float)
    io = np.asarray(inertia_c, float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.concatenate([[mass], mass * c, [io[r, k] for r, k in INERTIA_ENTRIES]])


def inertia_matrix(six) -> np.ndarray:
    """The symmetric 3×3 matrix of entries xx yy zz xy xz yz."""
    xx, yy, zz, xy, xz, yz = six
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], float)


def body_from_parameters(p) -> tuple[float, np.ndarray, np.ndarray]:
    """(m, c, I_c) of a body's 10 parameters (m > 0 needed for c)."""
    p = np.asarray(p, float)
    m, h, io = p[0], p[1:4], inertia_matrix(p[4:10])
    c = h / m if m != 0 else np.zeros(3)
    return float(m), c, io - (h @ h * np.eye(3) - np.outer(h, h)) / m if m != 0 else io


def consistent(p, rel: float = 1e-9) -> bool:
    """A body's 10 parameters are physical as the chain FD checks them: m > 0 and the inertia
    about the centre of mass positive definite (smallest eigenvalue above `rel` x the largest)."""
    m, _, ic = body_from_parameters(p)
    if not (m > 0 and np.all(np.isfinite(ic))):
        return False
    w = np.linalg.eigvalsh(ic)
    return bool(w[0] > rel * max(w[-1], 0.0) and w[0] > 0)


# -- the regressor --------------------------------------------------------------------------------


def _axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues' R = 1 + sin θ [a]× + (1 − cos θ) [a]×², shape (n, 3, 3)."""
    k = _skew(axis)
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def _unit_wrenches(w, v, dw, dv) -> np.ndarray:
    """The body-frame wrench f = I a + v ×* I v per unit body parameter: shape (n, 6, 10), rows
    (moment about the origin, force), for spatial velocity (w, v) and acceleration (dw, dv)."""
    n = w.shape[0]
    out = np.zeros((n, 6, BODY_PARAMETERS))
    # m: f = a + ω × v.
    out[:, 3:, 0] = dv + np.cross(w, v)
    # h = m c: moment (−[a]× − [ω]×[v]× + [v]×[ω]×) h, force ([α]× + [ω]×[ω]×) h.
    sw, sv = _skew(w), _skew(v)
    out[:, :3, 1:4] = -_skew(dv) - sw @ sv + sv @ sw
    out[:, 3:, 1:4] = _skew(dw) + sw @ sw
    # I_O (xx yy zz xy xz yz): moment L(α) + ω × L(ω), L(x) the map of I_O x.
    def lin(x):
        z = np.zeros(n)
        return np.stack([np.stack([x[:, 0], z, z, x[:, 1], x[:, 2], z], -1),
                         np.stack([z, x[:, 1], z, x[:, 0], z, x[:, 2]], -1),
                         np.stack([z, z, x[:, 2], z, x[:, 0], x[:, 1]], -1)], -2)
    out[:, :3, 4:] = lin(dw) + sw @ lin(w)
    return out


def regressor(chain: Chain, q, qd, qdd) -> np.ndarray:
    """Y(q, q̇, q̈) of `chain`, τ = Y π (module docs), for samples of shape (n, N): (n, N, 13 N)."""
    q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
    ns, nj = q.shape
    if nj != chain.n or qd.shape != q.shape or qdd.shape != q.shape:
        raise ValueError(f"q, qd, qdd must have shape (n, {chain.n}); got {q.shape}, {qd.shape}, {qdd.shape}")
    r = np.broadcast_to(np.eye(3), (ns, 3, 3)).copy()
    p = np.zeros((ns, 3))
    w, v = np.zeros((ns, 3)), np.zeros((ns, 3))
    dw, dv = np.zeros((ns, 3)), np.tile([0.0, 0.0, chain.g], (ns, 1))
    subspace, wrench = [], []
    for i, jt in enumerate(chain.joints):
        rj = r @ jt.rotation
        pj = p + r @ jt.translation
        a = rj @ jt.axis
        if jt.kind == "revolute":
            sw, sv = a, np.cross(pj, a)
            r, p = rj @ _axis_rotation(jt.axis, q[:, i]), pj
        else:
            sw, sv = np.zeros_like(a), a
            r, p = rj, pj + a * q[:, i, None]
        # v_i = v_{i-1} + S q̇, a_i = a_{i-1} + v_i × S q̇ + S q̈ (root frame, about its origin).
        jw, jv = sw * qd[:, i, None], sv * qd[:, i, None]
        w, v = w + jw, v + jv
        dw = dw + np.cross(w, jw) + sw * qdd[:, i, None]
        dv = dv + np.cross(w, jv) + np.cross(v, jw) + sv * qdd[:, i, None]
        # Into the body frame (axes r, origin p): ω_b = rᵀ ω, v_b = rᵀ (v − p × ω).
        rt = np.swapaxes(r, 1, 2)
        wb, vb = (rt @ w[..., None])[..., 0], (rt @ (v - np.cross(p, w))[..., None])[..., 0]
        dwb, dvb = (rt @ dw[..., None])[..., 0], (rt @ (dv - np.cross(p, dw))[..., None])[..., 0]
        fb = _unit_wrenches(wb, vb, dwb, dvb)
        # Back to the root frame: f = r f_b, n = r n_b + p × f.
        f = r @ fb[:, 3:]
        nmt = r @ fb[:, :3] + _skew(p) @ f
        wrench.append(np.concatenate([nmt, f], axis=1))
        subspace.append(np.concatenate([sw, sv], axis=1))
    Y = np.zeros((ns, nj, 13 * nj))
    for j in range(nj):
        for i in range(j, nj):
            Y[:, j, 10 * i:10 * i + 10] = np.einsum("nk,nkp->np", subspace[j], wrench[i])
        Y[:, j, 10 * nj + j] = qdd[:, j]
        Y[:, j, 11 * nj + j] = qd[:, j]
        Y[:, j, 12 * nj + j] = np.tanh(qd[:, j] / chain.coulomb_velocity)
    return Y


# -- the URDF and side file -----------------------------------------------------------------------


def rpy_rotation(rpy) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = R_z(yaw) R_y(pitch) R_x(roll)."""
    sr, cr = math.sin(rpy[0]), math.cos(rpy[0])
    sp, cp = math.sin(rpy[1]), math.cos(rpy[1])
    sy, cy = math.sin(rpy[2]), math.cos(rpy[2])
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _floats(text: str | None, n: int, default, what: str) -> list[float]:
    if text is None:
        return list(default)
    try:
        values = [float(x) for x in text.split()]
    except ValueError:
        raise ChainError(f"URDF: {what}: {text!r} is not {n} numbers") from None
    if len(values) != n:
        raise ChainError(f"URDF: {what}: {text!r} is not {n} numbers")
    return values


def _pose(element, what: str) -> tuple[np.ndarray, np.ndarray]:
    """(R, p) of an <origin> (identity when absent)."""
    if element is None:
        return np.eye(3), np.zeros(3)
    xyz = _floats(element.get("xyz"), 3, (0.0, 0.0, 0.0), f"{what} origin xyz")
    rpy = _floats(element.get("rpy"), 3, (0.0, 0.0, 0.0), f"{what} origin rpy")
    return rpy_rotation(rpy), np.array(xyz)


def _attr(element, name: str, default: float, what: str) -> float:
    if element is None or element.get(name) is None:
        return default
    try:
        return float(element.get(name))
    except ValueError:
        raise ChainError(f"URDF: {what} {name}={element.get(name)!r} is not a number") from None


def _positive_definite(i: np.ndarray) -> bool:
    scale = np.abs(i).max()
    if not (np.all(np.isfinite(i)) and scale > 0 and np.abs(i - i.T).max() <= 1e-12 * scale):
        return False
    try:
        np.linalg.cholesky(i)
    except np.linalg.LinAlgError:
        return False
    return True


def _link_inertia(link) -> tuple[float, np.ndarray, np.ndarray] | None:
    """(m, h, I_O) of a link's inertial in the link frame; None when it has none (an absent
    <inertial> reads as mass 0 and zero inertia, as urdf-rs reads it)."""
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return None
    mass = _attr(inertial.find("mass"), "value", 0.0, f"link {name!r} mass")
    t = inertial.find("inertia")
    e = {k: _attr(t, k, 0.0, f"link {name!r} inertia") for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    ic = np.array([[e["ixx"], e["ixy"], e["ixz"]], [e["ixy"], e["iyy"], e["iyz"]], [e["ixz"], e["iyz"], e["izz"]]])
    if mass == 0.0 and not ic.any():
        return None
    if not (mass > 0 and math.isfinite(mass)):
        raise ChainError(f"link {name!r} has a mass of {mass}: it must be positive and finite")
    if not _positive_definite(ic):
        raise ChainError(f"link {name!r}: its inertia about the centre of mass is not symmetric positive definite")
    rot, c = _pose(inertial.find("origin"), f"link {name!r} inertial")
    in_link = rot @ ic @ rot.T
    return mass, mass * c, in_link + mass * (c @ c * np.eye(3) - np.outer(c, c))


def _moved(body, r: np.ndarray, p: np.ndarray):
    """(m, h, I_O) given in a frame with axes r and origin p, expressed in the outer frame."""
    m, h, io = body
    hr = r @ h
    ph, hx = _skew(p), _skew(hr)
    return m, hr + m * p, r @ io @ r.T - hx @ ph - ph @ hx - m * ph @ ph


def chain_from_urdf(urdf_text: str, side_text: str | None = None) -> Chain:
    """The chain of URDF text and an optional side file (TOML text), by the rules of the module
    docs."""
    try:
        root_el = ET.fromstring(urdf_text)
    except ET.ParseError as e:
        raise ChainError(f"URDF: {e}") from None
    try:
        side = tomllib.loads(side_text) if side_text else {}
    except tomllib.TOMLDecodeError as e:
        raise ChainError(f"side file: {e}") from None
    unknown = set(side) - {"gravity", "coulomb_velocity", "joints"}
    if unknown:
        raise ChainError(f"side file: unknown key(s) {', '.join(sorted(unknown))}")
    links = root_el.findall("link")
    joints = root_el.findall("joint")
    index = {}
    for i, link in enumerate(links):
        if link.get("name") in index:
            raise ChainError(f"not a tree: link {link.get('name')!r} is defined twice")
        index[link.get("name")] = i
    for j in joints:
        kind = j.get("type")
        if kind in ("floating", "planar", "spherical"):
            raise ChainError(f"joint {j.get('name')!r} is a {kind} joint: not a one-DOF serial chain")
        if kind not in ("revolute", "continuous", "prismatic", "fixed"):
            raise ChainError(f"URDF: joint {j.get('name')!r} has an unknown type {kind!r}")
        if j.find("mimic") is not None and kind != "fixed":
            raise ChainError(f"joint {j.get('name')!r} is a mimic joint (its motion is tied to another joint's): "
                             "not a one-DOF serial chain")
    parent = [None] * len(links)
    children = [[] for _ in links]
    for ji, j in enumerate(joints):
        ends = []
        for tag in ("parent", "child"):
            el = j.find(tag)
            name = el.get("link") if el is not None else None
            if name not in index:
                raise ChainError(f"joint {j.get('name')!r} refers to link {name!r}, which the URDF does not define")
            ends.append(index[name])
        p, c = ends
        if parent[c] is not None:
            raise ChainError(f"kinematic loop: link {links[c].get('name')!r} is the child of both joint "
                             f"{joints[parent[c]].get('name')!r} and joint {j.get('name')!r}")
        parent[c] = ji
        children[p].append(ji)
    roots = [i for i in range(len(links)) if parent[i] is None]
    if len(roots) != 1:
        detail = ("the URDF defines no link" if not links else
                  "every link is the child of a joint, so the joints close a loop" if not roots else
                  f"links {links[roots[0]].get('name')!r} and {links[roots[1]].get('name')!r} both have no parent joint")
        raise ChainError(f"not a tree: {detail}")
    root = roots[0]
    # Depth-first from the root (the Rust reader's order): each link's owner (the moving joint
    # whose body it belongs to; None for the base) and pose in the owner's joint frame.
    owner = [None] * len(links)
    pose = [(np.eye(3), np.zeros(3))] * len(links)
    visited = [False] * len(links)
    moving_child = {}
    moving = []  # (joint element, R, p in the parent body's frame)
    stack = [root]
    visited[root] = True
    while stack:
        link = stack.pop()
        for ji in children[link]:
            j = joints[ji]
            c = index[j.find("child").get("link")]
            rj, pj = _pose(j.find("origin"), f"joint {j.get('name')!r}")
            rl, pl = pose[link]
            at = (rl @ rj, pl + rl @ pj)
            if j.get("type") == "fixed":
                owner[c], pose[c] = owner[link], at
            else:
                if owner[link] in moving_child:
                    body = (f"the fixed base (root link {links[root].get('name')!r})" if owner[link] is None else
                            f"the body of joint {moving[owner[link]][0].get('name')!r}")
                    raise ChainError(f"not a serial chain: joints {joints[moving_child[owner[link]]].get('name')!r} and "
                                     f"{j.get('name')!r} both hang from {body}")
                moving_child[owner[link]] = ji
                owner[c], pose[c] = len(moving), (np.eye(3), np.zeros(3))
                moving.append((j, *at))
            visited[c] = True
            stack.append(c)
    if not all(visited):
        lost = links[visited.index(False)].get("name")
        raise ChainError(f"not a tree: link {lost!r} is not reachable from the root link {links[root].get('name')!r}")
    bodies = [(0.0, np.zeros(3), np.zeros((3, 3))) for _ in moving]
    for li, link in enumerate(links):
        inertia = _link_inertia(link)
        if inertia is not None and owner[li] is not None:
            m, h, io = _moved(inertia, *pose[li])
            b = bodies[owner[li]]
            bodies[owner[li]] = (b[0] + m, b[1] + h, b[2] + io)
    side_joints = side.get("joints", {})
    names = [j.get("name") for j, _, _ in moving]
    for name, entry in side_joints.items():
        if name not in names:
            raise ChainError(f"side file: [joints.{name}] is not a moving joint of the URDF")
        bad = set(entry) - SIDE_KEYS
        if bad:
            raise ChainError(f"side file: [joints.{name}]: unknown key(s) {', '.join(sorted(bad))}")
    out = []
    for k, (j, rot, trans) in enumerate(moving):
        m, h, io = bodies[k]
        name = j.get("name")
        if not m > 0:
            raise ChainError(f"the body of joint {name!r} (link {j.find('child').get('link')!r} and the links fixed to it) "
                             "has no inertial")
        ic = io - (h @ h * np.eye(3) - np.outer(h, h)) / m
        axis = np.array(_floats(j.find("axis").get("xyz") if j.find("axis") is not None else None, 3,
                                (1.0, 0.0, 0.0), f"joint {name!r} axis"))
        norm = np.linalg.norm(axis)
        if not (np.isfinite(norm) and norm > 0):
            raise ChainError(f"joint {name!r} has a zero axis")
        if abs(norm - 1.0) > 4 * np.finfo(float).eps:
            axis = axis / norm
        limit, dynamics = j.find("limit"), j.find("dynamics")
        lower, upper = _attr(limit, "lower", 0.0, f"joint {name!r} limit"), _attr(limit, "upper", 0.0, f"joint {name!r} limit")
        effort = _attr(limit, "effort", 0.0, f"joint {name!r} limit")
        extra = side_joints.get(name, {})
        limited = j.get("type") != "continuous" and math.isfinite(lower) and math.isfinite(upper) and upper > lower
        out.append(Joint(
            name=name, kind="prismatic" if j.get("type") == "prismatic" else "revolute",
            rotation=rot, translation=trans, axis=axis, mass=m, com=h / m, inertia=ic,
            jm=float(extra.get("jm", 0.0)), kr=float(extra.get("kr", 1.0)),
            fv=float(extra.get("fv", _attr(dynamics, "damping", 0.0, f"joint {name!r} dynamics"))),
            fc=float(extra.get("fc", _attr(dynamics, "friction", 0.0, f"joint {name!r} dynamics"))),
            tau_max=float(extra.get("tau_max", effort if effort > 0 else math.inf)),
            limits=(lower, upper) if limited else None))
    if not out:
        raise ChainError("the URDF has no moving joint")
    return Chain(name=root_el.get("name", ""), joints=out, g=float(side.get("gravity", DEFAULT_G)),
                 coulomb_velocity=float(side.get("coulomb_velocity", DEFAULT_COULOMB_VELOCITY)), side=side)


#: Where a chain FMU keeps its robot (crates/robot/src/fmi.rs: URDF_FILE, SIDE_FILE).
URDF_RESOURCE = "resources/robot.urdf"
SIDE_RESOURCE = "resources/robot.toml"


def is_chain_fmu(fmu_path: str) -> bool:
    """Whether the FMU carries a chain robot (resources/robot.urdf)."""
    with zipfile.ZipFile(fmu_path) as z:
        return URDF_RESOURCE in z.namelist()


def read_fmu_chain(fmu_path: str) -> Chain:
    """The chain of a chain FMU (FD or plant): its resources/robot.urdf and, when present,
    resources/robot.toml, read as the FMU reads them at fmi2Instantiate."""
    with zipfile.ZipFile(fmu_path) as z:
        names = z.namelist()
        if URDF_RESOURCE not in names:
            raise ChainError(f"{fmu_path}: no {URDF_RESOURCE}: not a chain FMU (the 3-link FMUs carry no URDF)")
        urdf = z.read(URDF_RESOURCE).decode("utf-8")
        side = z.read(SIDE_RESOURCE).decode("utf-8") if SIDE_RESOURCE in names else None
    try:
        return chain_from_urdf(urdf, side)
    except ChainError as e:
        raise ChainError(f"{fmu_path}: {URDF_RESOURCE}: {e}") from None

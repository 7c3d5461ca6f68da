"""An independent model of the plant's arm, for checking the FMU numerically.

The equations of motion are derived here from the Lagrangian with sympy, not translated from
the Rust code: a 3-link planar arm in a vertical plane, gravity along -y, q1 the absolute angle of
link 1 from the horizontal, q2 and q3 relative angles, the centre of mass of link i on the link at
lc_i from joint i.

    T = sum_i  1/2 m_i |v_c,i|^2  +  1/2 I_i (d theta_i/dt)^2  +  1/2 Jm_i (kr_i qd_i)^2
    U = sum_i  m_i g y_c,i

(the rotor term is the motor spinning at kr_i times the joint speed, its coupling with the link
motion neglected, as the plant documents). With L = T - U:

    B(q) qdd + c(q, qd) + g(q) = tau - Fv qd - Fc tanh(qd / coulomb_velocity)

B is the Hessian of T in qd, c(q, qd) = dB/dt qd - dT/dq, g = dU/dq.

The derivation runs once per process; `dynamics()` returns the lambdified functions.
"""

from functools import lru_cache

import numpy as np
import sympy as sp

#: Parameter names, in the order the lambdified functions take them (FMU variable names).
PARAMETERS = [f"{name}[{i}]" for name in ("l", "lc", "m", "I", "Jm", "kr") for i in (1, 2, 3)] + ["g"]


@lru_cache(maxsize=None)
def dynamics():
    """Lambdified (B(q, p), c(q, qd, p), g(q, p)) with p ordered as PARAMETERS."""
    q = sp.symbols("q1:4")
    qd = sp.symbols("qd1:4")
    l = sp.symbols("l1:4")
    lc = sp.symbols("lc1:4")
    m = sp.symbols("m1:4")
    inertia = sp.symbols("I1:4")
    jm = sp.symbols("Jm1:4")
    kr = sp.symbols("kr1:4")
    grav = sp.Symbol("g")
    params = [*l, *lc, *m, *inertia, *jm, *kr, grav]

    # Forward kinematics: absolute link angles, joint positions, centres of mass.
    theta = [q[0], q[0] + q[1], q[0] + q[1] + q[2]]
    joint = [sp.Matrix([0, 0])]
    com = []
    for i in range(3):
        direction = sp.Matrix([sp.cos(theta[i]), sp.sin(theta[i])])
        com.append(joint[i] + lc[i] * direction)
        joint.append(joint[i] + l[i] * direction)

    # Velocities by the chain rule: d/dt f(q) = (df/dq) qd.
    qv = sp.Matrix(q)
    qdv = sp.Matrix(qd)

    def rate(expr):
        return (sp.Matrix([expr]).jacobian(qv) * qdv)[0]

    kinetic = 0
    potential = 0
    for i in range(3):
        vx, vy = rate(com[i][0]), rate(com[i][1])
        kinetic += sp.Rational(1, 2) * m[i] * (vx**2 + vy**2)
        kinetic += sp.Rational(1, 2) * inertia[i] * rate(theta[i]) ** 2
        kinetic += sp.Rational(1, 2) * jm[i] * (kr[i] * qd[i]) ** 2
        potential += m[i] * grav * com[i][1]

    B = sp.hessian(kinetic, qd)
    # d/dt (dT/dqd) = B qdd + (dB/dt) qd; the rest of the Euler-Lagrange terms.
    Bdot = B.applyfunc(rate)
    c = Bdot * qdv - sp.Matrix([sp.diff(kinetic, qi) for qi in q])
    g = sp.Matrix([sp.diff(potential, qi) for qi in q])

    B_f = sp.lambdify([q, params], B, "numpy", cse=True)
    c_f = sp.lambdify([q, qd, params], c, "numpy", cse=True)
    g_f = sp.lambdify([q, params], g, "numpy", cse=True)
    return B_f, c_f, g_f


class ReferenceArm:
    """The arm with the parameters of the FMU variables in `values` (a name -> value mapping)."""

    def __init__(self, values):
        self.p = [float(values[name]) for name in PARAMETERS]
        self.fv = np.array([values[f"Fv[{i}]"] for i in (1, 2, 3)], dtype=float)
        self.fc = np.array([values[f"Fc[{i}]"] for i in (1, 2, 3)], dtype=float)
        self.vc = float(values["coulomb_velocity"])
        self._B, self._c, self._g = dynamics()

    def inertia(self, q):
        return np.asarray(self._B(q, self.p), dtype=float)

    def coriolis(self, q, qd):
        return np.asarray(self._c(q, qd, self.p), dtype=float).ravel()

    def gravity(self, q):
        return np.asarray(self._g(q, self.p), dtype=float).ravel()

    def friction(self, qd):
        return self.fv * qd + self.fc * np.tanh(qd / self.vc)

    def acceleration(self, q, qd, tau):
        rhs = tau - self.coriolis(q, qd) - self.gravity(q) - self.friction(qd)
        return np.linalg.solve(self.inertia(q), rhs)

    def rhs(self, tau=np.zeros(3)):
        """f(t, x) for scipy's solve_ivp, x = (q, qd), with a constant joint torque."""

        def f(_t, x):
            q, qd = x[:3], x[3:]
            return np.concatenate([qd, self.acceleration(q, qd, tau)])

        return f

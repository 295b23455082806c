"""The textbook closed form of the planar 2R arm of ``urdf/planar_2r.urdf``, in NumPy.

Both joints rotate about +y, the arm is stretched along +x at q = 0 and gravity is
(0, 0, −9.81) m/s², so the holding torque of the horizontal arm is negative. With
h = m2 l1 lc2 sin q2:

    M = [[I1 + I2 + m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos q2), I2 + m2 (lc2² + l1 lc2 cos q2)],
         [I2 + m2 (lc2² + l1 lc2 cos q2),                        I2 + m2 lc2²]]
    C = [[−h dq2, −h (dq1 + dq2)], [h dq1, 0]]        (Christoffel: Ṁ − 2C is skew-symmetric)
    C = [[−2h dq2, −h dq2], [h dq1, 0]]               (the other common factorisation)
    g = −9.81 [(m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1 + q2), m2 lc2 cos(q1 + q2)]

Both factorisations give the same C·dq, so the same τ. Check them against Pinocchio with::

    armdyn compare urdf/planar_2r.urdf --model examples/planar_2r.py:christoffel
    armdyn compare urdf/planar_2r.urdf --model examples/planar_2r.py:alternative
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81


class Planar2R:
    """M, C, g, τ and forward dynamics of a planar 2R arm, one state at a time.

    Args:
        m1, m2: link masses (kg); l1: length of link 1 (m); lc1, lc2: distance of each link's
            centre of mass from its joint (m); I1, I2: inertia about the joint axis through
            the centre of mass (kg·m²); factorisation: ``"christoffel"`` or ``"alternative"``.
    """

    def __init__(self, m1=1.0, m2=0.5, l1=1.0, lc1=0.5, lc2=0.25, I1=0.125, I2=0.0625,
                 factorisation="christoffel"):
        self.m1, self.m2, self.l1, self.lc1, self.lc2 = m1, m2, l1, lc1, lc2
        self.I1, self.I2 = I1, I2
        self.factorisation = factorisation

    def M(self, q):
        """The mass matrix at q."""
        m2, l1, lc2 = self.m2, self.l1, self.lc2
        c2 = np.cos(q[1])
        off = self.I2 + m2 * (lc2**2 + l1 * lc2 * c2)
        return np.array([
            [self.I1 + self.I2 + self.m1 * self.lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2),
             off],
            [off, self.I2 + m2 * lc2**2]])

    def C(self, q, dq):
        """The Coriolis matrix at (q, dq), of the chosen factorisation."""
        h = self.m2 * self.l1 * self.lc2 * np.sin(q[1])
        if self.factorisation == "christoffel":
            return np.array([[-h * dq[1], -h * (dq[0] + dq[1])], [h * dq[0], 0.0]])
        return np.array([[-2 * h * dq[1], -h * dq[1]], [h * dq[0], 0.0]])

    def g(self, q):
        """The generalised gravity at q."""
        outer = self.m2 * self.lc2 * np.cos(q[0] + q[1])
        return -GRAVITY * np.array([(self.m1 * self.lc1 + self.m2 * self.l1) * np.cos(q[0])
                                    + outer, outer])

    def tau(self, q, dq, ddq):
        """Inverse dynamics τ = M ddq + C dq + g."""
        return self.M(q) @ ddq + self.C(q, dq) @ dq + self.g(q)

    def ddq(self, q, dq, tau):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g)."""
        return np.linalg.solve(self.M(q), tau - self.C(q, dq) @ dq - self.g(q))


christoffel = Planar2R()
alternative = Planar2R(factorisation="alternative")

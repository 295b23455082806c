"""Frame methods of a robot on a floating base (``FloatingDynamics``).

They are :mod:`armdyn.compiled.frame_floating`'s functions: the placement in the world,
Jacobians and J̇ with the base's columns first, velocities, accelerations, the centre of mass,
wrenches and the task inertia, as Pinocchio's on its free flyer (or planar joint).
"""

from __future__ import annotations

from armdyn.chain import Chain, link_frames
from armdyn.compiled import frame_floating as F

__all__ = ["FloatingFrames"]


class FloatingFrames:
    """Frames of the floating chain ``self.chain``: every link of the URDF."""

    chain: Chain

    @property
    def frames(self) -> list[str]:
        """Every link of the URDF, in the file's order."""
        return [frame.name for frame in link_frames(self.chain)]

    def placement(self, q, frame, out=None):
        """The frame's (4, 4) transform in the world (:func:`~F.floating_placement`)."""
        return F.floating_placement(self, q, frame, out)

    def jacobian(self, q, frame, reference="local_world_aligned", out=None):
        """The frame's (6, nv) Jacobian, the base's columns first (Pinocchio's)."""
        return F.floating_jacobian(self, q, frame, reference, out)

    def velocity(self, q, v, frame, reference="local_world_aligned", out=None):
        """The frame's velocity J v, (6,) (Pinocchio's ``getFrameVelocity``)."""
        return F.floating_velocity(self, q, v, frame, reference, out)

    def acceleration(self, q, v, a, frame, reference="local_world_aligned", classical=True,
                     out=None):
        """The frame's classical (or spatial) acceleration J a + J̇ v, (6,)."""
        return F.floating_acceleration(self, q, v, a, frame, reference, classical, out)

    def jacobian_dot(self, q, v, frame, reference="local_world_aligned", out=None):
        """J̇ (6, nv), as Pinocchio's ``getFrameJacobianTimeVariation``."""
        return F.floating_jacobian_dot(self, q, v, frame, reference, out)

    def com(self, q, out=None):
        """The centre of mass in the world, (3,) (base included), m."""
        return F.floating_com(self, q, out)

    def com_jacobian(self, q, out=None):
        """The centre of mass's Jacobian, (3, nv) (Pinocchio's ``jacobianCenterOfMass``)."""
        return F.floating_com_jacobian(self, q, out)

    def static_torque(self, q, wrenches, wrench_reference="local", out=None):
        """The torque g − Σ Jᵀ w, (nv,), that holds the robot (base included) still."""
        return F.floating_with_wrenches(self, ("q",), (q,), wrenches, wrench_reference, out,
                                        self.g, -1.0)

    def task_inertia(self, q, frame, linear=False, reference="local_world_aligned", out=None):
        """Λ = (J M⁻¹ Jᵀ)⁻¹ of the frame, (6, 6) (or (3, 3) with ``linear``)."""
        return F.floating_task_inertia(self, q, frame, linear, reference, out)

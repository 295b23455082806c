"""Frame methods of a robot on a floating base (``FloatingDynamics``).

They are :mod:`armdyn.compiled.frames`' functions (imported at the call: that module imports
the floating model's): the placement in the world and Jacobians with the base's six columns
first, as Pinocchio's; the other frame quantities refuse a floating base in one line there.
"""

from __future__ import annotations

from armdyn.chain import Chain, link_frames

__all__ = ["FloatingFrames"]


def _frames():
    """:mod:`armdyn.compiled.frames`, imported at the call."""
    from armdyn.compiled import frames  # an import cycle: frames imports the floating model
    return frames


class FloatingFrames:
    """Frames of the floating chain ``self.chain``: every link of the URDF."""

    chain: Chain

    @property
    def frames(self) -> list[str]:
        """Every link of the URDF, in the file's order."""
        return [frame.name for frame in link_frames(self.chain)]

    def placement(self, q, frame, out=None):
        """The frame's (4, 4) transform in the world (:func:`armdyn.compiled.frames.placement`)."""
        return _frames().placement(self, q, frame, out)

    def jacobian(self, q, frame, reference="local_world_aligned", out=None):
        """The frame's (6, nv) Jacobian, the base's six columns first (Pinocchio's)."""
        return _frames().jacobian(self, q, frame, reference, out)

    def velocity(self, q, v, frame, reference="local_world_aligned", out=None):
        """Not modelled for a floating base yet: refused in one line."""
        return _frames().velocity(self, q, v, frame, reference, out)

    def acceleration(self, q, v, a, frame, reference="local_world_aligned", classical=True,
                     out=None):
        """Not modelled for a floating base yet: refused in one line."""
        return _frames().acceleration(self, q, v, a, frame, reference, classical, out)

    def jacobian_dot(self, q, v, frame, reference="local_world_aligned", out=None):
        """Not modelled for a floating base yet: refused in one line."""
        return _frames().jacobian_dot(self, q, v, frame, reference, out)

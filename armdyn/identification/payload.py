"""Drive gains identified with the other parameters, from recordings with a known payload.

An arm without torque sensors gives motor currents i (``current.<joint>``, A), and the torque
is k i with a drive gain k per joint that the data sheet knows only roughly. With currents
alone the fit cannot find k: Y β = diag(i) k holds for c β, c k with any c. A **known added
payload** fixes that scale: a point mass m at c in a link's frame adds the known parameters
π_p to that link's body, so a recording with it obeys

    Y_b β + Y_b K π_p = diag(i) k,    i.e.   [Y_b, −diag(i)] [β; k] = −Y_b K π_p,

linear in β and k together. Two recordings that differ in their payload (one without, one
with, say; the same trajectory will do) determine both; one recording alone does not (its
payload is absorbed into β), nor do recordings with the same payload. A recording of joint
torques (``tau.<joint>``) fixes the scale too: Y_b β = τ − Y_b K π_p.

The payload is given per recording as ``"link=kg"`` (at the link frame's origin) or
``"link=kg,x,y,z"`` (its centre of mass in the link's frame, m); a point mass (its own
inertia about its centre is neglected: a few percent of m |c|² for a compact payload).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from armdyn.chain import Inertia
from armdyn.errors import InputError, one_line

__all__ = ["GAIN_KIND", "Payload", "check_gain_data", "payload_of", "payload_parameters",
           "payloads_of"]

# The joint column of an identified drive gain: ``<joint>.drive_gain``, N·m/A or N/A.
GAIN_KIND = "drive_gain"


@dataclasses.dataclass(frozen=True)
class Payload:
    """A point mass added to a link.

    Attributes:
        link: the URDF link it is fixed to.
        mass: kg (> 0).
        com: its position in the link's frame, shape (3,), m.
    """

    link: str
    mass: float
    com: tuple = (0.0, 0.0, 0.0)

    def text(self) -> str:
        """The ``link=kg,x,y,z`` form."""
        return f"{self.link}={self.mass:g}," + ",".join(f"{v:g}" for v in self.com)


def payload_of(spec, links) -> Payload | None:
    """A :class:`Payload` of ``"link=kg[,x,y,z]"`` (or a Payload; None stays None).

    Args:
        spec: the text, a :class:`Payload` or None.
        links: the links a payload may be fixed to (those of the chain's bodies).

    Raises:
        InputError: text that is not ``link=kg`` or ``link=kg,x,y,z``, an unknown link, a mass
            not a finite number > 0, a centre of mass not finite.
    """
    if spec is None or isinstance(spec, Payload):
        found = spec
    elif isinstance(spec, str):
        link, equals, rest = spec.partition("=")
        try:
            numbers = [float(v) for v in rest.split(",")] if equals else []
        except ValueError:
            numbers = []
        if not link.strip() or len(numbers) not in (1, 4):
            raise InputError(one_line(f"payload {spec!r}: give link=kg (at the link's origin) "
                                      "or link=kg,x,y,z (its centre of mass in the link's "
                                      "frame, m)"))
        found = Payload(link.strip(), numbers[0], tuple(numbers[1:]) or (0.0, 0.0, 0.0))
    else:
        raise InputError(f"payload of type {type(spec).__name__}; give 'link=kg[,x,y,z]', a "
                         "Payload or None")
    if found is None:
        return None
    if found.link not in links:
        raise InputError(one_line(f"payload {found.text()}: link {found.link!r} is not a link "
                                  f"of the chain's bodies; give one of {', '.join(links)}"))
    if not (math.isfinite(found.mass) and found.mass > 0) or not all(
            math.isfinite(v) for v in found.com):
        raise InputError(one_line(f"payload {found.text()}: give a mass > 0 kg and a finite "
                                  "centre of mass (m)"))
    return found


def payloads_of(payload, count: int, links) -> list[Payload | None]:
    """One payload (or None) per fitted recording.

    Args:
        payload: None (none anywhere); for one recording its spec; for several a list with
            one entry (spec or None) per recording.
        count: the number of fitted recordings.
        links: as for :func:`payload_of`.

    Raises:
        InputError: a list of another length, or a bad spec.
    """
    if payload is None:
        return [None] * count
    items = list(payload) if isinstance(payload, (list, tuple)) else [payload]
    if len(items) != count:
        raise InputError(f"payload: {len(items)} given for {count} recordings; give one per "
                         "recording (None where it carries none)")
    return [payload_of(item, links) for item in items]


def payload_parameters(arm, payload: Payload | None, names) -> np.ndarray:
    """π of the payload alone: its point mass in the body holding its link, zeros elsewhere.

    Args:
        arm: the :class:`~armdyn.arm.Arm`.
        payload: the payload (None: zeros).
        names: the standard parameters' names (:meth:`armdyn.Arm.inertial_parameters`).
    """
    # SymEngine (65 ms) comes with the regressor's module, which owns the parameters' order
    from armdyn.symbolic.regressor import body_parameters

    values = np.zeros(len(names))
    if payload is None:
        return values
    for body in arm.chain.bodies:
        poses = {body.links[0]: (np.eye(3), np.zeros(3))}
        for part in body.parts[1:]:
            rotation, translation = poses[part.parent]
            poses[part.link] = (rotation @ part.origin_rotation,
                                rotation @ part.origin_translation + translation)
        if payload.link in poses:
            mass = Inertia(payload.mass, np.asarray(payload.com, dtype=float), np.zeros((3, 3)))
            first = list(names).index(f"{body.links[0]}.m")
            values[first:first + 10] = body_parameters(mass.transformed(*poses[payload.link]))
            return values
    raise InputError(f"payload {payload.text()}: link {payload.link!r} is in no moving body")


def body_links(arm) -> list[str]:
    """The links a payload may be fixed to: every link merged into a moving body."""
    return [link for body in arm.chain.bodies for link in body.links]


def check_gain_data(recordings, payloads) -> None:
    """Refuse data from which the drive gains cannot be found (see the module).

    Args:
        recordings: the fitted :class:`~armdyn.identification.data.Measurements`.
        payloads: their payloads.

    Raises:
        InputError: no recording of currents, or currents whose recordings all carry the same
            payload and no torque recording beside them.
    """
    currents = [(m, p) for m, p in zip(recordings, payloads) if m.current is not None]
    if not currents:
        raise InputError(one_line(
            f"payload given, but no recording has current.<joint> columns "
            f"({', '.join(m.source for m in recordings)}); a payload identifies drive gains "
            "(τ = gain × current): give recordings of motor currents"))
    states = {p for _, p in currents}
    if len(states) < 2 and all(m.current is not None for m in recordings):
        carried = next(iter(states))
        raise InputError(one_line(
            f"{', '.join(m.source for m, _ in currents)}: every recording of currents carries "
            f"{'the payload ' + carried.text() if carried else 'no payload'}; the drive gains "
            "need two that differ (one without the payload and one with it, say) or a "
            "recording of joint torques"))

"""Write identified parameters back: a copy of the user's URDF, and the armature beside it.

:func:`write_identified` edits, in a copy of the URDF's bytes
(:mod:`armdyn.identification.xml_spans`),
only these numbers; every other byte (comments, formatting, visuals, other elements) is kept:

* each moving body's ``<inertial>``: ``<mass value>``, ``<origin xyz>`` (the centre of mass)
  and ``<inertia ixx ... izz>``. The ``<origin rpy>`` the user wrote is kept: the tensor is
  written in that rotated frame (Rᵀ I_c R, R from rpy), as URDF defines it. A link without
  ``<inertial>`` gets one.
* ``<dynamics damping friction>`` of each chain joint whose viscous (damping) or Coulomb
  (friction) term was identified (the element added when absent).
* the armature, which URDF has no tag for, goes to a joint-terms file next to the output,
  ``<name>.joint_terms.toml`` (:mod:`armdyn.urdf.joint_terms_file`); ``armdyn.load_urdf(urdf,
  joint_terms_file=...)`` reads it. An identified torque offset (the sensor's bias, not the
  arm's) goes there too, in its own table ``[offset]``, which no model takes: it is for
  correcting the measured torques, and the next identification's prior; identified drive
  gains likewise in ``[drive_gains]`` (the file can be given as the drive gains of a later
  identification).

**Bodies merged from several links** (a flange or tool on a fixed joint, a hand with its
fingers locked): the identification sees only their sum. The other links keep their own
values, and the joint's child link gets the difference (identified body − the others, by the
parallel-axis theorem in the body's frame), so a gripper keeps its fingers' masses for when
they move. When the difference is not a physical body (the identified body lighter than the
parts hung on it, say), the whole body goes into the child link and the other links' masses
and inertias are written as 0, with a :class:`WriteBackWarning` naming them. Either way the
written file reloads, by armdyn and by Pinocchio, to the identified bodies; this is checked
before anything is written.
"""

from __future__ import annotations

import html
import math
import warnings
from pathlib import Path

import numpy as np

from armdyn._files import check_output
from armdyn.chain import Inertia
from armdyn.description import body_parameters
from armdyn.errors import ArmdynWarning, IdentificationError, InputError, UsageError
from armdyn.identification.consistent import body_layout, is_physical, non_physical_bodies
from armdyn.identification.xml_spans import Edits, scan
from armdyn.loading import load_urdf_string
from armdyn.urdf.joint_terms_file import joint_terms_file_text

__all__ = ["WriteBackWarning", "identified_urdf", "inertia_of", "joint_terms_file_path",
           "link_inertias", "write_identified"]

# The reloaded file must give the identified parameters to this, relative to each body's size.
RELOAD_RTOL = 1e-10
# URDF's <dynamics> attribute of each identified joint term.
DYNAMICS_ATTRIBUTES = {"viscous": "damping", "coulomb": "friction"}
JOINT_KINDS = ("armature", "viscous", "coulomb", "offset", "drive_gain")
_INERTIA = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2),
            ("izz", 2, 2))


class WriteBackWarning(ArmdynWarning):
    """A merged body's links could not keep their own values (see :mod:`write_back`)."""


def inertia_of(parameters) -> Inertia:
    """The :class:`~armdyn.chain.Inertia` (mass, centre of mass, I_c) of ten parameters π."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = (float(v) for v in parameters)
    com = np.array([hx, hy, hz]) / m
    about_origin = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return Inertia(m, com, about_origin - m * (com @ com * np.eye(3) - np.outer(com, com)))


def _parameters(inertia: Inertia) -> np.ndarray:
    return body_parameters(inertia)


def link_inertias(arm, values, names) -> dict[str, Inertia]:
    """What each edited link's ``<inertial>`` becomes, in its own frame (see the module).

    Returns:
        ``{link: Inertia}``: each body's child link, and (for a body whose difference is not
        physical) its other links with zero mass.
    """
    values = np.asarray(values, dtype=float)
    out = {}
    for body, (_, start) in zip(arm.chain.bodies, body_layout(names)[0]):
        identified = values[start:start + 10]
        poses = {body.links[0]: (np.eye(3), np.zeros(3))}
        others = np.zeros(10)
        for part in body.parts[1:]:
            rotation, translation = poses[part.parent]
            poses[part.link] = (rotation @ part.origin_rotation,
                                rotation @ part.origin_translation + translation)
            others += _parameters(part.inertia.transformed(*poses[part.link]))
        own = identified - others
        if not is_physical(own):
            warnings.warn(f"{arm.source}: the identified body of link '{body.links[0]}' is not "
                          f"a physical body once its merged links ({', '.join(body.links[1:])}) "
                          "are taken out: written whole into that link, the others with mass 0",
                          WriteBackWarning, stacklevel=2)
            own = identified
            out.update({part.link: Inertia.zero() for part in body.parts[1:]})
        out[body.links[0]] = inertia_of(own)
    return out


def _joint_values(arm, values, names) -> dict[str, dict[str, float]]:
    """``{joint: {kind: value}}`` of the joint columns (``<joint>.<kind>``)."""
    found = {}
    for value, name in zip(values, names):
        joint, _, kind = name.rpartition(".")
        if kind in JOINT_KINDS:
            if joint not in arm.joint_names:
                raise InputError(f"column {name!r}: {joint!r} is not a joint of the chain; its "
                                 f"joints are {', '.join(arm.joint_names)}")
            found.setdefault(joint, {})[kind] = float(value)
    return found


def _checked(arm, values, names):
    values = np.asarray(values, dtype=float).ravel()
    names = list(names)
    if values.size != len(names) or not np.all(np.isfinite(values)):
        raise InputError(f"write_identified: {values.size} values for {len(names)} names; give "
                         "one finite value per name")
    links = [link for link, _ in body_layout(names)[0]]
    expected = [body.links[0] for body in arm.chain.bodies]
    if links != expected:
        raise InputError(f"write_identified: the bodies are {', '.join(links) or 'none'}; the "
                         f"chain's are {', '.join(expected)} (ten columns each, in that order)")
    bad = non_physical_bodies(values, names)
    if bad:
        raise InputError(f"write_identified: body '{bad[0]}' is not physical (mass <= 0 or "
                         "pseudo-inertia not positive semidefinite); identify with the "
                         "consistent method")
    for joint, terms in _joint_values(arm, values, names).items():
        for kind, value in terms.items():
            if kind in ("armature", "viscous", "coulomb") and value < 0:
                raise InputError(f"write_identified: {joint}.{kind} = {value!r}: give a value "
                                 ">= 0 (identify with the consistent method)")
    return values, names


def _number(value: float) -> str:
    return repr(float(value))


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF's rotation of roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _by_name(edits: Edits, root, tag: str) -> dict:
    """The root's ``<tag name=...>`` children by (unescaped) name."""
    return {html.unescape(edits.value(element, "name")): element for element in root.children
            if element.name == tag and edits.value(element, "name") is not None}


def _edit_inertial(edits: Edits, link, inertia: Inertia) -> None:
    """Set (or add) a link's ``<inertial>`` to ``inertia``, keeping its ``<origin rpy>``."""
    inertial = link.child("inertial")
    origin = inertial.child("origin") if inertial is not None else None
    rpy = edits.value(origin, "rpy") if origin is not None else None
    rotation = _rpy_matrix(rpy.split()) if rpy and rpy.strip() else np.eye(3)
    tensor = rotation.T @ inertia.inertia @ rotation
    xyz = " ".join(_number(v) for v in inertia.com)
    entries = {name: _number(tensor[r, c]) for name, r, c in _INERTIA}
    tensor_text = " ".join(f'{name}="{value}"' for name, value in entries.items())
    mass = f'<mass value="{_number(inertia.mass)}"/>'
    if inertial is None:
        edits.insert(link, ["<inertial>", f'  <origin xyz="{xyz}" rpy="0 0 0"/>', f"  {mass}",
                            f"  <inertia {tensor_text}/>", "</inertial>"])
        return
    added = []
    if origin is None:
        added.append(f'<origin xyz="{xyz}" rpy="0 0 0"/>')
    else:
        edits.set(origin, "xyz", xyz)
    if inertial.child("mass") is None:
        added.append(mass)
    else:
        edits.set(inertial.child("mass"), "value", _number(inertia.mass))
    if inertial.child("inertia") is None:
        added.append(f"<inertia {tensor_text}/>")
    else:
        for name, value in entries.items():
            edits.set(inertial.child("inertia"), name, value)
    if added:
        edits.insert(inertial, added)


def _edit_dynamics(edits: Edits, joint, terms: dict[str, float]) -> None:
    """Set (or add) a joint's ``<dynamics damping friction>`` of its identified terms."""
    attributes = {DYNAMICS_ATTRIBUTES[kind]: _number(value) for kind, value in terms.items()
                  if kind in DYNAMICS_ATTRIBUTES}
    if not attributes:
        return
    dynamics = joint.child("dynamics")
    if dynamics is None:
        text = " ".join(f'{name}="{value}"' for name, value in attributes.items())
        edits.insert(joint, [f"<dynamics {text}/>"])
        return
    for name, value in attributes.items():
        edits.set(dynamics, name, value)


def identified_urdf(arm, data: bytes, values, names) -> bytes:
    """The URDF ``data`` with the identified inertials and ``<dynamics>`` written in."""
    values, names = _checked(arm, values, names)
    root = scan(data)
    edits = Edits(data)
    links, joints = _by_name(edits, root, "link"), _by_name(edits, root, "joint")
    for link, inertia in link_inertias(arm, values, names).items():
        if inertia.mass == 0 and links[link].child("inertial") is None:
            continue  # folded away, and massless already
        _edit_inertial(edits, links[link], inertia)
    for joint, terms in _joint_values(arm, values, names).items():
        _edit_dynamics(edits, joints[joint], terms)
    return edits.apply()


def joint_terms_file_path(out_urdf) -> Path:
    """The joint-terms file beside a URDF: ``identified.urdf`` → ``identified.joint_terms.toml``."""
    out = Path(out_urdf)
    return out.with_name(f"{out.stem}.joint_terms.toml")


def _check_reload(arm, text: bytes, values, names, source: str) -> None:
    """The written URDF, loaded again, gives the identified bodies and friction (else raise)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the user saw the file's warnings when loading it
        again = load_urdf_string(text, base=arm.chain.base, source=source,
                                 allow_nonphysical=getattr(arm, "allow_nonphysical", False),
                                 **arm.chain.selection)
    reloaded, _ = again.inertial_parameters()
    for link, start in body_layout(names)[0]:
        expected = values[start:start + 10]
        error = np.abs(reloaded[start:start + 10] - expected).max()
        if error > RELOAD_RTOL * np.abs(expected).max():
            raise IdentificationError(f"{source}: link '{link}' reloads {error:.3g} away from "
                                      "the identified body; nothing written")


def write_identified(source_urdf, out_urdf, arm, values, names) -> Path | None:
    """Write the identified parameters into a copy of the URDF, the armature beside it.

    Args:
        source_urdf: the user's URDF, as loaded into ``arm`` (a ``.xacro`` file: its
            expansion is written, since macros cannot be edited number by number); None:
            ``arm.urdf_bytes``.
        out_urdf: the URDF to write.
        arm: the arm the parameters are of.
        values: the parameters, shape (P,): ten per body (every body, chain order), then
            joint columns ``<joint>.armature``, ``.viscous``, ``.coulomb``, ``.offset`` (the
            offset into the joint-terms file only), as
            :func:`armdyn.identification.consistent.fit_consistent` takes them.
        names: their P names.

    Returns:
        the joint-terms file written (:func:`joint_terms_file_path`), or None when neither
        armature nor offset was identified (none written).

    Raises:
        InputError: names that do not fit the arm, a non-physical body or a negative joint
            term, or a ``source_urdf`` other than the one ``arm`` was loaded from.
        UsageError: an output that cannot be written.
    """
    data = arm.urdf_bytes
    if source_urdf is not None and not str(source_urdf).endswith(".xacro"):
        try:
            data = Path(source_urdf).read_bytes()
        except OSError as exc:
            raise InputError(f"{source_urdf}: cannot read it ({exc.strerror})") from None
        if data != arm.urdf_bytes:
            raise InputError(f"{source_urdf}: is not the URDF the arm was loaded from (it "
                             "changed since, or is another file); load it again")
    values, names = _checked(arm, values, names)
    out = Path(out_urdf)
    sidecar = joint_terms_file_path(out)
    check_output(out, "out_urdf=")
    text = identified_urdf(arm, data, values, names)
    _check_reload(arm, text, values, names, str(out))
    joints = _joint_values(arm, values, names)
    armature, offset, gains = ({joint: terms[kind] for joint, terms in joints.items()
                                if kind in terms} for kind in ("armature", "offset", "drive_gain"))
    try:
        out.write_bytes(text)
        if armature or offset or gains:
            sidecar.write_text(joint_terms_file_text(armature, out.name, offset=offset or None,
                                                     drive_gains=gains or None),
                               encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"out_urdf={str(out)!r}: cannot write it ({exc.strerror}); give a path "
                         "in an existing, writable folder") from exc
    return sidecar if armature or offset or gains else None

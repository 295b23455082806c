"""Inertials from a link's shape: the mass, CoM and inertia of a uniform solid filling it.

:func:`mesh_inertials` measures each link's collision geometry (its visual geometry when it has
none): boxes, cylinders and spheres exactly, meshes (:mod:`armdyn.checks.geometry` finds and
reads them) by trimesh's exact integrals over the closed triangle mesh, or over its convex hull
when the mesh is not closed (said in the result). The parts of a link are combined by the
parallel-axis theorem in the link's frame. :func:`write_inertials` writes them into a copy of
the URDF's bytes, changing only ``<mass>``, ``<origin xyz>`` and ``<inertia>`` of those links
(comments and formatting kept, as ``identify -o`` does; :mod:`armdyn.identification.write_back`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armdyn._files import check_output
from armdyn.chain import Inertia
from armdyn.checks.geometry import MeshResolver, _pose, _scale, inertial_of, read_mesh
from armdyn.errors import InputError, URDFValueError, one_line
from armdyn.identification.write_back import _edit_inertial
from armdyn.identification.xml_spans import Edits, by_name, scan
from armdyn.urdf import parse_xml, read_urdf_bytes

__all__ = ["LinkShape", "MeshInertials", "mesh_inertials", "shape_inertia", "write_inertials"]


@dataclass(frozen=True)
class LinkShape:
    """One link's inertial from its shape, and the one the URDF gave.

    Attributes:
        link: the link's name; source: what was measured (``"collision: 2 meshes"``).
        volume: m³; density: kg/m³.
        new: the inertial of the shape (mass, CoM and inertia about it in the link frame).
        old: the URDF's (``None`` when the link had no ``<inertial>``).
        notes: what was said while measuring (a convex hull used, say).
    """

    link: str
    source: str
    volume: float
    density: float
    new: Inertia
    old: Inertia | None
    notes: tuple = ()


@dataclass
class MeshInertials:
    """The inertials :func:`mesh_inertials` computed, and the URDF they came from."""

    source: str
    data: bytes
    links: list

    def table(self) -> str:
        """Old and new mass, CoM and principal moments of each link, one line each."""
        def moments(inertia):
            return "(" + ", ".join(f"{m:.4g}" for m in np.linalg.eigvalsh(inertia.inertia)) + ")"

        def com(inertia):
            return "(" + ", ".join(f"{c:.4g}" for c in inertia.com) + ")"

        lines = ["link | mass kg old -> new | CoM m old -> new | principal moments kg·m² "
                 "old -> new | from"]
        for shape in self.links:
            old = shape.old
            lines.append(
                f"{shape.link} | {old.mass:.4g} -> {shape.new.mass:.4g} | " if old else
                f"{shape.link} | - -> {shape.new.mass:.4g} | ")
            lines[-1] += (f"{com(old) if old else '-'} -> {com(shape.new)} | "
                          f"{moments(old) if old else '-'} -> {moments(shape.new)} | "
                          f"{shape.source}, {shape.volume:.4g} m³ at {shape.density:.4g} kg/m³")
            lines += [f"  {note}" for note in shape.notes]
        return "\n".join(lines)

    def urdf(self) -> bytes:
        """The URDF's bytes with these links' inertials written in (every other byte kept)."""
        root = scan(self.data)
        edits = Edits(self.data)
        links = by_name(edits, root, "link")
        for shape in self.links:
            _edit_inertial(edits, links[shape.link], shape.new)
        return edits.apply()


def shape_inertia(kind: str, size, density: float) -> tuple[float, Inertia]:
    """(volume, inertia) of a uniform box, cylinder (along z) or sphere at its frame's origin.

    Args:
        kind: ``"box"`` (size: x, y, z), ``"cylinder"`` (radius, length) or ``"sphere"``
            (radius); m.
        density: kg/m³.
    """
    if kind == "box":
        x, y, z = size
        volume = x * y * z
        m = density * volume
        moments = m / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])
    elif kind == "cylinder":
        r, length = size
        volume = math.pi * r * r * length
        m = density * volume
        side = m * (3.0 * r * r + length * length) / 12.0
        moments = np.array([side, side, m * r * r / 2.0])
    else:
        (r,) = size
        volume = 4.0 / 3.0 * math.pi * r ** 3
        m = density * volume
        moments = np.full(3, 0.4 * m * r * r)
    return volume, Inertia(m, np.zeros(3), np.diag(moments))


def _combined(parts) -> Inertia:
    mass = sum(part.mass for part in parts)
    com = np.sum([part.mass * part.com for part in parts], axis=0) / mass
    inertia = np.zeros((3, 3))
    for part in parts:
        d = part.com - com
        inertia += part.inertia + part.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertia(mass, com, (inertia + inertia.T) / 2.0)


def _unit_parts(node, resolver: MeshResolver, source: str):
    """([Inertia of each part at density 1], what, notes) of a link's geometry, or a reason."""
    for kind in ("collision", "visual"):
        elements = node.findall(kind)
        if elements:
            break
    else:
        return None, "no geometry", ()
    parts, names, notes = [], [], []
    for element in elements:
        geometry = element.find("geometry")
        shape = next(iter(geometry), None) if geometry is not None else None
        if shape is None:
            return None, f"a <{kind}> without a shape", ()
        rotation, translation = _pose(element)
        if shape.tag in ("box", "cylinder", "sphere"):
            key = {"box": ("size",), "cylinder": ("radius", "length"),
                   "sphere": ("radius",)}[shape.tag]
            size = [float(v) for k in key for v in shape.get(k, "").split()]
            _, unit = shape_inertia(shape.tag, size, 1.0)
            parts.append(unit.transformed(rotation, translation))
            names.append(shape.tag)
            continue
        if shape.tag != "mesh":
            return None, f"a <{shape.tag}> shape", ()
        filename = shape.get("filename", "")
        lookup = resolver.locate(filename)
        if lookup.path is None:
            return None, (f"mesh {filename} not found (looked in "
                          f"{', '.join(lookup.searched)}; pass package_paths=)"), ()
        scale = _scale(shape)
        if scale is None or not np.all(scale != 0):
            return None, f"mesh {lookup.path} with scale=\"{shape.get('scale')}\"", ()
        mesh, why = read_mesh(lookup.path)
        if mesh is None:
            return None, f"mesh {lookup.path} {why[2]}", ()
        mesh.apply_transform(np.diag([*scale, 1.0]))
        if not mesh.is_watertight:
            mesh = mesh.convex_hull
            notes.append(f"{lookup.path} is not closed: its convex hull was used")
        if mesh.volume < 0:
            mesh.invert()
        transform = np.eye(4)
        transform[:3, :3], transform[:3, 3] = rotation, translation
        mesh.apply_transform(transform)
        parts.append(Inertia(float(mesh.volume), np.asarray(mesh.center_mass, float),
                             np.asarray(mesh.moment_inertia, float)))
        names.append(Path(lookup.path).name)
    return parts, f"{kind} {' + '.join(names)}", tuple(notes)


def mesh_inertials(path, masses: dict | None = None, density: float | None = None,
                   package_paths: dict | None = None) -> MeshInertials:
    """Each link's inertial as a uniform solid filling its collision (or visual) geometry.

    Args:
        path: the URDF file.
        masses: ``{link: kg}``: these links get this mass, spread uniformly over their shape.
        density: kg/m³ of every other link with geometry (without it, only ``masses``' links).
        package_paths: ``{NAME: folder}`` of ``package://NAME/...`` meshes.

    Raises:
        InputError: neither ``masses`` nor ``density``; a mass or density that is not a
            positive number; a link of ``masses`` the file does not have, or whose geometry
            cannot be measured (the message says why).
        URDFError: the file is not a URDF armdyn reads.
    """
    masses = dict(masses or {})
    if not masses and density is None:
        raise InputError("mesh_inertials: give masses= ({link: kg}) or density= (kg/m³)")
    for name, value in [*masses.items(), *([("density", density)] if density is not None
                                           else [])]:
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            what = "density=" if name == "density" else f"masses= '{name}'"
            raise InputError(one_line(f"mesh_inertials: {what}: {value!r} is not a number > 0"))
    data = read_urdf_bytes(path)
    root = parse_xml(data, str(path))
    nodes = {node.get("name"): node for node in root.findall("link")}
    unknown = sorted(set(masses) - set(nodes))
    if unknown:
        raise InputError(one_line(f"{path}: masses= names link(s) {', '.join(unknown)} the "
                                  f"file does not have; its links: {', '.join(nodes)}"))
    resolver = MeshResolver(Path(path).resolve().parent, package_paths or {})
    out = []
    for name, node in nodes.items():
        if name not in masses and density is None:
            continue
        parts, what, notes = _unit_parts(node, resolver, str(path))
        if parts is None:
            if name in masses:
                raise URDFValueError(str(path), "link", name,
                                     f"its shape cannot be measured ({what})",
                                     "a link with box, cylinder, sphere or closed mesh geometry")
            continue
        unit = _combined(parts)
        if name in masses:
            link_density = masses[name] / unit.mass
        elif density is not None:
            link_density = density
        else:  # pragma: no cover - such a link was skipped above
            continue
        new = Inertia(unit.mass * link_density, unit.com, unit.inertia * link_density)
        out.append(LinkShape(name, what, unit.mass, link_density, new, inertial_of(node), notes))
    return MeshInertials(str(path), data, out)


def write_inertials(result: MeshInertials, out_urdf) -> Path:
    """Write ``result.urdf()`` to ``out_urdf`` (``out_urdf=``: a file in a writable folder)."""
    check_output(out_urdf, "out_urdf=")
    Path(out_urdf).write_bytes(result.urdf())
    return Path(out_urdf)

"""The volume and bounding box of a URDF link's geometry, for ``armdyn lint``.

Boxes, cylinders and spheres are measured exactly; meshes through trimesh (installed with
yourdfpy) when their file resolves: a relative path or ``file://`` from the URDF's folder, a
``package://PKG/...`` path from a folder named PKG above the URDF (or holding a folder PKG), or
from ``ROS_PACKAGE_PATH``. Collision geometry is used, visual geometry when a link has none.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["LinkGeometry", "link_geometry", "resolve_mesh"]


@dataclass(frozen=True)
class LinkGeometry:
    """What a link's geometry says about its size.

    Attributes:
        volume: m³ (``None`` when some geometry could not be measured).
        lower, upper: its bounding box in the link frame, shape (3,), m.
        kind: ``"collision"`` or ``"visual"``; missing: geometry that could not be measured.
    """

    volume: float | None
    lower: np.ndarray
    upper: np.ndarray
    kind: str
    missing: tuple = ()

    @property
    def diagonal(self) -> float:
        """Length of the bounding box's diagonal, m."""
        return float(np.linalg.norm(self.upper - self.lower))


def resolve_mesh(filename: str, urdf_dir: Path) -> Path | None:
    """The file of a mesh's ``filename``, or ``None`` when it is not found."""
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    if not filename.startswith("package://"):
        path = Path(filename) if os.path.isabs(filename) else urdf_dir / filename
        return path if path.is_file() else None
    package, _, rest = filename[len("package://"):].partition("/")
    roots = [p for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    for folder in [urdf_dir, *urdf_dir.parents, *map(Path, roots)]:
        for candidate in (folder / rest if folder.name == package else None,
                          folder / package / rest):
            if candidate is not None and candidate.is_file():
                return candidate
    return None


def _pose(node) -> tuple[np.ndarray, np.ndarray]:
    origin = node.find("origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None
                              else "0 0 0").split()]
    r, p, y = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None
                                  else "0 0 0").split()]
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), \
        math.cos(y), math.sin(y)
    rotation = np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                         [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                         [-sp, cp * sr, cp * cr]])
    return rotation, np.array(xyz)


def _primitive(shape) -> tuple[float, np.ndarray, np.ndarray] | None:
    """(volume, lower, upper) of a box, cylinder or sphere in its own frame."""
    if shape.tag == "box":
        size = np.array([float(v) for v in shape.get("size").split()])
        return float(np.prod(size)), -size / 2, size / 2
    if shape.tag == "cylinder":
        r, length = float(shape.get("radius")), float(shape.get("length"))
        half = np.array([r, r, length / 2])
        return math.pi * r * r * length, -half, half
    if shape.tag == "sphere":
        r = float(shape.get("radius"))
        return 4.0 / 3.0 * math.pi * r ** 3, -np.full(3, r), np.full(3, r)
    return None


def _mesh(shape, urdf_dir: Path):
    """(volume, lower, upper) of a mesh (its convex hull's volume unless watertight)."""
    path = resolve_mesh(shape.get("filename", ""), urdf_dir)
    if path is None:
        return None
    import trimesh  # deferred: its import costs ~0.3 s, only for links with meshes

    scale = np.array([float(v) for v in shape.get("scale", "1 1 1").split()])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mesh = trimesh.load(str(path), force="mesh")
    except Exception:  # a file trimesh cannot read is geometry we cannot measure
        return None
    if mesh.is_empty:
        return None
    mesh.apply_scale(scale)
    volume = abs(mesh.volume) if mesh.is_watertight else mesh.convex_hull.volume
    return float(volume), np.asarray(mesh.bounds[0]), np.asarray(mesh.bounds[1])


def link_geometry(link, urdf_dir: Path) -> LinkGeometry | None:
    """The geometry of a ``<link>`` element (lxml), or ``None`` when it has none."""
    for kind in ("collision", "visual"):
        nodes = link.findall(kind)
        if nodes:
            break
    else:
        return None
    volume, corners, missing = 0.0, [], []
    for node in nodes:
        shape = next(iter(node.find("geometry") if node.find("geometry") is not None else []),
                     None)
        measured = None if shape is None else (
            _mesh(shape, urdf_dir) if shape.tag == "mesh" else _primitive(shape))
        if measured is None:
            missing.append(shape.get("filename", shape.tag) if shape is not None else kind)
            continue
        rotation, translation = _pose(node)
        part_volume, lower, upper = measured
        volume += part_volume
        box = np.array([[x, y, z] for x in (lower[0], upper[0]) for y in (lower[1], upper[1])
                        for z in (lower[2], upper[2])])
        corners.append(box @ rotation.T + translation)
    if not corners:
        return LinkGeometry(None, np.zeros(3), np.zeros(3), kind, tuple(missing))
    points = np.vstack(corners)
    return LinkGeometry(None if missing else volume, points.min(axis=0), points.max(axis=0),
                        kind, tuple(missing))

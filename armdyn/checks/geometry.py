"""The volume and bounding box of a URDF link's geometry, for ``armdyn lint``.

Boxes, cylinders and spheres are measured exactly; meshes through trimesh (the extra
``armdyn[meshes]``) when their file is found (:class:`MeshResolver`). Collision geometry is
used, visual geometry when a link has none.

Mesh files are untrusted input like the URDF: a file over :data:`MAX_MESH_BYTES` is not read,
a COLLADA file (XML) declaring a DTD or an entity is refused before any XML parser sees it, and
a mesh is read from its bytes alone (no textures or other files it names are opened).
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import re
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armdyn.chain import Inertia

__all__ = ["LinkGeometry", "MAX_MESH_BYTES", "MeshLookup", "MeshResolver", "Note",
           "inertial_of", "link_geometry", "resolve_mesh"]

# Largest mesh file read, bytes: the meshes of example-robot-data are at most ~20 MB.
MAX_MESH_BYTES = 256 * 2 ** 20
# Formats trimesh reads from bytes alone (suffix -> trimesh's file type).
MESH_FORMATS = {".stl": "stl", ".obj": "obj", ".dae": "dae", ".ply": "ply", ".off": "off",
                ".glb": "glb"}
# Folders above the URDF's that are searched (and their subfolders): a description package
# keeps its URDF one or two levels below its root, a project its packages one or two below its
# own (a workspace's ws/src/pkg/urdf/). The search stops at the first folder holding ``.git``,
# and below the home folder, the temporary folder and ``/`` (never a project's).
MAX_ANCESTORS = 3
# Subfolders of one folder looked at for a package.xml (a bigger folder is not a package tree).
MAX_SUBFOLDERS = 500
_DOCTYPE = re.compile(rb"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)


@dataclass(frozen=True)
class Note:
    """Something said about a link's geometry: level (``"warning"``/``"info"``), id, text."""

    level: str
    id: str
    text: str


@dataclass(frozen=True)
class LinkGeometry:
    """What a link's geometry says about its size.

    Attributes:
        volume: m³ (``None`` when some geometry could not be measured).
        lower, upper: its bounding box in the link frame, shape (3,), m.
        kind: ``"collision"`` or ``"visual"``; missing: geometry that could not be measured.
        notes: what was found or not found while measuring it (:class:`Note`).
    """

    volume: float | None
    lower: np.ndarray
    upper: np.ndarray
    kind: str
    missing: tuple = ()
    notes: tuple = ()

    @property
    def diagonal(self) -> float:
        """Length of the bounding box's diagonal, m."""
        return float(np.linalg.norm(self.upper - self.lower))


@dataclass(frozen=True)
class MeshLookup:
    """Where a mesh's ``filename`` led.

    Attributes:
        path: the file, or ``None`` when none was found.
        how: how it was found (``"package_paths"``, ``"ROS_PACKAGE_PATH"``, ``"package.xml"``,
            ``"folder name"``, ``"path tail"``, ``"relative path"``, ``"absolute path"``), or why
            not.
        root: the folder it was found under (for a package: the package's folder).
        searched: the folders looked in, nearest first.
    """

    path: Path | None
    how: str
    root: Path | None = None
    searched: tuple = ()


def _inside(candidate: str, root: Path) -> bool:
    """Whether ``candidate`` (not resolved: ``..`` counted, links not followed) is in ``root``."""
    normal, top = os.path.normpath(candidate), os.path.normpath(str(root))
    return normal == top or normal.startswith(top.rstrip(os.sep) + os.sep)


def _is_file(candidate: Path) -> bool:
    try:
        return candidate.is_file()  # a regular file: not a device, a FIFO or a folder
    except OSError:
        return False


@dataclass
class MeshResolver:
    """Finds the files of a URDF's meshes as users lay them out.

    ``package://NAME/rest`` is looked up, in order, in ``package_paths[NAME]``; in
    ``ROS_PACKAGE_PATH`` (a folder NAME, or one whose ``package.xml`` names NAME, in each entry
    or up to two levels below it) and ``AMENT_PREFIX_PATH`` (``share/NAME``); then among the
    URDF's folder, its ancestors (:data:`MAX_ANCESTORS`) and their subfolders, a folder whose
    ``package.xml`` names NAME or that is named NAME; and, when NAME is nowhere, by the longest
    tail of ``rest`` (at least a folder and the file) found under those folders, nearest first
    (a copied ``z1_description/`` resolves ``package://example-robot-data/robots/z1_description/
    meshes/...``). A relative path is taken from the URDF's folder, ``file://`` and absolute
    paths as they are. A path never leaves the folder it was looked up in (``..`` out of a
    package is refused), and only regular files are taken.

    Args:
        urdf_dir: the URDF's folder.
        package_paths: ``{NAME: folder}`` given by the user, looked in first.
    """

    urdf_dir: Path
    package_paths: dict = field(default_factory=dict)

    def __post_init__(self):
        self.urdf_dir = Path(os.path.abspath(self.urdf_dir))
        self.package_paths = {name: Path(os.path.abspath(folder))
                              for name, folder in (self.package_paths or {}).items()}
        self._ancestors = self._climb()
        self._folders = None  # the ancestors and their subfolders, listed on first need
        self._packages = {}

    def _climb(self) -> list:
        stops = {Path(os.path.expanduser("~")), Path(os.path.abspath(tempfile.gettempdir()))}
        out, folder = [], self.urdf_dir
        for _ in range(MAX_ANCESTORS + 1):
            if folder in stops or folder == Path(folder.anchor):
                break
            out.append(folder)
            if (folder / ".git").exists() or folder.parent == folder:
                break
            folder = folder.parent
        return out or [self.urdf_dir]

    def folders(self) -> list:
        """The URDF's folder, its ancestors and their subfolders, nearest first."""
        if self._folders is None:
            seen, out = set(), []
            for ancestor in self._ancestors:
                for folder in [ancestor, *_subfolders(ancestor)]:
                    if folder not in seen:
                        seen.add(folder)
                        out.append(folder)
            self._folders = out
        return self._folders

    def _package(self, name: str):
        """(folder, how) of package ``name``, or ``None``."""
        if name in self._packages:
            return self._packages[name]
        found = None
        if name in self.package_paths:
            found = (self.package_paths[name], "package_paths")
        for entry in _env_paths("ROS_PACKAGE_PATH") if found is None else []:
            # a workspace's src/ holds packages, or repositories of packages: two levels
            below = _subfolders(entry)
            for folder in [entry, *below, *(f for sub in below for f in _subfolders(sub))]:
                if folder.name == name or _package_name(folder) == name:
                    found = (folder, "ROS_PACKAGE_PATH")
                    break
            if found:
                break
        for prefix in _env_paths("AMENT_PREFIX_PATH") if found is None else []:
            if (prefix / "share" / name).is_dir():
                found = (prefix / "share" / name, "AMENT_PREFIX_PATH")
                break
        if found is None:
            for folder in self.folders():
                if _package_name(folder) == name:
                    found = (folder, "package.xml")
                    break
        if found is None:
            for folder in self.folders():
                if folder.name == name:
                    found = (folder, "folder name")
                    break
        self._packages[name] = found
        return found

    def locate(self, filename: str) -> MeshLookup:
        """Where ``filename`` (a ``<mesh filename>``) is, or where it was looked for."""
        if filename.startswith("file://"):
            filename = filename[len("file://"):]
        if not filename.startswith("package://"):
            if os.path.isabs(filename):
                path = Path(filename)
                return MeshLookup(path if _is_file(path) else None, "absolute path",
                                  path.parent, (str(path.parent),))
            top = self._ancestors[-1]
            candidate = os.path.join(self.urdf_dir, filename)
            if not _inside(candidate, top):
                return MeshLookup(None, f"relative path leaving {top}", None, (str(top),))
            path = Path(os.path.normpath(candidate))
            return MeshLookup(path if _is_file(path) else None, "relative path",
                              self.urdf_dir, (str(self.urdf_dir),))
        name, _, rest = filename[len("package://"):].partition("/")
        package = self._package(name)
        if package is not None:
            folder, how = package
            candidate = os.path.join(folder, rest)
            if not _inside(candidate, folder):
                return MeshLookup(None, f"path leaving package {name} ({folder})", folder,
                                  (str(folder),))
            path = Path(os.path.normpath(candidate))
            if _is_file(path):
                return MeshLookup(path, how, folder, (str(folder),))
        return self._tail(rest, package)

    def _tail(self, rest: str, package) -> MeshLookup:
        parts = [part for part in rest.split("/") if part not in ("", ".")]
        searched = tuple(str(folder) for folder in self._ancestors)
        if ".." in parts or not parts:
            return MeshLookup(None, "not found", None, searched)
        shortest = min(2, len(parts))
        for count in range(len(parts), shortest - 1, -1):
            tail = os.path.join(*parts[-count:])
            for folder in self.folders():
                path = folder / tail
                if _is_file(path):
                    return MeshLookup(path, "path tail", folder, searched)
        how = "not found" if package is None else f"not in package folder {package[0]}"
        return MeshLookup(None, how, None, searched)


def _env_paths(variable: str) -> list:
    return [Path(p) for p in os.environ.get(variable, "").split(os.pathsep) if p]


def _subfolders(folder: Path) -> list:
    try:
        with os.scandir(folder) as entries:
            out: list[Path] = []
            for entry in entries:
                if len(out) >= MAX_SUBFOLDERS:
                    break
                if entry.is_dir(follow_symlinks=False) and not entry.name.startswith("."):
                    out.append(Path(entry.path))
    except OSError:
        return []
    return sorted(out)


_PACKAGE_NAME = re.compile(rb"<name>\s*([^<\s]+)\s*</name>")


def _package_name(folder: Path) -> str | None:
    """The ``<name>`` of ``folder/package.xml`` (read as text: no XML parser sees it)."""
    try:
        with open(folder / "package.xml", "rb") as handle:
            match = _PACKAGE_NAME.search(handle.read(65536))
    except OSError:
        return None
    return match.group(1).decode("utf-8", "replace") if match else None


def resolve_mesh(filename: str, urdf_dir: Path, package_paths: dict | None = None) -> Path | None:
    """The file of a mesh's ``filename``, or ``None`` when not found (:class:`MeshResolver`)."""
    return MeshResolver(Path(urdf_dir), package_paths or {}).locate(filename).path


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


def inertial_of(node) -> Inertia | None:
    """A URDF ``<link>`` element's ``<inertial>`` in the link frame, as written (None: none).

    Missing ``<inertia>`` entries read as 0. The numbers are taken as they are: the URDF
    checks (``armdyn.urdf``) have already refused the ones that are not finite.
    """
    inertial = node.find("inertial")
    if inertial is None or inertial.find("mass") is None:
        return None
    rotation, com = _pose(inertial)
    values = inertial.find("inertia")
    get = (lambda k: float(values.get(k, "0"))) if values is not None else (lambda k: 0.0)
    tensor = np.array([[get("ixx"), get("ixy"), get("ixz")], [get("ixy"), get("iyy"), get("iyz")],
                       [get("ixz"), get("iyz"), get("izz")]])
    return Inertia(float(inertial.find("mass").get("value")), com,
                   rotation @ tensor @ rotation.T)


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


# Meshes read so far, by the SHA-256 of their bytes and their format: (vertices, faces, closed).
_MESH_CACHE: dict = {}
_MESH_CACHE_SIZE = 512


def _size_text(size: int) -> str:
    return f"{size / 2 ** 30:.3g} GB" if size >= 2 ** 30 else f"{size / 2 ** 20:.3g} MB"


def read_mesh(path: Path):
    """``(trimesh.Trimesh, None)`` of a mesh file, or ``(None, (level, id, why))``.

    Raises nothing for a bad file: too big, an unknown format, a COLLADA file with a DTD or
    entities, bytes trimesh cannot read or an empty mesh are each a reason.
    """
    suffix = path.suffix.lower()
    if suffix not in MESH_FORMATS:
        return None, ("info", "mesh-unreadable",
                      f"format '{suffix or path.name}' is not read (armdyn reads "
                      + ", ".join(s[1:].upper() for s in MESH_FORMATS) + ")")
    size = path.stat().st_size
    if size > MAX_MESH_BYTES:
        return None, ("warning", "mesh-unreadable",
                      f"is {_size_text(size)}, over the {_size_text(MAX_MESH_BYTES)} armdyn "
                      "reads of one mesh: not read")
    data = path.read_bytes()[:MAX_MESH_BYTES]
    if suffix == ".dae" and _DOCTYPE.search(data):
        return None, ("warning", "mesh-unreadable",
                      "COLLADA (XML) with a DTD or entity declaration, refused (it could read "
                      "other files or expand without bound): not read")
    try:
        import trimesh  # deferred: its import costs ~0.3 s, only for links with meshes
    except ImportError:
        return None, ("info", "mesh-unreadable",
                      "not read: meshes need trimesh (pip install \"armdyn[meshes]\")")
    key = (hashlib.sha256(data).hexdigest(), suffix)
    if key not in _MESH_CACHE:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                # From the bytes, with no resolver: no texture or buffer file is opened.
                mesh = trimesh.load(io.BytesIO(data), file_type=MESH_FORMATS[suffix],
                                    force="mesh", process=True)
        except Exception as exc:  # noqa: BLE001 - any failure of a third-party reader
            text = " ".join(str(exc).split())[:120] or type(exc).__name__
            return None, ("warning", "mesh-unreadable", f"cannot be read ({text})")
        if not isinstance(mesh, trimesh.Trimesh) or mesh.is_empty or len(mesh.faces) == 0:
            return None, ("warning", "mesh-unreadable", "holds no triangles")
        if not np.all(np.isfinite(mesh.vertices)):
            return None, ("warning", "mesh-unreadable", "has vertices that are not finite")
        if len(_MESH_CACHE) >= _MESH_CACHE_SIZE:
            _MESH_CACHE.pop(next(iter(_MESH_CACHE)))
        _MESH_CACHE[key] = mesh
    return _MESH_CACHE[key].copy(), None


def _scale(shape):
    text = shape.get("scale", "1 1 1").split()
    try:
        scale = np.array([float(v) for v in text])
    except ValueError:
        return None
    if scale.shape == (1,):
        scale = np.repeat(scale, 3)
    return scale if scale.shape == (3,) and np.all(np.isfinite(scale)) else None


def _mesh(shape, resolver: MeshResolver, link: str, notes: list):
    """(volume, lower, upper) of a mesh (its convex hull's volume unless closed), or ``None``."""
    filename = shape.get("filename", "")
    if not filename.strip():
        notes.append(("noted", filename, None))
        notes.append(Note("warning", "mesh-unreadable",
                          "has a <mesh> without a filename: not measured"))
        return None
    lookup = resolver.locate(filename)
    if lookup.path is None:
        notes.append(("not-found", filename, lookup))
        return None
    notes.append(("found", filename, lookup))
    shown = f"mesh {lookup.path}"
    scale = _scale(shape)
    if scale is None or not np.all(scale != 0):
        notes.append(Note("warning", "mesh-scale",
                          f"{shown} has scale=\"{shape.get('scale')}\"; a "
                          "scale of three non-zero numbers is valid: not measured"))
        return None
    mesh, why = read_mesh(lookup.path)
    if mesh is None:
        level, key, text = why
        notes.append(Note(level, key, f"{shown} {text}"))
        return None
    if np.any(scale < 0):
        notes.append(Note("info", "mesh-scale",
                          f"{shown} has a negative scale "
                          f"\"{shape.get('scale')}\" (mirrored): measured mirrored"))
    mesh.apply_transform(np.diag([*scale, 1.0]))
    if mesh.is_watertight:
        volume = abs(float(mesh.volume))
    else:
        volume = float(mesh.convex_hull.volume)
        notes.append(Note("info", "mesh-not-closed",
                          f"{shown} is not closed (not watertight): its convex "
                          f"hull's volume {volume:.3g} m³ is used"))
    return volume, np.asarray(mesh.bounds[0]), np.asarray(mesh.bounds[1])


def link_geometry(link, urdf_dir: Path, resolver: MeshResolver | None = None):
    """The geometry of a ``<link>`` element (lxml), or ``None`` when it has none.

    Args:
        link: the ``<link>`` element.
        urdf_dir: the URDF's folder (meshes are looked up from it).
        resolver: the :class:`MeshResolver` to use (default: one for ``urdf_dir``).

    Returns:
        A :class:`LinkGeometry` whose ``notes`` hold :class:`Note` items and, for each mesh,
        ``("found" | "not-found" | "noted", filename, MeshLookup | None)``.
    """
    resolver = resolver or MeshResolver(Path(urdf_dir))
    for kind in ("collision", "visual"):
        nodes = link.findall(kind)
        if nodes:
            break
    else:
        return None
    volume, corners, missing = 0.0, [], []
    notes: list[Any] = []  # Note items and (kind, filename, MeshLookup | None)
    for node in nodes:
        shape = next(iter(node.find("geometry") if node.find("geometry") is not None else []),
                     None)
        measured = None if shape is None else (
            _mesh(shape, resolver, link.get("name"), notes) if shape.tag == "mesh"
            else _primitive(shape))
        if measured is None:
            missing.append(kind if shape is None else shape.get("filename", "")
                           if shape.tag == "mesh" else shape.tag)
            continue
        rotation, translation = _pose(node)
        part_volume, lower, upper = measured
        volume += part_volume
        box = np.array([[x, y, z] for x in (lower[0], upper[0]) for y in (lower[1], upper[1])
                        for z in (lower[2], upper[2])])
        corners.append(box @ rotation.T + translation)
    if not corners:
        return LinkGeometry(None, np.zeros(3), np.zeros(3), kind, tuple(missing), tuple(notes))
    points = np.vstack(corners)
    return LinkGeometry(None if missing else volume, points.min(axis=0), points.max(axis=0),
                        kind, tuple(missing), tuple(notes))

"""Pictures of a URDF's links for ``armdyn lint --plot DIR`` and ``--html FILE``.

The robot at its zero pose (every joint at 0): each link's geometry (collision, visual when a
link has none; meshes found as :class:`~armdyn.checks.geometry.MeshResolver` finds them), the
uniform box that has the URDF's inertia (:func:`equivalent_box`: the same mass and principal
moments, along the principal axes, at the CoM) and the CoM itself. Links with an error
finding are drawn red, with a warning orange. A box far larger than the link's shape is an
inertia too big (g·mm² read as kg·m²), a box of nothing a point mass, a CoM off the shape a CoM
in the wrong place.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from armdyn._optional import pyplot
from armdyn.checks.geometry import MeshResolver, _pose, _scale, inertial_of, read_mesh
from armdyn.errors import MissingDependencyError
from armdyn.urdf import parse_xml, read_urdf_bytes

__all__ = ["equivalent_box", "scene", "write_html", "write_plot", "zero_pose"]

COLOURS = {"error": (0.85, 0.1, 0.1), "warning": (0.95, 0.55, 0.0), None: (0.15, 0.35, 0.8)}
# Triangles drawn of one mesh in the PNG (a random subset beyond: matplotlib draws each).
MAX_PLOT_FACES = 1500


def _transform(rotation, translation) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, translation
    return out


def zero_pose(root) -> dict:
    """Each link's pose in the root's frame with every joint at 0, 4×4."""
    children = defaultdict(list)
    parents = set()
    for joint in root.findall("joint"):
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
        children[parent].append((child, _transform(*_pose(joint))))
        parents.add(child)
    poses = {}
    stack = [(node.get("name"), np.eye(4)) for node in root.findall("link")
             if node.get("name") not in parents]
    while stack:
        name, pose = stack.pop()
        poses[name] = pose
        stack.extend((child, pose @ offset) for child, offset in children[name])
    return poses


def equivalent_box(mass: float, tensor: np.ndarray):
    """(extents (3,), principal axes (3, 3)) of the uniform box of ``mass`` with inertia ``tensor``.

    For moments I1, I2, I3 along the axes: extent_1 = sqrt(6 (I2 + I3 - I1) / m), and so on
    (a tensor breaking the triangle inequality gives a zero extent). ``None`` without mass.
    """
    if not mass > 0:
        return None
    moments, axes = np.linalg.eigh((tensor + tensor.T) / 2.0)
    total = np.sum(moments)
    extents = np.sqrt(np.maximum(6.0 * (total - 2.0 * moments) / mass, 0.0))
    return extents, axes


def _shapes(node, resolver: MeshResolver) -> list:
    """The link's geometry as trimesh meshes in the link frame (what cannot be read is left out)."""
    import trimesh  # deferred: ~0.3 s, and only the pictures need meshes of primitives

    for kind in ("collision", "visual"):
        elements = node.findall(kind)
        if elements:
            break
    else:
        return []
    out = []
    for element in elements:
        geometry = element.find("geometry")
        shape = next(iter(geometry), None) if geometry is not None else None
        mesh = None
        try:
            if shape is None:
                continue
            if shape.tag == "box":
                mesh = trimesh.creation.box(extents=[float(v) for v in shape.get("size").split()])
            elif shape.tag == "cylinder":
                mesh = trimesh.creation.cylinder(radius=float(shape.get("radius")),
                                                 height=float(shape.get("length")))
            elif shape.tag == "sphere":
                mesh = trimesh.creation.icosphere(radius=float(shape.get("radius")))
            elif shape.tag == "mesh":
                lookup = resolver.locate(shape.get("filename", ""))
                scale = _scale(shape)
                if lookup.path is not None and scale is not None and np.all(scale != 0):
                    mesh, _ = read_mesh(lookup.path)
                    if mesh is not None:
                        mesh.apply_transform(np.diag([*scale, 1.0]))
        except (TypeError, ValueError, AttributeError):  # lint has said what is wrong
            mesh = None
        if mesh is not None:
            mesh.apply_transform(_transform(*_pose(element)))
            out.append(mesh)
    return out


def _model(path, report, package_paths, xacro_args):
    data = read_urdf_bytes(path, xacro_args)
    root = parse_xml(data, str(path))
    resolver = MeshResolver(Path(path).resolve().parent, package_paths or {})
    levels = {}
    for finding in report.findings:
        if finding.element == "link" and finding.level in ("error", "warning"):
            if levels.get(finding.name) != "error":
                levels[finding.name] = finding.level
    poses = zero_pose(root)
    links = []
    for node in root.findall("link"):
        name = node.get("name")
        pose = poses.get(name, np.eye(4))
        meshes = [mesh.copy().apply_transform(pose) for mesh in _shapes(node, resolver)]
        box = com = None
        inertial = inertial_of(node)
        if inertial is not None:
            mass, centre, tensor = inertial.mass, inertial.com, inertial.inertia
            com = pose[:3, :3] @ centre + pose[:3, 3]
            found = equivalent_box(mass, tensor)
            if found is not None:
                extents, axes = found
                box = (extents, _transform(pose[:3, :3] @ axes, com))
        links.append((name, levels.get(name), meshes, box, com))
    return root.get("name"), links


def _size(links) -> float:
    points = [p for _, _, meshes, _, com in links for p in
              ([mesh.bounds[0] for mesh in meshes] + [mesh.bounds[1] for mesh in meshes]
               + ([com] if com is not None else []))]
    if not points:
        return 1.0
    stacked = np.array(points)
    return float(np.linalg.norm(stacked.max(axis=0) - stacked.min(axis=0))) or 1.0


def write_plot(path, report, folder, package_paths=None, xacro_args=None) -> Path:
    """Write ``folder/<robot>.png`` of the robot at its zero pose (see the module's docstring).

    Raises:
        MissingDependencyError: matplotlib or trimesh is missing.
    """
    _need_trimesh()
    plt = pyplot()
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # with pyplot

    robot, links = _model(path, report, package_paths, xacro_args)
    figure = plt.figure(figsize=(8, 8))
    axes = figure.add_subplot(projection="3d")
    rng = np.random.default_rng(0)
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    everything = []
    for name, level, meshes, box, com in links:
        colour = COLOURS[level]
        for mesh in meshes:
            faces = mesh.faces
            if len(faces) > MAX_PLOT_FACES:
                faces = faces[rng.choice(len(faces), MAX_PLOT_FACES, replace=False)]
            axes.add_collection3d(Poly3DCollection(mesh.vertices[faces], alpha=0.25,
                                                   facecolor=(0.6, 0.6, 0.6), edgecolor="none"))
            everything += [mesh.bounds[0], mesh.bounds[1]]
        if box is not None:
            extents, pose = box
            points = (corners * extents) @ pose[:3, :3].T + pose[:3, 3]
            axes.add_collection3d(Line3DCollection([(points[a], points[b]) for a, b in edges],
                                                   colors=[colour], linewidths=1.2))
        if com is not None:
            axes.scatter(*com, color=colour, s=18)
            everything.append(com)
            if level:
                axes.text(*com, f" {name}", color=colour, fontsize=8)
    if everything:
        points = np.array(everything)
        middle = (points.max(axis=0) + points.min(axis=0)) / 2.0
        half = max(float(np.max(points.max(axis=0) - points.min(axis=0))) / 2.0, 1e-3)
        for setter, centre in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), middle):
            setter(centre - half, centre + half)
    axes.set_box_aspect((1, 1, 1))
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_zlabel("z (m)")
    counts = report.counts()
    axes.set_title(f"{robot} at q = 0: shapes (grey), boxes of the URDF inertias and CoMs\n"
                   f"(blue ok, orange warning, red error; {counts['error']} error(s), "
                   f"{counts['warning']} warning(s))", fontsize=9)
    Path(folder).mkdir(parents=True, exist_ok=True)
    out = Path(folder) / f"{robot}.png"
    figure.savefig(out, dpi=110)
    plt.close(figure)
    return out


def write_html(path, report, out, package_paths=None, xacro_args=None) -> Path:
    """Write an interactive 3-D view of :func:`scene` for a browser (which loads three.js).

    Raises:
        MissingDependencyError: trimesh is missing.
    """
    from trimesh.viewer.notebook import scene_to_html  # deferred: optional, ~0.3 s

    Path(out).write_text(scene_to_html(scene(path, report, package_paths, xacro_args)))
    return Path(out)


def scene(path, report, package_paths=None, xacro_args=None):
    """The robot at q = 0 as a ``trimesh.Scene`` of named geometry.

    Per link: ``"<link> shape <i>"`` (grey), ``"<link> inertia box"`` and ``"<link> CoM"``
    (blue, orange for a warning, red for an error).

    Raises:
        MissingDependencyError: trimesh is missing.
    """
    _need_trimesh()
    import trimesh  # deferred: ~0.3 s, only for pictures

    _, links = _model(path, report, package_paths, xacro_args)
    view = trimesh.Scene()
    radius = 0.01 * _size(links)
    for name, level, meshes, box, com in links:
        rgb = [int(255 * c) for c in COLOURS[level]]
        for index, mesh in enumerate(meshes):
            mesh.visual = trimesh.visual.ColorVisuals(mesh, face_colors=[160, 160, 160, 110])
            view.add_geometry(mesh, node_name=f"{name} shape {index}",
                               geom_name=f"{name} shape {index}")
        if box is not None:
            extents, pose = box
            shell = trimesh.creation.box(extents=np.maximum(extents, 1e-6), transform=pose)
            shell.visual = trimesh.visual.ColorVisuals(shell, face_colors=rgb + [90])
            view.add_geometry(shell, node_name=f"{name} inertia box",
                               geom_name=f"{name} inertia box")
        if com is not None:
            ball = trimesh.creation.icosphere(subdivisions=1, radius=radius)
            ball.apply_translation(com)
            ball.visual = trimesh.visual.ColorVisuals(ball, face_colors=rgb + [255])
            view.add_geometry(ball, node_name=f"{name} CoM", geom_name=f"{name} CoM")
    return view


def _need_trimesh() -> None:
    try:  # deferred: trimesh is optional (armdyn[meshes]) and costs ~0.3 s to import
        import trimesh  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError("pictures need trimesh: pip install \"armdyn[meshes]\"") \
            from exc

"""``lint``: findings about a URDF that imports fine but is physically implausible.

Every link and actuated joint of the file is looked at (the chain's bodies for the checks
along the chain); each finding has an id (to silence it), a level, the link or joint, the
value and the range it was expected in. The ranges (:data:`RANGES`) were set on the
fixed-base arms of example-robot-data: none of those trips an error.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from armdyn.arm import load_urdf
from armdyn.chain import ACTUATED_TYPES
from armdyn.checks.geometry import MeshResolver, Note, link_geometry
from armdyn.checks.junit import junit, suite_name
from armdyn.errors import ChainSelectionError, InputError, URDFInertiaError, one_line
from armdyn.urdf import parse_xml, read_urdf_bytes
from armdyn.urdf.checks import INERTIA_ATOL, INERTIA_RTOL

__all__ = ["ERROR", "Finding", "INFO", "LINT_SCHEMA", "LintReport", "RANGES", "WARNING", "lint"]

ERROR, WARNING, INFO = "error", "warning", "info"
LINT_SCHEMA = "armdyn.lint/1"
# id -> (warning range, error range) of the value checked; outside the first is a warning,
# outside the second an error.
RANGES = {
    # kg/m³: mass over the volume of the collision geometry (a mesh's convex hull unless it is
    # closed). Hollow aluminium shells (~300) to solid steel (7850); a mesh's hull or boxes
    # around a slim link make it look lighter, so the error range is wider.
    "density": ((100.0, 10000.0), (10.0, 30000.0)),
    # trace(I) over that of a solid box of the link's mass filling the geometry's bounding box:
    # a thin shell gives up to ~3, all mass at the far corners 12; a rod ~0.
    "inertia-size": ((0.02, 30.0), (1e-3, 1e3)),
    # How far the centre of mass lies outside the geometry's bounding box, in units of the
    # box's diagonal.
    "com-outside-geometry": ((0.0, 0.25), (0.0, 1.0)),
    # |CoM| from the link's frame (its joint) over the arm's length measured without the link
    # (:func:`_sizes`).
    "com-beyond-reach": ((0.0, 1.0), (0.0, 1.0)),
    # Largest radius of gyration sqrt(I_max / m) about the CoM over the same length: a rod as
    # long as the whole arm gives 0.29, a ring around it 0.5.
    "radius-of-gyration": ((0.0, 0.5), (0.0, 1.0)),
    # Mass of a body moved by an actuated joint, kg.
    "massless-moving-link": ((1e-3, math.inf), (0.0, math.inf)),
    # Ratio of the masses of neighbouring bodies along the chain.
    "mass-ratio": ((0.0, 100.0), (0.0, 1e4)),
    # Total mass over the datasheet's (--mass).
    "total-mass": ((0.8, 1.25), (0.5, 2.0)),
}
# Below this mass (kg) a link's density and moments are not checked: such links are frames
# given a token mass for a simulator (baxter's camera and visual links weigh 1e-4 kg).
NEGLIGIBLE_MASS = 1e-3
# Geometry whose bounding box has a shorter diagonal (m) is a marker, not the link's shape
# (tiago's fingers and tool links carry 1 mm spheres): density, size and CoM are not checked.
TOKEN_GEOMETRY = 0.03
# Values a modeller types when the inertia is unknown.
PLACEHOLDER_MOMENTS = (1.0, 0.1, 0.01, 1e-3, 1e-4, 1e-5, 1e-6)


@dataclass(frozen=True)
class Finding:
    """One finding of :func:`lint`.

    Attributes:
        id: e.g. ``"density"``; level: ``"error"``, ``"warning"`` or ``"info"``.
        element: ``"link"``, ``"joint"`` or ``"robot"``; name: its name.
        value: the value checked (``None`` for findings without one); expected: its range.
        message: one line naming the element, the value and the range.
    """

    id: str
    level: str
    element: str
    name: str
    value: float | None
    expected: str
    message: str


@dataclass
class LintReport:
    """The findings of one URDF; ``passed`` when none is an error (with ``strict``: a warning)."""

    source: str
    robot: str
    findings: list
    strict: bool = False
    base: str = ""
    tip: str = ""

    @property
    def errors(self) -> list:
        """Findings that fail the lint (errors; with ``strict``, warnings too)."""
        failing = (ERROR, WARNING) if self.strict else (ERROR,)
        return [f for f in self.findings if f.level in failing]

    @property
    def passed(self) -> bool:
        """No finding fails the lint."""
        return not self.errors

    def counts(self) -> dict:
        """``{"error": n, "warning": n, "info": n}``."""
        return {level: sum(f.level == level for f in self.findings)
                for level in (ERROR, WARNING, INFO)}

    def table(self) -> str:
        """One line per finding, and a verdict with the counts."""
        lines = [f"{f.level}: {f.id}: {f.message}" for f in self.findings]
        counts = ", ".join(f"{n} {level}(s)" for level, n in self.counts().items())
        lines.append(f"{'PASS' if self.passed else 'FAIL'}: {self.source}: {counts}"
                     + (" (strict: warnings fail)" if self.strict else ""))
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The schema ``armdyn.lint/1``."""
        return {"schema": LINT_SCHEMA, "passed": self.passed, "urdf": self.source,
                "robot": self.robot, "strict": self.strict, "counts": self.counts(),
                "findings": [asdict(f) for f in self.findings]}

    def to_junit(self) -> str:
        """JUnit XML: a testcase per finding (failed when it fails the lint), or one passing."""
        failing = {id(f) for f in self.errors}
        cases = [(f"{f.id} {f.element} {f.name}", f.message if id(f) in failing else None,
                  f.message) for f in self.findings] or [("no findings", None, "")]
        return junit(suite_name("lint", self.robot, self.base, self.tip), cases)


def _level(value: float, key: str) -> str | None:
    (warn_low, warn_high), (error_low, error_high) = RANGES[key]
    if not error_low <= value <= error_high:
        return ERROR
    if not warn_low <= value <= warn_high:
        return WARNING
    return None


def _range_text(key: str) -> str:
    (warn_low, warn_high), (error_low, error_high) = RANGES[key]
    return f"{warn_low:g}..{warn_high:g} (error outside {error_low:g}..{error_high:g})"


def lint(path, base: str | None = None, tip: str | None = None, mass: float | None = None,
         ignore=(), strict: bool = False, xacro_args: dict | None = None,
         package_paths: dict | None = None, *, root_joint: str = "fixed",
         allow_nonphysical: bool = False) -> LintReport:
    """Findings about a URDF that armdyn imports but that look physically wrong.

    Args:
        path: the URDF (or ``.xacro``) file.
        base, tip: the chain whose bodies the chain checks look at (default: the only actuated
            path; a tree with several is looked at link by link only).
        mass: the robot's total mass from its datasheet, kg.
        ignore: finding ids to leave out.
        strict: warnings fail the lint too.
        xacro_args: arguments of a ``.xacro`` file.
        package_paths: ``{NAME: folder}`` of ``package://NAME/...`` meshes, looked in before
            anything else (:class:`~armdyn.checks.geometry.MeshResolver` says where else).
        root_joint, allow_nonphysical: as for :func:`armdyn.load_urdf` (a non-physical
            inertia is still a finding; allowed, the chain checks look at its chain too).

    Raises:
        URDFError: the import refuses the file (lint looks at what it accepts).
        InputError: a mass that is not positive, an unknown id in ``ignore``, a package
            folder that is not a folder.
    """
    known = set(RANGES) | {"placeholder-inertia", "geometry-missing", "limit-zero",
                           "limit-missing", "limit-range-zero", "dynamics-not-modelled",
                           "inertia-invalid", "mesh-found", "mesh-unreadable",
                           "mesh-not-closed", "mesh-scale"}
    unknown = sorted(set(ignore) - known)
    if unknown:
        raise InputError(one_line(f"lint: unknown finding id(s) {', '.join(unknown)}; valid "
                                  "ids: " + ", ".join(sorted(known))))
    if mass is not None and not mass > 0:
        raise InputError(f"lint: mass={mass!r}: must be > 0 kg")
    package_paths = dict(package_paths or {})
    for name, folder in package_paths.items():
        if not Path(folder).is_dir():
            raise InputError(one_line(f"lint: package_paths= '{name}': '{folder}' is not a "
                                      "folder; give the folder holding the package's files"))
    try:
        arm = load_urdf(path, base=base, tip=tip, xacro_args=xacro_args, root_joint=root_joint,
                        allow_nonphysical=allow_nonphysical)
    except (ChainSelectionError, URDFInertiaError):
        # The whole tree refused (a tensor no rigid body has): the lint goes link by link.
        if base is not None or tip is not None:
            raise
        arm = None
    data = arm.urdf_bytes if arm is not None else _bytes(path, xacro_args)
    root = parse_xml(data, str(path))
    resolver = MeshResolver(Path(path).resolve().parent, package_paths)
    links = _links(root, resolver)
    moving = _moving_links(root)
    findings = _geometry_notes(links) + _tensor_findings(links, moving)
    findings += _link_findings(links, _sizes(root, links), resolver)
    findings += _placeholder_findings(links) + _joint_findings(root)
    if arm is not None:
        findings += _chain_findings(arm.chain)
    if mass is not None:
        findings += _mass_findings(root.get("name"), sum(link.mass for link in links), mass)
    chosen = [f for f in findings if f.id not in set(ignore)]
    order = {ERROR: 0, WARNING: 1, INFO: 2}
    chosen.sort(key=lambda f: order[f.level])
    return LintReport(str(path), root.get("name"), chosen, strict,
                      arm.chain.base if arm else "", arm.chain.tip if arm else "")


def _bytes(path, xacro_args) -> bytes:
    return read_urdf_bytes(path, xacro_args)


@dataclass
class _Link:
    name: str
    mass: float
    com: np.ndarray
    moments: np.ndarray
    diagonal: tuple
    geometry: object


def _links(root, resolver: MeshResolver) -> list:
    out = []
    for node in root.findall("link"):
        inertial = node.find("inertial")
        mass, com, tensor = 0.0, np.zeros(3), np.zeros((3, 3))
        if inertial is not None and inertial.find("mass") is not None:
            mass = float(inertial.find("mass").get("value"))
            origin = inertial.find("origin")
            if origin is not None:
                com = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
            values = {k: float(inertial.find("inertia").get(k, 0.0))
                      for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")} \
                if inertial.find("inertia") is not None else None
            if values:
                tensor = np.array([[values["ixx"], values["ixy"], values["ixz"]],
                                   [values["ixy"], values["iyy"], values["iyz"]],
                                   [values["ixz"], values["iyz"], values["izz"]]])
        diagonal = (tensor[0, 0], tensor[1, 1], tensor[2, 2]) if not np.any(
            tensor - np.diag(np.diag(tensor))) else None
        out.append(_Link(node.get("name"), mass, com, np.linalg.eigvalsh(tensor), diagonal,
                         link_geometry(node, resolver.urdf_dir, resolver)))
    return out


def _joint_tree(root):
    """``{parent link: [(child link, joint type, offset length m)]}`` and the root links."""
    children = defaultdict(list)
    parents = set()
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None
                                  else "0 0 0").split()]
        children[joint.find("parent").get("link")].append(
            (joint.find("child").get("link"), joint.get("type"), float(np.linalg.norm(xyz))))
        parents.add(joint.find("child").get("link"))
    starts = [node.get("name") for node in root.findall("link") if node.get("name") not in parents]
    return children, starts


def _moving_links(root) -> set:
    """Links moved by an actuated joint (the others are fixed to the root)."""
    children, starts = _joint_tree(root)
    moving, stack = set(), [(name, False) for name in starts]
    while stack:
        name, moves = stack.pop()
        if moves:
            moving.add(name)
        stack.extend((child, moves or kind in ACTUATED_TYPES)
                     for child, kind, _ in children[name])
    return moving


def _sizes(root, links) -> dict:
    """The arm's length for each link's checks, measured without that link, m.

    The longest sum of joint offsets from a root, plus the largest extent of any *other* link
    (its geometry's diagonal; without geometry, its CoM's distance from its frame: a
    pendulum's bob hangs below a joint at the origin), so that a link's own slip (a CoM 10×
    too far) cannot stretch the length it is measured against.
    """
    children, starts = _joint_tree(root)
    longest, stack = 0.0, [(name, 0.0) for name in starts]
    while stack:
        name, length = stack.pop()
        longest = max(longest, length)
        stack.extend((child, length + offset) for child, _, offset in children[name])
    extents = [(link.geometry.diagonal if link.geometry and link.geometry.volume is not None
                else float(np.linalg.norm(link.com)) if link.mass > 0 else 0.0, link.name)
               for link in links]
    extents.sort(reverse=True)
    out = {}
    for link in links:
        others = [extent for extent, name in extents[:2] if name != link.name]
        out[link.name] = longest + (others[0] if others else 0.0)
    return out


def _geometry_notes(links) -> list:
    """What was said while measuring geometry, and one line per folder meshes were found in."""
    out, found = [], defaultdict(int)
    for link in links:
        for note in link.geometry.notes if link.geometry else ():
            if isinstance(note, Note):
                level = {"warning": WARNING, "info": INFO}[note.level]
                out.append(_finding(note.id, level, "link", link.name, None, "", note.text))
            elif note[0] == "found":
                filename, lookup = note[1], note[2]
                prefix = (filename.split("/")[2] if filename.startswith("package://")
                          else None)
                found[(prefix, lookup.how, str(lookup.root))] += 1
    for (package, how, folder), count in sorted(found.items(), key=str):
        what = f"package://{package}/..." if package else "relative or absolute paths"
        out.append(Finding("mesh-found", INFO, "robot", "meshes", float(count), "",
                           f"{count} mesh file(s) of {what} found in {folder} (by {how})"))
    return out


def _tensor_findings(links, moving: set) -> list:
    """Inertias no rigid body has, on every link (moving: error; fixed to the root: warning).

    The same test and tolerance as the import's (:mod:`armdyn.urdf.checks`), which runs only
    on the chain loaded.
    """
    out = []
    for link in links:
        if link.mass <= 0.0 or not np.any(link.moments):
            continue
        peak = float(np.max(np.abs(link.moments)))
        unit = np.sort(link.moments / peak)
        floor = INERTIA_RTOL * float(np.sum(np.abs(unit))) + INERTIA_ATOL / peak
        level = ERROR if link.name in moving else WARNING
        where = "a link moved by a joint" if link.name in moving else "a link fixed to the root"
        m = np.sort(link.moments)
        if unit[0] < -floor:
            problem = (f"principal moment {m[0]:.4g} kg·m² < 0: not positive semi-definite "
                       "(a sign slip in an off-diagonal entry?)")
        elif unit[0] + unit[1] < unit[2] - floor:
            problem = (f"principal moments {m[0]:.4g} + {m[1]:.4g} < {m[2]:.4g} kg·m²: break "
                       "the triangle inequality (an off-diagonal entry or one moment in other "
                       "units?)")
        else:
            continue
        out.append(_finding("inertia-invalid", level, "link", link.name, float(m[0]),
                            "principal moments >= 0, each <= the sum of the others",
                            f"{problem}; no rigid body has this inertia ({where})"))
    return out


def _finding(key, level, element, name, value, expected, message) -> Finding:
    return Finding(key, level, element, name, None if value is None else float(value),
                   expected, f"{element} '{name}': {message}")


def _ranged(key: str, value: float, name: str, message: str, point_mass: bool = False) -> list:
    """A finding ``key`` on link ``name`` when ``value`` is outside its range (else none)."""
    level = _level(value, key)
    if level and point_mass:  # a point mass (talos's force sensors): a modelling choice
        level = WARNING
    if not level:
        return []
    return [_finding(key, level, "link", name, value, _range_text(key),
                     f"{message}, outside {_range_text(key)}")]


def _link_findings(links, sizes: dict, resolver: MeshResolver) -> list:
    out = []
    for link in links:
        if link.mass <= 0.0:
            continue
        out += _com_findings(link, sizes[link.name])
        if link.mass < NEGLIGIBLE_MASS:  # a simulator's placeholder: its shape does not matter
            continue
        out += _gyration_findings(link, sizes[link.name])
        geometry = _measurable(link, out, resolver)
        if geometry is None:
            continue
        density = link.mass / geometry.volume
        slip = ("a mass in g instead of kg, or a missing decimal point?" if density > 1000.0
                else "a mass too small by 1000, or geometry scaled up (mm read as m)?")
        out += _ranged("density", density, link.name,
                       f"density {density:.3g} kg/m³ (mass {link.mass:g} kg over "
                       f"{geometry.volume:.3g} m³ of {geometry.kind} geometry; {slip})")
        box = float(np.sum((geometry.upper - geometry.lower) ** 2)) / 6.0
        ratio = float(np.sum(link.moments)) / (link.mass * box)
        slip = ("inertia in g·mm² or a placeholder value?" if ratio > 1.0 else
                "a point mass, an inertia too small by 1e6, or geometry scaled up?")
        out += _ranged("inertia-size", ratio, link.name,
                       f"principal moments {_moments(link)} kg·m² are {ratio:.3g} times those "
                       f"of a solid box of {link.mass:g} kg filling its geometry ({slip})",
                       point_mass=ratio == 0.0)
    return out


def _measurable(link, out: list, resolver: MeshResolver):
    """The link's geometry when its volume and size can be used, else ``None`` (and a note).

    A mesh that was found but not read has had its own line (``mesh-unreadable``,
    ``mesh-scale``); a mesh not found is said here with where it was looked for.
    """
    geometry = link.geometry
    if geometry is not None and geometry.volume and geometry.diagonal >= TOKEN_GEOMETRY:
        return geometry
    if geometry is None:
        what = "no geometry"
    elif geometry.volume is None:
        lost = {note[1]: note[2] for note in geometry.notes
                if not isinstance(note, Note) and note[0] == "not-found"}
        said = {note[1] for note in geometry.notes if not isinstance(note, Note)}
        unread = [item for item in geometry.missing if item not in said]
        if not lost and not unread:
            return None
        what = "; ".join([_not_found(name, lookup, resolver) for name, lookup in lost.items()]
                         + ([f"geometry that cannot be measured ({', '.join(unread)})"]
                            if unread else []))
    else:
        what = f"only token geometry (bounding box diagonal {geometry.diagonal:.2g} m)"
    out.append(_finding("geometry-missing", INFO, "link", link.name, None, "",
                        f"has {what}: its density and the size of its inertia are not checked"))
    return None


def _not_found(filename: str, lookup, resolver: MeshResolver) -> str:
    """``mesh X not found (looked in ...; pass ...)``."""
    if not filename.startswith("package://"):
        return (f"mesh {filename} not found ({lookup.how}; looked in "
                f"{', '.join(lookup.searched)})")
    name = filename[len("package://"):].partition("/")[0]
    env = [f"{variable} ({'unset' if not os.environ.get(variable) else 'no ' + name})"
           for variable in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH")]
    given = "package_paths" if name in resolver.package_paths else ""
    return (f"mesh {filename} not found ({lookup.how}; looked in {given + ', ' if given else ''}"
            f"{', '.join(env)}, then for a package.xml naming {name}, a folder named {name} "
            f"or the path's tail in {', '.join(lookup.searched)} and their subfolders; pass "
            f"package_paths={{'{name}': FOLDER}})")


def _gyration_findings(link, size: float) -> list:
    """The largest radius of gyration about the CoM, sqrt(I_max / m), against the arm's size."""
    if size <= 0.0 or not np.all(np.isfinite(link.moments)):
        return []
    radius = math.sqrt(max(float(np.max(link.moments)), 0.0) / link.mass)
    ratio = radius / size
    if ratio <= RANGES["radius-of-gyration"][0][1]:
        return []
    slip = ("an inertia in g·mm² (1e9 times kg·m²) or kg·mm² (1e6)?" if ratio > 30.0 else
            "a placeholder inertia, an inertia in g·cm² or kg·cm² (1e7, 1e4), or a mass with "
            "a misplaced decimal point?")
    return _ranged("radius-of-gyration", ratio, link.name,
                   f"radius of gyration {radius:.3g} m (sqrt of its largest principal moment "
                   f"{float(np.max(link.moments)):.3g} kg·m² over {link.mass:g} kg) is {ratio:.3g} "
                   f"times the arm's length without this link ({size:.3g} m; {slip})")


def _moments(link) -> str:
    return "(" + ", ".join(f"{m:.3g}" for m in link.moments) + ")"


def _com_findings(link, reach: float) -> list:
    distance = float(np.linalg.norm(link.com))
    if reach > 0.0 and distance > reach:
        slip = ("a CoM in mm instead of m?" if distance > 100.0 * reach else
                "a misplaced decimal point (a CoM 10 times too far)?" if distance < 30 * reach
                else "a CoM in cm instead of m?")
        return [_finding("com-beyond-reach", ERROR, "link", link.name, distance,
                         f"<= {reach:.3g} m", f"centre of mass {distance:.3g} m from the "
                         f"link's frame, farther than the arm is long without this link "
                         f"({reach:.3g} m; {slip})")]
    geometry = link.geometry
    if geometry is None or geometry.diagonal < TOKEN_GEOMETRY:
        return []
    outside = float(np.linalg.norm(np.maximum(0.0, np.maximum(geometry.lower - link.com,
                                                              link.com - geometry.upper))))
    ratio = outside / geometry.diagonal
    return _ranged("com-outside-geometry", ratio, link.name,
                   f"centre of mass {link.com.tolist()} lies {outside:.3g} m outside the "
                   f"bounding box of its {geometry.kind} geometry ({ratio:.2g} of its diagonal)")


def _placeholder_findings(links) -> list:
    """Identical diagonal tensors reused across links of different sizes, or shared round values."""
    groups = defaultdict(list)
    for link in links:
        if link.mass > 0.0 and link.diagonal is not None and any(link.diagonal):
            groups[tuple(float(f"{v:.12g}") for v in link.diagonal)].append(link)
    out = []
    for diagonal, members in groups.items():
        masses = [link.mass for link in members]
        reused = len(members) > 1 and max(masses) > 2 * min(masses)
        # one link with a round isotropic value is a stated choice (a pendulum's bob)
        rounded = (len(members) > 1 and len(set(diagonal)) == 1
                   and diagonal[0] in PLACEHOLDER_MOMENTS)
        if not (reused or rounded):
            continue
        names = ", ".join(link.name for link in members)
        why = (f"the same diagonal inertia {list(diagonal)} on links of masses "
               f"{', '.join(f'{m:g}' for m in masses)} kg ({names})" if reused else
               f"ixx = iyy = izz = {diagonal[0]:g}, a value typed when the inertia is unknown")
        for link in members:
            out.append(_finding("placeholder-inertia", WARNING, "link", link.name, diagonal[0],
                                "moments computed from the link's shape",
                                f"placeholder inertia? {why}"))
    return out


def _joint_findings(root) -> list:
    out = []
    for joint in root.findall("joint"):
        name, kind = joint.get("name"), joint.get("type")
        if kind not in ACTUATED_TYPES:
            continue
        limit = joint.find("limit")
        if limit is None:
            out.append(_finding("limit-missing", WARNING, "joint", name, None, "> 0",
                                f"{kind} joint without <limit>: no effort or velocity limit"))
        else:
            for key in ("effort", "velocity"):
                if float(limit.get(key, "0")) == 0.0:
                    out.append(_finding("limit-zero", WARNING, "joint", name, 0.0, "> 0",
                                        f"<limit {key}=\"0\">: an actuated joint that cannot "
                                        f"exert force or move ({key} limit 0)"))
            lower, upper = limit.get("lower"), limit.get("upper")
            if kind != "continuous" and lower is not None and upper is not None \
                    and float(lower) == float(upper):
                out.append(_finding("limit-range-zero", WARNING, "joint", name, 0.0,
                                    "lower < upper", f"lower = upper = {lower}: the joint "
                                    "cannot move"))
        out += _dynamics_findings(joint, name)
    return out


def _dynamics_findings(joint, name: str) -> list:
    dynamics = joint.find("dynamics")
    if dynamics is None:
        return []
    values = {key: float(dynamics.get(key, "0")) for key in ("damping", "friction")}
    present = {k: v for k, v in values.items() if v != 0.0}
    if not present:
        return []
    text = ", ".join(f"{k} {v:g}" for k, v in present.items())
    return [_finding("dynamics-not-modelled", WARNING, "joint", name, max(present.values()),
                     "0 (not modelled)", f"<dynamics> gives {text}, which armdyn's τ (and "
                     "Pinocchio's rnea) leave out; add it to τ yourself")]


def _chain_findings(chain) -> list:
    out = []
    for joint, body in zip(chain.joints, chain.bodies):
        level = _level(body.inertia.mass, "massless-moving-link")
        if level:
            out.append(_finding("massless-moving-link", level, "link", body.links[0],
                                body.inertia.mass, "> 1e-3 kg",
                                f"moved by actuated joint '{joint.name}' but weighs "
                                f"{body.inertia.mass:g} kg (with the links fixed to it): a "
                                "motor that moves nothing? (MuJoCo refuses massless moving "
                                "bodies)"))
    heavy = [(body.links[0], body.inertia.mass) for body in chain.bodies if body.inertia.mass > 0]
    for (first, m1), (second, m2) in zip(heavy, heavy[1:]):
        ratio = max(m1, m2) / min(m1, m2)
        level = _level(ratio, "mass-ratio")
        if level:
            name = first if m1 > m2 else second
            out.append(_finding("mass-ratio", level, "link", name, ratio,
                                _range_text("mass-ratio"),
                                f"{max(m1, m2):g} kg next to {min(m1, m2):g} kg along the "
                                f"chain ({first} -> {second}): ratio {ratio:.3g}, outside "
                                f"{_range_text('mass-ratio')}"))
    return out


def _mass_findings(robot: str, total: float, datasheet: float) -> list:
    ratio = total / datasheet
    level = _level(ratio, "total-mass")
    if not level:
        return []
    return [_finding("total-mass", level, "robot", robot, ratio, _range_text("total-mass"),
                     f"the links weigh {total:.4g} kg in all, the datasheet {datasheet:g} kg "
                     f"(ratio {ratio:.3g}, expected {_range_text('total-mass')})")]

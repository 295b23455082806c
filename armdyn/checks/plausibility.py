"""``lint``: findings about a URDF that imports fine but is physically implausible.

Every link and actuated joint of the file is looked at (the chain's bodies for the checks
along the chain); each finding has an id (to silence it), a level, the link or joint, the
value and the range it was expected in. The ranges (:data:`RANGES`) were set on the
fixed-base arms of example-robot-data: none of those trips an error. The rules and ranges are
:mod:`armdyn.checks.lint_findings`; this module reads the file and runs them.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from armdyn.chain import ACTUATED_TYPES
from armdyn.checks.geometry import MeshResolver, link_geometry
from armdyn.checks.junit import junit, suite_name
from armdyn.checks.lint_findings import (
    ERROR,
    INFO,
    RANGES,
    WARNING,
    Finding,
    chain_findings,
    geometry_notes,
    joint_findings,
    link_findings,
    mass_findings,
    placeholder_findings,
    tensor_findings,
)
from armdyn.errors import ChainSelectionError, InputError, URDFInertiaError, one_line
from armdyn.loading import load_urdf
from armdyn.urdf import parse_xml, read_urdf_bytes

__all__ = ["ERROR", "Finding", "INFO", "LINT_SCHEMA", "LintReport", "RANGES", "WARNING", "lint"]

LINT_SCHEMA = "armdyn.lint/1"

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
    findings = geometry_notes(links) + tensor_findings(links, moving)
    findings += link_findings(links, _sizes(root, links), resolver)
    findings += placeholder_findings(links) + joint_findings(root)
    if arm is not None:
        findings += chain_findings(arm.chain)
    if mass is not None:
        findings += mass_findings(root.get("name"), sum(link.mass for link in links), mass)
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
    diagonal: tuple | None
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



"""The rules of ``lint``: the ranges of plausible values, and one finding per value outside.

Each rule looks at the links read from the URDF (:func:`armdyn.checks.plausibility.lint`
reads them), its joints or the chain's bodies, and returns :class:`Finding` objects: an id
(to silence it), a level, the link or joint, the value and the range it was expected in.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from armdyn.chain import ACTUATED_TYPES
from armdyn.checks.geometry import MeshResolver, Note
from armdyn.urdf.checks import INERTIA_ATOL, INERTIA_RTOL

__all__ = ["ERROR", "INFO", "RANGES", "WARNING", "Finding", "chain_findings", "geometry_notes",
           "joint_findings", "link_findings", "mass_findings", "placeholder_findings",
           "tensor_findings"]

ERROR, WARNING, INFO = "error", "warning", "info"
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


def geometry_notes(links) -> list:
    """What was said while measuring geometry, and one line per folder meshes were found in."""
    out: list[Finding] = []
    found: defaultdict[tuple, int] = defaultdict(int)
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


def tensor_findings(links, moving: set) -> list:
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


def link_findings(links, sizes: dict, resolver: MeshResolver) -> list:
    """Per link: mass, centre of mass and moments against the ranges and the arm's size."""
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


def placeholder_findings(links) -> list:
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


def joint_findings(root) -> list:
    """Per actuated joint: missing or zero limits, and <dynamics> the model leaves out."""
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


def chain_findings(chain) -> list:
    """Along the chain: massless moving bodies, and neighbouring bodies' mass ratios."""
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


def mass_findings(robot: str, total: float, datasheet: float) -> list:
    """The links' total mass against the datasheet's, kg."""
    ratio = total / datasheet
    level = _level(ratio, "total-mass")
    if not level:
        return []
    return [_finding("total-mass", level, "robot", robot, ratio, _range_text("total-mass"),
                     f"the links weigh {total:.4g} kg in all, the datasheet {datasheet:g} kg "
                     f"(ratio {ratio:.3g}, expected {_range_text('total-mass')})")]

"""``armdyn inspect URDF|--robot NAME``: print the chain armdyn reads from a URDF.

Joints in coordinate order (type, axis, limits), the moving bodies (mass, centre of mass, the
links merged into each) and the joints locked off the chain; nothing is derived or compiled.
A kinematic tree has a parent column (the joint each joint's body hangs from) and its joint
names indented by depth.
"""

from __future__ import annotations

from armdyn.cli._options import add_chain_options, add_input_options, load_arm
from armdyn.cli.exit_codes import ExitCode

HELP = "print the chain (or kinematic tree) of a URDF"


def add_arguments(parser) -> None:
    """Options of ``armdyn inspect URDF|--robot NAME``."""
    add_input_options(parser)
    add_chain_options(parser)


def _number(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def run(args) -> int:
    """Print joints (coordinate order) and bodies."""
    arm = load_arm(args, "inspect")
    chain = arm.chain
    tree = not chain.is_serial
    parent_head = f" {'parent':<24}" if tree else ""
    count = (f"{chain.dof} joints" if not chain.mimic else
             f"{chain.dof} coordinates ({len(chain.joints)} joints)")
    out = [f"robot '{chain.robot_name}' from {chain.source}: {count}, "
           f"{chain.span}, moving mass {chain.total_mass:.6g} kg",
           "joints (coordinate order):",
           f"  {'#':>2}  {'name':<24}{parent_head} {'type':<10} {'axis':<24} {'lower':>9} "
           f"{'upper':>9} {'effort':>8} {'velocity':>8}"]
    for i, joint in enumerate(chain.joints):
        axis = "(" + ", ".join(f"{v:.4g}" for v in joint.axis) + ")"
        name, parent = joint.name, ""
        if tree:
            above = chain.parent(i)
            name = "  " * (len(chain.supports(i)) - 1) + name
            parent = f" {chain.joints[above].name if above >= 0 else '(base)':<24}"
        out.append(f"  {i + 1:>2}  {name:<24}{parent} {joint.type:<10} {axis:<24} "
                   f"{_number(joint.lower):>9} {_number(joint.upper):>9} "
                   f"{_number(joint.effort):>8} {_number(joint.velocity):>8}")
    if not chain.joints:  # a floating base with no joint below it (a drone)
        out.append(f"  (none: one rigid body on a {chain.root_joint} root joint)")
    out.append("bodies (mass in kg, centre of mass in m in the joint frame):")
    if chain.floating and chain.base_inertia is not None:  # row 0: the floating base
        com = "(" + ", ".join(f"{v:.4g}" for v in chain.base_inertia.com) + ")"
        out.append(f"  {0:>2}  {chain.base:<24} mass {chain.base_inertia.mass:<10.6g} "
                   f"CoM {com}  (the floating base, in its own frame)")
    for i, body in enumerate(chain.bodies):
        com = "(" + ", ".join(f"{v:.4g}" for v in body.inertia.com) + ")"
        merged = f"  + {', '.join(body.links[1:])}" if len(body.links) > 1 else ""
        out.append(f"  {i + 1:>2}  {body.links[0]:<24} mass {body.inertia.mass:<10.6g} "
                   f"CoM {com}{merged}")
    if chain.locked_joints:
        out.append("locked at 0 (not on the chain): " + ", ".join(chain.locked_joints))
    mimics = [joint for joint in chain.joints if joint.mimic is not None]
    if mimics:  # (--mimic) listed among the joints, but with no coordinate of their own
        out.append(f"mimic joints ({len(mimics)}, no coordinate: q = multiplier · q_leader "
                   "+ offset): " + ", ".join(
                       f"{j.name} = {j.mimic.multiplier:.6g} · {j.mimic.joint} "
                       f"{'+' if j.mimic.offset >= 0 else '-'} {abs(j.mimic.offset):.6g}"
                       for j in mimics))
    note = arm.left_out_note(how="--joint-terms viscous,coulomb")
    if note:
        out.append(note)
    print("\n".join(out))
    return ExitCode.OK

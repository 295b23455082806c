"""Random kinematic trees as URDF text, for the tests against Pinocchio.

A tree of ``joints`` moving joints (revolute, continuous, prismatic, each with a random unit
axis and a rotated origin), each hanging from a random earlier body so that no body has more
than ``branching`` children, with fixed joints (and their massive links) between some of them
and rotated inertial frames with full tensors. Joint names are drawn so that the depth-first
order by name (Pinocchio's) is not the order of creation.
"""

from __future__ import annotations

import numpy as np

MOVING_TYPES = ("revolute", "continuous", "prismatic")


def _numbers(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _inertial(rng) -> str:
    """A physically consistent inertia (principal moments obeying the triangle inequality),
    given in a rotated inertial frame."""
    mass = float(rng.uniform(0.2, 3.0))
    spread = rng.uniform(0.005, 0.05, 3)  # second moments of the mass along principal axes
    moments = spread.sum() - spread  # I = tr(Σ) 1 − Σ: a rigid body's, always
    axes = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    tensor = (axes @ np.diag(moments) @ axes.T).tolist()
    return (f'<inertial><origin xyz="{_numbers(rng.uniform(-0.1, 0.1, 3))}" '
            f'rpy="{_numbers(rng.uniform(-np.pi, np.pi, 3))}"/><mass value="{mass!r}"/>'
            f'<inertia ixx="{tensor[0][0]!r}" ixy="{tensor[0][1]!r}" ixz="{tensor[0][2]!r}" '
            f'iyy="{tensor[1][1]!r}" iyz="{tensor[1][2]!r}" izz="{tensor[2][2]!r}"/></inertial>')


def _origin(rng) -> str:
    return (f'<origin xyz="{_numbers(rng.uniform(-0.3, 0.3, 3))}" '
            f'rpy="{_numbers(rng.uniform(-np.pi, np.pi, 3))}"/>')


def random_tree(joints: int, branching: int, seed: int, mimics: int = 0,
                kinds=MOVING_TYPES) -> str:
    """The URDF of a random tree of ``joints`` moving joints, at most ``branching`` children
    per body (1: a serial chain); ``mimics`` of them mimic an earlier joint (in Pinocchio's
    order, which Pinocchio needs) with a random multiplier and offset; ``kinds``: the joint
    types drawn from."""
    rng = np.random.default_rng(seed)
    parts = ['<robot name="random_tree">', '<link name="base"/>']
    bodies, children = ["base"], {"base": 0}
    names = rng.permutation(joints)  # creation order is not the order by name
    for k in range(joints):
        open_bodies = [b for b in bodies if children[b] < branching]
        parent = open_bodies[rng.integers(len(open_bodies))]
        children[parent] += 1
        if rng.uniform() < 0.3:  # a fixed joint and a massive link between
            fixed = f"fixed_{names[k]:02d}"
            parts += [f'<joint name="{fixed}" type="fixed"><parent link="{parent}"/>'
                      f'<child link="{fixed}_link"/>{_origin(rng)}</joint>',
                      f'<link name="{fixed}_link">{_inertial(rng)}</link>']
            parent = f"{fixed}_link"
        kind = MOVING_TYPES[rng.integers(3)]
        kind = kind if kind in kinds else kinds[int(rng.integers(len(kinds)))]
        name = f"j{names[k]:02d}"
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        limit = ('' if kind == "continuous" else
                 '<limit lower="-2.5" upper="2.5" effort="50" velocity="3"/>')
        parts += [f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
                  f'<child link="{name}_link"/>{_origin(rng)}'
                  f'<axis xyz="{_numbers(axis)}"/>{limit}</joint>',
                  f'<link name="{name}_link">{_inertial(rng)}</link>']
        bodies.append(f"{name}_link")
        children[f"{name}_link"] = 0
    parts.append("</robot>")
    text = "\n".join(parts)
    return _with_mimics(text, mimics, seed) if mimics else text


def _with_mimics(text: str, mimics: int, seed: int) -> str:
    """``text`` with (up to) ``mimics`` joints given a ``<mimic>`` of an earlier independent
    joint of the same kind of configuration (Pinocchio refuses a continuous joint mimicking
    another kind, and a leader after its mimic in its order)."""
    import pinocchio as pin  # the order Pinocchio builds the joints in

    rng = np.random.default_rng(seed + 1000)
    order = list(pin.buildModelFromXML(text).names)[1:]
    continuous = {name: f'<joint name="{name}" type="continuous">' in text for name in order}
    followers: dict[str, str] = {}
    for k in rng.permutation(np.arange(1, len(order))):
        name = order[k]
        if len(followers) == mimics or name in followers.values():
            continue
        leaders = [other for other in order[:k] if other not in followers
                   and continuous[other] == continuous[name]]
        if leaders:
            followers[name] = leaders[int(rng.integers(len(leaders)))]
    for name, leader in followers.items():
        multiplier, offset = rng.uniform(-2, 2), rng.uniform(-0.5, 0.5)
        mimic = f'<mimic joint="{leader}" multiplier="{multiplier!r}" offset="{offset!r}"/>'
        start = text.index(f'<joint name="{name}" ')
        end = text.index("</joint>", start)
        text = text[:end] + mimic + text[end:]
    return text


def random_states(arm, seed: int, count: int = 4):
    """(q, dq, ddq), each (count, dof), uniform in [-2, 2]."""
    rng = np.random.default_rng(seed)
    shape = (count, arm.dof)
    return rng.uniform(-2, 2, shape), rng.uniform(-2, 2, shape), rng.uniform(-2, 2, shape)


def assert_close(actual, expected, what, rtol=1e-12):
    """Equal within ``rtol`` of the larger of 1 and the expected value's size."""
    scale = max(float(np.abs(expected).max()), 1.0)
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rtol * scale, err_msg=what)

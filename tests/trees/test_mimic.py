"""Mimic joints (``mimic=True``) against Pinocchio 4.1's ``buildModelFromUrdf(..., mimic=True)``.

A mimic joint has no coordinate: q_joints = G q + b. M, g, τ, ddq and the frames are compared
with Pinocchio's mimic model (M by rnea's columns, since its crba of a mimic model is not always
right; nonLinearEffects, rnea, frame Jacobians; its aba refuses mimic joints, so ddq is
solve(M, τ − nle)); C with Gᵀ C G of its independent
model (its mimic computeCoriolisMatrix is not Christoffel's: see the test that says so), and
C·dq with the mimic model's own nle − g. Random trees of every joint type with random
multipliers and offsets, and robots of example-robot-data (Panda, Baxter, TIAGo Pro).
"""

from __future__ import annotations

import json
from functools import lru_cache

import numpy as np
import pinocchio as pin
import pytest
from random_trees import assert_close, random_states, random_tree

import armdyn
from armdyn.chain_json import chain_from_dict, chain_to_dict
from armdyn.checks.reference import PinocchioReference, frame_id, root_frame_reference
from armdyn.errors import InputError, URDFStructureError, URDFValueError
from armdyn.urdf import robot_urdf

# Relative to the largest entry of the reference (at least 1), as tests/trees: a few hundred
# roundings of double precision (measured at most 4e-14 here, ddq included).
RTOL = 1e-12
STATES = 4
# (joints, branching, seed, mimics): serial, binary and wide trees, one to four mimics.
TREES = [(3, 1, 0, 1), (6, 2, 2, 2), (8, 3, 3, 3), (10, 4, 4, 4), (7, 2, 8, 2)]


@lru_cache(maxsize=None)
def _tree(joints: int, branching: int, seed: int, mimics: int):
    text = random_tree(joints, branching, seed, mimics)
    arm = armdyn.load_urdf_string(text, source=f"<mimic tree {joints}/{branching}/{seed}>",
                                  mimic=True)
    return text, arm, arm.dynamics(backend="numpy"), PinocchioReference(arm)


def _states(arm, seed):
    return random_states(arm, seed, STATES)


def _close(actual, expected, what, rtol=RTOL):
    assert_close(actual, expected, what, rtol)


@pytest.mark.parametrize("joints, branching, seed, mimics", TREES)
def test_random_mimic_tree_matches_pinocchio(joints, branching, seed, mimics):
    """M, C, C·dq, g, τ, ddq of a tree with mimic joints equal Pinocchio's mimic model's."""
    text, arm, dyn, ref = _tree(joints, branching, seed, mimics)
    model = pin.buildModelFromXML(text, mimic=True)
    assert arm.chain.mimic and arm.dof == model.nv < len(arm.chain.joints)
    independent = [name for name in list(model.names)[1:]
                   if "Mimic" not in model.joints[model.getJointId(name)].shortname()]
    assert arm.joint_names == independent
    for k, (q, dq, ddq) in enumerate(zip(*_states(arm, seed))):
        what = f"{arm.source} state {k}"
        expected = ref.evaluate(q, dq, ddq)
        C = dyn.C(q, dq)
        _close(dyn.M(q), expected["M"], f"M {what}")
        _close(C, expected["C"], f"C {what}")
        _close(C @ dq, expected["C·dq"], f"C·dq {what}")  # the mimic model's nle − g
        _close(dyn.g(q), expected["g"], f"g {what}")
        _close(dyn.tau(q, dq, ddq), expected["tau"], f"tau {what}")
        _close(dyn.ddq(q, dq, expected["tau"]), ddq, f"ddq {what}")
    # a batch gives the same as one state at a time
    q, dq, ddq = _states(arm, seed)
    _close(dyn.tau(q, dq, ddq), np.array([dyn.tau(*s) for s in zip(q, dq, ddq)]), "batch")


def test_mimic_follows_its_leader():
    """With mimic=True the mimic joint moves as multiplier · q_leader + offset: the model
    equals the independent model at G q + b reduced by G (crba's columns, by hand)."""
    text, arm, dyn, _ = _tree(6, 2, 2, 2)
    plain = armdyn.load_urdf_string(text).dynamics(backend="numpy")
    G, b = arm.chain.mimic_map()
    assert G.shape == (6, 4) and np.count_nonzero(b) == 2
    q, dq, ddq = (x[0] for x in _states(arm, 5))
    _close(dyn.M(q), G.T @ plain.M(G @ q + b) @ G, "M")
    _close(dyn.tau(q, dq, ddq), G.T @ plain.tau(G @ q + b, G @ dq, G @ ddq), "tau")


def test_pinocchio_mimic_coriolis_is_not_christoffel():
    """Why C is checked against the independent model: Pinocchio 4.1's computeCoriolisMatrix
    of a mimic model misses C v = nle − g (armdyn's C meets it), measured on Panda."""
    arm = armdyn.load_urdf(robot_urdf("panda"), mimic=True)
    ref = PinocchioReference(arm)
    q, dq = np.full(8, 0.3), np.linspace(-1, 1, 8)
    theirs = pin.computeCoriolisMatrix(ref.model, ref.data, ref.to_q(q), ref.to_v(dq))
    bias = ref.evaluate(q, dq, np.zeros(8))["C·dq"]
    assert np.abs(theirs @ dq - bias).max() > 1e-4
    _close(arm.dynamics(backend="numpy").C(q, dq) @ dq, bias, "C dq = nle - g")


@pytest.mark.parametrize("name, dof, joints", [("panda", 8, 9), ("baxter", 17, 19),
                                               ("tiago_pro", 23, 33)])
def test_real_robots_with_mimic_validate(name, dof, joints):
    """Grippers with mimic fingers, whole, against Pinocchio's mimic model (validate)."""
    arm = armdyn.load_urdf(robot_urdf(name), mimic=True)
    assert (arm.dof, len(arm.chain.joints), arm.nv) == (dof, joints, dof)
    report = armdyn.validate(arm, samples=3, seed=0, backend="numpy")
    assert report.passed, report.table()
    rows = {row.name: row for row in report.quantities}
    assert "∂τ/∂q" not in rows  # no mimic derivatives in Pinocchio 4.1: not offered
    for quantity in ("M", "C", "g", "tau"):
        assert rows[quantity].max_rel_error <= RTOL, report.table()


def test_default_keeps_mimic_joints_independent():
    """mimic=False (the default) models every joint, as Pinocchio's default."""
    arm = armdyn.load_urdf(robot_urdf("panda"))
    assert arm.dof == 9 and not arm.chain.mimic
    assert "panda_finger_joint2" in arm.joint_names


def test_frames_of_a_mimic_tree_match_pinocchio():
    """Every link's placement and Jacobian: a leader's column holds its mimics' axes too."""
    text, arm, dyn, _ = _tree(6, 2, 2, 2)
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    for k, (q, dq, _) in enumerate(zip(*_states(arm, 3))):
        pin.forwardKinematics(model, data, ref.to_q(q))
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, ref.to_q(q))
        for frame in arm.frames:
            i = frame_id(model, frame)
            _close(dyn.placement(q, frame), data.oMf[i].homogeneous, f"{frame} {k}")
            expected = np.asarray(pin.getFrameJacobian(model, data, i, pin.LOCAL_WORLD_ALIGNED))
            _close(dyn.jacobian(q, frame), expected[:, ref.v_index], f"J {frame} {k}")
            _close(dyn.velocity(q, dq, frame), expected[:, ref.v_index] @ dq, f"v {frame}")
    report = armdyn.validate(arm, samples=2, seed=0, backend="numpy", frames=arm.frames[-2:])
    assert report.passed, report.table()


def test_floating_base_with_mimic_joints_matches_pinocchio():
    """A free flyer and mimic joints together: Pinocchio's free-flyer mimic model."""
    text = random_tree(5, 2, 9, 2)
    arm = armdyn.load_urdf_string(text, root_joint="free-flyer", mimic=True)
    assert arm.nv == arm.dof + 6 and arm.chain.mimic
    report = armdyn.validate(arm, samples=3, seed=0, backend="numpy")
    assert report.passed, report.table()


def test_chain_json_keeps_mimic_and_reads_old_chains():
    """The JSON form round-trips Joint.mimic; a chain without it (older) loads independent."""
    _, arm, _, _ = _tree(6, 2, 2, 2)
    data = json.loads(json.dumps(chain_to_dict(arm.chain)))
    again = chain_from_dict(data)
    assert [j.mimic for j in again.joints] == [j.mimic for j in arm.chain.joints]
    for joint in data["joints"]:
        joint.pop("mimic", None)
    assert not chain_from_dict(data).mimic
    plain = armdyn.load_urdf_string(random_tree(6, 2, 2, 2))
    assert all("mimic" not in joint for joint in chain_to_dict(plain.chain)["joints"])


def test_stages_without_mimic_refuse_in_one_line():
    """Parametric models, joint terms, regressors and derivatives refuse mimic=True."""
    _, arm, dyn, _ = _tree(6, 2, 2, 2)
    with pytest.raises(InputError, match="mimic=False"):
        arm.dynamics(parameters=["*.mass"])
    with pytest.raises(InputError, match="mimic=False"):
        arm.base_parameters()
    with pytest.raises(AttributeError, match="tau_derivatives: not offered with mimic"):
        dyn.tau_derivatives
    with pytest.raises(InputError, match="wrenches=: external wrenches are not modelled"):
        dyn.tau(np.zeros(4), np.zeros(4), np.zeros(4), wrenches={arm.frames[-1]: np.ones(6)})
    with pytest.raises(InputError, match=r"q has shape \(6,\); expected \(4,\).*the 2 mimic"):
        dyn.M(np.zeros(6))


_LEADER = '''<robot name="r"><link name="base"/>
<joint name="a" type="{kind}"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<link name="l1"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0"
iyz="0"/></inertial></link>
<joint name="b" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/>{mimic_b}</joint>
<link name="l2"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0"
iyz="0"/></inertial></link>
<joint name="c" type="revolute"><parent link="l2"/><child link="l3"/><axis xyz="1 0 0"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/>{mimic_c}</joint>
<link name="l3"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0"
iyz="0"/></inertial></link></robot>'''


@pytest.mark.parametrize("kind, mimic_b, mimic_c, options, error, match", [
    ("revolute", '<mimic joint="nowhere"/>', "", {}, URDFStructureError,
     r"joint 'b': <mimic joint=\"nowhere\">: the leader is not a joint of the URDF"),
    ("fixed", '<mimic joint="a"/>', "", {}, URDFStructureError,
     r"joint 'b': <mimic joint=\"a\">: the leader is a fixed joint, not modelled"),
    ("revolute", '<mimic joint="a"/>', "", {"tips": ["l2"], "base": "l1"}, URDFStructureError,
     r"joint 'b': <mimic joint=\"a\">: the leader is locked"),
    ("revolute", '<mimic joint="a"/>', '<mimic joint="b"/>', {}, URDFStructureError,
     r"joint 'c': <mimic joint=\"b\">: the leader mimics 'a' itself"),
    ("continuous", '<mimic joint="a"/>', "", {}, URDFStructureError,
     r"joint 'b': <mimic joint=\"a\">: a revolute joint mimics a continuous one"),
    ("revolute", '<mimic joint="a" multiplier="inf"/>', "", {}, URDFValueError,
     r"joint 'b'.*multiplier"),
    ("revolute", '<mimic joint="a" offset="nan"/>', "", {}, URDFValueError,
     r"joint 'b'.*offset"),
])
def test_bad_mimic_is_one_line(kind, mimic_b, mimic_c, options, error, match):
    """A leader not modelled, a mimic of a mimic, a kind Pinocchio refuses, a number not
    finite: one line naming the joint and the <mimic> attribute."""
    text = _LEADER.format(kind=kind, mimic_b=mimic_b, mimic_c=mimic_c)
    if kind == "continuous":
        text = text.replace('type="continuous"><parent link="base"/><child link="l1"/><axis '
                            'xyz="0 0 1"/>\n<limit lower="-1" upper="1"',
                            'type="continuous"><parent link="base"/><child link="l1"/><axis '
                            'xyz="0 0 1"/>\n<limit')
    with pytest.raises(error, match=match) as caught:
        armdyn.load_urdf_string(text, mimic=True, **options)
    assert "\n" not in str(caught.value)
    armdyn.load_urdf_string(text.replace("inf", "1").replace("nan", "0"), **options)


def test_cli_mimic(capsys):
    """--mimic: validate and inspect model the mimic joints; a command that cannot refuses."""
    from armdyn.cli import main

    assert main(["validate", "--robot", "panda", "--mimic", "--samples", "1",
                 "--backend", "numpy"]) == 0
    assert "PASS" in capsys.readouterr().out
    assert main(["inspect", "--robot", "panda", "--mimic"]) == 0
    out = capsys.readouterr().out
    assert "8 coordinates (9 joints)" in out
    assert "panda_finger_joint2 = 1 · panda_finger_joint1 + 0" in out
    assert main(["lint", "--robot", "panda", "--mimic"]) == 2
    assert "--mimic: this command does not model mimic joints yet" in capsys.readouterr().err

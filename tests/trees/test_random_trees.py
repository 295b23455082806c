"""Kinematic trees against Pinocchio: random generated trees and real robots.

Random trees (:mod:`random_trees`: 2–12 joints, branching 1–4, revolute, continuous and
prismatic joints with random axes, rotated origins and inertial frames, fixed joints between)
agree with Pinocchio's crba, computeCoriolisMatrix, computeGeneralizedGravity, rnea, aba,
computeRNEADerivatives, computeABADerivatives, and with the regressor times Pinocchio's own
inertial parameters, to 1e-12 relative (both sides are exact in double precision). The NumPy
backend keeps the builds cheap; the C backend evaluates the same programs.

Real robots of example-robot-data with no options (the whole tree): Panda with its fingers, a
quadruped (Solo-12), Baxter (two arms, grippers and the head), through ``armdyn.validate``.
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np
import pinocchio as pin
import pytest
from random_trees import assert_close, random_states, random_tree

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.description import body_parameters
from armdyn.errors import InputError
from armdyn.symbolic.equations import derive
from armdyn.urdf import robot_urdf

# Relative to the largest entry of the reference (at least 1): a few hundred roundings of
# double precision (measured at most 5e-14, ddq and the ABA derivatives included).
RTOL = 1e-12
STATES = 4
# (joints, branching, seed): serial, binary, wide and mixed trees.
TREES = [(2, 2, 0), (4, 4, 1), (6, 2, 2), (8, 3, 3), (10, 4, 4), (12, 2, 5), (7, 1, 6)]


@lru_cache(maxsize=None)
def _tree(joints: int, branching: int, seed: int):
    text = random_tree(joints, branching, seed)
    arm = armdyn.load_urdf_string(text, source=f"<random tree {joints}/{branching}/{seed}>")
    return arm, arm.dynamics(backend="numpy"), PinocchioReference(arm)


def _states(arm, seed):
    return random_states(arm, seed, STATES)


def _close(actual, expected, what, rtol=RTOL):
    assert_close(actual, expected, what, rtol)


@pytest.mark.parametrize("joints, branching, seed", TREES)
def test_random_tree_matches_pinocchio(joints, branching, seed):
    """M, C, g, τ, ddq and the derivatives of τ and ddq equal Pinocchio's on the same tree."""
    arm, dyn, ref = _tree(joints, branching, seed)
    assert arm.joint_names == list(pin.buildModelFromXML(random_tree(
        joints, branching, seed)).names)[1:]
    for k, (q, dq, ddq) in enumerate(zip(*_states(arm, seed))):
        what = f"{arm.source} state {k}"
        expected = ref.evaluate(q, dq, ddq)
        tau = expected["tau"]
        _close(dyn.M(q), expected["M"], f"M {what}")
        _close(dyn.C(q, dq), expected["C"], f"C {what}")
        _close(dyn.g(q), expected["g"], f"g {what}")
        _close(dyn.tau(q, dq, ddq), tau, f"tau {what}")
        _close(dyn.ddq(q, dq, tau), ddq, f"ddq {what}")
        derivatives = ref.derivatives(q, dq, ddq, tau)
        for got, want, name in zip(dyn.tau_derivatives(q, dq, ddq),
                                   derivatives["tau_derivatives"], ("dtau/dq", "dtau/ddq", "M")):
            _close(got, want, f"{name} {what}")
        for got, want, name in zip(dyn.ddq_derivatives(q, dq, tau),
                                   derivatives["ddq_derivatives"],
                                   ("dddq/dq", "dddq/ddq", "Minv")):
            _close(got, want, f"{name} {what}")
        _close(dyn.g_derivative(q), derivatives["g_derivative"], f"dg/dq {what}")


@pytest.mark.parametrize("joints, branching, seed", TREES[1:5])
def test_regressor_times_pinocchio_parameters_is_rnea(joints, branching, seed):
    """Y(q, dq, ddq) π = rnea with π Pinocchio's own inertial parameters of each body, mapped
    by joint name; and π of armdyn's bodies is the same vector."""
    arm, dyn, ref = _tree(joints, branching, seed)
    model = ref.model
    pi = np.concatenate([model.inertias[model.getJointId(name)].toDynamicParameters()
                         for name in arm.joint_names])
    own = np.concatenate([body_parameters(body.inertia) for body in arm.chain.bodies])
    _close(own, pi, "inertial parameters")
    for k, (q, dq, ddq) in enumerate(zip(*_states(arm, seed))):
        _close(dyn.regressor(q, dq, ddq) @ pi, ref.tau(q, dq, ddq), f"Y pi state {k}")


def _inputs_of(program, expr) -> set[int]:
    """The joints (0-based) whose inputs (q_i, or cos q_i and sin q_i) ``expr`` depends on."""
    symbols = set()
    for _, definition in program.dependencies([expr]):
        symbols |= {str(s) for s in definition.free_symbols}
    symbols |= {str(s) for s in getattr(expr, "free_symbols", ())}
    return {int(m.group(1)) - 1 for s in symbols if (m := re.fullmatch(r"[cs]?q?(\d+)", s))}


@pytest.mark.parametrize("method", ["fast", "christoffel"])
def test_branches_are_structural_zeros(method):
    """Entries of M and C between joints on different branches are exact zeros, and each
    entry of M and g involves only the joints above or below its own."""
    arm, _, _ = _tree(8, 3, 3)
    chain = arm.chain
    derivation = derive(chain, method=method)
    related = [set(chain.supports(i)) | set(chain.subtree(i)) for i in range(chain.dof)]
    assert any(len(r) < chain.dof for r in related)  # the tree does have branches
    for a in range(chain.dof):
        for b in range(chain.dof):
            if not (chain.supported(a, b) or chain.supported(b, a)):
                assert derivation.M[a][b] == 0 and derivation.C[a][b] == 0, (a, b)
        assert _inputs_of(derivation.program, derivation.g[a]) <= related[a], a
        for b in chain.subtree(a):
            assert _inputs_of(derivation.program, derivation.M[a][b]) <= related[b], (a, b)


@pytest.mark.parametrize("name, dof", [("panda", 9), ("solo12", 12), ("baxter", 19)])
def test_real_tree_validates_with_no_options(name, dof):
    """A gripper arm, a quadruped and a dual arm, whole, validate against Pinocchio."""
    arm = armdyn.load_urdf(robot_urdf(name))
    assert arm.dof == dof and not arm.chain.is_serial
    # Baxter's derivatives are left to the random trees (they double its build).
    report = armdyn.validate(arm, samples=3, seed=0, backend="numpy",
                             derivatives=name != "baxter")
    assert report.passed, report.table()


def test_frames_of_a_tree_match_pinocchio():
    """Every link's placement and Jacobian (Pinocchio's three references) on a tree with three
    joints on the base: the columns of other branches are zero, the root shift is shared."""
    from armdyn.checks.reference import frame_id, root_frame_reference
    from armdyn.compiled import frames

    text = random_tree(6, 3, 11)
    arm = armdyn.load_urdf_string(text)
    assert arm.chain.children(-1) == [0, 2, 5]
    dyn = arm.dynamics(backend="numpy")
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    references = {"local": pin.LOCAL, "world": pin.WORLD,
                  "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}
    for k, (q, _, _) in enumerate(zip(*_states(arm, 11))):
        pin.forwardKinematics(model, data, ref.to_q(q))
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, ref.to_q(q))
        for frame in arm.frames:
            i = frame_id(model, frame)
            _close(frames.placement(dyn, q, frame), data.oMf[i].homogeneous, f"{frame} {k}")
            for name, reference in references.items():
                expected = np.asarray(pin.getFrameJacobian(model, data, i, reference))
                _close(frames.jacobian(dyn, q, frame, name), expected[:, ref.v_index],
                       f"J {name} {frame} {k}")


def test_parametric_model_of_a_tree_validates():
    """A parametric tree (a leg's mass and gravity as symbols) against Pinocchio on the URDF
    with those values written in, reloaded as the same tree."""
    arm = armdyn.load_urdf(robot_urdf("solo12"))
    report = armdyn.validate(arm, samples=2, seed=0, backend="numpy", derivatives=False,
                             parameters=["FL_UPPER_LEG.mass", "gravity.*"])
    assert report.passed, report.table()


def test_cli_tips_choose_the_chains(capsys):
    """--tips a,b on the command line: the union of both arms, shown as a tree."""
    from armdyn.cli import main

    assert main(["inspect", "--robot", "baxter", "--tips", "left_gripper,right_gripper"]) == 0
    out = capsys.readouterr().out
    assert "14 joints, the tree below base (ends: left_gripper, right_gripper)" in out
    assert " right_s0                 (base)" in out
    assert main(["inspect", "--robot", "baxter", "--tips", "left_gripper,,x"]) == 2
    assert "--tips 'left_gripper,,x': an empty link name" in capsys.readouterr().err


def test_messages_name_a_tree_as_a_tree():
    """A parameter that matches nothing names the tree, not ``base -> first end``."""
    arm = armdyn.load_urdf(robot_urdf("baxter"), tips=["left_gripper", "right_gripper"])
    assert arm.chain.span == "the tree below base (ends: left_gripper, right_gripper)"
    with pytest.raises(InputError, match="matches no number") as caught:
        arm.dynamics("numpy", parameters=["nothing.*"])
    assert "the tree below base (ends: left_gripper, right_gripper)" in str(caught.value)
    assert "->" not in str(caught.value)


def test_the_validation_header_names_the_tree():
    """validate's table opens with the tree and its ends, not with ``base -> first end``."""
    arm = armdyn.load_urdf_string(random_tree(4, 3, 5))
    assert not arm.chain.is_serial
    report = armdyn.validate(arm, samples=1, seed=0, backend="numpy", derivatives=False)
    assert f"4 joints, {arm.chain.span})" in report.table().splitlines()[0]
    assert arm.chain.span.startswith(f"the tree below {arm.chain.base} (ends: ")

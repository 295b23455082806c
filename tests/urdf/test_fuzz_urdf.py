"""Property-based fuzz of the URDF import: mutants of real URDFs against Pinocchio.

Hypothesis mutates three real URDFs (this repository's design arm, UR5 and Panda of
example-robot-data): attribute values replaced by numbers or strings (inf, nan, huge, tiny,
negative, garbage, control characters), elements and attributes deleted, names duplicated,
links renamed. For every mutant:

* only :class:`~armdyn.errors.ArmdynError` subclasses escape ``load_urdf_string``,
  and only :class:`~armdyn.errors.ArmdynWarning` warnings;
* every error message is one line;
* every mutant armdyn loads derives and generates its NumPy model without error;
* whenever armdyn and Pinocchio (``buildModelFromXML`` + ``buildReducedModel`` with armdyn's
  locked joints at 0) both load it, the mass matrix M(q) and gravity torques g(q) agree with
  Pinocchio's CRBA and generalised gravity at a few states: both armdyn's NumPy model and
  M, g computed here from the chain alone (link Jacobians: M = Σ m Jvᵀ Jv + Jωᵀ R I Rᵀ Jω,
  g = -Σ m Jvᵀ gravity), so a difference points at the import or at the derivation.

Derandomised: the same mutants on every run.
"""

from __future__ import annotations

import warnings
from datetime import timedelta

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree
from test_urdf import joint_poses, pinocchio_configuration, pinocchio_model

from armdyn.errors import ArmdynError, ArmdynWarning
from armdyn.loading import load_urdf_string
from conftest import urdf_path

# (robot, tip): the seeds of every mutant.
SEEDS = (("design_arm", None), ("ur5", None), ("panda", "panda_hand"))
# Attribute values that break parsers: non-finite, beyond double range, subnormal, negative,
# not numbers, wrong counts, control characters.
NASTY = ("inf", "-inf", "nan", "1e999", "2e308", "1e308", "-1e308", "1e-320", "3e-162", "0",
         "-0", "-1", "-0.5", "1e-9", "abc", "", " ", "1 2", "0 0 0", "0 0 1e200", "1_5",
         "0x10", "a\nb", "x\ty", "\u2028", "revolute", "fixed", "continuous", "floating")
# Agreement with Pinocchio is checked only for values where neither side can lose digits to
# overflow or underflow (huge values only test that armdyn refuses or survives them).
MODERATE = 1e6
ATOL = 1e-9
STATES = 3


def _seed_text(name: str) -> str:
    return urdf_path(name).read_text()


SEED_TEXTS = {name: _seed_text(name) for name, _ in SEEDS}


@st.composite
def mutants(draw):
    """(seed name, tip, mutated URDF text, whether agreement with Pinocchio is meaningful)."""
    name, tip = draw(st.sampled_from(SEEDS))
    root = etree.fromstring(SEED_TEXTS[name].encode())
    elements = [node for node in root.iter() if isinstance(node.tag, str)]
    comparable = True
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(("value", "value", "value", "delete-element",
                                     "delete-attribute", "duplicate-name", "rename-link")))
        node = draw(st.sampled_from(elements))
        if kind == "value" and node.attrib:
            attribute = draw(st.sampled_from(sorted(node.attrib)))
            count = len(node.get(attribute).split()) or 1
            number = st.floats(-10.0, 10.0, allow_nan=False).map(repr)
            value = draw(st.one_of(st.sampled_from(NASTY),
                                   st.lists(number, min_size=count, max_size=count)
                                   .map(" ".join)))
            comparable &= all(_moderate(part) for part in value.split())
            node.set(attribute, value)
        elif kind == "delete-element" and node is not root:
            node.getparent().remove(node)
            elements = [n for n in root.iter() if isinstance(n.tag, str)]
        elif kind == "delete-attribute" and node.attrib:
            del node.attrib[draw(st.sampled_from(sorted(node.attrib)))]
        elif kind in ("duplicate-name", "rename-link"):
            links = root.findall("link")
            if not links:
                continue
            target = draw(st.sampled_from(links))
            new = (draw(st.sampled_from(links)).get("name") if kind == "duplicate-name"
                   else draw(st.sampled_from(("renamed", "a&b", "new\nline", ""))))
            target.set("name", new or "")
    return name, tip, etree.tostring(root, encoding="unicode"), comparable


def _moderate(text: str) -> bool:
    try:
        value = abs(float(text))
    except ValueError:
        return True  # not a number: refused by both, or not a numeric attribute
    return value == 0.0 or 1.0 / MODERATE <= value <= MODERATE


def chain_mass_matrix_and_gravity(chain, q):
    """M(q) and g(q) of the chain from its link Jacobians (independent of armdyn's code)."""
    poses = joint_poses(chain, q)
    n = chain.dof
    M, g = np.zeros((n, n)), np.zeros(n)
    axes = [rotation @ joint.axis for joint, (rotation, _) in zip(chain.joints, poses)]
    for k, body in enumerate(chain.bodies):
        rotation, origin = poses[k]
        com = rotation @ body.inertia.com + origin
        jv, jw = np.zeros((3, n)), np.zeros((3, n))
        for j in range(k + 1):
            if chain.joints[j].is_revolute:
                jv[:, j] = np.cross(axes[j], com - poses[j][1])
                jw[:, j] = axes[j]
            else:
                jv[:, j] = axes[j]
        inertia = rotation @ body.inertia.inertia @ rotation.T
        M += body.inertia.mass * jv.T @ jv + jw.T @ inertia @ jw
        g -= body.inertia.mass * jv.T @ chain.gravity
    return M, g


def pinocchio_mass_matrix_and_gravity(model, chain, q):
    data = model.createData()
    config = pinocchio_configuration(model, chain, q)
    index = [model.joints[model.getJointId(name)].idx_v for name in chain.joint_names]
    upper = np.triu(pin.crba(model, data, config))
    M = (upper + np.triu(upper, 1).T)[np.ix_(index, index)]
    return M, pin.computeGeneralizedGravity(model, data, config)[index]


def _pinocchio(text, chain):
    """Pinocchio's reduced model of the mutant, or None when Pinocchio refuses it."""
    try:
        return pinocchio_model(text, chain)
    except Exception:  # noqa: BLE001 - any refusal of Pinocchio's means "no reference"
        return None


@pytest.mark.slow  # 500 mutants: ~9 s of CPU (.ci/run: pytest -m slow)
@settings(max_examples=500, deadline=timedelta(seconds=10), derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutants())
def test_mutated_urdf_is_refused_in_one_line_or_matches_pinocchio(mutant):
    name, tip, text, comparable = mutant
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            arm = load_urdf_string(text, tip=tip, source=f"{name}-mutant.urdf")
        except ArmdynError as error:  # anything else escapes and fails the test
            assert "\n" not in str(error) and "\r" not in str(error), repr(str(error))
            return
    for warning in caught:
        assert issubclass(warning.category, ArmdynWarning), (warning.category, str(warning.message))
        assert "\n" not in str(warning.message), repr(str(warning.message))
    chain = arm.chain
    states = np.random.default_rng(0).uniform(-1.5, 1.5, (STATES, chain.dof))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ArmdynWarning)
        dynamics = arm.dynamics(backend="numpy")  # derived and generated: must not fail
    with np.errstate(all="ignore"):  # huge values may overflow at run time; compared below
        compiled = [(dynamics.M(q), dynamics.g(q)) for q in states]
    model = _pinocchio(text, chain)
    if model is None or not comparable or model.nv != chain.dof:
        return
    for q, (M_compiled, g_compiled) in zip(states, compiled, strict=True):
        M_ref, g_ref = pinocchio_mass_matrix_and_gravity(model, chain, q)
        for M, g in (chain_mass_matrix_and_gravity(chain, q), (M_compiled, g_compiled)):
            assert np.all(np.isfinite(M)) and np.all(np.isfinite(g)), (name, q)
            np.testing.assert_allclose(M, M_ref, atol=ATOL * (1.0 + np.abs(M_ref).max()),
                                       rtol=0, err_msg=name)
            np.testing.assert_allclose(g, g_ref, atol=ATOL * (1.0 + np.abs(g_ref).max()),
                                       rtol=0, err_msg=name)


@pytest.mark.parametrize("name, tip", SEEDS)
def test_unmutated_seeds_match_pinocchio(name, tip):
    """The oracle itself: the seeds load and agree (else the fuzz would prove nothing)."""
    text = SEED_TEXTS[name]
    chain = load_urdf_string(text, tip=tip).chain
    model = pinocchio_model(text, chain)
    for q in np.random.default_rng(1).uniform(-1.5, 1.5, (STATES, chain.dof)):
        M, g = chain_mass_matrix_and_gravity(chain, q)
        M_ref, g_ref = pinocchio_mass_matrix_and_gravity(model, chain, q)
        np.testing.assert_allclose(M, M_ref, atol=1e-10)
        np.testing.assert_allclose(g, g_ref, atol=1e-10)

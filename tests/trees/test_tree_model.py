"""The tree in :class:`~armdyn.chain.Chain`: its helpers, its JSON form, and the import."""

from __future__ import annotations

import json

import pinocchio as pin
from random_trees import random_tree

from armdyn.chain_json import chain_from_dict, chain_to_dict
from armdyn.urdf.build import chain_from_string


def test_tree_helpers_follow_parents():
    """supports, children, subtree and supported agree with the parents on a random tree, and
    with Pinocchio's own parents and supports."""
    text = random_tree(12, 3, 7)
    chain = chain_from_string(text)
    model = pin.buildModelFromXML(text)
    assert not chain.is_serial
    for i in range(chain.dof):
        assert chain.parent(i) == model.parents[i + 1] - 1
        assert chain.supports(i) == [k - 1 for k in model.supports[i + 1][1:]]
        assert chain.parent(i) < i
        for j in range(chain.dof):
            assert chain.supported(j, i) == (j in chain.supports(i))
            assert (i in chain.subtree(j)) == chain.supported(j, i)
    assert sorted(sum((chain.children(i) for i in range(-1, chain.dof)), [])) == \
        list(range(chain.dof))


def test_json_form_keeps_the_tree_and_a_serial_chain_is_as_before():
    """A tree's JSON form has its parents and tips and reads back equal; a serial chain's has
    neither key (caches and snapshots written before trees read the same)."""
    tree = chain_from_string(random_tree(6, 2, 2))
    data = json.loads(json.dumps(chain_to_dict(tree)))
    assert data["parents"] == list(tree.parents) and data["tips"] == list(tree.tips)
    back = chain_from_dict(data)
    assert back.parents == tree.parents and back.tips == tree.tips
    serial = chain_from_string(random_tree(4, 1, 3))
    assert serial.is_serial and serial.parents == () and serial.tips == ()
    record = chain_to_dict(serial)
    assert "parents" not in record and "tips" not in record
    assert chain_from_dict(record).parent(2) == 1

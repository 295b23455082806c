"""The loading functions' module, and the old import paths that still reach it."""

from __future__ import annotations

import pickle

import pytest

import armdyn
import armdyn.arm
import armdyn.loading
from conftest import URDF_DIR


def test_the_loading_names_are_importable_from_armdyn_arm():
    """``armdyn.arm.load_urdf`` (and the rest of :mod:`armdyn.loading`) work as before the
    split, as the same objects; an unknown name is still an AttributeError."""
    from armdyn.arm import load_urdf, load_urdf_string  # the old spelling

    assert load_urdf is armdyn.loading.load_urdf is armdyn.load_urdf
    assert load_urdf_string is armdyn.loading.load_urdf_string
    assert armdyn.arm.ROOT_JOINTS == armdyn.loading.ROOT_JOINTS
    with pytest.raises(AttributeError, match="no_such_name"):
        armdyn.arm.no_such_name  # noqa: B018


def test_a_loaded_arm_pickles_with_its_views():
    """An Arm from load_urdf pickles (its lxml document dropped) and keeps its chain views."""
    arm = armdyn.load_urdf(URDF_DIR / "design_arm.urdf")
    copy = pickle.loads(pickle.dumps(arm))
    assert type(copy) is armdyn.Arm
    assert (copy.joint_names, copy.dof, copy.nq, copy.nv, copy.frames, copy.mass,
            copy.source, copy.urdf_sha256) == (arm.joint_names, arm.dof, arm.nq, arm.nv,
                                               arm.frames, arm.mass, arm.source,
                                               arm.urdf_sha256)
    assert copy.urdf_document is not None

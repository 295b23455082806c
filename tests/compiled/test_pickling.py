"""Arm and Dynamics cross process boundaries: pickle, deep copy, multiprocessing with spawn."""

from __future__ import annotations

import copy
import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from armdyn.compiled.dynamics import Dynamics
from conftest import arm_of, random_states


def test_dynamics_pickles_and_deep_copies():
    """A pickled or deep-copied Dynamics is loaded again and computes the same τ."""
    arm = arm_of("ur5")
    dynamics = arm.dynamics()
    q, dq, ddq = random_states(arm, 3)
    for clone in (pickle.loads(pickle.dumps(dynamics)), copy.deepcopy(dynamics)):
        assert (clone.backend, clone.method, clone.joint_names) == (
            dynamics.backend, dynamics.method, dynamics.joint_names)
        np.testing.assert_array_equal(clone.tau(q, dq, ddq), dynamics.tau(q, dq, ddq))


def test_arm_pickles_after_dynamics():
    """An Arm whose dynamics (and base parameters' regressors) were compiled pickles and
    deep-copies, dynamics included."""
    arm = arm_of("planar_2r")
    arm.dynamics()
    arm.base_parameters()
    for clone in (pickle.loads(pickle.dumps(arm)), copy.deepcopy(arm)):
        assert clone.urdf_bytes == arm.urdf_bytes
        np.testing.assert_array_equal(clone.dynamics().M([0.1, 0.2]),
                                      arm.dynamics().M([0.1, 0.2]))
        np.testing.assert_array_equal(clone.base_parameters().values,
                                      arm.base_parameters().values)


def test_spawned_worker_computes_tau():
    """A worker started with spawn (macOS's and Windows' default) gets a Dynamics and uses it."""
    arm = arm_of("ur5")
    dynamics = arm.dynamics()
    q, dq, ddq = random_states(arm, 4, seed=5)
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
        tau = pool.submit(Dynamics.tau, dynamics, q, dq, ddq).result(timeout=300)
    np.testing.assert_array_equal(tau, dynamics.tau(q, dq, ddq))

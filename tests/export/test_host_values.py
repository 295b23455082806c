"""``to_jax(values="compiled")`` and ``to_torch(values="compiled")``: the values from armdyn's
compiled model (one kernel call per batch), against the C model and Pinocchio, with any batch
shape and under jit/vmap; derivatives through the program against the analytic ones; a
parametric model's p; float32; states the kernels refuse."""

from __future__ import annotations

import numpy as np
from frameworks import MARKS, frameworks_loaded, jax  # noqa: F401 (autouse)

from conftest import arm_of

pytestmark = MARKS

PARAMETERS = ("link2.mass", "gravity.z")


def test_jax_program_barrier_takes_values_of_the_parameters_alone():
    """The program's barrier (JAX) takes a value of p alone (shape (), one set for the batch)
    beside values of the batch's shape: the design arm's ddq with a payload mass for a batch
    of states failed there ("Cannot stack arrays with different numbers of dimensions")."""
    jx = arm_of("planar_2r").dynamics(parameters=list(PARAMETERS)).to_jax()
    batch, alone = jax.numpy.arange(4.0), jax.numpy.asarray(2.5)
    out = jx._barrier((batch, alone, batch * 2))
    assert [np.asarray(x).tolist() for x in out] == [[0, 1, 2, 3], [2.5] * 4, [0, 2, 4, 6]]

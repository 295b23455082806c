# armdyn: docstring
"""The module ``armdyn export --lang jax`` writes, as written, with its slots.

Each region from a ``# armdyn: NAME`` line to the next ``# armdyn: end`` line is replaced by
what :mod:`armdyn.codegen.python_module` writes there: the model's docstring, its constants
and its functions; everything else is copied as it is. Imports only JAX.
"""
# armdyn: end

import jax.numpy as jnp

# armdyn: constants
DOF = 1
JOINT_NAMES: tuple = ("joint1",)
PARAMETERS: tuple = ()
NOMINAL: tuple = ()
# armdyn: end

# Raised for arguments of the wrong shape or dtype (dyn.to_jax() makes it armdyn's InputError,
# a ValueError too).
InputError = ValueError


def _states(**arrays):
    """The states as jax arrays of one floating dtype and one shape (..., DOF), in order.

    Integers become the default float (float64 with x64 enabled, else float32); a float32
    array stays float32. Shapes must be equal: nothing is broadcast.
    """
    first = None
    out = []
    for name, value in arrays.items():
        array = jnp.asarray(value)
        if not jnp.issubdtype(array.dtype, jnp.floating):
            array = array.astype(jnp.result_type(float))
        if array.ndim == 0 or array.shape[-1] != DOF:
            raise InputError(f"{name}: shape {tuple(array.shape)}; give shape (..., {DOF}), "
                             f"the joints {', '.join(JOINT_NAMES)} on the last axis")
        if first is None:
            first = name, array
        elif array.shape != first[1].shape:
            raise InputError(f"{name}: shape {tuple(array.shape)} is not {first[0]}'s "
                             f"{tuple(first[1].shape)}; give every state the same shape")
        elif array.dtype != first[1].dtype:
            raise InputError(f"{name}: dtype {array.dtype} is not {first[0]}'s "
                             f"{first[1].dtype}; give every input the same dtype")
        out.append(array)
    return out


def _parameters(p, like):
    """The parameters as a jax array of shape (K,) or like's batch + (K,); None: NOMINAL."""
    if p is None:
        return jnp.asarray(NOMINAL, like.dtype)
    p = jnp.asarray(p)
    if not jnp.issubdtype(p.dtype, jnp.floating):
        p = p.astype(like.dtype)
    count = len(PARAMETERS)
    if tuple(p.shape) not in ((count,), tuple(like.shape[:-1]) + (count,)):
        raise InputError(f"p: shape {tuple(p.shape)}; give ({count},) or the states' batch "
                         f"shape + ({count},), in the order of PARAMETERS")
    if p.dtype != like.dtype:
        raise InputError(f"p: dtype {p.dtype} is not the states' {like.dtype}; give every "
                         "input the same dtype")
    return p


def _stack(entries, like, shape):
    """The entries (row-major; arrays of like's batch shape, or numbers) as batch + shape."""
    batch = tuple(like.shape[:-1])
    parts = [jnp.broadcast_to(jnp.asarray(e, like.dtype), batch) for e in entries]
    return jnp.stack(parts, axis=-1).reshape(batch + tuple(shape))


def _barrier(values):
    """The values, each computed once before what follows.

    XLA on CPU fuses the elementwise program into loops that recompute a shared value in each
    of its uses, exponentially in the program's depth (Panda's τ: 10 ms a state); a product
    with the identity matrix (exact: x·1 + Σ 0·y) is an operation it does not fuse through.
    ``jax.lax.optimization_barrier`` does not help (Panda's τ: 2.7 ms a state with it). The
    values go through in groups of ``_GROUP``: k values cost k·_GROUP multiplications a state
    rather than k² (Panda's M 5.8 µs a state of CPU time instead of 7.5).
    """
    out = []
    for start in range(0, len(values), _GROUP):
        part = values[start:start + _GROUP]
        stacked = jnp.stack(part, axis=-1) @ jnp.eye(len(part), dtype=part[0].dtype)
        out += [stacked[..., k] for k in range(len(part))]
    return tuple(out)


_GROUP = 8


def _solve(matrix, vector):
    """matrix⁻¹ vector for a batch of (n, n) matrices and (n,) vectors."""
    return jnp.linalg.solve(matrix, vector[..., None])[..., 0]


def _inverse(matrix):
    return jnp.linalg.inv(matrix)


def _matmul(a, b):
    return a @ b


# armdyn: functions
# armdyn: end

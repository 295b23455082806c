# armdyn: docstring
"""The module ``armdyn export --lang jax`` writes, as written, with its slots.

Each region from a ``# armdyn: NAME`` line to the next ``# armdyn: end`` line is replaced by
what :mod:`armdyn.codegen.python_module` writes there: the model's docstring, its constants
and its functions; everything else is copied as it is. Imports only JAX.
"""
# armdyn: end

import jax
import jax.numpy as jnp
from jax import lax

# armdyn: constants
DOF = 1
JOINT_NAMES: tuple = ("joint1",)
PARAMETERS: tuple = ()
NOMINAL: tuple = ()
# The bodies of a serial chain for _rnea and _crba (armdyn.codegen.python_recursion).
_BODIES: dict = {}
_GRAVITY_IN_BASE: tuple = (0.0, 0.0, -9.81)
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
    rather than k² (Panda's M 5.8 µs a state of CPU time instead of 7.5). A value of the
    parameters alone (one set p for a batch of states) is broadcast to the batch's shape.
    """
    out = []
    for start in range(0, len(values), _GROUP):
        part = jnp.broadcast_arrays(*values[start:start + _GROUP])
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


# The recursive M and tau of a serial chain (armdyn.codegen.python_recursion): each body's
# step is one jax.lax.scan iteration over the rows of _BODIES, every vector three arrays of
# the batch's shape. XLA compiles the scan's body once (seconds for any number of joints) and
# computes every value once, where the printed program's one op per scalar is recomputed
# across XLA's fusions (Panda's M under jit(vmap): 1.4 us a state of CPU time instead of 5.9).


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _add(*vectors):
    return tuple(sum(parts) for parts in zip(*vectors))


def _scale(k, v):
    return tuple(k * x for x in v)


def _times(R, x):
    """R x, R a 3 x 3 nested list."""
    return tuple(R[j][0] * x[0] + R[j][1] * x[1] + R[j][2] * x[2] for j in range(3))


def _times_transposed(R, x):
    """R^T x."""
    return tuple(R[0][k] * x[0] + R[1][k] * x[1] + R[2][k] * x[2] for k in range(3))


def _rows(x):
    """(..., n) as (n, ...): a row of the batch's shape per joint."""
    return jnp.moveaxis(x, -1, 0)


def _bodies(dtype):
    """_BODIES as arrays of ``dtype``, one row per body (for lax.scan)."""
    return {key: jnp.asarray(value, dtype) for key, value in _BODIES.items()}


def _joint(body, c, s, q):
    """A body's placement in its parent's frame: rotation R (nested lists) and translation t.

    R = O (I + s K + (1 - c) K^2) for a revolute joint about the axis a (K its cross-product
    matrix: O K and O K^2 are tabled), O for a prismatic one; t = p (+ O a q, prismatic).
    """
    origin, OK, OK2, a, p, r = (body[key] for key in ("O", "OK", "OK2", "axis", "p",
                                                      "revolute"))
    R = [[origin[j, k] + s * OK[j, k] + (1 - c) * OK2[j, k] for k in range(3)]
         for j in range(3)]
    Oa = origin @ a
    return R, tuple(p[k] + (1 - r) * Oa[k] * q for k in range(3))


# jit: compiled once per shape and dtype, also when called outside jit (lax.scan's step is
# traced anew on every call otherwise: seconds a call); inside a jit or vmap it is inlined.
@jax.jit
def _rnea(q, dq, ddq):
    """The recursive Newton-Euler algorithm's tau (q, dq, ddq, tau of shape (n, ...))."""
    batch, dtype = q.shape[1:], q.dtype
    zero = jnp.zeros(batch, dtype)
    none = (zero, zero, zero)
    gravity = tuple(jnp.broadcast_to(-jnp.asarray(v, dtype), batch) for v in _GRAVITY_IN_BASE)

    def forward(parent, step):
        w_parent, dw_parent, a_parent = parent
        body, c, s, qi, dqi, ddqi = step
        R, t = _joint(body, c, s, qi)
        axis, r, m = tuple(body["axis"]), body["revolute"], body["mass"]
        com, inertia = tuple(body["com"]), [[body["inertia"][j, k] for k in range(3)]
                                            for j in range(3)]
        motion = _scale(dqi, axis)
        w = _add(_times_transposed(R, w_parent), _scale(r, motion))
        dw = _add(_times_transposed(R, dw_parent),
                  _scale(r, _add(_scale(ddqi, axis), _cross(w, motion))))
        a = _add(_times_transposed(R, _add(a_parent, _cross(dw_parent, t),
                                           _cross(w_parent, _cross(w_parent, t)))),
                 _scale(1 - r, _add(_scale(ddqi, axis), _scale(2.0, _cross(w, motion)))))
        f = _scale(m, _add(a, _cross(dw, com), _cross(w, _cross(w, com))))
        n = _add(_times(inertia, dw), _cross(w, _times(inertia, w)), _cross(com, f))
        return (w, dw, a), (tuple(R[j][k] for j in range(3) for k in range(3)), t, f, n)

    bodies = _bodies(dtype)
    _, (R, t, f, n) = lax.scan(forward, (none, none, gravity),
                               (bodies, jnp.cos(q), jnp.sin(q), q, dq, ddq))

    def backward(child, step):
        f_child, n_child = child
        fi, ni, axis, r, Ri, ti = step
        Ri = [[Ri[3 * j + k] for k in range(3)] for j in range(3)]
        fi, ni = _add(fi, f_child), _add(ni, n_child)
        torque = sum(axis[k] * (r * ni[k] + (1 - r) * fi[k]) for k in range(3))
        Rf = _times(Ri, fi)
        return (Rf, _add(_times(Ri, ni), _cross(ti, Rf))), torque

    _, tau = lax.scan(backward, (none, none),
                      (f, n, bodies["axis"], bodies["revolute"], R, t), reverse=True)
    armature, viscous, coulomb = (bodies["terms"][:, k].reshape((-1,) + (1,) * len(batch))
                                  for k in range(3))
    return tau + armature * ddq + viscous * dq + coulomb * jnp.sign(dq)


@jax.jit
def _crba(q):
    """M by the composite-rigid-body algorithm (q of shape (n, ...)), shape batch + (n, n).

    One backward pass: the composite inertia of the subtree (mass, first moment h, inertia
    about the body's origin) and the forces I^c S of the subtree's joints' unit accelerations,
    moved into each body's frame; row i of M is S_i . those forces (the columns k >= i).
    """
    batch, dtype = q.shape[1:], q.dtype
    count = q.shape[0]
    zero = jnp.zeros(batch, dtype)
    columns = jnp.zeros((count,) + batch, dtype)
    unit = jnp.eye(count, dtype=dtype).reshape((count, count) + (1,) * len(batch))

    def backward(child, step):
        (m_child, h_child, I_child), (R, t), (f_columns, n_columns) = child
        body, c, s, qi, e = step
        axis, r, m = tuple(body["axis"]), body["revolute"], body["mass"]
        com, inertia = tuple(body["com"]), body["inertia"]
        # the child's composite in this body's frame (parallel axes about this origin)
        Rh = _times(R, h_child)
        RIR = [[sum(R[j][u] * sum(I_child[u][v] * R[k][v] for v in range(3)) for u in range(3))
                for k in range(3)] for j in range(3)]
        th, tt = sum(t[k] * Rh[k] for k in range(3)), sum(t[k] * t[k] for k in range(3))
        cc = sum(com[k] * com[k] for k in range(3))
        mass = m + m_child
        h = tuple(m * com[k] + Rh[k] + m_child * t[k] for k in range(3))
        composite = [[inertia[j, k] + m * ((cc if j == k else 0.0) - com[j] * com[k]) + RIR[j][k]
              + m_child * ((tt if j == k else 0.0) - t[j] * t[k])
              + ((2.0 * th) if j == k else 0.0) - t[j] * Rh[k] - Rh[j] * t[k]
              for k in range(3)] for j in range(3)]
        # the subtree's columns moved into this frame, and this joint's: F = I^c S
        Rf = _times(R, f_columns)
        n_moved = _add(_times(R, n_columns), _cross(t, Rf))
        f_new = _add(_scale(r, _cross(axis, h)), _scale((1 - r) * mass, axis))
        n_new = _add(_scale(r, _times(composite, axis)), _scale(1 - r, _cross(h, axis)))
        f_columns = _add(Rf, _scale(e, f_new))
        n_columns = _add(n_moved, _scale(e, n_new))
        row = sum(axis[k] * (r * n_columns[k] + (1 - r) * f_columns[k]) for k in range(3))
        R_here, t_here = _joint(body, c, s, qi)
        return ((mass, h, composite), (R_here, t_here), (f_columns, n_columns)), row

    none = (zero, zero, zero)
    identity = [[zero + (1.0 if j == k else 0.0) for k in range(3)] for j in range(3)]
    start = ((zero, none, [[zero] * 3 for _ in range(3)]), (identity, none),
             ((columns,) * 3, (columns,) * 3))
    bodies = _bodies(dtype)
    _, upper = lax.scan(backward, start, (bodies, jnp.cos(q), jnp.sin(q), q, unit),
                        reverse=True)
    armature = bodies["terms"][:, 0].reshape((count, 1) + (1,) * len(batch))
    mass = upper + jnp.swapaxes(upper, 0, 1) - unit * upper + unit * armature
    return jnp.moveaxis(jnp.moveaxis(mass, 0, -1), 0, -1)


# armdyn: functions
# armdyn: end

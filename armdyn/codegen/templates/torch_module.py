# armdyn: docstring
"""The module ``armdyn export --lang torch`` writes, as written, with its slots.

Each region from a ``# armdyn: NAME`` line to the next ``# armdyn: end`` line is replaced by
what :mod:`armdyn.codegen.python_module` writes there: the model's docstring, its constants
and its functions; everything else is copied as it is. Imports only PyTorch.
"""
# armdyn: end

import torch

# armdyn: constants
DOF = 1
JOINT_NAMES: tuple = ("joint1",)
PARAMETERS: tuple = ()
NOMINAL: tuple = ()
# armdyn: end

# Raised for arguments of the wrong shape or dtype (dyn.to_torch() makes it armdyn's
# InputError, a ValueError too).
InputError = ValueError


def _states(**arrays):
    """The states as tensors of one floating dtype and one shape (..., DOF), in order.

    Integers become torch's default dtype (float32 unless changed); NumPy arrays keep
    theirs. Shapes must be equal: nothing is broadcast. The device is the inputs'.
    """
    first = None
    out = []
    for name, value in arrays.items():
        tensor = torch.as_tensor(value)
        if not torch.is_floating_point(tensor):
            tensor = tensor.to(torch.get_default_dtype())
        if tensor.ndim == 0 or tensor.shape[-1] != DOF:
            raise InputError(f"{name}: shape {tuple(tensor.shape)}; give shape (..., {DOF}), "
                             f"the joints {', '.join(JOINT_NAMES)} on the last axis")
        if first is None:
            first = name, tensor
        elif tensor.shape != first[1].shape:
            raise InputError(f"{name}: shape {tuple(tensor.shape)} is not {first[0]}'s "
                             f"{tuple(first[1].shape)}; give every state the same shape")
        elif tensor.dtype != first[1].dtype:
            raise InputError(f"{name}: dtype {tensor.dtype} is not {first[0]}'s "
                             f"{first[1].dtype}; give every input the same dtype")
        out.append(tensor)
    return out


def _parameters(p, like):
    """The parameters as a tensor of shape (K,) or like's batch + (K,); None: NOMINAL."""
    if p is None:
        return torch.tensor(NOMINAL, dtype=like.dtype, device=like.device)
    p = torch.as_tensor(p, device=like.device)
    if not torch.is_floating_point(p):
        p = p.to(like.dtype)
    count = len(PARAMETERS)
    if tuple(p.shape) not in ((count,), tuple(like.shape[:-1]) + (count,)):
        raise InputError(f"p: shape {tuple(p.shape)}; give ({count},) or the states' batch "
                         f"shape + ({count},), in the order of PARAMETERS")
    if p.dtype != like.dtype:
        raise InputError(f"p: dtype {p.dtype} is not the states' {like.dtype}; give every "
                         "input the same dtype")
    return p


def _stack(entries, like, shape):
    """The entries (row-major; tensors of like's batch shape, or numbers) as batch + shape."""
    batch = tuple(like.shape[:-1])
    parts = [torch.as_tensor(e, dtype=like.dtype, device=like.device).expand(batch)
             for e in entries]
    return torch.stack(parts, dim=-1).reshape(batch + tuple(shape))


def _solve(matrix, vector):
    """matrix⁻¹ vector for a batch of (n, n) matrices and (n,) vectors."""
    return torch.linalg.solve(matrix, vector)


def _inverse(matrix):
    return torch.linalg.inv(matrix)


def _matmul(a, b):
    return a @ b


# armdyn: functions
# armdyn: end

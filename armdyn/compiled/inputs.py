"""The one checked path of every compiled function: conversion, broadcasting, ``out``, errors.

The fast entries of the C extension take float64 C-contiguous arrays of one shape; anything
else (lists, numbers, other dtypes, views, broadcasting, a wrong ``out``), and any state a
kernel refuses, comes here, which converts and checks it and says in one line what is wrong.
"""

from __future__ import annotations

import numpy as np

from armdyn.errors import BackendError, InputError, SingularMassMatrixError


class Inputs:
    """Checks the arguments of one model's functions and runs a kernel on them.

    Args:
        joint_names: coordinate order (n = its length).
        parameters: the names of the entries of ``p`` of a parametric model; None: the
            functions take no ``p``.
        nominal: the values ``p=None`` stands for (with ``parameters``).
        continuous: the names of the continuous joints among ``joint_names`` (Pinocchio
            gives each two entries of its q: a wrong length that matches says so).
    """

    def __init__(self, joint_names: list[str], parameters: list[str] | None = None,
                 nominal: np.ndarray | None = None, continuous: tuple[str, ...] = ()):
        self.joint_names = joint_names
        self.dof = len(joint_names)
        if parameters is not None and nominal is None:  # pragma: no cover - models give both
            raise BackendError("internal error: a parametric model's inputs without the "
                               "parameters' nominal values")
        self.parameters = parameters
        self.nominal = nominal
        # the same, for the functions that run only with parameters (empty without them)
        self._names: list[str] = parameters or []
        self._nominal: np.ndarray = np.empty(0) if nominal is None else nominal
        self.continuous = tuple(continuous)

    @classmethod
    def of_chain(cls, chain, parameters: list[str] | None = None,
                 nominal: np.ndarray | None = None) -> Inputs:
        """The inputs of ``chain``'s functions (its joints, which of them are continuous)."""
        return cls(chain.joint_names, parameters, nominal,
                   tuple(joint.name for joint in chain.joints if joint.type == "continuous"))

    def state(self, value, name: str) -> np.ndarray:
        """``value`` as a float64 array of shape (n,) or (N, n) (a scalar: every joint)."""
        if value is None:
            raise InputError(f"{name} is None; give an array of numbers of shape {self._wanted()}")
        array = np.asarray(value)
        if array.dtype.kind == "c":
            raise InputError(f"{name} is complex; give real numbers (rad, m)")
        if array.dtype.kind == "O" and any(item is None for item in array.flat):
            raise InputError(f"{name} holds None ({_short(value)}); give numbers, shape "
                             f"{self._wanted()}")
        if array.dtype != np.float64:
            try:
                array = array.astype(float)
            except (TypeError, ValueError) as exc:
                raise InputError(f"{name} is not an array of numbers ({exc})") from None
        if array.ndim == 0:
            return np.full(self.dof, float(array))
        if array.ndim in (1, 2) and array.shape[-1] == self.dof:
            return array
        raise InputError(f"{name} has shape {array.shape}; expected {self._wanted()}"
                         + (self._length_hint(array.shape[-1]) if array.ndim else ""))

    def _length_hint(self, length: int) -> str:
        """Why a state of ``length`` entries may have been given: Pinocchio's nq or nv."""
        n, joints = self.dof, len(self.continuous)
        if joints and length == n + joints:
            return (f"; {length} = {n} + {joints} is Pinocchio's nq, which stores each "
                    f"continuous joint ({', '.join(self.continuous)}) as (cos, sin): give "
                    "each joint's angle (rad), one entry per joint")
        if length == n + 7:
            return (f"; {length} = {n} + 7 is a free-flyer q (base position and quaternion "
                    "first), but this model's base is fixed (root_joint='fixed'): give the "
                    "joints only")
        if length == n + 6:
            return (f"; {length} = {n} + 6 is a free-flyer velocity or torque (the base's "
                    "6 first), but this model's base is fixed (root_joint='fixed'): give the "
                    "joints only")
        return ""

    def _wanted(self) -> str:
        n = self.dof
        return (f"({n},) or (N, {n}) for the joints {', '.join(self.joint_names)} (or a "
                "number for all of them)")

    def states(self, names: tuple, values: tuple) -> tuple[list[np.ndarray], tuple]:
        """The inputs as C-contiguous float64 arrays broadcast to one batch shape, like NumPy.

        A single state (n,) or a number goes with every state of a batch (N, n).
        """
        arrays = [self.state(value, name) for name, value in zip(names, values)]
        if all(a.shape == arrays[0].shape for a in arrays):  # no broadcasting needed
            return [np.ascontiguousarray(a) for a in arrays], arrays[0].shape[:-1]
        batch = ()
        for k, (name, array) in enumerate(zip(names, arrays)):
            try:
                batch = np.broadcast_shapes(batch, array.shape[:-1])
            except ValueError:
                raise InputError(f"{name} has batch shape {array.shape[:-1]} but "
                                 f"{', '.join(names[:k])} {'has' if k == 1 else 'have'} "
                                 f"{batch}; give them the same number of states, or one state "
                                 "for all") from None
        shape = batch + (self.dof,)
        return [np.ascontiguousarray(a if a.shape == shape else np.broadcast_to(a, shape))
                for a in arrays], batch

    def output(self, out, shape: tuple) -> np.ndarray:
        """``out`` checked (or a new array); the error says which property is wrong."""
        if out is None:
            return np.empty(shape)
        wanted = f"give a writable C-contiguous float64 array of shape {shape}"
        if type(out) is not np.ndarray:
            hint = "" if self.parameters is not None else (
                " (this model has no parameters p; to pass them, build it with "
                "arm.dynamics(parameters=...))")
            kind = (f"{type(out).__name__} (an ndarray subclass)" if isinstance(out, np.ndarray)
                    else type(out).__name__)
            raise InputError(f"out is a {kind}; {wanted}{hint}")
        problems = []
        if out.dtype != np.float64:
            problems.append(f"its dtype is {out.dtype}, not float64")
        if out.shape != shape:
            problems.append(f"its shape is not {shape}")
        if not out.flags.c_contiguous:
            problems.append("it is Fortran-order (column-major)" if out.flags.f_contiguous
                            else "it is not contiguous (a strided view)")
        if not out.flags.writeable:
            problems.append("it is read-only")
        if problems:
            raise InputError(f"out is a {out.dtype} array of shape {out.shape}; "
                             f"{', '.join(problems)}: {wanted}")
        return out

    def parameter_values(self, p) -> np.ndarray:
        """``p`` as float64 of shape (k,) or (N, k) (None: the nominal values)."""
        if p is None:
            return self._nominal
        k = len(self._names)
        try:
            array = np.asarray(p, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"p is not an array of numbers ({exc})") from None
        if array.ndim in (1, 2) and array.shape[-1] == k:
            return np.ascontiguousarray(array)
        raise InputError(f"p has shape {array.shape}; expected ({k},) or (N, {k}) for the "
                         f"parameters {', '.join(self._names[:4])}"
                         + (", ..." if k > 4 else ""))

    def run(self, kernels, name: str, shape: tuple, names: tuple, values: tuple, out=None,
            p=None) -> np.ndarray:
        """Kernel ``name`` of ``kernels`` on the checked inputs (and ``p``), into ``out``.

        Args:
            shape: the result's shape for one state.
            names, values: the inputs' names (for messages) and values, in order.

        Raises:
            InputError: an input (or ``out``, or ``p``) is not valid, naming it.
            SingularMassMatrixError: the kernel found M(q) not positive definite.
        """
        extra: tuple = ()
        if self.parameters is None:
            checked, batch = self.states(names, values)
        else:
            checked, batch, params = self._with_parameters(names, values, p)
            extra = (params,)
        out = self.output(out, batch + shape)
        code = getattr(kernels, name)(*checked, *extra, out)
        if code is None:  # pragma: no cover - the buffers were made right above
            raise BackendError(f"internal error: kernel {name} refused checked buffers")
        if code > 0:
            self._fail_non_finite(names, checked, extra, code - 1)
        if code < 0:
            cause = "is a body massless?" if self.parameters is None else (
                "is a body massless, or are the parameters non-physical?")
            raise SingularMassMatrixError(f"M(q) is not positive definite at state {-code - 1}: "
                                          f"forward dynamics undefined ({cause})")
        return out

    def _with_parameters(self, names: tuple, values: tuple, p):
        """The states and p broadcast against each other (a batch of p: the states follow)."""
        params = self.parameter_values(p)
        if params.ndim == 2:
            values = values + (np.zeros((params.shape[0], self.dof)),)
            names = names + ("p",)
        checked, batch = self.states(names, values)
        if params.ndim == 2:
            checked = checked[:-1]
            if params.shape[0] != checked[0].reshape(-1, self.dof).shape[0]:
                raise InputError(f"p has {params.shape[0]} sets but the states have batch "
                                 f"shape {batch}; give one set, or one per state")
        return checked, batch, params

    def _fail_non_finite(self, names, arrays, extra, state: int):
        if extra:
            rows = extra[0].reshape(-1, extra[0].shape[-1])  # one set, or one per state
            row = rows[min(state, rows.shape[0] - 1)]
            if not np.all(np.isfinite(row)):
                bad = [name for name, v in zip(self._names, row) if not np.isfinite(v)]
                raise InputError(f"p (state {state}) is not finite: {', '.join(bad)}")
        for name, array in zip(names, arrays):
            row = array.reshape(-1, self.dof)[state]
            if not np.all(np.isfinite(row)):
                where = f" (state {state})" if array.ndim == 2 else ""
                raise InputError(f"{name}{where} is not finite: {row.tolist()}")
        raise InputError(f"non-finite input at state {state}")


def _short(value) -> str:
    """A value's repr, on one line and at most 60 characters."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."

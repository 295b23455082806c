# armdyn: docstring
"""The module ``armdyn export --lang casadi`` writes, as written, with its slots.

Each region from a ``# armdyn: NAME`` line to the next ``# armdyn: end`` line is replaced by
what :mod:`armdyn.codegen.python_module` writes there: the model's docstring, its constants
and its functions; everything else is copied as it is. Imports only CasADi.
"""
# armdyn: end

import casadi as ca

# armdyn: constants
DOF = 1
JOINT_NAMES: tuple = ("joint1",)
PARAMETERS: tuple = ()
NOMINAL: tuple = ()
# armdyn: end

# Raised for a frame or reference that the module does not have (dyn.to_casadi() makes it
# armdyn's InputError, a ValueError too).
InputError = ValueError

# The sizes of the Functions' inputs (column vectors).
_SIZES = {"q": DOF, "dq": DOF, "ddq": DOF, "tau": DOF, "p": len(PARAMETERS)}


def _states(**arrays):
    """The states as they are: SX columns of DOF entries (the Function's inputs)."""
    return list(arrays.values())


def _parameters(p, like):
    return p


def _stack(entries, like, shape):
    """The entries (row-major; SX scalars or numbers) as a column or a matrix of ``shape``."""
    column = ca.vertcat(*entries)
    if len(shape) == 1:
        return column
    rows, cols = shape
    return ca.reshape(column, cols, rows).T  # CasADi fills columns first


def _solve(matrix, vector):
    return ca.solve(matrix, vector)


def _inverse(matrix):
    return ca.inv(matrix)


def _matmul(a, b):
    return ca.mtimes(a, b)


def _function(name, body, inputs, outputs):
    """A ``casadi.Function`` (SX) of ``body`` with named inputs and outputs."""
    symbols = [ca.SX.sym(argument, _SIZES[argument]) for argument in inputs]
    results = body(*symbols)
    results = list(results) if isinstance(results, tuple) else [results]
    return ca.Function(name, symbols, results, list(inputs), list(outputs))


# armdyn: functions
# armdyn: end

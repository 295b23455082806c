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


def compiled(function, compiler="gcc", flags=("-O1",)):
    """``function`` compiled to machine code by CasADi's jit, still the same SX Function.

    CasADi writes the Function's C, compiles it with ``compiler`` (its "shell" compiler: gcc
    or clang on the PATH, about a second per Function) and evaluates numerically through it;
    symbolic calls (Opti, jacobian, acados' code generation) see the same SX expressions.
    From Python its plain call still costs CasADi's conversions of the arguments: call it
    through :class:`FastCall` for the compiled speed.
    """
    return ca.Function(function.name(), function.sx_in(), function.call(function.sx_in()),
                       function.name_in(), function.name_out(),
                       {"jit": True, "compiler": "shell",
                        "jit_options": {"compiler": compiler, "flags": list(flags)}})


class FastCall:
    """``function`` called through its buffer (``Function.buffer``): nothing converted.

    ``inputs`` and ``outputs``: one array per input and output of the Function (NumPy
    float64 arrays, C-contiguous, or ``array.array("d")``), of exactly its number of entries,
    kept and used in place: write a state into the inputs, call ``fast()``, read the outputs
    (matrices column-major: a NumPy ``out`` of M reads ``out.reshape(n, n).T``). About 0.2 µs
    of CasADi per call beside the evaluation itself (the SX virtual machine, or the machine
    code of :func:`compiled`), where a plain call costs some 20 µs converting arrays.
    """

    def __init__(self, function, inputs, outputs):
        if len(inputs) != function.n_in() or len(outputs) != function.n_out():
            raise InputError(f"{function.name()}: {len(inputs)} inputs and {len(outputs)} "
                             f"outputs; give {function.n_in()} ({', '.join(function.name_in())})"
                             f" and {function.n_out()} ({', '.join(function.name_out())})")
        self.function, self.inputs, self.outputs = function, tuple(inputs), tuple(outputs)
        self.buffer, self.run = function.buffer()
        for k, array in enumerate(self.inputs):
            self.buffer.set_arg(k, _view(array, function.name_in(k), function.nnz_in(k)))
        for k, array in enumerate(self.outputs):
            self.buffer.set_res(k, _view(array, function.name_out(k), function.nnz_out(k),
                                         writable=True))

    def __call__(self):
        """Evaluate: the outputs hold the function of the inputs' current values."""
        self.run()


def _view(array, name, size, writable=False):
    """A memoryview of ``array`` if it is ``size`` contiguous float64 values, else InputError."""
    view = memoryview(array)
    if (view.format != "d" or view.nbytes != 8 * size or not view.c_contiguous
            or (writable and view.readonly)):
        raise InputError(f"{name}: a buffer of format {view.format!r}, {view.nbytes} bytes"
                         f"{', read-only' if view.readonly else ''}; give {size} contiguous "
                         f"float64 values{' (writable)' if writable else ''}")
    return view


def _function(name, body, inputs, outputs):
    """A ``casadi.Function`` (SX) of ``body`` with named inputs and outputs."""
    symbols = [ca.SX.sym(argument, _SIZES[argument]) for argument in inputs]
    results = body(*symbols)
    results = list(results) if isinstance(results, tuple) else [results]
    return ca.Function(name, symbols, results, list(inputs), list(outputs))


# armdyn: functions
# armdyn: end

"""What differs between the Python targets JAX, PyTorch and CasADi: a small table each.

The printed program is the same Python text for every target (``t1 = jnp.cos(q[..., 0])``,
``torch.cos``, ``ca.cos`` on SX); only the names of the elementary functions, how an input's
entry is read, and the module around the functions (:mod:`armdyn.codegen.templates`:
imports, input checks, how arrays are built, the solver) change.
"""

from __future__ import annotations

from dataclasses import dataclass

from armdyn.errors import InputError


@dataclass(frozen=True)
class Target:
    """One Python framework the model can be printed for.

    Attributes:
        name: ``"jax"``, ``"torch"`` or ``"casadi"`` (``armdyn export --lang``).
        module: the package the written module imports (its only import).
        extra: armdyn's extra that installs it (``pip install 'armdyn[jax]'``).
        functions: SymEngine function name -> the framework's (``"cos"`` -> ``"jnp.cos"``);
            ``sign(0) = 0`` in each.
        entry: how entry ``i`` of an input array is read (``{array}``, ``{i}``): the last
            axis of a batch for arrays, an element of an SX column for CasADi.
        template: the module file in ``armdyn/codegen/templates/`` the functions go into.
        prefix: what the printed functions' names start with: CasADi's are private Python
            functions of SX, wrapped into ``casadi.Function`` objects of the public names.
        parameter_default: the default of a parametric model's ``p`` (`` = None``: the
            nominal values) or nothing (CasADi: ``p`` is a Function input).
        solver: which solver forward dynamics uses without the articulated-body program,
            in words (for the docstrings).
        barrier_every: statements between the template's ``_barrier`` lines (0: none), which
            keep XLA from fusing the whole program into one loop that recomputes every shared
            value in each of its uses (:mod:`armdyn.codegen.python_program`).
        recursion: M and τ of a serial chain without parameters are the template's
            recursion over the bodies (:mod:`armdyn.codegen.python_recursion`), not the
            printed programs.
    """

    name: str
    module: str
    extra: str
    functions: dict
    entry: str
    template: str
    prefix: str = ""
    parameter_default: str = " = None"
    solver: str = ""
    barrier_every: int = 0
    recursion: bool = False


TARGETS = {
    "jax": Target("jax", "jax", "jax",
                  {"cos": "jnp.cos", "sin": "jnp.sin", "tan": "jnp.tan", "sign": "jnp.sign"},
                  "{array}[..., {i}]", "jax_module.py",
                  solver="jax.numpy.linalg.solve (LU with partial pivoting)",
                  # measured on Panda's M and τ, jit(vmap), N = 10⁴: 10 ms a state without
                  # barriers; every 10, 25, 60, 150 statements: τ 8.0, 7.9, 10.7, 23 µs (the
                  # template's _barrier says what else was tried)
                  barrier_every=25, recursion=True),
    "torch": Target("torch", "torch", "torch",
                    {"cos": "torch.cos", "sin": "torch.sin", "tan": "torch.tan",
                     "sign": "torch.sign"},
                    "{array}[..., {i}]", "torch_module.py",
                    solver="torch.linalg.solve (LU with partial pivoting)"),
    "casadi": Target("casadi", "casadi", "casadi",
                     {"cos": "ca.cos", "sin": "ca.sin", "tan": "ca.tan", "sign": "ca.sign"},
                     "{array}[{i}]", "casadi_module.py", prefix="_", parameter_default="",
                     solver="casadi.solve (symbolic QR of SX)"),
}


def target(name: str) -> Target:
    """The :class:`Target` of a name.

    Raises:
        InputError: not one of :data:`TARGETS`.
    """
    try:
        return TARGETS[name]
    except (KeyError, TypeError):
        raise InputError(f"lang={name!r}: not a Python target; give one of "
                         f"{', '.join(TARGETS)}") from None

"""``dyn.to_jax(values="compiled")``, ``dyn.to_torch(values="compiled")``: values from the host.

The functions of the framework's module (:mod:`armdyn.compiled.python_export`, "the
program") are replaced by functions whose values come from armdyn's compiled model (its
C batch, or whatever backend it has: :class:`~armdyn.compiled.host_kernels.HostKernels`),
one kernel call per batch, and whose derivatives are the framework's autodiff of the program:

- JAX: ``jax.experimental.buffer_callback`` (the kernel writes into XLA's output buffer;
  ``jax.pure_callback`` off CPU or where JAX has no such thing), with
  ``vmap_method="expand_dims"`` (a ``vmap`` calls the kernel once on the whole batch),
  inside ``jax.custom_jvp``, whose rule is ``jax.jvp`` of the program; ``grad``, ``jacfwd``,
  ``jacrev``, ``hessian`` and ``vmap`` of them go through the program.
- PyTorch: one ``torch.library.custom_op`` per function and model (its CPU implementation
  on NumPy views of the tensors; ``register_fake`` for ``torch.compile``, ``register_autograd``
  whose backward is ``torch.func.vjp`` of the program, ``register_vmap`` for ``torch.func``).
  Tensors on another device, or of a dtype other than float32 and float64, take the program.

The frame functions (``placement``, ``jacobian``, ...; ``frames=``) keep the program.
"""

from __future__ import annotations

import functools
import importlib
import re
import threading
import types

import numpy as np

from armdyn.compiled.host_kernels import HostKernels
from armdyn.errors import InputError

# values= of to_jax/to_torch: what each means, for the message of a wrong one.
VALUES = {"program": "the framework's own program (any device, jax.export)",
          "compiled": "the values from armdyn's compiled model, on the host"}

# (request key) -> {name: torch op}: each op is registered once per process.
_torch_ops: dict[str, dict] = {}
_lock = threading.Lock()


def check_values(values: str) -> str:
    """``values`` if it is one of :data:`VALUES`.

    Raises:
        InputError: another value.
    """
    if values not in VALUES:
        raise InputError(f"values={values!r}: give one of " + "; ".join(
            f"{name!r} ({meaning})" for name, meaning in VALUES.items()))
    return values


def hosted(model, program: types.ModuleType, lang: str) -> types.ModuleType:
    """The module ``program`` with its model functions' values from ``model`` (see above).

    Args:
        model: the compiled model the program was generated from.
        program: the module of :func:`armdyn.compiled.python_export.namespace`.
        lang: ``"jax"`` or ``"torch"``.
    """
    host = HostKernels(model)
    module = types.ModuleType(program.__name__ + "_compiled_values")
    module.__dict__.update({k: v for k, v in vars(program).items() if k != "__name__"})
    module.__doc__ = program.__doc__
    setattr(module, "VALUES", "compiled")
    setattr(module, "program", program)  # the functions of values="program"
    make = _jax_function if lang == "jax" else _torch_functions(model, host, program)
    for name in host.names:
        if hasattr(program, name):
            setattr(module, name, make(host, program, name))
    return module


def _wrapper(host: HostKernels, program, name: str, call):
    """A function of the program's signature for ``name`` (``p=None`` last), calling ``call``."""
    names = host.inputs(name)
    parametric = bool(host.count)
    arguments = ", ".join(names) + (", p" if parametric else "")
    text = (f"def {name}({', '.join(names)}{', p=None' if parametric else ''}):\n"
            f"    return _call({arguments})\n")
    scope: dict = {"_call": call}
    exec(compile(text, f"<armdyn {name} from the compiled model>", "exec"), scope)  # noqa: S102
    function = scope[name]
    function.__doc__ = (f"{getattr(program, name).__doc__}\n\nValues from armdyn's compiled "
                        "model on the host (float64, then cast to the inputs' dtype); "
                        "derivatives by autodiff of the program (module.program).")
    return function


def _inputs(program, host: HostKernels, name: str, arguments: tuple) -> list:
    """The states checked as the program checks them, and ``p`` (None: nominal) last.

    ``p`` of shape (k,) gets a 1 for each batch axis of the states: the callbacks broadcast
    it like them (a ``vmap`` over ``p`` alone then pairs each set with every state).
    """
    names = host.inputs(name)
    states = program._states(**dict(zip(names, arguments)))
    if host.count:
        like = states[0]
        p = program._parameters(arguments[-1], like)
        if p.ndim == 1 and like.ndim > 1:
            p = p.reshape((1,) * (like.ndim - 1) + (host.count,))
        states.append(p)
    return states


def _jax_function(host: HostKernels, program, name: str):
    """``name`` for JAX: the compiled model's values, the program's jvp."""
    jax = importlib.import_module("jax")
    in_place = _buffer_callback()
    function = getattr(program, name)
    shape, blocks = host.shape(name), host.blocks(name)

    def values(*arrays):
        like = arrays[0]
        batch = tuple(like.shape[:-1])  # p's, if batched, is the same (or 1s)
        host.kernel(name)  # loaded here, outside XLA: a build error is raised as such
        result = jax.ShapeDtypeStruct(batch + shape, like.dtype)
        dtype = np.dtype(like.dtype)
        if in_place is None or jax.default_backend() != "cpu":  # a GPU's buffers: not NumPy's
            out = jax.pure_callback(functools.partial(host.evaluate, name, dtype), result,
                                    *arrays, vmap_method="expand_dims")
        else:
            def evaluate(context, out, *inputs):  # into XLA's buffer
                host.evaluate(name, dtype, *inputs, out=np.asarray(out))

            out = in_place(evaluate, result, vmap_method="expand_dims")(*arrays)
        return (out[..., 0, :, :], out[..., 1, :, :], out[..., 2, :, :]) if blocks else out

    core = jax.custom_jvp(values)

    def rule(primals, tangents):
        _, tangent = jax.jvp(lambda *a: function(*_program_arguments(a, host.count)),
                             primals, tangents)
        return core(*primals), tangent

    core.defjvp(rule)
    return _wrapper(host, program, name,
                    lambda *arguments: core(*_inputs(program, host, name, arguments)))


def _buffer_callback():
    """JAX's ``buffer_callback`` (experimental, JAX 0.7 on), or None.

    The callback writes into XLA's own output buffer, which saves ``pure_callback``'s copy of
    the result (UR5's M under jit(vmap) at 10⁴ states: 0.18 µs a state of CPU time instead of
    0.25; the C batch's 0.17).
    """
    try:  # optional: experimental in JAX, absent from older versions
        from jax.experimental.buffer_callback import buffer_callback
    except ImportError:  # pragma: no cover - this environment's JAX has it
        return None
    return buffer_callback


def _program_arguments(arrays: tuple, count: int) -> tuple:
    """The program's arguments from ours: ``p`` with its 1s for the batch axes dropped."""
    if not count or arrays[-1].ndim == 1:
        return arrays
    p = arrays[-1]
    if all(size == 1 for size in p.shape[:-1]) and p.shape[:-1] != arrays[0].shape[:-1]:
        p = p.reshape(count)
    return (*arrays[:-1], p)


def _torch_functions(model, host: HostKernels, program):
    """A maker of ``name`` for PyTorch (the model's ops registered on first use)."""
    torch = importlib.import_module("torch")
    key = model._request.key
    with _lock:
        ops = _torch_ops.setdefault(key, {})

    def make(host_: HostKernels, program_, name: str):
        with _lock:
            if name not in ops:
                ops[name] = _torch_op(torch, host, program, name, key, model.chain.robot_name)
        op = ops[name]
        function, blocks = getattr(program, name), host.blocks(name)

        def call(*arguments):
            inputs = _inputs(program, host, name, arguments)
            like = inputs[0]
            if (like.device.type != "cpu" or like.dtype not in (torch.float32, torch.float64)
                    or not _vmap_at_most(torch)):
                return function(*_program_arguments(tuple(inputs), host.count))
            out = op(*inputs)
            return (out[..., 0, :, :], out[..., 1, :, :], out[..., 2, :, :]) if blocks else out

        return _wrapper(host, program, name, call)

    return make


def _vmap_at_most(torch) -> bool:
    """Whether no torch.func transform but vmap is active.

    The ops' autograd is not functorch's: under ``torch.func.grad``, ``jacrev`` or ``jacfwd``
    the functions take the program.
    """
    if not torch._C._are_functorch_transforms_active():
        return True
    from torch._functorch.pyfunctorch import retrieve_all_functorch_interpreters  # private
    vmap = torch._C._functorch.TransformType.Vmap
    return all(level.key() == vmap for level in retrieve_all_functorch_interpreters())


def _torch_op(torch, host: HostKernels, program, name: str, key: str, robot: str):
    """The custom op of function ``name``: ``armdyn_<robot>_<key>::<name>``."""
    names = list(host.inputs(name)) + (["p"] if host.count else [])
    schema = "(" + ", ".join(f"Tensor {n}" for n in names) + ") -> Tensor"
    namespace = f"armdyn_{re.sub(r'[^0-9A-Za-z_]', '_', robot)}_{key[:16]}"
    shape, blocks = host.shape(name), host.blocks(name)
    function = getattr(program, name)

    def implementation(*tensors):
        dtype = tensors[0].dtype
        result = host.evaluate(name, np.float64, *(t.detach().numpy() for t in tensors))
        out = torch.from_numpy(result)  # the NumPy array's memory, no copy
        return out if dtype == torch.float64 else out.to(dtype)

    op = torch.library.custom_op(f"{namespace}::{name}", implementation, mutates_args=(),
                                 device_types="cpu", schema=schema)

    def fake(*tensors):
        batch = torch.broadcast_shapes(*(t.shape[:-1] for t in tensors))
        return tensors[0].new_empty(tuple(batch) + shape)

    op.register_fake(fake)

    def flat(*tensors):
        # Under torch.func.vmap the op sees the vmap rule's tensors, of batch axes 1 where
        # unbatched: broadcast as the implementation does (a view; autograd sums back).
        count = len(host.inputs(name))
        batch = tuple(torch.broadcast_shapes(*(t.shape[:-1] for t in tensors)))
        tensors = tuple(t.expand(batch + t.shape[-1:]) for t in tensors[:count]) + tuple(
            p if p.ndim == 1 or all(size == 1 for size in p.shape[:-1])
            else p.expand(batch + p.shape[-1:]) for p in tensors[count:])
        result = function(*_program_arguments(tensors, host.count))
        return torch.stack(result, dim=-3) if blocks else result

    def setup_context(ctx, inputs, output):
        ctx.save_for_backward(*inputs)

    def backward(ctx, grad):
        _, vjp = torch.func.vjp(flat, *ctx.saved_tensors)
        return vjp(grad)

    op.register_autograd(backward, setup_context=setup_context)

    def vmap_rule(info, in_dims, *tensors):
        moved = [t.unsqueeze(0) if d is None else t.movedim(d, 0)
                 for t, d in zip(tensors, in_dims)]
        return op(*moved), 0

    op.register_vmap(vmap_rule)
    host.kernel(name)  # loaded now: a build error is raised here, not inside an op
    return op


__all__ = ["VALUES", "check_values", "hosted"]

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
  whose backward is ``torch.func.vjp`` of the program, ``register_vmap`` for ``torch.func``);
  an eager call that needs no gradient runs the implementation without the op's dispatch.
  Tensors on another device, or of a dtype other than float32 and float64, and the
  ``torch.func`` transforms but ``vmap``, take the program.

The frame functions (``placement``, ``jacobian``, ..., ``com``; ``frames=``) take their values
from the model's frame methods (``dyn.placement`` ...) on the states' rows, the same way.
"""

from __future__ import annotations

import functools
import importlib
import re
import threading
import types
from collections.abc import Callable
from typing import NamedTuple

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


class Spec(NamedTuple):
    """One function whose values come from the host.

    Attributes:
        label: its name (a frame function's: frame, kind and reference), for the op's name.
        inputs: the names of its state arguments (``p`` last when the model has parameters).
        shape: its result's shape for one state (three blocks: (3, n, n)).
        blocks: whether it returns the three blocks of its result's axis -3.
        program: the program's function of the same arguments.
        evaluate: ``evaluate(dtype, *arrays, out=None)`` on NumPy arrays (the host's).
        prepare: loads the kernels before a trace uses them (a build error is raised there).
    """

    label: str
    inputs: tuple
    shape: tuple
    blocks: bool
    program: Callable
    evaluate: Callable
    prepare: Callable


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
    core = _jax_core if lang == "jax" else _torch_maker(model)
    for name in host.names:
        if hasattr(program, name):
            spec = Spec(name, host.inputs(name), host.shape(name), host.blocks(name),
                        getattr(program, name), functools.partial(host.evaluate, name),
                        functools.partial(host.kernel, name))
            setattr(module, name, _function(name, spec, core(spec, host.count), program,
                                            host.count, getattr(program, name).__doc__))
    if getattr(program, "FRAME_FUNCTIONS", None):
        _frames(module, program, host, core)
    return module


# A frame quantity's state arguments and result shape for one state (n: the joints).
_FRAME_KINDS = {"placement": (("q",), lambda n: (4, 4)), "jacobian": (("q",), lambda n: (6, n)),
                "velocity": (("q", "dq"), lambda n: (6,)),
                "acceleration": (("q", "dq", "ddq"), lambda n: (6,)),
                "classical": (("q", "dq", "ddq"), lambda n: (6,)),
                "jacobian_dot": (("q", "dq"), lambda n: (6, n)),
                "com": (("q",), lambda n: (3,)), "com_jacobian": (("q",), lambda n: (3, n))}

# The public frame functions, as the program's (armdyn.codegen.python_frames), on the
# hosted frame_function; @P@ is ", p=None" for a parametric model, @PASS@ ", p".
_FRAME_PUBLIC = """
def placement(q, frame@P@):
    return frame_function(frame, "placement")(q@PASS@)


def jacobian(q, frame, reference="local_world_aligned"@P@):
    return frame_function(frame, "jacobian", reference)(q@PASS@)


def velocity(q, dq, frame, reference="local_world_aligned"@P@):
    return frame_function(frame, "velocity", reference)(q, dq@PASS@)


def acceleration(q, dq, ddq, frame, reference="local_world_aligned", classical=True@P@):
    if classical is not True and classical is not False:  # the program's message
        return program_acceleration(q, dq, ddq, frame, reference, classical@PASS@)
    kind = "classical" if classical else "acceleration"
    return frame_function(frame, kind, reference)(q, dq, ddq@PASS@)


def jacobian_dot(q, dq, frame, reference="local_world_aligned"@P@):
    return frame_function(frame, "jacobian_dot", reference)(q, dq@PASS@)
"""


def _frames(module, program, host: HostKernels, core) -> None:
    """The frame functions of ``module`` with the host's values (``frames=`` of to_jax)."""
    table = {}
    for key, function in program.FRAME_FUNCTIONS.items():
        frame, kind, reference = key
        names, shape = _FRAME_KINDS[kind]
        label = "_".join(re.sub(r"\W", "_", part) for part in key if part)
        spec = Spec(label, names, shape(host.dof), False, function,
                    functools.partial(host.evaluate_frame, kind, frame, reference,
                                      shape(host.dof)), lambda: None)
        table[key] = _function(label, spec, core(spec, host.count), program, host.count,
                               function.__doc__)

    def frame_function(frame, kind, reference=None):
        program.frame_function(frame, kind, reference)  # its checks and messages
        return table[(frame, kind, None if kind == "placement" else reference)]

    frame_function.__doc__ = program.frame_function.__doc__
    parametric = bool(host.count)
    text = (_FRAME_PUBLIC.replace("@P@", ", p=None" if parametric else "")
            .replace("@PASS@", ", p" if parametric else ""))
    scope: dict = {"frame_function": frame_function,
                   "program_acceleration": program.acceleration}
    exec(compile(text, "<armdyn frame functions from the compiled model>", "exec"),  # noqa: S102
         scope)
    for name in ("placement", "jacobian", "velocity", "acceleration", "jacobian_dot"):
        scope[name].__doc__ = getattr(program, name).__doc__
        setattr(module, name, scope[name])
    setattr(module, "FRAME_FUNCTIONS", table)
    setattr(module, "frame_function", frame_function)
    for name in ("com", "com_jacobian"):
        if hasattr(program, name) and not parametric:
            names, shape = _FRAME_KINDS[name]
            spec = Spec(name, names, shape(host.dof), False, getattr(program, name),
                        functools.partial(host.evaluate_frame, name, None, None,
                                          shape(host.dof)), lambda: None)
            setattr(module, name, _function(name, spec, core(spec, host.count), program,
                                            host.count, getattr(program, name).__doc__))


def _function(name: str, spec: Spec, core: Callable, program, count: int, doc):
    """A function of the program's signature (``p=None`` last), calling ``core``."""
    names = spec.inputs
    arguments = ", ".join(names) + (", p" if count else "")
    text = (f"def {name}({', '.join(names)}{', p=None' if count else ''}):\n"
            f"    return _call({arguments})\n")

    def call(*values):
        return core(*_inputs(program, names, count, values))

    scope: dict = {"_call": call}
    exec(compile(text, f"<armdyn {name} from the compiled model>", "exec"), scope)  # noqa: S102
    function = scope[name]
    function.__doc__ = (f"{doc}\n\nValues from armdyn's compiled model on the host "
                        "(float64, then cast to the inputs' dtype); derivatives by autodiff of "
                        "the program (module.program).")
    return function


def _inputs(program, names: tuple, count: int, arguments: tuple) -> list:
    """The states checked as the program checks them, and ``p`` (None: nominal) last.

    ``p`` of shape (k,) gets a 1 for each batch axis of the states: the callbacks broadcast
    it like them (a ``vmap`` over ``p`` alone then pairs each set with every state).
    """
    states = program._states(**dict(zip(names, arguments)))
    if count:
        like = states[0]
        p = program._parameters(arguments[len(names)], like)
        if p.ndim == 1 and like.ndim > 1:
            p = p.reshape((1,) * (like.ndim - 1) + (count,))
        states.append(p)
    return states


def _jax_core(spec: Spec, count: int):
    """``spec`` for JAX, of checked arrays: the host's values, the program's jvp."""
    jax = importlib.import_module("jax")
    in_place = _buffer_callback()

    def values(*arrays):
        like = arrays[0]
        batch = tuple(like.shape[:-1])  # p's, if batched, is the same (or 1s)
        spec.prepare()
        result = jax.ShapeDtypeStruct(batch + spec.shape, like.dtype)
        dtype = np.dtype(like.dtype)
        if in_place is None or jax.default_backend() != "cpu":  # a GPU's buffers: not NumPy's
            out = jax.pure_callback(functools.partial(spec.evaluate, dtype), result,
                                    *arrays, vmap_method="expand_dims")
        else:
            def evaluate(context, out, *inputs):  # into XLA's buffer
                spec.evaluate(dtype, *inputs, out=np.asarray(out))

            out = in_place(evaluate, result, vmap_method="expand_dims")(*arrays)
        return (out[..., 0, :, :], out[..., 1, :, :], out[..., 2, :, :]) if spec.blocks else out

    core = jax.custom_jvp(values)

    def rule(primals, tangents):
        _, tangent = jax.jvp(lambda *a: spec.program(*_program_arguments(a, count)),
                             primals, tangents)
        return core(*primals), tangent

    core.defjvp(rule)
    return core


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


def _torch_maker(model):
    """A maker of a spec's PyTorch function (its op registered once per model and process)."""
    torch = importlib.import_module("torch")
    key = model._request.key
    namespace = f"armdyn_{re.sub(r'[^0-9A-Za-z_]', '_', model.chain.robot_name)}_{key[:16]}"
    with _lock:
        ops = _torch_ops.setdefault(key, {})

    def make(spec: Spec, count: int):
        with _lock:
            if spec.label not in ops:
                ops[spec.label] = _torch_op(torch, spec, count, namespace)
        op = ops[spec.label]

        def core(*inputs):
            like = inputs[0]
            if (like.device.type != "cpu" or like.dtype not in (torch.float32, torch.float64)
                    or not _vmap_at_most(torch)):
                return spec.program(*_program_arguments(tuple(inputs), count))
            if not (torch.compiler.is_compiling() or torch._C._are_functorch_transforms_active()
                    or torch.is_grad_enabled() and any(t.requires_grad for t in inputs)):
                out = _implementation(torch, spec, inputs)  # what the op does, less its dispatch
            else:
                out = op(*inputs)
            if spec.blocks:
                return out[..., 0, :, :], out[..., 1, :, :], out[..., 2, :, :]
            return out

        return core

    return make


def _vmap_at_most(torch) -> bool:
    """Whether no torch.func transform but vmap is active.

    The ops' autograd is not functorch's: under ``torch.func.grad``, ``jacrev`` or ``jacfwd``
    the functions take the program.
    """
    if not torch._C._are_functorch_transforms_active():
        return True
    try:  # optional: torch's private API (2.13 has it); without it, the program
        from torch._functorch.pyfunctorch import retrieve_all_functorch_interpreters
        vmap = torch._C._functorch.TransformType.Vmap
    except (ImportError, AttributeError):  # pragma: no cover - this environment's torch has it
        return False
    return all(level.key() == vmap for level in retrieve_all_functorch_interpreters())


def _implementation(torch, spec: Spec, tensors):
    """The op's CPU implementation: the host's values on NumPy views of the tensors."""
    dtype = tensors[0].dtype
    result = spec.evaluate(np.float64, *(t.detach().numpy() for t in tensors))
    out = torch.from_numpy(result)  # the NumPy array's memory, no copy
    return out if dtype == torch.float64 else out.to(dtype)


def _torch_op(torch, spec: Spec, count: int, namespace: str):
    """The custom op of ``spec``: ``<namespace>::<label>``."""
    names = list(spec.inputs) + (["p"] if count else [])
    schema = "(" + ", ".join(f"Tensor {n}" for n in names) + ") -> Tensor"

    def implementation(*tensors):
        return _implementation(torch, spec, tensors)

    op = torch.library.custom_op(f"{namespace}::{spec.label}", implementation,
                                 mutates_args=(), device_types="cpu", schema=schema)

    def fake(*tensors):
        batch = torch.broadcast_shapes(*(t.shape[:-1] for t in tensors))
        return tensors[0].new_empty(tuple(batch) + spec.shape)

    op.register_fake(fake)

    def flat(*tensors):
        # Under torch.func.vmap the op sees the vmap rule's tensors, of batch axes 1 where
        # unbatched: broadcast as the implementation does (a view; autograd sums back).
        states = len(spec.inputs)
        batch = tuple(torch.broadcast_shapes(*(t.shape[:-1] for t in tensors)))
        tensors = tuple(t.expand(batch + t.shape[-1:]) for t in tensors[:states]) + tuple(
            p if p.ndim == 1 or all(size == 1 for size in p.shape[:-1])
            else p.expand(batch + p.shape[-1:]) for p in tensors[states:])
        result = spec.program(*_program_arguments(tensors, count))
        return torch.stack(result, dim=-3) if spec.blocks else result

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
    spec.prepare()  # loaded now: a build error is raised here, not inside an op
    return op


__all__ = ["VALUES", "Spec", "check_values", "hosted"]

"""Frames in the JAX, PyTorch and CasADi exports: the kernels and the functions that pick them.

For each frame asked for (a URDF link), the programs the C frame kernels print
(:mod:`armdyn.compiled.frame_c`): :func:`armdyn.symbolic.frames.frame_expressions` for the
placement, the Jacobian, the velocity, the spatial and classical accelerations and J̇ in
Pinocchio's three references, and the O(n) recursion of
:func:`armdyn.symbolic.frame_drift.frame_drift` for the classical acceleration in world axes
(the drift of task-space control); :func:`armdyn.symbolic.frames.centre_of_mass` for the
centre of mass and its Jacobian. Each quantity is one
:class:`~armdyn.codegen.python_program.Kernel` (private, ``_f<k>_<kind>_<reference>``);
:func:`frame_functions` writes the public functions of the same signatures as the compiled
model's (``placement(q, frame)``, ``jacobian(q, frame, reference=...)``, ...), which look
the frame's kernel up in ``FRAME_FUNCTIONS``. A frame fixed to the world has a constant
placement and no motion.

A parametric model's frames are the programs of its compiled frames
(:func:`armdyn.symbolic.frames.parametric_frame_expressions`, as
:mod:`armdyn.compiled.frame_parametric`): the joint origins among the parameters move them,
and every frame function takes ``p`` last (``None``: the nominal values). It has no centre of
mass yet.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import symengine as se

from armdyn.chain import Chain, Frame, link_frames
from armdyn.codegen.python_program import Kernel
from armdyn.codegen.targets import Target
from armdyn.errors import FrameNotFoundError
from armdyn.symbolic.frame_drift import frame_drift
from armdyn.symbolic.frames import (
    REFERENCES,
    centre_of_mass,
    frame_expressions,
    parametric_frame_expressions,
)
from armdyn.symbolic.kinematics import _inputs
from armdyn.symbolic.program import Program

# kind -> (state arguments, what FrameExpressions holds it as, shape of n joints' result)
KINDS = {
    "placement": (("q",), "placement", lambda n: (4, 4)),
    "jacobian": (("q",), "jacobian", lambda n: (6, n)),
    "velocity": (("q", "dq"), "velocity", lambda n: (6,)),
    "acceleration": (("q", "dq", "ddq"), "acceleration", lambda n: (6,)),
    "classical": (("q", "dq", "ddq"), "classical", lambda n: (6,)),
    "jacobian_dot": (("q", "dq"), "jacobian_dot", lambda n: (6, n)),
}


@dataclass
class FrameSource:
    """What :func:`~armdyn.codegen.python_program.function_text` reads of a derivation."""

    chain: Chain
    program: Program
    q: list
    dq: list
    ddq: list
    cos_sin: dict = field(default_factory=dict)
    parameters: tuple = ()


def frame_source(chain: Chain, program: Program, q, dq, ddq, parameters=()) -> FrameSource:
    """The program's inputs as the printer reads them.

    ``c<i>``, ``s<i>``: cos, sin of q; ``parameters``: the symbols of ``p``'s entries, in
    order.
    """
    cos_sin = {i: (se.Symbol(f"c{i + 1}"), se.Symbol(f"s{i + 1}"))
               for i, joint in enumerate(chain.joints) if joint.is_revolute}
    return FrameSource(chain, program, list(q), list(dq), list(ddq), cos_sin, tuple(parameters))


def _flat(values) -> list:
    return [v for row in values for v in row] if isinstance(values[0], list) else list(values)


def frame_kernels(chain: Chain, names: list[str], space=None,
                  parameters=None) -> tuple[list, list]:
    """The kernels of the frames ``names`` and of the centre of mass, and their table.

    ``space``, ``parameters``: a parametric model's (its
    :class:`~armdyn.description.ParameterSpace` and
    :class:`~armdyn.description.ParameterMap`): every kernel takes ``p`` last, and there is
    no centre of mass.

    Returns ``[(source, Kernel)]`` of every quantity, and ``[(frame, kind, reference, kernel
    name)]`` for ``FRAME_FUNCTIONS``.

    Raises:
        FrameNotFoundError: a name that is not a link of the chain's URDF.
    """
    known = {frame.name: frame for frame in link_frames(chain)}
    parametric = bool(parameters)
    kernels, table = [], []
    for k, name in enumerate(dict.fromkeys(names)):
        frame = known.get(name) if isinstance(name, str) else None
        if frame is None:
            raise FrameNotFoundError(name, list(known))
        quantities = (_parametric_quantities(chain, frame, space, parameters) if parametric
                      else _quantities(chain, frame))
        for kind, reference, source, exprs in quantities:
            arguments, _, shape = KINDS[kind]
            arguments = (*arguments, "p") if parametric else arguments
            kernel = f"_f{k}_{kind}" + (f"_{reference}" if reference else "")
            kernels.append((source, Kernel(kernel, arguments,
                                           ((kind, shape(chain.dof), exprs),),
                                           f"{name}: {kind}" + (f" ({reference})" if reference
                                                                else "") + ".")))
            table.append((name, kind, reference, kernel))
    if parametric:
        return kernels, table
    model = centre_of_mass(chain)
    unused = [se.Symbol(f"unused{i}") for i in range(chain.dof)]
    source = frame_source(chain, model.program, model.q, unused, unused)
    n = chain.dof
    kernels.append((source, Kernel("com", ("q",), (("com", (3,), list(model.com)),),
                                   "The centre of mass of the moving bodies in the root frame, "
                                   "shape batch + (3,), m (Pinocchio's centerOfMass).")))
    kernels.append((source, Kernel("com_jacobian", ("q",),
                                   (("com_jacobian", (3, n), _flat(model.jacobian)),),
                                   "d com / dq, shape batch + (3, n) (Pinocchio's "
                                   "jacobianCenterOfMass).")))
    return kernels, table


def _fixed(chain: Chain, frame: Frame):
    """The quantities of a frame fixed to the world: a constant placement, no motion."""
    program = Program()
    q, dq, ddq, _ = _inputs(chain, program)
    source = frame_source(chain, program, q, dq, ddq)
    rows = [[*frame.rotation[i], frame.translation[i]] for i in range(3)] + [[0, 0, 0, 1]]
    yield "placement", None, source, [se.Float(float(v)) for row in rows for v in row]
    for kind in list(KINDS)[1:]:
        size = 1
        for extent in KINDS[kind][2](chain.dof):
            size *= extent
        for reference in REFERENCES:
            yield kind, reference, source, [se.Integer(0)] * size


def _parametric_quantities(chain: Chain, frame: Frame, space, parameters):
    """As :func:`_quantities`, with the parameters as symbols.

    The compiled parametric frames' programs: the classical acceleration in world axes is the
    derivative of the aligned velocity there, not the drift recursion.
    """
    if frame.body < 0:
        # the parameter space has no numbers of the joints between the root and the base
        # (armdyn.urdf.parameters): nothing moves these frames
        yield from _fixed(chain, frame)
        return
    exprs, symbols = parametric_frame_expressions(chain, space, parameters, frame)
    source = frame_source(chain, exprs.program, exprs.q, exprs.dq, exprs.ddq, symbols)
    yield "placement", None, source, _flat(exprs.placement)
    for kind in list(KINDS)[1:]:
        for reference in REFERENCES:
            yield kind, reference, source, _flat(getattr(exprs, KINDS[kind][1])[reference])


def _quantities(chain: Chain, frame: Frame):
    """``(kind, reference, source, flat expressions)`` of each quantity of one frame."""
    if frame.body < 0:  # fixed to the world: nothing moves
        yield from _fixed(chain, frame)
        return
    exprs = frame_expressions(chain, frame)
    source = frame_source(chain, exprs.program, exprs.q, exprs.dq, exprs.ddq)
    yield "placement", None, source, _flat(exprs.placement)
    for kind in list(KINDS)[1:]:
        for reference in REFERENCES:
            if kind == "classical" and reference == "local_world_aligned":
                # the drift of task-space control by its O(n) recursion, as the C kernel
                drift = frame_drift(chain, frame)
                yield kind, reference, frame_source(chain, drift.program, drift.q, drift.dq,
                                               drift.ddq), list(drift.classical)
            else:
                yield kind, reference, source, _flat(getattr(exprs, KINDS[kind][1])[reference])


def frame_functions(chosen: Target, table: list, casadi_functions: bool,
                    parametric: bool = False) -> str:
    """``FRAMES``, ``FRAME_FUNCTIONS`` and the public frame functions (see the module).

    ``parametric``: each takes ``p`` last (``None``: NOMINAL) and there is no centre of mass.
    """
    f = chosen.prefix
    lines = [f"FRAMES: tuple = {tuple(dict.fromkeys(name for name, *_ in table))!r}",
             f"REFERENCES: tuple = {REFERENCES!r}"]
    if casadi_functions:  # the Functions of the printed bodies, named after frame and kind
        lines.append("FRAME_FUNCTIONS = {")
        for name, kind, reference, kernel in table:
            arguments = (*KINDS[kind][0], "p") if parametric else KINDS[kind][0]
            label = "_".join(part for part in (_identifier(name), kind, reference) if part)
            lines.append(f"    ({name!r}, {kind!r}, {reference!r}): _function({label!r}, "
                         f"{f}{kernel}, {arguments!r}, ({kind!r},)),")
        lines.append("}")
        if not parametric:
            lines += [f"com = _function('com', {f}com, ('q',), ('com',))",
                      f"com_jacobian = _function('com_jacobian', {f}com_jacobian, ('q',), "
                      "('com_jacobian',))"]
    else:
        lines.append("FRAME_FUNCTIONS = {")
        lines += [f"    ({name!r}, {kind!r}, {reference!r}): {kernel},"
                  for name, kind, reference, kernel in table]
        lines.append("}")
    if not parametric:
        return "\n".join(lines) + "\n" + _PUBLIC.replace("@P@", "").replace("@PASS@", "")
    # CasADi's Functions take p as an input: None stands for NOMINAL here
    passed = ", NOMINAL if p is None else p" if casadi_functions else ", p"
    return ("\n".join(lines) + "\n"
            + _PUBLIC.replace("@P@", ", p=None").replace("@PASS@", passed))


def _identifier(text: str) -> str:
    import re

    return re.sub(r"\W", "_", text).strip("_") or "frame"


_PUBLIC = '''

def frame_function(frame, kind, reference=None):
    """The function of one quantity of a frame: FRAME_FUNCTIONS[(frame, kind, reference)].

    kind: "placement" (reference None), "jacobian", "velocity", "acceleration" (spatial),
    "classical" or "jacobian_dot"; reference: one of REFERENCES.
    """
    if frame not in FRAMES:
        raise InputError(f"frame={frame!r}: not a frame of this module; give one of "
                         f"{', '.join(FRAMES)}")
    if kind != "placement" and reference not in REFERENCES:
        raise InputError(f"reference={reference!r}: not a reference frame; give one of "
                         f"{', '.join(REFERENCES)}")
    try:
        return FRAME_FUNCTIONS[(frame, kind, None if kind == "placement" else reference)]
    except KeyError:
        raise InputError(f"kind={kind!r}: give placement, jacobian, velocity, acceleration, "
                         "classical or jacobian_dot") from None


def placement(q, frame@P@):
    """The frame's [[R, p], [0, 1]] in the root frame, shape batch + (4, 4), p in m."""
    return frame_function(frame, "placement")(q@PASS@)


def jacobian(q, frame, reference="local_world_aligned"@P@):
    """The frame's Jacobian, rows [linear; angular], shape batch + (6, n), as Pinocchio's
    getFrameJacobian in reference "local_world_aligned", "world" or "local"."""
    return frame_function(frame, "jacobian", reference)(q@PASS@)


def velocity(q, dq, frame, reference="local_world_aligned"@P@):
    """The frame's velocity J dq, [linear (m/s); angular (rad/s)], shape batch + (6,)."""
    return frame_function(frame, "velocity", reference)(q, dq@PASS@)


def acceleration(q, dq, ddq, frame, reference="local_world_aligned", classical=True@P@):
    """The frame's acceleration J ddq + dJ/dt dq, shape batch + (6,): classical (True, as
    Pinocchio's getFrameClassicalAcceleration) or spatial (False, getFrameAcceleration)."""
    if classical is not True and classical is not False:
        raise InputError(f"classical={classical!r}: give True (classical) or False (spatial)")
    kind = "classical" if classical else "acceleration"
    return frame_function(frame, kind, reference)(q, dq, ddq@PASS@)


def jacobian_dot(q, dq, frame, reference="local_world_aligned"@P@):
    """The Jacobian's time variation dJ/dt, shape batch + (6, n), as Pinocchio's
    getFrameJacobianTimeVariation."""
    return frame_function(frame, "jacobian_dot", reference)(q, dq@PASS@)
'''

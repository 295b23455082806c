"""``check``: an arm now against its snapshot: did M, C, g, τ change, and why.

:func:`check_snapshot` evaluates the arm as it is now at the recorded states and compares
both armdyn's and Pinocchio's values with the recorded ones, state by state, with the rule of
:mod:`armdyn.checks.comparison`: a state passes when ``max|now − recorded| <= atol + rtol ·
max|recorded|`` (defaults rtol 1e-9, atol 1e-10: the recorded values are exact doubles, so
only round-off of another machine's libm or of another backend has to fit in). The result
names the quantities and joints that changed and by how much, and what changed in the chain
per link (mass, centre of mass, inertia, geometry). Whether armdyn's values, Pinocchio's or
both changed tells a change of the URDF from a change of one library.

The check passes on the dynamics alone: a change of the URDF that does not change M, C, g, τ
at the recorded states (an inertia entry about an axis a planar arm never turns about, a
comment) is reported but passes.

A parametric model's snapshot (``inputs.parameters``) is checked with the same parameters,
rebuilt from the record (names: from the URDF as it is now; a file: from the recorded
expressions and nominal values), or with the ``parameters`` given; one line says when those
differ from the recorded ones.

The result objects are :mod:`armdyn.checks.check_result`'s, the chain's differences
:mod:`armdyn.checks.model_changes`'.
"""

from __future__ import annotations

import functools
import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from armdyn.arm import Arm, JointTermsChoice, Model, Parameters
from armdyn.checks.check_result import (
    CHECK_SCHEMA,
    CheckResult,
    ModelChange,
    QuantityCheck,
    quantity_check,
)
from armdyn.checks.model_changes import joint_list_change, model_changes, renamed_joints
from armdyn.checks.snapshot import (
    FRAME_QUANTITIES,
    SNAPSHOT_QUANTITIES,
    SOURCES,
    Recorded,
    check_nominal,
    evaluate,
    find_snapshot,
    library_versions,
    load_snapshot,
    parameter_map_of,
    parameter_record,
    read_document,
)
from armdyn.checks.validate import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    check_tolerances,
    frame_labels,
    frame_values,
)
from armdyn.compiled.floating_state import coordinates
from armdyn.description import JointTerms, ParameterMap
from armdyn.errors import (
    ChainSelectionError,
    InputError,
    ParameterWarning,
    SnapshotError,
    URDFError,
    one_line,
)
from armdyn.loading import load_urdf

__all__ = ["CHECK_SCHEMA", "CheckResult", "ModelChange", "QuantityCheck", "check_snapshot",
           "check_urdf", "model_changes", "quantity_check", "rewrite_call"]



def rewrite_call(urdf: str | os.PathLike[str], snapshot: str | os.PathLike[str] | None = None,
                 base: str | None = None, tip: str | None = None,
                 xacro_args: dict[str, str] | None = None, parameters: str | None = None,
                 joint_terms: str | None = None, joint_terms_file: str | None = None,
                 frames: str | None = None, allow_nonphysical: bool = False,
                 root_joint: str | None = None) -> str:
    """The Python call that (re)writes ``snapshot`` of the same chain, for messages.

    It repeats ``base``, ``tip``, ``xacro_args``, ``parameters``, ``joint_terms``,
    ``joint_terms_file``, ``frames``, ``allow_nonphysical`` and ``root_joint``
    (``None``/``False``: left out; the last five are passed by keyword, and only when the
    snapshot has them);
    ``snapshot`` ``None`` is the default file next to the URDF. This is the default
    ``rewrite`` of :func:`check_urdf`; the command line and the pytest plugin pass a function
    of the same arguments that says it in their own words.
    """
    arguments = [repr(str(urdf))] + [repr(str(snapshot))] * (snapshot is not None)
    for name, value in (("base", base), ("tip", tip)):
        if value is not None:
            arguments.append(f"{name}={value!r}")
    if xacro_args:
        arguments.append(f"xacro_args={dict(xacro_args)!r}")
    for name, value in (("parameters", parameters or None), ("joint_terms", joint_terms or None),
                        ("joint_terms_file", joint_terms_file or None),
                        ("frames", frames or None)):
        if value is not None:
            arguments.append(f"{name}={value!r}")
    if allow_nonphysical:
        arguments.append("allow_nonphysical=True")
    if root_joint:
        arguments.append(f"root_joint={root_joint!r}")
    return f"armdyn.checks.snapshot_urdf({', '.join(arguments)})"


# (urdf, snapshot, base, tip, xacro_args, parameters[, joint_terms=, joint_terms_file=,
# frames=]) -> how to (re)write that snapshot.
Rewrite = Callable[..., str]

def _describe(record: dict | None) -> str:
    """A parameter record in a few words: how many, the first names, the file."""
    if not record:
        return "none"
    names = record["names"]
    text = f"{len(names)} ({', '.join(names[:4])}{', ...' if len(names) > 4 else ''})"
    if "file" in record:
        text += f" from {record['file']} (sha256 {record['file_sha256'][:12]}...)"
    return text


def _parameters_now(arm: Arm, recorded: dict | None, parameters: Parameters
                    ) -> tuple[ParameterMap | None, dict | None, str | None]:
    """``(map, record, change)``: the parameters checked, their record, the one-line change."""
    if parameters:
        with warnings.catch_warnings():  # nominal values not the URDF's: a change line below
            warnings.simplefilter("ignore", ParameterWarning)
            chosen = arm.parameter_map(parameters)
        now = parameter_record(chosen)
    elif recorded and "file" not in recorded:  # names: nominal values from the URDF now
        try:
            chosen = arm.parameter_map(list(recorded["names"]))
        except InputError as exc:  # renamed links or joints: the plain model is checked
            return None, None, (f"the snapshot's parameters {_describe(recorded)} are not all "
                                f"this URDF's ({exc}); checked without parameters")
        now = parameter_record(chosen)
    elif recorded:
        chosen, now = parameter_map_of(recorded), recorded
    else:
        return None, None, None
    keys = ("names", "file_sha256", "expressions")
    change = None
    if (recorded is None) or any(now.get(k) != recorded.get(k) for k in keys):
        change = (f"parameters differ from the snapshot's: recorded {_describe(recorded)}; now "
                  f"{_describe(now)}")
    try:
        check_nominal(arm, chosen)
    except InputError as exc:
        change = (change + "; " if change else "") + str(exc)
    return chosen, now, change


def check_snapshot(arm: Arm, snapshot: dict | str | os.PathLike[str],
                   rtol: float | None = None, atol: float | None = None,
                   backend: str | None = None, dynamics: Model | None = None,
                   snapshot_path: str | None = None, parameters: Parameters = None,
                   xacro_args: dict | None = None, rewrite: Rewrite | None = None,
                   joint_terms: JointTermsChoice = None) -> CheckResult:
    """Compare the arm now with a snapshot, at the snapshot's states.

    Args:
        arm: from :func:`armdyn.load_urdf`.
        snapshot: a snapshot document (:func:`make_snapshot`, :func:`load_snapshot`) or the
            path of a snapshot file.
        rtol, atol: a state passes when ``max|now - recorded| <= atol + rtol *
            max|recorded|``; defaults those of :mod:`armdyn.validate` (1e-9, 1e-10).
        backend: compiled backend of armdyn's values now.
        dynamics: compiled model to check (default ``arm.dynamics(backend)``); tests pass a
            deliberately wrong one.
        snapshot_path: how to name the snapshot in messages (default its path, or
            ``"<snapshot>"`` for a document).
        parameters: the parametric model to check (as for :meth:`armdyn.Arm.dynamics`);
            default the snapshot's (``inputs.parameters``), none for a plain snapshot.
        xacro_args: the arguments the arm's ``.xacro`` was expanded with (default the
            snapshot's).
        rewrite: how messages say to rewrite the snapshot (default :func:`rewrite_call`).
        joint_terms: the joint terms of the model checked (as for
            :meth:`armdyn.Arm.dynamics`); default the kinds the snapshot records
            (``inputs.joint_terms``), their values taken from the URDF now and the joint-terms
            file loaded with ``arm``.

    Raises:
        SnapshotError: the snapshot is unusable (see :func:`load_snapshot`).
        InputError: the snapshot records armature and ``arm`` was loaded without a
            joint-terms file.
    """
    rtol = DEFAULT_RTOL if rtol is None else rtol
    atol = DEFAULT_ATOL if atol is None else atol
    check_tolerances(rtol, atol)
    if isinstance(snapshot, (str, os.PathLike)):
        snapshot_path = snapshot_path or str(snapshot)
        snapshot = load_snapshot(snapshot)
    name = snapshot_path or "<snapshot>"
    recorded = read_document(snapshot, name)
    names = list(arm.joint_names)
    chosen, record, change = _parameters_now(arm, recorded.inputs.get("parameters"), parameters)
    given = None
    if chosen is not None:
        given = (_given(parameters) or (record or {}).get("file")
                 or ",".join(chosen.inputs))
    kinds = list(recorded.inputs.get("joint_terms", {}))
    if joint_terms is None and "armature" in kinds and not arm.file_joint_terms:
        raise InputError(one_line(
            f"{name}: records the armature of its joints, which URDF has no tag for; load "
            f"{arm.source} with the joint-terms file the snapshot was made with"))
    terms = arm.joint_terms(joint_terms if joint_terms is not None else kinds) or None
    rewrite = rewrite or rewrite_call
    if terms:  # only then by keyword: a rewrite of six arguments still serves the rest
        rewrite = functools.partial(rewrite, joint_terms=",".join(terms.kinds))
    if getattr(arm, "allow_nonphysical", False):
        rewrite = functools.partial(rewrite, allow_nonphysical=True)
    if arm.chain.floating:  # the same: only for a floating base
        rewrite = functools.partial(rewrite, root_joint=arm.chain.root_joint)
    if recorded.inputs.get("frames"):  # the same: only for a snapshot with frames
        rewrite = functools.partial(rewrite, frames=",".join(recorded.inputs["frames"]))
    arguments = dict(recorded.inputs["xacro_args"] if xacro_args is None else xacro_args)
    base, tip = arm.chain.base, arm.chain.tip
    changes, structure, quantities = _compared(arm, recorded, rtol, atol, backend, dynamics,
                                               chosen, terms)
    return CheckResult(
        source=arm.source, snapshot=name, robot=arm.chain.robot_name, joint_names=names,
        recorded_joint_names=list(recorded.joint_names), urdf_sha256=arm.urdf_sha256,
        recorded_urdf_sha256=recorded.inputs["urdf_sha256"],
        states=int(recorded.states["q"].shape[0]), rtol=rtol, atol=atol,
        quantities=quantities, changes=changes, structure=structure,
        versions=library_versions(arm), recorded_versions=recorded.versions,
        xacro_args=arguments, base=base, tip=tip, parameters=record, parameter_change=change,
        rewrite=rewrite(arm.source, name, base or None,
                        (tip if arm.chain.is_serial else None) or None, arguments, given))


def _given(parameters: Parameters) -> str | None:
    """Parameters as a rewrite names them: the file, or the names comma-separated."""
    if not parameters:
        return None
    if isinstance(parameters, (str, os.PathLike)):
        return str(parameters)
    if isinstance(parameters, ParameterMap):
        return ",".join(parameters.inputs)
    return ",".join(parameters)


def _compared(arm: Arm, recorded: Recorded, rtol: float, atol: float, backend: str | None,
              dynamics: Model | None, chosen: ParameterMap | None,
              terms: JointTerms | None = None
              ) -> tuple[tuple[ModelChange, ...], str | None, tuple[QuantityCheck, ...]]:
    """``(changes, structure, quantities)``: the arm now against the recorded chain and values.

    The values are compared only when the joints are the same (or only renamed).
    """
    names = list(arm.joint_names)
    if arm.chain.root_joint != recorded.root_joint:  # states of another length
        structure = (f"the root joint changed: recorded '{recorded.root_joint}'; now "
                     f"'{arm.chain.root_joint}' (values cannot be compared)")
        return (), structure, ()
    changes = tuple(model_changes(arm.chain, recorded.chain, rtol, atol))
    if names != recorded.joint_names:
        renames = renamed_joints(arm.chain, recorded.chain, rtol, atol)
        if renames is None:
            structure = ("the chain's joints changed: recorded "
                         f"{', '.join(recorded.joint_names)}; now {', '.join(names)} "
                         "(values cannot be compared)")
            return (joint_list_change(recorded.joint_names, names), *changes), structure, ()
        changes = tuple(renames)  # the chains are the same but for these names
    from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.1 s)

    dynamics = dynamics if dynamics is not None else arm.dynamics(
        backend, parameters=chosen, joint_terms=terms)
    values = evaluate(arm, recorded.states, dynamics, PinocchioReference(arm, joint_terms=terms))
    rows = coordinates(arm.chain.root_joint, names)  # a floating base: its v entries first
    quantities = tuple(
        quantity_check(quantity, source, values[source][quantity],
                       recorded.values[source][quantity], rows, rtol, atol)
        for quantity in SNAPSHOT_QUANTITIES for source in SOURCES)
    return changes, None, quantities + _frames_compared(arm, recorded, dynamics, rtol, atol)


def _frames_compared(arm: Arm, recorded: Recorded, dynamics: Model, rtol: float,
                     atol: float) -> tuple[QuantityCheck, ...]:
    """The frames a snapshot records (``inputs.frames``), now against it, per quantity.

    A recorded frame the URDF no longer has fails (all its quantities, as not finite now).
    """
    frames = list(recorded.inputs.get("frames", []))
    if not frames:
        return ()
    known = set(arm.frames)
    present = [frame for frame in frames if frame in known]
    now = frame_values(arm, dynamics, present, recorded.states) if present else {}
    labels = frame_labels(arm)
    checks = []
    for frame in frames:
        for quantity in FRAME_QUANTITIES:
            for source in SOURCES:
                old = recorded.frames[source][frame][quantity]
                new = now[source][frame][quantity] if frame in known else np.full_like(
                    old, np.nan)
                checks.append(quantity_check(f"{frame} {quantity}", source, new, old, labels,
                                             rtol, atol))
    return tuple(checks)


def check_urdf(urdf: str | os.PathLike, against: str | os.PathLike | None = None,
               base: str | None = None, tip: str | None = None, xacro_args: dict | None = None,
               rtol: float | None = None, atol: float | None = None,
               backend: str | None = None, parameters: Parameters = None,
               rewrite: Rewrite | None = None, joint_terms: JointTermsChoice = None,
               joint_terms_file: str | os.PathLike[str] | None = None, *,
               root_joint: str | None = None, allow_nonphysical: bool = False) -> CheckResult:
    """Load a URDF (or ``.xacro``) and check it against a snapshot.

    The snapshot defaults to :func:`armdyn.checks.snapshot.find_snapshot`. ``base``, ``tip``
    default to the snapshot's, and so does ``allow_nonphysical=True``; ``xacro_args`` are
    merged over the recorded ones.
    ``parameters``, ``joint_terms``: see :func:`check_snapshot`; ``joint_terms_file``,
    ``root_joint``, ``allow_nonphysical``: as for :func:`armdyn.load_urdf` (``root_joint``
    defaults to the snapshot's: ``inputs.root_joint``, ``"fixed"`` when absent).
    ``rewrite(urdf, snapshot, base, tip, xacro_args, parameters)`` says how to (re)write a
    snapshot in messages (default :func:`rewrite_call`, the Python call; ``snapshot``
    ``None``: the default file); with joint terms it is also passed ``joint_terms=`` and
    ``joint_terms_file=``.

    Raises:
        SnapshotError: the snapshot cannot be used (the hint is the command that rewrites it).
        InputError: the snapshot's chain is not one of this URDF (another robot's snapshot).
    """
    rewrite = rewrite or rewrite_call
    path = Path(against) if against is not None else find_snapshot(urdf)
    given = _given(parameters)
    try:
        document = load_snapshot(path, _PENDING)
    except SnapshotError as exc:  # the hint's command, worked out only now that it is needed
        recorded = _recorded_inputs(path)
        root = root_joint if root_joint is not None else recorded.get("root_joint")
        floating = isinstance(root, str) and root != "fixed"  # the command repeats it
        command = _working_command(functools.partial(rewrite, root_joint=root) if floating
                                   else rewrite, urdf, path, base, tip, xacro_args, given,
                                   recorded)
        raise SnapshotError(exc.path, exc.problem,
                            exc.valid.replace(_PENDING, command)) from exc
    inputs = document["inputs"]
    # Recorded with non-physical inertias allowed: checked so too, as base and tip default.
    allow_nonphysical = allow_nonphysical or inputs.get("allow_nonphysical") is True
    if root_joint is None:
        root_joint = inputs.get("root_joint", "fixed")
    arguments = {**inputs["xacro_args"], **{str(k): str(v) for k, v in (xacro_args or {}).items()}}
    try:
        recorded_tips = inputs.get("tips") if tip is None else None  # a tree's end links
        arm = load_urdf(urdf, base=base if base is not None else inputs["base"],
                        tip=tip if tip is not None or recorded_tips else inputs["tip"],
                        xacro_args=arguments or None, joint_terms_file=joint_terms_file,
                        tips=recorded_tips or None, root_joint=root_joint,
                        allow_nonphysical=allow_nonphysical)
    except ChainSelectionError as exc:
        if base is not None and tip is not None:
            raise
        raise _other_chain(path, document, urdf, exc, _working_command(
            rewrite, urdf, None, base, tip, xacro_args, given)) from exc
    if joint_terms_file:  # the check's rewrite repeats it
        rewrite = functools.partial(rewrite, joint_terms_file=str(joint_terms_file))
    return check_snapshot(arm, document, rtol=rtol, atol=atol, backend=backend,
                          snapshot_path=str(path), parameters=parameters, xacro_args=arguments,
                          rewrite=rewrite, joint_terms=joint_terms)


# Stands for the rewrite command in the hints of load_snapshot until check_urdf knows it.
_PENDING = "\x00armdyn snapshot command\x00"


def _recorded_inputs(path: str | os.PathLike[str]) -> dict:
    """The ``inputs`` block of an unusable snapshot, as far as it can still be read, or ``{}``.

    A truncated or edited file usually keeps its ``inputs`` (written first) whole: the JSON
    value after ``"inputs":`` is decoded on its own.
    """
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return {}
    start = text.find('"inputs"')
    colon = text.find(":", start) if start >= 0 else -1
    if colon < 0:
        return {}
    value = colon + 1
    while value < len(text) and text[value].isspace():
        value += 1
    try:
        inputs, _ = json.JSONDecoder().raw_decode(text, value)
    except ValueError:
        return {}
    return inputs if isinstance(inputs, dict) else {}


def _working_command(rewrite: Rewrite, urdf: str | os.PathLike[str],
                     snapshot: str | os.PathLike[str] | None, base: str | None,
                     tip: str | None, xacro_args: dict | None, parameters: str | None,
                     recorded: dict | None = None) -> str:
    """``rewrite``'s words for (re)writing ``snapshot``, with the inputs that make it work.

    Inputs not given (``None``) come from ``recorded`` (a snapshot's readable ``inputs``)
    when the URDF takes them; a URDF with several actuated paths and no tip known gets the
    gripper's hand the chain's error proposes, else the tip ``TIP`` and the tips to choose from.
    """
    recorded = recorded or {}

    def text(value: object) -> str | None:
        return value if isinstance(value, str) and value else None

    recorded_args = recorded.get("xacro_args")
    arguments = {**({str(k): str(v) for k, v in recorded_args.items()}
                    if isinstance(recorded_args, dict) else {}),
                 **{str(k): str(v) for k, v in (xacro_args or {}).items()}}
    if parameters is None and isinstance(recorded.get("parameters"), dict):
        record = recorded["parameters"]
        names = record.get("names")
        parameters = text(record.get("file")) or (",".join(map(str, names))
                                                  if isinstance(names, list) else None)
    choices = [(base if base is not None else text(recorded.get("base")),
                tip if tip is not None else text(recorded.get("tip"))), (base, tip)]
    choices = list(dict.fromkeys(choices))
    last = None
    for chosen_base, chosen_tip in choices:
        try:
            with warnings.catch_warnings():  # the URDF's warnings come with the command's run
                warnings.simplefilter("ignore")
                arm = load_urdf(urdf, base=chosen_base, tip=chosen_tip,
                                xacro_args=arguments or None)
            # A recorded base or tip that is the default anyway is left out of the command.
            if base is None and chosen_base == arm.chain.root:
                chosen_base = None
            if tip is None and chosen_tip is not None and chosen_tip == _default_tip(
                    urdf, chosen_base, arguments):
                chosen_tip = None
        except ChainSelectionError as exc:
            last = exc
            continue
        except URDFError as exc:  # the command will say what is wrong with the URDF itself
            missing = getattr(exc, "argument", None)  # a .xacro argument without a value
            if missing and missing not in arguments:
                arguments[missing] = "VALUE"
            break
        return rewrite(urdf, snapshot, chosen_base, chosen_tip, arguments, parameters)
    else:
        proposed, ends = getattr(last, "proposed", None), getattr(last, "choices", None)
        if proposed and tip is None:  # a gripper's hand, as the chain's own error proposes
            return rewrite(urdf, snapshot, base, proposed, arguments, parameters)
        if ends and tip is None:
            return (rewrite(urdf, snapshot, base, "TIP", arguments, parameters)
                    + f" (TIP: one of {', '.join(ends)})")
    return rewrite(urdf, snapshot, base, tip, arguments, parameters)


def _default_tip(urdf: str | os.PathLike[str], base: str | None,
                 arguments: dict[str, str]) -> str | None:
    """The tip :func:`load_urdf` picks without ``tip``, or ``None`` if it picks none."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return load_urdf(urdf, base=base, xacro_args=arguments or None).chain.tip
    except URDFError:
        return None


def _other_chain(path: str | os.PathLike[str], document: dict, urdf: str | os.PathLike[str],
                 exc: ChainSelectionError, command: str) -> InputError:
    """The error of a snapshot whose chain is not one of the URDF (another robot's snapshot)."""
    inputs = document["inputs"]
    where = f"{exc.element} '{exc.name}'" if exc.name is not None else exc.element
    return InputError(one_line(
        f"{path}: snapshot: records robot '{document.get('robot', '')}' (file {inputs['urdf']}, "
        f"chain {inputs['base']} -> {inputs['tip']}), not a chain of {urdf} ({where}: "
        f"{exc.problem}); give the snapshot of this URDF as against=, or write one: "
        f"{command}"))

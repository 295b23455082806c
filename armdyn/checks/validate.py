"""``validate``: armdyn's Lagrangian model against Pinocchio's recursive algorithms.

Pinocchio's model comes from :mod:`armdyn.checks.reference` (mapped by joint name), the states
from :mod:`armdyn.checks.states` and each quantity is compared state by state with the rule of
:mod:`armdyn.checks.comparison`: a state passes when ``err <= atol + rtol * max|ref|``, and NaN
never passes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from armdyn._provenance import versions
from armdyn.arm import Arm, JointTermsChoice, Model, Parameters
from armdyn.checks.comparison import compare_states
from armdyn.checks.parametric import parameter_references
from armdyn.checks.states import check_state_options, sample_states
from armdyn.checks.validation_report import JSON_SCHEMA, QuantityResult, ValidationReport
from armdyn.description import JointTerms, ParameterMap
from armdyn.errors import (
    ArmdynError,
    FrameNotFoundError,
    InputError,
    URDFInertiaError,
    one_line,
)

__all__ = ["DEFAULT_ATOL", "DEFAULT_RTOL", "DEFAULT_SAMPLES", "DEFAULT_SEED", "FORWARD",
           "JSON_SCHEMA", "QuantityResult", "REFERENCES", "VALIDATED", "VALIDATED_DERIVATIVES",
           "VALIDATED_FRAMES", "ValidationReport", "check_samples", "check_tolerances",
           "checked_frame_names",
           "explain_forward_dynamics", "frame_labels", "frame_results", "frame_values",
           "make_report", "quantity_result",
           "reference_values", "refuse_massless_joints", "validate"]

# Both sides are exact in double precision (measured here: agreement to ~1e-15 relative
# on UR5, Panda, xArm7), so 1e-9 leaves six orders of magnitude for round-off, including
# forward dynamics where M's condition number (up to ~1e4 on these arms) amplifies it,
# while a model error as small as a 1e-6 relative change of one mass is still caught.
DEFAULT_RTOL = 1e-9
# Floor for quantities that are zero at a state (C at dq = 0, g of a horizontal pendulum):
# round-off there is ~1e-15 times the model's scale (masses ~1-20 kg, lengths ~1 m).
DEFAULT_ATOL = 1e-10
DEFAULT_SAMPLES = 100
DEFAULT_SEED = 0

# What validation compares: the report's label (its JSON key) and the Pinocchio function.
VALIDATED = (
    ("M", "pinocchio.crba (upper triangle symmetrised)"),
    ("C", "pinocchio.computeCoriolisMatrix"),
    ("C·dq", "pinocchio.rnea(q, dq, 0) - computeGeneralizedGravity(q)"),
    ("g", "pinocchio.computeGeneralizedGravity"),
    ("tau", "pinocchio.rnea(q, dq, ddq)"),
    ("ddq", "pinocchio.aba(q, dq, tau)"),
)
# The analytical derivatives, validated with the rest for a model without parameters.
VALIDATED_DERIVATIVES = (
    ("∂τ/∂q", "pinocchio.computeRNEADerivatives(q, dq, ddq): dtau_dq"),
    ("∂τ/∂dq", "pinocchio.computeRNEADerivatives(q, dq, ddq): dtau_dv"),
    ("∂g/∂q", "pinocchio.computeGeneralizedGravityDerivatives(q)"),
    ("∂ddq/∂q", "pinocchio.computeABADerivatives(q, dq, tau): ddq_dq"),
    ("∂ddq/∂dq", "pinocchio.computeABADerivatives(q, dq, tau): ddq_dv"),
    ("M⁻¹", "pinocchio.computeABADerivatives(q, dq, tau): Minv"),
)
# Compared per frame with ``frames=`` (``--frames``): the report's label after the frame's
# name, and the Pinocchio computation (the Jacobian and the drift in world axes at the frame).
VALIDATED_FRAMES = (
    ("placement", "pinocchio.framesForwardKinematics(q): oMf"),
    ("jacobian", "pinocchio.computeFrameJacobian(q, LOCAL_WORLD_ALIGNED)"),
    ("drift", "pinocchio.forwardKinematics(q, dq, 0): "
              "getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED)"),
)
REFERENCES = dict(VALIDATED + VALIDATED_DERIVATIVES)
# The quantities that need M⁻¹, so are undefined where M is singular.
FORWARD = ("ddq", "∂ddq/∂q", "∂ddq/∂dq", "M⁻¹")


def check_tolerances(rtol: float, atol: float) -> None:
    """Raises InputError unless both tolerances are finite and >= 0 (NaN and inf are not)."""
    if not (0 <= rtol < math.inf and 0 <= atol < math.inf):
        raise InputError(f"tolerances must be finite and >= 0, got rtol={rtol}, atol={atol}")


def check_samples(samples: int, seed: int = DEFAULT_SEED) -> None:
    """Raises InputError unless ``samples`` and ``seed`` are in range (``check_state_options``)."""
    check_state_options(samples, seed)


def validate(arm: Arm, samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED,
             rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
             dynamics: Model | None = None, backend: str | None = None,
             xacro_args: dict | None = None, parameters: Parameters = None,
             joint_terms: JointTermsChoice = None,
             derivatives: bool = True,
             frames: Sequence[str] | str | None = None) -> ValidationReport:
    """Compare the arm's compiled model with Pinocchio at random and hand-picked states.

    There are ``samples`` random states, plus hand-picked ones. To compare a model of your own
    (written one state at a time), use :func:`armdyn.compare`.

    Args:
        arm: from :func:`armdyn.load_urdf`.
        samples: number of random states.
        seed: seed of the random states.
        rtol, atol: a state passes when ``err <= atol + rtol * max|ref|``.
        dynamics: compiled model to check (default ``arm.dynamics(backend)``), with the
            methods of :class:`armdyn.Dynamics` taking batches.
        backend: compiled backend (``None``: the fastest available).
        xacro_args: the arguments a ``.xacro`` input was expanded with (recorded in the
            report, and in its JUnit suite's name).
        parameters: names or globs of URDF numbers (:mod:`armdyn.urdf.parameters`): the
            parametric model is checked, the states spread over parameter sets sampled by
            :func:`armdyn.checks.parametric.parameter_references` (the first nominal), each
            against Pinocchio on the URDF with those values written in (``states["p"]``).
        joint_terms: armature and friction in the model, as ``arm.dynamics(joint_terms=...)``
            takes them (``"armature,viscous,coulomb"``: the URDF's ``<dynamics>`` and the
            joint-terms file loaded with the arm); Pinocchio gets the armature as
            ``model.armature`` and the friction added to its torques
            (:class:`~armdyn.checks.reference.PinocchioReference`).
        derivatives: compare ∂τ/∂q, ∂τ/∂dq, ∂g/∂q, ∂ddq/∂q, ∂ddq/∂dq and M⁻¹ too (default:
            every function the model has is checked; their extension is built apart, on
            first use, so False builds and compares only M, C, g, τ and ddq).
        frames: link names (a list, or one comma-separated str): per frame, rows
            ``"<frame> placement"``, ``"<frame> jacobian"`` (world axes at the frame) and
            ``"<frame> drift"`` (the classical acceleration at ddq = 0, J̇ dq) against
            Pinocchio's (:data:`VALIDATED_FRAMES`), in the model without parameters.

    Raises:
        InputError: negative samples or tolerances; a bad joint term; joint terms together
            with parameters; frames with parameters. FrameNotFoundError: an unknown frame.
        URDFInertiaError: a joint moves no mass (M singular).
    """
    check_samples(samples, seed)
    check_tolerances(rtol, atol)
    refuse_massless_joints(arm)
    terms = arm.joint_terms(joint_terms) or None
    if terms is not None and parameters:
        raise InputError("validate: joint terms and parameters together are not compared "
                         "with Pinocchio; validate them one at a time")
    frame_names = checked_frame_names(arm, frames)
    if frame_names and parameters:
        raise InputError("validate: frames of a parametric model are not compared with "
                         "Pinocchio yet; validate the frames without parameters")
    dynamics = dynamics if dynamics is not None else arm.dynamics(
        backend, parameters=parameters, joint_terms=terms)
    parameter_map = getattr(dynamics, "parameter_map", None)
    # A model passed as ``dynamics`` may have no derivative functions: then only the six
    # quantities are compared; so with mimic joints (Pinocchio 4.1 has no mimic derivatives).
    derivatives = derivatives and hasattr(dynamics, "tau_derivatives") and not arm.chain.mimic
    states, refs = reference_values(arm, samples, seed, parameter_map, derivatives=derivatives,
                                    joint_terms=terms)
    q, dq, ddq, taus = states["q"], states["dq"], states["ddq"], states["tau"]
    extra = (states["p"],) if "p" in states else ()
    C = dynamics.C(q, dq, *extra)
    ours = {"M": dynamics.M(q, *extra), "C": C, "C·dq": np.einsum("sij,sj->si", C, dq),
            "g": dynamics.g(q, *extra), "tau": dynamics.tau(q, dq, ddq, *extra),
            "ddq": _forward(dynamics.ddq, q, dq, taus, (arm.chain.nv,), extra)}
    if derivatives:
        ours.update(_derivatives({
            "tau_derivatives": dynamics.tau_derivatives(q, dq, ddq, *extra),
            "g_derivative": dynamics.g_derivative(q, *extra),
            "ddq_derivatives": _forward(dynamics.ddq_derivatives, q, dq, taus,
                                        (3, arm.chain.nv, arm.chain.nv), extra),
        }))
    coordinates = getattr(dynamics, "coordinates", arm.joint_names)  # a floating base's v
    results = [quantity_result(name, ours[name], refs, rtol, atol, coordinates)
               for name, _ in VALIDATED + VALIDATED_DERIVATIVES if name in ours]
    if frame_names:
        model = dynamics if hasattr(dynamics, "chain") and hasattr(dynamics, "backend") \
            else arm.dynamics(backend)
        results += frame_results(arm, model, frame_names, states, rtol, atol)
    report = make_report(arm, results, states, samples, seed, rtol, atol, xacro_args,
                         parameters=list(getattr(dynamics, "parameters", [])))
    report.frames = frame_names
    report.joint_terms = {kind: list(getattr(terms, kind)) for kind in terms.kinds} if terms \
        else {}
    return report


def checked_frame_names(arm: Arm, frames: Sequence[str] | str | None) -> list[str]:
    """``frames`` as a list of link names, checked (FrameNotFoundError names the closest).

    Raises:
        InputError: ``frames`` not link names; frames of a floating base with mimic joints
            (not modelled yet).
    """
    if frames is None:
        return []
    if arm.chain.floating and arm.chain.mimic:
        raise InputError(f"frames: not modelled for a floating base with mimic joints yet "
                         f"(root_joint='{arm.chain.root_joint}'); load the robot with "
                         "mimic=False (the default) or root_joint='fixed' for them")
    if isinstance(frames, str):
        frames = [name.strip() for name in frames.split(",") if name.strip()]
    if not isinstance(frames, (list, tuple)) or not all(isinstance(f, str) for f in frames):
        raise InputError(one_line(f"validate: frames={frames!r:.60}: give link names (a list "
                                  "of str, or one comma-separated str)"))
    known = arm.frames
    for name in frames:
        if name not in known:
            raise FrameNotFoundError(name, known)
    return list(dict.fromkeys(frames))


def frame_values(arm: Arm, dynamics: Model, frames: list[str], states: dict) -> dict:
    """Per frame, placement, Jacobian (world axes) and drift of armdyn and of Pinocchio.

    Returns:
        ``{"armdyn" | "pinocchio": {frame: {"placement": (S, 4, 4), "jacobian": (S, 6, nv),
        "drift": (S, 6)}}}`` at the S states ``states["q"]``, ``states["dq"]`` (ddq = 0);
        nv = n on a fixed base, the base's columns first on a floating one (as Pinocchio's).
        Pinocchio's model is :func:`~armdyn.checks.reference.root_frame_reference` (frame
        placements depend on the first joint's place in the root frame).
    """
    import pinocchio as pin  # ~0.1 s, as the reference needs it anyway

    from armdyn.checks.reference import frame_id, root_frame_reference  # (the same import)
    from armdyn.compiled import frames as F
    from armdyn.compiled.frame_floating import prepare_floating_frames

    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    q, dq = states["q"], states["dq"]
    aligned = pin.LOCAL_WORLD_ALIGNED
    # Mimic joints: the frame functions are those of the independent joints' model, mapped
    model_frames: Any = dynamics
    if arm.chain.floating:  # the virtual chain's kernels (nv columns: the base's first)
        prepare_floating_frames(dynamics, frames)
    else:
        F.frame_kernels(model_frames.model if arm.chain.mimic else dynamics).prepare(
            [(name, kind, reference) for name in frames
             for kind, reference in (("placement", None), ("jacobian", "local_world_aligned"),
                                     ("classical", "local_world_aligned"))])
    values: dict[str, dict] = {"armdyn": {}, "pinocchio": {}}
    for name in frames:
        i = frame_id(model, name)
        theirs: dict[str, list] = {"placement": [], "jacobian": [], "drift": []}
        for s in range(q.shape[0]):
            qp, vp, zero = ref.to_q(q[s]), ref.to_v(dq[s]), np.zeros(model.nv)
            pin.framesForwardKinematics(model, data, qp)
            theirs["placement"].append(data.oMf[i].homogeneous.copy())
            J = pin.computeFrameJacobian(model, data, qp, i, aligned)
            theirs["jacobian"].append(np.asarray(J).reshape(6, -1)[:, ref.v_index])
            pin.forwardKinematics(model, data, qp, vp, zero)
            theirs["drift"].append(pin.getFrameClassicalAcceleration(model, data, i,
                                                                     aligned).vector.copy())
        values["pinocchio"][name] = {k: np.array(v, dtype=float) for k, v in theirs.items()}
        if arm.chain.mimic:  # MimicDynamics' frame methods, mapped
            values["armdyn"][name] = {
                "placement": model_frames.placement(q, name),
                "jacobian": model_frames.jacobian(q, name),
                "drift": model_frames.acceleration(q, dq, np.zeros_like(dq), name)}
        else:  # the functions on the model itself (its own chain's frames)
            values["armdyn"][name] = {
                "placement": F.placement(dynamics, q, name),
                "jacobian": F.jacobian(dynamics, q, name),
                "drift": F.acceleration(dynamics, q, dq, np.zeros_like(dq), name)}
    return values


def frame_labels(arm: Arm) -> list[str]:
    """Names of the entries of a frame quantity's axes (4 × 4, 6 × nv, 6): their indices."""
    return [str(i) for i in range(max(6, arm.chain.nv))]


def frame_results(arm: Arm, dynamics: Model, frames: list[str], states: dict, rtol: float,
                  atol: float) -> list[QuantityResult]:
    """Per frame, placement, Jacobian and drift at ``states`` against Pinocchio's.

    The values of :func:`frame_values`.
    """
    values = frame_values(arm, dynamics, frames, states)
    labels = frame_labels(arm)
    results = []
    for name in frames:
        ours, theirs = values["armdyn"][name], values["pinocchio"][name]
        for quantity, reference in VALIDATED_FRAMES:
            comparison = compare_states(ours[quantity], theirs[quantity], rtol, atol, labels)
            results.append(QuantityResult(
                name=f"{name} {quantity}", reference=reference,
                max_abs_error=comparison.max_abs, max_rel_error=comparison.max_rel,
                worst_sample=comparison.worst_state, worst_entry=comparison.worst_entry,
                rtol=rtol, atol=atol, passed=comparison.passed))
    return results


def reference_values(arm: Arm, samples: int, seed: int,
                     parameter_map: ParameterMap | None = None,
                     derivatives: bool = False,
                     joint_terms: JointTerms | None = None) -> tuple[dict, dict]:
    """The states and Pinocchio's values of every quantity at them.

    With a ``parameter_map`` (of a parametric model) the states spread over parameter sets
    sampled by :func:`armdyn.checks.parametric.parameter_references` (the first nominal), each
    against Pinocchio on the URDF with those values written in; ``states["p"]`` holds them.

    Returns:
        ``(states, refs)``: :func:`~armdyn.checks.states.sample_states` plus ``"tau"``, the
        torque Pinocchio's ``rnea`` says each motion needs (forward dynamics is checked at
        it), and ``{quantity: array over the states}`` for the quantities of ``VALIDATED``
        (and of ``VALIDATED_DERIVATIVES`` with ``derivatives``: Pinocchio's analytical
        derivatives, those of forward dynamics at that torque). ``joint_terms``: the
        :class:`~armdyn.description.JointTerms` in the reference (not with parameters).
    """
    from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.1 s)

    states = sample_states(arm, samples, seed)
    if parameter_map:
        references, values = parameter_references(arm, parameter_map, seed=seed)
        states["p"] = values[np.arange(states["q"].shape[0]) % len(references)]
    else:
        references = [PinocchioReference(arm, joint_terms=joint_terms)]
    rows = []
    for s, (q, dq, ddq) in enumerate(zip(states["q"], states["dq"], states["ddq"])):
        reference = references[s % len(references)]
        row = reference.evaluate(q, dq, ddq)
        if derivatives:
            row.update(_derivatives(reference.derivatives(q, dq, ddq, row["tau"])))
        rows.append(row)
    names = [name for name, _ in VALIDATED + (VALIDATED_DERIVATIVES if derivatives else ())]
    # (sample_states always gives the hand-picked states, so rows is never empty)
    refs = {name: np.array([row[name] for row in rows]) for name in names}
    states["tau"] = refs["tau"].copy()
    return states, refs


def quantity_result(name: str, current: np.ndarray, refs: dict, rtol: float, atol: float,
                    joint_names: Sequence[str]) -> QuantityResult:
    """How ``current`` (an array over the states) compares with Pinocchio's ``refs[name]``.

    Forward dynamics (ddq, its derivatives, M⁻¹) is judged per state by the larger of ``rtol``
    and :func:`forward_rtol` (4 ε cond(M), the round-off of solving with M), and its note says
    where that bound was needed.
    """
    forward = name in FORWARD and "M" in refs
    per_rtol, per_atol = forward_tolerances(name, refs, rtol, atol) if forward else (rtol, atol)
    comparison = compare_states(current, refs[name], per_rtol, per_atol, joint_names)
    result = QuantityResult(
        name=name, reference=REFERENCES[name], max_abs_error=comparison.max_abs,
        max_rel_error=comparison.max_rel, worst_sample=comparison.worst_state,
        worst_entry=comparison.worst_entry, rtol=rtol, atol=atol, passed=comparison.passed)
    if forward and comparison.passed and not compare_states(current, refs[name], rtol, atol,
                                                            joint_names).passed:
        return replace(result, note=_conditioning_note(refs["M"]))
    return explain_forward_dynamics(result, refs["M"], joint_names)


def forward_tolerances(name: str, refs: dict, rtol: float,
                       atol: float) -> tuple[np.ndarray, np.ndarray]:
    """Per state, ``(rtol, atol)`` of a forward-dynamics quantity (:func:`forward_rtol`).

    ddq also gets the absolute allowance 4 ε ‖M⁻¹‖ (|τ| + |nle|): the right-hand side τ − nle
    is itself rounded at the size of τ and nle, which a static state (ddq = 0, τ = g) cancels
    to nothing, so its error there is relative to the torques, not to ddq.
    """
    per_rtol = forward_rtol(refs["M"], rtol)
    per_atol = np.full(per_rtol.shape, float(atol))
    if name == "ddq" and all(key in refs for key in ("tau", "g", "C·dq")):
        M = np.asarray(refs["M"], dtype=float)
        count = M.shape[0]
        with np.errstate(all="ignore"):
            inverse = np.array([1.0 / abs(np.linalg.eigvalsh(m)[0]) if np.all(np.isfinite(m))
                                else np.inf for m in M])  # ‖M⁻¹‖₂: 1 / smallest eigenvalue
        torques = (np.abs(refs["tau"]).reshape(count, -1).max(axis=1)
                   + np.abs(refs["g"] + refs["C·dq"]).reshape(count, -1).max(axis=1))
        widened = per_rtol > rtol  # only where cond(M) governs (not where M is singular)
        per_atol = np.where(widened, np.maximum(atol, 4 * np.finfo(float).eps * inverse
                                                * torques), atol)
    return per_rtol, per_atol


def forward_rtol(M: np.ndarray, rtol: float) -> np.ndarray:
    """Per state, the relative tolerance of forward dynamics: max(rtol, 4 ε cond(M)).

    Two backward-stable solutions of M x = b (armdyn's and Pinocchio's, each exact for an M
    within a few ε of the true one) differ by up to about 4 ε cond(M) relative (a factor 2 for
    each side); beyond ``rtol`` this bound, not a model error, governs.
    """
    M = np.asarray(M, dtype=float)
    with np.errstate(all="ignore"):
        condition = np.array([np.linalg.cond(m) for m in M.reshape(-1, *M.shape[-2:])])
    bound = 4 * np.finfo(float).eps * np.where(np.isfinite(condition), condition, np.inf)
    # Singular to working precision (no digit defined): not widened, the state fails.
    return np.where(condition < SINGULAR_CONDITION, np.maximum(rtol, bound), rtol)


def _conditioning_note(M: np.ndarray) -> str:
    """The note of forward dynamics passed by 4 ε cond(M): the worst state and its digits."""
    condition = forward_rtol(M, 0.0) / (4 * np.finfo(float).eps)
    worst = int(np.argmax(condition))
    digits = -math.log10(4 * np.finfo(float).eps * condition[worst])
    return (f"judged by the round-off of solving with M (4 ε cond(M)) where larger than rtol: "
            f"cond(M) up to {condition[worst]:.1e} (state {worst}: about {digits:.0f} correct "
            "digits there)")


def make_report(arm: Arm, results: list, states: dict, samples: int, seed: int, rtol: float,
                atol: float, xacro_args: dict | None = None, model: str = "",
                parameters: list | None = None) -> ValidationReport:
    """The :class:`ValidationReport` of ``results`` (one per quantity) at ``states``."""
    return ValidationReport(
        source=arm.source, robot=arm.chain.robot_name, base=arm.chain.base, tip=arm.chain.tip,
        span=arm.chain.span, joint_names=list(arm.joint_names), urdf_sha256=arm.urdf_sha256,
        samples=samples, seed=seed, rtol=rtol, atol=atol, quantities=results, states=states,
        versions=versions(), xacro_args={str(k): str(v) for k, v in (xacro_args or {}).items()},
        model=model, parameters=list(parameters or []),
        allow_nonphysical=bool(getattr(arm, "allow_nonphysical", False)))


def refuse_massless_joints(arm: Arm) -> None:
    """Say, before computing, which link a joint that moves no mass or inertia has.

    A joint that moves nothing with mass or inertia makes M singular: forward dynamics, and so
    the comparison with ABA, is undefined.

    Raises:
        URDFInertiaError: naming the link.
    """
    bodies = arm.chain.bodies
    for j, joint in enumerate(arm.chain.joints):
        if all(b.inertia.mass == 0.0 and not np.any(b.inertia.inertia) for b in bodies[j:]):
            raise URDFInertiaError(
                arm.source, "link", joint.child,
                f"joint '{joint.name}' moves no mass or inertia (this link and all after it "
                "are massless), so M(q) is singular and forward dynamics is undefined",
                "give the link an <inertial>, or end the chain before it (tip=)")


def _derivatives(values: dict) -> dict:
    """The derivative blocks of ``derivatives()``-style results under their report names."""
    tau_q, tau_dq, _ = _blocks(values["tau_derivatives"])
    ddq_q, ddq_dq, Minv = _blocks(values["ddq_derivatives"])
    return {"∂τ/∂q": tau_q, "∂τ/∂dq": tau_dq, "∂g/∂q": values["g_derivative"],
            "∂ddq/∂q": ddq_q, "∂ddq/∂dq": ddq_dq, "M⁻¹": Minv}


def _blocks(value: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Three (…, n, n) blocks of a tuple of them, or of an array (…, 3, n, n)."""
    return value if isinstance(value, tuple) else tuple(np.moveaxis(value, -3, 0))


def _forward(function: Callable[..., Any], q: np.ndarray, dq: np.ndarray, tau: np.ndarray,
             shape: tuple, extra: tuple = ()) -> np.ndarray:
    """Forward dynamics or its derivatives (blocks stacked on axis -3), NaN where M is singular.

    NaN is a mismatch, explained in the report. ``extra``: a parametric model's ``p``.
    """

    def array(result: Any) -> np.ndarray:
        return np.stack(result, axis=-3) if isinstance(result, tuple) else result

    try:
        return array(function(q, dq, tau, *extra))
    except ArmdynError:
        out = np.full((q.shape[0], *shape), np.nan)
        for s in range(q.shape[0]):
            try:
                out[s] = array(function(q[s], dq[s], tau[s], *(e[s] for e in extra)))
            except ArmdynError:
                pass
        return out


# From this condition number of M on, 4 ε cond(M) >= 1: forward dynamics has no correct digit
# left to compare (M is singular to working precision), so such a state fails, with a note.
SINGULAR_CONDITION = 1 / (4 * np.finfo(float).eps)


def explain_forward_dynamics(result: QuantityResult, M: np.ndarray,
                             joint_names: Sequence[str] | None = None) -> QuantityResult:
    """Say in the report when a ddq mismatch is where M (over the states) is singular.

    Such a mismatch is the model's, not a bug of either library. With ``joint_names``, the
    note names the joints of the motion that moves (almost) no inertia.
    """
    if result.name not in FORWARD or result.passed:
        return result
    at = M[result.worst_sample]
    condition = float(np.linalg.cond(at))
    if condition < SINGULAR_CONDITION:
        return result
    which = "a joint moves almost no inertia"
    if joint_names is not None and at.shape[0] == len(joint_names):
        direction = np.linalg.eigh(at)[1][:, 0]  # the motion of (almost) no kinetic energy
        names = [joint_names[i] for i in np.argsort(-np.abs(direction))
                 if abs(direction[i]) > 0.05][:3]
        which = f"moving {' and '.join(names)} together takes almost no inertia there"
    return replace(result, note=f"M is singular to working precision there (condition number "
                                f"{condition:.1e}): forward dynamics is undefined; {which}")


def __getattr__(name: str) -> type:
    # PinocchioReference (also re-exported by armdyn.checks) is imported on first use,
    # which ``import armdyn`` should not pay for:
    if name == "PinocchioReference":
        from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.1 s)

        return PinocchioReference
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

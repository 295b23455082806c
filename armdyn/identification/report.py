"""An identification's report: JSON (schema ``armdyn.identify/2``) and a table for people.

The JSON schema is documented in docs/reference/formats.md. Numbers that are not
finite (the relative standard deviation of a base parameter estimated as exactly 0) are
written as ``null``. Schema 2 added to ``fit`` and ``validation`` the relative error over
all joints, the mean residual per joint and the same figures for the URDF as given (``urdf``),
``joint_parameters`` (the identified joint terms and drive gains per joint) and
``recordings`` (figures per file).

Both show the torque error of the URDF as given next to the identified model's, so one line
says what identification gained ("URDF 27.5 % → identified 0.221 %"); where a joint's residual
has a mean of at least :data:`BIAS_HINT` of its RMS and no offset was identified, the table
suggests one (a torque sensor's bias looks like that).
"""

from __future__ import annotations

import math

from armdyn._provenance import versions

__all__ = ["BIAS_HINT", "JSON_SCHEMA", "summary", "table", "to_json"]

JSON_SCHEMA = "armdyn.identify/2"
# A joint's mean residual at least this fraction of its RMS suggests a torque offset.
BIAS_HINT = 0.5


def _number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _per_joint(names, values) -> dict:
    return {name: _number(value) for name, value in zip(names, values)}


def _torques(fit, joints) -> dict | None:
    if fit is None:
        return None
    urdf = None if fit.urdf is None else {
        "rms": _per_joint(joints, fit.urdf_rms),
        "relative_rms": _per_joint(joints, fit.urdf_relative_rms),
        "relative_error": _number(fit.urdf_relative_error)}
    return {"samples": fit.samples, "rms": _per_joint(joints, fit.rms),
            "relative_rms": _per_joint(joints, fit.relative_rms),
            "relative_error": _number(fit.relative_error),
            "mean_residual": _per_joint(joints, fit.mean_residual), "urdf": urdf}


def _recording(recording, joints) -> dict:
    return {"data": recording.source, "role": recording.role,
            "filter": recording.preparation,
            "fit": _torques(recording.fit, joints),
            "validation": _torques(recording.validation, joints),
            "relative_error": {
                part: None if fit is None else _number(fit.relative_error)
                for part, fit in (("fit", recording.fit), ("validation", recording.validation))}}


def to_json(result) -> dict:
    """The :class:`~armdyn.identification.result.Identification` as a JSON-ready dict."""
    estimate, joints = result.estimate, result.joint_names
    poor = set(result.poorly_identified)
    base = [{"name": name, "estimate": _number(value), "std": _number(std),
             "relative_std": _number(relative), "urdf": _number(urdf),
             "identified": _number(final), "poorly_identified": name in poor}
            for name, value, std, relative, urdf, final in zip(
                result.base_names, estimate.values, estimate.std, estimate.relative_std,
                result.base_urdf, result.base_values)]
    return {
        "schema": JSON_SCHEMA,
        "method": result.method,
        "urdf": result.urdf,
        "data": result.source,
        "joints": list(joints),
        "joint_terms": list(result.columns),
        "filter": result.filter,
        "condition_number": _number(result.condition_number),
        "base_parameters": base,
        "poorly_identified": [name for name in result.base_names if name in poor],
        "noise_std": _per_joint(joints, estimate.noise),
        "fit": _torques(result.fit, joints),
        "validation": _torques(result.validation, joints),
        "recordings": [_recording(recording, joints) for recording in result.recordings],
        "parameters": [{"name": name, "identified": _number(value), "urdf": _number(prior)}
                       for name, value, prior in zip(result.parameter_names, result.parameters,
                                                     result.parameters_urdf)],
        "joint_parameters": {joint: {kind: _number(value) for kind, value in terms.items()}
                             for joint, terms in result.joint_parameters.items()},
        "non_physical_bodies": list(result.non_physical),
        "solver": result.solver,
        "seconds": result.seconds,
        "versions": versions(("scipy", "cvxpy", "clarabel")),
    }


def table(result) -> str:
    """The result for people: base parameters, torque RMS, joint terms, URDF → identified.

    Base parameters with estimate, σ and relative σ; the torque RMS per joint; the identified
    joint terms; the error of the URDF as given and of the identified model in one line.
    """
    estimate = result.estimate
    width = max(len(name) for name in result.base_names)
    lines = [f"{result.method}: {len(result.base_names)} base parameters from "
             f"{result.fit.samples} samples of {result.source}; condition number "
             f"{result.condition_number:.4g}",
             f"  {'base parameter':<{width}}  {'estimate':>12}  {'std':>10}  {'rel. std':>9}  "
             f"{'URDF':>12}"]
    for name, value, std, relative, urdf in zip(result.base_names, estimate.values,
                                                estimate.std, estimate.relative_std,
                                                result.base_urdf):
        flag = "  poorly identified" if not relative <= 0.1 else ""
        lines.append(f"  {name:<{width}}  {value:>12.6g}  {std:>10.3g}  {relative:>9.2%}  "
                     f"{urdf:>12.6g}{flag}")
    lines.append(_rms_lines(result))
    if len(result.recordings) > 1:
        lines.append(_recording_lines(result))
    lines += _joint_lines(result)
    if result.solver:
        lines.append(f"solver {result.solver['name']}: {result.solver['status']} in "
                     f"{result.solver['seconds']:.3g} s")
    if result.non_physical:
        lines.append("not physically consistent: " + ", ".join(result.non_physical)
                     + " (fit with the method 'consistent' for physical bodies)")
    lines += _bias_hint(result)
    lines.append(summary(result))
    return "\n".join(lines)


def summary(result) -> str:
    """One line: ‖τ − τ̂‖/‖τ‖ of the URDF as given → the identified model, held out and fitted."""
    def change(fit) -> str:
        return (f"URDF {_percent(fit.urdf_relative_error)} → identified "
                f"{_percent(fit.relative_error)}")

    fitted = f"fitted ({result.fit.samples} samples): {change(result.fit)}"
    if result.validation is None:
        return f"torque error ‖τ − τ̂‖/‖τ‖, {fitted}; nothing held out"
    return (f"torque error ‖τ − τ̂‖/‖τ‖, held out ({result.validation.samples} samples): "
            f"{change(result.validation)}; {fitted}")


def _percent(value: float) -> str:
    return f"{100 * value:.3g} %"


def _rms_lines(result) -> str:
    held = result.validation
    title = ("torque RMS per joint (its relative error; the URDF's), fitted"
             + (f" / held out ({held.samples} samples)" if held else "") + ":")
    lines = [title]
    for j, joint in enumerate(result.joint_names):
        text = (f"  {joint}: {result.fit.rms[j]:.4g} ({result.fit.relative_rms[j]:.2%}; "
                f"URDF {result.fit.urdf_relative_rms[j]:.1%})")
        if held:
            text += (f" / {held.rms[j]:.4g} ({held.relative_rms[j]:.2%}; "
                     f"URDF {held.urdf_relative_rms[j]:.1%})")
        lines.append(text)
    return "\n".join(lines)


def _joint_lines(result) -> list[str]:
    """The identified joint terms, one row per joint, one column per kind."""
    kinds = [kind for kind in ("armature", "viscous", "coulomb", "offset", "drive_gain")
             if any(kind in terms for terms in result.joint_parameters.values())]
    if not kinds:
        return []
    width = max(len(joint) for joint in result.joint_names)
    lines = ["joint terms identified:",
             f"  {'joint':<{width}}" + "".join(f"  {kind:>12}" for kind in kinds)]
    for joint in result.joint_names:
        terms = result.joint_parameters.get(joint, {})
        lines.append(f"  {joint:<{width}}" + "".join(
            f"  {terms[kind]:>12.6g}" if kind in terms else f"  {'':>12}" for kind in kinds))
    return lines


def _bias_hint(result) -> list[str]:
    """A suggestion to identify a torque offset, where residuals have a large mean."""
    if "offset" in result.columns:
        return []
    fit = result.fit
    with_bias = [(joint, abs(mean) / rms) for joint, mean, rms
                 in zip(result.joint_names, fit.mean_residual, fit.rms)
                 if rms > 0 and abs(mean) >= BIAS_HINT * rms]
    if not with_bias:
        return []
    listed = ", ".join(f"{joint} {share:.0%}" for joint, share in with_bias)
    return [f"mean residual / RMS: {listed}: a torque sensor's bias? identify a torque offset "
            "too (joint term 'offset')"]


def _recording_lines(result) -> str:
    """Per recording: samples and ‖τ − τ̂‖ / ‖τ‖ over all joints, URDF → identified."""
    lines = ["per recording, ‖τ − τ̂‖ / ‖τ‖ over all joints: URDF as given → identified"]
    for recording in result.recordings:
        parts = [f"{name} {fit.samples} samples {_percent(fit.urdf_relative_error)} → "
                 f"{_percent(fit.relative_error)}"
                 for name, fit in (("fitted", recording.fit), ("held out", recording.validation))
                 if fit is not None]
        lines.append(f"  {recording.source}: " + ", ".join(parts))
    return "\n".join(lines)

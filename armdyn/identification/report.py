"""An identification's report: JSON (schema ``armdyn.identify/1``) and a table for people.

The JSON schema is documented in docs/reference/formats.md. Numbers that are not
finite (the relative standard deviation of a base parameter estimated as exactly 0) are
written as ``null``.
"""

from __future__ import annotations

import math

from armdyn._provenance import versions

__all__ = ["JSON_SCHEMA", "table", "to_json"]

JSON_SCHEMA = "armdyn.identify/1"


def _number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _per_joint(names, values) -> dict:
    return {name: _number(value) for name, value in zip(names, values)}


def _torques(fit, joints) -> dict | None:
    if fit is None:
        return None
    return {"samples": fit.samples, "rms": _per_joint(joints, fit.rms),
            "relative_rms": _per_joint(joints, fit.relative_rms)}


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
        "non_physical_bodies": list(result.non_physical),
        "solver": result.solver,
        "seconds": result.seconds,
        "versions": versions(("scipy", "cvxpy", "clarabel")),
    }


def table(result) -> str:
    """Base parameters (estimate ± σ, relative σ), then the torque RMS per joint."""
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
    if result.solver:
        lines.append(f"solver {result.solver['name']}: {result.solver['status']} in "
                     f"{result.solver['seconds']:.3g} s")
    if result.non_physical:
        lines.append("not physically consistent: " + ", ".join(result.non_physical)
                     + " (fit with the method 'consistent' for physical bodies)")
    return "\n".join(lines)


def _rms_lines(result) -> str:
    held = result.validation
    title = ("torque RMS per joint, fitted" + (f" / held out ({held.samples} samples)"
                                               if held else "") + ":")
    lines = [title]
    for j, joint in enumerate(result.joint_names):
        text = f"  {joint}: {result.fit.rms[j]:.4g} ({result.fit.relative_rms[j]:.2%})"
        if held:
            text += f" / {held.rms[j]:.4g} ({held.relative_rms[j]:.2%})"
        lines.append(text)
    return "\n".join(lines)


def _recording_lines(result) -> str:
    """Per recording: samples and ‖τ − τ̂‖ / ‖τ‖ over all joints, fitted and held out."""
    lines = ["per recording, ‖τ − τ̂‖ / ‖τ‖ over all joints:"]
    for recording in result.recordings:
        parts = [f"{name} {fit.samples} samples {fit.relative_error:.2%}"
                 for name, fit in (("fitted", recording.fit), ("held out", recording.validation))
                 if fit is not None]
        lines.append(f"  {recording.source}: " + ", ".join(parts))
    return "\n".join(lines)

"""Identification: held-out accuracy on a real recording, and the seconds of 10⁴ samples.

Usage: python benchmarks/identification.py [--samples N] [--repeat R] [--out DIR]
[--no-panda] [--no-speed]   (needs armdyn[identify]; the speed section armdyn[robots])

Writes ``identification.json`` (every figure, the machine and the versions) and
``identification.md`` (the tables, generated from the JSON) into ``--out``
(default benchmarks/results/), and prints the tables.

**Panda** (the real recording of ``../shared/realdata/panda_gaz2019/``, Gaz et al., RA-L 2019;
skipped, saying why, where absent): ``armdyn.identify`` on the CSV as recorded (jittered time
stamps resampled by armdyn, nothing done by hand) with the recording's URDF (the paper's
identified parameters), fitted on the first 60 % of the kept samples and validated on the
rest (``validation=0.4``). Each fit is evaluated the same way: ‖τ − τ̂‖/‖τ‖ over all joints on
the held-out samples (filtered alike: the torques the regressor's rows are fitted to), next to
the URDF as given on the same samples. armdyn's default (``method="consistent"``, joint terms
armature, viscous, Coulomb) against a plain least-squares fit of the same columns
(``method="ols"``: β = W⁺ τ on the same rows), and both again with a torque offset per joint;
the paper reports 1.41 % for its constrained fit on this trajectory. Then the default and
least squares again from example-robot-data's ``panda.urdf`` (with the 0.73 kg hand the
recording did not have, merged into link 7; needs armdyn[robots]): a URDF that is wrong.

**Speed**: UR5, an excitation at 100 Hz moved by the "true" arm of
examples/identify_design_arm.py (Pinocchio, every body changed, armature and friction added,
noise on q and τ), N samples; q and τ only (filtered, differentiated, decimated) and q, dq,
ddq, τ (every sample in the regression). The median wall time of ``armdyn.identify`` over the
repeats, after a first call that compiles (timed apart). Goal: ≤ 10 s for 10⁴ samples.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

import armdyn
from armdyn._provenance import cpu_model, git_revision, versions
from armdyn.errors import ArmdynError
from armdyn.identification import FIT_METHODS, excite, identify

REPO = Path(__file__).resolve().parents[1]
PANDA = REPO.parent / "shared" / "realdata" / "panda_gaz2019"
SCHEMA = "armdyn.bench.identification/1"
GOAL = 10.0  # s, for 10⁴ samples
PAPER = 0.0141  # Gaz et al. 2019: held-out error of their constrained fit on this trajectory
HELD_OUT = 0.4
DEFAULT_TERMS = "armature,viscous,coulomb"
PANDA_FITS = (("armdyn default", "consistent", DEFAULT_TERMS),
              ("plain least squares", "ols", DEFAULT_TERMS),
              ("armdyn default + offset", "consistent", DEFAULT_TERMS + ",offset"),
              ("plain least squares + offset", "ols", DEFAULT_TERMS + ",offset"))
# From example-robot-data's panda.urdf (its hand merged into link 7: the chain ends at link8).
ERD_FITS = (("armdyn default", "consistent", DEFAULT_TERMS),
            ("plain least squares", "ols", DEFAULT_TERMS))


def _median_seconds(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def panda(folder: Path = PANDA) -> dict:
    """The held-out errors of each fit on the Panda recording (see the module)."""
    csv, urdf = folder / "panda_exciting_traj1.csv", folder / "panda_gaz2019_mdh.urdf"
    if not csv.exists() or not urdf.exists():
        return {"skipped": f"{folder}: the Panda recording is not there"}
    arms = [("the recording's (the paper's parameters)", armdyn.load_urdf(urdf), PANDA_FITS)]
    try:
        from armdyn.urdf import robot_urdf

        arms.append(("example-robot-data's, with a hand",
                     armdyn.load_urdf(robot_urdf("panda"), tip="panda_link8"), ERD_FITS))
    except ArmdynError as exc:  # armdyn[robots] not installed
        print(f"example-robot-data's panda skipped: {exc}", file=sys.stderr)
    fits, notes = [], []
    for source, arm, fit_list in arms:
        for label, method, terms in fit_list:
            fits.append(_panda_fit(arm, csv, source, label, method, terms, notes))
    return {"csv": str(csv), "urdf": str(urdf), "held_out_fraction": HELD_OUT,
            "paper_held_out_error": PAPER, "warnings": notes, "fits": fits}


def _panda_fit(arm, csv, source, label, method, terms, notes) -> dict:
    """One fit of the Panda recording, its figures as JSON."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        start = time.perf_counter()
        result = identify(arm, str(csv), joint_terms=terms, method=method,
                          validation=HELD_OUT)
        seconds = time.perf_counter() - start
    notes += [str(w.message) for w in caught if str(w.message) not in notes]
    held, fitted = result.validation, result.fit
    return {
        "fit": label, "urdf": source, "method": method, "joint_terms": terms.split(","),
        "held_out_error": held.relative_error, "fitted_error": fitted.relative_error,
        "urdf_held_out_error": held.urdf_relative_error,
        "held_out_relative_rms": dict(zip(result.joint_names,
                                          map(float, held.relative_rms))),
        "fitted_samples": fitted.samples, "held_out_samples": held.samples,
        "held_out_from_s": float(held.t[0]), "held_out_to_s": float(held.t[-1]),
        "non_physical_bodies": len(result.non_physical),
        "offsets": {joint: terms_["offset"] for joint, terms_
                    in result.joint_parameters.items() if "offset" in terms_},
        "seconds": seconds}


def speed(robot: str, samples: int, repeat: int) -> dict:
    """Median seconds of each method on ``samples`` samples of the simulated arm."""
    from armdyn.identification.terms import base_of
    from armdyn.urdf import robot_urdf

    arm = armdyn.load_urdf(robot_urdf(robot))
    start = time.perf_counter()
    base = base_of(arm)
    arm.dynamics().regressor_kernels(tuple(DEFAULT_TERMS.split(",")))
    setup = time.perf_counter() - start
    start = time.perf_counter()
    trajectory = excite(arm, duration=samples / 100.0, rate=100.0, iterations=20)
    excitation = time.perf_counter() - start
    sys.path.insert(0, str(REPO / "examples"))  # the simulated arm is an example script
    import identify_design_arm as example

    truth = example.Truth(arm, seed=0)
    inputs = {"q, τ (filtered)": example.simulate(truth, trajectory.measurements()),
              "q, dq, ddq, τ": example.simulate(truth, trajectory.measurements(),
                                                keep_derivatives=True)}
    seconds = {}
    for method in FIT_METHODS:
        for name, data in inputs.items():
            identify(arm, data, method=method)  # warm-up (CVXPY's import, first solve)
            seconds.setdefault(method, {})[name] = _median_seconds(
                lambda: identify(arm, data, method=method), repeat)
    return {"robot": robot, "joints": arm.dof, "base_parameters": base.count,
            "samples": samples, "repeat": repeat, "goal_s": GOAL, "seconds": seconds,
            "setup_s": setup, "excitation_s": excitation}


def _percent(value: float) -> str:
    return f"{100 * value:.2f} %"


def markdown(document: dict) -> str:
    """The tables of a result document (:func:`main`'s JSON)."""
    lines = []
    part = document.get("panda")
    if part and "skipped" in part:
        lines += [f"Panda: skipped ({part['skipped']}).", ""]
    elif part:
        first = part["fits"][0]
        lines += [f"Panda (Gaz et al. 2019, trajectory 1, as recorded): fitted on "
                  f"{first['fitted_samples']} samples, held out {first['held_out_samples']} "
                  f"(t = {first['held_out_from_s']:.1f}–{first['held_out_to_s']:.1f} s, the "
                  f"last {part['held_out_fraction']:.0%}); ‖τ − τ̂‖/‖τ‖ over all joints", "",
                  "| URDF | fit | method | joint terms | held out | fitted | URDF as given, held "
                  "out | non-physical bodies | seconds |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for fit in part["fits"]:
            lines.append(f"| {fit['urdf']} | {fit['fit']} | {fit['method']} | "
                         f"{', '.join(fit['joint_terms'])} "
                         f"| {_percent(fit['held_out_error'])} | "
                         f"{_percent(fit['fitted_error'])} | "
                         f"{_percent(fit['urdf_held_out_error'])} | "
                         f"{fit['non_physical_bodies']} | {fit['seconds']:.1f} |")
        lines.append(f"| | the paper's constrained fit | | | "
                     f"{_percent(part['paper_held_out_error'])} | | | | |")
        lines += [""] + [f"armdyn said: {note}" for note in part["warnings"]] + [""]
    part = document.get("speed")
    if part:
        inputs = list(next(iter(part["seconds"].values())))
        lines += [f"{part['robot']}: {part['joints']} joints, {part['base_parameters']} base "
                  f"parameters (armature, viscous, Coulomb), {part['samples']:,} samples; "
                  f"median of {part['repeat']} runs", "",
                  "| method | " + " | ".join(inputs) + " | goal |",
                  "|---|" + "---|" * len(inputs) + "---|"]
        for method, cells in part["seconds"].items():
            worst = max(cells.values())
            met = "" if worst <= part["goal_s"] or part["samples"] > 10_000 else " (missed)"
            lines.append(f"| {method} | " + " | ".join(f"{s:.2f} s" for s in cells.values())
                         + f" | ≤ {part['goal_s']:g} s{met} |")
        lines += ["", f"Not in the figures: derivation, compilation and base parameters "
                  f"{part['setup_s']:.1f} s (once per arm, then cached); the excitation's "
                  f"optimisation {part['excitation_s']:.1f} s."]
    machine = document["machine"]
    lines += ["", f"CPU: {machine['cpu']} ({machine['cores']} cores); "
              + ", ".join(f"{k} {v}" for k, v in document["versions"].items())
              + f"; git {document['git'] or 'unknown'}; {document['created']}"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> str:
    """Measure, write the JSON and the markdown, print and return the markdown."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ur5", help="the speed section's robot (ur5)")
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", default=str(REPO / "benchmarks" / "results"), metavar="DIR")
    parser.add_argument("--no-panda", action="store_true", help="skip the Panda recording")
    parser.add_argument("--no-speed", action="store_true", help="skip the timing")
    args = parser.parse_args(argv)
    document = {"schema": SCHEMA,
                "created": datetime.datetime.now(datetime.timezone.utc).isoformat(
                    timespec="seconds"),
                "machine": {"cpu": cpu_model(), "cores": os.cpu_count()},
                "versions": versions(("scipy", "cvxpy", "clarabel")), "git": git_revision()}
    if not args.no_panda:
        document["panda"] = panda()
    if not args.no_speed:
        document["speed"] = speed(args.robot, args.samples, args.repeat)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "identification.json").write_text(json.dumps(document, indent=1) + "\n")
    text = markdown(document)
    (out / "identification.md").write_text(text)
    print(text)
    return text


if __name__ == "__main__":
    main()

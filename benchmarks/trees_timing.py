"""Whole robots (trees, floating bases) against Pinocchio, beside issue 26's targets.

Usage: python benchmarks/trees_timing.py [--only KEY ...] [--out DIR] [--print-only]
(default every robot of ROBOTS); writes benchmarks/results/trees.json and trees.md (--out
DIR elsewhere; --print-only writes nothing). Builds are CPU-heavy: run it with ``nice``.

One process. For each robot, loaded with no options (the whole tree) on a fixed base or a free
flyer (``root_joint="free-flyer"``, Pinocchio's ``JointModelFreeFlyer``): the time to load,
derive and compile M, C, g, τ and ddq (the first ``arm.dynamics()`` and its first call) in an
empty model cache, then medians of alternating samples (armdyn.bench.timing) of one call from
Python, one state as 1-D float64 arrays (random unit quaternions for a free flyer), of
armdyn's M, τ, g, C, ddq against Pinocchio's crba, rnea, computeGeneralizedGravity,
computeCoriolisMatrix, aba on the same model. The targets: ≤ 1× (≤ 0.5× for arms with
grippers); builds ≤ 30 s TALOS reduced, ≤ 60 s TALOS full v2, ≤ 10 s a quadruped. No
assertions.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import os
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import armdyn
from armdyn.bench.suite import machine_info
from armdyn.bench.timing import compare_per_call, ratio
from armdyn.checks.reference import PinocchioReference
from armdyn.compiled.floating_state import virtual_chain
from armdyn.urdf.example_robots import robot_urdf

RESULTS = Path(__file__).resolve().parent / "results"


@dataclasses.dataclass(frozen=True)
class Robot:
    """One row: ``source`` a robot of example-robot-data, or ``"dual_panda"`` (built here)."""

    key: str
    label: str
    source: str
    root_joint: str = "fixed"
    target: float = 1.0          # per-call ratio to Pinocchio
    build_target_s: float | None = None


ROBOTS = (
    Robot("talos", "TALOS reduced", "talos", build_target_s=30.0),
    Robot("talos_ff", "TALOS reduced, free flyer", "talos", "free-flyer", build_target_s=30.0),
    Robot("talos_full", "TALOS full v2", "talos_full", build_target_s=60.0),
    Robot("anymal_ff", "ANYmal, free flyer", "anymal", "free-flyer", build_target_s=10.0),
    Robot("solo12", "Solo-12", "solo12", build_target_s=10.0),
    Robot("solo12_ff", "Solo-12, free flyer", "solo12", "free-flyer", build_target_s=10.0),
    Robot("tiago", "TIAGo", "tiago"),
    Robot("baxter", "Baxter", "baxter"),
    Robot("dual_panda", "two Pandas (with fingers)", "dual_panda"),
    Robot("panda", "Panda with its fingers", "panda", target=0.5),
    Robot("ur5_gripper", "UR5 with its gripper (ur5_gripper: fixed)", "ur5_gripper", target=0.5),
)
QUANTITIES = (("M", "crba"), ("tau", "rnea"), ("g", "computeGeneralizedGravity"),
              ("C", "computeCoriolisMatrix"), ("ddq", "aba"))


def dual_panda_urdf() -> str:
    """Two Pandas of example-robot-data (with their fingers) on one torso link, 0.8 m apart."""
    text = Path(robot_urdf("panda")).read_text()
    body = text[text.index(">", text.index("<robot")) + 1:text.rindex("</robot>")]
    arms = []
    for side, y in (("left", 0.4), ("right", -0.4)):
        # every link and joint name starts with panda_: prefix them (and their references)
        arms.append(re.sub(r'"panda_', f'"{side}_panda_', body))
        arms.append(f'<joint name="{side}_mount" type="fixed"><parent link="torso"/>'
                    f'<child link="{side}_panda_link0"/><origin xyz="0 {y} 0" rpy="0 0 0"/>'
                    "</joint>")
    torso = ('<link name="torso"><inertial><mass value="10"/><origin xyz="0 0 0"/>'
             '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>')
    return f'<?xml version="1.0"?>\n<robot name="dual_panda">{torso}{"".join(arms)}</robot>\n'


def load(robot: Robot):
    """The robot as armdyn loads it with no options (but its root joint)."""
    if robot.source == "dual_panda":
        return armdyn.load_urdf_string(dual_panda_urdf(), source="dual_panda.urdf",
                                       root_joint=robot.root_joint)
    return armdyn.load_urdf(robot_urdf(robot.source), root_joint=robot.root_joint)


def states(arm, count: int, seed: int = 0) -> list:
    """(q, v, a) of random states: joints in [-1, 1], a random unit quaternion for a base."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = rng.uniform(-1, 1, arm.nq)
        if arm.nq != arm.dof:  # a free flyer
            quaternion = rng.normal(size=4)
            q[3:7] = quaternion / np.linalg.norm(quaternion)
        out.append((q, rng.uniform(-1, 1, arm.nv), rng.uniform(-1, 1, arm.nv)))
    return out


def shape(arm) -> dict:
    """Size and depth of the tree the model is built on (a free flyer's virtual chain)."""
    chain = virtual_chain(arm.chain) if arm.chain.root_joint != "fixed" else arm.chain
    depths = [len(chain.supports(i)) for i in range(chain.dof)]
    return {"joints": arm.dof, "nv": arm.nv, "depth": max(depths), "sum_depth": sum(depths),
            "ends": len(arm.chain.tips)}


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its children waited for (the compiler jobs)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def measure(robot: Robot, calls: int = 3000) -> dict:
    """One robot's build time (empty cache) and per-call table."""
    os.environ["ARMDYN_CACHE_DIR"] = tempfile.mkdtemp(prefix="armdyn-trees-")
    start, cpu = time.perf_counter(), _cpu_seconds()
    arm = load(robot)
    dyn = arm.dynamics()
    drawn = states(arm, 16)
    dyn.M(drawn[0][0])
    build, build_cpu = time.perf_counter() - start, _cpu_seconds() - cpu
    ref = PinocchioReference(arm)
    model, data = ref.model, ref.data
    theirs = [(ref.to_q(q), ref.to_v(v), ref.to_v(a)) for q, v, a in drawn]
    with_tau = [(q, v, dyn.tau(q, v, a)) for q, v, a in drawn]
    their_tau = [(ref.to_q(q), ref.to_v(v), ref.to_v(t)) for q, v, t in with_tau]
    pinocchio = {"M": lambda q: pin.crba(model, data, q),
                 "tau": lambda q, v, a: pin.rnea(model, data, q, v, a),
                 "g": lambda q: pin.computeGeneralizedGravity(model, data, q),
                 "C": lambda q, v: pin.computeCoriolisMatrix(model, data, q, v),
                 "ddq": lambda q, v, t: pin.aba(model, data, q, v, t)}
    arguments = {"M": 1, "tau": 3, "g": 1, "C": 2, "ddq": 3}
    per_call = {}
    for name, their_name in QUANTITIES:
        k = arguments[name]
        ours = [s[:k] for s in (with_tau if name == "ddq" else drawn)]
        other = [s[:k] for s in (their_tau if name == "ddq" else theirs)]
        timing = compare_per_call({"armdyn": (getattr(dyn, name), ours),
                                   "pinocchio": (pinocchio[name], other)}, calls=calls)
        a, p = timing["armdyn"].median, timing["pinocchio"].median
        per_call[name] = {"pinocchio_call": their_name, "armdyn_us": a, "pinocchio_us": p,
                          "ratio": ratio(a, p)}
    return {"key": robot.key, "label": robot.label, "source": robot.source,
            "root_joint": robot.root_joint, **shape(arm), "backend": dyn.backend,
            "build_s": build, "build_cpu_s": build_cpu, "build_target_s": robot.build_target_s,
            "timings": {k: float(v) for k, v in dyn.timings.items()},
            "target": robot.target, "per_call": per_call}


def scaling(rows: list[dict]) -> dict:
    """Least-squares fits of log build CPU time on log size: joints, and Σ depth (M's entries).

    Σ depth (every joint's supporting joints, itself included) is the count of M's structural
    non-zeros below its diagonal: the work of the recursions over the tree.
    """
    built = [row for row in rows if row.get("build_cpu_s", 0) > 0]
    fits = {}
    for measure_name in ("nv", "sum_depth"):
        x = np.log([row[measure_name] for row in built])
        y = np.log([row["build_cpu_s"] for row in built])
        if len(built) < 3 or np.ptp(x) == 0:
            return {}
        slope, intercept = np.polyfit(x, y, 1)
        residual = y - (slope * x + intercept)
        r2 = 1 - float(np.sum(residual**2)) / float(np.sum((y - y.mean())**2))
        fits[measure_name] = {"exponent": float(slope), "coefficient_s": float(math.exp(intercept)),
                              "r2": r2}
    return fits


def _cell(entry: dict, target: float) -> str:
    missed = " (missed)" if entry["ratio"] > target else ""
    return f"{entry['ratio']:.2f}×{missed}"


def _build_cell(row: dict) -> str:
    target = row["build_target_s"]
    cpu = f" / {row['build_cpu_s']:.1f}" if "build_cpu_s" in row else ""
    if target is None:
        return f"{row['build_s']:.1f}{cpu}"
    missed = " (missed)" if row["build_s"] > target else ""
    return f"{row['build_s']:.1f}{cpu} (≤ {target:g}){missed}"


def markdown(document: dict) -> str:
    """The table of ``trees.json``: ratios to Pinocchio and build times beside their targets."""
    names = " | ".join(f"{name} / `{their}`" for name, their in QUANTITIES)
    lines = ["Per call from Python, one state as 1-D float64 arrays: armdyn's time over "
             "Pinocchio's (medians of alternating samples, one process; less is faster), "
             "target beside it; build: load, derive and compile with an empty cache, wall "
             "seconds (the target's) / CPU seconds of the process and its compiler jobs (what "
             "a busy machine does not inflate). Depth: the most joints on a path from the "
             "base (a free flyer's six virtual joints included).", "",
             f"| robot | joints (nv) | depth | {names} | target | build s (wall / CPU) |",
             "|---|---|---|" + "---|" * len(QUANTITIES) + "---|---|"]
    for row in document["robots"]:
        cells = " | ".join(_cell(row["per_call"][name], row["target"]) for name, _ in QUANTITIES)
        lines.append(f"| {row['label']} | {row['joints']} ({row['nv']}) | {row['depth']} | "
                     f"{cells} | ≤ {row['target']:g}× | {_build_cell(row)} |")
    fits = document.get("scaling") or {}
    if fits:
        nv, depth = fits["nv"], fits["sum_depth"]
        better = ("the depth-weighted size fits better" if depth["r2"] > nv["r2"]
                  else "the size alone fits better")
        lines += ["", f"Build time (CPU) grows about as nv^{nv['exponent']:.1f} with the tree's "
                  f"size (R² {nv['r2']:.2f}) and as (Σ depth)^{depth['exponent']:.1f} with the "
                  "sum over joints of their supporting joints, M's structural non-zeros "
                  f"(R² {depth['r2']:.2f}): {better} (least squares on the logs of the "
                  f"{len(document['robots'])} rows)."]
    machine, versions = document["machine"], document["versions"]
    lines += ["", f"Measured {document['date']} ({machine['cpu']}, {machine['cores']} cores, "
              f"load average {document['load_average']:.1f} at the start; armdyn "
              f"{versions['armdyn']}, Pinocchio {versions['pinocchio']}, Python "
              f"{machine['python']}). Source: `benchmarks/results/trees.json`, written by "
              "`python benchmarks/trees_timing.py`."]
    return "\n".join(lines) + "\n"


def print_row(row: dict) -> None:
    """One robot's figures on stdout."""
    print(f"{row['label']}: {row['joints']} joints (nv {row['nv']}), depth {row['depth']}; "
          f"build (empty cache) {row['build_s']:.1f} s, CPU {row.get('build_cpu_s', 0):.1f} s")
    print(f"  {'quantity':<10} {'armdyn µs':>10} {'Pinocchio µs':>13} {'ratio':>6}")
    for name, entry in row["per_call"].items():
        print(f"  {name:<10} {entry['armdyn_us']:>10.2f} {entry['pinocchio_us']:>13.2f} "
              f"{entry['ratio']:>6.2f}")
    sys.stdout.flush()


def _merged(path: Path, document: dict) -> dict:
    """``document`` with the rows of an earlier ``path`` it did not measure, in ROBOTS order."""
    if not path.exists():
        return document
    rows = {row["key"]: row for row in json.loads(path.read_text())["robots"]}
    rows.update({row["key"]: row for row in document["robots"]})
    order = [r.key for r in ROBOTS]
    merged = sorted(rows.values(), key=lambda row: order.index(row["key"])
                    if row["key"] in order else len(order))
    return {**document, "robots": merged, "scaling": scaling(merged)}


def main(argv: list[str] | None = None) -> int:
    """Measure the robots, print them, and write trees.json and trees.md."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=[r.key for r in ROBOTS],
                        help="these rows only")
    parser.add_argument("--out", default=str(RESULTS), help="folder of trees.json, trees.md")
    parser.add_argument("--print-only", action="store_true", help="write no files")
    args = parser.parse_args(argv)
    load_average = os.getloadavg()[0]
    print(f"armdyn {armdyn.__version__}, Pinocchio {pin.__version__}")
    rows = []
    for robot in ROBOTS:
        if args.only and robot.key not in args.only:
            continue
        rows.append(measure(robot))
        print_row(rows[-1])
    document = {"date": datetime.date.today().isoformat(), "machine": machine_info(),
                "load_average": load_average,
                "versions": {"armdyn": armdyn.__version__, "pinocchio": pin.__version__},
                "robots": rows, "scaling": scaling(rows)}
    if not args.print_only:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        document = _merged(out / "trees.json", document)
        (out / "trees.json").write_text(json.dumps(document, indent=1) + "\n")
        (out / "trees.md").write_text(markdown(document))
        print(f"wrote {out / 'trees.json'} and {out / 'trees.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

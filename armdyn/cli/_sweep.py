"""The example-robot-data sweep: ``armdyn validate --robot NAME`` on every robot, one row each.

Each robot is validated by the command line itself, ``armdyn validate --robot NAME --samples N
--json FILE`` with no other option, in a process of its own (a new session, killed with its
compiler jobs after ``timeout`` seconds) with an empty model cache of its own, so that the
build time is that of a first use: the derive and compile seconds the cache entries record
(``meta.json``), summed. A row is

* ``PASS``: every quantity matches Pinocchio (exit 0);
* ``FAIL``: a quantity does not (exit 1; the worst one is the reason), or the run did not
  finish: out of time, or an exit code that is neither a result nor a refusal (4, 5, a crash);
* ``REFUSED``: armdyn refuses the robot (exit 2 or 3: several actuated paths without
  ``--tip``, a mimic joint on the chain, a non-physical inertia, ...), its one-line error the
  reason.

A robot refused for a non-physical inertia gets a second row with ``--allow-nonphysical``
(the issue's target: it validates then). Robots that example-robot-data loads with a free
flyer get a ``--root-joint free-flyer`` row once :data:`armdyn.loading.ROOT_JOINTS` has that name
(:func:`sweep_modes`: the hook for the floating-base work).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from armdyn._provenance import cpu_model, git_revision, versions
from armdyn.errors import InputError, one_line
from armdyn.loading import ROOT_JOINTS
from armdyn.urdf.example_robots import free_flyer, robot_names

__all__ = ["DEFAULT_SWEEP_SAMPLES", "DEFAULT_TIMEOUT", "SWEEP_SCHEMA", "SweepRow",
           "refusal_causes", "sweep_document", "sweep_markdown", "sweep_modes", "sweep_robot",
           "sweep_robots"]

SWEEP_SCHEMA = "armdyn.robots-sweep/1"
# Random states per robot (plus the 6 hand-picked ones): few, the sweep is about coverage.
DEFAULT_SWEEP_SAMPLES = 5
# Seconds one robot's validation may take, build included, before it is killed (a FAIL).
DEFAULT_TIMEOUT = 600.0
# The reason of a row is cut to this many characters in the table (the JSON keeps it whole).
REASON_CHARS = 160
# Exit codes of armdyn validate: a result (0 pass, 1 mismatch) or a refusal (2 usage, 3 URDF).
_PASS, _MISMATCH, _REFUSALS = 0, 1, (2, 3)
# The flag a non-physical inertia's error names as the way out.
_ALLOW = "--allow-nonphysical"


@dataclass
class SweepRow:
    """One ``armdyn validate`` run of the sweep.

    Attributes:
        robot: example-robot-data's loader name.
        mode: ``"default"`` (no option), ``"allow-nonphysical"`` or ``"free-flyer"``.
        options: the options after ``--robot NAME --samples N`` (empty for the default).
        result: ``PASS``, ``FAIL`` or ``REFUSED``.
        dof: joints of the validated model (None when refused or unfinished).
        build_s: derive + compile seconds with an empty cache (summed over the models built).
        wall_s: the whole run's seconds (import, build, Pinocchio, the states).
        worst: ``(quantity, relative error)`` of the largest relative error, or None.
        reason: one line: why it failed or was refused ("" for a pass).
        exit_code: the process's exit code (None: killed when out of time).
    """

    robot: str
    mode: str
    options: list[str]
    result: str
    dof: int | None = None
    build_s: float | None = None
    wall_s: float = 0.0
    worst: tuple[str, float] | None = None
    reason: str = ""
    exit_code: int | None = None
    joint_names: list[str] = field(default_factory=list)

    def line(self) -> str:
        """The row as one line of text: robot, mode, result, dof, times, worst error, reason."""
        worst = f"{self.worst[1]:.1e} ({self.worst[0]})" if self.worst else "-"
        build = f"{self.build_s:.1f}" if self.build_s is not None else "-"
        dof = str(self.dof) if self.dof is not None else "-"
        return (f"{self.robot:<27} {self.mode:<17} {self.result:<7} {dof:>4} {build:>7} "
                f"{self.wall_s:>7.1f}  {worst:<18} {_short(self.reason)}")


HEADER = (f"{'robot':<27} {'mode':<17} {'result':<7} {'dof':>4} {'build s':>7} {'wall s':>7}  "
          f"{'worst rel. error':<18} reason")


def sweep_modes(name: str) -> list[tuple[str, list[str]]]:
    """The runs a robot gets besides those a refusal calls for: ``(mode, options)`` pairs.

    ``("default", [])`` always; ``("free-flyer", ["--root-joint", "free-flyer"])`` for a robot
    example-robot-data loads with a free flyer, once armdyn models that root joint.
    """
    modes: list[tuple[str, list[str]]] = [("default", [])]
    if "free-flyer" in ROOT_JOINTS and free_flyer(name):
        modes.append(("free-flyer", ["--root-joint", "free-flyer"]))
    return modes


def sweep_robot(name: str, mode: str = "default", options: Iterable[str] = (),
                samples: int = DEFAULT_SWEEP_SAMPLES, timeout: float = DEFAULT_TIMEOUT,
                cache_dir: str | os.PathLike[str] | None = None) -> SweepRow:
    """Run ``armdyn validate --robot NAME --samples N --json FILE [options]`` in a new process.

    Args:
        name: a robot of :func:`~armdyn.urdf.example_robots.robot_names`.
        mode: the row's label for ``options``.
        options: more options of ``armdyn validate`` (none for the sweep's default row).
        samples: random states.
        timeout: seconds before the process (and its compiler jobs) is killed.
        cache_dir: the model cache to use; None: an empty one of its own, removed after
            (the build time is then that of a first use).
    """
    options = list(options)
    own_cache = cache_dir is None
    work = Path(tempfile.mkdtemp(prefix="armdyn-sweep-"))
    cache = work / "cache" if own_cache else Path(cache_dir)  # type: ignore[arg-type]
    report_path = work / "report.json"
    command = [sys.executable, "-m", "armdyn", "validate", "--robot", name, "--samples",
               str(samples), "--json", str(report_path), *options]
    env = {**os.environ, "ARMDYN_CACHE_DIR": str(cache)}
    row = SweepRow(name, mode, options, "FAIL")
    start = time.perf_counter()
    try:
        # A session of its own: on timeout the whole group (cc jobs too) is killed.
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                 text=True, env=env, start_new_session=True)
        try:
            _, err = child.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(child.pid, signal.SIGKILL)
            child.communicate()
            row.wall_s = time.perf_counter() - start
            row.reason = f"out of time: killed after {timeout:g} s"
            return row
        row.wall_s = time.perf_counter() - start
        row.exit_code = child.returncode
        _classify(row, err, report_path)
        if own_cache:
            row.build_s = _build_seconds(cache)
        return row
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _classify(row: SweepRow, err: str, report_path: Path) -> None:
    """Fill the row's result, dof, worst error and reason from the exit code and the report."""
    errors = [line for line in err.splitlines() if line.startswith("armdyn: error:")]
    last = errors[-1] if errors else (err.strip().splitlines() or [""])[-1]
    if row.exit_code in _REFUSALS:
        row.result = "REFUSED"
        row.reason = _reason(last)
        return
    if row.exit_code not in (_PASS, _MISMATCH) or not report_path.exists():
        row.reason = f"exit {row.exit_code}: {_reason(last)}"
        return
    report = json.loads(report_path.read_text())
    row.joint_names = list(report["joint_names"])
    row.dof = len(row.joint_names)
    quantities = report["quantities"]
    if quantities:
        worst = max(quantities, key=lambda q: q["max_rel_error"])
        row.worst = (worst["name"], float(worst["max_rel_error"]))
    failed = [q for q in quantities if not q["passed"]]
    row.result = "PASS" if report["passed"] and row.exit_code == _PASS else "FAIL"
    if failed:
        first = failed[0]
        row.reason = one_line(
            f"{len(failed)} of {len(quantities)} quantities differ: {first['name']} by "
            f"{first['max_abs_error']:.3g} ({first['max_rel_error']:.3g} relative)"
            + (f": {first['problem']}" if first.get("problem") else "")
            + (f"; {first['note']}" if first.get("note") else ""))
    else:  # a pass that needed more than rtol says how it was judged (forward dynamics)
        noted = [q for q in quantities if q.get("note")]
        if noted:
            row.reason = one_line(f"{', '.join(q['name'] for q in noted)}: {noted[0]['note']}")


def _reason(line: str) -> str:
    """An error line without ``armdyn: error:`` and the robot's label (the row names both)."""
    text = line.removeprefix("armdyn: error: ")
    if text.startswith("robot ") and "): " in text:
        text = text.split("): ", 1)[1]
    return one_line(text.strip())


def _short(text: str) -> str:
    return text if len(text) <= REASON_CHARS else text[:REASON_CHARS - 3] + "..."


def _build_seconds(cache: Path) -> float | None:
    """Derive + compile seconds the cache's new entries record, summed (None: none built)."""
    total, found = 0.0, False
    for meta in cache.glob("models/*/meta.json"):
        try:
            timings = json.loads(meta.read_text()).get("timings") or {}
        except (OSError, ValueError):
            continue
        total += sum(float(seconds) for seconds in timings.values())
        found = True
    return total if found else None


def sweep_robots(names: Iterable[str] | None = None, samples: int = DEFAULT_SWEEP_SAMPLES,
                 timeout: float = DEFAULT_TIMEOUT,
                 cache_dir: str | os.PathLike[str] | None = None,
                 on_row: Callable[[SweepRow], None] | None = None) -> list[SweepRow]:
    """Validate each robot (default: every one with a URDF), its rows in order.

    Each robot gets the rows of :func:`sweep_modes`, and one with ``--allow-nonphysical``
    when its default run is refused for a non-physical inertia. ``on_row`` is called with
    each row as it is done (to print it).

    Raises:
        InputError: a name that is not a robot of example-robot-data.
    """
    known = robot_names()
    names = known if names is None else list(names)
    unknown = [name for name in names if name not in known]
    if unknown:
        raise InputError(one_line(f"robots sweep: unknown robot(s) {', '.join(unknown)}; "
                                  f"armdyn robots lists the {len(known)} robots"))
    rows = []
    for name in names:
        for mode, options in sweep_modes(name):
            row = sweep_robot(name, mode, options, samples, timeout, cache_dir)
            rows.append(row)
            if on_row is not None:
                on_row(row)
            if mode == "default" and row.result == "REFUSED" and _ALLOW in row.reason:
                again = sweep_robot(name, "allow-nonphysical", [_ALLOW], samples, timeout,
                                    cache_dir)
                rows.append(again)
                if on_row is not None:
                    on_row(again)
    return rows


def sweep_document(rows: list[SweepRow], samples: int, timeout: float,
                   every_robot: bool = False) -> dict:
    """The sweep as a JSON document: the rows, the counts, the machine and versions.

    ``every_robot``: the rows are of every robot (not a chosen few), as the table then says.
    """
    default = [row for row in rows if row.mode == "default"]
    return {
        "schema": SWEEP_SCHEMA,
        "every_robot": every_robot,
        "samples": samples,
        "timeout_s": timeout,
        "counts": {result: sum(row.result == result for row in default)
                   for result in ("PASS", "FAIL", "REFUSED")},
        "machine": {"cpu": cpu_model(), "cores": os.cpu_count()},
        "versions": versions(("example-robot-data",)),
        "git_revision": git_revision(),
        "rows": [asdict(row) for row in rows],
    }


# Why a default run was refused, by a phrase of its reason: (phrase, cause), first match wins.
_CAUSES = (("actuated paths", "several actuated paths (a tree: --tip picks a chain)"),
           ("moves no mass or inertia", "a joint that moves no mass (M singular)"),
           (_ALLOW, "a non-physical inertia"),
           ("mimic", "a mimic joint on the chain"),
           ("no actuated joint", "no actuated joint"),
           ("is not supported", "a joint type armdyn does not model"))


def refusal_causes(rows: Iterable[dict]) -> dict[str, int]:
    """``{cause: default runs refused for it}`` of a document's rows, most frequent first."""
    counts: dict[str, int] = {}
    for row in rows:
        if row["mode"] == "default" and row["result"] == "REFUSED":
            cause = next((c for phrase, c in _CAUSES if phrase in row["reason"]), "other")
            counts[cause] = counts.get(cause, 0) + 1
    return dict(sorted(counts.items(), key=lambda item: -item[1]))


def _rerun_sentence(rerun: dict, sweep_versions: dict) -> str:
    """`` Re-run later: a, b (…).``: the robots one ``--merge`` replaced, with what it ran."""
    changed = [f"{name} {version}" for name, version in rerun["versions"].items()
               if sweep_versions.get(name) != version]
    stamp = ", ".join([*changed, f"revision {rerun['git_revision'][:10]}",
                       f"at most {rerun['timeout_s']:g} s"])
    return f" Re-run later: {', '.join(rerun['robots'])} ({stamp})."


def sweep_markdown(document: dict) -> str:
    """The sweep as a markdown section: the counts and causes, then a table row per run."""
    counts = document["counts"]
    machine = document["machine"]
    found = document["versions"]
    which = ("each of the {} robots of example-robot-data {} with a URDF" if
             document.get("every_robot") else "{} robots of example-robot-data {}")
    lines = [
        f"`armdyn validate --robot NAME --samples {document['samples']}` on "
        + which.format(sum(counts.values()), found.get("example-robot-data", ""))
        + ", no other option: "
        f"**{counts['PASS']} PASS, {counts['FAIL']} FAIL, {counts['REFUSED']} REFUSED** "
        f"(armdyn {found.get('armdyn', '?')}, Pinocchio {found.get('pinocchio', '?')}; "
        f"{machine['cpu']}, {machine['cores']} cores; each robot in a process of its own with "
        f"an empty model cache, at most {document['timeout_s']:g} s). Rows in italics are the "
        "extra runs: `--allow-nonphysical` for a robot refused for its inertias."
        + "".join(_rerun_sentence(rerun, found) for rerun in document.get("reruns", [])),
        "",
        "Refused for: " + ("; ".join(f"{cause} {count}" for cause, count in
                                     refusal_causes(document["rows"]).items()) or "nothing")
        + ".",
        "",
        "| robot | result | dof | build (s) | wall (s) | worst relative error | reason |",
        "|---|---|---:|---:|---:|---|---|",
    ]
    for row in document["rows"]:
        extra = row["mode"] != "default"
        name = f"*{row['robot']} {' '.join(row['options'])}*" if extra else row["robot"]
        worst = (f"{row['worst'][1]:.1e} ({row['worst'][0]})" if row["worst"] else "–")
        build = f"{row['build_s']:.1f}" if row["build_s"] is not None else "–"
        dof = str(row["dof"]) if row["dof"] is not None else "–"
        reason = _short(row["reason"]).replace("|", "\\|")
        lines.append(f"| {name} | {row['result']} | {dof} | {build} | {row['wall_s']:.1f} "
                     f"| {worst} | {reason} |")
    return "\n".join(lines) + "\n"

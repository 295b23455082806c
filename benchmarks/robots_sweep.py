"""Every robot of example-robot-data validated against Pinocchio with no options, recorded.

    python benchmarks/robots_sweep.py [--samples N] [--timeout S] [--only NAME,...]

Runs ``armdyn robots --validate`` (the sweep of :mod:`armdyn.cli._sweep`: ``armdyn validate
--robot NAME --samples N`` in a process of its own per robot, with an empty model cache, killed
after ``--timeout`` seconds) and writes ``benchmarks/results/robots.json`` (every row, the
machine and versions) and ``benchmarks/results/robots.md`` (the table the docs' robots guide
includes). Heavy: it builds a model per robot that validates; run it with ``nice`` on a shared
machine. ``--only`` writes the files too, for a partial run (the table says so); with
``--merge`` it replaces only those robots' rows of the recorded files instead (re-running the
robots a change affects, never the whole sweep), the counts recomputed and the re-run's versions,
revision and time limit recorded beside the sweep's (``reruns``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from armdyn.cli import main as armdyn_main
from armdyn.cli._sweep import DEFAULT_SWEEP_SAMPLES, DEFAULT_TIMEOUT, sweep_markdown

RESULTS = Path(__file__).resolve().parent / "results"


def main(argv=None) -> int:
    """Run the sweep and write the results; the exit code of ``armdyn robots --validate``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=DEFAULT_SWEEP_SAMPLES)
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT)
    parser.add_argument("--only", metavar="NAME,...", help="these robots only")
    parser.add_argument("--merge", action="store_true",
                        help="with --only: replace those robots' rows in the recorded results")
    args = parser.parse_args(argv)
    if args.merge and not args.only:
        parser.error("--merge goes with --only")
    target = RESULTS / "robots.json"
    if args.merge:  # before the run, not after it: a sweep row can take many minutes
        check_samples(json.loads(target.read_text()), args.samples)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "robots.json" if args.merge else target
        command = ["robots", "--validate", "--samples", str(args.samples), "--timeout",
                   str(args.timeout), "--json", str(out)]
        if not args.merge:
            command += ["--markdown", str(RESULTS / "robots.md")]
        if args.only:
            command += ["--only", args.only]
        code = armdyn_main(command)
        if args.merge:
            document = merged(json.loads(target.read_text()), json.loads(out.read_text()))
            target.write_text(json.dumps(document, indent=1) + "\n")
            (RESULTS / "robots.md").write_text(sweep_markdown(document))
    return code


def check_samples(recorded: dict, samples: int) -> None:
    """Exit with a line when a re-run's ``--samples`` is not the recorded sweep's."""
    if recorded["samples"] != samples:
        raise SystemExit(f"--merge: the recorded sweep used --samples {recorded['samples']}, "
                         f"this run {samples}; run with the same --samples")


def merged(recorded: dict, new: dict) -> dict:
    """``recorded`` with the rows of ``new``'s robots replaced by ``new``'s, counts recomputed.

    A robot's new rows take the place of its old ones (a robot not recorded goes last); the
    samples must match. The document keeps the recorded sweep's versions, revision and time
    limit; the re-run's are added to its ``reruns`` (the robots, versions, revision and time
    limit of each ``--merge``), which the table states beside the sweep's.
    """
    check_samples(recorded, new["samples"])
    robots = {row["robot"] for row in new["rows"]}
    rows, placed = [], set()
    for row in recorded["rows"]:
        if row["robot"] not in robots:
            rows.append(row)
        elif row["robot"] not in placed:
            placed.add(row["robot"])
            rows += [r for r in new["rows"] if r["robot"] == row["robot"]]
    rows += [r for r in new["rows"] if r["robot"] not in placed]
    default = [row for row in rows if row["mode"] == "default"]
    counts = {result: sum(row["result"] == result for row in default)
              for result in ("PASS", "FAIL", "REFUSED")}
    rerun = {"robots": sorted(robots), "versions": new["versions"],
             "git_revision": new["git_revision"], "timeout_s": new["timeout_s"]}
    # A robot re-run again is stated once, with its latest run.
    earlier = [{**r, "robots": [n for n in r["robots"] if n not in robots]}
               for r in recorded.get("reruns", [])]
    reruns = [r for r in earlier if r["robots"]] + [rerun]
    return {**recorded, "rows": rows, "counts": counts, "reruns": reruns}

if __name__ == "__main__":
    sys.exit(main())

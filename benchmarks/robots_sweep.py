"""Every robot of example-robot-data validated against Pinocchio with no options, recorded.

    python benchmarks/robots_sweep.py [--samples N] [--timeout S] [--only NAME,...]

Runs ``armdyn robots --validate`` (the sweep of :mod:`armdyn.cli._sweep`: ``armdyn validate
--robot NAME --samples N`` in a process of its own per robot, with an empty model cache, killed
after ``--timeout`` seconds) and writes ``benchmarks/results/robots.json`` (every row, the
machine and versions) and ``benchmarks/results/robots.md`` (the table the docs' robots guide
includes). Heavy: it builds a model per robot that validates; run it with ``nice`` on a shared
machine. ``--only`` runs those robots again and merges their rows into the existing results
(:func:`armdyn.cli._sweep.merge_sweep`: every other robot's rows are kept, the counts are
recomputed, the document's ``reruns`` and the table say which robots were run again), with the
existing results' ``--samples`` and ``--timeout`` unless given.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from armdyn.cli import main as armdyn_main
from armdyn.cli._sweep import DEFAULT_SWEEP_SAMPLES, DEFAULT_TIMEOUT, merge_sweep, sweep_markdown

RESULTS = Path(__file__).resolve().parent / "results"


def main(argv=None) -> int:
    """Run the sweep and write the results; the exit code of ``armdyn robots --validate``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=None,
                        help=f"default {DEFAULT_SWEEP_SAMPLES} (with --only: the results')")
    parser.add_argument("--timeout", type=float, default=None,
                        help=f"default {DEFAULT_TIMEOUT:g} s (with --only: the results')")
    parser.add_argument("--only", metavar="NAME,...",
                        help="these robots only, merged into the existing results")
    args = parser.parse_args(argv)
    results, table = RESULTS / "robots.json", RESULTS / "robots.md"
    existing = json.loads(results.read_text()) if args.only else {}
    samples = args.samples if args.samples is not None else existing.get(
        "samples", DEFAULT_SWEEP_SAMPLES)
    timeout = args.timeout if args.timeout is not None else existing.get(
        "timeout_s", DEFAULT_TIMEOUT)
    command = ["robots", "--validate", "--samples", str(samples), "--timeout", str(timeout)]
    if not args.only:
        return armdyn_main(command + ["--json", str(results), "--markdown", str(table)])
    with tempfile.TemporaryDirectory() as work:
        rerun_path = Path(work) / "rerun.json"
        code = armdyn_main(command + ["--only", args.only, "--json", str(rerun_path)])
        if code != 0:
            return code
        merged = merge_sweep(existing, json.loads(rerun_path.read_text()))
    results.write_text(json.dumps(merged, indent=1) + "\n")
    table.write_text(sweep_markdown(merged))
    return 0


if __name__ == "__main__":
    sys.exit(main())

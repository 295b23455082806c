"""Every robot of example-robot-data validated against Pinocchio with no options, recorded.

    python benchmarks/robots_sweep.py [--samples N] [--timeout S] [--only NAME,...]

Runs ``armdyn robots --validate`` (the sweep of :mod:`armdyn.cli._sweep`: ``armdyn validate
--robot NAME --samples N`` in a process of its own per robot, with an empty model cache, killed
after ``--timeout`` seconds) and writes ``benchmarks/results/robots.json`` (every row, the
machine and versions) and ``benchmarks/results/robots.md`` (the table the docs' robots guide
includes). Heavy: it builds a model per robot that validates; run it with ``nice`` on a shared
machine. ``--only`` writes the files too, for a partial run (the table says so).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from armdyn.cli import main as armdyn_main
from armdyn.cli._sweep import DEFAULT_SWEEP_SAMPLES, DEFAULT_TIMEOUT

RESULTS = Path(__file__).resolve().parent / "results"


def main(argv=None) -> int:
    """Run the sweep and write the results; the exit code of ``armdyn robots --validate``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=DEFAULT_SWEEP_SAMPLES)
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT)
    parser.add_argument("--only", metavar="NAME,...", help="these robots only")
    args = parser.parse_args(argv)
    command = ["robots", "--validate", "--samples", str(args.samples), "--timeout",
               str(args.timeout), "--json", str(RESULTS / "robots.json"), "--markdown",
               str(RESULTS / "robots.md")]
    if args.only:
        command += ["--only", args.only]
    return armdyn_main(command)


if __name__ == "__main__":
    sys.exit(main())

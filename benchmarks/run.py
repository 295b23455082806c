"""Reproduce the figures of benchmarks/README.md, and check them against the goals.

    python benchmarks/run.py            # 1.5-2.5 minutes on 2 cores
    python benchmarks/run.py --readme   # ... and paste the tables into benchmarks/README.md

Writes benchmarks/results/bench.json, bench.md, time_vs_joints.png and batch_vs_N.png
(or into --out DIR). Takes every option of ``armdyn bench`` (e.g. ``--quick``,
``--robot ur5``, ``--no-scaling``); without a URDF or --robot it measures the design
arm, UR5, Panda and a generated general 7-DoF arm, plus generated chains of 1 to 10
joints and the long chains of 12, 20 and 30 (armdyn.bench.long_chains; --no-long-chains
skips them). Unlike ``armdyn bench`` it adds the goals (armdyn.bench.targets: each for named
models and, for batched figures, one N), as met, missed or not measured.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from armdyn.bench import check_targets, long_chains
from armdyn.cli import bench

HERE = Path(__file__).resolve().parent
README = HERE / "README.md"
START, END = "<!-- bench:start -->", "<!-- bench:end -->"


def main(argv: list[str] | None = None) -> int:
    """Measure, add the goals, write the results (and with --readme the README's tables)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    bench.add_arguments(parser)
    parser.add_argument("--out", metavar="DIR", default=str(HERE / "results"),
                        help="folder of the results (default benchmarks/results)")
    parser.add_argument("--readme", action="store_true",
                        help=f"replace the tables between {START} and {END} in {README.name}")
    long_chains.add_arguments(parser)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    args.json = args.json or str(out / "bench.json")
    args.markdown = args.markdown or str(out / "bench.md")
    args.plots = args.plots or str(out)
    document = bench.measure(args)
    document["targets"] = check_targets(document)
    long_chains.measure_into(document, args, bench.progress)
    bench.write(document, args)
    long_chains.write(document, args)
    if args.readme:
        table = Path(args.markdown).read_text()
        text = README.read_text()
        pattern = re.compile(re.escape(START) + ".*?" + re.escape(END), re.DOTALL)
        if not pattern.search(text):
            print(f"{README}: no {START} ... {END} section to replace", file=sys.stderr)
            return 1
        README.write_text(pattern.sub(lambda _: f"{START}\n{table}{END}", text))
    return 0


if __name__ == "__main__":
    sys.exit(main())

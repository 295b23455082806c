"""Reproduce the figures of benchmarks/README.md, and check them against the goals.

    python benchmarks/run.py            # 1.5-2.5 minutes on 2 cores
    python benchmarks/run.py --readme   # ... and paste the tables into benchmarks/README.md
                                        # and the README's "Speed" section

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
from armdyn.bench.markdown import speed_summary
from armdyn.cli import bench

HERE = Path(__file__).resolve().parent
README = HERE / "README.md"
START, END = "<!-- bench:start -->", "<!-- bench:end -->"
# The tables of the top-level README's "Speed" section.
TOP_README = HERE.parent / "README.md"
SPEED_START, SPEED_END = "<!-- speed:start -->", "<!-- speed:end -->"


def replace_section(path: Path, start: str, end: str, text: str) -> bool:
    """Put ``text`` between the markers ``start`` and ``end`` of ``path``; False: no markers."""
    content = path.read_text()
    pattern = re.compile(re.escape(start) + ".*?" + re.escape(end), re.DOTALL)
    if not pattern.search(content):
        print(f"{path}: no {start} ... {end} section to replace", file=sys.stderr)
        return False
    path.write_text(pattern.sub(lambda _: f"{start}\n{text}{end}", content))
    return True


def main(argv: list[str] | None = None) -> int:
    """Measure, add the goals, write the results (and with --readme the README's tables)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    bench.add_arguments(parser)
    parser.add_argument("--out", metavar="DIR", default=str(HERE / "results"),
                        help="folder of the results (default benchmarks/results)")
    parser.add_argument("--readme", action="store_true",
                        help=f"replace the tables between {START} and {END} in "
                        f"benchmarks/{README.name}, and between {SPEED_START} and {SPEED_END} "
                        "in the top-level README")
    parser.add_argument("--no-long-chains", action="store_true",
                        help="skip the generated arms of "
                             f"{', '.join(str(n) for n in long_chains.LONG_CHAIN_JOINTS)} joints "
                             f"(with --quick: one of {long_chains.QUICK_JOINTS[0]} joints; "
                             "measured only without a URDF or --robot)")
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
        if not replace_section(README, START, END, Path(args.markdown).read_text()):
            return 1
        if document["robots"] and not replace_section(TOP_README, SPEED_START, SPEED_END,
                                                      speed_summary(document)):
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

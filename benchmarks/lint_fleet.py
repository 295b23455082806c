"""False alarms of ``armdyn lint`` on example-robot-data: each robot with meshes, as installed.

    python benchmarks/lint_fleet.py [--json PATH] [ROBOT ...]

Lints every robot of example-robot-data whose URDF names at least one mesh (the chain armdyn
picks for ``--robot``; robots with several actuated paths link by link) and prints, per robot,
its links, the links with an error, the errors and warnings by id and how many meshes were
measured (collision meshes, visual ones where a link has no collision geometry) and not found;
then the
false-alarm rate: links with an error over links checked, and robots with an error over robots.
These files are taken as correct, so every error is a false alarm or a real slip in the file
(the README's lint section says which).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter

from lxml import etree

from armdyn.checks.plausibility import ERROR, lint
from armdyn.errors import ArmdynError
from armdyn.urdf.example_robots import robot_names, robot_urdf


def _meshed(path) -> tuple[int, int]:
    root = etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True))
    return len(root.findall("link")), len(list(root.iter("mesh")))


def main(argv=None) -> int:
    """Lint the robots, print the table and the rates; 0 always (a measurement, not a test)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="*", help="robots to lint (default: every meshed one)")
    parser.add_argument("--json", metavar="PATH", help="write the per-robot figures as JSON")
    args = parser.parse_args(argv)
    rows, links_total, links_bad, robots_bad = [], 0, 0, 0
    for name in args.robots or robot_names():
        path = robot_urdf(name)
        links, meshes = _meshed(path)
        if not meshes:
            continue
        share = next((str(p) for p in path.parents if p.name == "example-robot-data"), None)
        start = time.perf_counter()
        try:
            report = lint(path,
                          package_paths={"example-robot-data": share} if share else None)
        except ArmdynError as exc:  # the import refuses the file: not a lint finding
            print(f"{name}: refused on import: {exc}", file=sys.stderr)
            continue
        seconds = time.perf_counter() - start
        errors = [f for f in report.findings if f.level == ERROR]
        bad = sorted({f.name for f in errors if f.element == "link"})
        missing = sum(f.id == "geometry-missing" for f in report.findings)
        not_found = sum(f.message.count(" not found (") for f in report.findings
                        if f.id == "geometry-missing")
        warnings = Counter(f.id for f in report.findings if f.level == "warning"
                           and f.id != "dynamics-not-modelled")
        found = sum(int(f.value) for f in report.findings if f.id == "mesh-found")
        rows.append({"robot": name, "links": links, "meshes": meshes, "meshes_used": found,
                     "meshes_not_found": not_found, "warnings": dict(warnings),
                     "links_without_geometry_checks": missing, "links_with_error": len(bad),
                     "errors": dict(Counter(f.id for f in errors)), "error_links": bad,
                     "seconds": round(seconds, 2)})
        links_total += links
        links_bad += len(bad)
        robots_bad += bool(errors)
    print("| robot | links | meshes measured / named | not found | links with an error | "
          "errors by id | warnings by id (without dynamics-not-modelled) | s |")
    print("|---|---:|---:|---:|---:|---|---|---:|")
    for row in rows:
        ids = ", ".join(f"{k} {v}" for k, v in sorted(row["errors"].items())) or "–"
        warned = ", ".join(f"{k} {v}" for k, v in sorted(row["warnings"].items())) or "–"
        print(f"| {row['robot']} | {row['links']} | {row['meshes_used']}/{row['meshes']} | "
              f"{row['meshes_not_found']} | {row['links_with_error']} | {ids} | {warned} | "
              f"{row['seconds']:.1f} |")
    print(f"\nlinks with an error: {links_bad}/{links_total} "
          f"({100.0 * links_bad / max(links_total, 1):.2f} %); robots with an error: "
          f"{robots_bad}/{len(rows)}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"robots": rows, "links": links_total, "links_with_error": links_bad,
                       "robots_with_error": robots_bad}, handle, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())

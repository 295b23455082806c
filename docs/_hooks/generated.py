"""The parts of the docs that are generated, never typed: MkDocs hook and generator functions.

A page asks for a generated part with an HTML comment on a line of its own::

    <!-- generated: cli-reference -->

and :func:`on_page_markdown` (MkDocs runs it for every page, ``hooks:`` in ``mkdocs.yml``)
puts the markdown of that part in its place. The parts:

* ``cli-reference``: every ``armdyn`` command from its argparse parser (usage, options,
  defaults, help);
* ``exit-codes``: :class:`armdyn.cli.exit_codes.ExitCode` and the error classes that map to
  each code (:data:`armdyn.cli.exit_codes.EXIT_CODES`);
* ``api-reference``: one mkdocstrings ``:::`` block per name of ``armdyn.__all__`` (and
  ``armdyn.PinocchioReference``), grouped;
* ``design-arm-table``: the parameters of ``urdf/design_arm.toml`` (``urdf/generate.py``);
* ``machine``, ``speed-summary``, ``performance``, ``derivative-figures``, ``targets``: the
  machine and tables of ``benchmarks/results/bench.json`` (:mod:`armdyn.bench.markdown`); each
  table but the goals names its machine itself;
* ``identification-panda``, ``identification-speed``: the two sections of
  ``benchmarks/results/identification.md`` (the real Panda recording; the seconds of 10⁴
  samples), each with its machine line, as ``benchmarks/identification.py`` writes them from
  ``identification.json``; ``identification-offsets``: the torque offsets of that run's Panda
  fits with an offset;
* ``frames-speed``: ``benchmarks/results/frames.md``, as ``benchmarks/frames_timing.py``
  writes it from ``frames.json`` (frame functions against Pinocchio, beside issue 27's
  targets);
* ``trees-speed``: ``benchmarks/results/trees.md``, as ``benchmarks/trees_timing.py`` writes it
  from ``trees.json`` (whole robots, trees and free flyers, against Pinocchio and their build
  times, beside issue 26's targets).

The functions take no MkDocs objects, so that ``tests/docs/`` can call them without MkDocs.
"""

from __future__ import annotations

import argparse
import functools
import json
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "benchmarks" / "results"
BENCH_JSON = RESULTS / "bench.json"
IDENTIFICATION_JSON = RESULTS / "identification.json"
MARKER = re.compile(r"^<!-- generated: ([a-z-]+) -->$", re.MULTILINE)
# Plots of benchmarks/results/ copied into the site, under performance/.
PLOTS = ("time_vs_joints.png", "batch_vs_N.png")


def _cell(text: str) -> str:
    """Text for a markdown table cell: pipes escaped, one line."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _option_names(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest}`"
    metavar = ""
    if action.nargs != 0:
        if action.choices and not action.metavar:
            metavar = " " + "\\|".join(str(choice) for choice in action.choices)
        else:
            metavar = " " + (action.metavar or action.dest.upper())
    return ", ".join(f"`{name}{metavar}`" for name in action.option_strings)


def _default(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, [], argparse.SUPPRESS):
        return ""
    return f"`{action.default}`"


def _command_section(name: str, summary: str, parser: argparse.ArgumentParser) -> list[str]:
    parser.formatter_class = functools.partial(parser.formatter_class, width=88)
    usage = parser.format_usage().removeprefix("usage: ").rstrip().replace("\n" + " " * 7, "\n")
    lines = [f"## `armdyn {name}`", "", summary[0].upper() + summary[1:] + ".", "",
             "```text", usage, "```", "", "| argument | default | meaning |", "|---|---|---|"]
    for action in parser._actions:  # argparse keeps no public list of its actions
        if isinstance(action, argparse._HelpAction):
            continue
        lines.append(f"| {_option_names(action)} | {_default(action)} | "
                     f"{_cell(action.help or '')} |")
    return lines + [""]


def cli_reference() -> str:
    """Every ``armdyn`` command: usage line and table of arguments, from its parser."""
    from armdyn.cli import COMMANDS, _parser

    parser = _parser()
    lines = []
    for name, (_, _, summary) in COMMANDS.items():
        lines += _command_section(name, summary, parser.subcommands[name])
    return "\n".join(lines)


# When each exit code happens, by ExitCode name (a new code needs a line here: the tests check).
EXIT_MEANINGS = {
    "OK": "success: every check passed",
    "MISMATCH": "a check failed: validation mismatch, changed dynamics (`check`), an "
                "error finding (`lint`), a disagreement or refusal (`crosscheck`)",
    "USAGE": "usage error: bad arguments, unknown robot, bad data or parameter file",
    "BAD_INPUT_FILE": "bad URDF or snapshot (the line names the file and element), or "
                      "measured data `identify` finds no consistent fit in",
    "MISSING_DEPENDENCY": "an optional dependency is missing (the line names the "
                          "extra to install)",
    "ENVIRONMENT": "the environment failed: no C compiler for `--backend c`, a "
                   "failed compilation, a benchmark's child process failed",
    "INTERRUPTED": "interrupted (Ctrl-C, 128 + SIGINT as shells report it): one line "
                   "`armdyn: interrupted`; running compiler jobs are ended, and the cache "
                   "stays consistent",
}


def exit_codes() -> str:
    """The exit-code table: code, name, the error classes mapped to it."""
    from armdyn.cli.exit_codes import EXIT_CODES, ExitCode

    classes: dict[int, list[str]] = {}
    for errors, code in EXIT_CODES:
        for error in errors if isinstance(errors, tuple) else (errors,):
            classes.setdefault(int(code), []).append(f"`{error.__name__}`")
    lines = ["| code | name | when | error classes |", "|---|---|---|---|"]
    for code in ExitCode:
        when = EXIT_MEANINGS.get(code.name, code.name.lower().replace("_", " "))
        lines.append(f"| {int(code)} | `{code.name}` | {when} | "
                     f"{', '.join(classes.get(int(code), [])) or '–'} |")
    lines += ["", "An error's subclasses map like the class (a `ChainSelectionError` is an "
              "`InputError`: exit 2); the first matching row of "
              "`armdyn.cli.exit_codes.EXIT_CODES` wins."]
    return "\n".join(lines)


# Groups of the API reference: title -> names of armdyn.__all__ (every other name: "Other").
API_GROUPS = {
    "Loading an arm": ["load_urdf", "load_urdf_string", "Arm"],
    "Compiled dynamics": ["Dynamics", "ParametricDynamics", "export_c"],
    "Checks against Pinocchio": ["validate", "ValidationReport", "compare",
                                 "PinocchioReference", "make_snapshot", "check_urdf",
                                 "CheckResult"],
    "Identification": ["excite", "identify", "Identification"],
    "Errors and warnings": ["ArmdynError", "InputError", "UsageError", "URDFError",
                            "SnapshotError", "SingularMassMatrixError", "MissingDependencyError",
                            "BackendError", "CompilationError", "PinocchioMismatchError",
                            "ArmdynWarning", "URDFWarning", "NonPhysicalWarning",
                            "FallbackWarning"],
}
# Where a name of the public surface is defined (mkdocstrings renders it from there).
_EXTRA = {"PinocchioReference": "armdyn.checks.reference.PinocchioReference"}


def public_names() -> list[str]:
    """``armdyn.__all__`` without ``__version__``, plus ``PinocchioReference``."""
    import armdyn

    return [name for name in armdyn.__all__ if name != "__version__"] + ["PinocchioReference"]


def api_reference() -> str:
    """One ``::: armdyn.NAME`` block per public name, in the groups of :data:`API_GROUPS`."""
    import armdyn

    names = public_names()
    grouped = [name for group in API_GROUPS.values() for name in group]
    groups = dict(API_GROUPS)
    rest = [name for name in names if name not in grouped]
    if rest:
        groups["Other"] = rest
    lines = [f"`armdyn.__version__` is `{armdyn.__version__}`.", ""]
    for title, members in groups.items():
        lines += [f"## {title}", ""]
        for name in members:
            if name not in names:
                continue
            target = _EXTRA.get(name, f"armdyn.{name}")
            lines += [f"::: {target}", "    options:", "      heading_level: 3", ""]
    return "\n".join(lines)


def _bench_document() -> dict:
    return json.loads(BENCH_JSON.read_text())


def _machine_line(document: dict) -> str:
    machine, versions = document["machine"], document["versions"]
    revision = (document.get("armdyn_git") or "?")[:10]
    return (f"Measured by `python benchmarks/run.py` ({document['mode']} run, "
            f"{document['created'][:10]}, armdyn {versions.get('armdyn', '?')} at git "
            f"{revision}, Pinocchio {versions.get('pinocchio', '?')}) on {machine['cpu']}, "
            f"{machine['cores']} cores, Python {machine['python']}, "
            f"{machine.get('c_compiler') or 'no C compiler'} `{machine.get('c_flags', '')}`. "
            "Source: `benchmarks/results/bench.json`.")


def speed_summary() -> str:
    """The README's headline tables (:func:`armdyn.bench.markdown.speed_summary`)."""
    from armdyn.bench.markdown import speed_summary as summary

    return summary(_bench_document())


def performance() -> str:
    """Every table of ``bench.json``, as ``benchmarks/run.py`` writes ``bench.md``; the plots.

    Per call, build, derivatives, threads, scaling, long chains, goals.
    """
    from armdyn.bench.long_chains import long_chain_markdown
    from armdyn.bench.markdown import markdown

    document = _bench_document()
    text = markdown(document)
    if document.get("long_chains"):
        text += "\n" + long_chain_markdown(document["long_chains"])
    plots = [name for name in PLOTS if (RESULTS / name).exists()]
    if plots:
        text += "\n## Plots\n\n" + "\n\n".join(
            f"![{name}](performance/{name})" for name in plots) + "\n"
    return text


_DERIVATIVE_LABELS = {"tau_derivatives": "`tau_derivatives` / `computeRNEADerivatives`",
                      "ddq_derivatives": "`ddq_derivatives` / `computeABADerivatives`",
                      "g_derivative": "`g_derivative` / `computeGeneralizedGravityDerivatives`"}


def _count(value) -> str:
    return f"{value:,}" if isinstance(value, int) else "–"


def derivative_figures() -> str:
    """The derivatives per robot: one call and batched (ratios), build, kernel operations."""
    from armdyn.bench.markdown import _ROBOT_LABELS

    document = _bench_document()
    robots = [robot for robot in document["robots"] if "derivatives" in robot]
    if not robots:
        return "*`benchmarks/results/bench.json` has no derivative figures.*"
    header = "| | " + " | ".join(_ROBOT_LABELS.get(r["name"], r["name"]) for r in robots) + " |"
    lines = [_machine_line(document), "", header, "|---|" + "---|" * len(robots)]
    for quantity, label in _DERIVATIVE_LABELS.items():
        if not all(quantity in robot["per_call"] for robot in robots):
            continue
        lines.append(f"| {label}, one call | "
                     + " | ".join(f"{r['per_call'][quantity]['ratio']:.2f}×" for r in robots)
                     + " |")
        sizes = [row["N"] for row in robots[0]["batched"][quantity]]
        size = 10_000 if 10_000 in sizes else sizes[-1]  # the N of the goals
        cells = []
        for robot in robots:
            row = next(row for row in robot["batched"][quantity] if row["N"] == size)
            pin = robot["per_call"][quantity]["pinocchio"]["median_us"]
            cells.append(f"{row['armdyn']['median_us'] / pin:.3f}×")
        lines.append(f"| {label.split(' / ')[0]} batched (N = {size:,}), per state / one "
                     "Pinocchio call | " + " | ".join(cells) + " |")
    lines.append("| derivative build on first use (empty cache), s | "
                 + " | ".join(f"{r['derivatives']['build_s']:.2f}" for r in robots) + " |")
    from armdyn.bench.workload import TIMED

    kernels = [k for k in robots[0]["derivatives"]["operations"] if k not in TIMED]
    for kernel in kernels:
        lines.append(f"| operations of kernel `{kernel}` | "
                     + " | ".join(_count(r["derivatives"]["operations"].get(kernel))
                                  for r in robots) + " |")
    return "\n".join(lines) + "\n"


def targets() -> str:
    """The goals ``benchmarks/run.py`` checked, met or missed, from ``bench.json``."""
    from armdyn.bench.markdown import _targets_table

    document = _bench_document()
    if not document.get("targets"):
        return "*`benchmarks/results/bench.json` has no goals.*"
    return "\n".join(_targets_table(document["targets"])) + "\n"


def design_arm_table() -> str:
    """The parameters of the arm of the design (``python urdf/generate.py --table``)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("urdf_generate", REPO / "urdf" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.table_text(module.load())


def _identification_script():
    """``benchmarks/identification.py`` as a module (its :func:`markdown` writes the tables)."""
    import importlib.util

    path = REPO / "benchmarks" / "identification.py"
    spec = importlib.util.spec_from_file_location("benchmarks_identification", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _identification_part(part: str) -> str:
    document = json.loads(IDENTIFICATION_JSON.read_text())
    if not document.get(part):
        return f"*`benchmarks/results/identification.json` has no {part} section.*"
    other = {"panda": "speed", "speed": "panda"}[part]
    return _identification_script().markdown({**document, other: None})


def identification_panda() -> str:
    """The real Panda recording's table of ``identification.md``, with its machine line."""
    return _identification_part("panda")


def identification_speed() -> str:
    """The seconds of identification (per method and input) of ``identification.md``."""
    return _identification_part("speed")


def identification_offsets() -> str:
    """The Panda fits' identified torque offsets per joint, N·m (fits without one left out)."""
    document = json.loads(IDENTIFICATION_JSON.read_text())
    fits = [fit for fit in (document.get("panda") or {}).get("fits", []) if fit.get("offsets")]
    if not fits:
        return "*`benchmarks/results/identification.json` has no fit with offsets.*"
    joints = list(fits[0]["offsets"])
    lines = ["| URDF | fit | " + " | ".join(f"`{joint}`" for joint in joints) + " |",
             "|---|---|" + "---|" * len(joints)]
    for fit in fits:  # round(x, 2) + 0.0: no "-0.00"
        lines.append(f"| {_cell(fit['urdf'])} | {_cell(fit['fit'])} | " + " | ".join(
            f"{round(fit['offsets'][joint], 2) + 0.0:.2f}" for joint in joints) + " |")
    return "\n".join(lines) + "\n\nSource: `benchmarks/results/identification.json`.\n"


def frames_speed() -> str:
    """``benchmarks/results/frames.md``: the frame functions' figures beside their targets."""
    path = RESULTS / "frames.md"
    if not path.exists():
        return ("*`benchmarks/results/frames.md` is not there: run "
                "`python benchmarks/frames_timing.py`.*")
    return path.read_text()


def trees_speed() -> str:
    """``benchmarks/results/trees.md``: whole robots' figures beside issue 26's targets."""
    path = RESULTS / "trees.md"
    if not path.exists():
        return ("*`benchmarks/results/trees.md` is not there: run "
                "`python benchmarks/trees_timing.py`.*")
    return path.read_text()


def machine() -> str:
    """Where and when ``bench.json`` was measured: CPU, cores, versions, compiler and flags."""
    return _machine_line(_bench_document())


GENERATORS = {
    "machine": machine,
    "frames-speed": frames_speed,
    "trees-speed": trees_speed,
    "design-arm-table": design_arm_table,
    "cli-reference": cli_reference,
    "exit-codes": exit_codes,
    "api-reference": api_reference,
    "speed-summary": speed_summary,
    "performance": performance,
    "derivative-figures": derivative_figures,
    "targets": targets,
    "identification-panda": identification_panda,
    "identification-speed": identification_speed,
    "identification-offsets": identification_offsets,
}


def expand(markdown: str, where: str = "") -> str:
    """``markdown`` with every ``<!-- generated: NAME -->`` line replaced by its part."""
    def replace(match: re.Match) -> str:
        name = match.group(1)
        if name not in GENERATORS:
            raise ValueError(f"{where}: unknown generated part {name!r}; known: "
                             + ", ".join(GENERATORS))
        return GENERATORS[name]()

    return MARKER.sub(replace, markdown)


def on_page_markdown(markdown, page, config, files):  # MkDocs hook
    """Put the generated parts into the page."""
    return expand(markdown, page.file.src_uri)


def on_files(files, config):  # MkDocs hook
    """Add the benchmark plots of ``benchmarks/results/`` to the site under ``performance/``."""
    from mkdocs.structure.files import File

    for name in PLOTS:
        path = RESULTS / name
        if path.exists():
            files.append(File.generated(config, f"performance/{name}", abs_src_path=str(path)))
    return files

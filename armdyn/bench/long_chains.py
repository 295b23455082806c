"""Long chains: generated general arms of 12, 20 and 30 joints against Pinocchio.

For each arm (:func:`armdyn.bench.general_urdf`, seed 0): the build from an empty cache in a
fresh process (:func:`armdyn.bench.builds.measure_build`), the per-call time of every quantity
against Pinocchio in one process (:meth:`armdyn.bench.workload.Workload.per_call`), and the
arithmetic operations of every kernel after common-subexpression elimination. The goals beside
them (:data:`LONG_CHAIN_TARGETS`): every quantity per call ≤ Pinocchio, and the build ≤ 10 s at
20 joints, ≤ 20 s at 30. ``benchmarks/run.py`` adds the section to its document
(its option ``--no-long-chains``; :func:`measure_into`, :func:`write`).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from armdyn.bench.builds import cache_at, measure_build
from armdyn.bench.suite import Config, generated_model, jsonable
from armdyn.bench.targets import Target, check_targets
from armdyn.bench.workload import PER_CALL_STATES, PINOCCHIO_FUNCTIONS, TIMED, Workload
from armdyn.compiled.build import compile_dynamics
from armdyn.loading import load_urdf

LONG_CHAIN_JOINTS = (12, 20, 30)
QUICK_JOINTS = (3,)  # --quick: one short chain, a few seconds
BUILD_TARGETS_S = {20: 10.0, 30: 20.0}


def long_chain_figures(joints=LONG_CHAIN_JOINTS, config: Config = Config(),
                       progress=None) -> list[dict]:
    """Build seconds, per-call figures and operation counts of the generated arms.

    Args:
        joints: their joint counts.
        config: calls and warm-up of the per-call figures (:class:`armdyn.bench.Config`).
        progress: called with a line of text before each step (None: silent).

    Returns:
        One JSON-ready entry per arm: ``name``, ``dof``, ``build`` (as
        :func:`~armdyn.bench.builds.measure_build`), ``per_call`` (as
        :meth:`~armdyn.bench.workload.Workload.per_call`) and ``operations`` ({kernel: count}).
    """
    # Deferred: SymEngine (65 ms) and a derivation, which only the operation counts need.
    from armdyn.codegen.c_source import kernel_operations
    from armdyn.symbolic.equations import derive

    say = progress or (lambda message: None)
    folder = Path(tempfile.mkdtemp(prefix="armdyn-long-chains-"))
    entries = []
    try:
        for count in joints:
            spec = generated_model(count, folder)
            cache = folder / f"cache_{count}"
            cache.mkdir()
            say(f"{spec.name}: building with an empty cache")
            build = measure_build(spec.path, None, None, cache)
            arm = load_urdf(spec.path)
            with cache_at(cache):
                dynamics = compile_dynamics(arm.chain)
            say(f"{spec.name}: per-call timings")
            per_call = Workload(arm, dynamics, PER_CALL_STATES).per_call(config.calls,
                                                                          config.warmup)
            operations = kernel_operations(derive(arm.chain, dynamics.method))
            entries.append({"name": spec.name, "dof": count, "method": dynamics.method,
                            "source": f"armdyn.bench.general_urdf({count}, seed=0)",
                            "build": build, "per_call": per_call, "operations": operations})
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return jsonable(entries)


def _per_call_ratio(quantity: str):
    return lambda chain: chain["per_call"].get(quantity, {}).get("ratio")


def _names(joints) -> tuple[str, ...]:
    return tuple(f"general_{count}dof" for count in joints)


LONG_CHAIN_TARGETS = tuple(
    Target(f"long chain: single-call {quantity} <= Pinocchio {PINOCCHIO_FUNCTIONS[quantity]}",
           _names(LONG_CHAIN_JOINTS), 1.0, "x Pinocchio", _per_call_ratio(quantity))
    for quantity in TIMED) + tuple(
    Target(f"long chain: URDF -> compiled, empty cache <= {limit:g} s", _names((count,)), limit,
           "s", lambda chain: chain["build"]["total_s"])
    for count, limit in BUILD_TARGETS_S.items())


def long_chain_targets(chains: list[dict]) -> list[dict]:
    """The rows of :data:`LONG_CHAIN_TARGETS` (as :func:`armdyn.bench.check_targets`)."""
    return check_targets({"robots": chains}, LONG_CHAIN_TARGETS)


def long_chain_markdown(chains: list[dict]) -> str:
    """The long-chain figures as a markdown table, goals beside them."""
    lines = ["", ("**Long chains** (generated general arms, seed 0): URDF → compiled with an "
             "empty cache in a fresh process (s; of it the C compiler), per call armdyn / "
             "Pinocchio (µs, ratio), and each kernel's operations after elimination of common "
             "subexpressions. Goals: every ratio ≤ 1; build ≤ "
             + ", ".join(f"{limit:g} s at {count} joints"
                         for count, limit in BUILD_TARGETS_S.items()) + "."), "",
             "| arm | build s (compiler) | " + " | ".join(
                 f"{quantity} vs `{PINOCCHIO_FUNCTIONS[quantity]}`" for quantity in TIMED)
             + " | operations |",
             "|---" * (len(TIMED) + 3) + "|"]
    for chain in chains:
        build = chain["build"]
        compiler = build.get("c_compiler_s")
        cells = [f"{build['total_s']:.1f}" + (f" ({compiler:.1f})" if compiler is not None
                                                else "")]
        for quantity in TIMED:
            call = chain["per_call"][quantity]
            cells.append(f"{call['armdyn']['median_us']:.3g} / "
                         f"{call['pinocchio']['median_us']:.3g} ({call['ratio']:.2f})")
        cells.append(", ".join(f"{name} {count:,}" for name, count in chain["operations"].items()))
        lines.append(f"| {chain['dof']} joints | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def measure_into(document: dict, args, progress=None) -> None:
    """Add ``long_chains`` to a benchmark document and their goals to its ``targets``.

    ``args``: the command line of ``benchmarks/run.py`` (``quick``, ``calls``,
    ``no_long_chains``, ``urdf``, ``robot``); nothing is measured with ``--no-long-chains`` or
    when it names a model of its own (like the scaling chains, the section belongs to the
    default set). ``progress``: as for :func:`long_chain_figures`.
    """
    if args.no_long_chains or getattr(args, "urdf", None) or getattr(args, "robot", None):
        return
    config = Config.quick_mode(args.calls) if args.quick else (
        Config(calls=args.calls) if args.calls else Config())
    chains = long_chain_figures(QUICK_JOINTS if args.quick else LONG_CHAIN_JOINTS, config,
                                progress)
    document["long_chains"] = chains
    document["targets"] = list(document.get("targets", [])) + long_chain_targets(chains)


def write(document: dict, args) -> None:
    """Print the long-chain table and append it to the ``--markdown`` file (if measured)."""
    if "long_chains" not in document:
        return
    table = long_chain_markdown(document["long_chains"])
    if args.json != "-":
        sys.stdout.write(table)
    if args.markdown:
        path = Path(args.markdown)
        path.write_text(path.read_text() + table)

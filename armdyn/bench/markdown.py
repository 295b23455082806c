"""The benchmark document (:func:`armdyn.bench.benchmark_suite`) as markdown tables."""

from __future__ import annotations

from armdyn._version import __version__
from armdyn.bench.operations import fraction_of_peak
from armdyn.bench.timing import ratio
from armdyn.bench.workload import TIMED, TIMED_DERIVATIVES


def _us(value: float) -> str:
    return f"{value:.3g}" if value < 100 else f"{value:.0f}"


def _spread(timing: dict) -> str:
    return f"{_us(timing['median_us'])} [{_us(timing['p25_us'])}–{_us(timing['p75_us'])}]"


def _number(value) -> str:
    if isinstance(value, str):
        return value
    return f"{value:.3g}"


def markdown(document: dict) -> str:
    """The results as markdown tables: per call and batched, build, scaling.

    A document that carries goals (``benchmarks/run.py`` adds them, see
    :mod:`armdyn.bench.targets`) gets a table of them too.
    """
    lines = _header(document)
    robots = document["robots"]
    peak = document["machine"].get("peak_operations_per_ns")
    if robots:
        lines += _per_call_table(robots, peak=peak) + _build_table(robots)
        if all("derivatives" in robot for robot in robots):
            lines += _derivatives_table(robots, peak)
        loaded = [robot for robot in robots if "threads_under_load" in robot]
        if loaded:
            lines += _under_load_table(loaded)
        if any("parametric" in robot for robot in robots):
            lines += _parametric_table([robot for robot in robots if "parametric" in robot])
        if any("joint_terms" in robot for robot in robots):
            lines += _joint_terms_table([robot for robot in robots if "joint_terms" in robot])
    scaling = document.get("scaling") or []
    if scaling:
        lines += _scaling_table(scaling)
    targets = document.get("targets") or []
    if targets:
        lines += _targets_table(targets)
    return "\n".join(lines) + "\n"


_ROBOT_LABELS = {"design_arm": "design arm", "ur5": "UR5", "panda": "Panda (7)",
                 "general_7dof": "general 7-DoF"}
_COLUMNS = {"M": "M vs `crba`", "C": "C vs `computeCoriolisMatrix`", "g": "g vs gravity",
            "tau": "τ vs `rnea`", "ddq": "ddq vs `aba`"}


def _power_of_ten(size: int) -> str:
    """10³ for 1000; other numbers as they are."""
    text = str(size)
    if text.startswith("1") and set(text[1:]) <= {"0"} and len(text) > 1:
        return "10" + str(len(text) - 1).translate(str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return text


def speed_summary(document: dict) -> str:
    """The two tables of the README's "Speed" section: per call, and batched τ per state."""
    robots = document["robots"]
    machine = document["machine"]
    where = f" on {machine['cpu']}" if machine.get("cpu") else ""
    when = f", {document['created'][:10]}" if document.get("created") else ""
    lines = [f"Measured at {(document.get('armdyn_git') or '?')[:7]}{where} ({document['mode']} "
             f"run{when}, {machine['cores']} cores, batches on "
             f"{machine.get('batch_threads', 1)} thread(s)).", "",
             "Per call (µs, armdyn / Pinocchio, ratio):", "",
             "| robot | " + " | ".join(_COLUMNS.values()) + " |", "|---|" + "---|" * len(_COLUMNS)]
    for robot in robots:
        cells = []
        for quantity in _COLUMNS:
            call = robot["per_call"][quantity]
            cells.append(f"{call['armdyn']['median_us']:.2f} / "
                         f"{call['pinocchio']['median_us']:.2f} ({call['ratio']:.2f})")
        lines.append(f"| {_ROBOT_LABELS.get(robot['name'], robot['name'])} | "
                     + " | ".join(cells) + " |")
    sizes = [entry["N"] for entry in robots[0]["batched"]["tau"]] if robots else []
    lines += ["", "Batched τ, µs per state, and as a fraction of one Pinocchio `rnea` call "
              "from Python:", "",
              "| robot | " + " | ".join(f"N = {_power_of_ten(size)}" for size in sizes)
              + f" | Pinocchio loop (N = {_power_of_ten(sizes[-1])}) |" if sizes else "",
              "|---|" + "---|" * (len(sizes) + 1)]
    for robot in robots:
        rnea = robot["per_call"]["tau"]["pinocchio"]["median_us"]
        rows = robot["batched"]["tau"]
        lines.append(f"| {_ROBOT_LABELS.get(robot['name'], robot['name'])} | "
                     + " | ".join(f"{row['armdyn']['median_us']:.3f} "
                                  f"({row['armdyn']['median_us'] / rnea:.3f}×)" for row in rows)
                     + f" | {rows[-1]['pinocchio_loop']['median_us']:.2f} |")
    return "\n".join(lines) + "\n"


def _header(document: dict) -> list[str]:
    machine, versions = document["machine"], document["versions"]
    lines = [
        (f"armdyn {versions.get('armdyn', __version__)}{_revision_note(document)} vs Pinocchio "
        f"{versions.get('pinocchio', '?')} ({document['mode']} run, {document['created']}): "
        f"{machine['cpu']}, {machine['cores']} cores, Python {machine['python']}, "
        f"NumPy {versions.get('numpy', '?')}, SymEngine {versions.get('symengine', '?')}, "
        f"{machine.get('c_compiler') or 'no C compiler'} {machine.get('c_flags', '')}."),
        ("Times are medians [quartiles] in µs; ratio = armdyn / Pinocchio (below 1: armdyn "
        "faster). Pinocchio is called from Python on its own coordinates; armdyn's batches "
        f"run on {machine.get('batch_threads', 1)} thread(s), the Pinocchio loop on one."),
        "",
    ]
    if document.get("source_changed_during_run"):
        lines[1:1] = ["**armdyn's source changed during this run: figures may mix versions.**"]
    return lines


def _per_call_table(robots: list[dict], quantities=TIMED,
                    title: str = "**Per call and batched**", peak=None) -> list[str]:
    sizes = [entry["N"] for entry in robots[0]["batched"]["tau"]]
    peak_note = (f"; peak of simple double arithmetic measured at {peak:.2f} operations/ns"
                 if peak else "")
    lines = [f"{title} (ops: arithmetic operations of the C function after "
             "common-subexpression elimination; % peak: ops / kernel-only time against the "
             f"peak{peak_note})", "",
             "| robot | n | quantity | armdyn µs/call | Pinocchio µs/call | ratio | "
             "armdyn kernel only µs/call | ops | % peak | "
             + " | ".join(f"armdyn µs/state N={size:.0e}" for size in sizes)
             + f" | Pinocchio loop µs/state N={sizes[-1]:.0e} | batched / Pinocchio "
             "per call |",
             "|---|---|---|---|---|---|---|---|---|" + "---|" * len(sizes) + "---|---|"]
    for robot in robots:
        for quantity in quantities:
            call = robot["per_call"][quantity]
            rows = robot["batched"][quantity]
            pin = call["pinocchio"]["median_us"]
            lines.append(
                f"| {robot['name']} | {robot['dof']} | {quantity} vs "
                f"`{call['pinocchio_function']}` | {_spread(call['armdyn'])} | "
                f"{_spread(call['pinocchio'])} | {_number(call['ratio'])} | "
                f"{_kernel_cell(call)} | {_operations_cells(robot, quantity, call, peak)} | "
                + " | ".join(_us(row["armdyn"]["median_us"]) for row in rows)
                + f" | {_us(rows[-1]['pinocchio_loop']['median_us'])} | "
                f"{_number(ratio(rows[-1]['armdyn']['median_us'], pin))} |")
    return lines


def _derivatives_table(robots: list[dict], peak=None) -> list[str]:
    """Timings of the derivatives, their build on first use, and the kernels' operations."""
    lines = [""] + _per_call_table(robots, TIMED_DERIVATIVES, "**Derivatives** (per call "
                                   "and batched)", peak)
    kernels = list(robots[0]["derivatives"]["operations"])
    lines += ["", ("**Derivative build and operations** (build on first use, cache holding "
              "the model only, seconds; arithmetic operations of each C kernel after "
              "common-subexpression elimination)"), "",
              "| robot | n | derivative build s | " + " | ".join(kernels) + " |",
              "|---|---|---|" + "---|" * len(kernels)]
    for robot in robots:
        derivatives = robot["derivatives"]
        lines.append(f"| {robot['name']} | {robot['dof']} | {derivatives['build_s']:.2f} | "
                     + " | ".join(str(derivatives["operations"].get(k, "–")) for k in kernels)
                     + " |")
    return lines


def _parametric_table(robots: list[dict]) -> list[str]:
    """The parametric model (p at nominal) against the plain one: τ and M, ratios."""
    return _beside_plain_table(
        robots, "parametric", "**Parametric model** (p = nominal values) against the plain "
        "model: µs per call, batched µs per state; ratio = parametric / plain",
        ("parameters", "parametric µs/call"), lambda figures: str(figures["count"]))


def _joint_terms_table(robots: list[dict]) -> list[str]:
    """The model with joint terms against the plain one: τ and M, ratios."""
    return _beside_plain_table(
        robots, "joint_terms", "**Joint terms** (armature, friction) against the plain model: "
        "µs per call, batched µs per state; ratio = with joint terms / plain",
        ("joint terms", "with µs/call"), lambda figures: ", ".join(figures["kinds"]))


def _beside_plain_table(robots: list[dict], key: str, title: str, headings: tuple,
                        what) -> list[str]:
    """A variant of the model (``robot[key]``) against the plain one, per call and batched.

    ``headings``: the columns naming the variant and its per-call time; ``what(figures)``:
    the variant's cell (its parameter count, its joint terms).
    """
    sizes = [entry["N"] for entry in robots[0][key]["batched"]["tau"]]
    lines = ["", title, "",
             f"| robot | {headings[0]} | build s | quantity | plain µs/call | {headings[1]} | "
             "ratio | " + " | ".join(f"ratio N={size:.0e}" for size in sizes) + " |",
             "|---|---|---|---|---|---|---|" + "---|" * len(sizes)]
    for robot in robots:
        figures = robot[key]
        for quantity, call in figures["per_call"].items():
            lines.append(
                f"| {robot['name']} | {what(figures)} | {figures['build_s']:.2f} | "
                f"{quantity} | {_spread(call['plain'])} | {_spread(call[key])} | "
                f"{_number(call['ratio'])} | "
                + " | ".join(_number(row["ratio"]) for row in figures["batched"][quantity])
                + " |")
    return lines


def _build_table(robots: list[dict]) -> list[str]:
    return ["", "**Build** (fresh process, empty cache; seconds; memory in MB)", "",
            ("| robot | n | load_urdf (yourdfpy import) | derive | compile (codegen + cc) "
            "| URDF → compiled | cached load: load_urdf + dynamics (import armdyn) "
            "| Python peak | compiler peak | Pinocchio model |"),
            "|---|---|---|---|---|---|---|---|---|---|"] + [_build_row(robot) for robot in robots]


def _scaling_table(scaling: list[dict]) -> list[str]:
    size = scaling[0]["batched"]["tau"][0]["N"]
    lines = ["", (f"**Scaling** (generated general chains; µs per call, batched at "
             f"N={size:.0e} in µs per state; ratio armdyn / Pinocchio)"), "",
             ("| n | derive s | compile s | cached load s | peak MB (Python + cc) | "
             "M | C | g | tau | ddq | batched tau | Pinocchio loop rnea |"),
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for model in scaling:
        cells = []
        for quantity in TIMED:
            call = model["per_call"][quantity]
            cells.append(f"{_us(call['armdyn']['median_us'])} / "
                         f"{_us(call['pinocchio']['median_us'])} "
                         f"({_number(call['ratio'])})")
        row = model["batched"]["tau"][0]
        build = model["build"]
        lines.append(
            f"| {model['dof']} | {build['derive_s']:.3f} | {build['compile_s']:.2f} | "
            f"{model['cached_load']['total_s']:.2f} | "
            f"{build['memory']['python_peak_mb']:.0f} + "
            f"{build['memory']['compiler_peak_mb']:.0f} | " + " | ".join(cells)
            + f" | {_us(row['armdyn']['median_us'])} | "
            f"{_us(row['pinocchio_loop']['median_us'])} |")
    return lines


def _targets_table(targets: list[dict]) -> list[str]:
    """The goals benchmarks/run.py checks (``armdyn bench`` documents have none)."""
    lines = ["", ("**Targets** (performance goals of the benchmarks, not tests; a goal whose "
             "model or N this run did not measure is \"not measured\")"), "",
             "| goal | robot | measured | target | measured / target | |",
             "|---|---|---|---|---|---|"]
    for target in targets:
        unit, status = target["unit"], target["status"]
        if target["measured"] is None:
            measured = ratio_cell = "–"
        else:
            measured = f"{_number(target['measured'])} {unit}"
            ratio_cell = _number(target["ratio_to_target"])
        lines.append(f"| {target['goal']} | {target['robot']} | {measured} | "
                     f"{target['threshold']:g} {unit} | {ratio_cell} | "
                     f"{'**missed**' if status == 'missed' else status} |")
    return lines


def _revision_note(document: dict) -> str:
    revision = document.get("armdyn_git")
    if not revision:
        return ""
    return f" (git {revision[:10]}{'+dirty' if revision.endswith('+dirty') else ''})"


def _operations_cells(robot: dict, quantity: str, call: dict, peak) -> str:
    """``ops | % peak`` of one quantity (– where not counted or not measured)."""
    operations = robot.get("operations", {}).get(quantity)
    kernel = call.get("armdyn_kernel")
    if operations is None:
        return "– | –"
    if not (kernel and peak):
        return f"{operations} | –"
    return f"{operations} | {100 * fraction_of_peak(operations, kernel['median_us'], peak):.0f}"


def _under_load_table(robots: list[dict]) -> list[str]:
    """Batches on the threads against one thread per state, quiet and under load."""
    first = robots[0]["threads_under_load"]
    lines = ["", (f"**Threads under load** (µs per state, batches on {first['threads']} "
             f"thread(s) against one thread, repeats alternating; under load: "
             f"{first['competitors']} busy-loop process(es) compete for the cores; ratio = "
             "threads / one thread of the mean times without the slowest tenth, at most 1 is "
             "the goal)"), "",
             "| robot | quantity | N | quiet: threads | quiet: one | quiet ratio | "
             "loaded: threads | loaded: one | loaded ratio | loaded batches over the pool / "
             "alone |", "|---|---|---|---|---|---|---|---|---|---|"]
    for robot in robots:
        figures = robot["threads_under_load"]
        pool = figures.get("pool")
        pool_cell = f"{pool['pooled']} / {pool['alone']}" if pool else "–"
        for quantity, rows in figures["quiet"].items():
            for quiet, loaded in zip(rows, figures["under_load"][quantity]):
                lines.append(
                    f"| {robot['name']} | {quantity} | {quiet['N']} | "
                    f"{_us(quiet['threads']['median_us'])} | "
                    f"{_us(quiet['one_thread']['median_us'])} | {_number(quiet['ratio'])} | "
                    f"{_us(loaded['threads']['median_us'])} | "
                    f"{_us(loaded['one_thread']['median_us'])} | {_number(loaded['ratio'])} | "
                    f"{pool_cell} |")
    return lines


def _kernel_cell(call: dict) -> str:
    kernel = call.get("armdyn_kernel")
    return _us(kernel["median_us"]) if kernel else "–"


def _build_row(robot: dict) -> str:
    build, cached, memory = robot["build"], robot["cached_load"], robot["build"]["memory"]
    compile_cell = f"{build['compile_s']:.2f}"
    if build.get("codegen_s") is not None:
        compile_cell += f" ({build['codegen_s']:.2f} + {build['c_compiler_s']:.2f})"
    return (f"| {robot['name']} | {robot['dof']} | {build['load_urdf_s']:.2f} "
            f"({build['urdf_parser_import_s']:.2f}) | "
            f"{build['derive_s']:.3f} | {compile_cell} | {build['total_s']:.2f} | "
            f"{cached['total_s']:.2f} = {cached['load_urdf_s']:.2f} + "
            f"{cached['dynamics_s']:.3f} ({cached['import_armdyn_s']:.2f}) | "
            f"{memory['python_peak_mb']:.0f} | {memory['compiler_peak_mb']:.0f} | "
            f"{robot['pinocchio_model_s'] * 1e3:.1f} ms |")

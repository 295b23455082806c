"""``armdyn derive URDF|--robot NAME``: print or write the symbolic M, C, g, tau.

By default the straight-line form of the Christoffel derivation: named intermediates, then
the entries (:func:`armdyn.symbolic.sympy_view.straight_line`). ``--form expanded`` (or
``--simplify``) expands each entry in q1..qn, dq1..dqn, round-off constants snapped, with
``trigsimp`` within a time budget. Text, LaTeX or Python (SymPy).
"""

from __future__ import annotations

import math
import sys

from armdyn._files import write_output
from armdyn.cli._options import (
    add_chain_options,
    add_input_options,
    add_joint_terms_options,
    add_parameter_option,
    joint_terms_choice,
    load_arm,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.errors import FrameNotFoundError, UsageError

HELP = "print or write the symbolic M, C, g, tau"


def add_arguments(parser) -> None:
    """Options of ``armdyn derive URDF|--robot NAME``."""
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("--quantity", "-q", choices=("M", "C", "g", "tau"), action="append",
                        help="quantity to print (repeatable; default M and g)")
    parser.add_argument("--entry", metavar="I[,J]", action="append",
                        help="1-based entry to print, e.g. 1,2 (repeatable; default all)")
    parser.add_argument("--format", choices=("text", "latex", "python"), default="text")
    parser.add_argument("--form", choices=("straight", "expanded"), default=None,
                        help="straight-line code with named intermediates (default), or each "
                             "entry expanded in closed form")
    parser.add_argument("--simplify", action="store_true",
                        help="expanded entries, each through sympy.trigsimp (within --budget)")
    parser.add_argument("--budget", type=float, default=10.0, metavar="SECONDS",
                        help="time for trigsimp of one entry (default 10 s; then unsimplified)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")
    add_parameter_option(parser)
    add_joint_terms_options(parser)
    parser.add_argument("--frame", metavar="LINK",
                        help="print this frame's placement and Jacobian instead (straight-line "
                             "code; text or latex)")
    parser.add_argument("--reference", choices=("local_world_aligned", "world", "local"),
                        default="local_world_aligned",
                        help="the Jacobian's reference frame with --frame (Pinocchio's)")


def run(args) -> int:
    """Print the requested entries: straight-line code, or expanded in q1..qn, dq1..dqn."""
    # Deferred: sympy's import costs ~0.3 s (sympy_view), symengine's ~30 ms (christoffel).
    from armdyn.symbolic.equations import derive
    from armdyn.symbolic.sympy_view import SymbolicModel, select_entries, straight_line

    if not (math.isfinite(args.budget) and args.budget > 0):
        raise UsageError(f"armdyn derive: --budget {args.budget:g}: give a positive, finite "
                         "number of seconds for trigsimp of one entry")
    choice = joint_terms_choice(args, "derive")
    arm = load_arm(args, "derive")
    if args.frame is not None:
        return _frame(arm, args)
    chosen = arm.parameter_map(args.parameters) if args.parameters else None
    terms = arm.joint_terms(choice or None) or None
    model = SymbolicModel(derive(arm.chain, "christoffel", arm.parameter_space, chosen,
                                 joint_terms=terms)
                          if chosen else derive(arm.chain, "christoffel", joint_terms=terms))
    lines = [f"# {arm.chain.robot_name}: coordinates " + ", ".join(
        f"q{i + 1} = {name}" for i, name in enumerate(arm.joint_names))]
    if terms:
        lines.append("# joint terms: M + diag(armature), tau + armature ddq + viscous dq + "
                     "coulomb sign(dq): " + "; ".join(
                         f"{kind} " + ", ".join(f"{value:g}" for value in getattr(terms, kind))
                         for kind in terms.kinds))
    if chosen:
        lines.append("# parameters (nominal): " + ", ".join(
            f"{name} = {value:g}" for name, value in zip(chosen.inputs, chosen.nominal)))
    entries = select_entries(arm.dof, args.quantity, args.entry)
    defaults = dict(zip(chosen.inputs, chosen.nominal)) if chosen else None
    if (args.form or ("expanded" if args.simplify else "straight")) == "straight":
        lines += straight_line(model, entries, args.format, defaults)
    else:
        lines += _expanded(model, entries, args, defaults)
    if args.format == "latex":  # LaTeX comments
        lines = ["%" + line[1:] if line.startswith("#") else line for line in lines]
    return _emit(lines, args)


def _emit(lines: list[str], args) -> int:
    """Write the lines to ``-o FILE`` or standard output; exit 0."""
    output = "\n".join(lines) + "\n"
    if args.output:
        write_output(args.output, output, "-o")
    else:
        sys.stdout.write(output)
    return ExitCode.OK


def _frame(arm, args) -> int:
    """``--frame LINK``: the frame's placement and Jacobian as straight-line code."""
    from armdyn.symbolic.frame_view import frame_straight_line  # imports sympy (~0.3 s)

    given = [flag for flag, value in (("--quantity", args.quantity), ("--entry", args.entry),
                                      ("--parameters", args.parameters),
                                      ("--form expanded", args.form == "expanded"),
                                      ("--simplify", args.simplify)) if value]
    if given:
        raise UsageError(f"armdyn derive --frame: {', '.join(given)} not with --frame (it "
                         "prints the frame's placement and Jacobian, straight-line)")
    if args.format == "python":
        raise UsageError("armdyn derive --frame: --format python is not written for frames; "
                         "give --format text or latex")
    if args.frame not in arm.frames:
        raise FrameNotFoundError(args.frame, arm.frames)
    lines = frame_straight_line(arm.chain, args.frame, ("placement", "jacobian"), args.reference,
                                args.format)
    return _emit(lines, args)


def _expanded(model, entries, args, defaults) -> list[str]:
    """Each entry in closed form (round-off snapped), simplified within the budget if asked."""
    from armdyn.symbolic.sympy_view import (  # imports sympy (~0.3 s)
        Writer,
        simplified,
        snap_round_off,
    )

    notes, assignments = [], []
    for quantity, index in entries:
        value = snap_round_off(model.entry(quantity, index))
        label = f"{quantity}[{','.join(str(i + 1) for i in index)}]"
        if args.simplify:
            done = simplified(value, args.budget)
            if done is None:
                notes.append(f"# {label}: trigsimp did not finish within {args.budget:g} s; "
                             "unsimplified")
            else:
                # trigsimp combines terms, which can leave new round-off constants
                value = snap_round_off(done)
        assignments.append((label, value))
    writer = Writer(model, args.format)
    return notes + writer.lines(assignments, [label for label, _ in assignments], entries,
                                defaults)

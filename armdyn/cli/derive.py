"""``armdyn derive URDF|--robot NAME``: print or write the symbolic M, C, g, tau.

Entries of the Christoffel derivation expanded in q1..qn, dq1..dqn, as SymPy text or LaTeX.
"""

from __future__ import annotations

import sys

from armdyn._files import write_output
from armdyn.cli._options import (
    add_chain_options,
    add_input_options,
    add_parameter_option,
    load_arm,
)
from armdyn.cli.exit_codes import ExitCode

HELP = "print or write the symbolic M, C, g, tau"


def add_arguments(parser) -> None:
    """Options of ``armdyn derive URDF|--robot NAME``."""
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("--quantity", "-q", choices=("M", "C", "g", "tau"), action="append",
                        help="quantity to print (repeatable; default M and g)")
    parser.add_argument("--entry", metavar="I[,J]", action="append",
                        help="1-based entry to print, e.g. 1,2 (repeatable; default all)")
    parser.add_argument("--format", choices=("text", "latex"), default="text")
    parser.add_argument("--simplify", action="store_true",
                        help="apply sympy.trigsimp to each entry (slow for large arms)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")
    add_parameter_option(parser)


def run(args) -> int:
    """Print the requested entries, expanded in q1..qn, dq1..dqn."""
    # Deferred: sympy's import costs ~0.3 s (sympy_view), symengine's ~30 ms (christoffel).
    import sympy

    from armdyn.symbolic.equations import derive
    from armdyn.symbolic.sympy_view import SymbolicModel, select_entries

    arm = load_arm(args, "derive")
    chosen = arm.parameter_map(args.parameters) if args.parameters else None
    model = SymbolicModel(derive(arm.chain, "christoffel", arm.parameter_space, chosen)
                          if chosen else derive(arm.chain, "christoffel"))
    lines = [f"# {arm.chain.robot_name}: coordinates " + ", ".join(
        f"q{i + 1} = {name}" for i, name in enumerate(arm.joint_names))]
    if chosen:
        lines.append("# parameters (nominal): " + ", ".join(
            f"{name} = {value:g}" for name, value in zip(chosen.inputs, chosen.nominal)))
    for quantity, index in select_entries(arm.dof, args.quantity, args.entry):
        value = model.entry(quantity, index)
        if args.simplify:
            value = sympy.trigsimp(value)
        label = f"{quantity}[{','.join(str(i + 1) for i in index)}]"
        text = sympy.latex(value) if args.format == "latex" else sympy.sstr(value)
        lines.append(f"{label} = {text}")
    output = "\n".join(lines) + "\n"
    if args.output:
        write_output(args.output, output, "-o")
    else:
        sys.stdout.write(output)
    return ExitCode.OK

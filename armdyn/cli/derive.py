"""``armdyn derive``: print or write the symbolic M, C, g, tau."""

from __future__ import annotations

import sys

from armdyn._files import write_output
from armdyn.cli._options import add_chain_options, load_arm
from armdyn.errors import UsageError

HELP = "print or write the symbolic M, C, g, tau"


def add_arguments(parser) -> None:
    """Options of ``armdyn derive URDF``."""
    parser.add_argument("urdf", metavar="URDF")
    add_chain_options(parser)
    parser.add_argument("--quantity", "-q", choices=("M", "C", "g", "tau"), action="append",
                        help="quantity to print (repeatable; default M and g)")
    parser.add_argument("--entry", metavar="I[,J]", action="append",
                        help="1-based entry to print, e.g. 1,2 (repeatable; default all)")
    parser.add_argument("--format", choices=("text", "latex"), default="text")
    parser.add_argument("--simplify", action="store_true",
                        help="apply sympy.trigsimp to each entry (slow for large arms)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")


def _parse_entry(text: str, size: int, vector: bool):
    try:
        parts = [int(p) for p in text.split(",")]
    except ValueError:
        raise UsageError(f"--entry {text!r}: give 1-based indices like 1,2") from None
    if vector and len(parts) == 2 and parts[1] == 1:
        parts = parts[:1]
    if len(parts) != (1 if vector else 2) or not all(1 <= p <= size for p in parts):
        shape = f"i in 1..{size}" if vector else f"i,j in 1..{size}"
        raise UsageError(f"--entry {text!r}: expected {shape}")
    return tuple(p - 1 for p in parts)


def run(args) -> int:
    """Print the requested entries, expanded in q1..qn, dq1..dqn."""
    import sympy  # deferred: sympy's import costs ~0.3 s

    from armdyn.symbolic.equations import derive
    from armdyn.symbolic.sympy_view import SymbolicModel

    arm = load_arm(args)
    model = SymbolicModel(derive(arm.chain, "christoffel"))
    n = arm.dof
    lines = [f"# {arm.chain.robot_name}: coordinates " + ", ".join(
        f"q{i + 1} = {name}" for i, name in enumerate(arm.joint_names))]
    quantities = args.quantity
    if not quantities:
        # Without -q: M and g, or only those an --entry I,J (matrix) / I (vector) fits.
        arity = {len(e.split(",")) for e in args.entry or []}
        quantities = [q for q, size in (("M", 2), ("g", 1)) if not arity or size in arity]
        if not quantities:
            raise UsageError(f"--entry {args.entry[0]!r}: give I for g or I,J for M (1-based)")
    for quantity in quantities:
        rows = {"M": model.derivation.M, "C": model.derivation.C,
                "g": [[e] for e in model.derivation.g]}
        vector = quantity in ("g", "tau")
        if args.entry:
            entries = [_parse_entry(e, n, vector) for e in args.entry
                       if args.quantity or len(e.split(",")) == (1 if vector else 2)]
        else:
            entries = [(i,) for i in range(n)] if vector else [
                (i, j) for i in range(n) for j in range(n)]
        for entry in entries:
            if quantity == "tau":
                value = model.tau[entry[0]]
            else:
                source = rows[quantity]
                value = model.expand(source[entry[0]][entry[1] if len(entry) > 1 else 0])
            if args.simplify:
                value = sympy.trigsimp(value)
            label = f"{quantity}[{','.join(str(i + 1) for i in entry)}]"
            text = sympy.latex(value) if args.format == "latex" else sympy.sstr(value)
            lines.append(f"{label} = {text}")
    output = "\n".join(lines) + "\n"
    if args.output:
        write_output(args.output, output, "-o")
    else:
        sys.stdout.write(output)
    return 0

"""``armdyn base-parameters URDF|--robot NAME``: print the base parameters β = K π.

The identifiable combinations of the standard inertial parameters (10 per body, about each
joint frame, Pinocchio's order; joint terms optional), with their relations, exact where the
geometry allows, and the parameters that have no effect (:mod:`armdyn.compiled.base_parameters`).
"""

from __future__ import annotations

import json

from armdyn.cli._options import (
    add_backend_option,
    add_chain_options,
    add_input_options,
    add_joint_terms_options,
    load_arm,
)
from armdyn.cli.exit_codes import ExitCode

HELP = "print the base parameters (identifiable combinations of the inertial parameters)"
FORMATS = ("text", "latex", "json")


def add_arguments(parser) -> None:
    """Options of ``armdyn base-parameters URDF|--robot NAME``."""
    add_input_options(parser)
    add_chain_options(parser)
    add_backend_option(parser)
    add_joint_terms_options(
        parser, joint_terms_help=("joint columns to include, comma-separated: armature, "
                                  "viscous, coulomb (values from the URDF's <dynamics>; armature "
                                  "from --joint-terms-file, else 0), offset"))
    parser.add_argument("--format", choices=FORMATS, default="text", help="output format")


def _choice(text: str, armature_file: bool):
    """The joint terms asked for, and whether the offset columns are.

    Armature is 0 without a joint-terms file: only its columns matter then.
    """
    kinds = [part.strip() for part in text.split(",") if part.strip()]
    offset = "offset" in kinds
    terms = {kind: (0.0 if kind == "armature" and not armature_file else "urdf")
             for kind in kinds if kind != "offset"}
    return terms, offset


def run(args) -> int:
    """Print the base parameters in the chosen format."""
    arm = load_arm(args, "base-parameters")
    terms, offset = _choice(args.joint_terms, bool(args.joint_terms_file))
    base = arm.base_parameters(terms, offset=offset, backend=args.backend)
    print(render(base, args.format))
    return ExitCode.OK


def render(base, form: str) -> str:
    """The base parameters as ``text``, ``latex`` or ``json``."""
    if form == "json":
        return json.dumps({"count": base.count, "standard": len(base.standard_names),
                           "names": base.names, "values": base.values.tolist(),
                           "relations": [str(eq.rhs) for eq in base.relations],
                           "matrix": base.matrix.tolist(), "no_effect": base.no_effect},
                          indent=1)
    if form == "latex":
        # deferred: SymPy takes about 0.3 s to import, only this format needs it
        import sympy

        from armdyn.symbolic.sympy_view import latex_names

        lines = [r"\begin{aligned}"]
        for eq in base.relations:
            names = latex_names(eq.free_symbols)
            lines.append(f"  {sympy.latex(eq.lhs, symbol_names=names)} &= "
                         f"{sympy.latex(eq.rhs, symbol_names=names)} \\\\")
        return "\n".join(lines + [r"\end{aligned}"])
    lines = [f"{base.count} base parameters of {len(base.standard_names)} standard "
             f"({len(base.no_effect)} without effect); exact coefficients "
             f"{base.recognised[0]} of {base.recognised[1]}:"]
    lines += [f"  {eq.lhs} = {eq.rhs}    [{value:.6g}]"
              for eq, value in zip(base.relations, base.shown_values())]
    if base.no_effect:
        lines.append("no effect: " + ", ".join(base.no_effect))
    return "\n".join(lines)

"""``armdyn excite URDF|--robot NAME -o trajectory.csv``: a trajectory for identification.

The command line of :func:`armdyn.identification.excite`: a periodic Fourier series per joint within
the joint limits, optimised for the condition number of the base regressor; writes t, q, dq,
ddq per joint as CSV (the format ``armdyn identify --data`` reads) and prints the condition
number.
"""

from __future__ import annotations

from armdyn._files import check_output
from armdyn.cli._options import (
    add_backend_option,
    add_chain_options,
    add_input_options,
    add_joint_terms_options,
    load_arm,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.identification import excite
from armdyn.identification.terms import DEFAULT_TERMS, base_of

HELP = "write an excitation trajectory (Fourier series optimised for identification)"


def add_arguments(parser) -> None:
    """Options of ``armdyn excite URDF|--robot NAME -o FILE``."""
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("-o", "--output", metavar="FILE", required=True,
                        help="CSV to write: t, q.<joint>, dq.<joint>, ddq.<joint>")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="seconds (default one period, 1 / base frequency)")
    parser.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                        help="samples per second (default 100)")
    parser.add_argument("--harmonics", type=int, default=5, metavar="K",
                        help="harmonics of the Fourier series (default 5)")
    parser.add_argument("--base-frequency", type=float, default=0.1, metavar="HZ",
                        help="the series' base frequency (default 0.1 Hz)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the optimisation's start")
    add_joint_terms_options(
        parser, default=",".join(DEFAULT_TERMS), file_help=None,
        joint_terms_help=("joint columns of the base regressor: armature, viscous, coulomb, "
                          f"offset (default {','.join(DEFAULT_TERMS)}; '' for none)"))
    parser.add_argument("--max-acceleration", type=float, default=None, metavar="A",
                        help="|ddq| limit of every joint, rad/s² or m/s² (default none)")
    parser.add_argument("--iterations", type=int, default=100, metavar="N",
                        help="most iterations of the optimiser (default 100)")
    add_backend_option(parser)


def run(args) -> int:
    """Optimise the trajectory, write it, print the condition number."""
    check_output(args.output, "-o")
    arm = load_arm(args, "excite")
    trajectory = excite(arm, args.duration, args.rate, args.harmonics, args.base_frequency,
                        args.seed, args.joint_terms, args.max_acceleration, args.iterations,
                        args.backend)
    trajectory.to_csv(args.output)
    count = base_of(arm, args.joint_terms, args.backend).count
    print(f"{args.output}: {len(trajectory.t)} samples of {arm.dof} joints, "
          f"{trajectory.t[-1] + 1 / args.rate:g} s at {args.rate:g} Hz; condition number of "
          f"the base regressor ({count} base parameters): {trajectory.condition_number:.4g}")
    return ExitCode.OK

"""The equations of motion ``τ = M(q) ddq + C(q, dq) dq + g(q)`` of a chain, derived symbolically.

One type, :class:`EquationsOfMotion`, whatever the method, and :func:`derive`, which runs a
method:

* ``"christoffel"`` (:mod:`armdyn.symbolic.christoffel`): M from the link Jacobians, C summed
  from Christoffel symbols of ∂M/∂q, g = ∂V/∂q, τ assembled as M ddq + C dq + g;
* ``"fast"`` (:mod:`armdyn.symbolic.recursive`): the same M regrouped by composite bodies, the
  same Christoffel C from the bodies' spatial velocities and composite bodies (O(n²)), the same
  g, τ by d'Alembert's principle recursively (O(n)), and forward dynamics by the
  articulated-body algorithm (:mod:`armdyn.symbolic.forward`, O(n); not for a parametric
  model), which the C backend uses where it is cheaper than a solve on M.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import symengine as se

from armdyn.chain import Chain, is_virtual_free_flyer, refuse_floating, refuse_mimic
from armdyn.description import JointTerms, ParameterMap, ParameterSpace
from armdyn.methods import METHODS, check_method
from armdyn.symbolic import christoffel, recursive
from armdyn.symbolic.christoffel import gravity
from armdyn.symbolic.forward import Forward, forward_dynamics
from armdyn.symbolic.kinematics import kinematics
from armdyn.symbolic.parametric import parameter_symbols, parametric_chain, urdf_expressions
from armdyn.symbolic.program import Program
from armdyn.symbolic.vectors import constant

__all__ = ["METHODS", "EquationsOfMotion", "derive"]


@dataclass
class EquationsOfMotion:
    """The derived model as a program plus the symbols of each output.

    Attributes:
        chain: the chain it was derived from.
        program: the straight-line code every output is written in.
        q, dq, ddq: input symbols, one per joint in chain order.
        M: n × n mass matrix (symmetric; entries are program symbols or expressions).
        C: n × n Christoffel Coriolis matrix (Ṁ = C + Cᵀ).
        g: n gravity torques, g = ∂V/∂q.
        tau: n joint torques τ = M ddq + C dq + g.
        tau_from_terms: True when ``tau`` is literally M ddq + C dq + g of the outputs above,
            so code generators assemble it from their M, C and g kernels rather than
            compiling those expressions twice; False when τ is organised on its own.
        cos_sin: {joint index: (c, s)} input symbols standing for cos q_i, sin q_i.
        parameters: the symbols ``p0, p1, …`` of a parametric model's parameters (empty: none).
        parameter_names: their names (:mod:`armdyn.urdf.parameters`), in the same order.
        model: the chain the outputs were derived from, with the parameters' symbols in place
            of their numbers (None: ``chain`` itself).
        joint_terms: the armature and friction in M and τ, or None.
        forward: ddq(q, dq, τ) by the articulated-body algorithm and its pivots
            (:class:`~armdyn.symbolic.forward.Forward`; the ``ddq`` symbols stand for τ
            there), or None: forward dynamics is solved from M (Cholesky).
    """

    chain: Chain
    program: Program
    q: list
    dq: list
    ddq: list
    M: list
    C: list
    g: list
    tau: list
    tau_from_terms: bool = False
    cos_sin: dict = field(default_factory=dict)
    parameters: list = field(default_factory=list)
    parameter_names: tuple = ()
    model: Chain | None = None
    joint_terms: JointTerms | None = None
    forward: Forward | None = None


def derive(chain: Chain, method: str = "fast", space: ParameterSpace | None = None,
           names=(), joint_terms: JointTerms | None = None) -> EquationsOfMotion:
    """Derive M, C, g and τ of a chain.

    Args:
        chain: the serial chain.
        method: ``"fast"`` (composite-body M, C through the Jacobians' time derivatives,
            recursive τ) or ``"christoffel"`` (C from Christoffel symbols of ∂M/∂q and
            τ = M ddq + C dq + g). Both give the same M, C, g and τ.
        space: the chain's parameters (:func:`armdyn.urdf.parameters.parameter_space`).
        names: parameters of ``space`` that stay symbols ``p0, p1, …``, or a
            :class:`~armdyn.urdf.parameter_map.ParameterMap` (a parameter file's symbols);
            empty: every number is the URDF's.
        joint_terms: armature, viscous and Coulomb friction
            (:class:`~armdyn.urdf.joint_terms.JointTerms`): M + diag(Ia) and
            τ + Ia ddq + fv dq + fc sign(dq), sign(0) = 0; None: rigid bodies only.

    Raises:
        InputError: an unknown method; ``names`` without ``space``.
    """
    refuse_floating(chain, "derive")
    refuse_mimic(chain, "derive")
    check_method(method)
    program = Program()
    symbols = parameter_symbols(0)
    model = chain
    if names:
        names, space = ParameterMap.chosen(names, space, "derive: names=")
        symbols = parameter_symbols(len(names.inputs))
        model = parametric_chain(chain, space, urdf_expressions(names, symbols),
                                 let=lambda expr: program.let(expr, track=False))
    by_christoffel = method == "christoffel"
    # Christoffel symbols need ∂M/∂q, so only that method tracks derivatives.
    # A free flyer's virtual chain is only ever evaluated with its six virtual joints at 0
    # (armdyn.compiled.floating): their positions as numbers halve its kernels (Solo-12).
    at_zero = (frozenset(range(6)) if is_virtual_free_flyer(chain) and not by_christoffel
               and not names else frozenset())
    kin = kinematics(model, program, track=by_christoffel, at_zero=at_zero)
    dq, ddq = kin.dq, kin.ddq
    if by_christoffel:
        M = christoffel.mass_matrix(model, program, kin, track=True)
        g = gravity(model, program, kin)
        C = christoffel.coriolis(program, M, dq)
        tau = _assembled_tau(M, C, g, dq, ddq)
    else:
        M = recursive.mass_matrix(model, program, kin)
        g = recursive.gravity(model, program, kin)
        C = recursive.coriolis(model, program, kin)
        tau = recursive.tau(model, program, kin)
    forward = None
    # The C backend's forward dynamics where it costs fewer operations than a Cholesky solve on
    # M (armdyn.codegen.c_source.forward_statements decides).
    if not by_christoffel and not names:
        forward = forward_dynamics(model, program, kin, joint_terms)
    if joint_terms:
        M, tau = _with_joint_terms(program, joint_terms, M, tau, dq, ddq)
    return EquationsOfMotion(chain, program, kin.q, dq, ddq, M, C, g, tau,
                             tau_from_terms=by_christoffel and not _friction(joint_terms),
                             cos_sin=kin.cos_sin,
                             parameters=symbols,
                             parameter_names=tuple(names.inputs) if names else (),
                             model=model, joint_terms=joint_terms, forward=forward)


def _friction(joint_terms) -> bool:
    return bool(joint_terms) and (joint_terms.viscous is not None
                                  or joint_terms.coulomb is not None)


def _with_joint_terms(program: Program, terms: JointTerms, M: list, tau: list, dq, ddq):
    """M + diag(Ia) and τ + Ia ddq + fv dq + fc sign(dq), each entry named in ``program``."""
    M = [list(row) for row in M]
    for j in range(len(tau)):
        if terms.armature is not None and terms.armature[j]:
            M[j][j] = program.let(M[j][j] + constant(terms.armature[j]), track=False)
    return M, tau_with_joint_terms(program, terms, tau, dq, ddq)


def tau_with_joint_terms(program: Program, terms: JointTerms, tau: list, dq, ddq) -> list:
    """τ + Ia ddq + fv dq + fc sign(dq), each changed entry named in ``program``."""
    tau = list(tau)
    for j in range(len(tau)):
        extra = se.Integer(0)
        if terms.armature is not None and terms.armature[j]:
            extra += constant(terms.armature[j]) * ddq[j]
        if terms.viscous is not None and terms.viscous[j]:
            extra += constant(terms.viscous[j]) * dq[j]
        if terms.coulomb is not None and terms.coulomb[j]:
            extra += constant(terms.coulomb[j]) * se.sign(dq[j])
        if extra != 0:
            tau[j] = program.let(tau[j] + extra, track=False)
    return tau


def _assembled_tau(M: list, C: list, g: list, dq: list, ddq: list) -> list:
    """τ_i = Σ_j M_ij ddq_j + Σ_j C_ij dq_j + g_i as expressions of the given symbols."""
    n = len(g)
    zero = se.Integer(0)
    return [sum((M[i][j] * ddq[j] + C[i][j] * dq[j] for j in range(n)), zero) + g[i]
            for i in range(n)]

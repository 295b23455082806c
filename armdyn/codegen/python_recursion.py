"""M and τ for JAX as the chain's recursion over the bodies, not as one op per scalar.

The printed straight-line programs (:mod:`armdyn.codegen.python_program`) are one array op
per scalar under ``vmap``; XLA on CPU fuses them into loops that recompute shared values
across its fusions (the barriers of the template limit it), and compiling a 7-DoF arm's M
takes 15–20 s. A serial chain's M and τ are instead the template's ``_crba`` and ``_rnea``
(``armdyn/codegen/templates/jax_module.py``): each body's step of the composite-rigid-body
and recursive Newton–Euler algorithms is one iteration of ``jax.lax.scan`` over the rows of
a table of the bodies, :func:`tables_text` (joint origin, axis, mass, centre of mass,
inertia about it, armature and friction), so XLA compiles one step (seconds, for any number of
joints) and computes each value once.

Used where the table holds the whole model: a serial chain (``chain.parents`` empty) without
parameters (a parametric model's bodies are expressions of ``p``: its printed programs stay).
Both are exact in float64 (round-off of the recursion, as Pinocchio's), differentiable by
``jax.grad``/``jacfwd`` through ``lax.scan``.
"""

from __future__ import annotations

import numpy as np

from armdyn.chain import Chain
from armdyn.codegen.printer import number_text
from armdyn.codegen.targets import Target
from armdyn.description import JointTerms


def recursive(chain: Chain, target: Target, parametric: bool) -> bool:
    """Whether ``target``'s M and τ are the recursion (a serial chain without parameters)."""
    return target.recursion and not parametric and not chain.parents and chain.dof > 0


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _nested(values: np.ndarray) -> str:
    """A nested tuple of exact float literals."""
    if values.ndim == 0:
        return number_text(float(values))
    return "(" + ", ".join(_nested(v) for v in values) + ("," if len(values) == 1 else "") + ")"


def tables_text(chain: Chain, joint_terms: JointTerms | None) -> str:
    """``_BODIES`` and ``_GRAVITY_IN_BASE`` of the template's ``_rnea`` and ``_crba``.

    Per body (the rows, in chain order): ``O`` the joint origin's rotation, ``OK`` and ``OK2``
    it times the axis's cross-product matrix and its square (zero for a prismatic joint),
    ``axis``, ``p`` the origin's translation, ``revolute`` 1 or 0, ``mass``, ``com`` and
    ``inertia`` (about the centre of mass) in the body's frame, ``terms`` its joint's
    armature, viscous and Coulomb friction (zero when not in the model).
    """
    rows: dict[str, list] = {key: [] for key in ("O", "OK", "OK2", "axis", "p", "revolute",
                                                 "mass", "com", "inertia", "terms")}
    terms = joint_terms or JointTerms()
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        origin, axis = np.asarray(joint.origin_rotation, float), np.asarray(joint.axis, float)
        revolute = 1.0 if joint.is_revolute else 0.0
        skew = _skew(axis) * revolute
        rows["O"].append(origin)
        rows["OK"].append(origin @ skew)
        rows["OK2"].append(origin @ skew @ skew)
        rows["axis"].append(axis)
        rows["p"].append(np.asarray(joint.origin_translation, float))
        rows["revolute"].append(revolute)
        rows["mass"].append(float(body.inertia.mass))
        rows["com"].append(np.asarray(body.inertia.com, float))
        rows["inertia"].append(np.asarray(body.inertia.inertia, float))
        rows["terms"].append([float(values[i]) if values is not None else 0.0
                              for values in (terms.armature, terms.viscous, terms.coulomb)])
    lines = ["# The bodies of the chain, one row each, for _rnea and _crba (M and tau).",
             "_BODIES: dict = {"]
    lines += [f"    {key!r}: {_nested(np.asarray(values, float))}," for key, values in rows.items()]
    lines.append("}")
    gravity = np.asarray(chain.base_rotation, float).T @ np.asarray(chain.gravity, float)
    lines.append("# Gravity in the frame of the chain's base link, m/s^2.")
    lines.append(f"_GRAVITY_IN_BASE: tuple = {_nested(gravity)}")
    return "\n".join(lines) + "\n"


_FUNCTIONS = '''def M(q):
    """{M}"""
    q, = _states(q=q)
    return _crba(_rows(q))


def tau(q, dq, ddq):
    """{tau}"""
    q, dq, ddq = _states(q=q, dq=dq, ddq=ddq)
    return jnp.moveaxis(_rnea(_rows(q), _rows(dq), _rows(ddq)), 0, -1)
'''

_HOW = (" By the composite-rigid-body algorithm over the bodies (jax.lax.scan).",
        " By the recursive Newton-Euler algorithm over the bodies (jax.lax.scan).")


def function_texts(docs: dict) -> dict[str, str]:
    """``{"M": text, "tau": text}``: the public M and τ calling the template's recursion."""
    text = _FUNCTIONS.replace("{M}", docs["M"] + _HOW[0]).replace("{tau}",
                                                                   docs["tau"] + _HOW[1])
    first, second = text.split("\n\n\ndef tau")
    return {"M": first + "\n", "tau": "def tau" + second}

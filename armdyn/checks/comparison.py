"""The one per-state comparison rule of ``armdyn validate`` and ``armdyn check``.

With ``ref`` the reference values of one state and ``err`` the largest absolute difference
there (max over entries), the state passes when ``err <= atol + rtol * max|ref|``. The
relative error of a state is ``err / max(max|ref|, atol / rtol)``: relative to the size of
the reference, down to the size (``atol / rtol``) below which the absolute floor governs, so a
state passes roughly when its relative error is at most ``rtol``.

NaN rule: a NaN in the values compared *or* in the reference counts as an infinite
difference, so that state fails (its error is reported as ``inf``); NaN never passes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Comparison", "compare_states"]


@dataclass(frozen=True)
class Comparison:
    """How one quantity compared over all states.

    Attributes:
        passed: every state within ``atol + rtol * max|ref|``.
        max_abs: largest absolute difference over all states and entries (``inf`` with NaN).
        max_rel: largest per-state relative error.
        worst_state: index of the state with the worst margin (error over its tolerance).
        worst_entry: index of the largest difference at that state: (row, column) for a
            matrix, (row,) for a vector.
        worst_names: ``worst_entry`` as joint names.
        current, reference: the values of that entry.
        joints: joints (rows or columns) with an entry out of tolerance at some state, in
            chain order.
        failed_states: how many states are out of tolerance.
        states: how many states were compared.
    """

    passed: bool
    max_abs: float
    max_rel: float
    worst_state: int
    worst_entry: tuple
    worst_names: tuple
    current: float
    reference: float
    joints: tuple
    failed_states: int
    states: int


def compare_states(current, reference, rtol, atol, joint_names) -> Comparison:
    """Compare ``current`` with ``reference`` state by state (first axis: states).

    Args:
        current, reference: arrays of the same shape (states, n) or (states, n, n).
        rtol, atol: a state passes when ``err <= atol + rtol * max|ref|``; each may be one
            per state (shape (states,)).
        joint_names: the names of the n coordinates (for ``worst_names`` and ``joints``).

    Returns:
        The :class:`Comparison`; see the module docstring for the NaN rule.
    """
    current, reference = np.asarray(current, dtype=float), np.asarray(reference, dtype=float)
    count = reference.shape[0]
    difference = np.abs(current - reference)
    difference = np.where(np.isnan(difference), np.inf, difference)
    error = difference.reshape(count, -1).max(axis=1)
    scale = np.nan_to_num(np.abs(reference).reshape(count, -1).max(axis=1), nan=0.0)
    rtol = np.broadcast_to(np.asarray(rtol, dtype=float), (count,))
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (count,))
    bound = atol + rtol * scale
    with np.errstate(divide="ignore"):
        floor = np.where(rtol > 0, atol / np.where(rtol > 0, rtol, 1.0), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(error == 0, 0.0, error / np.maximum(scale, floor))
        margin = np.where(error == 0, 0.0, error / bound)
    margin = np.where(np.isnan(margin), np.inf, margin)
    worst = int(np.argmax(margin))
    entry = tuple(int(i) for i in np.unravel_index(int(np.argmax(difference[worst])),
                                                   reference.shape[1:]))
    over = difference > bound.reshape((count,) + (1,) * (reference.ndim - 1))
    involved = set()
    for axis in range(1, reference.ndim):
        other = tuple(a for a in range(reference.ndim) if a != axis)
        involved |= set(np.flatnonzero(over.any(axis=other)).tolist())
    names = list(joint_names)
    return Comparison(
        passed=bool(np.all(margin <= 1.0)), max_abs=float(error.max()),
        max_rel=float(relative.max()), worst_state=worst, worst_entry=entry,
        worst_names=tuple(names[i] for i in entry),
        current=float(current[(worst,) + entry]), reference=float(reference[(worst,) + entry]),
        joints=tuple(names[i] for i in sorted(involved)),
        failed_states=int(np.count_nonzero(margin > 1.0)), states=count)

"""Time stamps as recorded: jitter and long steps resampled onto a uniform grid, gaps split.

The low-pass filter and the differences of :mod:`armdyn.identification.filtering` need
uniformly sampled data, and real control loops do not log that way (the Panda's 1 kHz log
steps between 0.7 and 8.8 ms). With h the median step and fc the filter's cut-off:

* a step within ±:data:`JITTER` (5 %) of h is uniform enough: a segment whose steps all are is
  used as recorded (a timing error of 5 % of a step shifts a component at the cut-off by
  2π fc 0.05 h, under 0.1° at 1 kHz and 5 Hz);
* otherwise the segment is resampled onto the grid t0 + k h by linear interpolation of every
  column (q, dq, ddq, τ, motor current): jitter (steps up to :data:`LONG` = 1.5 h) and long
  steps (longer, so at least one sample is missing) alike. Linear interpolation over a hole of
  length d misses a component of frequency f by about (π f d)² / 2 of its amplitude, and never
  overshoots;
* a step longer than the gap threshold max(:data:`GAP_STEPS` h, :data:`GAP_PERIODS` / fc) =
  max(2.5 h, 0.05 / fc) is a gap (several missing samples, a pause, a clock jump): the
  recording is split there, and each segment is filtered and differentiated on its own, its
  own margins dropped, never across the gap. Why that threshold: a hole of 0.05 / fc misses a
  component at the cut-off by 1.2 % and the trajectory's own frequencies (a tenth of the
  cut-off and below) by 0.01 %, under any sensor's noise; a longer hole would put the
  interpolation's error into the band the fit uses. A single missing sample (a step up to
  2.5 h, jitter included) is always bridged, whatever the cut-off.

A time that does not increase is refused earlier (:func:`armdyn.identification.data.check`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from armdyn.identification.data import KINDS, Measurements

__all__ = ["GAP_PERIODS", "GAP_STEPS", "JITTER", "LONG", "Timing", "gap_threshold", "uniform"]

JITTER = 0.05
LONG = 1.5
GAP_STEPS = 2.5
GAP_PERIODS = 0.05


def gap_threshold(step: float, cutoff: float) -> float:
    """The longest step bridged by interpolation, s (see the module's description)."""
    return max(GAP_STEPS * step, GAP_PERIODS / cutoff)


@dataclasses.dataclass(frozen=True)
class Timing:
    """What was done to a recording's time stamps.

    Attributes:
        source: the recording.
        step: the grid's step, the recording's median step, s.
        gap: the gap threshold, s.
        jitter: the RMS of step / h − 1 over the steps up to 1.5 h (0: uniform);
            jitter_max: the largest |step / h − 1| of those.
        shortest, longest: the shortest and longest steps, s.
        long_steps: steps over 1.5 h bridged (at least one sample missing).
        gaps: (t before, t after) of every gap the recording was split at, s.
        resampled: whether any segment was resampled (else used as recorded).
        unused: (t start, t end, samples) of segments too short for the filter's margins.
    """

    source: str
    step: float
    gap: float
    jitter: float
    jitter_max: float
    shortest: float
    longest: float
    long_steps: int
    gaps: tuple
    resampled: bool
    unused: tuple = ()

    def message(self) -> str | None:
        """One line saying what was done (None: nothing, the recording is uniform)."""
        parts = []
        ms = 1e3
        if self.resampled:
            text = (f"time stamps resampled onto a uniform grid of the median step "
                    f"{self.step * ms:.3g} ms ({1 / self.step:.4g} Hz) by linear interpolation: "
                    f"jitter {self.jitter:.0%} RMS, up to {self.jitter_max:.0%}, of the step "
                    f"(steps {self.shortest * ms:.3g}-{self.longest * ms:.3g} ms)")
            if self.long_steps:
                text += (f", {self.long_steps} long step{'s' * (self.long_steps > 1)} "
                         f"(> {LONG:g} steps: samples missing) bridged")
            parts.append(text)
        if self.gaps:
            spans = ", ".join(f"{after - before:.3g} s at t = {before:.6g} s"
                              for before, after in self.gaps[:3])
            more = ", ..." if len(self.gaps) > 3 else ""
            parts.append(f"split at {len(self.gaps)} gap{'s' * (len(self.gaps) > 1)} "
                         f"(steps > {self.gap * ms:.3g} ms: {spans}{more}) into "
                         f"{len(self.gaps) + 1} segments filtered apart")
        if self.unused:
            spans = ", ".join(f"t = {start:.6g}-{end:.6g} s ({count} samples)"
                              for start, end, count in self.unused[:3])
            parts.append(f"{len(self.unused)} segment{'s' * (len(self.unused) > 1)} shorter "
                         f"than the filter's margins not used: {spans}"
                         + (", ..." if len(self.unused) > 3 else ""))
        return f"{self.source}: " + "; ".join(parts) if parts else None

    def to_json(self) -> dict:
        """The timing as JSON: steps in s, the gaps and unused segments as lists."""
        return {"step_s": self.step, "gap_threshold_s": self.gap, "jitter_rms": self.jitter,
                "jitter_max": self.jitter_max,
                "shortest_step_s": self.shortest, "longest_step_s": self.longest,
                "long_steps": self.long_steps, "gaps": [list(gap) for gap in self.gaps],
                "resampled": self.resampled,
                "unused_segments": [list(segment) for segment in self.unused]}


def uniform(data: Measurements, step: float, gap: float) -> tuple[list[Measurements], Timing]:
    """The recording split at its gaps, each segment on a uniform grid of ``step``.

    Args:
        data: checked measurements (t strictly increasing).
        step: the grid's step (the median step), s.
        gap: steps longer than this split the recording, s (:func:`gap_threshold`).

    Returns:
        the segments (Measurements, uniformly sampled; those resampled have no ``lines``) and
        the :class:`Timing`.
    """
    steps = np.diff(data.t)
    ratio = steps / step
    regular = ratio <= LONG
    off = ratio[regular] - 1 if regular.any() else np.zeros(1)
    cuts = np.flatnonzero(steps > gap) + 1
    bounds = np.concatenate(([0], cuts, [data.samples]))
    segments, resampled = [], False
    for start, stop in zip(bounds[:-1], bounds[1:]):
        piece = data.rows(slice(start, stop))
        inner = ratio[start:stop - 1]
        if inner.size and np.abs(inner - 1).max() > JITTER:
            piece, resampled = _resampled(piece, step), True
        segments.append(piece)
    long_steps = int(((ratio > LONG) & (steps <= gap)).sum())
    timing = Timing(data.source, step, gap, float(np.sqrt(np.mean(off ** 2))),
                    float(np.abs(off).max()), float(steps.min()), float(steps.max()),
                    long_steps, tuple((float(data.t[k - 1]), float(data.t[k])) for k in cuts),
                    resampled)
    return segments, timing


def _resampled(data: Measurements, step: float) -> Measurements:
    """The segment linearly interpolated onto t0 + k step, k = 0 .. while t <= its end."""
    t = data.t
    count = math.floor((t[-1] - t[0]) / step * (1 + 1e-12)) + 1
    grid = t[0] + step * np.arange(count)
    grid[-1] = min(grid[-1], t[-1])
    left = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 2)
    weight = ((grid - t[left]) / (t[left + 1] - t[left]))[:, None]

    def at(values):
        return None if values is None else values[left] * (1 - weight) + values[left + 1] * weight

    return dataclasses.replace(data, t=grid, lines=None,
                               **{kind: at(getattr(data, kind)) for kind in KINDS})

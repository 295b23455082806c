"""From measured q and τ to the regressor's rows: low-pass, differentiate, filter Y and τ, decimate.

When dq or ddq are not measured they are computed from q: q is low-pass filtered with a
Butterworth filter run forwards and backwards (``scipy.signal.sosfiltfilt``: zero phase, so
nothing is delayed), then differentiated by central differences (``numpy.gradient``) once
for dq and again for ddq. The same filter is then applied to τ and to every column of the
regressor evaluated at those states (parallel filtering): the equations τ = Y β stay exact
for filtered τ and filtered Y, including the Coulomb column sign(dq), whose jumps a filtered
τ would otherwise smear against an unfiltered sign. The first and last ``margin`` samples
(three periods of the cut-off frequency), where the filter and the one-sided differences are
least accurate, are dropped (at both ends of every segment, when the recording was split at
a gap: :mod:`armdyn.identification.sampling`, which also puts jittered time stamps on a uniform
grid first); then every ``decimate``-th sample is kept (the low-pass filter
is the anti-aliasing filter), so that neighbouring samples' noise is nearly uncorrelated,
which the standard deviations of the estimate assume.

Defaults, sensible for data sampled at 100 Hz–1 kHz with an excitation up to about 0.5 Hz
(``armdyn excite``'s default): cut-off 5 Hz (at most a quarter of the sampling rate), order 4,
decimation to about twice the cut-off frequency. A faster trajectory needs a higher cut-off:
about ten times its highest frequency.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from armdyn.errors import DataWarning, InputError, MissingDependencyError
from armdyn.identification.data import Measurements
from armdyn.identification.sampling import Timing, gap_threshold, uniform

__all__ = ["DEFAULT_CUTOFF", "DEFAULT_ORDER", "FilterSettings", "prepare"]

DEFAULT_CUTOFF = 5.0  # Hz
DEFAULT_ORDER = 4
MARGIN_PERIODS = 3


@dataclasses.dataclass(frozen=True)
class FilterSettings:
    """The low-pass filter and decimation applied when dq or ddq are not measured.

    Attributes:
        cutoff: cut-off frequency in Hz (None: :data:`DEFAULT_CUTOFF`, at most rate / 4).
        order: order of the Butterworth filter (run twice: the response is its square).
        decimate: keep every k-th sample (None: k = rate / (2 cutoff), rounded down; 1 keeps
            every sample).
        filter_measured: filter τ and the regressor even when nothing is differentiated.
    """

    cutoff: float | None = None
    order: int = DEFAULT_ORDER
    decimate: int | None = None
    filter_measured: bool = False


@dataclasses.dataclass(frozen=True)
class Prepared:
    """The states the regressor is evaluated at, and the filter its rows and τ go through.

    Attributes:
        t: times, shape (N,), s; q, dq, ddq, tau: shape (N, n) each, at the input's rate
            (resampled onto a uniform grid where the input's was not; the segments one after
            the other).
        rate: the input's sampling rate, Hz (1 / median step).
        cutoff, order: the filter (cutoff None: none); sos: its second-order sections.
        decimate, margin: every ``decimate``-th sample is kept, ``margin`` dropped at each end
            of every segment.
        differentiated: the kinds computed from q (``("dq", "ddq")``, or fewer).
        segments: ``(start, stop)`` of each segment in the arrays, filtered apart (a gap
            between two; None: one segment, the whole).
        current: the motor currents, shape (N, n), A, prepared alike, or None (for drive gains
            identified with the other parameters).
        timing: what was done to the time stamps
            (:class:`~armdyn.identification.sampling.Timing`), or None (used as recorded).
        recorded: the samples of the recording, before resampling and margins.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    rate: float
    cutoff: float | None
    order: int
    decimate: int
    margin: int
    differentiated: tuple
    sos: np.ndarray | None = None
    segments: tuple | None = None
    current: np.ndarray | None = None
    timing: Timing | None = None
    recorded: int = 0

    @property
    def spans(self) -> tuple:
        """``(start, stop)`` of every segment (one for the whole when not split)."""
        return self.segments or ((0, len(self.t)),)

    @property
    def kept(self) -> np.ndarray:
        """Indices of the samples kept: each segment's margins dropped, decimated."""
        return np.concatenate([np.arange(start + self.margin, stop - self.margin,
                                         self.decimate) for start, stop in self.spans])

    def rows(self, values: np.ndarray) -> np.ndarray:
        """Values per sample (τ, or Y of shape (N, n, w)) filtered like τ, at the kept samples.

        Each segment is filtered on its own, never across a gap.
        """
        if self.sos is not None:
            values = np.concatenate([_filtered(self.sos, values[start:stop])
                                     for start, stop in self.spans])
        return values[self.kept]

    def settings(self) -> dict:
        """The filter as JSON: rate, cutoff, order, decimate, margin, differentiated, segments.

        Also the samples recorded and kept, and the timing (null: used as recorded).
        """
        return {"rate_hz": self.rate, "cutoff_hz": self.cutoff, "order": self.order,
                "decimate": self.decimate, "margin": self.margin,
                "differentiated": list(self.differentiated), "segments": len(self.spans),
                "recorded_samples": self.recorded or len(self.t),
                "kept_samples": len(self.kept),
                "timing": None if self.timing is None else self.timing.to_json()}

    def accounting(self) -> str:
        """Where the recording's rows went, for messages.

        For example ``"299 rows: 240 dropped at the filter margins (120 at each end),
        decimated by 10 → 6 samples"``.
        """
        recorded = self.recorded or len(self.t)
        text = f"{recorded} row{'s' * (recorded != 1)}"
        parts = []
        if len(self.t) != recorded and self.timing is not None and self.timing.resampled:
            parts.append(f"resampled to {len(self.t)}")
        unused = sum(count for *_, count in self.timing.unused) if self.timing else 0
        if unused:
            parts.append(f"{unused} in segments too short to filter")
        if self.margin:
            parts.append(f"{2 * self.margin * len(self.spans)} dropped at the filter margins "
                         f"({self.margin} at each end"
                         + (f" of {len(self.spans)} segments" if len(self.spans) > 1 else "")
                         + ")")
        if self.decimate > 1:
            parts.append(f"decimated by {self.decimate}")
        kept = len(self.kept)
        return (text + (": " + ", ".join(parts) if parts else "")
                + f" → {kept} sample{'s' * (kept != 1)}")


def _check_inputs(data: Measurements, settings: FilterSettings) -> np.ndarray:
    """The measured τ; refuse a filter order or decimation not a whole number >= 1, or no τ."""
    for name, value, least in (("order", settings.order, 1),
                               ("decimate", settings.decimate or 1, 1)):
        if not isinstance(value, int) or value < least:
            raise InputError(f"filter {name} = {value!r}; give a whole number >= {least}")
    if data.tau is None:
        raise InputError(f"{data.source}: no tau columns; identification needs the measured "
                         "joint torques (tau.<joint>, or current.<joint> with drive gains)")
    return data.tau


def prepare(data: Measurements, settings: FilterSettings | None = None) -> Prepared:
    """The regressor's states and the filter of its rows (see the module's description).

    With dq and ddq measured and ``filter_measured`` false, the data are used as they are
    (decimated only when ``settings.decimate`` says so; the regressor is evaluated sample by
    sample, so nothing needs uniform time stamps). When filtering, time stamps that are not
    uniform are resampled and the recording is split at its gaps
    (:mod:`armdyn.identification.sampling`, said in one :class:`~armdyn.errors.DataWarning`),
    and each segment is filtered and differentiated on its own.

    Raises:
        InputError: τ is missing, the cut-off is not below the Nyquist frequency, or no
            segment is longer than the filter's margins.
        MissingDependencyError: SciPy is not installed (``pip install armdyn[identify]``).
    """
    settings = settings or FilterSettings()
    tau = _check_inputs(data, settings)
    step = float(np.median(np.diff(data.t)))
    rate = 1.0 / step
    differentiated = tuple(kind for kind in ("dq", "ddq") if getattr(data, kind) is None)
    if data.dq is not None and data.ddq is not None and not settings.filter_measured:
        return Prepared(data.t, data.q, data.dq, data.ddq, tau, rate, None,
                        settings.order, settings.decimate or 1, 0, (), current=data.current,
                        recorded=data.samples)
    cutoff = min(DEFAULT_CUTOFF, rate / 4) if settings.cutoff is None else settings.cutoff
    if not 0 < cutoff < rate / 2:
        raise InputError(f"{data.source}: cut-off {cutoff:g} Hz; give one between 0 and the "
                         f"Nyquist frequency {rate / 2:g} Hz (half the sampling rate)")
    # rounded first: 1 / the median step is 200.0000000001 Hz, not a 121st sample
    margin = math.ceil(round(MARGIN_PERIODS * rate / cutoff, 6))
    pieces, timing = uniform(data, step, gap_threshold(step, cutoff))
    usable = [piece for piece in pieces if piece.samples > 2 * margin]
    timing = dataclasses.replace(timing, unused=tuple(
        (float(piece.t[0]), float(piece.t[-1]), piece.samples) for piece in pieces
        if piece.samples <= 2 * margin))
    if not usable:
        longest = max(piece.samples for piece in pieces)
        split = f" (split at {len(timing.gaps)} gaps; the longest segment has {longest})" \
            if timing.gaps else ""
        raise InputError(f"{data.source}: {data.samples} samples{split}; the filter drops "
                         f"{margin} at each end (three periods of the {cutoff:g} Hz cut-off): "
                         "give a longer recording or a higher cut-off")
    message = timing.message()
    if message:
        warnings.warn(message, DataWarning, stacklevel=3)
    sos = _butterworth(settings.order, cutoff, rate)
    states = [_differentiated(sos, piece) for piece in usable]
    bounds = np.cumsum([0] + [piece.samples for piece in usable])

    def joined(values):
        return None if values[0] is None else np.concatenate(values)

    step_kept = settings.decimate or max(1, math.floor(round(rate / (2 * cutoff), 6)))
    q, dq, ddq = (np.concatenate([state[k] for state in states]) for k in range(3))
    return Prepared(
        np.concatenate([piece.t for piece in usable]), q, dq, ddq,
        np.concatenate([piece.tau for piece in usable]), rate, cutoff, settings.order,
        step_kept, margin, differentiated, sos,
        tuple(zip(bounds[:-1].tolist(), bounds[1:].tolist())),
        joined([piece.current for piece in usable]),
        timing if (timing.resampled or timing.gaps or timing.unused) else None, data.samples)


def _differentiated(sos, data: Measurements):
    """(q filtered, dq, ddq) of one uniformly sampled segment."""
    q = _filtered(sos, data.q)
    dq = np.gradient(q, data.t, axis=0) if data.dq is None else data.dq
    if data.ddq is None:  # a measured dq is low-passed like q before it is differentiated
        ddq = np.gradient(dq if data.dq is None else _filtered(sos, dq), data.t, axis=0)
    else:
        ddq = data.ddq
    return q, dq, ddq


def _butterworth(order: int, cutoff: float, rate: float):
    try:
        from scipy import signal  # optional (armdyn[identify]); ~0.2 s to import
    except ImportError as exc:
        raise MissingDependencyError("filtering measured data needs SciPy: pip install "
                                     "'armdyn[identify]' (or give dq and ddq)") from exc
    return signal.butter(order, cutoff, fs=rate, output="sos")


def _filtered(sos, values: np.ndarray) -> np.ndarray:
    from scipy import signal  # optional (armdyn[identify]), imported by _butterworth first

    return signal.sosfiltfilt(sos, values, axis=0)

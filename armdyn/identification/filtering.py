"""From measured q and τ to the regressor's rows: low-pass, differentiate, filter Y and τ, decimate.

When dq or ddq are not measured they are computed from q: q is low-pass filtered with a
Butterworth filter run forwards and backwards (``scipy.signal.sosfiltfilt``: zero phase, so
nothing is delayed), then differentiated by central differences (``numpy.gradient``) once
for dq and again for ddq. The same filter is then applied to τ and to every column of the
regressor evaluated at those states (parallel filtering): the equations τ = Y β stay exact
for filtered τ and filtered Y, including the Coulomb column sign(dq), whose jumps a filtered
τ would otherwise smear against an unfiltered sign. The first and last ``margin`` samples
(three periods of the cut-off frequency), where the filter and the one-sided differences are
least accurate, are dropped; then every ``decimate``-th sample is kept (the low-pass filter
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

import numpy as np

from armdyn.errors import InputError, MissingDependencyError
from armdyn.identification.data import Measurements

__all__ = ["DEFAULT_CUTOFF", "DEFAULT_ORDER", "FilterSettings", "prepare"]

DEFAULT_CUTOFF = 5.0  # Hz
DEFAULT_ORDER = 4
# Sampling times may differ from uniform by this fraction of the median step (jitter).
JITTER = 0.05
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
        t: times, shape (N,), s; q, dq, ddq, tau: shape (N, n) each, at the input's rate.
        rate: the input's sampling rate, Hz (1 / median step).
        cutoff, order: the filter (cutoff None: none); sos: its second-order sections.
        decimate, margin: every ``decimate``-th sample is kept, ``margin`` dropped at each end.
        differentiated: the kinds computed from q (``("dq", "ddq")``, or fewer).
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

    @property
    def kept(self) -> slice:
        """The samples kept: margins dropped, decimated."""
        return slice(self.margin, len(self.t) - self.margin, self.decimate)

    def rows(self, values: np.ndarray) -> np.ndarray:
        """Values per sample (τ, or Y of shape (N, n, w)) filtered like τ, at the kept samples."""
        if self.sos is not None:
            values = _filtered(self.sos, values)
        return values[self.kept]

    def settings(self) -> dict:
        """The filter as JSON: rate, cutoff, order, decimate, margin, differentiated."""
        return {"rate_hz": self.rate, "cutoff_hz": self.cutoff, "order": self.order,
                "decimate": self.decimate, "margin": self.margin,
                "differentiated": list(self.differentiated)}


def prepare(data: Measurements, settings: FilterSettings | None = None) -> Prepared:
    """The regressor's states and the filter of its rows (see the module's description).

    With dq and ddq measured and ``filter_measured`` false, the data are used as they are
    (decimated only when ``settings.decimate`` says so); with ``filter_measured``, τ and the
    regressor are filtered though nothing is differentiated.

    Raises:
        InputError: τ is missing, the sampling is not uniform while filtering, or the
            cut-off is not below the Nyquist frequency.
        MissingDependencyError: SciPy is not installed (``pip install armdyn[identify]``).
    """
    settings = settings or FilterSettings()
    for name, value, least in (("order", settings.order, 1),
                               ("decimate", settings.decimate or 1, 1)):
        if not isinstance(value, int) or value < least:
            raise InputError(f"filter {name} = {value!r}; give a whole number >= {least}")
    if data.tau is None:
        raise InputError(f"{data.source}: no tau columns; identification needs the measured "
                         "joint torques (tau.<joint>)")
    rate = 1.0 / float(np.median(np.diff(data.t)))
    differentiated = tuple(kind for kind in ("dq", "ddq") if getattr(data, kind) is None)
    if not differentiated and not settings.filter_measured:
        return Prepared(data.t, data.q, data.dq, data.ddq, data.tau, rate, None,
                        settings.order, settings.decimate or 1, 0, ())
    _check_uniform(data, rate)
    cutoff = min(DEFAULT_CUTOFF, rate / 4) if settings.cutoff is None else settings.cutoff
    if not 0 < cutoff < rate / 2:
        raise InputError(f"{data.source}: cut-off {cutoff:g} Hz; give one between 0 and the "
                         f"Nyquist frequency {rate / 2:g} Hz (half the sampling rate)")
    margin = math.ceil(MARGIN_PERIODS * rate / cutoff)
    if data.samples <= 2 * margin:
        raise InputError(f"{data.source}: {data.samples} samples; the filter drops {margin} "
                         f"at each end (three periods of the {cutoff:g} Hz cut-off): give a "
                         "longer recording or a higher cut-off")
    sos = _butterworth(settings.order, cutoff, rate)
    q = _filtered(sos, data.q)
    dq = np.gradient(q, data.t, axis=0) if data.dq is None else data.dq
    if data.ddq is None:  # a measured dq is low-passed like q before it is differentiated
        ddq = np.gradient(dq if data.dq is None else _filtered(sos, dq), data.t, axis=0)
    else:
        ddq = data.ddq
    step = settings.decimate or max(1, math.floor(rate / (2 * cutoff)))
    return Prepared(data.t, q, dq, ddq, data.tau, rate, cutoff, settings.order, step, margin,
                    differentiated, sos)


def _check_uniform(data: Measurements, rate: float) -> None:
    steps = np.diff(data.t)
    off = np.abs(steps * rate - 1.0)
    if off.max() > JITTER:
        k = int(np.argmax(off)) + 1
        raise InputError(f"{data.source}: column 't', sample {k + 1}: a step of "
                         f"{steps[k - 1]:.6g} s where the median is {1 / rate:.6g} s; filtering "
                         "and differentiating need uniformly sampled data (resample it, or give "
                         "dq and ddq)")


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

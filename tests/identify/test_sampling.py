"""Time stamps as recorded: jitter and long steps resampled, gaps split, as Pinocchio's truth shows.

The recordings are the 2R arm's excitation evaluated at the recorded (jittered) times from its
Fourier series, τ of a perturbed arm by Pinocchio (tests/identify/pinocchio_truth.py), so the
truth at every time stamp is known exactly; identify() gets t, q and τ only.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio_truth
import pytest
from pinocchio_truth import TERMS

from armdyn.errors import DataWarning, InputError
from armdyn.identification import identify, measurements, read_csv, sampling
from armdyn.identification.filtering import prepare
from conftest import arm_of

RATE = 200.0  # Hz
DURATION = 30.0  # s: three periods of the 0.1 Hz excitation
# Noise-free data: what is left of the held-out error is the filter's and the differences'
# (about 1e-4 of τ on uniform data); resampled data must stay within this of it.
SAME_AS_UNIFORM = 3e-3


@pytest.fixture(scope="module")
def recorder():
    """``record(t)``: t, q, τ of the true 2R arm at times t (exact, no noise)."""
    arm = arm_of("planar_2r")
    return arm, pinocchio_truth.recorder(arm)


def _jittered(seed=0, jitter=0.2, missing=60):
    """Uniform 200 Hz times moved by up to ±jitter of a step, ``missing`` isolated samples
    dropped (so that many steps of about two)."""
    rng = np.random.default_rng(seed)
    count = int(DURATION * RATE)
    t = (np.arange(count) + rng.uniform(-jitter, jitter, count)) / RATE
    return np.delete(t, rng.choice(np.arange(100, count - 100, 5), missing, replace=False))


def _error(fit) -> float:
    return float(np.linalg.norm(fit.measured - fit.predicted) / np.linalg.norm(fit.measured))


def _identify(arm, data):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = identify(arm, data, TERMS, validation=0.3)
    return result, [str(w.message) for w in caught if issubclass(w.category, DataWarning)]


@pytest.fixture(scope="module")
def uniform_result(recorder):
    arm, record = recorder
    return _identify(arm, record(np.arange(int(DURATION * RATE)) / RATE))


def test_uniform_time_stamps_are_used_as_recorded(uniform_result):
    """No jitter: nothing resampled, no warning, one segment."""
    result, messages = uniform_result
    assert messages == []
    assert result.filter["timing"] is None and result.filter["segments"] == 1
    assert _error(result.validation) < 1e-3


def test_jitter_and_long_steps_are_resampled_and_fit_as_well(recorder, uniform_result):
    """±20 % jitter and 60 steps with a sample missing: one warning line saying so; the
    held-out error as on uniform data."""
    arm, record = recorder
    result, messages = _identify(arm, record(_jittered()))
    assert len(messages) == 1, messages
    assert "time stamps resampled onto a uniform grid of the median step 5" in messages[0]
    assert "60 long steps (> 1.5 steps: samples missing) bridged" in messages[0]
    assert "split" not in messages[0]
    timing = result.filter["timing"]
    assert timing["long_steps"] == 60 and timing["gaps"] == [] and timing["resampled"]
    assert timing["step_s"] == pytest.approx(1 / RATE, rel=0.01)
    assert 0.1 < timing["jitter_rms"] < 0.2 and timing["jitter_max"] <= 0.4
    assert _error(result.validation) < _error(uniform_result[0].validation) + SAME_AS_UNIFORM


def test_the_time_stamps_matter(recorder, uniform_result):
    """Negative control: the same jittered samples taken as uniform (t replaced by k h) fit far
    worse, so the test above measures the resampling."""
    arm, record = recorder
    data = record(_jittered())
    wrong = measurements(np.arange(data.samples) / RATE, data.q, data.tau,
                         joint_names=arm.joint_names)
    result, _ = _identify(arm, wrong)
    assert _error(result.validation) > 10 * SAME_AS_UNIFORM


def _gapped():
    """Jittered times with two real gaps: 0.6 s missing at 10 s, a 2 s clock jump at 20 s."""
    t = _jittered(seed=1, missing=0)
    t = t[(t < 10.0) | (t > 10.6)]
    t[t > 20.0] += 2.0
    return t


def test_gaps_split_the_recording_filtered_apart(recorder, uniform_result):
    """A gap and a clock jump: three segments, each filtered and differentiated on its own
    (margins at each end), said in the same line; the fit as good as without gaps."""
    arm, record = recorder
    result, messages = _identify(arm, record(_gapped()))
    assert len(messages) == 1, messages
    assert "split at 2 gaps (steps > 12.5 ms: 0.6" in messages[0]
    assert "into 3 segments filtered apart" in messages[0]
    assert result.filter["segments"] == 3
    gaps = result.filter["timing"]["gaps"]
    assert gaps[0][0] < 10.0 < 10.6 < gaps[0][1] and gaps[1][1] - gaps[1][0] > 2.0
    fitted = np.concatenate([result.fit.t, result.validation.t])
    margin = result.filter["margin"] / RATE
    for before, after in gaps:  # no kept sample within a margin of either side of a gap
        assert not np.any((fitted > before - margin) & (fitted < after + margin))
    assert _error(result.validation) < _error(uniform_result[0].validation) + SAME_AS_UNIFORM


def test_bridging_a_gap_would_be_wrong(recorder, monkeypatch):
    """Negative control: with the gap threshold out of the way the 0.6 s gap and the 2 s jump
    are interpolated across, and the fit is far worse."""
    arm, record = recorder
    monkeypatch.setattr(sampling, "GAP_PERIODS", 1e9)
    result, messages = _identify(arm, record(_gapped()))
    assert result.filter["segments"] == 1 and "split" not in messages[0]
    assert _error(result.fit) > 10 * SAME_AS_UNIFORM


def test_a_segment_too_short_to_filter_is_said_and_not_used(recorder):
    """A 0.5 s piece between two gaps (margins of 0.6 s at each end): not used, said."""
    arm, record = recorder
    t = _jittered(seed=2, missing=0)
    t = t[(t < 12.0) | ((t > 13.0) & (t < 13.5)) | (t > 14.5)]
    with pytest.warns(DataWarning, match=r"1 segment shorter than the filter's margins not "
                                         r"used: t = 13\.0\d*-13\.4\d* s \(\d+ samples\)"):
        result = identify(arm, record(t), TERMS, validation=0)
    assert result.filter["segments"] == 2


def test_no_segment_long_enough_is_one_line(recorder):
    arm, record = recorder
    t = np.concatenate([np.arange(100) / RATE, 5 + np.arange(100) / RATE])
    with pytest.raises(InputError, match=r"200 samples \(split at 1 gaps; the longest segment "
                                         r"has 100\); the filter drops 120 at each end"):
        identify(arm, record(t), TERMS)


def test_a_time_that_goes_back_is_an_error_naming_the_line(tmp_path, recorder):
    """Resampling does not hide a clock that goes backwards: the file's line is named."""
    arm, record = recorder
    data = record(np.arange(400) / RATE)
    path = data.to_csv(tmp_path / "back.csv")
    lines = path.read_text().splitlines()
    lines[101], lines[102] = lines[102], lines[101]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"back\.csv: column 't', line 103: t = 0\.5 s does not "
                                         r"come after the previous sample's 0\.505 s"):
        read_csv(path, arm.joint_names)


def test_measured_dq_and_ddq_need_no_uniform_time(recorder):
    """With dq and ddq measured nothing is filtered: jittered samples are used as recorded."""
    arm, record = recorder
    t = _jittered()
    data = record(t)
    _, dq, ddq = record.states(t)
    full = measurements(t, data.q, data.tau, dq, ddq, arm.joint_names)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        prepared = prepare(full)
    assert prepared.timing is None and np.array_equal(prepared.t, t)

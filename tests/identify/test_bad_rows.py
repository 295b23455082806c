"""Bad rows: one line naming the file, the line and the column, or skipped and counted.

Recordings of the 2R arm from Pinocchio's truth (pinocchio_truth.recorder), written to CSV and
corrupted the ways real files are: 1e154 in a joint angle, inf, NaN, a cell that is not a
number, a row with a field missing, a last line cut short by a crash.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio_truth
import pytest
from pinocchio_truth import TERMS

from armdyn.cli import main
from armdyn.errors import BadRowError, DataWarning
from armdyn.identification import identify, measurements, read_csv
from armdyn.identification.data import ABSURD
from conftest import arm_of, urdf_path

RATE = 200.0
# Noise-free data after dropping rows: held out within this of the clean recording's error.
SAME_AS_CLEAN = 3e-3


@pytest.fixture(scope="module")
def arm():
    return arm_of("planar_2r")


@pytest.fixture(scope="module")
def record(arm):
    return pinocchio_truth.recorder(arm)


@pytest.fixture(scope="module")
def clean(tmp_path_factory, record):
    """30 s at 200 Hz as CSV; its lines (header first)."""
    path = record(np.arange(6000) / RATE).to_csv(tmp_path_factory.mktemp("rows") / "clean.csv")
    return path.read_text().splitlines()


def _corrupt(tmp_path, lines, edits, ending="\n"):
    """The CSV with ``{line number (1 = header): new text}`` applied."""
    lines = list(lines)
    for number, text in edits.items():
        lines[number - 1] = text(lines[number - 1]) if callable(text) else text
    path = tmp_path / "corrupt.csv"
    path.write_text("\n".join(lines) + ending)
    return path


def _cell(column: int, value: str):
    def edit(line):
        cells = line.split(",")
        cells[column] = value
        return ",".join(cells)
    return edit


# header: t, q.joint1, q.joint2, tau.joint1, tau.joint2
@pytest.mark.parametrize("edits, row, column, match", [
    ({101: _cell(1, "1e154")}, "line 101", "q.joint1",
     r"line 101, column 'q\.joint1': 1e\+154 is absurd for a joint position; give \|q\| <= "
     r"1e\+06 rad or m"),
    ({50: _cell(4, "inf")}, "line 50", "tau.joint2",
     r"line 50, column 'tau\.joint2': inf is not a finite number"),
    ({7: _cell(2, "nan"), 9: _cell(3, "-1e30")}, "line 7", "q.joint2", r"line 7, .*nan"),
    ({300: _cell(3, "-2e7")}, "line 300", "tau.joint1", r"-2e\+07 is absurd for a joint torque"),
    ({12: _cell(0, "1.7e18")}, "line 12", "t", r"1\.7e\+18 is absurd for a time; give \|t\| <= "
     r"1e\+10 s"),
    ({40: _cell(2, "0.1.2")}, "line 40", "q.joint2", r"'0\.1\.2' is not a number"),
    ({40: lambda line: line.rsplit(",", 1)[0]}, "line 40", None, r"line 40: 4 values for 5 "
     r"columns; give one value per column of the header"),
])
def test_a_bad_row_is_one_line_naming_file_line_and_column(tmp_path, arm, clean, edits, row,
                                                           column, match):
    path = _corrupt(tmp_path, clean, edits)
    with pytest.raises(BadRowError, match=match) as caught:
        read_csv(path, arm.joint_names)
    error = caught.value
    assert (error.path, error.row, error.column) == (str(path), row, column)
    assert str(error).startswith(f"{path}: {row}") and "\n" not in str(error)
    assert str(error).endswith("(or drop_bad_rows=True to skip such rows)")


def test_a_truncated_last_line_says_so(tmp_path, arm, clean):
    """The writer crashed mid-line: the file ends without a line break in a short row."""
    cut = clean[-1][:len(clean[-1]) // 2].rstrip(",")
    path = _corrupt(tmp_path, clean, {len(clean): cut}, ending="")
    with pytest.raises(BadRowError, match=rf"line {len(clean)}: \d values for 5 columns \(the "
                                          r"file ends in this line without a line break: "
                                          r"truncated\?\)"):
        read_csv(path, arm.joint_names)
    with pytest.warns(DataWarning, match=rf"dropped 1 bad row of 6000 \(line {len(clean)};"):
        data = read_csv(path, arm.joint_names, drop_bad_rows=True)
    assert data.samples == 5999
    path = _corrupt(tmp_path, clean, {len(clean): clean[-1].rsplit(",", 1)[0] + ",2e"},
                    ending="")
    with pytest.raises(BadRowError, match=rf"line {len(clean)}, column 'tau\.joint2': '2e' is "
                                          r"not a number \(the file ends in this line without "
                                          r"a line break: truncated\?\)"):
        read_csv(path, arm.joint_names)


def test_dropped_rows_are_counted_and_the_rest_kept_exactly(tmp_path, arm, clean):
    edits = {10: _cell(1, "1e154"), 11: _cell(3, "nan"), 500: lambda line: line + ",7",
             2000: _cell(2, "x")}
    path = _corrupt(tmp_path, clean, edits)
    with pytest.warns(DataWarning, match=r"corrupt\.csv: dropped 4 bad rows of 6000 \(lines 10, "
                                         r"11, 500, 2000; the first, line 10, column "
                                         r"'q\.joint1': 1e\+154 is absurd"):
        data = read_csv(path, arm.joint_names, drop_bad_rows=True)
    original = read_csv(_corrupt(tmp_path, clean, {}), arm.joint_names)
    keep = np.setdiff1d(np.arange(6000), np.array(sorted(edits)) - 2)
    np.testing.assert_array_equal(data.t, original.t[keep])
    np.testing.assert_array_equal(data.tau, original.tau[keep])
    assert list(data.lines[:9]) == [2, 3, 4, 5, 6, 7, 8, 9, 12]


def test_bad_array_samples_are_named_by_sample(arm, record):
    data = record(np.arange(400) / RATE)
    q = data.q.copy()
    q[17, 1] = np.nan
    with pytest.raises(BadRowError, match=r"<arrays>: sample 18, column 'q\.joint2': nan is "
                                          "not a finite number"):
        measurements(data.t, q, data.tau, joint_names=arm.joint_names)
    with pytest.warns(DataWarning, match=r"dropped 1 bad row of 400 \(sample 18;"):
        kept = measurements(data.t, q, data.tau, joint_names=arm.joint_names,
                            drop_bad_rows=True)
    assert kept.samples == 399 and np.all(np.isfinite(kept.q))


def test_the_limits_are_beyond_any_arm():
    """Absurd means garbage: a continuous joint's thousand turns, 100 rad/s, 10 kN·m pass."""
    assert ABSURD["q"] >= 1e3 * 2 * np.pi and ABSURD["dq"] >= 100 and ABSURD["tau"] >= 1e4
    assert ABSURD["t"] > 2e9  # Unix time in s


def test_dropped_rows_leave_holes_handled_as_any_other(tmp_path, arm, clean):
    """Five scattered bad rows (one sample missing each: bridged) and a run of 20 (a gap:
    split): the fit as good as on the clean file."""
    scattered = {line: _cell(1, "1e154") for line in (800, 1600, 2400, 3200, 4000)}
    run = {line: _cell(3, "inf") for line in range(3500, 3520)}
    path = _corrupt(tmp_path, clean, scattered | run)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = identify(arm, str(path), TERMS, validation=0.3, drop_bad_rows=True)
    messages = [str(w.message) for w in caught if issubclass(w.category, DataWarning)]
    assert len(messages) == 2 and "dropped 25 bad rows of 6000" in messages[0]
    assert "5 long steps" in messages[1] and "split at 1 gap (steps > 12.5 ms: 0.105 s" \
        in messages[1]
    assert result.filter["segments"] == 2
    reference = identify(arm, str(_corrupt(tmp_path, clean, {})), TERMS, validation=0.3)
    assert result.validation.relative_error < (reference.validation.relative_error
                                               + SAME_AS_CLEAN)


def test_the_cli_names_its_flag_and_drops_with_it(capsys, tmp_path, clean):
    """armdyn identify: exit 2, one line ending with --drop-bad-rows; with it, exit 0 and the
    count on stderr."""
    path = _corrupt(tmp_path, clean, {101: _cell(1, "1e154")})
    planar = str(urdf_path("planar_2r"))
    code = main(["identify", planar, "--data", str(path)])
    _, err = capsys.readouterr()
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith(f"armdyn: error: {path}: line 101, column 'q.joint1': 1e+154 is "
                          "absurd")
    assert err.strip().endswith("(or --drop-bad-rows to skip such rows)")
    code = main(["identify", planar, "--data", str(path), "--drop-bad-rows"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert f"armdyn: warning: {path}: dropped 1 bad row of 6000 (line 101;" in err
    assert "torque RMS per joint" in out

"""The one per-state comparison rule (armdyn/checks/comparison.py) and the JUnit writer."""

from __future__ import annotations

import math
from xml.etree import ElementTree

import numpy as np
import pytest

from armdyn.checks.comparison import compare_states
from armdyn.checks.junit import junit, suite_name

NAMES = ["a", "b"]


def test_within_and_beyond_the_tolerance():
    """err <= atol + rtol * max|ref| per state: 1e-9 off on a scale of 2 passes at rtol 1e-9
    (bound 2.1e-9); 3e-9 off fails, and the worst entry and its values are reported."""
    ref = np.array([[2.0, 1.0], [2.0, 1.0]])
    ok = compare_states(ref + [[1e-9, 0.0], [0.0, 0.0]], ref, 1e-9, 1e-10, NAMES)
    assert ok.passed and ok.failed_states == 0 and ok.joints == ()
    bad = compare_states(ref + [[0.0, 0.0], [0.0, 3e-9]], ref, 1e-9, 1e-10, NAMES)
    assert not bad.passed and bad.failed_states == 1 and bad.worst_state == 1
    assert bad.worst_entry == (1,) and bad.worst_names == ("b",) and bad.joints == ("b",)
    assert bad.max_abs == pytest.approx(3e-9) and bad.max_rel == pytest.approx(1.5e-9)
    assert bad.reference == 1.0 and bad.current == pytest.approx(1.0 + 3e-9)


def test_zero_reference_uses_the_absolute_floor():
    """A zero quantity (C at rest): relative to atol / rtol, so 5e-11 passes, 2e-10 fails."""
    ref = np.zeros((1, 2, 2))
    assert compare_states(ref + 5e-11, ref, 1e-9, 1e-10, NAMES).passed
    result = compare_states(ref + 2e-10, ref, 1e-9, 1e-10, NAMES)
    assert not result.passed and result.max_rel == pytest.approx(2e-9)
    assert result.joints == ("a", "b")


@pytest.mark.parametrize("side", ["current", "reference"])
def test_nan_on_either_side_fails(side):
    """The NaN rule: a NaN in our values or in the reference fails its state, as inf."""
    ref = np.ones((3, 2))
    ours = ref.copy()
    (ours if side == "current" else ref)[2, 1] = math.nan
    result = compare_states(ours, ref, 1e-9, 1e-10, NAMES)
    assert not result.passed and result.failed_states == 1
    assert result.worst_state == 2 and result.worst_names == ("b",)
    assert math.isinf(result.max_abs)


def test_junit_counts_failures_and_escapes():
    text = junit(suite_name("check", "arm", "base", "tool0", {"arm_id": "x"}),
                 [("M <ok>", None, "fine"), ("g", "off by 1 & more", "")], system_out="a<b")
    root = ElementTree.fromstring(text)
    assert root.get("tests") == "2" and root.get("failures") == "1"
    suite = root.find("testsuite")
    assert suite.get("name") == "armdyn.check.arm[base->tool0, arm_id:=x]"
    cases = suite.findall("testcase")
    assert cases[0].get("name") == "M <ok>" and cases[0].find("failure") is None
    assert cases[1].find("failure").get("message") == "off by 1 & more"
    assert suite.find("system-out").text == "a<b"

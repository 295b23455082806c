"""The URDF is parsed once per load: the import's parse travels with the Arm to every reader
of the same bytes (``<dynamics>``, the text for Pinocchio, the parameters)."""

from __future__ import annotations

import pytest

import armdyn
from armdyn.urdf import _xml, joint_terms, parameters, text
from conftest import URDF_DIR

# Every module that parses a URDF it is given as bytes, and the Arm.
READERS = (joint_terms, parameters, text, armdyn.arm)


@pytest.fixture
def parses(monkeypatch):
    """Counts the parses of URDF bytes by the readers (a list of the sources parsed)."""
    seen = []

    def counting(data, source, *args, **kwargs):
        seen.append(source)
        return _xml.parse_xml(data, source, *args, **kwargs)

    for module in READERS:
        monkeypatch.setattr(module, "parse_xml", counting)
    return seen


def _read_everything(arm):
    """What validate, export and the parametric model read of the URDF besides the chain."""
    arm.left_out_note()
    arm.joint_terms("viscous,coulomb")
    text.urdf_text(arm.urdf_bytes, arm.source, arm.urdf_document)
    arm.parameter_space  # noqa: B018 (a property that reads the URDF)


def test_a_fresh_load_reads_the_imports_parse(tmp_path, monkeypatch, parses):
    """Loaded from a cold chain cache, the arm parses nothing again: the import's document
    serves every reader."""
    monkeypatch.setenv("ARMDYN_CACHE_DIR", str(tmp_path))
    arm = armdyn.load_urdf(URDF_DIR / "design_arm.urdf")
    _read_everything(arm)
    assert parses == []


def test_a_cached_chain_parses_once(tmp_path, monkeypatch, parses):
    """Loaded from the chain cache (no import ran), the readers share one parse."""
    monkeypatch.setenv("ARMDYN_CACHE_DIR", str(tmp_path))
    armdyn.load_urdf(URDF_DIR / "design_arm.urdf")  # fills the chain cache
    arm = armdyn.load_urdf(URDF_DIR / "design_arm.urdf")
    _read_everything(arm)
    _read_everything(arm)
    assert len(parses) == 1, parses

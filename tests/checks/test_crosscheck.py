"""armdyn crosscheck against real Pinocchio, iDynTree and MuJoCo (armdyn[engines])."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from lxml import etree

import armdyn
from armdyn.checks.crosscheck import crosscheck
from armdyn.cli import main
from conftest import REPO, arm_of, urdf_path

pytest.importorskip("mujoco")
pytest.importorskip("idyntree")

# armdyn's side of the tests about an engine's explanation (a refused link, a disagreement
# naming the link): NumPy evaluates the same derivation without compiling a variant of the
# design arm each (~5 s of gcc); the agreement tests keep the default, compiled backend.
EXPLAINED = "numpy"


def _worst(report) -> float:
    return max(c.max_rel for e in report.engines for c in e.comparisons.values())


@pytest.mark.parametrize("name", ["ur5", "panda", "design_arm"])
def test_real_arms_agree_across_engines(name):
    report = crosscheck(arm_of(name), samples=3)
    assert report.passed, report.table()
    assert [e.engine for e in report.engines] == ["pinocchio", "idyntree", "mujoco"]
    assert _worst(report) < 1e-13


def _design(edit) -> bytes:
    root = etree.fromstring(urdf_path("design_arm").read_bytes())
    edit(root)
    return etree.tostring(root)


def _load(data: bytes, tmp_path):
    path = tmp_path / "variant.urdf"
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return armdyn.load_urdf(path)


def _rotated_full_and_tool(root):
    for i, inertial in enumerate(root.iter("inertial")):
        inertial.find("origin").set("rpy", f"{0.3 + i / 10} -0.4 {0.7 - i / 5}")
        inertia = inertial.find("inertia")
        smallest = min(float(inertia.get(k)) for k in ("ixx", "iyy", "izz"))
        inertia.set("ixy", repr(0.2 * smallest))
        inertia.set("iyz", repr(-0.1 * smallest))
    last = root.findall("link")[-1].get("name")
    root.append(etree.fromstring(
        f'<joint name="tool_mount" type="fixed"><parent link="{last}"/><child link="tool"/>'
        '<origin xyz="0.02 -0.01 0.09" rpy="0.5 -1.1 2.0"/></joint>'))
    root.append(etree.fromstring(
        '<link name="tool"><inertial><origin xyz="0.03 0.0 0.12" rpy="0.2 0.3 -0.4"/>'
        '<mass value="6.0"/><inertia ixx="0.05" ixy="0.004" ixz="-0.002" iyy="0.04" '
        'iyz="0.003" izz="0.03"/></inertial></link>'))


def test_rotated_inertial_frames_full_tensors_and_a_heavy_tool_agree(tmp_path):
    report = crosscheck(_load(_design(_rotated_full_and_tool), tmp_path), samples=3)
    assert report.passed, report.table()
    assert _worst(report) < 1e-13


def _inertia(root, link: str, **values):
    inertia = root.find(f"link[@name='{link}']/inertial/inertia")
    for key, value in values.items():
        inertia.set(key, value)


def test_triangle_violation_on_a_link_fixed_to_the_world_is_explained(tmp_path):
    def edit(root):
        base = root.find("link[@name='base_link']")
        base.append(etree.fromstring(
            '<inertial><mass value="3"/><inertia ixx="0.01" iyy="0.01" izz="0.05" ixy="0" '
            'ixz="0" iyz="0"/></inertial>'))

    report = crosscheck(_load(_design(edit), tmp_path), samples=1, backend=EXPLAINED)
    mujoco = report.engines[2]
    assert not report.passed and not mujoco.comparisons
    assert "mujoco refuses link 'base_link': inertia breaks A + B ≥ C" in mujoco.explanation
    assert "balanceinertia" in mujoco.explanation and "would not change" in mujoco.explanation
    assert report.engines[0].passed and report.engines[1].passed


def test_triangle_violation_within_round_off_on_the_chain_is_explained(tmp_path):
    # link2: ixx + iyy = izz (1 + 2e-9): armdyn reads it (its floor is 1e-6 of the trace),
    # MuJoCo refuses it.
    report = crosscheck(_load(_design(lambda root: _inertia(
        root, "link2", izz=repr((0.05208333333333333 * 2) * (1 + 2e-9)))), tmp_path), samples=1,
        backend=EXPLAINED)
    line = report.engines[2].explanation
    assert "mujoco refuses link 'link2': inertia breaks A + B ≥ C" in line, line
    assert 'with balanceinertia="true" it would change M by' in line
    assert main(["crosscheck", str(tmp_path / "variant.urdf"), "--samples", "0",
                 "--backend", EXPLAINED]) == 1


def test_massless_moving_link_is_explained(tmp_path):
    def edit(root):
        inertial = root.find("link[@name='link3']/inertial")
        inertial.getparent().remove(inertial)

    report = crosscheck(_load(_design(edit), tmp_path), samples=1, backend=EXPLAINED)
    line = report.engines[2].explanation
    assert "mujoco refuses link 'link3'" in line and "massless" in line, line
    assert "boundmass" in line and "would change M by" in line
    assert report.engines[0].passed and report.engines[1].passed


def test_command_line_codes(tmp_path):
    design = str(REPO / "urdf" / "design_arm.urdf")
    assert main(["crosscheck", design, "--samples", "1", "--json", str(tmp_path / "c.json"),
                 "--junit", str(tmp_path / "c.xml")]) == 0
    assert '"armdyn.crosscheck/1"' in (tmp_path / "c.json").read_text()
    assert main(["crosscheck", design, "--engines", "bullet"]) == 2
    # MuJoCo absent: exit 4, naming the extra.
    code = ("import sys; sys.modules['mujoco'] = None; from armdyn.cli import main; "
            f"sys.exit(main(['crosscheck', {design!r}, '--engines', 'mujoco']))")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert done.returncode == 4, done.stderr
    assert 'pip install "armdyn[engines]"' in done.stderr


def _prismatic_and_continuous(root):
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    joints["joint3"].set("type", "prismatic")
    joints["joint3"].find("limit").attrib.update({"lower": "-0.2", "upper": "0.3"})
    joints["joint6"].set("type", "continuous")


def test_prismatic_and_continuous_joints_agree(tmp_path):
    report = crosscheck(_load(_design(_prismatic_and_continuous), tmp_path), samples=3)
    assert report.passed, report.table()
    assert _worst(report) < 1e-13


def test_a_disagreement_names_the_link(tmp_path):
    # armdyn's model of the file with link3 1 % heavier, against the engines' of the file.
    def heavier(root):
        mass = root.find("link[@name='link3']/inertial/mass")
        mass.set("value", repr(float(mass.get("value")) * 1.01))

    wrong = _load(_design(heavier), tmp_path).dynamics(backend=EXPLAINED)
    report = crosscheck(arm_of("design_arm"), samples=2, dynamics=wrong)
    assert not report.passed
    for engine in report.engines:
        assert "disagrees: M by" in engine.explanation, engine.explanation
        assert "is 'joint3', moving link 'link3'" in engine.explanation
    assert "FAIL" in report.table() and "link3" in report.table().splitlines()[-1]


def _on_a_floating_mount(root):
    """A world link above the arm's root, joined by a rotated, offset floating world_joint."""
    base = root.find("link").get("name")
    root.insert(0, etree.fromstring('<link name="world"/>'))
    root.insert(1, etree.fromstring(
        f'<joint name="world_joint" type="floating"><parent link="world"/><child link="{base}"/>'
        '<origin xyz="0.3 -0.2 0.5" rpy="0.4 -0.3 0.9"/></joint>'))


@pytest.mark.parametrize("base", ["base_link", "link2"])
def test_base_below_a_floating_world_joint(tmp_path, base):
    """With --base below a floating world_joint (or a revolute joint too), each engine is
    given the model below the base, placed and with gravity where the base is: iDynTree,
    which refuses a floating joint anywhere in its file, loads it and every engine agrees."""
    path = tmp_path / "mounted.urdf"
    path.write_bytes(_design(_on_a_floating_mount))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = armdyn.load_urdf(path, base=base)
    assert "world_joint" in arm.chain.locked_joints
    assert np.abs(arm.chain.base_rotation - np.eye(3)).max() > 0.1  # gravity is rotated
    report = crosscheck(arm, samples=3)
    assert report.passed, report.table()
    assert _worst(report) < 1e-13

"""pytest plugin: check an arm's dynamics against its snapshot from a user's own test suite.

Registered through the ``pytest11`` entry point, so installing armdyn is enough::

    def test_arm(armdyn_check):
        armdyn_check("urdf/my_arm.urdf")    # compares with urdf/my_arm.dyn.json

The test fails with :meth:`armdyn.checks.CheckResult.message` (which quantities and joints
changed, by how much, and what changed per link) when the dynamics changed, and when the
snapshot is missing, corrupt or from a newer armdyn. ``pytest --armdyn-update`` writes (or
rewrites) every snapshot the tests ask for instead of checking them, and lists them at the
end of the run; a parametric model's snapshot keeps its parameters (the names, or the
parameter file next to the snapshot, else the expressions it recorded) unless the test gives
``parameters``, and a snapshot with frames (``armdyn snapshot --frames``) records the same
frames again.

Until the fixture is used only armdyn's light core is imported (its package, numpy; about
0.1 s); derivation, Pinocchio and yourdfpy load when a test asks for ``armdyn_check``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from armdyn.checks.regression import check_urdf
from armdyn.checks.snapshot import find_snapshot, load_snapshot, parameter_map_of, snapshot_urdf
from armdyn.errors import ArmdynError

_WRITTEN = pytest.StashKey[list]()


def pytest_addoption(parser) -> None:
    """Add the ``--armdyn-update`` option (group "armdyn")."""
    group = parser.getgroup("armdyn", "armdyn dynamics snapshots")
    group.addoption("--armdyn-update", action="store_true", default=False,
                    help="write (or rewrite) the snapshots that armdyn_check compares with, "
                         "instead of comparing")


def pytest_configure(config) -> None:
    """Start the session's list of the snapshots written."""
    config.stash[_WRITTEN] = []


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    """List the snapshots written in the session, if any, at the end of the report."""
    written = config.stash.get(_WRITTEN, [])
    if written:
        terminalreporter.write_sep("-", f"armdyn: wrote {len(written)} snapshot(s)")
        for path in written:
            terminalreporter.write_line(str(path))


def _resolve(path, rootpath: Path) -> Path:
    """A relative path from the working directory, or else from pytest's rootdir."""
    path = Path(path)
    if path.is_absolute() or path.exists():
        return path
    candidate = rootpath / path
    return candidate if candidate.exists() else path


def _recorded_inputs(path: Path) -> dict:
    """The ``inputs`` of an existing snapshot at ``path`` ({} for none, or an unreadable one)."""
    if not path.exists():
        return {}
    try:
        return load_snapshot(path).get("inputs", {})
    except ArmdynError:
        return {}


def _recorded_frames(path: Path) -> list[str] | None:
    """The frames an existing snapshot at ``path`` records, to record them again on rewriting.

    None for a snapshot without frames, or none at all (an unreadable one is rewritten
    without).
    """
    frames = _recorded_inputs(path).get("frames")
    return list(frames) if frames else None


def _recorded_parameters(path: Path):
    """The parameters an existing snapshot at ``path`` records, to keep them on rewriting.

    Names as names (nominal values from the URDF now); a parameter file from next to the
    snapshot if it is there, else the expressions and nominal values recorded. None for a
    plain snapshot or none at all (an unreadable one is rewritten plain).
    """
    record = _recorded_inputs(path).get("parameters")
    if not record:
        return None
    if "file" not in record:
        return list(record["names"])
    beside = path.parent / record["file"]
    return str(beside) if beside.is_file() else parameter_map_of(record)


def _recorded_root_joint(path: Path) -> str | None:
    """The root joint an existing snapshot at ``path`` records (None: fixed, or none)."""
    return _recorded_inputs(path).get("root_joint")


@pytest.fixture
def armdyn_check(request):
    """Fixture: a function that fails the test unless the arm's dynamics match its snapshot.

    The function is ``armdyn_check(urdf, snapshot=None, base=None, tip=None, xacro_args=None,
    rtol=None, atol=None, backend=None, parameters=None, root_joint=None)``.

    Args of the returned function:
        urdf: URDF or ``.xacro`` file; a relative path is taken from the working directory,
            or else from pytest's rootdir.
        snapshot: the snapshot file (default ``<name>.dyn.json`` next to the URDF).
        base, tip, xacro_args: default to those recorded in the snapshot.
        rtol, atol: tolerances (default 1e-9, 1e-10, as ``armdyn check``).
        backend: compiled backend (default: the fastest available).
        parameters: a parametric model's parameters (as for ``armdyn check --parameters``);
            default the snapshot's, which ``--armdyn-update`` keeps.
        root_joint: ``"free-flyer"`` or ``"planar"`` for a floating base (as for
            :func:`armdyn.load_urdf`); default the snapshot's, which ``--armdyn-update``
            keeps (fixed when it records none).

    Returns:
        The passing :class:`armdyn.checks.CheckResult`. With ``--armdyn-update`` the
        snapshot is written first and the result compares with it.
    """
    update = request.config.getoption("armdyn_update")
    written = request.config.stash.get(_WRITTEN, [])
    rootpath = request.config.rootpath

    def check(urdf: str | os.PathLike, snapshot: str | os.PathLike | None = None,
              base: str | None = None, tip: str | None = None, xacro_args: dict | None = None,
              rtol: float | None = None, atol: float | None = None,
              backend: str | None = None, parameters=None, root_joint: str | None = None):
        __tracebackhide__ = True
        # The command line's words for rewriting a snapshot; deferred, since it imports every
        # command module (costs a session that never uses the fixture).
        from armdyn.cli.snapshot import snapshot_command

        def rewrite(*arguments, **options) -> str:
            return f"{snapshot_command(*arguments, **options)} (or pytest --armdyn-update)"

        urdf = _resolve(urdf, rootpath)
        path = Path(snapshot) if snapshot is not None else find_snapshot(urdf)
        if snapshot is not None and not path.is_absolute() and not path.exists():
            path = _resolve(path, rootpath)
        try:
            if update:
                chosen = parameters if parameters else _recorded_parameters(path)
                root = root_joint or _recorded_root_joint(path) or "fixed"
                _, path = snapshot_urdf(urdf, path, base=base, tip=tip, xacro_args=xacro_args,
                                        backend=backend, parameters=chosen, root_joint=root,
                                        frames=_recorded_frames(path))
                written.append(path)
                return check_urdf(urdf, path, base=base, tip=tip, xacro_args=xacro_args,
                                  rtol=rtol, atol=atol, backend=backend, parameters=chosen,
                                  rewrite=rewrite, root_joint=root)
            if not path.exists():
                floating = root_joint if root_joint not in (None, "fixed") else None
                command = snapshot_command(urdf, path, base, tip, xacro_args,
                                           root_joint=floating)
                pytest.fail(f"{path}: no armdyn snapshot of {urdf} yet; write it with: pytest "
                            f"--armdyn-update (or {command})", pytrace=False)
            result = check_urdf(urdf, path, base=base, tip=tip, xacro_args=xacro_args,
                                rtol=rtol, atol=atol, backend=backend, parameters=parameters,
                                rewrite=rewrite, root_joint=root_joint)
        except ArmdynError as exc:  # a bad URDF or snapshot: its one-line message says it all
            pytest.fail(f"armdyn: {exc}", pytrace=False)
        if not result.passed:
            pytest.fail(result.message(), pytrace=False)
        return result

    return check

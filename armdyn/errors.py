"""Every error and warning armdyn raises.

All exceptions derive from :class:`ArmdynError`. URDF problems derive from
:class:`URDFError` and carry the pieces of their message as attributes
(``path``, ``element``, ``name``) so that callers never parse strings. Their
message has the form::

    <file>: <element> '<name>': <what is wrong>; <what would be valid>
"""

from __future__ import annotations


class ArmdynError(Exception):
    """Root of every exception raised by armdyn."""


class ArmdynWarning(UserWarning):
    """Soft problems (a massless leaf link, an unnormalised axis): the model is still right."""


class URDFError(ArmdynError):
    """A URDF that cannot be turned into a correct chain.

    Attributes:
        path: the file (or ``"<string>"``) the URDF came from.
        element: the XML element kind, e.g. ``"joint"``, ``"link"``, ``"inertia"``.
        name: the ``name`` attribute of that element (or of its link/joint), if any.
        problem: what is wrong.
        valid: what would be valid instead.
    """

    def __init__(self, path, element: str, name: str | None, problem: str, valid: str = ""):
        self.path = str(path)
        self.element = element
        self.name = name
        self.problem = problem
        self.valid = valid
        where = f"{element} '{name}'" if name is not None else element
        message = f"{self.path}: {where}: {problem}"
        if valid:
            message += f"; {valid}"
        super().__init__(message)


class URDFSyntaxError(URDFError):
    """Not well-formed XML, or not a ``<robot>`` document."""


class URDFSecurityError(URDFError):
    """A DTD, entity declaration or external reference: refused for untrusted files."""


class URDFValueError(URDFError):
    """A number that is missing, not a number, not finite, or out of its valid range."""


class URDFInertiaError(URDFValueError):
    """A negative mass, or an inertia tensor that no rigid body can have."""


class URDFAxisError(URDFValueError):
    """A joint axis of zero length."""


class UnsupportedJointError(URDFError):
    """A joint type (floating, planar, mimic on the chain) that armdyn does not model."""


class URDFStructureError(URDFError):
    """Missing parent/child links, duplicate names, cycles, several roots."""


class ChainSelectionError(URDFError):
    """Unknown base/tip link names, or a tip that is not below the base."""


class InputError(ArmdynError, ValueError):
    """Numeric input of the wrong shape, or not finite."""


class MissingDependencyError(ArmdynError, ImportError):
    """An optional dependency is not installed; the message says how to install it."""

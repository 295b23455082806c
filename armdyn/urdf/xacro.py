""".xacro input: expanded to URDF bytes with the ``xacro`` package from PyPI, before parsing.

:func:`armdyn.urdf.read_urdf_bytes` calls :func:`expand_xacro` for every path ending in
``.xacro``, so a ``.xacro`` file is accepted wherever a URDF path is (``load_urdf``, every
command of the CLI with ``--xacro-arg NAME:=VALUE``). Everything downstream (the chain, the
model cache, ``urdf_sha256`` in reports and snapshots) sees the expanded bytes.

The expansion is xacro's own (``xacro.process_doc``, the function behind its command line),
without the banner comment xacro's command line adds: that banner holds the input path as
typed, so the same file reached by another relative path would expand to other bytes and
change the sha256 of snapshots.

Errors are :class:`XacroError` (a :class:`~armdyn.errors.URDFError`: exit code 3) naming the
file: a missing argument names it and says how to pass it; ``$(find PKG)`` says that it needs
a ROS installation; anything else xacro refuses is passed on with xacro's own words.
"""

from __future__ import annotations

import io
import os
import re
import threading
import warnings
import xml.parsers.expat
from pathlib import Path

from armdyn.errors import (
    ArmdynWarning,
    MissingDependencyError,
    URDFError,
    URDFStructureError,
    URDFValueError,
    XacroError,
    one_line,
)
from armdyn.urdf._xml import refuse_doctype

__all__ = ["XacroError", "blame_argument", "expand_xacro"]

# xacro keeps its state (arguments, file stack) in module globals: one expansion at a time.
_LOCK = threading.Lock()
_HOW_TO_PASS = "pass xacro_args={{'{name}': ...}}"


class _RecordingArgs(dict):
    """xacro's argument table, recording which names the file asks for (declares or uses)."""

    def __init__(self, values):
        super().__init__(values)
        self.asked = set()

    def __getitem__(self, key):
        self.asked.add(key)
        return super().__getitem__(key)

    def __contains__(self, key):
        self.asked.add(key)
        return super().__contains__(key)


def _xacro():
    try:
        import xacro
    except ImportError as exc:
        raise MissingDependencyError(
            '.xacro input needs the xacro package: pip install "armdyn[xacro]" (or pip install '
            'xacro)') from exc
    return xacro


def expand_xacro(path: str | os.PathLike, args: dict | None = None) -> bytes:
    """The URDF a ``.xacro`` file expands to, as UTF-8 bytes.

    Args:
        path: the ``.xacro`` file; ``<xacro:include>`` of relative paths is resolved from
            its folder, as xacro does.
        args: ``{name: value}`` for the file's ``$(arg name)`` (values are converted with
            ``str``); they override the defaults of ``<xacro:arg>``.

    Raises:
        armdyn.errors.MissingDependencyError: the ``xacro`` package is not installed.
        XacroError: xacro could not expand the file (the message names it and what is missing).
        armdyn.errors.URDFStructureError: the file cannot be read.

    Warns:
        armdyn.errors.ArmdynWarning: an argument in ``args`` that the file never asks for
            (probably a misspelt name: its default would be used silently).
    """
    source = str(path)
    args = {str(name): str(value) for name, value in (args or {}).items()}
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise URDFStructureError(path, "file", None, f"cannot be read ({exc.strerror})",
                                 "give the path of a readable .xacro file") from exc
    # The same refusal as for a URDF, before xacro's parser can expand anything.
    refuse_doctype(data, source, "xacro")
    xacro = _xacro()
    mappings = _RecordingArgs(args)
    with _LOCK:
        absolute = os.path.abspath(source)
        try:
            xacro.init_stacks(absolute)
            xacro.substitution_args_context["filename"] = absolute  # for $(dirname)
            document = xacro.parse(io.BytesIO(data))  # bytes: expat reads the encoding
            xacro.process_doc(document, mappings=mappings)
            text = document.toprettyxml(indent="  ", encoding="utf-8")
        except xml.parsers.expat.ExpatError as exc:
            raise XacroError(source, "xacro", None, f"malformed XML{_where(xacro, absolute)}: "
                             f"{exc}", "fix the XML so that it parses") from exc
        except Exception as exc:  # xacro raises XacroException, but also plain ones
            raise _translate(xacro, source, absolute, exc, args, data) from exc
        finally:
            xacro.substitution_args_context.clear()
            xacro.init_stacks(None)
            del xacro.all_includes[:]
    unused = sorted(set(args) - mappings.asked)
    if unused:
        warnings.warn(one_line(f"{source}: xacro argument(s) {', '.join(unused)} given but never "
                               "used by the file (misspelt? their defaults, if any, were used)"),
                      ArmdynWarning, stacklevel=4)
    return text


def _where(xacro, absolute: str) -> str:
    """The file xacro was reading when it failed (an included one, or the input)."""
    stack = [f for f in (xacro.filestack or []) if f]
    innermost = stack[-1] if stack else absolute
    return "" if innermost == absolute else f" (in included file {innermost})"


def _translate(xacro, source: str, absolute: str, exc: Exception, args: dict,
               data: bytes) -> XacroError:
    """Xacro's exception as an :class:`XacroError` saying what to do.

    An expression that fails on an argument's value (``--xacro-arg payload_mass:=abc`` in
    ``${1.0 + $(arg payload_mass)}``) blames the argument, not the file.
    """
    from xacro.substitution_args import ArgException

    inner = getattr(exc, "exc", None)
    where = _where(xacro, absolute)
    # $(arg NAME) raises ArgException; ${xacro.arg('NAME')} a KeyError inside the expression.
    if isinstance(inner, ArgException) or (isinstance(inner, KeyError)
                                           and "xacro.arg" in str(exc)):
        name = str(inner.args[0]) if inner.args else "?"
        return XacroError(source, "xacro arg", name,
                          f"needs a value and has none{where} (no <xacro:arg> default)",
                          _HOW_TO_PASS.format(name=name), argument=name)
    if (isinstance(inner, ImportError) and "ament" in str(inner)) or (
            type(inner).__name__ == "PackageNotFoundError"):
        return XacroError(source, "xacro", None,
                          f"uses $(find PKG){where}, which needs a ROS 2 installation that "
                          f"has the package ({inner})",
                          "expand it in the ROS workspace first (xacro FILE > FILE.urdf) and "
                          "give armdyn the URDF, or include by relative path instead of $(find)")
    message = " ".join(str(exc).split()) or type(exc).__name__  # one line, as every error
    blamed = _failing_argument(message, args, data)
    if blamed is not None:
        default = _declared_default(data, blamed)
        like = f" (its default is {default!r})" if default is not None else ""
        return XacroError(source, "xacro arg", blamed,
                          f"its value {args[blamed]!r} does not work in the file{where}: xacro "
                          f"could not evaluate it ({message})",
                          f"pass a value the expression takes{like}: "
                          f"xacro_args={{'{blamed}': ...}}, or fix the expression",
                          argument=blamed)
    if "missing attribute 'default'" in message:
        return XacroError(source, "xacro:arg", None,
                          f"declared without a default{where} (xacro requires one)",
                          "give <xacro:arg name=... default=...>, or use $(arg NAME) without "
                          "declaring it and pass the value (xacro_args={'NAME': ...})")
    return XacroError(source, "xacro", None, f"xacro could not expand it{where}: {message}",
                      "fix the .xacro file (run xacro on it to see the full context)")


def _failing_argument(message: str, args: dict, data: bytes) -> str | None:
    """The argument whose value made an expression fail, from xacro's message, or ``None``.

    An expression quoted in the message uses it (``$(arg NAME)``, ``xacro.arg('NAME')``, or a
    ``<xacro:property>`` of the file whose value does, at any depth), or the message quotes
    its value (``name 'abc' is not defined``).
    """
    expressions = re.findall(r"when evaluating expression '(.*?)'(?= when |$)", message)
    if not expressions:
        return None
    text = data.decode("utf-8", "replace")
    properties = re.findall(r"<xacro:property\s+name=[\"']([^\"']+)[\"']\s+value=[\"']([^\"']*)",
                            text)
    for name in args:
        uses = [rf"\$\(arg\s+{re.escape(name)}\s*\)", rf"arg\(\s*['\"]{re.escape(name)}['\"]\s*\)"]
        found = True
        while found:  # the properties whose value uses the argument, or such a property
            found = False
            for prop, value in properties:
                word = rf"(?<![\w.]){re.escape(prop)}(?!\w)"
                if word not in uses and any(re.search(use, value) for use in uses):
                    uses.append(word)
                    found = True
        if any(re.search(use, expression) for use in uses for expression in expressions):
            return name
    for name, value in args.items():
        if value.strip() and f"'{value}'" in message:
            return name
    return None


def _declared_default(data: bytes, name: str) -> str | None:
    """The default of ``<xacro:arg name=NAME default=...>`` in the file's text, if declared."""
    found = re.search(rb"<xacro:arg\s+name=[\"']" + re.escape(name.encode()) +
                      rb"[\"']\s+default=[\"']([^\"']*)[\"']", data)
    return found.group(1).decode("utf-8", "replace") if found else None


def blame_argument(error: URDFError, args: dict | None) -> XacroError | None:
    """The error of an expanded ``.xacro`` file as the fault of an argument, or ``None``.

    The argument is the one whose value the error quotes (``--xacro-arg m2:=abc`` making
    ``<mass value="abc">``).

    Args:
        error: what the URDF import refused in the expanded file.
        args: the ``xacro_args`` the file was expanded with.
    """
    if not args or not isinstance(error, URDFValueError):
        return None
    quoted = set(re.findall(r"[^\s\"'=<>(),;:]+", error.problem))
    for name, value in args.items():
        value = str(value).strip()
        if value and (value in quoted or _same_number(value, quoted)):
            where = f"{error.element} '{error.name}'" if error.name is not None else error.element
            return XacroError(error.path, "xacro arg", name,
                              f"its value '{value}' gives a URDF that is refused ({where}: "
                              f"{error.problem})", error.valid, argument=name)
    return None


def _same_number(value: str, quoted: set) -> bool:
    """Whether ``value`` is a number that ``quoted`` holds in another spelling (-1 as -1.0)."""
    try:
        number = float(value)
    except ValueError:
        return False
    for token in quoted:
        try:
            if float(token) == number:
                return True
        except ValueError:
            continue
    return False

"""JUnit XML for CI systems: one suite, one testcase per row, failures with their message."""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

__all__ = ["junit", "suite_name"]


def suite_name(kind: str, robot: str, base: str, tip: str, xacro_args: dict | None = None) -> str:
    """The JUnit suite name of one variant of a robot (chain and xacro arguments).

    ``armdyn.<kind>.<robot>[<base>-><tip>, name:=value ...]``: one name per variant, so two
    variants' suites do not collide.
    """
    variant = ", ".join([f"{base}->{tip}"] + [f"{k}:={v}" for k, v in
                                                 sorted((xacro_args or {}).items())])
    return f"armdyn.{kind}.{robot}[{variant}]"


def junit(suite: str, cases, system_out: str | None = None) -> str:
    """JUnit XML of one test suite.

    Args:
        suite: the suite's name (also each testcase's classname).
        cases: rows ``(name, failure, detail)``: ``failure`` is the one-line message of a
            failed case or ``None`` when it passed; ``detail`` (may be empty) is the failure's
            body, or the passed case's ``<system-out>``.
        system_out: text of the suite's ``<system-out>``, if any.

    Returns:
        The XML document as text.
    """
    cases = list(cases)
    failures = sum(1 for _, failure, _ in cases if failure is not None)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<testsuites tests="{len(cases)}" failures="{failures}">',
             (f'  <testsuite name={quoteattr(suite)} tests="{len(cases)}" '
              f'failures="{failures}" errors="0">')]
    for name, failure, detail in cases:
        lines.append(f'    <testcase classname={quoteattr(suite)} name={quoteattr(name)}>')
        if failure is not None:
            lines.append(f'      <failure message={quoteattr(failure)}>'
                         f'{escape(detail or failure)}</failure>')
        elif detail:
            lines.append(f'      <system-out>{escape(detail)}</system-out>')
        lines.append('    </testcase>')
    if system_out is not None:
        lines.append(f'    <system-out>{escape(system_out)}</system-out>')
    lines += ['  </testsuite>', '</testsuites>', '']
    return "\n".join(lines)

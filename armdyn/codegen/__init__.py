"""Symbolic programs → source text: one printer per target language.

Between :mod:`armdyn.symbolic` (the straight-line program of each quantity) and
:mod:`armdyn.compiled` (building, loading and running what is printed). Nothing here
compiles or imports a generated module.
"""

from armdyn.codegen.printer import Printer, number_text

__all__ = ["Printer", "number_text"]

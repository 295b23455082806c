"""URDF bytes → :class:`~armdyn.chain.Chain`: the only package that touches XML, yourdfpy, xacro.

Modules, in pipeline order: :mod:`~armdyn.urdf.read` (a file's bytes, ``.xacro`` expanded by
:mod:`~armdyn.urdf.xacro`), :mod:`~armdyn.urdf._xml` (pass 1: safe parse, strict numbers),
:mod:`~armdyn.urdf.checks` (pass 2: the raw XML), :mod:`~armdyn.urdf.build` (pass 3: tree,
base and tip, folding), and :mod:`~armdyn.urdf.example_robots` (example-robot-data's URDFs);
:mod:`~armdyn.urdf.parameters` names every number of a chain's dynamics,
:mod:`~armdyn.urdf.parameter_map` reads parameter files (the types they fill are in
:mod:`armdyn.description`), :mod:`~armdyn.urdf.joint_terms` reads ``<dynamics>``, and
:mod:`~armdyn.urdf.text` gives the URDF as text to Pinocchio and the other engines.
"""

from armdyn.urdf._xml import parse_xml
from armdyn.urdf.build import chain_and_document, chain_from_string
from armdyn.urdf.example_robots import robot_urdf
from armdyn.urdf.parameter_map import ParameterMap, read_parameter_file
from armdyn.urdf.parameters import ParameterSpace, parameter_space
from armdyn.urdf.read import read_urdf_bytes
from armdyn.urdf.xacro import blame_argument, expand_xacro

__all__ = ["ParameterMap", "ParameterSpace", "blame_argument",
           "chain_and_document", "chain_from_string", "expand_xacro", "parameter_space",
           "parse_xml", "read_parameter_file", "read_urdf_bytes", "robot_urdf"]

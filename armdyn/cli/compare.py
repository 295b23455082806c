"""``armdyn compare URDF|--robot NAME --model FILE.py:NAME``: your own model against Pinocchio.

``NAME`` is a module-level object of the user's file providing any of M, C, g, tau, ddq
(attributes or methods, dict keys, or a module's functions), or a factory returning one (a class
or function taking no arguments or the arm). Without ``:NAME`` the file's own module-level
functions are the model. A file that cannot be imported, a missing name or one that provides
none of them is one line naming the file (exit 2); a function failing at a state is in the
report (exit 1), as is a mismatch.
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
import traceback
from pathlib import Path
from types import ModuleType

from armdyn.checks.user_model import MODEL_QUANTITIES, compare
from armdyn.checks.validate import DEFAULT_SAMPLES, DEFAULT_SEED
from armdyn.cli import _options as options
from armdyn.cli.exit_codes import passed
from armdyn.errors import UsageError, one_line
from armdyn.loading import load_urdf

HELP = "compare your own model (a Python file) with Pinocchio"
PROVIDES = "any of " + ", ".join(MODEL_QUANTITIES)


def add_arguments(parser) -> None:
    """Options of ``armdyn compare URDF|--robot NAME --model FILE.py[:NAME]``."""
    options.add_input_options(parser)
    parser.add_argument("--model", metavar="FILE.py[:NAME]", required=True,
                        help=f"the module-level object (or factory, dict, module) of FILE.py "
                             f"providing {PROVIDES}, functions of one state in the arm's joint "
                             "order (default: the file's own functions)")
    options.add_chain_options(parser)
    options.add_state_options(parser, DEFAULT_SAMPLES, DEFAULT_SEED)
    options.add_report_options(parser, backend=False)


def run(args) -> int:
    """Print the table, write the reports; 0 when every quantity given passes, else 1."""
    options.check_numbers(args, "compare")
    path, tip = options.resolve_input(args, "compare")
    arguments = options.xacro_args(args)
    arm = load_urdf(path, base=args.base, tip=tip, xacro_args=arguments,
                    tips=options.chain_tips(args, "compare"), **options.model_keywords(args))
    functions = model_functions(args.model, arm)
    report = compare(arm, **functions, samples=args.samples, seed=args.seed, rtol=args.rtol,
                     atol=args.atol, model=args.model, xacro_args=arguments)
    print(options.shown(report.table()), file=options.table_stream(args))
    options.write_reports(report, args)
    return passed(report.passed)


def model_functions(spec: str, arm) -> dict:
    """``{quantity: function}`` of ``FILE.py[:NAME]``.

    Raises:
        UsageError: the file is missing or fails to import, NAME is not in it, a factory
            fails, or the object provides none of the quantities (or one that is not callable).
    """
    path, _, name = spec.rpartition(":")
    if not path or not name.isidentifier():  # no NAME (or a Windows drive's colon)
        path, name = spec, ""
    file = Path(path)
    module = _import(file)
    where = f"armdyn compare: --model {spec}"
    if name and not hasattr(module, name):
        defined = sorted(k for k, v in vars(module).items() if not k.startswith("_")
                         and not isinstance(v, (ModuleType, type(annotations))))
        raise UsageError(f"{where}: {file} has no '{name}' (it defines: "
                         f"{', '.join(defined) or 'nothing'})")
    target = getattr(module, name) if name else module
    found = _provided(target)
    if not found and callable(target) or inspect.isclass(target):
        found = _provided(_call_factory(target, arm, where, file))
    if not found:
        raise UsageError(f"{where}: provides none of {', '.join(MODEL_QUANTITIES)}; give an "
                         "object, dict, module or factory with functions of one state")
    for key, function in found.items():
        if not callable(function):
            raise UsageError(f"{where}: its {key} is a {type(function).__name__}, not a function")
    return found


def _provided(target) -> dict:
    if isinstance(target, dict):
        return {k: target[k] for k in MODEL_QUANTITIES if target.get(k) is not None}
    return {k: getattr(target, k) for k in MODEL_QUANTITIES
            if getattr(target, k, None) is not None}


def _call_factory(factory, arm, where: str, file: Path):
    """``factory(arm)`` when it takes an argument, else ``factory()``."""
    try:
        signature = inspect.signature(factory)
        takes_arm = any(p.default is p.empty and p.kind in (p.POSITIONAL_ONLY,
                                                           p.POSITIONAL_OR_KEYWORD)
                        for p in signature.parameters.values())
    except (TypeError, ValueError):  # no signature (a builtin): call it without arguments
        takes_arm = False
    try:
        return factory(arm) if takes_arm else factory()
    except Exception as exc:  # the user's code: one line naming the file
        raise UsageError(f"{where}: calling it raised {_described(exc, file)}") from exc


def _import(file: Path):
    """The user's file as a module (its folder importable while it runs)."""
    if file.is_dir():
        raise UsageError(f"armdyn compare: --model {file}: is a folder; give the Python file "
                         "that defines the model (FILE.py[:NAME])")
    if not file.is_file():
        raise UsageError(f"armdyn compare: --model {file}: no such file")
    name = f"armdyn_user_model_{abs(hash(str(file.resolve())))}"
    spec = importlib.util.spec_from_file_location(name, file)
    if spec is None or spec.loader is None:  # a suffix Python does not import (model.txt)
        raise UsageError(f"armdyn compare: --model {file}: not a Python file; give the .py "
                         "file that defines the model (FILE.py[:NAME])")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickling look the module up by name
    folder = str(file.resolve().parent)
    sys.path.insert(0, folder)
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:  # the user's code: one line naming the file
        sys.modules.pop(name, None)
        raise UsageError(f"armdyn compare: --model {file}: importing it raised "
                         f"{_described(exc, file)}") from exc
    finally:
        if folder in sys.path:
            sys.path.remove(folder)
    return module


def _described(exc: BaseException, file: Path) -> str:
    """``Type: message (line N)``, N the last line of ``file`` in the traceback."""
    line = getattr(exc, "lineno", None) if isinstance(exc, SyntaxError) else None
    for frame in traceback.extract_tb(exc.__traceback__):
        if Path(frame.filename).resolve() == file.resolve():
            line = frame.lineno
    message = exc.msg if isinstance(exc, SyntaxError) else str(exc)
    return one_line(f"{type(exc).__name__}: {message}" + (f" (line {line})" if line else ""))

"""The model for JAX, PyTorch and CasADi: ``dyn.to_jax()``, ``armdyn export --lang jax``.

The module's text is :func:`armdyn.codegen.python_module.module_source`'s (derived once per
model and framework in a process); :func:`namespace` runs it as a module object, and
:func:`export_python` writes it as a standalone file that imports only its framework.
"""

from __future__ import annotations

import importlib
import linecache
import sys
import threading
import types
from pathlib import Path
from typing import Any

from armdyn._files import check_output, write_output
from armdyn.compiled.request import BuildRequest
from armdyn.errors import InputError, MissingDependencyError

# The frameworks: the package imported, and the extra of armdyn that installs it.
FRAMEWORKS = {"jax": "jax", "torch": "torch", "casadi": "casadi"}

# (request key, frames) -> PythonModel (derived once, printed per target)
_models: dict[tuple[str, tuple], Any] = {}
_texts: dict[tuple[str, tuple, str], str] = {}  # (request key, frames, lang) -> module text
_lock = threading.Lock()


def framework(lang: str) -> types.ModuleType:
    """The framework's package, imported.

    Raises:
        InputError: ``lang`` is not one of :data:`FRAMEWORKS`.
        MissingDependencyError: it is not installed (naming the extra that installs it).
    """
    if lang not in FRAMEWORKS:
        raise InputError(f"lang={lang!r}: give one of {', '.join(FRAMEWORKS)}")
    try:  # optional: each framework is an extra of its own
        return importlib.import_module(FRAMEWORKS[lang])
    except ImportError as exc:
        raise MissingDependencyError(
            f"the {lang} export needs {FRAMEWORKS[lang]}: pip install 'armdyn[{lang}]' (or pip "
            f"install {FRAMEWORKS[lang]})") from exc


def frame_names(frames: Any) -> tuple:
    """``frames=`` as a tuple of link names (None: none).

    Raises:
        InputError: not a list of names.
    """
    if frames is None:
        return ()
    if isinstance(frames, str) or not all(isinstance(f, str) for f in frames):
        raise InputError(f"frames={frames!r}: give a list of link names, e.g. ['tool0']")
    return tuple(dict.fromkeys(frames))


def module_text(request: BuildRequest, lang: str, frames: tuple = ()) -> str:
    """The module of a model's build request for ``lang`` (derived once per process)."""
    # Deferred: SymEngine (about 65 ms), for generating only.
    from armdyn.codegen.python_module import PythonModel

    model_key = (request.key, frames)
    key = (request.key, frames, lang)
    with _lock:
        if key not in _texts:
            if model_key not in _models:
                _models[model_key] = PythonModel(request.chain, request.method, request.space,
                                                 request.parameters, request.joint_terms,
                                                 frames)
            _texts[key] = _models[model_key].source(lang)
        return _texts[key]


def namespace(request: BuildRequest, lang: str, frames: Any = None) -> types.ModuleType:
    """The model's functions for ``lang``, as a module object run from the generated text.

    ``frames``: link names whose frame functions it has too.

    Raises:
        MissingDependencyError: the framework is not installed.
        FrameNotFoundError: an unknown frame; InputError: ``frames`` not a list of names.
    """
    framework(lang)
    chosen = frame_names(frames)
    text = module_text(request, lang, chosen)
    suffix = "_frames_" + "_".join(chosen) if chosen else ""
    name = f"armdyn_{lang}_{request.chain.robot_name}_{request.key[:12]}{suffix}"
    filename = f"<armdyn {lang} export of {request.chain.robot_name}>"
    # Tracebacks and inspect.getsource show the generated lines.
    linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)
    module = types.ModuleType(name)
    module.__file__ = filename
    exec(compile(text, filename, "exec"), module.__dict__)  # noqa: S102 - armdyn's own text
    setattr(module, "InputError", InputError)  # a ValueError, as the standalone one
    # torch.compile imports the module of the functions it inlines by its name: the same
    # text under one name, so the latest module of a name stands for every earlier one.
    sys.modules[name] = module
    return module


def export_python(model: Any, path: str | Path, lang: str, parameters: Any = None,
                  joint_terms: Any = None, method: str = "fast", option: str = "path=",
                  frames: Any = None) -> Path:
    """Write the model as a standalone Python module for ``lang``; returns its path.

    Args:
        model: an :class:`~armdyn.arm.Arm`.
        path: the ``.py`` file to write.
        lang: ``"jax"``, ``"torch"`` or ``"casadi"``.
        parameters: as ``arm.dynamics(parameters=...)``: every function takes ``p`` last.
        joint_terms: as ``arm.dynamics(joint_terms=...)``.
        method: the derivation, ``"fast"`` or ``"christoffel"``.
        option: how messages name ``path`` (``"path="``, or the command line's flag).
        frames: link names whose frame functions the module has too (with ``p`` last for a
            parametric model).

    Raises:
        UsageError: the file cannot be written.
        InputError: an unknown ``lang``, parameter or joint term.
        FrameNotFoundError: an unknown frame.
    """
    # Deferred: SymEngine (about 65 ms), for generating only.
    from armdyn.codegen.python_module import module_source
    from armdyn.codegen.targets import target

    target(lang)
    path = Path(path)
    check_output(path, option)
    chosen = model.parameter_map(parameters) if parameters else None
    terms = model.joint_terms(joint_terms) or None
    text = module_source(model.chain, lang, method, model.parameter_space if chosen else None,
                         chosen, terms, frames=frame_names(frames))
    write_output(path, text, option)
    return path

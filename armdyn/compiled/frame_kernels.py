"""The compiled kernels of a chain's frames, built on first use and kept with the model.

:class:`FrameKernels` holds them: SymEngine's LLVM ``Lambdify`` (its ``"lambda"`` backend
without LLVM) of each quantity, or, for a model of the C backend, C kernels
(:mod:`armdyn.compiled.frame_c`) called through ``frame_call.c``. :func:`frame_kernels` makes
one per model; :func:`bind` sets the model's frame methods as C callables.
"""

from __future__ import annotations

import time

from armdyn.chain import Frame, link_frames, refuse_floating
from armdyn.compiled.c_extension import compiler_command
from armdyn.compiled.frame_c import build_kernels, caller
from armdyn.errors import FrameNotFoundError

__all__ = ["C_KINDS", "REFERENCES", "WRENCH_REFERENCES", "FrameKernels", "bind",
           "frame_kernels", "lambdify"]

REFERENCES = ("local", "world", "local_world_aligned")
WRENCH_REFERENCES = ("local", "local_world_aligned")


class FrameKernels:
    """The compiled kernels of one chain's frames, built on first use and kept.

    Attributes:
        chain: the chain; frames: ``{name: Frame}`` in URDF order.
        timings: ``{(frame, kind): seconds}`` spent deriving and compiling each kernel.
    """

    def __init__(self, chain, c: bool = False):
        self.chain = chain
        self.frames = {frame.name: frame for frame in link_frames(chain)}
        self.timings: dict[tuple, float] = {}
        self.c = c
        # The C kernels built so far: fast[kind][frame] (placement), else
        # fast[kind][reference][frame]; "wrench" is x − Jᵀ w (wrench references).
        self.fast: dict = {kind: {} if kind == "placement" else {r: {} for r in REFERENCES}
                           for kind in C_KINDS}
        self.fast["wrench"] = {r: {} for r in WRENCH_REFERENCES}
        self._expressions: dict[str, object] = {}
        self._kernels: dict[tuple, tuple] = {}
        self._com = None

    def frame(self, name) -> Frame:
        """The frame of a link name.

        Raises:
            FrameNotFoundError: no link of that name (the message lists the closest).
        """
        frame = self.frames.get(name) if isinstance(name, str) else None
        if frame is None:
            raise FrameNotFoundError(name, list(self.frames))
        return frame

    def _frame_expressions(self, frame: Frame):
        if frame.name not in self._expressions:
            # SymEngine (65 ms to import) is needed only to build kernels
            from armdyn.symbolic.frames import frame_expressions

            self._expressions[frame.name] = frame_expressions(self.chain, frame)
        return self._expressions[frame.name]

    def kernel(self, frame: Frame, kind: str, reference: str | None = None):
        """The compiled function of one quantity, (N, inputs) → (N, width), and its width.

        Args:
            frame: a moving frame (``frame.body`` ≥ 0).
            kind: ``"placement"``, ``"jacobian"``, ``"velocity"``, ``"acceleration"``,
                ``"classical"`` or ``"jacobian_dot"``.
            reference: one of :data:`REFERENCES` (not for ``"placement"``).
        """
        key = (frame.name, kind, reference)
        if key not in self._kernels:
            start = time.perf_counter()
            exprs = self._frame_expressions(frame)
            values = getattr(exprs, kind)
            values = values if reference is None else values[reference]
            flat = [v for row in values for v in row] if kind in (
                "placement", "jacobian", "jacobian_dot") else values
            inputs = list(exprs.q)
            if kind != "placement" and kind != "jacobian":
                inputs += list(exprs.dq)
            if kind in ("acceleration", "classical"):
                inputs += list(exprs.ddq)
            self._kernels[key] = (lambdify(exprs.program, inputs, flat), len(flat))
            self.timings[key] = time.perf_counter() - start
        return self._kernels[key]

    def c_kernel(self, frame: Frame, kind: str, reference: str | None = None):
        """The C kernel (:mod:`armdyn.compiled.frame_c`) of one quantity, built on first use.

        ``kind`` as for :meth:`kernel`, or ``"wrench"``: x − J(reference)ᵀ w of (q, x, w).
        """
        table = self.fast[kind] if kind == "placement" else self.fast[kind][reference]
        kernel = table.get(frame.name)
        if kernel is None:
            self.prepare([(frame.name, kind, reference)])
            kernel = table[frame.name]
        return kernel

    def prepare(self, wanted) -> None:
        """Build (or load from the cache) the C kernels of ``(frame, kind, reference)`` at once.

        One compiler run per kernel, all in parallel: what a test or a program that needs
        many frames calls first. Frames fixed to the world have no kernels (nothing moves).
        """
        if not self.c:
            return
        n = self.chain.dof
        missing, seen = [], set()
        for name, kind, reference in wanted:
            frame = self.frame(name)
            table = self.fast[kind] if kind == "placement" else self.fast[kind][reference]
            if frame.body >= 0 and frame.name not in table and (name, kind, reference) not in seen:
                seen.add((name, kind, reference))
                missing.append((frame, kind, reference, table))
        if not missing:
            return
        start = time.perf_counter()
        units = [(frame, kind, reference,
                  lambda frame=frame, kind=kind, reference=reference:
                  self._flat(frame, kind, reference)) for frame, kind, reference, _ in missing]
        built = build_kernels(self.chain, units, compiler_command() or [])
        Kernel = caller().Kernel
        for (frame, kind, reference, table), (library, address) in zip(missing, built):
            inputs, rows, cols, extra = _signature(kind, n)
            table[frame.name] = Kernel(address, n, inputs, rows, cols, library, extra)
        seconds = (time.perf_counter() - start) / len(missing)
        for frame, kind, reference, _ in missing:
            self.timings[(frame.name, kind, reference)] = seconds

    def prepare_frames(self, names) -> None:
        """Build one C kernel per frame that computes every quantity of it at once.

        Every quantity of the frame then comes from it (its part of the whole: each call
        computes them all), from one elimination of common subexpressions and one compiler
        run per frame, several times cheaper to build than the 16 kernels one by one: for
        code that needs every quantity of many frames (tests, validation). Quantities already
        built are kept. Nothing for a model without C kernels (:attr:`c` False).
        """
        if not self.c:
            return
        n = self.chain.dof
        frames = [self.frame(name) for name in dict.fromkeys(names)]
        frames = [frame for frame in frames if frame.body >= 0]
        if not frames:
            return
        start = time.perf_counter()
        units = [(frame, "every", None, lambda frame=frame: self._every(frame))
                 for frame in frames]
        built = build_kernels(self.chain, units, compiler_command() or [])
        Kernel = caller().Kernel
        parts = _every_layout(n)
        total = sum(width for *_, width in parts)
        for frame, (library, address) in zip(frames, built):
            offset = 0
            for kind, reference, width in parts:
                inputs, rows, cols, _ = _signature(kind, n)
                table = self.fast[kind] if kind == "placement" else self.fast[kind][reference]
                if frame.name not in table:
                    table[frame.name] = Kernel(address, n, inputs, rows, cols, library, 0,
                                               offset, total)
                offset += width
        seconds = (time.perf_counter() - start) / len(frames)
        for frame in frames:
            self.timings[(frame.name, "every", None)] = seconds

    def _every(self, frame: Frame):
        """(program, inputs, every quantity flat in :func:`_every_layout`'s order, ())."""
        flat = []
        for kind, reference, _ in _every_layout(self.chain.dof):
            # one program for all: the drift from J̇ here, not from its own recursion
            program, inputs, values, _ = self._flat(frame, kind, reference, recursion=False)
            flat += values
        return program, inputs, flat, ()

    def _flat(self, frame: Frame, kind: str, reference: str | None, recursion: bool = True):
        """(program, (q, dq, ddq), flat expressions, parameters) of one quantity.

        ``recursion``: the drift (classical, world axes) by its recursion, a program of its
        own; False: from the frame's J̇, in the frame's program.
        """
        if recursion and kind == "classical" and reference == "local_world_aligned":
            # the drift of task-space control: by the O(n) recursion, not from J̇ (far fewer
            # operations to compile and to run), and without deriving the frame's J̇
            # (SymEngine, 65 ms to import, needed only to build)
            from armdyn.symbolic.frame_drift import frame_drift

            drift = frame_drift(self.chain, frame)
            return drift.program, (drift.q, drift.dq, drift.ddq), list(drift.classical), ()
        exprs = self._frame_expressions(frame)
        inputs = (exprs.q, exprs.dq, exprs.ddq)
        if kind == "wrench":
            import symengine as se  # 65 ms to import, needed only to build

            w = [se.Symbol(f"wrench_{r + 1}") for r in range(6)]
            J = exprs.jacobian[reference]
            flat = [exprs.dq[j] - sum((J[r][j] * w[r] for r in range(6)), se.Integer(0))
                    for j in range(self.chain.dof)]
            return exprs.program, inputs, flat, tuple(w)
        values = getattr(exprs, kind)
        values = values if reference is None else values[reference]
        flat = [v for row in values for v in row] if kind in (
            "placement", "jacobian", "jacobian_dot") else list(values)
        return exprs.program, inputs, flat, ()

    def com_kernels(self):
        """(com, its Jacobian, the moving mass): (function, width) of q each, and kg."""
        if self._com is None:
            # SymEngine (65 ms to import) is needed only to build kernels
            from armdyn.symbolic.frames import centre_of_mass

            start = time.perf_counter()
            model = centre_of_mass(self.chain)
            flat = [v for row in model.jacobian for v in row]
            self._com = ((lambdify(model.program, model.q, model.com), 3),
                         (lambdify(model.program, model.q, flat), len(flat)), model.mass)
            self.timings[("<com>", "com")] = time.perf_counter() - start
        return self._com


def lambdify(program, inputs, exprs):
    """SymEngine's LLVM Lambdify of the closed forms (its Python backend without LLVM)."""
    import symengine as se  # 65 ms to import, needed only to build

    closed = [program.expand(e) for e in exprs]
    if not getattr(se, "have_llvm", False):
        return se.Lambdify(inputs, closed, backend="lambda", cse=True)
    # opt_level 2: a quarter of the compile time of 3 for Panda's jacobian_dot, within 10 % of
    # its speed
    return se.Lambdify(inputs, closed, backend="llvm", cse=True, opt_level=2)


C_KINDS = ("placement", "jacobian", "velocity", "acceleration", "classical", "jacobian_dot")


def _signature(kind: str, n: int) -> tuple[int, int, int, int]:
    """(state inputs, rows, columns (0: a vector), wrench width) of a C kernel's call."""
    return {"placement": (1, 4, 4, 0), "jacobian": (1, 6, n, 0), "velocity": (2, 6, 0, 0),
            "acceleration": (3, 6, 0, 0), "classical": (3, 6, 0, 0),
            "jacobian_dot": (2, 6, n, 0), "wrench": (2, n, 0, 6)}[kind]


def _every_layout(n: int) -> list[tuple[str, str | None, int]]:
    """(kind, reference, width) of a frame's kernel of every quantity, in its order."""
    parts: list[tuple[str, str | None, int]] = [("placement", None, 16)]
    for kind in C_KINDS[1:]:
        width = 6 * n if kind in ("jacobian", "jacobian_dot") else 6
        parts += [(kind, reference, width) for reference in REFERENCES]
    return parts


def frame_kernels(dyn) -> FrameKernels:
    """The :class:`FrameKernels` of a model, made on first use and kept with it.

    A model of the C backend gets C kernels (:mod:`armdyn.compiled.frame_c`), the others
    SymEngine's LLVM (or its Python backend). ``dyn._frame_fast`` is the table of the C
    kernels built, which the methods call first.
    """
    refuse_floating(dyn.chain, "frames")
    kernels = dyn.__dict__.get("_frame_kernels")
    if kernels is None:
        c = getattr(dyn, "backend", None) == "c"
        kernels = dyn.__dict__["_frame_kernels"] = FrameKernels(dyn.chain, c)
        dyn.__dict__["_frame_fast"] = kernels.fast
        if c and getattr(type(dyn), "binds_frames", False):
            bind(dyn, kernels.fast)
    return kernels


def bind(dyn, fast: dict) -> None:
    """The model's frame methods as C callables (``frame_call.c``'s ``Dispatch``).

    Each looks the frame's kernel up in ``fast`` and calls it, and hands every call it does
    not take (a kernel not built yet, other arrays, a bad argument) to the class's method,
    so that results and errors are the method's; it saves the Python layers of a call
    (about 0.2 µs, as much as the kernel). Set on the instance, as the model's C callables
    are (the model pickles without them).
    """
    dispatch = caller().Dispatch
    methods = type(dyn)
    default = "local_world_aligned"
    for name, tables, spatial, states, referenced in (
            ("placement", fast["placement"], None, 1, False),
            ("jacobian", fast["jacobian"], None, 1, True),
            ("velocity", fast["velocity"], None, 2, True),
            ("jacobian_dot", fast["jacobian_dot"], None, 2, True),
            ("acceleration", fast["classical"], fast["acceleration"], 3, True)):
        method = getattr(methods, name).__get__(dyn)
        dyn.__dict__[name] = dispatch(tables, spatial, method, states, referenced, default)



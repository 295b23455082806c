"""Frames in the C99 export: ``<name>_frames.h`` and ``<name>_frames.c`` beside the model's.

Per frame (a URDF link, its name as a C identifier):

* ``void <name>_<frame>_placement(const double q[n], double out[16])``: [[R, p], [0, 1]],
  row-major, in the root frame;
* ``void <name>_<frame>_jacobian(const double q[n], double out[6 n])``: rows [linear;
  angular], row-major, in world axes at the frame (Pinocchio's ``LOCAL_WORLD_ALIGNED``);
* ``void <name>_<frame>_acceleration(const double q[n], const double dq[n],
  const double ddq[n], double out[6])``: the classical acceleration in world axes, J ddq +
  J̇ dq (ddq = 0: the drift of task-space control).

The kernels are the compiled models' own (:mod:`armdyn.compiled.frame_c`), C99, depending on
``<math.h>`` only.
"""

from __future__ import annotations

from pathlib import Path

from armdyn.chain import Chain, link_frames
from armdyn.codegen.c_export import identifier
from armdyn.errors import FrameNotFoundError, UsageError


def frame_sources(chain: Chain, frames: list[str], name: str) -> tuple[str, str]:
    """(header, source) of the frames' functions (see the module docstring)."""
    # SymEngine (65 ms to import): exporting only
    from armdyn.codegen.c_source import c_kernel_variants
    from armdyn.compiled.frame_c import _derivation
    from armdyn.symbolic.frame_drift import frame_drift
    from armdyn.symbolic.frames import frame_expressions

    known = {frame.name: frame for frame in link_frames(chain)}
    n = chain.dof
    declarations, bodies = [], ["#include <math.h>", f'#include "{name}_frames.h"', ""]
    taken: set[str] = set()
    for link in frames:
        frame = known.get(link)
        if frame is None:
            raise FrameNotFoundError(link, list(known))
        prefix = f"{name}_{identifier(link)}"
        if prefix in taken:
            raise UsageError(f"frames: '{link}' gives the C name {prefix} of another frame; "
                             "export them apart")
        taken.add(prefix)
        signatures = {
            "placement": f"void {prefix}_placement(const double q[{n}], double out[16])",
            "jacobian": f"void {prefix}_jacobian(const double q[{n}], double out[{6 * n}])",
            "acceleration": (f"void {prefix}_acceleration(const double q[{n}], "
                             f"const double dq[{n}], const double ddq[{n}], double out[6])"),
        }
        declarations += [f"/* {link} */"] + [f"{text};" for text in signatures.values()]
        if frame.body < 0:  # fixed to the world: constant placement, no motion
            bodies += _fixed(frame, signatures, n)
            continue
        exprs = frame_expressions(chain, frame)
        drift = frame_drift(chain, frame)
        parts = {"placement": (exprs.program, (exprs.q, exprs.dq, exprs.ddq),
                               [v for row in exprs.placement for v in row]),
                 "jacobian": (exprs.program, (exprs.q, exprs.dq, exprs.ddq),
                              [v for row in exprs.jacobian["local_world_aligned"] for v in row]),
                 "acceleration": (drift.program, (drift.q, drift.dq, drift.ddq),
                                  list(drift.classical))}
        for kind, (program, inputs, flat) in parts.items():
            kernel = f"{prefix}_{kind}_kernel"
            derivation = _derivation(chain, program, *inputs)
            bodies.append(c_kernel_variants(derivation, kernel,  # type: ignore[arg-type]
                                            prefix="", storage="static ", exprs=flat)[1])
            call = "q, dq, ddq" if kind == "acceleration" else "q, q, q"
            bodies += [f"{signatures[kind]} {{", f"    {kernel}({call}, out);", "}", ""]
    guard = f"{name.upper()}_FRAMES_H"
    header = "\n".join([f"/* Frames of {chain.robot_name} ({n} joints: "
                        f"{', '.join(chain.joint_names)}), written by armdyn. */",
                        f"#ifndef {guard}", f"#define {guard}", "#ifdef __cplusplus",
                        'extern "C" {', "#endif", "", *declarations, "", "#ifdef __cplusplus",
                        "}", "#endif", f"#endif /* {guard} */", ""])
    return header, "\n".join(bodies)


def _fixed(frame, signatures: dict, n: int) -> list[str]:
    rows = [[*frame.rotation[i], frame.translation[i]] for i in range(3)] + [[0, 0, 0, 1]]
    values = ", ".join(repr(float(v)) for row in rows for v in row)
    return [f"{signatures['placement']} {{", f"    static const double T[16] = {{{values}}};",
            "    (void)q;", "    for (int i = 0; i < 16; ++i) out[i] = T[i];", "}",
            f"{signatures['jacobian']} {{", "    (void)q;",
            f"    for (int i = 0; i < {6 * n}; ++i) out[i] = 0.0;", "}",
            f"{signatures['acceleration']} {{", "    (void)q; (void)dq; (void)ddq;",
            "    for (int i = 0; i < 6; ++i) out[i] = 0.0;", "}", ""]


def export_frames_c(chain: Chain, folder: str | Path, frames: list[str], name: str
                    ) -> tuple[Path, Path]:
    """Write ``<name>_frames.h`` and ``<name>_frames.c`` into ``folder``; returns their paths.

    Raises:
        FrameNotFoundError: an unknown frame; UsageError: the files cannot be written.
    """
    name = identifier(name)
    header, source = frame_sources(chain, frames, name)
    folder = Path(folder)
    paths = folder / f"{name}_frames.h", folder / f"{name}_frames.c"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        paths[0].write_text(header)
        paths[1].write_text(source)
    except OSError as exc:
        raise UsageError(f"{folder}: cannot write the frames' C files ({exc.strerror})") from None
    return paths


__all__ = ["export_frames_c", "frame_sources"]

"""The JAX, PyTorch and CasADi exports: speed beside issue 28's targets, in one process.

Usage: python benchmarks/exports.py [N]   (default N = 10000 states)

Writes benchmarks/results/exports.json and exports.md. Per state of a batch of N: JAX
``jit(vmap(f))`` of M and τ (compiled first, outputs ready: ``block_until_ready``) and PyTorch's
τ (eager, on CUDA when available, printed), against armdyn's own C batch (``dyn.M(Q)``) of the
same states; adam's JAX where ``import adam`` works (it is not a dependency; otherwise said).
JAX's compile time (lower + compile of ``jit(vmap(f))``) for the 7-DoF Panda. The same
JAX and PyTorch functions with ``values="compiled"`` (the C batch called from the
framework). CasADi: one call of the exported M and τ Functions from Python with NumPy
arrays, against armdyn's C call and Pinocchio's, four ways (the plain call, FastCall,
compiled, both). Medians of alternating repeats (armdyn.bench.timing), and for the batches
the process's CPU time. No assertions.
"""

from __future__ import annotations

import datetime
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import armdyn
from armdyn._provenance import cpu_model, git_revision, versions
from armdyn.bench.timing import compare_batched, compare_per_call
from armdyn.checks.reference import PinocchioReference
from armdyn.urdf.example_robots import robot_urdf

RESULTS = Path(__file__).resolve().parent / "results"
ROBOTS = {"ur5": None, "panda": "panda_hand"}
# Issue 28's targets, and adam's figures there (UR5, this machine, measured by the issue's author).
TARGETS = {"jax_vs_c": 2.0, "jax_vs_adam": 0.05, "jax_compile_s": 10.0, "casadi_vs_adam": 0.1,
           "torch_vs_c": 2.0}
ADAM_ISSUE = {"jax_M_us": 9.4, "jax_tau_us": 12.2, "casadi_M_us": 71.0}


def _states(arm, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    lower = np.array([j.lower if j.lower is not None else -np.pi for j in arm.chain.joints])
    upper = np.array([j.upper if j.upper is not None else np.pi for j in arm.chain.joints])
    q = rng.uniform(lower, upper, (count, arm.dof))
    return q, rng.uniform(-2, 2, (count, arm.dof)), rng.uniform(-2, 2, (count, arm.dof))


def jax_figures(arm, dyn, count: int) -> dict:
    """µs per state of jit(vmap(M)), jit(vmap(tau)) against the C batch; compile seconds.

    The module's M and τ (the recursion over the bodies of a serial chain,
    armdyn.codegen.python_recursion), the same printed as one op per scalar (``printed_*``:
    the programs, as the other functions are), and the values from the compiled model
    (``compiled_*``: ``to_jax(values="compiled")``, the C batch from a JAX callback).
    """
    import jax

    jax.config.update("jax_enable_x64", True)
    ns = dyn.to_jax()
    printed = _printed_module(dyn)
    hosted = dyn.to_jax(values="compiled")
    Q, DQ, DDQ = (jax.numpy.asarray(x) for x in _states(arm, count))
    q, dq, ddq = (np.asarray(x) for x in (Q, DQ, DDQ))
    out = {}
    for name, arguments, theirs in (("M", (Q,), lambda: dyn.M(q)),
                                    ("tau", (Q, DQ, DDQ), lambda: dyn.tau(q, dq, ddq))):
        out[name] = {}
        for prefix, module in (("", ns), ("printed_", printed), ("compiled_", hosted)):
            start = time.perf_counter()
            compiled = jax.jit(jax.vmap(getattr(module, name))).lower(*arguments).compile()
            compile_seconds = time.perf_counter() - start

            def ours(compiled=compiled, arguments=arguments):
                compiled(*arguments).block_until_ready()

            timing = compare_batched({"jax": (ours, ours), "c": (theirs, theirs)}, count,
                                     repeats=7)
            error = float(np.max(np.abs(np.asarray(compiled(*arguments)) - theirs())))
            figures = {"jax_us": timing["jax"].median, "jax_cpu_us": _cpu_us(ours, count),
                       "compile_s": compile_seconds, "max_abs_difference": error}
            if not prefix:
                figures.update(c_us=timing["c"].median, c_cpu_us=_cpu_us(theirs, count))
            out[name].update({prefix + key: value for key, value in figures.items()})
    return out


def _printed_module(dyn):
    """The JAX module with M and τ printed as programs (no recursion), run as a module."""
    import types

    from armdyn.codegen.python_module import PythonModel

    request = dyn._request
    text = PythonModel(request.chain, request.method).source("jax", recursion=False)
    module = types.ModuleType("printed")
    exec(compile(text, "<printed>", "exec"), module.__dict__)  # noqa: S102 - armdyn's text
    return module


def _cpu_us(function, count: int, repeats: int = 5) -> float:
    """CPU time of the process (every thread) per state of one batch call, µs.

    The least of ``repeats``: what the work costs, apart from other processes' load.
    """
    function()
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        function()
        best = min(best, time.process_time() - start)
    return best / count * 1e6


def adam_figures(arm, count: int) -> dict | None:
    """The JAX M and τ of adam per state under jit(vmap); None when adam is not importable."""
    try:
        from adam.jax import KinDynComputations  # optional: not a dependency of armdyn
    except ImportError:
        return None
    import jax
    import jax.numpy as jnp

    kin = KinDynComputations(str(arm.chain.source), list(arm.joint_names))
    Q, DQ, DDQ = (jnp.asarray(x) for x in _states(arm, count))
    eye = jnp.eye(4)

    def mass(q):
        return kin.mass_matrix(eye, q)[6:, 6:]

    def torque(q, dq, ddq):  # τ as the issue measured it: bias_force + M ddq
        return kin.bias_force(eye, q, jnp.zeros(6), dq)[6:] + mass(q) @ ddq

    out = {}
    try:
        for name, function, arguments in (("M", mass, (Q,)), ("tau", torque, (Q, DQ, DDQ))):
            compiled = jax.jit(jax.vmap(function))

            def run(compiled=compiled, arguments=arguments):
                compiled(*arguments).block_until_ready()

            out[name] = compare_batched({"adam": (run, run)}, count, repeats=3)["adam"].median
    except Exception as exc:  # adam's own failures (issue 28 names two): reported, not raised
        return {"error": f"{type(exc).__name__}: {exc}"[:200]}
    return out


def casadi_figures(arm, dyn) -> dict:
    """µs per call of the exported CasADi M and τ from Python, armdyn's C, Pinocchio.

    Four ways of calling each Function: the plain call with NumPy arrays (``usual``), its
    buffer (``FastCall``: the SX virtual machine without conversions, ``buffer``), and both
    of the jit-compiled Function (``compiled(f)``: ``jit_usual``, ``jit_buffer``); a
    buffered call copies the state into the input arrays first. The seconds ``compiled``
    takes (CasADi's C generation and gcc) and the virtual machine's instruction count.
    """
    import casadi as ca

    ns = dyn.to_casadi()
    q, dq, ddq = (x[:64] for x in _states(arm, 64, seed=1))
    reference = PinocchioReference(arm)
    model, data = reference.model, reference.data
    qp = [reference.to_q(x) for x in q]
    vp = [reference.to_v(x) for x in dq]
    ap = [reference.to_v(x) for x in ddq]
    x = ca.SX.sym("x", arm.dof)
    trivial = ca.Function("trivial", [x], [2 * x])  # CasADi's own cost of a call from Python
    out = {"trivial_us": compare_per_call({"trivial": (trivial, [(s,) for s in q])},
                                          calls=3000)["trivial"].median}
    for name, casadi_f, ours, pinocchio_f, args, pin_args in (
            ("M", ns.M, dyn.M, pin.crba, [(x,) for x in q],
             [(model, data, x) for x in qp]),
            ("tau", ns.tau, dyn.tau, pin.rnea, list(zip(q, dq, ddq)),
             [(model, data, *s) for s in zip(qp, vp, ap)])):
        start = time.perf_counter()
        jit = ns.compiled(casadi_f)
        compile_seconds = time.perf_counter() - start
        candidates = {"casadi": (casadi_f, args), "jit_usual": (jit, args),
                      "c": (ours, args), "pinocchio": (pinocchio_f, pin_args)}
        for label, function in (("buffer", casadi_f), ("jit_buffer", jit)):
            fast = ns.FastCall(function, [np.zeros(arm.dof) for _ in args[0]],
                               [np.zeros(function.nnz_out(0))])
            candidates[label] = (_buffered(fast), args)
        timing = compare_per_call(candidates, calls=3000)
        out[name] = {label: t.median for label, t in timing.items()}
        out[name]["compile_s"] = compile_seconds
        out[name]["instructions"] = casadi_f.n_instructions()
        fast = ns.FastCall(jit, [np.array(a) for a in args[0]], [np.zeros(jit.nnz_out(0))])
        fast()
        expected = np.asarray(ours(*args[0]), dtype=float)
        out[name]["max_abs_difference"] = float(np.max(np.abs(
            fast.outputs[0].reshape(expected.shape[::-1]).T - expected)))
    return out


def _buffered(fast):
    """A call of a FastCall that first copies its arguments into the input arrays."""
    inputs = fast.inputs

    def call(*arrays):
        for target, array in zip(inputs, arrays):
            target[:] = array
        fast.run()

    return call


def torch_figures(arm, dyn, count: int) -> dict:
    """µs per state of the exported τ on a batch (eager), against the C batch; the device.

    Also τ and M of ``to_torch(values="compiled")`` (``compiled_*``: the C batch from a
    ``torch.library.custom_op``; on CUDA the program).
    """
    import torch

    device = "cuda" if torch.cuda.is_available() else "cpu"
    ns = dyn.to_torch()
    q, dq, ddq = _states(arm, count)
    Q, DQ, DDQ = (torch.as_tensor(x, device=device) for x in (q, dq, ddq))

    def ours():
        ns.tau(Q, DQ, DDQ)
        if device == "cuda":
            torch.cuda.synchronize()

    def theirs():
        dyn.tau(q, dq, ddq)

    hosted = dyn.to_torch(values="compiled")

    def compiled():
        hosted.tau(Q, DQ, DDQ)
        if device == "cuda":
            torch.cuda.synchronize()

    def compiled_mass():
        hosted.M(Q)
        if device == "cuda":
            torch.cuda.synchronize()

    def mass():
        dyn.M(q)

    timing = compare_batched({"torch": (ours, ours), "c": (theirs, theirs),
                              "compiled": (compiled, compiled)}, count, repeats=5)
    threads = torch.get_num_threads()
    figures = {"torch_us": timing["torch"].median, "c_us": timing["c"].median,
               "torch_cpu_us": _cpu_us(ours, count), "c_cpu_us": _cpu_us(theirs, count),
               "compiled_torch_us": timing["compiled"].median,
               "compiled_torch_cpu_us": _cpu_us(compiled, count)}
    # one intra-op thread: ops on 10^4 values gain nothing from a second, which only spins
    torch.set_num_threads(1)
    try:
        figures["torch_cpu_us_one_thread"] = _cpu_us(ours, count)
    finally:
        torch.set_num_threads(threads)
    timing = compare_batched({"compiled": (compiled_mass, compiled_mass), "c": (mass, mass)},
                             count, repeats=5)
    masses = {"compiled_torch_us": timing["compiled"].median, "c_us": timing["c"].median,
              "compiled_torch_cpu_us": _cpu_us(compiled_mass, count),
              "c_cpu_us": _cpu_us(mass, count)}
    return {"device": device, "threads": threads, "tau": figures, "M": masses}


def main(count: int = 10000) -> None:
    """Measure, print, and write the results."""
    results: dict = {"schema": 1, "created": datetime.datetime.now(datetime.timezone.utc)
                     .isoformat(timespec="seconds"), "states": count, "targets": TARGETS,
                     "adam_issue": ADAM_ISSUE, "cpu": cpu_model(), "git": git_revision(),
                     "versions": versions(("jax", "jaxlib", "torch", "casadi")), "robots": {}}
    for robot, tip in ROBOTS.items():
        arm = armdyn.load_urdf(robot_urdf(robot), tip=tip)
        dyn = arm.dynamics()
        start = time.perf_counter()
        dyn.to_jax()
        generated = time.perf_counter() - start
        entry = {"dof": arm.dof, "generate_s": generated,
                 "jax": jax_figures(arm, dyn, count), "adam_jax": adam_figures(arm, count),
                 "casadi": casadi_figures(arm, dyn), "torch": torch_figures(arm, dyn, count)}
        results["robots"][robot] = entry
        print(robot, json.dumps(entry, indent=1))
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "exports.json").write_text(json.dumps(results, indent=1) + "\n")
    (RESULTS / "exports.md").write_text(markdown(results))
    print(markdown(results))


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.2f}×" if b else "–"


def markdown(results: dict) -> str:
    """The tables of exports.md, each figure beside its target."""
    count = results["states"]
    lines = [f"JAX `jit(vmap(f))` and PyTorch (eager) over N = {count:,} states, CasADi one "
             "call from Python; armdyn's C beside them in the same process.", "",
             "| arm | quantity | JAX µs/state | C batch µs/state | JAX / C (target ≤ 2×) | "
             "CPU time: JAX / C µs/state | JAX / adam (target ≤ 0.05×) | jit compile (target "
             "≤ 10 s) |", "|---|---|---|---|---|---|---|---|"]
    for robot, entry in results["robots"].items():
        adam = entry["adam_jax"]
        for name in ("M", "tau"):
            figure = entry["jax"][name]
            if adam and name in adam:
                versus = _ratio(figure["jax_us"], adam[name])
            elif robot == "ur5":
                versus = (f"{figure['jax_us'] / ADAM_ISSUE[f'jax_{name}_us']:.3f}× of the "
                          "adam 0.5's figure (measured apart, adam not importable here)")
            else:
                versus = "adam not measured"
            lines.append(f"| {robot} ({entry['dof']}) | {name} | {figure['jax_us']:.3f} | "
                         f"{figure['c_us']:.3f} | {_ratio(figure['jax_us'], figure['c_us'])} | "
                         f"{figure['jax_cpu_us']:.3f} / {figure['c_cpu_us']:.3f} = "
                         f"{_ratio(figure['jax_cpu_us'], figure['c_cpu_us'])} | "
                         f"{versus} | {figure['compile_s']:.2f} s |")
    lines += ["", "JAX's M and τ are the recursion over the bodies (CRBA and RNEA, one "
              "`jax.lax.scan` step per body); the same printed as one op per scalar, as before "
              "(and as the module's other functions are), `jit(vmap(f))` in the same process:",
              "", "| arm | quantity | printed µs/state | CPU time: printed / recursion µs/state | "
              "jit compile: printed / recursion |", "|---|---|---|---|---|"]
    for robot, entry in results["robots"].items():
        for name in ("M", "tau"):
            figure = entry["jax"][name]
            if "printed_jax_us" not in figure:
                continue
            lines.append(f"| {robot} ({entry['dof']}) | {name} | {figure['printed_jax_us']:.3f} | "
                         f"{figure['printed_jax_cpu_us']:.3f} / {figure['jax_cpu_us']:.3f} = "
                         f"{_ratio(figure['printed_jax_cpu_us'], figure['jax_cpu_us'])} | "
                         f"{figure['printed_compile_s']:.2f} s / {figure['compile_s']:.2f} s |")
    lines += ["", "CasADi, one call from Python, µs (`f(q)`: the plain call with NumPy arrays; "
              "`FastCall`: through the Function's buffer, the state copied into its input "
              "arrays; `compiled(f)`: CasADi's jit with gcc -O1):", "",
              "| arm | quantity | SX instructions | `f(q)` | `FastCall(f)` | `compiled(f)(q)` | "
              "`FastCall(compiled(f))` | C | Pinocchio | fast path / adam's CasADi (target "
              "≤ 0.1×) | compiled in |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for robot, entry in results["robots"].items():
        for name in ("M", "tau", "trivial_us"):
            if name == "trivial_us":
                lines.append(f"| {robot} | a Function of 2 x (CasADi's own cost of a call) | | "
                             f"{entry['casadi'][name]:.2f} | | | | | | | |")
                continue
            figure = entry["casadi"][name]
            versus = (f"{figure['jit_buffer'] / ADAM_ISSUE['casadi_M_us']:.4f}× of adam 0.5's "
                      f"{ADAM_ISSUE['casadi_M_us']} µs" if robot == "ur5" and name == "M"
                      else "–")
            lines.append(f"| {robot} | {name} | {figure['instructions']} | "
                         f"{figure['casadi']:.2f} | {figure['buffer']:.2f} | "
                         f"{figure['jit_usual']:.2f} | {figure['jit_buffer']:.2f} | "
                         f"{figure['c']:.2f} | {figure['pinocchio']:.2f} | {versus} | "
                         f"{figure['compile_s']:.1f} s |")
    lines += ["", "| arm | device (threads) | PyTorch τ µs/state | C batch µs/state | "
              "PyTorch / C (target ≤ 2×) | CPU time: PyTorch / C µs/state | CPU time with one "
              "thread: PyTorch / C |", "|---|---|---|---|---|---|---|"]
    for robot, entry in results["robots"].items():
        figure = entry["torch"]["tau"]
        single = figure.get("torch_cpu_us_one_thread")
        one = (f"{single:.3f} / {figure['c_cpu_us']:.3f} = "
               f"{_ratio(single, figure['c_cpu_us'])}" if single else "–")
        lines.append(f"| {robot} | {entry['torch']['device']} ({entry['torch']['threads']}) | "
                     f"{figure['torch_us']:.3f} | {figure['c_us']:.3f} | "
                     f"{_ratio(figure['torch_us'], figure['c_us'])} | "
                     f"{figure['torch_cpu_us']:.3f} / {figure['c_cpu_us']:.3f} = "
                     f"{_ratio(figure['torch_cpu_us'], figure['c_cpu_us'])} | {one} |")
    lines += ["", "The values from armdyn's compiled model (`to_jax(values=\"compiled\")`: the C "
              "batch called once per batch from `jax.experimental.buffer_callback`, writing into "
              "XLA's output buffer; `to_torch(values="
              "\"compiled\")`: from a `torch.library.custom_op`; the derivatives still by the "
              "program), the same states, the C batch beside them in the same process:", "",
              "| arm | framework | quantity | µs/state | C batch µs/state | CPU time: framework / "
              "C µs/state (target ≤ 2×) | / adam (target ≤ 0.05×) | jit compile |",
              "|---|---|---|---|---|---|---|---|"]
    for robot, entry in results["robots"].items():
        for framework, name in (("JAX `jit(vmap)`", "M"), ("JAX `jit(vmap)`", "tau"),
                                ("PyTorch", "M"), ("PyTorch", "tau")):
            jax_row = framework.startswith("JAX")
            figure = entry["jax"][name] if jax_row else entry["torch"].get(name, {})
            key = "compiled_jax" if jax_row else "compiled_torch"
            if f"{key}_us" not in figure:
                continue
            adam = entry["adam_jax"]
            if not jax_row:
                versus = "–"
            elif adam and name in adam:
                versus = _ratio(figure[f"{key}_us"], adam[name])
            elif robot == "ur5":
                versus = (f"{figure[f'{key}_us'] / ADAM_ISSUE[f'jax_{name}_us']:.3f}× of adam "
                          "0.5's figure")
            else:
                versus = "adam not measured"
            compile_s = f"{figure['compiled_compile_s']:.2f} s" if jax_row else "–"
            lines.append(f"| {robot} ({entry['dof']}) | {framework} | {name} | "
                         f"{figure[f'{key}_us']:.3f} | {figure['c_us']:.3f} | "
                         f"{figure[f'{key}_cpu_us']:.3f} / {figure['c_cpu_us']:.3f} = "
                         f"{_ratio(figure[f'{key}_cpu_us'], figure['c_cpu_us'])} | {versus} | "
                         f"{compile_s} |")
    adam_said = [f"{robot}: {entry['adam_jax']['error']}" for robot, entry in
                 results["robots"].items() if entry["adam_jax"] and "error" in entry["adam_jax"]]
    measured = any(entry["adam_jax"] for entry in results["robots"].values())
    lines += ["", ("adam: " + "; ".join(adam_said)) if adam_said else (
        "adam measured in the same process." if measured else
        "adam was not measured: `import adam` fails here (it is not a dependency of armdyn); "
        "adam 0.5's figures for UR5 on this machine, measured apart: "
        f"JAX M {ADAM_ISSUE['jax_M_us']} µs, τ "
        f"{ADAM_ISSUE['jax_tau_us']} µs per state, CasADi M {ADAM_ISSUE['casadi_M_us']} µs a "
        "call.")]
    generate = ", ".join(f"{robot} {entry['generate_s']:.1f} s" for robot, entry in
                         results["robots"].items())
    version = results["versions"]
    lines += ["", "µs/state columns are wall-clock medians; the CPU-time columns are the "
              "process's CPU time (every thread) per state, the least of 5 batch calls: on a "
              "machine others load they tell the work apart from the waiting.", "",
              f"Not in the figures: generating the module (derivation, derivatives, "
              f"printing) once per arm and process: {generate}.", "",
              f"CPU: {results['cpu']}; " + ", ".join(f"{k} {v}" for k, v in version.items())
              + f"; git {results['git']}; {results['created']}", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))

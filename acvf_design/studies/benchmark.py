"""``acvf bench``: how fast the toolkit's heavy paths run here, against its own single-core scalar-C baseline.

Stages (one progress line each on stderr):

1. ``derive`` -- :func:`acvf_design.laws.derive.derive` of each paper path, first call in this process.
2. ``sim`` -- the Table I closed loop (path ``10*sin(0.05*x)``, proposed law, 10 m/s in 5 m/s wind
   toward 30°) from 10,000 initial conditions for 1,000 RK4 steps of 1 ms, on the compiled batched
   kernel (vectorised, every core); ``sim_steps_per_s`` = cases × steps / wall seconds.
3. ``baseline`` -- the same closed loop written by hand as the tightest single-core scalar C loop
   (:mod:`acvf_design.studies.handwritten`, ``-O3 -march=native``, nothing generated): the honest
   baseline; beside it ``generated_scalar``, the generated step in a plain single-core scalar C loop
   (``-O3``, no vector pragmas, no ``-march``). Both ratios are reported, with the ceiling they are
   measured against: cores × SIMD lanes (doubles per vector register of the kernel's build).
4. ``numba`` -- the same loop as numba code emitted by the Python backend (the alternative the
   C kernel was measured against), and ``numpy`` -- :func:`~acvf_design.sim.simulate.simulate_batch`'s
   NumPy path on a slice of the cases, with the largest difference from the compiled kernel.
5. ``vdot`` -- the composite V̇ of eq. (23) at 4,000,000 states drawn in the verification box
   ``x ∈ [-150, 150] m, e ∈ [-40, 40] m, χ ∈ [-π, π]`` inside the kernel, reduced to its maximum
   (constant memory); and the same program on caller-supplied arrays (the interface ``verify`` uses).
6. ``ocp`` -- :func:`acvf_design.analysis.ocp.ocp_benchmark` (build + solve of the Table I problem).
7. ``memory`` -- peak resident memory (``resource.getrusage``; ``VmHWM`` beside it) of a fresh
   process running a 10⁶-sample V̇ verification on the kernels (``verify`` without IPOPT refinement
   and interval certificate, whose cost does not grow with the samples). It runs first: Linux
   carries a parent's resident size at spawn time into the child's ``ru_maxrss``.
8. ``simulate`` -- one warm :func:`acvf_design.sim.simulate.simulate` of Table I (15 s, proposed law, every
   1 ms step recorded), as a user calls it (:func:`simulate_table1`), against :data:`TARGET_SIMULATE_S`,
   with the engine that flew it and its control effort. It runs after ``derive``, with or without a compiler.

Compile times are measured and reported apart from the runs (builds are cached by source hash).
A stage that fails (the OCP, the memory child) does not stop the others: its figures are ``None``, its
``error`` says why, and the result's ``errors`` maps each failed stage to that message, so a caller
(and the tests) can tell a failure from a figure that does not apply (``reason``: no compiler, no numba).
"""

from __future__ import annotations

import math
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from acvf_design.fileio import jsonable
from acvf_design.studies.bench_memory import memory_run

#: The paper's paths, in the order of its figures.
PAPER_PATHS = ("0.008*x**2", "0.0005*x**3 - 0.05*x**2 + 0.5*x", "10*sin(0.05*x)")
#: The Table I path.
TABLE1_PATH = "10*sin(0.05*x)"
#: The verification box (x, e, chi) of :class:`acvf_design.analysis.verify.Box`'s defaults.
VDOT_BOX = ((-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi))

#: Targets of issue 7 (benchmark figures, not timed tests).
TARGET_SIM_RATIO = 2.0
TARGET_VDOT_RATIO = 2.0
TARGET_MEMORY_MB = 1024.0
#: Target of issue 22: a warm single run of Table I (:func:`simulate_table1`) within this many seconds.
TARGET_SIMULATE_S = 0.3


@dataclass(frozen=True)
class BenchSizes:
    """Problem sizes of one bench run (the defaults: the full run; :meth:`quick`: the smoke run).

    Attributes
    ----------
    cases, steps
        Initial conditions and 1 ms RK4 steps of the batched-kernel run (``sim``).
    baseline_cases
        Cases of the single-core scalar C loops (``baseline``, ``generated_scalar``).
    numpy_cases, numpy_steps
        Cases and steps of the NumPy path (``numpy``).
    numba_cases
        Cases of the numba loop (``numba``).
    vdot_samples
        States drawn in the verification box and reduced inside the kernel (``vdot``).
    eval_samples
        States evaluated on caller-supplied arrays (``vdot``'s ``arrays_samples_per_s``).
    memory_samples
        Samples of the V̇ verification whose peak memory is measured (``memory``).
    ocp_repeats
        Build-and-solve repetitions of the OCP (``ocp``; the median is reported).

    Examples
    --------
    >>> BenchSizes().cases, BenchSizes.quick().cases
    (10000, 512)
    """

    cases: int = 10_000
    steps: int = 1_000
    baseline_cases: int = 10_000
    numpy_cases: int = 2_000
    numpy_steps: int = 200
    numba_cases: int = 10_000
    vdot_samples: int = 4_000_000
    eval_samples: int = 1_000_000
    memory_samples: int = 1_000_000
    ocp_repeats: int = 3

    @classmethod
    def quick(cls) -> BenchSizes:
        """Small sizes for a smoke run (the tests).

        Returns
        -------
        BenchSizes
            The sizes of ``acvf bench --quick``.
        """
        return cls(
            cases=512,
            steps=100,
            baseline_cases=256,
            numpy_cases=64,
            numpy_steps=50,
            numba_cases=256,
            vdot_samples=200_000,
            eval_samples=50_000,
            memory_samples=20_000,
            ocp_repeats=1,
        )


def table1_starts(n: int, seed: int = 0) -> np.ndarray:
    """``n`` initial conditions around the Table I start: x ∈ [-150, -50] m, y ∈ [-40, 40] m, χ ∈ [-π, π).

    Parameters
    ----------
    n
        Number of initial conditions.
    seed
        Seed of the NumPy generator (the same seed gives the same starts).

    Returns
    -------
    numpy.ndarray
        Shape ``(n, 3)``: x (m), y (m), course χ (rad) per row; the first row is the Table I start
        ``(-100, -20, π/2)``, the others uniform in the box.

    Examples
    --------
    >>> starts = table1_starts(4)
    >>> starts.shape, starts[0].tolist() == [-100.0, -20.0, math.pi / 2]
    ((4, 3), True)
    """
    rng = np.random.default_rng(seed)
    starts = np.column_stack([rng.uniform(-150.0, -50.0, n), rng.uniform(-40.0, 40.0, n), rng.uniform(-math.pi, math.pi, n)])
    starts[0] = (-100.0, -20.0, math.pi / 2)
    return starts


def model_wind() -> tuple[float, float]:
    """(w_x, w_y) of the Table I wind: 5 m/s toward 30°."""
    from acvf_design.sim.model import Model

    return Model.from_degrees(10.0, 5.0, 30.0).wind


def simd_lanes(flags: tuple[str, ...]) -> int:
    """Doubles per vector register of a kernel built with ``flags`` on this CPU (8: AVX-512, 4: AVX, 2: SSE2)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            cpu = set(next((line for line in handle if line.startswith("flags")), "").split())
    except OSError:
        cpu = set()
    if "-march=native" not in flags:
        return 2
    if "avx512f" in cpu and "-mprefer-vector-width=512" in flags:
        return 8
    return 4 if "avx" in cpu else 2


def _rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - t0


def _kernel_values(derivation: Any, kernel: Any) -> dict[str, Any]:
    from acvf_design.sim.closed_loop import AIRSPEED, WIND_X, WIND_Y
    from acvf_design.sim.model import Model

    model = Model.from_degrees(10.0, 5.0, 30.0)
    wx, wy = model.wind
    values: dict[str, Any] = dict(derivation.program.defaults())
    values.update({WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: model.airspeed})
    return {name: values[name] for name in kernel.param_names}


def simulate_table1(repeats: int = 3) -> dict[str, Any]:
    """Time :func:`acvf_design.sim.simulate.simulate` of the Table I scenario as a user calls it (path text, defaults).

    Parameters
    ----------
    repeats
        Warm calls timed after the first one; the fastest is ``wall_s``.

    Returns
    -------
    dict
        ``first_s`` (the first call: derivation, kernel build or load), ``wall_s`` (the fastest warm call),
        ``engine``, ``samples`` and ``control_effort`` of the run, and ``target_s``/``met``.

    Examples
    --------
    >>> row = simulate_table1(repeats=1)
    >>> row["samples"], row["target_s"]
    (15001, 0.3)
    """
    from acvf_design.sim.scenarios import load_scenario
    from acvf_design.sim.simulate import simulate

    scen = load_scenario("table1")

    def run() -> Any:
        return simulate(scen.path, "proposed", scen.start, scen.model, duration=scen.duration, dt=scen.dt)

    result, first = _timed(run)
    wall = min(_timed(run)[1] for _ in range(max(1, repeats)))
    return {
        "scenario": scen.name,
        "law": "proposed",
        "duration_s": scen.duration,
        "dt": scen.dt,
        "samples": int(result.history["t"].size),
        "engine": result.engine,
        "control_effort": result.metrics.control_effort,
        "first_s": first,
        "wall_s": wall,
        "target_s": TARGET_SIMULATE_S,
        "met": wall < TARGET_SIMULATE_S,
    }


def _ocp(repeats: int) -> dict[str, Any]:
    """The OCP stage; a failure (import or solve) is returned as ``error``, so the rest of the bench still runs."""
    try:
        from acvf_design.analysis.ocp import ocp_benchmark

        out = ocp_benchmark(repeats=repeats)
    except Exception as exc:
        return {"build_plus_solve_s": None, "error": f"ocp_benchmark failed: {type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
    return {
        "build_s": out["build_time_s"]["median"],
        "solve_s": out["solve_time_s"]["median"],
        "build_plus_solve_s": out["build_plus_solve_s"]["median"],
        "repeats": out["repeats"],
        "intervals": out["intervals"],
        "solver_status": out["solver_status"],
        "effort_best_found": out["effort_best_found"],
    }


#: Builds of the batched kernel compared by ``--variants`` (one thread each): name, BatchKernel keywords.
VARIANTS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("scalar -O3 (the baseline)", {"variant": "scalar"}),
    ("simd, no -march (SSE2)", {"variant": "simd", "native": False}),
    ("simd -march=native, 256-bit", {"variant": "simd", "extra_flags": ("-mprefer-vector-width=256",)}),
    ("simd -march=native, 512-bit (default)", {"variant": "simd"}),
    ("simd -march=native, libm instead of libmvec (a_max builds)", {"variant": "simd", "vector_math": False}),
)


def _ocp_multistart() -> dict[str, Any]:
    """OCP multi-start wall time over one solve's, from :mod:`acvf_design.analysis.ocp.benchmark` where it offers such a function."""
    try:
        from acvf_design.analysis.ocp import benchmark as ocp_bench
    except Exception as exc:
        return {"value": None, "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
    names = sorted(n for n in dir(ocp_bench) if "multistart" in n.lower() and not n.startswith("_") and callable(getattr(ocp_bench, n)))
    if not names:
        return {"value": None, "reason": "acvf_design.analysis.ocp.benchmark has no multi-start benchmark yet"}
    try:
        return {"function": names[0], "result": jsonable(getattr(ocp_bench, names[0])())}
    except Exception as exc:
        return {"function": names[0], "value": None, "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}


def compare_variants(derivation: Any, cases: int, steps: int, progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Single-thread steps/s of each build in :data:`VARIANTS` on the same cases, and its largest difference from the first."""
    from acvf_design.sim.batch import BatchKernel

    say = progress or (lambda line: None)
    starts = table1_starts(cases)
    rows: list[dict[str, Any]] = []
    reference = None
    for name, kw in VARIANTS:
        kernel, build = _timed(lambda kw=kw: BatchKernel(derivation, **kw))
        values = _kernel_values(derivation, kernel)
        kernel.run(starts[:64], values, 2, 1e-3, threads=1)
        state, wall = _timed(lambda kernel=kernel, values=values: kernel.run(starts, values, steps, 1e-3, threads=1))
        if reference is None:
            reference = state["J"]
        rate = cases * steps / wall
        diff = float(np.max(np.abs(state["J"] - reference) / np.maximum(1.0, np.abs(reference))))
        rows.append({"build": name, "flags": list(kernel.flags), "steps_per_s": rate, "build_s": build, "max_rel_effort_difference": diff})
        say(f"variant {name}: {rate:.4g} steps/s (1 thread)")
    base = rows[0]["steps_per_s"]
    for row in rows:
        row["vs_baseline"] = row["steps_per_s"] / base
    return rows


def run_bench(
    quick: bool = False, progress: Callable[[str], None] | None = None, threads: int | None = None, variants: bool = False
) -> dict[str, Any]:
    """Measure every stage; returns the ``acvf bench --json`` object (no NaN: missing figures are ``None``).

    Parameters
    ----------
    quick
        Small sizes (:meth:`BenchSizes.quick`), for a smoke run.
    progress
        Called with one line per stage.
    threads
        Threads of the compiled kernels (default: every CPU this process may use).
    variants
        Also compare builds of the kernel (:func:`compare_variants`: ``-march``, vector width, libmvec).

    Returns
    -------
    dict
        One entry per stage (``memory``, ``derive_s``, ``simulate``, ``sim``, ``baseline``,
        ``generated_scalar``, ``numba``, ``numpy``, ``vdot``, ``ocp``, ...), the headline rates
        ``sim_steps_per_s`` and ``vdot_samples_per_s``, ``ratios``, ``ceiling`` and ``targets``, and
        ``errors`` (failed stage: message). Without a C compiler the kernel stages are left out,
        their rates are ``None`` and ``reason`` says why.

    Examples
    --------
    A run (even with ``quick=True``) is too long for an example; these are the sizes ``quick`` runs at:

    >>> sizes = BenchSizes.quick()
    >>> sizes.cases, sizes.steps, sizes.vdot_samples
    (512, 100, 200000)
    """
    from acvf_design.codegen.compiler import BASELINE_FLAGS, compiler_available, default_threads, kernel_flags, toolchain

    say = progress or (lambda line: None)
    sizes = BenchSizes.quick() if quick else BenchSizes()
    threads = threads or default_threads()
    load_start = os.getloadavg()
    out: dict[str, Any] = {"quick": quick, "sizes": sizes.__dict__, "threads": threads, "errors": {}}

    # ---- memory (first: a child's getrusage peak includes this process's size when it is spawned) ----
    compiled = compiler_available()
    out["memory"] = memory_run(sizes.memory_samples) if compiled else {"peak_mb": None, "reason": "no C compiler"}
    out["peak_memory_mb"] = out["memory"].get("peak_mb")
    if "error" in out["memory"]:
        out["errors"]["memory"] = out["memory"]["error"]
        say(f"memory: {out['memory']['error']}")
    else:
        say(f"memory: peak {out['peak_memory_mb']} MB (getrusage) for a {sizes.memory_samples}-sample V-dot verification")

    # ---- derive ------------------------------------------------------------------------------
    from acvf_design.laws.derive import derive

    derive_s: dict[str, float] = {}
    derivations = {}
    for path in PAPER_PATHS:
        derivations[path], derive_s[path] = _timed(lambda path=path: derive(path, "proposed"))
        say(f"derive {path!r}: {derive_s[path]:.3f} s")
    out["derive_s"] = derive_s
    derivation = derivations[TABLE1_PATH]

    # ---- simulate: one warm single run of Table I, as a user calls it ---------------------------------
    try:
        out["simulate"] = simulate_table1()
        say(f"simulate Table I: {out['simulate']['wall_s']:.3f} s warm ({out['simulate']['engine']}; first {out['simulate']['first_s']:.2f} s)")
    except Exception as exc:
        out["simulate"] = {"wall_s": None, "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
        out["errors"]["simulate"] = out["simulate"]["error"]

    if not compiled:
        out.update(sim_steps_per_s=None, vdot_samples_per_s=None, reason="no C compiler: the compiled kernels are unavailable")
        say("no C compiler: kernels skipped")
        return jsonable(out)
    tc = toolchain()
    out["machine"] = {
        "cpu": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "compiler": tc.version,
        "vector_math": list(tc.vector_math),
        "kernel_flags": list(kernel_flags()),
        "baseline_flags": list(BASELINE_FLAGS),
    }

    # ---- sim: the compiled batched kernel ------------------------------------------------------
    from acvf_design.sim.batch import BatchKernel

    kernel, build = _timed(lambda: BatchKernel(derivation, variant="simd"))
    values = _kernel_values(derivation, kernel)
    starts = table1_starts(sizes.cases)
    kernel.run(starts[: min(64, sizes.cases)], values, 2, 1e-3, threads=threads)  # warm the thread pool and pages
    state, wall = _timed(lambda: kernel.run(starts, values, sizes.steps, 1e-3, threads=threads))
    sim_rate = sizes.cases * sizes.steps / wall
    single, wall1 = _timed(lambda: kernel.run(starts, values, sizes.steps, 1e-3, threads=1))
    out["sim_steps_per_s"] = sim_rate
    out["sim"] = {
        "cases": sizes.cases,
        "steps": sizes.steps,
        "dt": 1e-3,
        "wall_s": wall,
        "build_s": build,
        "steps_per_s_one_thread": sizes.cases * sizes.steps / wall1,
        "max_rel_effort_difference_one_vs_all_threads": float(
            np.max(np.abs(single["J"] - state["J"]) / np.maximum(1.0, np.abs(state["J"])))
        ),
    }
    say(f"sim: {sizes.cases} cases x {sizes.steps} steps in {wall:.3f} s = {sim_rate:.4g} steps/s ({threads} threads; build {build:.2f} s)")

    # ---- baselines: the hand-written scalar loop, and the generated step in a scalar loop ----------
    from acvf_design.studies.handwritten import HANDWRITTEN_FLAGS, handwritten_library, handwritten_run

    b_starts = starts[: sizes.baseline_cases]
    _, build_h = _timed(handwritten_library)
    wind = model_wind()
    hand, wall_h = _timed(lambda: handwritten_run(b_starts, sizes.steps, 1e-3, wind=wind))
    base_rate = sizes.baseline_cases * sizes.steps / wall_h
    out["baseline"] = {
        "kind": "hand-written scalar C loop of the same closed loop (one case after another, one core, IEEE arithmetic)",
        "sim_steps_per_s": base_rate,
        "rhs_evals_per_s": 4.0 * base_rate,
        "cases": sizes.baseline_cases,
        "steps": sizes.steps,
        "wall_s": wall_h,
        "build_s": build_h,
        "threads": 1,
        "flags": list(HANDWRITTEN_FLAGS),
        "max_rel_effort_difference_vs_kernel": _rel_diff(hand["J"], state["J"][: sizes.baseline_cases]),
    }
    say(f"baseline: hand-written scalar C -O3 -march=native, 1 core: {base_rate:.4g} steps/s = {4 * base_rate:.4g} rhs/s")
    base, build_b = _timed(lambda: BatchKernel(derivation, variant="scalar"))
    b_state, wall_b = _timed(lambda: base.run(b_starts, values, sizes.steps, 1e-3, threads=1))
    gen_rate = sizes.baseline_cases * sizes.steps / wall_b
    out["generated_scalar"] = {
        "kind": "the generated step (with its metric tracking) in a scalar C loop, one core",
        "sim_steps_per_s": gen_rate,
        "cases": sizes.baseline_cases,
        "wall_s": wall_b,
        "build_s": build_b,
        "flags": list(BASELINE_FLAGS),
        "max_rel_effort_difference_vs_kernel": _rel_diff(b_state["J"], state["J"][: sizes.baseline_cases]),
        "vs_handwritten": gen_rate / base_rate,
    }
    say(f"generated scalar C -O3, 1 core: {gen_rate:.4g} steps/s ({gen_rate / base_rate:.2f}x the hand-written loop)")

    # ---- numba and numpy --------------------------------------------------------------------
    from acvf_design.sim.numba_engine import NumbaBatchKernel, numba_available

    if numba_available():
        nb, build_n = _timed(lambda: NumbaBatchKernel(derivation))
        n_starts = starts[: sizes.numba_cases]
        nb.run(n_starts[:8], values, 2, 1e-3)  # numba compiles (or loads its cache) on the first call
        n_state, wall_n = _timed(lambda: nb.run(n_starts, values, sizes.steps, 1e-3))
        numba_rate = sizes.numba_cases * sizes.steps / wall_n
        out["numba"] = {
            "sim_steps_per_s": numba_rate,
            "cases": sizes.numba_cases,
            "wall_s": wall_n,
            "build_s": build_n,
            "c_kernel_over_numba": sim_rate / numba_rate,
            "max_rel_effort_difference_vs_kernel": float(
                np.max(np.abs(n_state["J"] - state["J"][: sizes.numba_cases]) / np.maximum(1.0, np.abs(n_state["J"])))
            ),
        }
        say(f"numba: {numba_rate:.4g} steps/s (the C kernel is {sim_rate / numba_rate:.2f}x faster)")
    else:
        out["numba"] = {"sim_steps_per_s": None, "reason": "numba is not installed"}

    from acvf_design.sim.model import Model
    from acvf_design.sim.simulate import simulate_batch

    np_starts = starts[: sizes.numpy_cases]
    duration = sizes.numpy_steps * 1e-3
    model = Model.from_degrees(10.0, 5.0, 30.0)
    ref, wall_np = _timed(lambda: simulate_batch(derivation, "proposed", np_starts, model, duration=duration, backend="numpy"))
    np_rate = sizes.numpy_cases * sizes.numpy_steps / wall_np
    short = kernel.run(np_starts, values, sizes.numpy_steps, 1e-3, threads=threads)
    final = np.stack([short["x"], short["y"], short["chi"]], axis=1)
    efforts = np.array([m.control_effort for m in ref.metrics])
    out["numpy"] = {
        "sim_steps_per_s": np_rate,
        "cases": sizes.numpy_cases,
        "steps": sizes.numpy_steps,
        "wall_s": wall_np,
        "kernel_over_numpy": sim_rate / np_rate,
        "max_abs_state_difference_vs_kernel": float(np.max(np.abs(final - ref.final_state))),
        "max_rel_effort_difference_vs_kernel": float(np.max(np.abs(short["J"] - efforts) / np.maximum(1.0, np.abs(efforts)))),
    }
    say(f"numpy: {np_rate:.4g} steps/s; kernel agrees to {out['numpy']['max_rel_effort_difference_vs_kernel']:.2g} (relative effort)")

    # ---- vdot ---------------------------------------------------------------------------------
    from acvf_design.analysis.sampling import sample_vdot, sampler_kernel

    sk, build_v = _timed(lambda: sampler_kernel(derivation))
    sample_vdot(derivation, 1024, VDOT_BOX, threads=threads)
    res = sample_vdot(derivation, sizes.vdot_samples, VDOT_BOX, threads=threads)
    from acvf_design.codegen.c_kernel import program_kernel

    ev = program_kernel(derivation.analysis)
    rng = np.random.default_rng(1)
    chunk = 1 << 16
    params = derivation.analysis.defaults()
    from acvf_design.sim.model import ground_speed

    wx, wy = model.wind
    t0 = time.perf_counter()
    best = -math.inf
    for start in range(0, sizes.eval_samples, chunk):
        m = min(chunk, sizes.eval_samples - start)
        x, y, chi = rng.uniform(-150, 150, m), rng.uniform(-40, 40, m), rng.uniform(-math.pi, math.pi, m)
        v = ev(x, y, chi, ground_speed(chi, model.airspeed, wx, wy), threads=threads, **params)["vdot"]
        best = max(best, float(np.max(v)))
    wall_e = time.perf_counter() - t0
    out["vdot_samples_per_s"] = res.samples_per_s
    out["vdot"] = {
        **res.to_dict(),
        "box": {"x": VDOT_BOX[0], "e": VDOT_BOX[1], "chi": VDOT_BOX[2]},
        "build_s": build_v,
        "arrays_samples_per_s": sizes.eval_samples / wall_e,
        "arrays_samples": sizes.eval_samples,
        "arrays_chunk": chunk,
    }
    say(
        f"vdot: {res.samples} states in {res.seconds:.3f} s = {res.samples_per_s:.4g} /s (max {res.max:.4g}); arrays {sizes.eval_samples / wall_e:.4g} /s"
    )
    del sk

    if variants:
        out["variants"] = compare_variants(derivation, min(sizes.cases, 2000), sizes.steps, say)

    # ---- ocp ----------------------------------------------------------------------------------
    out["ocp"] = _ocp(sizes.ocp_repeats)
    ocp_total = out["ocp"].get("build_plus_solve_s")
    if "error" in out["ocp"]:
        out["errors"]["ocp"] = out["ocp"]["error"]
    out["ocp_multistart"] = _ocp_multistart() if not quick else {"value": None, "reason": "not run with --quick"}
    if "error" in out["ocp_multistart"]:
        out["errors"]["ocp_multistart"] = out["ocp_multistart"]["error"]
    say("ocp: " + (f"build + solve {ocp_total:.3f} s" if ocp_total is not None else str(out["ocp"].get("error"))))

    # ---- ratios and targets --------------------------------------------------------------------
    sim_ratio = sim_rate / base_rate
    vdot_ratio = res.samples_per_s / (4.0 * base_rate)
    lanes = simd_lanes(kernel_flags())
    out["ceiling"] = {
        "cores": threads,
        "simd_lanes": lanes,
        "value": threads * lanes,
        "meaning": "kernel steps/s over the single-core scalar loop's cannot exceed cores x lanes (doubles per vector) "
        "unless the kernel also does less work per step",
    }
    out["ratios"] = {
        "sim_vs_baseline": sim_ratio,
        "sim_vs_generated_scalar": sim_rate / gen_rate,
        "sim_vs_baseline_of_ceiling": sim_ratio / (threads * lanes),
        "vdot_vs_baseline_rhs": vdot_ratio,
    }
    peak = out["peak_memory_mb"]
    out["targets"] = {
        "sim_vs_baseline": {"target": TARGET_SIM_RATIO, "value": sim_ratio, "met": sim_ratio >= TARGET_SIM_RATIO},
        "vdot_vs_baseline_rhs": {"target": TARGET_VDOT_RATIO, "value": vdot_ratio, "met": vdot_ratio >= TARGET_VDOT_RATIO},
        "peak_memory_mb": {"target": TARGET_MEMORY_MB, "value": peak, "met": None if peak is None else peak <= TARGET_MEMORY_MB},
        "simulate_table1_s": {"target": TARGET_SIMULATE_S, "value": out["simulate"].get("wall_s"), "met": out["simulate"].get("met")},
    }
    out["load_average"] = {"start": list(load_start), "end": list(os.getloadavg())}
    return jsonable(out)


def _simulate_line(row: dict[str, Any]) -> str:
    if row.get("wall_s") is None:
        return f"  simulate Table I:     failed: {row.get('error')}"
    return (
        f"  simulate Table I:     {row['wall_s']:.3f} s warm (target < {row['target_s']:g} s: {'met' if row['met'] else 'NOT met'}; "
        f"{row['samples']} samples, engine {row['engine']}, effort {row['control_effort']!r})"
    )


def summary(result: dict[str, Any]) -> str:
    """The bench result for people: one line per figure.

    Parameters
    ----------
    result
        The object :func:`run_bench` returned.

    Returns
    -------
    str
        The text ``acvf bench`` prints without ``--json``: rates, ratios, memory, OCP, derive times and
        one ``FAILED`` line per failed stage.

    Examples
    --------
    >>> print(summary({"quick": True, "threads": 2, "sim_steps_per_s": None, "reason": "no C compiler"}))
    acvf bench (quick): 2 threads
      kernels: no C compiler
    """
    lines = [f"acvf bench{' (quick)' if result.get('quick') else ''}: {result.get('threads')} threads"]
    if result.get("sim_steps_per_s") is None:
        lines.append(f"  kernels: {result.get('reason')}")
        return "\n".join(lines)
    b, r = result["baseline"], result["ratios"]
    lines += [
        f"  batched simulation:   {result['sim_steps_per_s']:.4g} steps/s   ({r['sim_vs_baseline']:.2f}x the hand-written scalar C, "
        f"{r['sim_vs_generated_scalar']:.2f}x the generated scalar C; ceiling {result['ceiling']['value']} = "
        f"{result['ceiling']['cores']} cores x {result['ceiling']['simd_lanes']} lanes)",
        f"  scalar-C baseline:    {b['sim_steps_per_s']:.4g} steps/s = {b['rhs_evals_per_s']:.4g} rhs/s (hand-written, 1 core, "
        f"{' '.join(b['flags'])}); generated scalar C {result['generated_scalar']['sim_steps_per_s']:.4g} steps/s",
        f"  numba (same loop):    {result['numba'].get('sim_steps_per_s') or 0:.4g} steps/s",
        f"  NumPy path:           {result['numpy']['sim_steps_per_s']:.4g} steps/s",
        f"  V-dot sampling:       {result['vdot_samples_per_s']:.4g} states/s  ({r['vdot_vs_baseline_rhs']:.2f}x the baseline rhs rate)",
        _simulate_line(result.get("simulate") or {}),
        f"  peak memory ({result['memory'].get('samples')}-sample V-dot verification): {result.get('peak_memory_mb')} MB",
    ]
    ocp = result.get("ocp", {})
    if ocp.get("build_plus_solve_s") is not None:
        lines.append(f"  OCP build + solve:    {ocp['build_plus_solve_s']:.3f} s")
    else:
        lines.append(f"  OCP failed: {ocp.get('error')}")
    lines.append("  derive: " + ", ".join(f"{p!r} {s:.3f} s" for p, s in result["derive_s"].items()))
    for stage, message in result.get("errors", {}).items():
        lines.append(f"  FAILED {stage}: {message}")
    for row in result.get("variants", []):
        lines.append(f"  build {row['build']}: {row['steps_per_s']:.4g} steps/s, {row['vs_baseline']:.2f}x the baseline (1 thread)")
    return "\n".join(lines)


__all__ = [
    "PAPER_PATHS",
    "TARGET_MEMORY_MB",
    "TARGET_SIMULATE_S",
    "TARGET_SIM_RATIO",
    "TARGET_VDOT_RATIO",
    "BenchSizes",
    "run_bench",
    "simulate_table1",
    "summary",
    "table1_starts",
]

"""The batched closed-loop kernel: RK4 over many cases with the metrics accumulated online, compiled from C.

:class:`BatchKernel` compiles (once, cached) the closed-loop program of a derivation and runs it over
an array of cases, split across threads (ctypes releases the GIL). :func:`compiled_batch` is what
:func:`acvf_design.sim.simulate.simulate_batch` calls: same inputs, same
:class:`~acvf_design.sim.results.BatchResult`, the same numbers as the NumPy path to rounding (1e-12).
The kernel prints its own RK4 stages (the template's), tested equal to
:func:`~acvf_design.sim.integrators.rk4_step` through the scalar simulator.

A stateful law (a parametric curve's closest-point parameter ``w``) keeps ``w`` per case: seeded as the
simulator seeds it (:func:`~acvf_design.geometry.parametric.closest_parameter` at the start) and carried
after each sample's first stage, as :meth:`~acvf_design.sim.loop.ClosedLoop.step` does.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from acvf_design.codegen.c_kernel import BLOCK, STATE_ARRAY, batch_arrays, batch_source, check_backend
from acvf_design.codegen.compiler import (
    BASELINE_FLAGS,
    CompilerUnavailable,
    build_library,
    default_threads,
    kernel_flags,
    toolchain,
    warn_fallback,
)
from acvf_design.errors import ParameterError
from acvf_design.laws.derive import Derivation
from acvf_design.sim.closed_loop import (
    A_MAX,
    AIRSPEED,
    BANK_LIMIT,
    WIND_X,
    WIND_Y,
    ClosedLoopProgram,
    RollForm,
    Unsupported,
    check_supported,
    closed_loop_program,
)
from acvf_design.sim.loop import ClosedLoop
from acvf_design.sim.metrics import SETTLING_BAND, MetricTracker, with_bank
from acvf_design.sim.model import heading_course
from acvf_design.sim.results import BatchResult

_ARGTYPES = [ctypes.c_long] * 5 + [ctypes.c_double] * 2 + [ctypes.POINTER(ctypes.c_void_p)] * 2


@dataclass
class BatchState:
    """Arrays of a batched run (one entry per case), named as :func:`~acvf_design.codegen.c_kernel.batch_arrays`.

    ``state[name]`` is ``state.arrays[name]``.

    Attributes
    ----------
    arrays
        The kernel's arrays by name (``x``, ``y``, ``chi``, ``J``, ``alive``, ``settle``, ...), each of length n.
    recorded
        The states at the steps a run was asked to record (``record_at`` of :meth:`BatchKernel.run`), else ``None``.

    Examples
    --------
    >>> state = BatchState({"x": np.array([1.0, 2.0])})
    >>> state["x"], state.recorded
    (array([1., 2.]), None)
    """

    arrays: dict[str, np.ndarray]
    #: With ``record_at``: ``(len(record_at), n, k)`` of the states ``x, y, chi, J`` at those steps (else ``None``),
    #: then, as the kernel has them, the carried ``w`` of a stateful law (the ``w_prev`` of that step's first
    #: stage) and the bank states ``bank``, ``bank_delay`` (:attr:`BatchKernel.state_names` names the columns).
    recorded: np.ndarray | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]


class BatchKernel:
    """The compiled batched RK4 kernel of one law on one path.

    Parameters
    ----------
    derivation
        The derived law; its program is printed into the kernel.
    limited
        Clip the lateral acceleration to ``a_max`` (then ``a_max`` is a per-case parameter).
    variant
        ``"simd"`` (vectorised across cases, ``-march=native`` when ``native``) or ``"scalar"``
        (the single-core scalar baseline, plain ``-O3``).
    native
        Compile the vectorised kernel for this CPU (``-march=native``).
    vector_math
        Call libmvec's vector sin/cos/exp/... (default: yes, except with an acceleration limit).
        They are within 3 ulp of libm but not unbiased (cos is off by -0.05 ulp on average); while
        the turn rate is saturated at ``a_max`` nothing feeds the course error back, so that bias is
        integrated open-loop and the metrics drift from NumPy's by up to ~4e-11 over 8 s. Without
        them the loop calls libm itself, as NumPy does for these functions, and agrees to 1e-13.
    extra_flags
        Appended to the compiler flags (``acvf bench --variants`` compares builds with them).
    bank_limited
        Fly the command as a coordinated turn with |φ| <= φ_max (then ``model_bank_limit`` is a per-case
        parameter); vector math is off by default here too, for the same reason as with ``a_max``.
    roll
        Roll dynamics (:class:`~acvf_design.sim.closed_loop.RollForm`): the bank (and the delay's state) are
        integrated per case from wings level, ``model_roll_tau`` (...) per-case parameters; vector math is off.
    heading
        The heading form (winds at or above the airspeed; needs ``bank_limited``): the third state is the
        heading ``psi`` and the starts' third column is the heading.

    Raises
    ------
    ValueError
        For a ``variant`` other than ``"simd"`` or ``"scalar"``.
    ~acvf_design.sim.closed_loop.Unsupported
        For a law the kernels cannot run.
    ~acvf_design.codegen.compiler.CompilerUnavailable
        Where there is no C compiler.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> kernel = BatchKernel(resolve("10*sin(0.05*x)", "proposed"))
    >>> kernel.param_names
    ('k', 'eta', 'eps', 'alpha', 'model_w_x', 'model_w_y', 'model_v_a')
    >>> params = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0, "model_w_x": 0.0, "model_w_y": 0.0, "model_v_a": 10.0}
    >>> state = kernel.run(np.array([[-100.0, -20.0, 1.5], [0.0, 5.0, 0.0]]), params, n_steps=100, dt=0.01)
    >>> state["alive"]
    array([1., 1.])
    """

    def __init__(
        self,
        derivation: Derivation,
        limited: bool = False,
        variant: str = "simd",
        native: bool = True,
        vector_math: bool | None = None,
        extra_flags: tuple[str, ...] = (),
        bank_limited: bool = False,
        roll: RollForm | None = None,
        heading: bool = False,
    ) -> None:
        if variant not in ("simd", "scalar"):
            raise ValueError(f"variant must be 'simd' or 'scalar', got {variant!r}")
        self.derivation = derivation
        self.closed_loop: ClosedLoopProgram = closed_loop_program(
            derivation, limited, bank_limited, allow_state=True, roll=roll, heading=heading
        )
        banks = tuple(name for name, _ in roll.states) if roll else ()
        #: The third state: ``"chi"`` (the course) or, in the heading form, ``"psi"`` (the heading).
        self.angle = "psi" if heading else "chi"
        #: The kernel's arrays in pointer order (a stateful law adds ``w``, roll dynamics ``bank`` [, ``bank_delay``]).
        self.arrays = batch_arrays(self.closed_loop.stateful, banks, self.angle)
        #: The integrated states, in the column order of :attr:`BatchState.recorded`.
        self.state_names = ("x", "y", self.angle, "J") + ((STATE_ARRAY,) if self.closed_loop.stateful else ()) + banks
        self.variant = variant
        tc = toolchain()
        simd = variant == "simd"
        clipped = limited or bank_limited or roll is not None
        self.vector_math = bool(simd and (not clipped if vector_math is None else vector_math) and tc.vector_math)
        decls = tc.simd_declarations() if self.vector_math else ()
        self.source = batch_source(self.closed_loop.program, simd=simd, simd_declarations=decls)
        self.flags = (kernel_flags(native, self.vector_math) if simd else BASELINE_FLAGS) + tuple(extra_flags)
        self.library = build_library(self.source, self.flags, label=f"batch_{variant}")
        self._fn = self.library.acvf_batch
        self._fn.argtypes = _ARGTYPES
        self._fn.restype = None
        layout = self.library.acvf_layout()
        expected = len(self.closed_loop.program.params) * 1000 + len(self.arrays)
        if layout != expected:
            raise RuntimeError(f"kernel layout {layout} does not match {expected}")

    @property
    def param_names(self) -> tuple[str, ...]:
        """Per-case parameters in kernel order: the law's, then ``model_w_x, model_w_y, model_v_a`` (``model_a_max``, ``model_bank_limit``)."""
        return self.closed_loop.program.param_names

    def run(
        self,
        starts: np.ndarray,
        params: Mapping[str, Any],
        n_steps: int,
        dt: float,
        band: float = SETTLING_BAND,
        threads: int | None = None,
        progress: Callable[[int, int], None] | None = None,
        slices: int | None = None,
        record_at: np.ndarray | None = None,
        w0: np.ndarray | None = None,
    ) -> BatchState:
        """Fly every case of ``starts`` (``(n, 3)`` of ``x, y`` and the angle state: χ, or ψ in the heading form) for ``n_steps`` RK4 steps of ``dt``.

        ``params`` maps every name of :attr:`param_names` to a scalar or an array of length n.
        ``progress(i, n_steps)`` is called between time slices (``slices`` of them, default 1, or 100
        with a progress callback). ``record_at`` (sorted step indices in ``[0, n_steps]``) keeps the
        state ``x, y, chi, J`` at those steps in :attr:`BatchState.recorded`: the kernel stops there and
        goes on, so the run and its metrics are the same as without it. A stateful law starts from ``w0``
        (per case; default the simulator's seed, :func:`~acvf_design.geometry.parametric.closest_parameter`
        at the start) and records ``w`` as a fifth column.
        """
        starts = np.asarray(starts, dtype=float)
        n = starts.shape[0]
        names = self.arrays
        marks = None if record_at is None else np.asarray(record_at, dtype=int)
        if marks is not None and marks.size and (marks[0] < 0 or marks[-1] > n_steps or np.any(np.diff(marks) <= 0)):
            raise ValueError("record_at must be increasing step indices in [0, n_steps]")
        state_names = self.state_names
        arrays = {name: np.zeros(n) for name in names}
        # A recorded run keeps its states as the rows of one block: one copy per recorded step (a run recorded
        # at every step stops thousands of times).
        block = np.zeros((len(state_names), n)) if marks is not None else None
        if block is not None:
            arrays.update({name: block[c] for c, name in enumerate(state_names)})
        arrays["x"][:] = starts[:, 0]
        arrays["y"][:] = starts[:, 1]
        arrays[self.angle][:] = starts[:, 2]
        if self.closed_loop.stateful:
            if w0 is None:
                from acvf_design.geometry.parametric import closest_parameter

                w0 = closest_parameter(self.derivation.spec, starts[:, 0], starts[:, 1])
            arrays[STATE_ARRAY][:] = np.broadcast_to(np.asarray(w0, dtype=float), (n,))
        arrays["alive"][:] = 1.0
        arrays["settle"][:] = np.nan
        for name in ("fail_t", "fail_x", "fail_y"):
            arrays[name][:] = np.nan
        missing = set(self.param_names) - set(params)
        if missing:
            raise ValueError(f"missing kernel parameters {sorted(missing)}")
        per_case = [np.ascontiguousarray(np.broadcast_to(np.asarray(params[name], dtype=float), (n,))) for name in self.param_names]
        a_ptr = (ctypes.c_void_p * len(names))(*[arrays[name].ctypes.data for name in names])
        p_ptr = (ctypes.c_void_p * len(per_case))(*[arr.ctypes.data for arr in per_case])
        threads = min(threads or default_threads(), max(1, math.ceil(n / BLOCK)))
        if slices is None:
            slices = 100 if progress is not None else 1
        slices = max(1, min(slices, n_steps + 1))
        bounds = np.linspace(0, n_steps + 1, slices + 1).astype(int)
        kept = None  # (recorded steps, len(state_names), n) while the run goes on
        slot: dict[int, int] = {}
        if marks is not None:
            bounds = np.union1d(bounds, marks)
            kept = np.empty((marks.size, len(state_names), n))
            slot = dict(zip(marks.tolist(), range(marks.size), strict=True))
        # Case chunks: a few per thread (whole blocks), taken in turn so a busy core does not hold the rest back.
        blocks = math.ceil(n / BLOCK)
        pieces = min(blocks, threads * 4) if threads > 1 else 1
        per = math.ceil(blocks / pieces) * BLOCK
        chunks = [(lo, min(n, lo + per)) for lo in range(0, n, per)]
        fn = self._fn
        # the arguments every call shares, converted once
        shared = (ctypes.c_long(n_steps), ctypes.c_double(dt), ctypes.c_double(band), a_ptr, p_ptr)
        calls = [(ctypes.c_long(lo), ctypes.c_long(hi)) for lo, hi in chunks]

        def work(lo: ctypes.c_long, hi: ctypes.c_long, i0: int, i1: int) -> None:
            fn(lo, hi, i0, i1, *shared)

        edges = [int(b) for b in bounds.tolist()]
        pool = ThreadPoolExecutor(threads) if threads > 1 and len(chunks) > 1 else None
        try:
            if kept is not None and 0 in slot:
                kept[slot[0]] = block
            if pool is None and len(calls) == 1 and progress is None:  # one call per slice: the loop of a recorded single run
                lo, hi = calls[0]
                for i0, i1 in zip(edges[:-1], edges[1:], strict=True):
                    if i1 > i0:
                        fn(lo, hi, i0, i1, *shared)
                        k = slot.get(i1)
                        if k is not None:
                            kept[k] = block
            else:
                for i0, i1 in zip(edges[:-1], edges[1:], strict=True):
                    if i1 <= i0:
                        continue
                    if pool is None:
                        for lo, hi in calls:
                            work(lo, hi, i0, i1)
                    else:
                        for future in [pool.submit(work, lo, hi, i0, i1) for lo, hi in calls]:
                            future.result()
                    if kept is not None and i1 in slot:  # samples i0..i1-1 done: the state is step i1's
                        kept[slot[i1]] = block
                    if progress is not None:
                        progress(min(i1, n_steps), n_steps)
        finally:
            if pool is not None:
                pool.shutdown()
        # keep the parameter buffers alive until here
        del per_case
        recorded = None if kept is None else np.ascontiguousarray(kept.transpose(0, 2, 1))
        return BatchState(arrays, recorded)


_KERNELS: dict[tuple[Any, ...], BatchKernel] = {}


def _kernel_key(
    derivation: Derivation,
    limited: bool,
    bank_limited: bool,
    variant: str = "simd",
    native: bool = True,
    roll: RollForm | None = None,
    heading: bool = False,
) -> tuple[Any, ...]:
    return (derivation.program, derivation.spec.text, limited, bank_limited, variant, native, roll, heading)


def batch_kernel(
    derivation: Derivation,
    limited: bool = False,
    variant: str = "simd",
    native: bool = True,
    bank_limited: bool = False,
    roll: RollForm | None = None,
    heading: bool = False,
) -> BatchKernel:
    """The :class:`BatchKernel` of ``derivation``, built once per process (and compiled once per machine).

    Parameters
    ----------
    derivation
        The derived law.
    limited
        Clip the lateral acceleration to ``a_max`` (a per-case parameter).
    variant
        ``"simd"`` or ``"scalar"`` (see :class:`BatchKernel`).
    native
        Compile the vectorised kernel for this CPU (``-march=native``).
    bank_limited
        Limit the bank to φ_max (a per-case parameter).
    roll
        Roll dynamics (:class:`~acvf_design.sim.closed_loop.RollForm`), or ``None`` for an instantaneous bank.
    heading
        The heading form (a wind at or above the airspeed; see :class:`BatchKernel`).

    Returns
    -------
    BatchKernel
        The kernel; the same object for the same arguments within a process.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> derivation = resolve("10*sin(0.05*x)", "proposed")
    >>> batch_kernel(derivation) is batch_kernel(derivation)
    True
    """
    key = _kernel_key(derivation, limited, bank_limited, variant, native, roll, heading)
    kernel = _KERNELS.get(key)
    if kernel is None:
        kernel = BatchKernel(derivation, limited, variant, native, bank_limited=bank_limited, roll=roll, heading=heading)
        _KERNELS[key] = kernel
    return kernel


def model_kernel(derivation: Derivation, model: Any, variant: str = "simd", native: bool = True, heading: bool | None = None) -> BatchKernel:
    """The :func:`batch_kernel` that flies ``model``: its acceleration limit, bank limit, roll dynamics and form.

    Parameters
    ----------
    derivation
        The derived law.
    model
        The vehicle model (:class:`~acvf_design.sim.model.Model`).
    variant
        ``"simd"`` or ``"scalar"`` (see :class:`BatchKernel`).
    native
        Compile the vectorised kernel for this CPU (``-march=native``).
    heading
        Fly the heading form; default ``model.heading_form`` (a batch whose per-case winds reach the airspeed
        asks for it).

    Returns
    -------
    BatchKernel
        The kernel (built once per process).

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> from acvf_design.sim.model import Model
    >>> kernel = model_kernel(resolve("10*sin(0.05*x)", "proposed"), Model(roll_tau=0.5))
    >>> kernel.state_names, kernel.param_names[-1]
    (('x', 'y', 'chi', 'J', 'bank'), 'model_roll_tau')
    """
    heading = model.heading_form if heading is None else heading
    return batch_kernel(
        derivation,
        model.a_max is not None,
        variant,
        native,
        bank_limited=model.bank_limit is not None,
        roll=RollForm.of(model),
        heading=heading,
    )


def kernel_values(loop: ClosedLoop) -> dict[str, Any]:
    """The per-case kernel parameters of ``loop``: its checked law parameters, wind, airspeed and model limits.

    Parameters
    ----------
    loop
        The simulator's :class:`~acvf_design.sim.loop.ClosedLoop` (``wind_x``, ``wind_y``, ``airspeed`` may be
        per-case arrays).

    Returns
    -------
    dict
        Values by kernel parameter name (:attr:`BatchKernel.param_names` of :func:`model_kernel`).

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> from acvf_design.sim.model import Model
    >>> values = kernel_values(ClosedLoop(resolve("10*sin(0.05*x)", "proposed"), Model(wind_speed=0.0, roll_tau=0.4), {}))
    >>> values["model_v_a"], values["model_roll_tau"]
    (10.0, 0.4)
    """
    model = loop.model
    values: dict[str, Any] = dict(loop.params)
    values[WIND_X.name] = loop.wind_x
    values[WIND_Y.name] = loop.wind_y
    values[AIRSPEED.name] = loop.airspeed
    if model.a_max is not None:
        values[A_MAX.name] = model.a_max
    if model.bank_limit is not None:
        values[BANK_LIMIT.name] = model.bank_limit
    roll = RollForm.of(model)
    if roll is not None:
        values.update(roll.values(model))
    return values


def tracker_from_state(state: BatchState, n_steps: int, dt: float, band: float = SETTLING_BAND) -> MetricTracker:
    """A :class:`~acvf_design.sim.metrics.MetricTracker` holding the kernel's accumulators (for its ``results``)."""
    n = state["x"].size
    tracker = MetricTracker(n, band)
    tracker.settle = state["settle"].copy()
    tracker.sq_sum = state["sq_sum"].copy()
    tracker.count = state["count"].copy()
    tracker.peak = state["peak"].copy()
    tracker.overshoot = state["overshoot"].copy()
    tracker.initial_sign = state["init_sign"].copy()
    tracker.last_e = state["last_e"].copy()
    tracker.prev_abs = state["prev_abs"].copy()
    tracker.prev_outside = state["prev_out"] != 0.0
    tracker.prev_t = n_steps * dt
    tracker.last_t = n_steps * dt
    return tracker


def run_batch(
    derivation: Derivation,
    loop: ClosedLoop,
    starts: np.ndarray,
    n_steps: int,
    dt: float,
    progress: Callable[[int, int], None] | None = None,
    band: float = SETTLING_BAND,
) -> BatchResult:
    """:func:`acvf_design.sim.simulate.simulate_batch` on the compiled kernel: the same :class:`~acvf_design.sim.results.BatchResult`.

    Parameters
    ----------
    derivation
        The derived law (checked with :func:`~acvf_design.sim.closed_loop.check_supported`; a stateful law
        starts from ``loop.w_prev`` where the loop carries one, else from the simulator's seed).
    loop
        The simulator's :class:`~acvf_design.sim.loop.ClosedLoop`: its checked parameters, per-case wind
        ``wind_x``/``wind_y``, ``airspeed`` and the model's ``a_max``, ``bank_limit`` and roll dynamics.
    starts
        ``(n, 3)`` starts.
    n_steps, dt
        Number and length of the RK4 steps.
    progress
        Called as ``progress(i, n_steps)`` while it runs.
    band
        Half-width of the settling band, m.
    """
    kernel = model_kernel(derivation, loop.model, heading=loop.heading)
    values = kernel_values(loop)
    w0 = loop.w_prev if loop.stateful else None
    state = kernel.run(starts, values, n_steps, dt, band, progress=progress, w0=w0)
    course = None
    if loop.heading:
        course = heading_course(state["psi"], loop.airspeed, loop.wind_x, loop.wind_y)[0]
    return batch_result(derivation, state, n_steps, dt, course)


def batch_result(derivation: Derivation, state: BatchState, n_steps: int, dt: float, course: np.ndarray | None = None) -> BatchResult:
    """The :class:`~acvf_design.sim.results.BatchResult` of a kernel run (``state`` from :meth:`BatchKernel.run`).

    Parameters
    ----------
    derivation
        The derived law the kernel flew (names the path and the law of the result).
    state
        The kernel's arrays after the run.
    n_steps, dt
        Number and length (s) of the RK4 steps flown.
    course
        The final courses (rad) of a heading-form run (whose state is the heading); ``None``: the state's angle.

    Returns
    -------
    BatchResult
        Metrics per case (``None`` for a case that failed, with its reason in ``failures``) and the final states.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> derivation = resolve("10*sin(0.05*x)", "proposed")
    >>> params = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0, "model_w_x": 0.0, "model_w_y": 0.0, "model_v_a": 10.0}
    >>> state = batch_kernel(derivation).run(np.array([[-100.0, -20.0, 1.5]]), params, n_steps=1000, dt=0.01)
    >>> result = batch_result(derivation, state, 1000, 0.01)
    >>> result.metrics[0].settled, result.failures
    (True, [None])
    """
    n = state["x"].size
    tracker = tracker_from_state(state, n_steps, dt)
    alive = state["alive"] != 0.0
    results = tracker.results(state["J"])
    samples = n_steps + 1
    metrics = [
        with_bank(m, float(state["peak_bank"][j]), float(state["sat_count"][j]) / samples) if alive[j] else None for j, m in enumerate(results)
    ]
    failures: list[str | None] = [None] * n
    for j in np.flatnonzero(~alive):
        failures[j] = f"undefined or not finite at x = {state['fail_x'][j]:g}, y = {state['fail_y'][j]:g} (t = {state['fail_t'][j]:g} s)"
    angle = state["chi"] if "chi" in state.arrays else state["psi"]
    final = np.stack([state["x"], state["y"], angle if course is None else np.asarray(course, dtype=float)], axis=1)
    return BatchResult(derivation.spec.text, derivation.law.name, metrics, final, failures)


#: ``backend="auto"`` builds a kernel only for runs NumPy would take at least this long on (s):
#: a first build takes 0.3-2 s (then it is cached on disk).
AUTO_MIN_NUMPY_SECONDS = 0.5


def numpy_seconds_estimate(cases: int, steps: int) -> float:
    """Rough wall time of the NumPy path: 0.2 ms per RK4 step plus 1 µs per case-step (Table I law, this machine)."""
    return steps * (2e-4 + 1e-6 * cases)


def compiled_batch(
    derivation: Derivation,
    loop: ClosedLoop,
    starts: np.ndarray,
    n_steps: int,
    dt: float,
    progress: Callable[[int, int], None] | None = None,
    backend: str = "auto",
    band: float = SETTLING_BAND,
) -> BatchResult | None:
    """:func:`run_batch` if ``backend`` allows it and the kernel can run this law; else ``None`` (use NumPy).

    ``"auto"``: the compiled kernel where there is a compiler, the kernel runs the law (a pure function of
    the state, or a parametric curve's law, whose closest-point parameter the kernel carries) and the run pays for a build: the
    kernel is already built in this process, or NumPy would take longer than a first build
    (:func:`numpy_seconds_estimate` >= :data:`AUTO_MIN_NUMPY_SECONDS`); without a compiler a
    one-line warning says NumPy is used. ``"compiled"``: the kernel or an error saying why not.

    Parameters
    ----------
    derivation
        The derived law.
    loop
        The simulator's :class:`~acvf_design.sim.loop.ClosedLoop` (checked parameters, wind, airspeed, limits).
    starts
        ``(n, 3)`` starts ``x, y, chi`` (m, m, rad).
    n_steps, dt
        Number and length (s) of the RK4 steps.
    progress
        Called as ``progress(i, n_steps)`` while it runs, or ``None``.
    backend
        ``"auto"``, ``"compiled"`` or ``"numpy"`` (always ``None``).
    band
        Half-width of the settling band, m.

    Returns
    -------
    BatchResult or None
        The kernel's result, or ``None`` where the NumPy path is to run instead.

    Raises
    ------
    ParameterError
        With ``backend="compiled"`` for a law or model the kernels cannot run, or an unknown backend.
    ~acvf_design.codegen.compiler.CompilerUnavailable
        With ``backend="compiled"`` where there is no C compiler.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> from acvf_design.sim.model import Model
    >>> derivation = resolve("10*sin(0.05*x)", "proposed")
    >>> loop = ClosedLoop(derivation, Model(), {})
    >>> starts = np.array([[-100.0, -20.0, 1.5]])
    >>> compiled_batch(derivation, loop, starts, 1000, 0.01, backend="numpy") is None
    True
    >>> result = compiled_batch(derivation, loop, starts, 1000, 0.01, backend="compiled")
    >>> result.law, result.metrics[0].settled
    ('proposed', True)
    """
    check_backend(backend)
    if backend == "numpy":
        return None
    try:
        check_supported(derivation, allow_state=True)
        if backend == "auto":
            model = loop.model
            key = _kernel_key(derivation, model.a_max is not None, model.bank_limit is not None, roll=RollForm.of(model), heading=loop.heading)
            if key not in _KERNELS and numpy_seconds_estimate(starts.shape[0], n_steps) < AUTO_MIN_NUMPY_SECONDS:
                return None
        return run_batch(derivation, loop, starts, n_steps, dt, progress, band)
    except Unsupported as exc:
        if backend == "compiled":
            raise ParameterError(f"backend 'compiled' cannot run this law: {exc}") from None
        return None
    except CompilerUnavailable as exc:
        if backend == "compiled":
            raise
        warn_fallback(str(exc))
        return None


__all__ = ["BatchKernel", "BatchState", "batch_kernel", "batch_result", "compiled_batch", "kernel_values", "model_kernel"]

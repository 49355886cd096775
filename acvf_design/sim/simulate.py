"""Closed-loop simulation with fixed-step RK4: one run with its histories, or a batch of many cases at once.

The state is ``(x, y, chi, J)`` with ``J = ∫ a_u² dt`` integrated alongside, so the control effort is
as accurate as the trajectory. The law is never re-typed: the right-hand side
(:class:`~acvf_design.sim.loop.ClosedLoop`) calls the NumPy function generated from the law's
:class:`~acvf_design.program.Program`, and every step is :func:`~acvf_design.sim.integrators.rk4_step`.

One engine flies a run: the compiled batched kernel (:mod:`acvf_design.sim.batch`), the same RK4 closed
loop to ~1e-12 in milliseconds. :func:`simulate` records a single run from it: the kernel stops at the
recorded steps and keeps the state ``(x, y, chi, J)`` there (and a parametric curve's carried
closest-point parameter ``w``), and the other recorded terms (e, χ_c, a_u, ...) are evaluated at those
states by one vectorised RK4 step of :class:`~acvf_design.sim.loop.ClosedLoop` over all samples at once:
the values the scalar loop records there (a_u and χ̇ as the step's RK4 averages, the last sample's at the
state itself). The scalar Python loop flies what the kernel cannot fly exactly as it would (no
compiler, a path undefined within reach of the start, a kernel run that fails: the scalar
run then raises its one-line error), and :attr:`SimResult.engine` says which ran and why. The adaptive
reference is :func:`~acvf_design.sim.reference.simulate_reference`; the result types are in
:mod:`acvf_design.sim.results`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from acvf_design.codegen.compiler import CompilerUnavailable
from acvf_design.errors import ParameterError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec
from acvf_design.paths.domain import UndefinedRegions
from acvf_design.sim.batch import batch_result, compiled_batch, kernel_values, model_kernel
from acvf_design.sim.closed_loop import Unsupported, check_supported
from acvf_design.sim.limits import check_start_coordinates, check_steps, reach_regions, stop_if_entered
from acvf_design.sim.loop import (
    DEFAULT_DT,
    FLAG_KEYS,
    HISTORY_KEYS,
    TABLE1_START,
    WIND_ESTIMATE_PARAMS,
    ClosedLoop,
    check_course_units,
    check_start,
    check_timing,
    resolve,
)
from acvf_design.sim.metrics import SETTLING_BAND, Metrics, MetricTracker, metrics_from_history
from acvf_design.sim.model import MAX_AIRSPEED, MAX_WIND_RATIO, Model, heading_course, start_heading, start_headings
from acvf_design.sim.reference import simulate_reference
from acvf_design.sim.results import BatchResult, SimResult

#: Samples per metric-tracker update in :func:`simulate_batch`.
METRIC_BLOCK = 500

#: Default spacing of a recorded history (s) where every step is not needed: a few samples per pixel of a
#: report figure, and a divisor of the OCP's 40 ms node spacing (so a warm start reads recorded samples).
RECORD_DT = 0.02

#: The engines :func:`simulate` takes.
ENGINES = ("auto", "compiled", "scalar")


def simulate(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    start: Sequence[float] = TABLE1_START,
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    duration: float | None = None,
    dt: float = DEFAULT_DT,
    label: str = "",
    max_steps: int | None = None,
    *,
    record_dt: float | None = None,
    record_times: Sequence[float] = (),
    engine: str = "auto",
    band: float = SETTLING_BAND,
) -> SimResult:
    """Fly ``law`` on ``path`` from ``start = (x, y, chi)`` with RK4 and record its history.

    Parameters
    ----------
    path
        A parsed path, path text (parsed here) or a :class:`~acvf_design.laws.derive.Derivation`
        (then ``law`` is ignored).
    law
        A law or its registered name.
    start
        ``(x, y, chi)``: metres, metres and the course in **radians** (a course beyond ±2π warns that
        degrees were probably meant).
    model
        Airspeed, wind and limits (default :class:`~acvf_design.sim.model.Model`).
    params
        Law parameters overriding the law's defaults.
    duration
        Simulated time (s); default the path's ``default_duration_s`` (15 s for y = f(x), 30 s for curves).
    dt
        RK4 step (s).
    label
        Legend label of the run.
    max_steps
        Step limit (default ``$ACVF_MAX_STEPS`` or :data:`~acvf_design.sim.limits.DEFAULT_MAX_STEPS`).
    record_dt
        Spacing of the recorded history (s, rounded to whole steps): ``None`` records every step; else
        every ``record_dt`` s, the last step and the two steps around the settling time. The metrics are
        the full-resolution run's either way. The scalar engine records every step whatever this is.
        ``record_dt = duration`` keeps the metrics alone (and the first, last and settling samples).
    record_times
        Times (s, rounded to the nearest step) recorded as well, with ``record_dt`` (times outside the
        run are left out).
    engine
        ``"auto"``: the compiled kernel where it flies the run, else the scalar loop; ``"compiled"``:
        the kernel or a :class:`~acvf_design.errors.ParameterError` saying why not; ``"scalar"``: the
        Python loop (every step a call of :func:`~acvf_design.sim.integrators.rk4_step`).
    band
        Half-width of the settling band of the metrics, m (default 0.2 m, the paper's).

    Returns
    -------
    SimResult
        The run: its history, metrics and parameters as flown; :attr:`~SimResult.engine` says which
        engine flew it (``"compiled"``, or ``"scalar: <why>"``).

    Raises
    ------
    PathDomainError
        If the path is undefined at the start, or the run enters a region where it is undefined,
        singular, too steep or too sharply bent (:func:`~acvf_design.sim.limits.reach_regions`).
    ParameterError
        For a non-positive gain, duration, step or band, wind at or above airspeed, more steps than the
        limit, an unknown engine, or ``engine="compiled"`` on a run the kernel cannot fly.

    Examples
    --------
    >>> import math
    >>> run = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=1.0)
    >>> run.history["t"].size  # every 1 ms step, t = 0 included
    1001
    >>> run.engine in ("compiled", "scalar: no C compiler found (set ACVF_CC, or install gcc or clang)")
    True
    >>> scalar = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=1.0, engine="scalar")
    >>> abs(run.metrics.control_effort - scalar.metrics.control_effort) < 1e-9
    True
    >>> sparse = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=1.0, record_dt=0.1)
    >>> sparse.metrics == run.metrics
    True
    """
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if record_dt is not None and not (math.isfinite(record_dt) and record_dt > 0):
        raise ParameterError(f"record_dt must be positive, got {record_dt:g} s")
    check_band(band)
    times = [float(t) for t in record_times]
    if not all(math.isfinite(t) for t in times):
        raise ParameterError("record_times must be finite times in seconds")
    derivation = resolve(path, law)
    model = model or Model()
    duration_s, n_steps = check_timing(duration, dt, derivation)
    check_steps(n_steps, dt, max_steps)
    loop = ClosedLoop(derivation, model, params or {}, scalar=True)
    x0, y0, chi0 = check_start(derivation, start)
    regions = reach_regions(derivation.spec, [x0], model.airspeed + model.wind_speed, duration_s)
    if model.heading_form:  # the state's angle is the heading that flies the start's course
        start_heading(chi0, model.airspeed, *model.wind)
    why = "asked for (engine='scalar')"
    if engine != "scalar":
        try:
            extra = [int(round(t / dt)) for t in times]
            return _run_compiled(derivation, loop, (x0, y0, chi0), n_steps, dt, record_dt, extra, regions, label, band)
        except _KernelCannotRun as exc:
            if engine == "compiled":
                raise ParameterError(f"engine 'compiled' cannot fly this run: {exc}") from None
            why = str(exc)
    return _run_scalar(loop, (x0, y0, chi0), n_steps, dt, regions, label, f"scalar: {why}", band)


def check_band(band: float) -> float:
    """``band`` as a float, or a :class:`~acvf_design.errors.ParameterError` for a band that is not positive and finite.

    Parameters
    ----------
    band
        Half-width of the settling band, m.

    Returns
    -------
    float
        The band.

    Raises
    ------
    ParameterError
        For zero, a negative band, NaN or infinity.

    Examples
    --------
    >>> check_band(1)
    1.0
    >>> check_band(0.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: settling band must be a positive number of metres, got 0
    """
    if not (isinstance(band, (int, float)) and math.isfinite(band) and band > 0):
        raise ParameterError(f"settling band must be a positive number of metres, got {band:g}")
    return float(band)


class _KernelCannotRun(Exception):
    """Why the compiled kernel does not fly a run (the scalar loop does)."""


def _run_compiled(
    derivation: Derivation,
    checked: ClosedLoop,
    start: tuple[float, float, float],
    n_steps: int,
    dt: float,
    record_dt: float | None,
    extra: Sequence[int],
    regions: UndefinedRegions,
    label: str,
    band: float = SETTLING_BAND,
) -> SimResult:
    """The run on the compiled kernel with its history recorded (:func:`simulate`), or :class:`_KernelCannotRun`.

    A run recorded every step is one kernel run (its metrics are that run's); a sparser one is a
    metrics run first, so that the two steps around the settling time can be recorded by the second.
    """
    model = checked.model
    try:
        check_supported(derivation, allow_state=True)
        loop = ClosedLoop(derivation, model, checked.params)
    except Unsupported as exc:
        raise _KernelCannotRun(" ".join(str(exc).split())) from None
    if regions:
        raise _KernelCannotRun("the path is undefined within reach of the start (the scalar loop stops where the run enters it)")
    try:
        kernel = model_kernel(derivation, model)
    except CompilerUnavailable as exc:
        raise _KernelCannotRun(" ".join(str(exc).split())) from None
    values = kernel_values(loop)
    angle = start_heading(start[2], loop.airspeed, loop.wind_x, loop.wind_y) if loop.heading else start[2]
    starts = np.array([(start[0], start[1], angle)])
    stride = 1 if record_dt is None else max(1, int(round(record_dt / dt)))
    marks = list(extra)
    if stride == 1:
        metrics = None
    else:
        metrics = _kernel_metrics(derivation, kernel.run(starts, values, n_steps, dt, band, threads=1), n_steps, dt)
        if metrics.settling_time_s is not None:  # the steps around it: read at t_s, the history is the every-step one
            marks += [math.floor(metrics.settling_time_s / dt), math.ceil(metrics.settling_time_s / dt)]
    steps = _sample_steps(n_steps, stride, marks)
    out = kernel.run(starts, values, n_steps, dt, band, threads=1, record_at=steps)
    if metrics is None:
        metrics = _kernel_metrics(derivation, out, n_steps, dt)
    assert out.recorded is not None
    rec = out.recorded[:, 0, :]
    column = {name: rec[:, c].copy() for c, name in enumerate(kernel.state_names)}
    banks = tuple(column[name] for name in ("bank", "bank_delay") if name in column)
    history = _recorded_terms(loop, rec[:, :3].copy(), column["J"], steps, dt, last_is_final=True, w=column.get("w"), banks=banks)
    if history is None:
        raise _KernelCannotRun("a recorded value is not finite")
    return loop.result(start, dt, history, metrics, label, engine="compiled", band=band)


def _kernel_metrics(derivation: Derivation, state: Any, n_steps: int, dt: float) -> Metrics:
    """The metrics of a one-case kernel run, or :class:`_KernelCannotRun` with where it failed."""
    batch = batch_result(derivation, state, n_steps, dt)
    metrics = batch.metrics[0]
    if metrics is None:
        raise _KernelCannotRun(f"the kernel run failed: {batch.failures[0]}")
    return metrics


def _sample_steps(n_steps: int, stride: int, extra: Sequence[int] = ()) -> np.ndarray:
    """Step indices recorded: every ``stride``-th, the last one, and ``extra`` (sorted, unique)."""
    extra = [int(i) for i in extra if 0 <= int(i) <= n_steps]
    return np.unique(np.concatenate([np.arange(0, n_steps + 1, max(1, stride)), [n_steps], extra]).astype(int))


def _recorded_terms(
    loop: ClosedLoop,
    states: np.ndarray,
    effort: np.ndarray,
    steps: np.ndarray,
    dt: float,
    last_is_final: bool,
    w: np.ndarray | None = None,
    banks: Sequence[np.ndarray] = (),
) -> dict[str, np.ndarray] | None:
    """The history of the scalar run at ``states`` (``(m, 3)``, at step indices ``steps``), every key it records.

    A stateful law needs ``w`` (``(m,)``): the carried ``w_prev`` at each of those samples (the kernel's
    recorded column ``w``); roll dynamics need ``banks``, the bank (and the delay's state) there.
    ``None`` where a recorded value is not finite.
    """
    m = states.shape[0]
    x, y, chi = states[:, 0].copy(), states[:, 1].copy(), states[:, 2].copy()
    n_stepped = m - 1 if last_is_final else m
    vec = ClosedLoop(loop.derivation, loop.model, loop.params)
    if vec.stateful and (w is None or np.shape(w) != (m,)):
        raise ValueError(f"a stateful law's recorded terms need its carried w at each of the {m} samples")
    columns: dict[str, np.ndarray] = {}
    keys = HISTORY_KEYS + vec.flag_keys + (("psi",) if vec.heading else ())
    parts = []
    if n_stepped:
        if vec.stateful:
            vec.w_prev = np.array(w[:n_stepped], dtype=float)
        if vec.model.lagged:
            vec.phi, vec.delay_state = _bank_columns(banks, slice(0, n_stepped), m)
        _, terms = vec.step((x[:n_stepped], y[:n_stepped], chi[:n_stepped], effort[:n_stepped]), dt)
        parts.append((terms, n_stepped))
    if last_is_final:
        if vec.stateful:
            vec.w_prev = np.array(w[-1:], dtype=float)
        if vec.model.lagged:
            vec.phi, vec.delay_state = _bank_columns(banks, slice(m - 1, m), m)
        _, terms = vec.rhs(x[-1:], y[-1:], chi[-1:])
        parts.append((terms, 1))
    for key in keys:
        if key in ("t", "x", "y", "effort") or (key == "chi" and not vec.heading):
            continue
        columns[key] = np.concatenate([np.broadcast_to(np.asarray(terms[key], dtype=float), (n,)) for terms, n in parts])
    columns.update(t=steps * dt, x=x, y=y, effort=effort)
    if not vec.heading:
        columns["chi"] = chi
    history = {key: np.asarray(columns[key], dtype=float) for key in keys}
    if not all(np.all(np.isfinite(history[key])) for key in ("x", "y", "e", "chi_c", "a_u")):
        return None
    return history


def _mark_infeasible(batch: BatchResult, infeasible: np.ndarray) -> BatchResult:
    """``batch`` with the cases whose start course the wind does not allow failed with that reason."""
    for j in np.flatnonzero(infeasible):
        batch.metrics[j] = None
        batch.failures[j] = "the start's course cannot be flown in this wind (no heading gives it a ground speed above zero)"
    return batch


def _bank_columns(banks: Sequence[np.ndarray], rows: slice, m: int) -> tuple[np.ndarray, np.ndarray]:
    """``(φ, d)`` at the recorded ``rows``: the kernel's bank columns (``d`` zero without a delay)."""
    if not banks or np.shape(banks[0]) != (m,):
        raise ValueError(f"a lagged run's recorded terms need its bank at each of the {m} samples")
    phi = np.array(banks[0][rows], dtype=float)
    return phi, (np.array(banks[1][rows], dtype=float) if len(banks) > 1 else np.zeros_like(phi))


def _run_scalar(
    loop: ClosedLoop,
    start: tuple[float, float, float],
    n_steps: int,
    dt: float,
    regions: UndefinedRegions,
    label: str,
    engine: str,
    band: float = SETTLING_BAND,
) -> SimResult:
    """The run on the scalar loop (``loop`` evaluates floats): every step recorded, the one-line error where it is undefined."""
    angle = start_heading(start[2], loop.airspeed, loop.wind_x, loop.wind_y) if loop.heading else start[2]
    state: tuple[float, ...] = (start[0], start[1], angle, 0.0)
    records: dict[str, list[float]] = {key: [] for key in HISTORY_KEYS + loop.flag_keys + (("psi",) if loop.heading else ())}
    for i in range(n_steps + 1):
        t = i * dt
        try:
            if i < n_steps:
                new_state, terms = loop.step(state, dt)
            else:
                _, terms = loop.rhs(*state[:3])
                loop.accept(terms)
        except (ValueError, ZeroDivisionError, OverflowError):
            loop.raise_undefined(state, t)
        terms.update(t=t, x=state[0], y=state[1], effort=state[3])
        if not loop.heading:
            terms["chi"] = state[2]
        for key, values in records.items():
            values.append(terms[key])
        if i == n_steps:
            break
        if not all(math.isfinite(v) for v in new_state):
            loop.raise_undefined(new_state, t + dt)
        if regions:
            stop_if_entered(regions, state[0], new_state[0], t + dt)
        state = new_state
    history = {key: np.asarray(values, dtype=float) for key, values in records.items()}
    loop.check_finite(history)
    metrics = metrics_from_history(history["t"], history["e"], history["a_u"], float(history["effort"][-1]), band)
    return loop.result(start, dt, history, metrics, label, engine=engine, band=band)


def simulate_batch(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    starts: np.ndarray | Sequence[Sequence[float]] = (TABLE1_START,),
    model: Model | None = None,
    params: Mapping[str, Any] | None = None,
    duration: float | None = None,
    dt: float = DEFAULT_DT,
    wind: tuple[np.ndarray, np.ndarray] | None = None,
    airspeed: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: str = "auto",
    max_steps: int | None = None,
    band: float = SETTLING_BAND,
) -> BatchResult:
    """Fly many cases of one law on one path at once and keep their metrics (no histories).

    Parameters
    ----------
    path
        A parsed path, path text or a :class:`~acvf_design.laws.derive.Derivation` (then ``law`` is ignored).
    law
        A law or its registered name.
    starts
        ``(n, 3)`` of ``(x, y, chi)``: metres, metres, radians (beyond ±2π warns that degrees were
        probably meant).
    model
        Airspeed, wind and limits shared by the cases (default :class:`~acvf_design.sim.model.Model`).
    params
        Law parameters: scalars, or arrays of length n (one value per case).
    duration
        Simulated time (s); default the path's ``default_duration_s``, as in :func:`simulate`.
    dt
        RK4 step (s).
    wind
        ``(w_x, w_y)`` arrays of length n overriding the model's wind per case (m/s).
    airspeed
        Array of length n overriding the model's airspeed per case (m/s).
    progress
        Called as ``progress(i, n_steps)`` while the run goes on.
    backend
        ``"compiled"``: the compiled kernel of :mod:`acvf_design.sim.batch` (the NumPy loop's numbers to
        1e-12) or an error saying why not; ``"numpy"``: the vectorised NumPy loop; ``"auto"``: the kernel
        where it can run the law and the run pays for a build
        (:func:`~acvf_design.sim.batch.compiled_batch`), else NumPy.
    max_steps
        Step limit, as in :func:`simulate`.
    band
        Half-width of the settling band of the metrics, m.

    Returns
    -------
    BatchResult
        One :class:`~acvf_design.sim.metrics.Metrics` per case and the final states. A case that leaves
        the path's domain stops there and is reported in ``failures`` (its metrics are ``None``): never NaN.

    Raises
    ------
    ParameterError
        For starts that are not ``(n, 3)`` finite numbers, bad timing, gains, airspeeds or wind at or above
        the airspeed.
    PathDomainError
        If the path is undefined at a start.

    Examples
    --------
    >>> import math
    >>> batch = simulate_batch("10*sin(0.05*x)", "proposed", [(-100.0, -20.0, math.pi / 2), (-80.0, 15.0, 0.0)], duration=0.5)
    >>> len(batch.metrics), batch.final_state.shape, batch.failures
    (2, (2, 3), [None, None])
    >>> one = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=0.5)
    >>> abs(batch.metrics[0].control_effort - one.metrics.control_effort) < 1e-9
    True
    """
    derivation = resolve(path, law)
    model = model or Model()
    check_band(band)
    _, n_steps = check_timing(duration, dt, derivation)
    check_steps(n_steps, dt, max_steps, recorded=False)
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    if starts.ndim != 2 or starts.shape[1] != 3 or not np.all(np.isfinite(starts)):
        raise ParameterError("starts must be an (n, 3) array of finite x, y, chi")
    check_start_coordinates(starts[:, 0], starts[:, 1])
    check_course_units(starts[:, 2])
    n = starts.shape[0]
    loop = ClosedLoop(derivation, model, params or {})
    if wind is not None:
        loop.wind_x = np.broadcast_to(np.asarray(wind[0], dtype=float), (n,))
        loop.wind_y = np.broadcast_to(np.asarray(wind[1], dtype=float), (n,))
        for name, value in zip(WIND_ESTIMATE_PARAMS, (loop.wind_x, loop.wind_y), strict=True):
            if name in loop.params and name not in (params or {}):
                loop.params[name] = value
    if airspeed is not None:
        loop.airspeed = np.broadcast_to(np.asarray(airspeed, dtype=float), (n,))
        if not np.all(np.isfinite(loop.airspeed) & (loop.airspeed > 0) & (loop.airspeed <= MAX_AIRSPEED)):
            raise ParameterError(f"airspeeds must be positive and at most {MAX_AIRSPEED:g} m/s in every case")
    speed = np.hypot(loop.wind_x, loop.wind_y)
    if np.any(speed > MAX_WIND_RATIO * loop.airspeed):
        raise ParameterError(f"wind speed is above {MAX_WIND_RATIO:g} x the airspeed in some cases, the most the models fly")
    infeasible = np.zeros(n, dtype=bool)
    if np.any(speed >= loop.airspeed):
        if model.bank_limit is None or model.a_max is not None:
            raise ParameterError(
                "wind speed is at or above the airspeed in some cases: they are flown in the heading form, "
                "which needs a bank limit and no a_max"
            )
        loop.heading = True
    derivation.spec.check_start(starts[:, 0])
    if loop.heading:  # the third state is the heading that flies each start's course (NaN where none does)
        starts = starts.copy()
        starts[:, 2], infeasible = start_headings(starts[:, 2], loop.airspeed, loop.wind_x, loop.wind_y)
    if backend != "numpy":
        compiled = compiled_batch(derivation, loop, starts, n_steps, dt, progress, backend, band)
        if compiled is not None:
            return _mark_infeasible(compiled, infeasible)
    state = [starts[:, 0].copy(), starts[:, 1].copy(), starts[:, 2].copy(), np.zeros(n)]
    alive = np.ones(n, dtype=bool)
    failures: list[str | None] = [None] * n
    tracker = MetricTracker(n, band)
    report_every = max(1, n_steps // 100)
    # The tracker is updated once per block of samples (one vectorised pass instead of one per step).
    block = max(1, min(METRIC_BLOCK, n_steps + 1))
    block_t = np.empty(block)
    block_e = np.empty((block, n))
    block_a = np.empty((block, n))
    filled = 0
    for i in range(n_steps + 1):
        t = i * dt
        if i < n_steps:
            new_state, terms = loop.step(state, dt)
        else:
            _, terms = loop.rhs(*state[:3])
            loop.accept(terms)
        finite = np.isfinite(terms["e"]) & np.isfinite(terms["a_u"]) & np.isfinite(state[0]) & np.isfinite(state[1])
        newly_dead = alive & ~finite
        for j in np.flatnonzero(newly_dead):
            failures[j] = f"undefined or not finite at x = {state[0][j]:g}, y = {state[1][j]:g} (t = {t:g} s)"
        alive &= finite
        block_t[filled] = t
        block_e[filled] = np.where(alive, terms["e"], 0.0)
        block_a[filled] = np.where(alive, terms["a_u"], 0.0)
        filled += 1
        if filled == block or i == n_steps:
            tracker.update_block(block_t[:filled], block_e[:filled], block_a[:filled])
            filled = 0
        if i == n_steps:
            break
        state = [np.where(alive, new, old) for new, old in zip(new_state, state, strict=True)]
        if progress is not None and (i % report_every == 0):
            progress(i, n_steps)
    results = loop.with_bank(tracker.results(state[3]))
    metrics: list[Metrics | None] = [m if alive[j] else None for j, m in enumerate(results)]
    final = np.stack(state[:3], axis=1)
    if loop.heading:  # the state's angle is the heading: the final course is the ground track's
        final[:, 2] = heading_course(state[2], loop.airspeed, loop.wind_x, loop.wind_y)[0]
    return _mark_infeasible(BatchResult(derivation.spec.text, derivation.law.name, metrics, final, failures), infeasible)


__all__ = [
    "DEFAULT_DT",
    "ENGINES",
    "FLAG_KEYS",
    "HISTORY_KEYS",
    "METRIC_BLOCK",
    "RECORD_DT",
    "TABLE1_START",
    "BatchResult",
    "ClosedLoop",
    "SimResult",
    "check_band",
    "simulate",
    "simulate_batch",
    "simulate_reference",
]

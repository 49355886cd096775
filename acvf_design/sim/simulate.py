"""Closed-loop simulation with fixed-step RK4: one run with its histories, or a batch of many cases at once.

The state is ``(x, y, chi, J)`` with ``J = ∫ a_u² dt`` integrated alongside, so the control effort is
as accurate as the trajectory. The law is never re-typed: the right-hand side
(:class:`~acvf_design.sim.loop.ClosedLoop`) calls the NumPy function generated from the law's
:class:`~acvf_design.program.Program`, and every step is :func:`~acvf_design.sim.integrators.rk4_step`.
The adaptive reference is :func:`~acvf_design.sim.reference.simulate_reference`; the result types
are in :mod:`acvf_design.sim.results`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec
from acvf_design.sim.batch import compiled_batch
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
from acvf_design.sim.model import MAX_AIRSPEED, Model
from acvf_design.sim.reference import simulate_reference
from acvf_design.sim.results import BatchResult, SimResult

#: Samples per metric-tracker update in :func:`simulate_batch`.
METRIC_BLOCK = 500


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
) -> SimResult:
    """Fly ``law`` on ``path`` from ``start = (x, y, chi)`` with RK4 and record everything.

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
        Airspeed, wind and acceleration limit (default :class:`~acvf_design.sim.model.Model`).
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

    Raises
    ------
    PathDomainError
        If the path is undefined at the start, or the run enters a region where it is undefined,
        singular, too steep or too sharply bent (:func:`~acvf_design.sim.limits.reach_regions`).
    ParameterError
        For a non-positive gain, duration or step, wind at or above airspeed, or more steps than the limit.
    """
    derivation = resolve(path, law)
    model = model or Model()
    duration_s, n_steps = check_timing(duration, dt, derivation)
    check_steps(n_steps, dt, max_steps)
    loop = ClosedLoop(derivation, model, params or {}, scalar=True)
    x0, y0, chi0 = check_start(derivation, start)
    regions = reach_regions(derivation.spec, [x0], model.airspeed + model.wind_speed, duration_s)
    state: tuple[float, ...] = (x0, y0, chi0, 0.0)
    records: dict[str, list[float]] = {key: [] for key in HISTORY_KEYS + loop.flag_keys}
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
        terms.update(t=t, x=state[0], y=state[1], chi=state[2], effort=state[3])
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
    metrics = metrics_from_history(history["t"], history["e"], history["a_u"], float(history["effort"][-1]))
    return loop.result((x0, y0, chi0), dt, history, metrics, label)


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
) -> BatchResult:
    """Fly many cases at once: ``starts`` is ``(n, 3)`` of ``(x, y, chi)``; params may be arrays of length n.

    Courses are in radians (beyond ±2π warns that degrees were probably meant); ``duration`` defaults
    to the path's ``default_duration_s`` as in :func:`simulate`. ``wind = (w_x, w_y)`` and ``airspeed``
    override the model per case. A case that leaves the path's domain stops there and is reported in
    ``failures`` (its metrics are ``None``): never NaN. ``backend``: ``"compiled"`` runs the compiled
    kernel of :mod:`acvf_design.sim.batch` (same results to 1e-12), ``"numpy"`` the loop below,
    ``"auto"`` the kernel where it can (else NumPy). ``max_steps`` limits the steps as in :func:`simulate`.
    """
    derivation = resolve(path, law)
    model = model or Model()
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
    if np.any(speed >= loop.airspeed):
        raise ParameterError("wind speed is at or above the airspeed in some cases")
    derivation.spec.check_start(starts[:, 0])
    if backend != "numpy":
        compiled = compiled_batch(derivation, loop, starts, n_steps, dt, progress, backend)
        if compiled is not None:
            return compiled
    state = [starts[:, 0].copy(), starts[:, 1].copy(), starts[:, 2].copy(), np.zeros(n)]
    alive = np.ones(n, dtype=bool)
    failures: list[str | None] = [None] * n
    tracker = MetricTracker(n, SETTLING_BAND)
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
    return BatchResult(derivation.spec.text, derivation.law.name, metrics, np.stack(state[:3], axis=1), failures)


__all__ = [
    "DEFAULT_DT",
    "FLAG_KEYS",
    "HISTORY_KEYS",
    "METRIC_BLOCK",
    "TABLE1_START",
    "BatchResult",
    "ClosedLoop",
    "SimResult",
    "simulate",
    "simulate_batch",
    "simulate_reference",
]

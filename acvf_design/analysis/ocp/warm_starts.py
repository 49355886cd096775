"""Warm starts for the NLP: every law's closed-loop run, perturbed copies of them, held-course starts and straight flight.

A law's run turns onto the path at once, so every law start begins near the optima that join the path as
early as the laws do. When the settle-by time leaves room, a much cheaper optimum can join the path later
and further along, cutting across what the laws follow. A held-course start (:func:`held_guess`) holds
the initial course for :data:`HOLD_FRACTION` of the settle-by time (whole shooting intervals), then flies
the law, with the parameters its run was flown with, from where the straight flight left it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from acvf_design.analysis.ocp.pool import bare_spec, resolve_jobs, worker_pool
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.paths import parse_path
from acvf_design.sim.model import Model, ground_speed, kinematics
from acvf_design.sim.simulate import DEFAULT_DT, SimResult

if TYPE_CHECKING:
    from acvf_design.analysis.ocp.problem import OcpProblem
    from acvf_design.paths import PathSpec


# --- the law runs --------------------------------------------------------------------------------------


@dataclass
class LawRun:
    """One law's closed-loop run used as a warm start (:func:`law_runs`).

    Parameters
    ----------
    law
        The law's registered name.
    sim
        Its run, ``None`` when the law failed.
    error
        Why it failed (``"<Exception>: message"``), ``None`` when it flew.
    simulate_time_s
        Wall time of the run (s).

    Examples
    --------
    >>> LawRun("npfg", None, "ParameterError: off the domain").sim is None
    True
    """

    law: str
    sim: SimResult | None
    error: str | None = None
    simulate_time_s: float = 0.0


def law_runs(
    path: str | PathSpec,
    start: Sequence[float],
    model: Model,
    horizon: float | None = None,
    laws: Sequence[str] | None = None,
    params: Mapping[str, Mapping[str, float]] | None = None,
    dt: float = DEFAULT_DT,
    jobs: int = 1,
) -> list[LawRun]:
    """Fly every law (default: every registered one) over the horizon; a law that fails is recorded, not raised.

    Parameters
    ----------
    path
        The path (text or parsed spec).
    start
        ``(x, y, chi)``, chi in radians.
    model
        Airspeed, wind and limits.
    horizon
        Seconds flown; ``None`` takes the path's ``default_duration_s`` (15 s for ``y = f(x)``, 30 s for a curve).
    laws
        The laws' registered names; ``None`` flies every registered law.
    params
        Per-law parameters, ``{"proposed": {"k": 0.12}}``; laws not named fly their defaults.
    dt
        RK4 step of the runs (s).
    jobs
        Processes flying laws at once (the multi-start's worker pool, :mod:`.pool`); 1 flies them here, 0 one per core;
        never more than the laws or twice the usable cores (:func:`~.pool.resolve_jobs`).
        The runs come back in the laws' order either way.

    Returns
    -------
    list of LawRun
        One run per law, in the order of ``laws``.

    Examples
    --------
    >>> from acvf_design.sim.model import Model
    >>> (run,) = law_runs("10*sin(0.05*x)", (0.0, 30.0, 0.0), Model(), horizon=2.0, laws=["proposed"])
    >>> run.law, run.sim is not None, run.error
    ('proposed', True, None)
    """
    from acvf_design.laws import law_names

    path = parse_path(path) if isinstance(path, str) else path
    if horizon is None:
        horizon = float(path.default_duration_s)
    names = list(laws) if laws is not None else law_names()
    tasks = [(path, name, tuple(start), model, dict((params or {}).get(name, {})), float(horizon), dt) for name in names]
    n_jobs = resolve_jobs(jobs, len(tasks))
    if n_jobs == 1 or len(tasks) < 2:
        return [simulate_law(*task) for task in tasks]
    pool = worker_pool(n_jobs, at_least=True)  # a multi-start's larger pool is kept for its starts
    bare = bare_spec(path)
    tasks = [(bare, *task[1:]) for task in tasks]
    runs: dict[int, LawRun] = {}
    index_of: dict[int, int] = {}
    try:
        while len(runs) < len(tasks):
            while pool.idle() and len(index_of) < n_jobs and len(runs) + len(index_of) < len(tasks):
                i = len(runs) + len(index_of)
                index_of[pool.call(simulate_law, *tasks[i])] = i
            for task_id, ok, value in pool.results():
                i = index_of.pop(task_id, None)
                if i is not None:
                    runs[i] = value if ok else LawRun(names[i], None, str(value))
    finally:
        pool.forget()
    return [runs[i] for i in range(len(tasks))]


def simulate_law(
    path: PathSpec, law: str, start: tuple[float, float, float], model: Model, params: dict[str, float], horizon: float, dt: float
) -> LawRun:
    """One law's run as a :class:`LawRun` (a failure recorded as ``"<Exception>: message"``, not raised).

    Flown on the compiled kernel with the history recorded every :data:`~acvf_design.sim.simulate.RECORD_DT`
    (a divisor of the OCP's 40 ms node spacing, so :func:`guess_from_history` reads recorded samples at the nodes);
    the metrics are the full-resolution run's. Where the kernel cannot fly it, the scalar run (every step recorded).

    Parameters
    ----------
    path
        The parsed path.
    law
        The law's registered name.
    start
        ``(x, y, chi)``, chi in radians.
    model
        Airspeed, wind and limits.
    params
        The law's parameters (the others at its defaults).
    horizon
        Seconds flown.
    dt
        RK4 step (s).

    Returns
    -------
    LawRun
        The run, or why it failed.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> from acvf_design.sim.model import Model
    >>> simulate_law(parse_path("10*sin(0.05*x)"), "no-such-law", (0.0, 30.0, 0.0), Model(), {}, 2.0, 1e-3).sim is None
    True
    """
    from acvf_design.sim.simulate import RECORD_DT, simulate

    t0 = time.perf_counter()
    try:
        sim = simulate(path, law, start, model, params, duration=horizon, dt=dt, record_dt=RECORD_DT)
    except Exception as exc:  # other engineers' laws may fail on some paths: skip them, say why
        return LawRun(law, None, f"{type(exc).__name__}: {' '.join(str(exc).split())}", time.perf_counter() - t0)
    return LawRun(law, sim, None, time.perf_counter() - t0)


# --- decision vectors from runs ------------------------------------------------------------------------


def guess_from_history(tr: Transcription, history: Mapping[str, np.ndarray]) -> np.ndarray:
    """A decision vector from a recorded run: its states at the nodes, the course rate as node differences.

    Parameters
    ----------
    tr
        The transcription whose layout the vector has.
    history
        The run's samples: ``t``, ``x``, ``y`` and ``chi`` (interpolated at the nodes).

    Returns
    -------
    numpy.ndarray
        The decision vector (:meth:`Transcription.pack`).

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.paths import parse_path
    >>> from acvf_design.sim.model import Model
    >>> tr = Transcription(parse_path("10*sin(0.05*x)"), Model(), horizon=15.0, intervals=20)
    >>> t = np.linspace(0.0, 15.0, 151)
    >>> w = guess_from_history(tr, {"t": t, "x": 10.0 * t, "y": 0.0 * t, "chi": 0.0 * t})
    >>> w.shape == (tr.n_w,)
    True
    """
    t = tr.times
    src_t = np.asarray(history["t"], dtype=float)
    states = np.vstack([np.interp(t, src_t, np.asarray(history[key], dtype=float)) for key in ("x", "y", "chi")])
    controls = np.diff(states[2]) / tr.h
    return tr.pack(states, controls)


def perturbed_guess(tr: Transcription, start: Sequence[float], base: np.ndarray, rng: np.random.Generator, scale: float) -> np.ndarray:
    """The base guess's course rate plus smooth noise (1 s moving average, ``scale`` × its RMS), rolled out.

    Parameters
    ----------
    tr
        The transcription.
    start
        ``(x, y, chi)`` the rollout starts from.
    base
        The decision vector perturbed.
    rng
        The generator the noise is drawn from.
    scale
        Noise amplitude as a fraction of the base's RMS course rate (0.1 rad/s when the base has none).

    Returns
    -------
    numpy.ndarray
        The perturbed course rates and the states they roll out to.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.paths import parse_path
    >>> from acvf_design.sim.model import Model
    >>> tr = Transcription(parse_path("10*sin(0.05*x)"), Model(), horizon=15.0, intervals=20)
    >>> base = straight_guess(tr, (0.0, 30.0, 0.0))
    >>> w = perturbed_guess(tr, (0.0, 30.0, 0.0), base, np.random.default_rng(0), 0.25)
    >>> bool(np.any(tr.unpack(w)[1] != 0.0))
    True
    """
    _, controls = tr.unpack(base)
    width = max(1, int(round(1.0 / tr.h)))
    noise = np.convolve(rng.standard_normal(tr.intervals + width - 1), np.ones(width) / width, mode="valid")
    noise /= max(float(np.std(noise)), 1e-12)
    rms = float(np.sqrt(np.mean(controls**2))) or 0.1
    perturbed = controls + scale * rms * noise
    states, _ = tr.rollout(start, perturbed)
    return tr.pack(states, perturbed)


def straight_guess(tr: Transcription, start: Sequence[float]) -> np.ndarray:
    """Straight flight from ``start`` (zero course rate), rolled out: the start when no law flew.

    Parameters
    ----------
    tr
        The transcription.
    start
        ``(x, y, chi)``, chi in radians.

    Returns
    -------
    numpy.ndarray
        The decision vector.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> from acvf_design.sim.model import Model
    >>> tr = Transcription(parse_path("10*sin(0.05*x)"), Model(), horizon=15.0, intervals=20)
    >>> states, controls = tr.unpack(straight_guess(tr, (0.0, 30.0, 0.0)))
    >>> float(states[1, -1]), float(abs(controls).max())
    (30.0, 0.0)
    """
    straight, _ = tr.rollout(start, np.zeros(tr.intervals))
    return tr.pack(straight, np.zeros(tr.intervals))


# --- held-course starts --------------------------------------------------------------------------------


#: Fraction of the settle-by time a held-course start flies straight before the law takes over.
HOLD_FRACTION = 0.25


def hold_intervals(tr: Transcription, settle_by: float, fraction: float | None = HOLD_FRACTION) -> int:
    """Shooting intervals flown straight: ``fraction`` of ``settle_by``, rounded, at most ``N - 1`` (0: no held start).

    Parameters
    ----------
    tr
        The transcription (its step ``h`` and ``N``).
    settle_by
        The settle-by time (s).
    fraction
        The fraction of ``settle_by`` held; ``None`` or 0 for none.

    Returns
    -------
    int
        The number of intervals.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> from acvf_design.sim.model import Model
    >>> tr = Transcription(parse_path("10*sin(0.05*x)"), Model(), horizon=15.0, intervals=20)
    >>> hold_intervals(tr, 8.0), hold_intervals(tr, 8.0, None)
    (3, 0)
    """
    if fraction is None or fraction <= 0 or settle_by <= 0:
        return 0
    return int(min(round(fraction * settle_by / tr.h), tr.intervals - 1))


def held_guess(tr: Transcription, problem: OcpProblem, run: LawRun, intervals: int) -> np.ndarray:
    """The decision vector of ``run``'s law flown after ``intervals`` intervals of straight flight.

    The straight part is flown at the start's course and ground speed (what the shooting model's RK4
    steps give for a zero course rate); the law flies the rest of the horizon from its end, at the run's
    step and parameters. Where the law fails from there, the guess is straight flight
    over the whole horizon (the start is still solved: it is planned under its label).

    Parameters
    ----------
    tr
        The transcription.
    problem
        The request (start, model, path).
    run
        The law's run (its law, step and parameters are flown again).
    intervals
        Intervals of straight flight (:func:`hold_intervals`).

    Returns
    -------
    numpy.ndarray
        The decision vector.

    Examples
    --------
    >>> from acvf_design.analysis.ocp.problem import OcpProblem
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=8.0, intervals=20)
    >>> tr = Transcription(problem.spec, problem.model, problem.horizon, problem.intervals)
    >>> failed = LawRun("proposed", None, "failed")  # a law that did not fly: straight flight
    >>> bool((held_guess(tr, problem, failed, 3) == straight_guess(tr, problem.start)).all())
    True
    """
    if run.sim is None or intervals < 1:
        return straight_guess(tr, problem.start)
    x0, y0, chi0 = (float(v) for v in problem.start)
    wind_x, wind_y = problem.model.wind
    x_dot, y_dot = kinematics(chi0, ground_speed(chi0, problem.model.airspeed, wind_x, wind_y), np)
    t = tr.times[: intervals + 1]
    straight = np.vstack([x0 + x_dot * t, y0 + y_dot * t, np.full_like(t, chi0)])
    t_hold = intervals * tr.h
    state = (float(straight[0, intervals]), float(straight[1, intervals]), chi0)
    sim = run.sim
    dt = float(sim.dt)
    duration = math.ceil((tr.horizon - t_hold) / dt - 1e-6) * dt  # whole steps, to the horizon or just past it
    flown = simulate_law(problem.spec, run.law, state, problem.model, dict(sim.params), duration, dt)
    if flown.sim is None:
        return straight_guess(tr, problem.start)
    history = flown.sim.history
    joined = {key: np.r_[straight[i, :intervals], np.asarray(history[key], dtype=float)] for i, key in enumerate(("x", "y", "chi"))}
    joined["t"] = np.r_[tr.times[:intervals], t_hold + np.asarray(history["t"], dtype=float)]
    return guess_from_history(tr, joined)


__all__ = [
    "HOLD_FRACTION",
    "LawRun",
    "guess_from_history",
    "held_guess",
    "hold_intervals",
    "law_runs",
    "perturbed_guess",
    "straight_guess",
]

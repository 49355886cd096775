"""Warm starts for the NLP: every law's closed-loop run, perturbed copies of them, held-course starts and straight flight.

A law's run turns onto the path at once, so every law start begins near the optima that join the path as
early as the laws do. When the settle-by time leaves room, a much cheaper optimum can join the path later
and further along, cutting across what the laws follow. A held-course start (:func:`held_guess`) holds
the initial course for :data:`HOLD_FRACTION` of the settle-by time (whole shooting intervals), then flies
the law, with the parameters its run was flown with, from where the straight flight left it.

Under a roll lag the runs fly the lagged model (wings level at the start, as the transcription's
φ(0) = d(0) = 0, and during a held course), and a run's recorded bank gives the transcription's bank
states and, inverted through the lag, its commanded banks (:func:`lag_controls`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from acvf_design.analysis.ocp.pool import bare_spec, resolve_jobs, worker_pool
from acvf_design.analysis.ocp.transcription import UNLIMITED_BANK, Transcription
from acvf_design.paths import parse_path
from acvf_design.sim.metrics import SETTLING_BAND, metrics_from_history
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
    band: float = SETTLING_BAND,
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
    band
        Half-width of the settling band the runs' metrics are measured with (m; :func:`simulate_law`).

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
    tasks = [(path, name, tuple(start), model, dict((params or {}).get(name, {})), float(horizon), dt, float(band)) for name in names]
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
    path: PathSpec,
    law: str,
    start: tuple[float, float, float],
    model: Model,
    params: dict[str, float],
    horizon: float,
    dt: float,
    band: float = SETTLING_BAND,
) -> LawRun:
    """One law's run as a :class:`LawRun` (a failure recorded as ``"<Exception>: message"``, not raised).

    Flown on the compiled kernel with the history recorded every :data:`~acvf_design.sim.simulate.RECORD_DT`
    (a divisor of the OCP's 40 ms node spacing, so :func:`guess_from_history` reads recorded samples at the nodes);
    the metrics are the full-resolution run's. Where the kernel cannot fly it, the scalar run (every step recorded).
    With a ``band`` other than :data:`~acvf_design.sim.metrics.SETTLING_BAND` every step is recorded and the
    metrics are measured again from the history with that band.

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
    band
        Half-width of the settling band of the run's metrics (m).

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
    import dataclasses

    from acvf_design.sim.simulate import RECORD_DT, simulate

    t0 = time.perf_counter()
    other_band = band != SETTLING_BAND
    try:
        sim = simulate(path, law, start, model, params, duration=horizon, dt=dt, record_dt=None if other_band else RECORD_DT)
    except Exception as exc:  # other engineers' laws may fail on some paths: skip them, say why
        return LawRun(law, None, f"{type(exc).__name__}: {' '.join(str(exc).split())}", time.perf_counter() - t0)
    if other_band:
        h, m = sim.history, sim.metrics
        again = metrics_from_history(h["t"], h["e"], h["a_u"], m.control_effort, band)
        sim = dataclasses.replace(sim, metrics=dataclasses.replace(m, **{k: getattr(again, k) for k in _BAND_METRICS}))
    return LawRun(law, sim, None, time.perf_counter() - t0)


#: The metrics that depend on the settling band (measured again for another band).
_BAND_METRICS = ("settled", "settling_time_s", "rms_error_after_settling_m")


# --- decision vectors from runs ------------------------------------------------------------------------


def guess_from_history(tr: Transcription, history: Mapping[str, np.ndarray]) -> np.ndarray:
    """A decision vector from a recorded run: its states at the nodes, the course rate as node differences.

    Under a roll lag the bank ``phi`` of the history is the fourth state and the controls are the commanded
    banks that carry it from node to node (:func:`lag_controls`, which also gives the delay's state).

    Parameters
    ----------
    tr
        The transcription whose layout the vector has.
    history
        The run's samples: ``t``, ``x``, ``y`` and ``chi`` (interpolated at the nodes), and ``phi`` under a roll lag.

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
    if tr.lagged:
        phi = np.interp(t, src_t, np.asarray(history["phi"], dtype=float))
        phi[0] = 0.0  # wings level at the start, as the simulator starts
        roll_states, controls = lag_controls(tr, phi)
        return tr.pack(np.vstack([states, roll_states]), controls)
    controls = np.diff(states[2]) / tr.h
    return tr.pack(states, controls)


def lag_controls(tr: Transcription, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The roll states and controls that carry the bank through ``phi`` at the nodes, within the bounds (a warm start).

    The lag's exact solution over an interval, φ_{k+1} = v + (φ_k − v) e^{−h/τ}, is solved for the
    target v, which is clipped to the bank bound and, with a rate limit, to φ_k ± τ p_max. Without a
    delay the command is v. With a roll delay the command leads v by T_d (φ_c(t_k) = v(t_k + T_d)), the
    Padé state is its exact first-order response from d(0) = 0, and the second control is the fraction
    λ ∈ [0, 1] of the way from the bank to the delayed target 2d − φ_c nearest v (the transcription's
    relaxation). The states need not meet the shooting defects: IPOPT closes them.

    Parameters
    ----------
    tr
        A transcription with a roll lag.
    phi
        The bank at the nodes, ``(N+1,)`` (rad).

    Returns
    -------
    tuple of numpy.ndarray
        The roll states ``(n_x - 3, N+1)`` (``phi``, and ``d`` with a delay) and the controls (``(N,)``, or
        ``(2, N)`` rows ``(phi_c, lam)`` with a delay).

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.paths import parse_path
    >>> from acvf_design.sim.model import Model
    >>> tr = Transcription(parse_path("10*sin(0.05*x)"), Model(roll_tau=0.5), horizon=15.0, intervals=20)
    >>> phi = 0.3 * (1 - np.exp(-tr.times / 0.5))  # the lag's response to a held 0.3 rad command
    >>> roll, controls = lag_controls(tr, phi)
    >>> roll.shape, bool(np.allclose(controls, 0.3))
    ((1, 21), True)
    """
    model = tr.model
    tau = model.roll_tau
    phi = np.asarray(phi, dtype=float)
    decay = math.exp(-tr.h / tau)
    bound = model.bank_limit if model.bank_limit is not None else UNLIMITED_BANK
    target = np.clip((phi[1:] - decay * phi[:-1]) / (1.0 - decay), -bound, bound)
    if model.roll_rate_limit is not None:
        reach = tau * model.roll_rate_limit
        target = np.clip(target, phi[:-1] - reach, phi[:-1] + reach)
    if not tr.delayed:
        return phi.reshape(1, -1), target
    t = tr.times[:-1]
    command = np.clip(np.interp(t + model.roll_delay, t, target), -bound, bound)
    pade = math.exp(-2.0 * tr.h / model.roll_delay)
    d = np.zeros_like(phi)
    for k in range(tr.intervals):
        d[k + 1] = command[k] + (d[k] - command[k]) * pade
    gap = 2.0 * d[:-1] - command - phi[:-1]  # from the bank to the delayed target
    wide = np.abs(gap) > 1e-9
    lam = np.clip(np.divide(target - phi[:-1], gap, out=np.ones_like(gap), where=wide), 0.0, 1.0)
    return np.vstack([phi, d]), np.vstack([command, lam])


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
    command = controls if tr.n_u == 1 else controls[0]
    rms = float(np.sqrt(np.mean(command**2))) or 0.1
    perturbed = controls + scale * rms * noise
    if tr.lagged:  # commanded banks, kept within the bank bound (a delay's second row, lam, is not perturbed)
        bound = tr.model.bank_limit if tr.model.bank_limit is not None else UNLIMITED_BANK
        perturbed = np.clip(command + scale * rms * noise, -bound, bound)
        if tr.n_u > 1:
            perturbed = np.vstack([perturbed, controls[1:]])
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
    zeros = np.zeros((tr.n_u, tr.intervals)) if tr.n_u > 1 else np.zeros(tr.intervals)
    straight, _ = tr.rollout(start, zeros)
    return tr.pack(straight, zeros)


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
    if tr.lagged:  # wings level while the course is held; the law's run starts wings level too
        joined["phi"] = np.r_[np.zeros(intervals), np.asarray(history["phi"], dtype=float)]
    return guess_from_history(tr, joined)


__all__ = [
    "HOLD_FRACTION",
    "LawRun",
    "guess_from_history",
    "held_guess",
    "hold_intervals",
    "lag_controls",
    "law_runs",
    "perturbed_guess",
    "straight_guess",
]

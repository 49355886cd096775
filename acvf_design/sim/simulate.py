"""Closed-loop simulation: a batched fixed-step RK4 over many cases at once, fed by the generated law.

The state is ``(x, y, chi, J)`` with ``J = ∫ a_u² dt`` integrated alongside, so the control effort is
as accurate as the trajectory. The law is never re-typed: the right-hand side calls the NumPy
function generated from the law's :class:`~acvf_design.program.Program`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.codegen.numpy_backend import load_program
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths.language import PathSpec
from acvf_design.sim.metrics import SETTLING_BAND, Metrics, MetricTracker, metrics_from_history
from acvf_design.sim.model import Model, course_rate, ground_speed, kinematics

#: Default integration step (s): 1 ms, converged to < 1 ms in settling time and < 0.1 % in effort.
DEFAULT_DT = 1e-3

#: Samples per metric-tracker update in :func:`simulate_batch`.
METRIC_BLOCK = 500

#: The paper's Table I start: (-100 m, -20 m, 90°).
TABLE1_START = (-100.0, -20.0, math.pi / 2)

#: Arrays recorded at every step of a single run.
HISTORY_KEYS = ("t", "x", "y", "chi", "v_g", "e", "chi_t", "chi_d", "chi_tilde", "chi_c", "chi_dot", "a_u", "effort")
#: Outputs of curve programs also recorded when the law returns them (course-hold guard, projection state and flags).
FLAG_KEYS = ("guard", "w_star", "evolute", "reseeded", "jump")


def _check_timing(duration: float, dt: float) -> int:
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be positive, got {duration:g} s")
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"step must be positive, got {dt:g} s")
    if dt > duration:
        raise ParameterError(f"step {dt:g} s is longer than the duration {duration:g} s")
    steps = duration / dt
    n = int(round(steps))
    if abs(steps - n) > 1e-6 * max(1.0, steps):
        raise ParameterError(f"duration {duration:g} s is not a whole number of steps of {dt:g} s")
    return n


@dataclass
class ClosedLoop:
    """The closed-loop right-hand side of one law on one path, for arrays of cases.

    Parameters
    ----------
    derivation
        The derived law (its program is loaded as generated NumPy code).
    model
        Airspeed, wind and acceleration limit; ``wind_x``/``wind_y``/``airspeed`` may be overridden
        per case by arrays in :meth:`rhs`.
    params
        Law parameters (scalars or arrays of the batch size), checked against the law.
    """

    derivation: Derivation
    model: Model
    params: Mapping[str, Any]
    scalar: bool = False
    guidance: Callable[..., dict[str, np.ndarray]] = field(init=False, repr=False)
    #: Caller-owned state of a stateful program (parametric curves: the last accepted ``w_star``).
    w_prev: Any = field(init=False, default=None, repr=False)

    def __post_init__(self) -> None:
        self.xp = math if self.scalar else np
        self.guidance = load_program(self.derivation.program, module="math" if self.scalar else "numpy")
        self.stateful = "w_prev" in {s.name for s in self.derivation.program.inputs}
        self.flag_keys = tuple(key for key in FLAG_KEYS if key in self.derivation.program.outputs)
        wx, wy = self.model.wind
        self.params = _check_params(self.derivation, self.params, wind=(wx, wy))
        self.wind_x, self.wind_y, self.airspeed = wx, wy, self.model.airspeed

    def rhs(self, x: Any, y: Any, chi: Any) -> tuple[tuple[Any, ...], dict[str, Any]]:
        """``((ẋ, ẏ, χ̇, J̇), terms)`` at the given states; terms include ``v_g``, ``chi_dot`` and ``a_u``.

        With ``scalar=True`` the states are floats and a math domain error raises ``ValueError``.
        """
        xp = self.xp
        v_g = ground_speed(chi, self.airspeed, self.wind_x, self.wind_y, xp)
        state = (self.state_input(x, y),) if self.stateful else ()
        terms = dict(self.guidance(x, y, chi, v_g, *state, **self.params))
        chi_dot = course_rate(chi, terms["chi_c"], self.params["alpha"], v_g, self.model.a_max, xp)
        x_dot, y_dot = kinematics(chi, v_g, xp)
        a_u = v_g * chi_dot
        terms.update(v_g=v_g, chi_dot=chi_dot, a_u=a_u)
        return (x_dot, y_dot, chi_dot, a_u * a_u), terms

    def state_input(self, x: Any, y: Any) -> Any:
        """``w_prev`` of a stateful program; on first use, seeded by a dense global search (caller side)."""
        if self.w_prev is None:
            from acvf_design.geometry.parametric import closest_parameter

            self.w_prev = closest_parameter(self.derivation.spec, x, y)
        return self.w_prev

    def accept(self, terms: Mapping[str, Any]) -> None:
        """Carry the caller-owned state: calls after an accepted step warm-start from its ``w_star``."""
        if self.stateful:
            self.w_prev = terms["w_star"]


#: Law parameters that are a wind estimate; unless given they are set to the true wind (a perfect estimate).
WIND_ESTIMATE_PARAMS = ("w_x", "w_y")


def _check_params(derivation: Derivation, params: Mapping[str, Any] | None, wind: tuple[Any, Any] | None = None) -> dict[str, Any]:
    """Defaults overridden by ``params``; arrays allowed (each element checked).

    A law that takes a wind estimate (parameters ``w_x``, ``w_y``, e.g. NPFG) gets ``wind`` (the model's
    true wind) where they are not given.
    """
    program = derivation.program
    given = dict(params or {})
    if wind is not None:
        for name, value in zip(WIND_ESTIMATE_PARAMS, wind, strict=True):
            if name in program.param_names and name not in given:
                given[name] = value
    unknown = set(given) - set(program.param_names)
    if unknown:
        raise ParameterError(
            f"law {derivation.law.name!r} has no parameter(s) {', '.join(sorted(unknown))}; it takes {', '.join(program.param_names)}"
        )
    resolved: dict[str, Any] = {}
    for p in program.params:
        value = given.get(p.name, p.default)
        array = np.asarray(value, dtype=float)
        if array.ndim == 0:
            resolved[p.name] = p.check(float(array))
        else:
            for item in np.unique(array):
                p.check(float(item))
            resolved[p.name] = array
    return resolved


@dataclass
class SimResult:
    """One closed-loop run: its configuration, time histories and metrics.

    Attributes
    ----------
    history
        Arrays keyed by :data:`HISTORY_KEYS` (and the :data:`FLAG_KEYS` the law returns), one sample per
        step (including t = 0).
    metrics
        The run's :class:`~acvf_design.sim.metrics.Metrics`.
    """

    path: str
    law: str
    params: dict[str, float]
    model: Model
    start: tuple[float, float, float]
    dt: float
    history: dict[str, np.ndarray]
    metrics: Metrics
    label: str = ""

    def __getattr__(self, name: str) -> np.ndarray:
        history = self.__dict__.get("history", {})
        if name in history:
            return history[name]
        raise AttributeError(name)

    def to_dict(self, include_history: bool = False) -> dict[str, Any]:
        """JSON-ready summary (histories only when asked)."""
        wx, wy = self.model.wind
        out: dict[str, Any] = {
            "path": self.path,
            "law": self.law,
            "label": self.label or self.law,
            "params": self.params,
            "airspeed": self.model.airspeed,
            "wind": {
                "speed": self.model.wind_speed,
                "direction_deg": round(math.degrees(self.model.wind_direction), 9),
                "w_x": wx,
                "w_y": wy,
            },
            "a_max": self.model.a_max,
            "start": {"x": self.start[0], "y": self.start[1], "chi_deg": round(math.degrees(self.start[2]), 9)},
            "dt": self.dt,
            **self.metrics.to_dict(),
        }
        if include_history:
            out["history"] = {key: value.tolist() for key, value in self.history.items()}
        return out

    def plot(self, axes: Any = None, label: str | None = None, zoom: tuple[float, float] | None = (-0.5, 0.5)) -> Any:
        """Draw the four panels of the paper's Figs. 3-5; returns the figure.

        Panels: (a) trajectory over the path, (b) course, (c) tracking error with a zoomed inset,
        (d) lateral acceleration. Pass the ``axes`` of an earlier call to overlay runs.
        """
        from acvf_design.sim.plotting import plot_runs

        return plot_runs([self], axes=axes, labels=[label or self.label or self.law], zoom=zoom)


@dataclass
class BatchResult:
    """Many closed-loop runs of one law: metrics per case and the final states (no histories)."""

    path: str
    law: str
    metrics: list[Metrics | None]
    final_state: np.ndarray
    failures: list[str | None]

    @property
    def settled_fraction(self) -> float:
        """Fraction of cases that settled within the horizon (failed cases count as not settled)."""
        return float(np.mean([m is not None and m.settled for m in self.metrics]))


def _resolve(path: PathSpec | str | Derivation, law: Law | str) -> Derivation:
    if isinstance(path, Derivation):
        return path
    return derive(path, law)


def _check_start(derivation: Derivation, x0: np.ndarray) -> None:
    spec = derivation.spec
    if spec.kind == "explicit":
        spec.evaluate(x0)


def simulate(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    start: Sequence[float] = TABLE1_START,
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    duration: float = 15.0,
    dt: float = DEFAULT_DT,
    label: str = "",
) -> SimResult:
    """Fly ``law`` on ``path`` from ``start = (x, y, chi)`` (chi in radians) with RK4 and record everything.

    Raises
    ------
    PathDomainError
        If the path is undefined at the start or where the vehicle flies.
    ParameterError
        For a non-positive gain, duration or step, or wind at or above airspeed.
    """
    derivation = _resolve(path, law)
    model = model or Model()
    n_steps = _check_timing(duration, dt)
    loop = ClosedLoop(derivation, model, params or {}, scalar=True)
    x0, y0, chi0 = (float(v) for v in start)
    if not all(math.isfinite(v) for v in (x0, y0, chi0)):
        raise ParameterError("start must be three finite numbers x, y, chi")
    _check_start(derivation, np.array([x0]))
    state = (x0, y0, chi0, 0.0)
    records: dict[str, list[float]] = {key: [] for key in HISTORY_KEYS + loop.flag_keys}
    half = 0.5 * dt
    for i in range(n_steps + 1):
        t = i * dt
        try:
            k1, terms = loop.rhs(*state[:3])
            loop.accept(terms)
            terms.update(t=t, x=state[0], y=state[1], chi=state[2], effort=state[3])
            for key, values in records.items():
                values.append(terms[key])
            if i == n_steps:
                break
            x, y, chi, effort = state
            k2, _ = loop.rhs(x + half * k1[0], y + half * k1[1], chi + half * k1[2])
            k3, _ = loop.rhs(x + half * k2[0], y + half * k2[1], chi + half * k2[2])
            k4, _ = loop.rhs(x + dt * k3[0], y + dt * k3[1], chi + dt * k3[2])
        except (ValueError, ZeroDivisionError, OverflowError):
            _raise_undefined(derivation, state, t)
        state = tuple(s + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True))
        if not all(math.isfinite(v) for v in state):
            _raise_undefined(derivation, state, t + dt)
    history = {key: np.asarray(values, dtype=float) for key, values in records.items()}
    _check_finite(derivation, history)
    metrics = metrics_from_history(history["t"], history["e"], history["a_u"], float(history["effort"][-1]))
    return _result(derivation, loop, (x0, y0, chi0), dt, history, metrics, label)


def _result(
    derivation: Derivation,
    loop: ClosedLoop,
    start: tuple[float, float, float],
    dt: float,
    history: dict[str, np.ndarray],
    metrics: Metrics,
    label: str,
) -> SimResult:
    """The :class:`SimResult` of a single run of ``loop`` (fixed-step or reference)."""
    return SimResult(
        path=derivation.spec.text,
        law=derivation.law.name,
        params={k: float(v) for k, v in loop.params.items()},
        model=loop.model,
        start=start,
        dt=dt,
        history=history,
        metrics=metrics,
        label=label,
    )


def _raise_undefined(derivation: Derivation, state: Sequence[float], t: float) -> None:
    raise PathDomainError(
        f"law {derivation.law.name!r} on path '{derivation.spec.text}' is undefined or not finite "
        f"at x = {state[0]:g}, y = {state[1]:g} (t = {t:g} s)"
    )


def _check_finite(derivation: Derivation, history: Mapping[str, np.ndarray]) -> None:
    bad = ~np.ones_like(history["t"], dtype=bool)
    for key in ("x", "y", "e", "chi_c", "a_u"):
        bad |= ~np.isfinite(history[key])
    if np.any(bad):
        i = int(np.argmax(bad))
        _raise_undefined(derivation, (history["x"][i], history["y"][i]), float(history["t"][i]))


def simulate_batch(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    starts: np.ndarray | Sequence[Sequence[float]] = (TABLE1_START,),
    model: Model | None = None,
    params: Mapping[str, Any] | None = None,
    duration: float = 15.0,
    dt: float = DEFAULT_DT,
    wind: tuple[np.ndarray, np.ndarray] | None = None,
    airspeed: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: str = "auto",
) -> BatchResult:
    """Fly many cases at once: ``starts`` is ``(n, 3)`` of ``(x, y, chi)``; params may be arrays of length n.

    ``wind = (w_x, w_y)`` and ``airspeed`` override the model per case. A case that leaves the path's
    domain stops there and is reported in ``failures`` (its metrics are ``None``): never NaN.
    ``backend``: ``"compiled"`` runs the compiled kernel of :mod:`acvf_design.sim.batch` (same results
    to 1e-12), ``"numpy"`` the loop below, ``"auto"`` the kernel where it can (else NumPy).
    """
    derivation = _resolve(path, law)
    model = model or Model()
    n_steps = _check_timing(duration, dt)
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    if starts.ndim != 2 or starts.shape[1] != 3 or not np.all(np.isfinite(starts)):
        raise ParameterError("starts must be an (n, 3) array of finite x, y, chi")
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
    speed = np.hypot(loop.wind_x, loop.wind_y)
    if np.any(speed >= loop.airspeed):
        raise ParameterError("wind speed is at or above the airspeed in some cases")
    if derivation.spec.kind == "explicit":
        _check_start(derivation, starts[:, 0])
    if backend != "numpy":
        from acvf_design.sim.batch import compiled_batch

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
        k1, terms = loop.rhs(*state[:3])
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
        k2, _ = loop.rhs(*(s + 0.5 * dt * k for s, k in zip(state[:3], k1[:3], strict=True)))
        k3, _ = loop.rhs(*(s + 0.5 * dt * k for s, k in zip(state[:3], k2[:3], strict=True)))
        k4, _ = loop.rhs(*(s + dt * k for s, k in zip(state[:3], k3[:3], strict=True)))
        new_state = [s + dt / 6.0 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)]
        state = [np.where(alive, new, old) for new, old in zip(new_state, state, strict=True)]
        if progress is not None and (i % report_every == 0):
            progress(i, n_steps)
    results = tracker.results(state[3])
    metrics: list[Metrics | None] = [m if alive[j] else None for j, m in enumerate(results)]
    return BatchResult(derivation.spec.text, derivation.law.name, metrics, np.stack(state[:3], axis=1), failures)


#: Right-hand-side evaluations :func:`simulate_reference` may spend (base + per simulated second) before it
#: reports a stall (the step shrinking without end near a singularity of the law or the path).
REFERENCE_EVALUATIONS_BASE = 20_000
REFERENCE_EVALUATIONS_PER_S = 2_000


class _Undefined(Exception):
    """Raised inside the adaptive integrator's right-hand side where the law is undefined."""

    def __init__(self, state: Sequence[float], t: float) -> None:
        super().__init__()
        self.state, self.t = state, t


class _Stalled(_Undefined):
    """Raised inside the adaptive integrator's right-hand side when the evaluation budget is spent."""


def simulate_reference(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    start: Sequence[float] = TABLE1_START,
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    duration: float = 15.0,
    *,
    sample_dt: float = DEFAULT_DT,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    label: str = "",
) -> SimResult:
    """The same closed loop integrated adaptively by :func:`scipy.integrate.solve_ivp` (the convergence reference).

    The right-hand side is :meth:`ClosedLoop.rhs`, exactly as in :func:`simulate`; the state carries the
    effort ``J = ∫ a_u² dt``. Histories are sampled every ``sample_dt`` from the dense output, and the
    settling time is refined to the integrator's accuracy by root-finding ``|e(t)| = band`` on the dense
    output between the last outside sample and the next.

    Meant for smooth laws (the sat laws are continuous with a kink, which the step control handles); the
    discontinuous ``sign`` laws chatter and have no converged reference.

    Raises
    ------
    PathDomainError
        If the law is undefined where the vehicle flies.
    ParameterError
        For bad timing, gains, wind or start.
    """
    import dataclasses

    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    derivation = _resolve(path, law)
    model = model or Model()
    n_samples = _check_timing(duration, sample_dt)
    loop = ClosedLoop(derivation, model, params or {}, scalar=True)
    x0, y0, chi0 = (float(v) for v in start)
    if not all(math.isfinite(v) for v in (x0, y0, chi0)):
        raise ParameterError("start must be three finite numbers x, y, chi")
    _check_start(derivation, np.array([x0]))

    budget = int(REFERENCE_EVALUATIONS_BASE + REFERENCE_EVALUATIONS_PER_S * duration)
    calls = [0]

    def fun(t: float, s: np.ndarray) -> list[float]:
        calls[0] += 1
        if calls[0] > budget:
            raise _Stalled(s, t)
        try:
            deriv, _ = loop.rhs(float(s[0]), float(s[1]), float(s[2]))
        except (ValueError, ZeroDivisionError, OverflowError):
            raise _Undefined(s, t) from None
        if not all(math.isfinite(v) for v in deriv):
            raise _Undefined(s, t)
        return list(deriv)

    times = np.linspace(0.0, duration, n_samples + 1)
    try:
        sol = solve_ivp(fun, (0.0, duration), [x0, y0, chi0, 0.0], method=method, rtol=rtol, atol=atol, t_eval=times, dense_output=True)
    except _Stalled as exc:
        raise PathDomainError(
            f"adaptive integration of law {derivation.law.name!r} on path '{derivation.spec.text}' stalled at "
            f"x = {exc.state[0]:g}, y = {exc.state[1]:g} (t = {exc.t:g} s) after {budget} evaluations: "
            "the law or the path is singular near there"
        ) from None
    except _Undefined as exc:
        _raise_undefined(derivation, exc.state, exc.t)
    if not sol.success:
        raise PathDomainError(f"adaptive integration of law {derivation.law.name!r} failed: {sol.message}")
    records: dict[str, list[float]] = {key: [] for key in HISTORY_KEYS}
    for j, t in enumerate(sol.t):
        x, y, chi, effort = (float(v) for v in sol.y[:, j])
        _, terms = loop.rhs(x, y, chi)
        terms.update(t=float(t), x=x, y=y, chi=chi, effort=effort)
        for key in HISTORY_KEYS:
            records[key].append(terms[key])
    history = {key: np.asarray(values, dtype=float) for key, values in records.items()}
    _check_finite(derivation, history)
    metrics = metrics_from_history(history["t"], history["e"], history["a_u"], float(history["effort"][-1]))
    if metrics.settled and metrics.settling_time_s is not None and metrics.settling_time_s > 0:
        outside = np.flatnonzero(np.abs(history["e"]) > SETTLING_BAND)
        i = int(outside[-1])

        def excess(t: float) -> float:
            state = sol.sol(t)
            return abs(loop.rhs(float(state[0]), float(state[1]), float(state[2]))[1]["e"]) - SETTLING_BAND

        settle = brentq(excess, float(history["t"][i]), float(history["t"][i + 1]), xtol=1e-13, rtol=4 * np.finfo(float).eps)
        metrics = dataclasses.replace(metrics, settling_time_s=float(settle))
    return _result(derivation, loop, (x0, y0, chi0), sample_dt, history, metrics, label)

"""The convergence reference: the closed loop integrated adaptively by :func:`scipy.integrate.solve_ivp`.

Same right-hand side as the fixed-step simulator (:meth:`~acvf_design.sim.loop.ClosedLoop.rhs`), same
checks and the same :class:`~acvf_design.sim.results.SimResult`; only the integrator differs, so the
two agreeing measures the fixed step's error.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from acvf_design.errors import PathDomainError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec
from acvf_design.sim.limits import check_steps, reach_regions
from acvf_design.sim.loop import DEFAULT_DT, HISTORY_KEYS, TABLE1_START, ClosedLoop, check_start, check_timing, resolve
from acvf_design.sim.metrics import SETTLING_BAND, metrics_from_history
from acvf_design.sim.model import Model, start_heading
from acvf_design.sim.results import SimResult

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


class _Entered(_Undefined):
    """Raised inside the adaptive integrator's right-hand side when the run enters a region the path cannot be flown in."""

    def __init__(self, state: Sequence[float], t: float, message: str) -> None:
        super().__init__(state, t)
        self.message = message


def simulate_reference(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    start: Sequence[float] = TABLE1_START,
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    duration: float | None = None,
    *,
    sample_dt: float = DEFAULT_DT,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    label: str = "",
) -> SimResult:
    """The same closed loop integrated adaptively by :func:`scipy.integrate.solve_ivp` (the convergence reference).

    The right-hand side is :meth:`ClosedLoop.rhs`, exactly as in :func:`simulate`; the state carries the
    effort ``J = ∫ a_u² dt``; ``start`` and ``duration`` are as there (radians; the path's default
    horizon). Histories are sampled every ``sample_dt`` from the dense output, and the
    settling time is refined to the integrator's accuracy by root-finding ``|e(t)| = band`` on the dense
    output between the last outside sample and the next.

    Meant for smooth laws (the sat laws are continuous with a kink, which the step control handles); the
    discontinuous ``sign`` laws chatter and have no converged reference.

    Parameters
    ----------
    path
        A parsed path, path text or a :class:`~acvf_design.laws.derive.Derivation` (then ``law`` is ignored).
    law
        A law or its registered name.
    start
        ``(x, y, chi)``: metres, metres, radians.
    model
        Airspeed, wind, limits and roll dynamics (default :class:`~acvf_design.sim.model.Model`); with a roll
        lag the state adds the bank (and the delay's state), wings level at the start.
    params
        Law parameters overriding the law's defaults.
    duration
        Simulated time (s); default the path's ``default_duration_s``.
    sample_dt
        Spacing of the recorded history (s).
    method
        The :func:`scipy.integrate.solve_ivp` method.
    rtol, atol
        Its relative and absolute tolerances.
    label
        Legend label of the run.

    Returns
    -------
    SimResult
        The run sampled every ``sample_dt``; its ``engine`` is ``"reference (<method>)"``.

    Raises
    ------
    PathDomainError
        If the path is undefined within reach of the start, or the law where the vehicle flies.
    ParameterError
        For bad timing, gains, wind or start, or more samples than the step limit.

    Examples
    --------
    >>> import math
    >>> ref = simulate_reference("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), duration=0.5, sample_dt=0.01)
    >>> ref.engine, ref.history["t"].size
    ('reference (DOP853)', 51)
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    derivation = resolve(path, law)
    model = model or Model()
    duration, n_samples = check_timing(duration, sample_dt, derivation)
    check_steps(n_samples, sample_dt)
    loop = ClosedLoop(derivation, model, params or {}, scalar=True)
    x0, y0, chi0 = check_start(derivation, start)
    angle0 = start_heading(chi0, loop.airspeed, loop.wind_x, loop.wind_y) if loop.heading else chi0
    regions = reach_regions(derivation.spec, [x0], model.airspeed + model.wind_speed, duration)

    lagged = model.lagged

    def banks(s: Any) -> tuple[float, ...]:
        """The bank states (φ, d) of a lagged run's state vector; none without a lag."""
        return (float(s[4]), float(s[5])) if lagged else ()

    budget = int(REFERENCE_EVALUATIONS_BASE + REFERENCE_EVALUATIONS_PER_S * duration)
    calls = [0]
    last_x = [x0]

    def fun(t: float, s: np.ndarray) -> list[float]:
        calls[0] += 1
        if calls[0] > budget:
            raise _Stalled(s, t)
        if regions:
            # consecutive evaluations lie within one step of each other: their segments cover the trajectory
            message = regions.crossed(last_x[0], float(s[0]))
            last_x[0] = float(s[0])
            if message is not None:
                raise _Entered(s, t, message)
        try:
            deriv, _ = loop.rhs(*(float(v) for v in s[:3]), *banks(s))
        except (ValueError, ZeroDivisionError, OverflowError):
            raise _Undefined(s, t) from None
        if not all(math.isfinite(v) for v in deriv):
            raise _Undefined(s, t)
        return list(deriv)

    times = np.linspace(0.0, duration, n_samples + 1)
    try:
        sol = solve_ivp(fun, (0.0, duration), [x0, y0, angle0, 0.0] + [0.0] * (2 if lagged else 0), method=method, rtol=rtol, atol=atol, t_eval=times, dense_output=True)
    except _Entered as exc:
        raise PathDomainError(f"run stopped at x = {exc.state[0]:g} (t = {exc.t:g} s): {exc.message}") from None
    except _Stalled as exc:
        raise PathDomainError(
            f"adaptive integration of law {derivation.law.name!r} on path '{derivation.spec.text}' stalled at "
            f"x = {exc.state[0]:g}, y = {exc.state[1]:g} (t = {exc.t:g} s) after {budget} evaluations: "
            "the law or the path is singular near there"
        ) from None
    except _Undefined as exc:
        loop.raise_undefined(exc.state, exc.t)
    if not sol.success:
        raise PathDomainError(f"adaptive integration of law {derivation.law.name!r} failed: {sol.message}")
    records: dict[str, list[float]] = {key: [] for key in HISTORY_KEYS}
    for j, t in enumerate(sol.t):
        x, y, chi, effort = (float(v) for v in sol.y[:4, j])
        _, terms = loop.rhs(x, y, chi, *banks(sol.y[:, j]))
        terms.update(t=float(t), x=x, y=y, effort=effort)
        if not loop.heading:  # the heading form's terms hold the course already (the state is the heading)
            terms["chi"] = chi
        for key in HISTORY_KEYS:
            records[key].append(terms[key])
    history = {key: np.asarray(values, dtype=float) for key, values in records.items()}
    loop.check_finite(history)
    metrics = metrics_from_history(history["t"], history["e"], history["a_u"], float(history["effort"][-1]))
    if metrics.settled and metrics.settling_time_s is not None and metrics.settling_time_s > 0:
        outside = np.flatnonzero(np.abs(history["e"]) > SETTLING_BAND)
        i = int(outside[-1])

        def excess(t: float) -> float:
            state = sol.sol(t)
            return abs(loop.rhs(float(state[0]), float(state[1]), float(state[2]), *banks(state))[1]["e"]) - SETTLING_BAND

        settle = brentq(excess, float(history["t"][i]), float(history["t"][i + 1]), xtol=1e-13, rtol=4 * np.finfo(float).eps)
        metrics = dataclasses.replace(metrics, settling_time_s=float(settle))
    return loop.result((x0, y0, chi0), sample_dt, history, metrics, label, engine=f"reference ({method})")


__all__ = ["REFERENCE_EVALUATIONS_BASE", "REFERENCE_EVALUATIONS_PER_S", "simulate_reference"]

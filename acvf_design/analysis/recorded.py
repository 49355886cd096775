"""Single runs on the compiled batched kernel: metrics alone, or histories recorded every few steps.

The scalar simulator (:func:`acvf_design.sim.simulate.simulate`) steps a run in Python, 0.3-2 s for 15 s
at 1 ms. The compiled kernel (:mod:`acvf_design.sim.batch`) flies the same RK4 closed loop to ~1e-12 in
a few milliseconds but keeps only the final state and the online metrics. Here:

- :func:`fly_metrics` takes a run's metrics (full-resolution: settling, effort, peaks) from one kernel run;
- :func:`fly_recorded` also records the history every ``record_dt`` seconds: one kernel run stops at
  those steps and keeps the state ``(x, y, chi, J)`` there (:meth:`~acvf_design.sim.batch.BatchKernel.run`'s
  ``record_at``), and the recorded terms (e, χ_c, a_u, ...)
  are evaluated at those states by one vectorised RK4 step of :class:`~acvf_design.sim.loop.ClosedLoop`
  over all samples at once: the same values the scalar run records at those samples (a_u and χ̇ as the
  step's RK4 averages, the last sample's at the state itself). A stateful law (a parametric curve's) is
  evaluated there from the closest-point parameter ``w`` the kernel carried to that sample (its fifth
  recorded column), as the scalar run's warm start.

Either falls back to the scalar simulator where the kernel cannot fly the run exactly as it would: no
compiler, a law or model the kernel does not run (a roll lag), a path with
regions the run could reach where it is undefined, or a run that fails (the scalar run then raises the
one-line error it always raised).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from acvf_design.codegen.compiler import CompilerUnavailable
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec
from acvf_design.sim.batch import BatchKernel, batch_kernel, check_model_supported
from acvf_design.sim.closed_loop import A_MAX, AIRSPEED, BANK_LIMIT, WIND_X, WIND_Y, Unsupported, check_supported
from acvf_design.sim.limits import check_steps, reach_regions
from acvf_design.sim.loop import DEFAULT_DT, HISTORY_KEYS, TABLE1_START, ClosedLoop, check_start, check_timing, resolve
from acvf_design.sim.metrics import Metrics
from acvf_design.sim.model import Model
from acvf_design.sim.results import SimResult
from acvf_design.sim.simulate import simulate, simulate_batch

#: Default spacing of a recorded history (s): a few samples per pixel of a report figure, and a divisor
#: of the OCP's 40 ms node spacing (so a warm start from it reads recorded samples, not interpolations).
RECORD_DT = 0.02


class _Setup:
    """A run the kernel can fly exactly as the scalar simulator would (else :meth:`make` gives ``None``)."""

    def __init__(self, derivation: Derivation, model: Model, params: Mapping[str, float], start: tuple[float, float, float]) -> None:
        self.derivation, self.model, self.start = derivation, model, start
        self.loop = ClosedLoop(derivation, model, dict(params))
        self.kernel: BatchKernel = batch_kernel(derivation, limited=model.a_max is not None, bank_limited=model.bank_limit is not None)
        values: dict[str, Any] = dict(self.loop.params)
        values[WIND_X.name], values[WIND_Y.name], values[AIRSPEED.name] = self.loop.wind_x, self.loop.wind_y, self.loop.airspeed
        if model.a_max is not None:
            values[A_MAX.name] = model.a_max
        if model.bank_limit is not None:
            values[BANK_LIMIT.name] = model.bank_limit
        self.values = values

    @classmethod
    def make(
        cls, derivation: Derivation, model: Model, params: Mapping[str, float], start: Sequence[float], duration_s: float
    ) -> _Setup | None:
        x0, y0, chi0 = check_start(derivation, start)
        try:
            check_supported(derivation, allow_state=True)
            loop = ClosedLoop(derivation, model, dict(params))
            check_model_supported(loop)
            if reach_regions(derivation.spec, [x0], model.airspeed + model.wind_speed, duration_s):
                return None
            return cls(derivation, model, params, (x0, y0, chi0))
        except (Unsupported, CompilerUnavailable):
            return None

    def record(self, steps: np.ndarray, n_steps: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
        """``(states (m, 3), effort (m,), w (m,) or None)`` at step indices ``steps`` of one kernel run; ``None`` if it failed.

        ``w`` is a stateful law's carried parameter at each sample (``None`` for a pure function of the state).
        """
        out = self.kernel.run(np.array([self.start]), self.values, n_steps, dt, threads=1, record_at=steps)
        if out["alive"][0] == 0.0 or out.recorded is None:
            return None
        rec = out.recorded[:, 0, :]
        w = rec[:, 4].copy() if rec.shape[1] > 4 else None
        return rec[:, :3].copy(), rec[:, 3].copy(), w

    def metrics(self, n_steps: int, dt: float) -> Metrics | None:
        batch = simulate_batch(
            self.derivation, starts=[self.start], model=self.model, params=self.loop.params, duration=n_steps * dt, dt=dt, backend="compiled"
        )
        return batch.metrics[0]

    def params(self) -> dict[str, float]:
        return {k: float(v) for k, v in self.loop.params.items()}


def _setup(
    path: PathSpec | str | Derivation, law: Law | str, start: Sequence[float], model: Model | None, params: Mapping[str, float] | None,
    duration: float | None, dt: float,
) -> tuple[Derivation, Model, float, int, _Setup | None]:
    derivation = resolve(path, law)
    model = model or Model()
    duration_s, n_steps = check_timing(duration, dt, derivation)
    check_steps(n_steps, dt)  # the scalar run's limit, so a run refused there is refused here too
    return derivation, model, duration_s, n_steps, _Setup.make(derivation, model, params or {}, start, duration_s)


def fly_metrics(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    start: Sequence[float] = TABLE1_START,
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    duration: float | None = None,
    dt: float = DEFAULT_DT,
) -> tuple[Metrics, dict[str, float]]:
    """``(metrics, parameters as flown)`` of one run, as :func:`~acvf_design.sim.simulate.simulate` gives them (to ~1e-12).

    Raises what :func:`~acvf_design.sim.simulate.simulate` raises for the same run.
    """
    derivation, model, _, n_steps, setup = _setup(path, law, start, model, params, duration, dt)
    if setup is not None:
        metrics = setup.metrics(n_steps, dt)
        if metrics is not None:
            return metrics, setup.params()
    result = simulate(derivation, start=start, model=model, params=params, duration=duration, dt=dt)
    return result.metrics, dict(result.params)


def sample_steps(n_steps: int, stride: int, extra: Sequence[int] = ()) -> np.ndarray:
    """Step indices recorded: every ``stride``-th, the last one, and ``extra`` (sorted, unique)."""
    marks = set(range(0, n_steps + 1, max(1, stride))) | {n_steps} | {int(i) for i in extra if 0 <= int(i) <= n_steps}
    return np.array(sorted(marks), dtype=int)


def fly_recorded(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    start: Sequence[float] = TABLE1_START,
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    duration: float | None = None,
    dt: float = DEFAULT_DT,
    label: str = "",
    record_dt: float = RECORD_DT,
    extra_steps: Sequence[int] = (),
) -> SimResult:
    """:func:`~acvf_design.sim.simulate.simulate`'s run with the history recorded every ``record_dt`` s (and at ``extra_steps``).

    The metrics are the full-resolution run's; ``SimResult.dt`` is the RK4 step, the history's spacing is
    ``record_dt`` (rounded to whole steps), with the two steps around the settling time recorded too. Where the kernel cannot fly the run the scalar run is returned
    (every step recorded).
    """
    derivation, model, _, n_steps, setup = _setup(path, law, start, model, params, duration, dt)
    if setup is not None:
        metrics = setup.metrics(n_steps, dt)
        stride = max(1, int(round(record_dt / dt)))
        extra = list(extra_steps)
        if metrics is not None and metrics.settling_time_s is not None:  # the steps around it: read at t_s, the history is the every-step one
            extra += [math.floor(metrics.settling_time_s / dt), math.ceil(metrics.settling_time_s / dt)]
        history = _history(setup, sample_steps(n_steps, stride, extra), n_steps, dt) if metrics is not None else None
        if history is not None:
            return setup.loop.result(setup.start, dt, history, metrics, label)
    return simulate(derivation, start=start, model=model, params=params, duration=duration, dt=dt, label=label)


def _history(setup: _Setup, steps: np.ndarray, n_steps: int, dt: float) -> dict[str, np.ndarray] | None:
    recorded = setup.record(steps, n_steps, dt)
    if recorded is None:
        return None
    states, effort, w = recorded
    return recorded_terms(setup.loop, states, effort, steps, dt, last_is_final=True, w=w)


def recorded_terms(
    loop: ClosedLoop,
    states: np.ndarray,
    effort: np.ndarray,
    steps: np.ndarray,
    dt: float,
    last_is_final: bool,
    w: np.ndarray | None = None,
) -> dict[str, np.ndarray] | None:
    """The history of the scalar run at ``states`` (``(m, 3)``, at step indices ``steps``), every key it records.

    A stateful law needs ``w`` (``(m,)``): the carried ``w_prev`` at each of those samples (the kernel's
    recorded fifth column).
    """
    m = states.shape[0]
    x, y, chi = states[:, 0].copy(), states[:, 1].copy(), states[:, 2].copy()
    n_stepped = m - 1 if last_is_final else m
    vec = ClosedLoop(loop.derivation, loop.model, loop.params)
    if vec.stateful and (w is None or np.shape(w) != (m,)):
        raise ValueError(f"a stateful law's recorded terms need its carried w at each of the {m} samples")
    columns: dict[str, np.ndarray] = {}
    keys = HISTORY_KEYS + vec.flag_keys
    parts = []
    if n_stepped:
        if vec.stateful:
            vec.w_prev = np.array(w[:n_stepped], dtype=float)
        _, terms = vec.step((x[:n_stepped], y[:n_stepped], chi[:n_stepped], effort[:n_stepped]), dt)
        parts.append((terms, n_stepped))
    if last_is_final:
        if vec.stateful:
            vec.w_prev = np.array(w[-1:], dtype=float)
        _, terms = vec.rhs(x[-1:], y[-1:], chi[-1:])
        parts.append((terms, 1))
    for key in keys:
        if key in ("t", "x", "y", "chi", "effort"):
            continue
        columns[key] = np.concatenate([np.broadcast_to(np.asarray(terms[key], dtype=float), (n,)) for terms, n in parts])
    columns.update(t=steps * dt, x=x, y=y, chi=chi, effort=effort)
    history = {key: np.asarray(columns[key], dtype=float) for key in keys}
    if not all(np.all(np.isfinite(history[key])) for key in ("x", "y", "e", "chi_c", "a_u")):
        return None
    return history


__all__ = ["RECORD_DT", "fly_metrics", "fly_recorded", "recorded_terms", "sample_steps"]

"""What a set of gains costs: every candidate flown on every scenario of the set in ONE batch, then scored.

A candidate's cost on one scenario (start x wind) is its control effort ∫a_u² dt (plus
``weight_settling`` x settling time, when asked) if it is *feasible* there — settled (|e| <= 0.2 m from
then to the end of the horizon) by ``settle_by`` less a small margin, with its bank never beyond the
limit — and ``PENALTY x (1 + violation)`` otherwise. The violation is a continuous measure (how late it
settles, how far off the path it ends, how far beyond the bank limit it goes, each relative), so every
feasible candidate beats every infeasible one and among infeasible ones the optimiser is pulled toward
feasibility (a penalty form of Deb's feasibility rules that a population method can rank). The costs of
the scenarios are combined by their worst (``robust="worst"``) or their mean.

The bank of a run is the batch metric ``peak_bank_deg`` where the model reports it; otherwise it is
bounded from the peak lateral acceleration, φ <= atan(peak|a_u| / (g cos(χ − ψ)_min)) with
cos(χ − ψ)_min = sqrt(v_a² − v_w²)/v_a, an upper bound (so "within the limit" is never overstated).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError
from acvf_design.laws.derive import Derivation
from acvf_design.sim.metrics import SETTLING_BAND, Metrics
from acvf_design.sim.model import GRAVITY, Model

#: Cost of an infeasible scenario is PENALTY x (1 + violation); any feasible effort is capped below it.
PENALTY = 1.0e6
#: Tolerance of the bank constraint (radians; see :class:`TuneProblem`).
BANK_TOLERANCE = math.radians(0.01)
#: Ways of combining the scenarios' costs.
ROBUST = ("worst", "mean")


@dataclass(frozen=True)
class TuneCase:
    """One scenario of the set: a start and a steady wind.

    Parameters
    ----------
    start
        ``(x, y, chi)``, chi in radians.
    wind_speed
        Wind speed (m/s).
    wind_direction
        The direction the wind blows toward (radians from +x).

    Examples
    --------
    >>> TuneCase((0.0, 30.0, 0.0), 5.0, 0.0).wind
    (5.0, 0.0)
    """

    start: tuple[float, float, float]
    wind_speed: float
    wind_direction: float

    @property
    def wind(self) -> tuple[float, float]:
        """(w_x, w_y) in m/s."""
        return self.wind_speed * math.cos(self.wind_direction), self.wind_speed * math.sin(self.wind_direction)

    def model(self, base: Model) -> Model:
        """``base`` (airspeed and limits) with this case's wind.

        Parameters
        ----------
        base
            The model whose airspeed and limits are kept.

        Returns
        -------
        Model
            ``base`` in this case's wind.
        """
        return dataclasses.replace(base, wind_speed=self.wind_speed, wind_direction=self.wind_direction)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (degrees, as on the command line)."""
        x, y, chi = self.start
        return {
            "start": {"x": x, "y": y, "chi_deg": round(math.degrees(chi), 9)},
            "wind": {"speed": self.wind_speed, "direction_deg": round(math.degrees(self.wind_direction), 9)},
        }


def scenario_set(starts: Sequence[Sequence[float]], winds: Sequence[tuple[float, float]]) -> list[TuneCase]:
    """Every start with every wind.

    Parameters
    ----------
    starts
        ``(x, y, chi)`` starts, chi in radians.
    winds
        ``(speed, direction)`` winds, m/s and radians toward.

    Returns
    -------
    list of TuneCase
        Start by start, each with every wind.

    Raises
    ------
    ParameterError
        Without a start or a wind.

    Examples
    --------
    >>> len(scenario_set([(0.0, 30.0, 0.0), (0.0, -30.0, 0.0)], [(0.0, 0.0), (5.0, 3.14)]))
    4
    """
    if not starts or not winds:
        raise ParameterError("a scenario set needs at least one start and one wind")
    return [TuneCase(tuple(float(v) for v in s), float(w[0]), float(w[1])) for s in starts for w in winds]  # type: ignore[arg-type]


@dataclass
class TuneProblem:
    """What is tuned and what a candidate must do.

    Parameters
    ----------
    derivation
        The law derived on the path.
    cases
        The scenario set.
    model
        Airspeed and the vehicle's limits (``bank_limit``, ``roll_tau``, ``a_max``); each case sets the wind.
    settle_by
        A feasible run settles (|e| <= ``band`` to the end of the horizon) by this time (s).
    bank_limit
        A feasible run never banks beyond this (radians); ``None``: no bank constraint.
    duration
        Horizon of the runs (s).
    dt
        RK4 step of the runs (s).
    robust
        ``"worst"`` or ``"mean"`` over the scenarios.
    weight_settling
        Cost per second of settling time added to the effort (m²/s⁴; 0: effort only).
    settle_margin
        The settling constraint is ``t_s <= settle_by - settle_margin`` (s): room for the change of step
        between tuning and the check at the simulator's step; ``settle_by`` must be above it.
    bank_tolerance
        The bank constraint is ``peak <= bank_limit + bank_tolerance`` (radians): the recorded bank is that of
        the RK4 step's average course rate, which can pass a limit every stage keeps by ~1e-3 degrees.
    fixed_params
        Law parameters held at these values in every run (not tuned).
    band
        Half-width of the settling band, m (default 0.2 m, the paper's; with a roll lag 1 m is reachable
        where 0.2 m often is not).
    backend
        Batch backend; empty (the default) picks it on construction (:func:`batch_backend`).

    Raises
    ------
    ParameterError
        For an unknown ``robust``, a settle-by outside the horizon or at or below the margin, a bank limit
        outside (0, 90) degrees, a negative weight or margin, or a wind at or above the airspeed.

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> cases = scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)])
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), cases, Model(10.0), settle_by=8.0,
    ...                       bank_limit=None, duration=10.0, dt=2e-3)
    >>> problem.backend in ("compiled", "numpy")
    True
    """

    derivation: Derivation
    cases: list[TuneCase]
    model: Model
    settle_by: float
    bank_limit: float | None
    duration: float
    dt: float
    robust: str = "worst"
    weight_settling: float = 0.0
    settle_margin: float = 0.0
    bank_tolerance: float = BANK_TOLERANCE
    fixed_params: dict[str, float] = field(default_factory=dict)
    band: float = SETTLING_BAND
    #: Batch backend: ``"compiled"`` where the law can run on the compiled kernel (set on construction), else ``"numpy"``.
    backend: str = field(default="", repr=False)

    def __post_init__(self) -> None:
        if not self.backend:
            self.backend = batch_backend(self.derivation)
        if self.robust not in ROBUST:
            raise ParameterError(f"--robust must be one of {', '.join(ROBUST)}, got {self.robust!r}")
        if not (math.isfinite(self.settle_by) and 0 < self.settle_by <= self.duration):
            raise ParameterError(f"settle-by time must be in (0, {self.duration:g}] s (the horizon), got {self.settle_by:g}")
        if self.bank_limit is not None and not (0 < self.bank_limit < math.pi / 2):
            raise ParameterError(f"bank limit must be between 0 and 90 degrees, got {math.degrees(self.bank_limit):g}")
        if not (math.isfinite(self.settle_margin) and self.settle_margin >= 0):
            raise ParameterError(f"settling margin must be non-negative, got {self.settle_margin:g} s")
        if self.settle_by <= self.settle_margin:
            raise ParameterError(
                f"settle-by {self.settle_by:g} s is at or below the settling margin of {self.settle_margin:g} s (room for the change "
                f"from the tuning step to the check step); the smallest settle-by allowed is just above {self.settle_margin:g} s"
            )
        if not (math.isfinite(self.band) and self.band > 0):
            raise ParameterError(f"settling band must be a positive number of metres, got {self.band:g}")
        if not (math.isfinite(self.weight_settling) and self.weight_settling >= 0):
            raise ParameterError(f"settling-time weight must be non-negative, got {self.weight_settling:g}")
        for case in self.cases:  # each wind as the model flies it (from the airspeed up: the heading form, with a bank limit)
            case.model(self.model)


@dataclass
class Evaluation:
    """Metrics of ``m`` candidates on ``s`` scenarios (arrays of shape ``(m, s)``) and their costs (shape ``(m,)``).

    Made by :func:`evaluate`. A run that failed has NaN metrics (and ``False`` for ``settled``).

    Attributes
    ----------
    settled
        Whether each run settled within the horizon (bool).
    settling_time
        Settling time of each run (s; NaN where it did not settle).
    effort
        Control effort ∫a_u² dt of each run (m²/s³).
    peak_accel
        Peak |a_u| of each run (m/s²).
    peak_bank
        Peak bank of each run (rad): the model's, or the upper bound from ``peak_accel``
        (:func:`peak_bank`).
    final_error
        |e| at the end of each run (m).
    feasible
        Whether each run meets the settle-by time and the bank limit (``violation <= 0``).
    violation
        The relative constraint violation of each run (0 where feasible; see the module docstring).
    scenario_cost
        Cost of each run: effort (plus the settling-time term) where feasible, else
        ``PENALTY x (1 + violation)``.
    cost
        Each candidate's cost, its scenario costs combined by their worst or their mean (``(m,)``).
    bank_source
        Where the banks come from: ``"model"``, ``"bound from peak |a_u|"``, or ``"none"`` when no run
        was flown.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> cases = scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)])
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), cases, Model(10.0), settle_by=8.0,
    ...                       bank_limit=None, duration=10.0, dt=2e-3)
    >>> result = evaluate(problem, {"k": np.array([0.1, 0.2])})
    >>> result.effort.shape, result.cost.shape, bool(np.all(result.violation >= 0))
    ((2, 1), (2,), True)
    """

    settled: np.ndarray
    settling_time: np.ndarray
    effort: np.ndarray
    peak_accel: np.ndarray
    peak_bank: np.ndarray
    final_error: np.ndarray
    feasible: np.ndarray
    violation: np.ndarray
    scenario_cost: np.ndarray
    cost: np.ndarray
    bank_source: str


def batch_backend(derivation: Derivation) -> str:
    """``"compiled"`` where the compiled batched kernel can run the law (a stateless program), else ``"numpy"``.

    A tuning batch is small (a population, a few scenarios), so ``"auto"`` would often stay on NumPy; the kernel is
    built once (cached on disk) and pays for itself within the first generation.

    Parameters
    ----------
    derivation
        The law derived on the path.

    Returns
    -------
    str
        ``"compiled"`` or ``"numpy"``.

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> batch_backend(derive("10*sin(0.05*x)", "proposed"))
    'compiled'
    """
    from acvf_design.sim.closed_loop import Unsupported, check_supported

    try:
        check_supported(derivation)
    except Unsupported:
        return "numpy"
    return "compiled"


def run_batch(derivation: Derivation, backend: str, **kwargs: Any) -> Any:
    """:func:`~acvf_design.sim.simulate.simulate_batch` on ``backend``; NumPy (with the usual one-line warning) where no compiler is found.

    Parameters
    ----------
    derivation
        The law derived on the path.
    backend
        ``"compiled"`` or ``"numpy"`` (:func:`batch_backend`).
    **kwargs
        :func:`~acvf_design.sim.simulate.simulate_batch`'s other arguments.

    Returns
    -------
    BatchResult
        The batch's metrics, failures and final states.

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> batch = run_batch(derive("10*sin(0.05*x)", "proposed"), "compiled", starts=[(0.0, 30.0, 0.0)], model=Model(),
    ...                   duration=1.0, dt=1e-3)
    >>> len(batch.metrics)
    1
    """
    from acvf_design.codegen.compiler import CompilerUnavailable, warn_fallback
    from acvf_design.sim.simulate import simulate_batch

    try:
        return simulate_batch(derivation, backend=backend, **kwargs)
    except CompilerUnavailable as exc:
        warn_fallback(str(exc))
        return simulate_batch(derivation, backend="numpy", **kwargs)


def peak_bank(metrics: Metrics, case: TuneCase, airspeed: float) -> tuple[float, str]:
    """Peak bank of a run (radians) and where it comes from (``"model"`` or ``"bound from peak |a_u|"``).

    Parameters
    ----------
    metrics
        The run's metrics.
    case
        Its scenario (the wind bounds the crab angle where the bank is bounded from ``peak_accel``).
    airspeed
        The airspeed (m/s).

    Returns
    -------
    tuple of (float, str)
        The bank and its source.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> bank, source = peak_bank(SimpleNamespace(peak_bank_deg=30.0), TuneCase((0.0, 0.0, 0.0), 0.0, 0.0), 10.0)
    >>> round(bank, 4), source
    (0.5236, 'model')
    """
    reported = getattr(metrics, "peak_bank_deg", None)
    if reported is not None:
        return math.radians(float(reported)), "model"
    cos_min = math.sqrt(airspeed**2 - case.wind_speed**2) / airspeed
    return math.atan(metrics.peak_accel / (GRAVITY * cos_min)), "bound from peak |a_u|"


def simulate_candidates(problem: TuneProblem, gains: dict[str, np.ndarray], progress: Any = None) -> list[list[Metrics | None]]:
    """Fly ``m`` candidates on every case, as one batch of ``m x s`` runs.

    Parameters
    ----------
    problem
        The tuning problem.
    gains
        ``{name: array of m}``, the candidates' gains.
    progress
        Passed to the batch (a callback of finished runs), or ``None``.

    Returns
    -------
    list of list of Metrics or None
        Per candidate, the metrics on each case (``None`` where a run failed).

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> cases = scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)])
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), cases, Model(10.0), settle_by=8.0,
    ...                       bank_limit=None, duration=10.0, dt=2e-3)
    >>> runs = simulate_candidates(problem, {"k": np.array([0.1, 0.2])})
    >>> len(runs), len(runs[0])
    (2, 1)
    """
    s = len(problem.cases)
    m = int(np.size(next(iter(gains.values()))))
    params: dict[str, Any] = {name: np.repeat(np.asarray(values, dtype=float).reshape(m), s) for name, values in gains.items()}
    for name, value in problem.fixed_params.items():
        params.setdefault(name, value)
    starts = np.tile(np.array([c.start for c in problem.cases], dtype=float), (m, 1))
    winds = np.array([c.wind for c in problem.cases], dtype=float)
    wind = (np.tile(winds[:, 0], m), np.tile(winds[:, 1], m))
    batch = run_batch(
        problem.derivation,
        problem.backend,
        starts=starts,
        model=problem.model,
        params=params,
        duration=problem.duration,
        dt=problem.dt,
        wind=wind,
        progress=progress,
        band=problem.band,
    )
    return [batch.metrics[i * s : (i + 1) * s] for i in range(m)]


def evaluate(problem: TuneProblem, gains: dict[str, np.ndarray]) -> Evaluation:
    """Fly and score ``m`` candidates (see the module docstring).

    Parameters
    ----------
    problem
        The tuning problem.
    gains
        ``{name: array of m}``, the candidates' gains.

    Returns
    -------
    Evaluation
        The metrics of every run and each candidate's cost.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> cases = scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)])
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), cases, Model(10.0), settle_by=8.0,
    ...                       bank_limit=None, duration=10.0, dt=2e-3)
    >>> result = evaluate(problem, {"k": np.array([0.1, 0.2])})
    >>> result.cost.shape, result.settled.shape
    ((2,), (2, 1))
    """
    runs = simulate_candidates(problem, gains)
    m, s = len(runs), len(problem.cases)
    shape = (m, s)
    settled = np.zeros(shape, dtype=bool)
    t_s, effort, peak_a, bank, final = (np.full(shape, np.nan) for _ in range(5))
    source = "none"
    for i, row in enumerate(runs):
        for j, metrics in enumerate(row):
            if metrics is None:
                continue
            settled[i, j] = metrics.settled
            t_s[i, j] = metrics.settling_time_s if metrics.settled and metrics.settling_time_s is not None else np.nan
            effort[i, j] = metrics.control_effort
            peak_a[i, j] = metrics.peak_accel
            final[i, j] = abs(metrics.final_error_m)
            bank[i, j], source = peak_bank(metrics, problem.cases[j], problem.model.airspeed)
    violation = _violation(problem, settled, t_s, bank, final, failed=np.isnan(effort))
    feasible = violation <= 0.0
    capped = np.minimum(np.nan_to_num(effort, nan=PENALTY), 0.5 * PENALTY)
    feasible_cost = capped + problem.weight_settling * np.nan_to_num(t_s, nan=problem.duration)
    scenario_cost = np.where(feasible, feasible_cost, PENALTY * (1.0 + violation))
    cost = scenario_cost.max(axis=1) if problem.robust == "worst" else scenario_cost.mean(axis=1)
    return Evaluation(settled, t_s, effort, peak_a, bank, final, feasible, violation, scenario_cost, cost, source)


def _violation(
    problem: TuneProblem, settled: np.ndarray, t_s: np.ndarray, bank: np.ndarray, final: np.ndarray, failed: np.ndarray
) -> np.ndarray:
    """Relative constraint violation per run (0 where feasible): lateness, final error when unsettled, bank excess."""
    target = problem.settle_by - problem.settle_margin
    late = np.where(settled, np.maximum(np.nan_to_num(t_s, nan=0.0) - target, 0.0) / target, 0.0)
    unsettled = np.where(settled, 0.0, 1.0 + (problem.duration - target) / target + np.log1p(np.nan_to_num(final, nan=1e6) / problem.band))
    over = np.zeros_like(late)
    if problem.bank_limit is not None:
        limit = problem.bank_limit + problem.bank_tolerance
        over = np.maximum(np.nan_to_num(bank, nan=math.pi / 2) - limit, 0.0) / limit
    return np.where(failed, 100.0, late + unsettled + over)


__all__ = [
    "BANK_TOLERANCE",
    "PENALTY",
    "ROBUST",
    "Evaluation",
    "TuneCase",
    "TuneProblem",
    "batch_backend",
    "evaluate",
    "peak_bank",
    "run_batch",
    "scenario_set",
    "simulate_candidates",
]

"""Monte Carlo convergence: many initial conditions flown at once through the batched simulator.

Starts are drawn with a scrambled Sobol sequence over a box in (position along the path x, tracking
error e, course chi), placed at ``y = f(x) - e``.

**One law** (:func:`monte_carlo`): every case is flown with :func:`acvf_design.sim.simulate.simulate_batch`
and the result is the fraction settled by the horizon, the settling-time distribution and the worst case
(the last to settle, or one that never did).

**Every law** (:func:`monte_carlo_laws`): the starts are drawn once and every law flies every start in
every wind of the set, one batch per law. Each start that has not settled by the horizon is flown again
to ``extend`` times the horizon and classified from numbers, not prose:

- ``slow``: it settles within the extended horizon (the time is kept; the run is flown on from its state at the horizon);
- ``limit cycle``: e still crosses zero at least twice in the last third of the extended run with an
  amplitude that does not decay (the largest |e| of the later half of those samples is at least half that of the earlier half);
- ``steady offset``: |e| ends outside the band without crossing zero and without decaying (ratio > 0.8);
- ``diverging``: the envelope grows by more than 1.5x;
- ``converging``: none of these (|e| still decays at the end of the extended run);
- ``failed``: the run left the path's domain or was not finite.

The last four classes are read from e sampled at :data:`TAIL_SAMPLES` times over the last third of the
extended run (batched runs ending at each time), for at most ``histories`` starts per law and wind (the
rest are ``unclassified``, and so are the unsettled runs in a wind at or above the airspeed: their state is
the heading, which their final course does not give back, so they are not flown on). Beside each start the result keeps what may explain it: the start's |e| and
course error, and the along-track ground speed (ground speed along the path's tangent at the start) — the
slow tails of the vector-field laws decay like exp(−k v_g t) near the path, so a strong headwind
(v_g → v_a − v_w) can make them slow without making them unstable.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.sobol import sobol_box
from acvf_design.errors import AcvfError, ParameterError
from acvf_design.fileio import jsonable
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths import PathSpec
from acvf_design.sim.model import Model, ground_speed

# --- one law -------------------------------------------------------------------------------------------


#: Quantiles of the settling time reported.
QUANTILES = (0.0, 0.5, 0.9, 0.99, 1.0)


@dataclass
class MonteCarloResult:
    """Convergence of many closed-loop runs from random starts.

    Attributes
    ----------
    n
        Number of cases.
    duration, dt
        Horizon and RK4 step (s).
    seed
        Seed of the Sobol scrambling of the starts.
    box
        The sampled box: ``x`` and ``e`` (m), ``chi_deg`` (deg).
    starts
        ``(n, 3)`` array of ``(x, y, chi)`` starts (chi in radians).
    settling_times
        Settling time of each case in seconds, NaN where it did not settle (never serialised as NaN).
    efforts, peaks, final_errors
        Control effort, peak acceleration (m/s²) and final |e| (m) of each case, NaN for a failed run.
    failures
        Why each case failed (None where it ran), empty when none failed.

    Examples
    --------
    >>> import numpy as np
    >>> result = MonteCarloResult(2, 30.0, 1e-3, 0, {}, np.zeros((2, 3)), np.array([4.0, np.nan]), np.ones(2), np.ones(2),
    ...                           np.array([0.0, 5.0]))
    >>> result.settled_fraction, result.worst_index()
    (0.5, 1)
    """

    n: int
    duration: float
    dt: float
    seed: int
    box: dict[str, list[float]]
    starts: np.ndarray
    settling_times: np.ndarray
    efforts: np.ndarray
    peaks: np.ndarray
    final_errors: np.ndarray
    failures: list[str | None] = field(default_factory=list)

    def __repr__(self) -> str:
        return f"MonteCarloResult({int(np.sum(self.settled))} of {self.n} settled within {self.duration:g} s, seed {self.seed})"

    @property
    def settled(self) -> np.ndarray:
        """Boolean mask of the cases that settled by the horizon."""
        return np.isfinite(self.settling_times)

    @property
    def settled_fraction(self) -> float:
        """Fraction of cases settled by the horizon (failed cases count as not settled)."""
        return float(np.mean(self.settled)) if self.n else 0.0

    def worst_index(self) -> int:
        """Index of the worst case: the unsettled one with the largest final |e| (a failed run first), else the slowest."""
        unsettled = np.flatnonzero(~self.settled)
        if unsettled.size:
            final = np.where(np.isfinite(self.final_errors[unsettled]), np.abs(self.final_errors[unsettled]), np.inf)
            return int(unsettled[int(np.argmax(final))])
        return int(np.argmax(self.settling_times))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: fraction settled, settling-time quantiles and histogram, the worst case."""
        times = self.settling_times[self.settled]
        quantiles = {f"p{round(q * 100):d}": float(np.quantile(times, q)) for q in QUANTILES} if times.size else None
        if times.size:
            counts, edges = np.histogram(times, bins=min(20, max(1, times.size)))
            histogram = {"edges_s": [float(v) for v in edges], "counts": [int(c) for c in counts]}
        else:
            histogram = None
        worst = None
        if self.n:
            i = self.worst_index()
            x, y, chi = (float(v) for v in self.starts[i])
            worst = {
                "index": i,
                "start": {"x": x, "y": y, "chi": chi, "chi_deg": math.degrees(chi)},
                "settled": bool(self.settled[i]),
                "settling_time_s": float(self.settling_times[i]) if self.settled[i] else None,
                "control_effort": _finite_or_none(self.efforts[i]),
                "peak_accel": _finite_or_none(self.peaks[i]),
                "final_error_m": _finite_or_none(self.final_errors[i]),
                "failure": self.failures[i] if self.failures else None,
            }
        return jsonable(
            {
                "cases": self.n,
                "duration_s": self.duration,
                "dt": self.dt,
                "seed": self.seed,
                "design": "scrambled Sobol over (x, e, chi), y = f(x) - e",
                "box": self.box,
                "settled": int(np.sum(self.settled)),
                "settled_fraction": self.settled_fraction,
                "failed": int(sum(1 for f in self.failures if f)),
                "settling_time_quantiles_s": quantiles,
                "settling_time_mean_s": float(np.mean(times)) if times.size else None,
                "settling_time_histogram": histogram,
                "worst": worst,
            }
        )

    def plot(self, ax: Any = None) -> Any:
        """Histogram of the settling times (s) of the settled cases; draws on ``ax`` (new figure when None), backend untouched.

        Parameters
        ----------
        ax
            Axes to draw on; a new figure when ``None``.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5.0, 3.5))
        times = self.settling_times[self.settled]
        if times.size:
            ax.hist(times, bins=min(20, max(1, times.size)), color="tab:blue")
        ax.set_xlabel("settling time (s)")
        ax.set_ylabel("cases")
        ax.set_title(f"{int(np.sum(self.settled))} of {self.n} starts settled within {self.duration:g} s", fontsize="small")
        return ax


def _finite_or_none(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def monte_carlo(
    derivation: Derivation,
    params: Mapping[str, float],
    model: Model,
    box: Any,
    n: int = 64,
    duration: float = 30.0,
    dt: float = 1e-3,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> MonteCarloResult:
    """Fly ``n`` starts drawn over ``box`` and collect convergence.

    Parameters
    ----------
    derivation
        The derived law on the path (explicit paths only: starts are placed at ``y = f(x) - e``).
    params
        Law parameters (extra keys such as ``mu`` are ignored).
    model
        Airspeed, wind and limits.
    box
        The sampled box: an object with ``x``, ``e`` (m) and ``chi`` (radians) ranges
        (:class:`~acvf_design.analysis.boxes.Box`).
    n
        Number of starts (>= 1).
    duration
        Horizon of every run (s).
    dt
        RK4 step (s).
    seed
        Seed of the Sobol scrambling.
    progress
        Called with ``(done, total)`` runs as the batch goes, or ``None``.

    Returns
    -------
    MonteCarloResult
        Each start's settling time, effort, peak acceleration and final error.

    Raises
    ------
    ParameterError
        For ``n < 1`` or a non-integer ``n``.

    Examples
    --------
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> box = Box((0.0, 50.0), (-20.0, 20.0), (-1.0, 1.0))
    >>> result = monte_carlo(derive("10*sin(0.05*x)", "proposed"), {}, Model(), box, n=4, duration=5.0)
    >>> result.n, result.starts.shape
    (4, (4, 3))
    """
    from acvf_design.sim.simulate import simulate_batch

    if int(n) != n or n < 1:
        raise ParameterError(f"Monte Carlo needs at least one case, got {n!r}")
    n = int(n)
    points = sobol_box(n, [tuple(box.x), tuple(box.e), tuple(box.chi)], seed)
    f = derivation.spec.evaluate(points[:, 0])["f"]
    starts = np.column_stack([points[:, 0], f - points[:, 1], points[:, 2]])
    law_params = {k: v for k, v in params.items() if k in derivation.program.param_names}
    batch = simulate_batch(derivation, starts=starts, model=model, params=law_params, duration=duration, dt=dt, progress=progress)
    times = np.array([m.settling_time_s if (m is not None and m.settled) else np.nan for m in batch.metrics], dtype=float)
    efforts = np.array([m.control_effort if m is not None else np.nan for m in batch.metrics], dtype=float)
    peaks = np.array([m.peak_accel if m is not None else np.nan for m in batch.metrics], dtype=float)
    finals = np.array([m.final_error_m if m is not None else np.nan for m in batch.metrics], dtype=float)
    return MonteCarloResult(
        n=n,
        duration=float(duration),
        dt=float(dt),
        seed=int(seed),
        box={"x": list(box.x), "e": list(box.e), "chi_deg": [math.degrees(c) for c in box.chi]},
        starts=starts,
        settling_times=times,
        efforts=efforts,
        peaks=peaks,
        final_errors=finals,
        failures=list(batch.failures),
    )


# --- every law, in every wind --------------------------------------------------------------------------


#: Failure classes of :func:`monte_carlo_laws` (see the module docstring), in the order they are reported.
CLASSES = ("slow", "converging", "limit cycle", "steady offset", "diverging", "failed", "unclassified")


@dataclass(frozen=True)
class WindCase:
    """A steady wind.

    Parameters
    ----------
    speed
        Wind speed (m/s).
    direction
        The direction it blows toward (radians from +x).

    Examples
    --------
    >>> import math
    >>> WindCase(8.0, math.pi).label
    '8 m/s toward 180°'
    """

    speed: float
    direction: float

    @property
    def label(self) -> str:
        """E.g. ``"8 m/s toward 180°"``."""
        return f"{self.speed:g} m/s toward {math.degrees(self.direction):g}°" if self.speed else "no wind"

    @property
    def components(self) -> tuple[float, float]:
        """(w_x, w_y) in m/s."""
        return self.speed * math.cos(self.direction), self.speed * math.sin(self.direction)


@dataclass
class LawWindRun:
    """One law in one wind over every start: arrays of length n (NaN where a value does not exist).

    Parameters
    ----------
    law
        The law's registered name.
    wind
        The wind.
    settling_times
        Settling time of each start (s), NaN where it did not settle by the horizon.
    efforts
        Control effort of each start (m²/s³).
    final_errors
        Final |e| (m).
    peak_bank_deg
        Peak bank (degrees), where the model reports it.
    saturation
        Fraction of the run at the bank limit, where the model reports it.
    extended_times
        Settling time within the extended horizon of the starts unsettled at the horizon (s).
    classes
        The class of each unsettled start (:data:`CLASSES`), ``None`` for a settled one.
    failures
        Why each failed run failed, ``None`` where it ran.

    Examples
    --------
    >>> import numpy as np
    >>> nan = np.array([np.nan])
    >>> run = LawWindRun("proposed", WindCase(0.0, 0.0), nan, nan, nan, nan, nan, nan, ["slow"], [None])
    >>> run.class_counts()
    {'slow': 1}
    """

    law: str
    wind: WindCase
    settling_times: np.ndarray
    efforts: np.ndarray
    final_errors: np.ndarray
    peak_bank_deg: np.ndarray
    saturation: np.ndarray
    extended_times: np.ndarray
    classes: list[str | None]
    failures: list[str | None]

    @property
    def settled(self) -> np.ndarray:
        """Mask of the starts settled by the horizon."""
        return np.isfinite(self.settling_times)

    def class_counts(self) -> dict[str, int]:
        """How many unsettled starts fall in each class."""
        return {c: sum(1 for k in self.classes if k == c) for c in CLASSES if any(k == c for k in self.classes)}


@dataclass(repr=False)
class LawsMonteCarlo:
    """Every law from the same starts in the same winds (see the module docstring).

    Attributes
    ----------
    path
        The path's text.
    laws
        The laws flown (those that could be flown on the path).
    winds
        The winds.
    model
        Airspeed and limits (each wind replaces the model's wind).
    box
        The sampled box: ``x`` and ``e`` (m), ``chi_deg`` (deg).
    n
        Starts per wind.
    seed
        Seed of the Sobol scrambling.
    duration
        The horizon (s).
    dt
        RK4 step (s).
    extend
        The extended horizon, as a multiple of ``duration``.
    starts
        ``(n, 3)`` starts (chi in radians).
    start_error, start_course_error
        |e| (m) and |χ − χ_t| (radians) of each start.
    along_speed
        ``(len(winds), n)``: ground speed along the path's tangent at each start's x, per wind (m/s).
    runs
        One :class:`LawWindRun` per law and wind, law by law.
    errors
        ``{law: why}`` for the laws that could not be flown on the path.

    Examples
    --------
    >>> from acvf_design.sim.model import Model
    >>> box = {"x": (0.0, 50.0), "e": (-20.0, 20.0), "chi": (-1.0, 1.0)}
    >>> mc = monte_carlo_laws("10*sin(0.05*x)", ["proposed"], Model(), [(0.0, 0.0)], box, n=4, duration=5.0)
    >>> mc.n, mc.starts.shape, mc.along_speed.shape, mc.errors
    (4, (4, 3), (1, 4), {})
    >>> mc.run("proposed", 0).law
    'proposed'
    """

    path: str
    laws: list[str]
    winds: list[WindCase]
    model: Model
    box: dict[str, list[float]]
    n: int
    seed: int
    duration: float
    dt: float
    extend: float
    starts: np.ndarray
    start_error: np.ndarray
    start_course_error: np.ndarray
    along_speed: np.ndarray
    runs: list[LawWindRun]
    errors: dict[str, str] = field(default_factory=dict)

    def __repr__(self) -> str:
        parts = ", ".join(
            f"{law} {np.mean([np.mean(r.settled) for r in self.runs if r.law == law]):.0%}" for law in self.laws if law not in self.errors
        )
        return f"LawsMonteCarlo({self.n} starts x {len(self.winds)} winds on {self.path!r}, settled within {self.duration:g} s: {parts})"

    def run(self, law: str, wind_index: int) -> LawWindRun:
        """The run of ``law`` in wind ``wind_index``.

        Parameters
        ----------
        law
            The law's registered name.
        wind_index
            Index into :attr:`winds`.

        Returns
        -------
        LawWindRun
            The run.
        """
        return next(r for r in self.runs if r.law == law and r.wind == self.winds[wind_index])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: per law and wind the fraction settled, settling-time quantiles, failure classes and what explains them."""
        out_runs = []
        for r in self.runs:
            w = self.winds.index(r.wind)
            times = r.settling_times[r.settled]
            unsettled = ~r.settled
            late = r.extended_times[np.isfinite(r.extended_times)]
            out_runs.append(
                {
                    "law": r.law,
                    "wind": {"speed": r.wind.speed, "direction_deg": math.degrees(r.wind.direction), "label": r.wind.label},
                    "starts": self.n,
                    "settled": int(np.sum(r.settled)),
                    "settled_fraction": float(np.mean(r.settled)),
                    "settling_time_quantiles_s": {f"p{q}": float(np.percentile(times, q)) for q in (0, 50, 90, 100)}
                    if times.size
                    else None,
                    "settling_times_s": [float(t) if np.isfinite(t) else None for t in r.settling_times],
                    "unsettled": int(np.sum(unsettled)),
                    "classes": r.class_counts(),
                    "latest_extended_settling_s": float(np.max(late)) if late.size else None,
                    "median_start_error_m": {
                        "settled": _median(self.start_error[r.settled]),
                        "unsettled": _median(self.start_error[unsettled]),
                    },
                    "median_start_course_error_deg": {
                        "settled": _median(np.degrees(self.start_course_error[r.settled])),
                        "unsettled": _median(np.degrees(self.start_course_error[unsettled])),
                    },
                    "median_along_track_ground_speed_mps": {
                        "all": _median(self.along_speed[w]),
                        "settled": _median(self.along_speed[w][r.settled]),
                        "unsettled": _median(self.along_speed[w][unsettled]),
                    },
                    "median_bank_saturation_fraction": _median(r.saturation),
                    "median_peak_bank_deg": _median(r.peak_bank_deg),
                    "median_effort": _median(r.efforts[r.settled]),
                    "failures": [f for f in r.failures if f][:3],
                }
            )
        return jsonable(
            {
                "path": self.path,
                "laws": self.laws,
                "winds": [{"speed": w.speed, "direction_deg": math.degrees(w.direction), "label": w.label} for w in self.winds],
                "airspeed": self.model.airspeed,
                "bank_limit_deg": math.degrees(self.model.bank_limit) if self.model.bank_limit is not None else None,
                "roll_tau_s": self.model.roll_tau,
                "design": "scrambled Sobol over (x, e, chi), y = f(x) - e; the same starts for every law and wind",
                "box": self.box,
                "starts": self.n,
                "seed": self.seed,
                "duration_s": self.duration,
                "dt": self.dt,
                "extended_horizon_s": self.extend * self.duration,
                "classes": list(CLASSES),
                "runs": out_runs,
                "errors": self.errors,
            }
        )

    def plot(self, ax: Any = None) -> Any:
        """Per wind, each law's ECDF of settling time (a curve that stops below 1 = starts that did not settle); returns the figure.

        Parameters
        ----------
        ax
            One axes per wind to draw on; a new figure when ``None``.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on.
        """
        import matplotlib.pyplot as plt

        from acvf_design.sim.plotting import law_color

        k = len(self.winds)
        if ax is None:
            cols = min(k, 4)
            rows = math.ceil(k / cols)
            fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols + 1.6, 2.8 * rows), sharex=True, sharey=True, squeeze=False)
            axes = list(axes.ravel())
        else:
            axes = list(np.atleast_1d(ax))
            fig = axes[0].figure
        for i, wind in enumerate(self.winds):
            a = axes[i]
            for law in self.laws:
                if law in self.errors:
                    continue
                r = self.run(law, i)
                times = np.sort(r.settling_times[r.settled])
                xs = np.concatenate([[0.0], np.repeat(times, 2), [self.duration]])
                ys = np.concatenate([[0.0, 0.0], np.repeat(np.arange(1, times.size + 1) / self.n, 2)])
                a.plot(xs, ys[: xs.size], color=law_color(law), lw=1.6, label=law)
            a.set_title(wind.label, fontsize=9)
            a.set_xlim(0.0, self.duration)
            a.set_ylim(0.0, 1.02)
            a.grid(True, alpha=0.3)
        for a in axes[k:]:
            a.set_visible(False)
        for a in axes[:k]:
            if a.get_subplotspec().is_last_row():
                a.set_xlabel("settling time (s)")
            if a.get_subplotspec().is_first_col():
                a.set_ylabel("fraction of starts settled")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="center right", fontsize=8, frameon=False)
        bank = f", bank limit {math.degrees(self.model.bank_limit):g}°" if self.model.bank_limit is not None else ""
        fig.suptitle(f"{self.n} starts per wind, y = {self.path}, v_a = {self.model.airspeed:g} m/s{bank}", fontsize=10)
        fig.tight_layout(rect=(0, 0, 1 - 1.4 / fig.get_figwidth(), 0.95))
        return fig


def _median(values: np.ndarray) -> float | None:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else None


#: Samples of e over the last third of the extended horizon that a class is read from.
TAIL_SAMPLES = 12

#: Laws derived on path text in this process, by (text, law): each model and wind set of a study reuses them.
_DERIVED: dict[tuple[str, str], Any] = {}


def _derivation(path: PathSpec | str, spec: PathSpec, law: str) -> Any:
    """``law`` derived on ``spec``; once per process where the path came as text (a derivation is immutable)."""
    if not isinstance(path, str):
        return derive(spec, law)
    key = (path, law)
    if key not in _DERIVED:
        _DERIVED[key] = derive(spec, law)
    return _DERIVED[key]


def classify_samples(e: np.ndarray, band: float) -> str:
    """The class of an unsettled run from its error sampled evenly over the last third of the extended run (see the module docstring).

    Parameters
    ----------
    e
        The error samples (m), in time order.
    band
        Half-width of the settling band (m).

    Returns
    -------
    str
        ``"diverging"``, ``"limit cycle"``, ``"steady offset"`` or ``"converging"``.

    Examples
    --------
    >>> import numpy as np
    >>> classify_samples(np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0]), 0.2)
    'limit cycle'
    >>> classify_samples(np.array([3.0, 3.0, 3.0, 3.0]), 0.2)
    'steady offset'
    """
    e = np.asarray(e, dtype=float)
    n = e.size
    crossings = int(np.sum(np.signbit(e[1:]) != np.signbit(e[:-1])))
    half = max(1, n // 2)
    previous, last = np.max(np.abs(e[:half])), np.max(np.abs(e[half:]))
    ratio = last / previous if previous > 0 else 1.0
    if ratio > 1.5:
        return "diverging"
    if crossings >= 2 and ratio >= 0.5 and last > band:
        return "limit cycle"
    if crossings == 0 and ratio > 0.8:
        return "steady offset"
    return "converging"


def _tail_samples(
    derivation: Any,
    backend: str,
    starts: np.ndarray,
    model: Model,
    params: Mapping[str, float],
    wind: tuple[np.ndarray, np.ndarray],
    horizon: float,
    dt: float,
) -> np.ndarray | None:
    """e at :data:`TAIL_SAMPLES` times over the last third of ``horizon`` (rows: starts), from batched runs ending at each time.

    The runs are chained: each batch starts from the final states of the previous one and flies on to the next
    sample time. The closed loop is autonomous and its state is (x, y, χ) (the effort integral does not feed
    back), so the same RK4 steps are taken as by runs from t = 0 to each time, at a twelfth of the cost. A run
    that fails stays failed (NaN from there on).
    """
    from acvf_design.analysis.tune.objective import run_batch

    steps = int(round(horizon / dt))
    ends = np.unique(np.round(np.linspace(2 * steps // 3, steps, TAIL_SAMPLES)).astype(int))
    out = np.full((starts.shape[0], ends.size), np.nan)
    state = np.array(starts, dtype=float)
    alive = np.ones(starts.shape[0], dtype=bool)
    done = 0
    for k, end in enumerate(ends):
        idx = np.flatnonzero(alive)
        if idx.size == 0:
            break
        case_params = {name: (np.asarray(v)[idx] if np.ndim(v) else v) for name, v in params.items()}
        with warnings.catch_warnings():  # a chained start's course is the run's own, unwrapped (beyond 2π is no units slip here)
            warnings.filterwarnings("ignore", message="start course chi")
            batch = run_batch(
                derivation,
                backend,
                starts=state[idx],
                model=model,
                params=case_params,
                duration=(end - done) * dt,
                dt=dt,
                wind=(np.asarray(wind[0])[idx], np.asarray(wind[1])[idx]),
            )
        for row, (j, m) in enumerate(zip(idx, batch.metrics, strict=True)):
            if m is None:
                alive[j] = False
                continue
            out[j, k] = m.final_error_m
            state[j] = batch.final_state[row]
        done = end
    return out


def monte_carlo_laws(
    path: PathSpec | str,
    laws: Sequence[str],
    model: Model,
    winds: Sequence[tuple[float, float]],
    box: Mapping[str, Sequence[float]],
    n: int = 16,
    duration: float = 20.0,
    dt: float = 1e-3,
    seed: int = 7,
    params: Mapping[str, Mapping[str, float]] | None = None,
    extend: float = 3.0,
    histories: int = 3,
) -> LawsMonteCarlo:
    """Fly every law from the same ``n`` Sobol starts in every wind; classify the failures.

    Parameters
    ----------
    path
        An explicit path ``y = f(x)`` (text or parsed spec).
    laws
        The laws' registered names.
    model
        Airspeed and limits (each wind replaces its wind).
    winds
        ``(speed, direction)`` winds, m/s and radians toward.
    box
        ``{"x": ..., "e": ...}`` ranges (m) and ``"chi"`` (radians) of the starts.
    n
        Starts per wind (>= 1).
    duration
        The horizon (s).
    dt
        RK4 step (s).
    seed
        Seed of the Sobol scrambling.
    params
        ``{law: parameters}``; default each law's own.
    extend
        The extended horizon the unsettled starts are flown on to, as a multiple of ``duration``.
    histories
        Unclassified starts per law and wind whose error samples are flown and classified.

    Returns
    -------
    LawsMonteCarlo
        Every law's runs; a law that cannot be flown on the path is listed in ``errors``.

    Raises
    ------
    ParameterError
        For ``n < 1``, no wind, a wind at or above the airspeed, or a curve.

    Examples
    --------
    >>> from acvf_design.sim.model import Model
    >>> box = {"x": (0.0, 50.0), "e": (-20.0, 20.0), "chi": (-1.0, 1.0)}
    >>> mc = monte_carlo_laws("10*sin(0.05*x)", ["proposed"], Model(), [(0.0, 0.0)], box, n=4, duration=5.0)
    >>> mc.laws, len(mc.runs), mc.run("proposed", 0).settling_times.shape
    (['proposed'], 1, (4,))
    """
    from acvf_design.analysis.tune.objective import batch_backend, run_batch
    from acvf_design.paths import parse_path
    from acvf_design.sim.metrics import SETTLING_BAND

    if int(n) != n or n < 1:
        raise ParameterError(f"Monte Carlo needs at least one start, got {n!r}")
    if not winds:
        raise ParameterError("Monte Carlo needs at least one wind")
    spec = parse_path(path) if isinstance(path, str) else path
    if spec.is_curve:
        raise ParameterError("the per-law Monte Carlo draws starts at y = f(x) - e, so it needs an explicit path y = f(x)")
    cases = [WindCase(float(s), float(d)) for s, d in winds]
    for w in cases:  # each wind checked as the model flies it (from the airspeed up: the heading form, with a bank limit)
        dataclasses.replace(model, wind_speed=w.speed, wind_direction=w.direction)
    n = int(n)
    points = sobol_box(n, [tuple(box["x"]), tuple(box["e"]), tuple(box["chi"])], seed)
    geo = spec.evaluate(points[:, 0])
    starts = np.column_stack([points[:, 0], geo["f"] - points[:, 1], points[:, 2]])
    chi_t = np.arctan(geo["df"])
    course_error = np.abs(np.arctan2(np.sin(points[:, 2] - chi_t), np.cos(points[:, 2] - chi_t)))
    with np.errstate(invalid="ignore"):  # from the airspeed up the tangent course may not be flyable: NaN there
        along = np.array([ground_speed(chi_t, model.airspeed, *w.components) for w in cases])
    all_starts = np.tile(starts, (len(cases), 1))
    wx = np.repeat([w.components[0] for w in cases], n)
    wy = np.repeat([w.components[1] for w in cases], n)
    # From the airspeed up a run's state is its heading, which its final course does not give back (two headings may
    # fly it): such runs are not flown on, and an unsettled one stays unclassified.
    continuable = np.hypot(wx, wy) < model.airspeed
    runs: list[LawWindRun] = []
    errors: dict[str, str] = {}
    for law in laws:
        try:
            derivation = _derivation(path, spec, law)
            backend = batch_backend(derivation)
            law_params = dict((params or {}).get(law, {}))
            batch = run_batch(
                derivation, backend, starts=all_starts, model=model, params=law_params, duration=duration, dt=dt, wind=(wx, wy)
            )
        except AcvfError as exc:
            errors[law] = " ".join(str(exc).split())
            continue
        metrics = batch.metrics
        unsettled = [j for j, m in enumerate(metrics) if m is not None and not m.settled and continuable[j]]
        extended = np.full(len(metrics), np.nan)
        if unsettled and extend > 1:
            # Flown on from where the horizon left them (the loop is autonomous in (x, y, chi), so these are the same RK4
            # steps as a run from t = 0): an unsettled run ends outside the band, so a settling time t' of the rest is
            # the run's own settling time minus the horizon.
            steps = int(round(duration / dt))
            with warnings.catch_warnings():  # the course is the run's own, unwrapped (beyond 2π is no units slip here)
                warnings.filterwarnings("ignore", message="start course chi")
                again = run_batch(
                    derivation,
                    backend,
                    starts=batch.final_state[unsettled],
                    model=model,
                    params=law_params,
                    duration=(int(round(extend * duration / dt)) - steps) * dt,
                    dt=dt,
                    wind=(wx[unsettled], wy[unsettled]),
                )
            for j, m in zip(unsettled, again.metrics, strict=True):
                if m is not None and m.settled and m.settling_time_s is not None:
                    extended[j] = steps * dt + m.settling_time_s
        classes: list[str | None] = [None] * len(metrics)
        for j, m in enumerate(metrics):
            if m is None:
                classes[j] = "failed"
            elif not m.settled:
                classes[j] = "slow" if np.isfinite(extended[j]) else "unclassified"
        todo: list[int] = []
        for w_index in range(len(cases)):
            todo += [j for j in range(w_index * n, (w_index + 1) * n) if classes[j] == "unclassified" and continuable[j]][:histories]
        if todo:
            tail = _tail_samples(derivation, backend, all_starts[todo], model, law_params, (wx[todo], wy[todo]), extend * duration, dt)
            for row, j in enumerate(todo):
                classes[j] = "failed" if tail is None or not np.all(np.isfinite(tail[row])) else classify_samples(tail[row], SETTLING_BAND)

        def values(key: str, sl: slice, metrics: list[Any] = metrics) -> np.ndarray:
            out = []
            for m in metrics[sl]:
                v = None if m is None else getattr(m, key, None)
                out.append(np.nan if v is None else float(v))
            return np.array(out, dtype=float)

        for w_index, w in enumerate(cases):
            sl = slice(w_index * n, (w_index + 1) * n)
            runs.append(
                LawWindRun(
                    law=law,
                    wind=w,
                    settling_times=np.array(
                        [
                            m.settling_time_s if m is not None and m.settled and m.settling_time_s is not None else np.nan
                            for m in metrics[sl]
                        ],
                        dtype=float,
                    ),
                    efforts=values("control_effort", sl),
                    final_errors=np.abs(values("final_error_m", sl)),
                    peak_bank_deg=values("peak_bank_deg", sl),
                    saturation=values("bank_saturation_fraction", sl),
                    extended_times=extended[sl],
                    classes=classes[sl],
                    failures=list(batch.failures[sl]),
                )
            )
    return LawsMonteCarlo(
        path=spec.text,
        laws=[law for law in laws if law not in errors],
        winds=cases,
        model=model,
        box={"x": list(box["x"]), "e": list(box["e"]), "chi_deg": [math.degrees(c) for c in box["chi"]]},
        n=n,
        seed=int(seed),
        duration=float(duration),
        dt=float(dt),
        extend=float(extend),
        starts=starts,
        start_error=np.abs(points[:, 1]),
        start_course_error=course_error,
        along_speed=along,
        runs=runs,
        errors=errors,
    )


__all__ = [
    "CLASSES",
    "LawWindRun",
    "LawsMonteCarlo",
    "MonteCarloResult",
    "WindCase",
    "monte_carlo",
    "monte_carlo_laws",
]

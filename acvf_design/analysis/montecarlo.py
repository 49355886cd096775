"""Monte Carlo convergence: many initial conditions flown at once through the batched simulator.

Starts are drawn with a scrambled Sobol sequence over a box in (position along the path x,
tracking error e, course chi), placed at ``y = f(x) - e``; every case is flown with
:func:`acvf_design.sim.simulate.simulate_batch` and the result is the fraction settled by the horizon,
the settling-time distribution and the worst case (the last to settle, or one that never did).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.sobol import sobol_box
from acvf_design.errors import ParameterError
from acvf_design.fileio import jsonable
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model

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
        """Histogram of the settling times (s) of the settled cases; draws on ``ax`` (new figure when None), backend untouched."""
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
    """Fly ``n`` starts drawn over ``box`` (an object with ``x``, ``e``, ``chi`` ranges) and collect convergence.

    Parameters
    ----------
    derivation
        The derived law on the path (explicit paths only: starts are placed at ``y = f(x) - e``).
    params
        Law parameters (extra keys such as ``mu`` are ignored).
    n
        Number of starts (>= 1).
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


__all__ = ["MonteCarloResult", "monte_carlo", "sobol_box"]

"""What ``acvf tune`` returns: the tuned gains, their check on every scenario beside the law's own gains, the history."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from acvf_design.analysis.tune.objective import TuneCase
from acvf_design.analysis.tune.space import GainSpace
from acvf_design.fileio import jsonable
from acvf_design.sim.metrics import Metrics


@dataclass
class CaseCheck:
    """One scenario flown at the check step: metrics, realised peak bank (radians) and whether it meets the constraints."""

    case: TuneCase
    metrics: Metrics | None
    peak_bank: float | None
    ok: bool
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the case, the metrics (``None`` where it could not be flown), ``peak_bank_deg`` and ``meets_constraints``."""
        return {
            **self.case.to_dict(),
            **(self.metrics.to_dict() if self.metrics is not None else {}),
            "peak_bank_deg": math.degrees(self.peak_bank) if self.peak_bank is not None else None,
            "meets_constraints": self.ok,
            "error": self.error,
        }


def _worst(checks: list[CaseCheck] | None, key: str) -> float | None:
    if not checks or any(c.metrics is None for c in checks):
        return None
    if key == "settling_time_s":
        values = [c.metrics.settling_time_s for c in checks if c.metrics is not None]
        return None if any(v is None for v in values) else max(v for v in values if v is not None)
    if key == "peak_bank":
        return max(c.peak_bank for c in checks if c.peak_bank is not None)
    return max(float(getattr(c.metrics, key)) for c in checks if c.metrics is not None)


def _mean_effort(checks: list[CaseCheck] | None) -> float | None:
    if not checks or any(c.metrics is None for c in checks):
        return None
    return sum(c.metrics.control_effort for c in checks if c.metrics is not None) / len(checks)


@dataclass(repr=False)
class TuneResult:
    """The outcome of :func:`~acvf_design.analysis.tune.optimiser.tune`.

    Attributes
    ----------
    law, path
        The law's name and the path's text.
    space
        The gains searched and their bounds.
    gains
        The tuned gains (the best candidate found: a local optimum of the penalised cost, not a proven one).
    paper_gains
        The law's own gains (its published or flight-stack defaults), flown for comparison.
    cost, feasible
        The best penalised cost found at the tuning step, and whether it met every constraint there.
    violation
        The best candidate's relative constraint violation on each scenario at the tuning step (0 where it
        meets every constraint; see :mod:`~acvf_design.analysis.tune.objective`).
    problem
        Settings: settle-by, bank limit, horizon, steps, robust mode, optimiser settings, the scenarios.
    history
        One record per batch the optimiser evaluated (generation 0 = the initial population).
    tuned, paper
        The check runs (at ``check_dt``) of the tuned and the law's own gains, one per scenario; ``None`` unchecked.
    message
        The optimiser's stopping message.
    evaluations
        Candidates evaluated (each flies every scenario).
    elapsed_s
        Wall time of the optimisation (s).
    """

    law: str
    path: str
    space: GainSpace
    gains: dict[str, float]
    paper_gains: dict[str, float]
    cost: float
    feasible: bool
    problem: dict[str, Any]
    history: list[dict[str, Any]]
    tuned: list[CaseCheck] | None
    paper: list[CaseCheck] | None
    violation: list[float] = field(default_factory=list)
    message: str = ""
    evaluations: int = 0
    elapsed_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def verified(self) -> bool:
        """True when every check run of the tuned gains meets the constraints."""
        return bool(self.tuned) and all(c.ok for c in self.tuned or [])

    @property
    def meets_constraints(self) -> bool:
        """True when the best candidate met every constraint at the tuning step and on every check run (where flown)."""
        return self.feasible and (self.tuned is None or self.verified)

    def infeasible_reason(self) -> str | None:
        """Why the tuned gains do not meet the constraints, in one line; ``None`` when they do."""
        if self.meets_constraints:
            return None
        gains = ", ".join(f"{k} = {v:.4g}" for k, v in self.gains.items())
        if not self.feasible:
            worst = max(self.violation, default=math.inf)
            return (
                f"no candidate met the constraints (settle by {self.problem.get('settle_by_s', math.nan):g} s"
                + (f", bank within {self.problem['bank_limit_deg']:g} deg" if self.problem.get("bank_limit_deg") is not None else "")
                + f") in {self.evaluations} candidates; the best found ({gains}) misses them by a relative violation of {worst:.3g}"
            )
        missed = sum(1 for c in self.tuned or [] if not c.ok)
        return (
            f"the best candidate ({gains}) met the constraints at the tuning step but misses them on {missed} of "
            f"{len(self.tuned or [])} check run(s) at the check step"
        )

    def at_bounds(self, tolerance: float = 0.01) -> list[str]:
        """The tuned gains within ``tolerance`` (in log10) of a search bound: widen those bounds (``--bounds``) to look further."""
        out = []
        for name, lo, hi in zip(self.space.names, self.space.lower, self.space.upper, strict=True):
            z = math.log10(self.gains[name])
            if z - math.log10(lo) < tolerance or math.log10(hi) - z < tolerance:
                out.append(name)
        return out

    def summary(self, which: str = "tuned") -> dict[str, Any]:
        """Worst settling time, worst and mean effort, worst peak bank (deg) and whether all checks pass, of ``tuned`` or ``paper``."""
        checks = self.tuned if which == "tuned" else self.paper
        bank = _worst(checks, "peak_bank")
        return {
            "worst_settling_time_s": _worst(checks, "settling_time_s"),
            "worst_effort": _worst(checks, "control_effort"),
            "mean_effort": _mean_effort(checks),
            "worst_peak_bank_deg": math.degrees(bank) if bank is not None else None,
            "all_settled": bool(checks) and all(c.metrics is not None and c.metrics.settled for c in checks or []),
            "meets_constraints": bool(checks) and all(c.ok for c in checks or []),
        }

    def __repr__(self) -> str:
        gains = ", ".join(f"{k} = {v:.4g}" for k, v in self.gains.items())
        s = self.summary()
        settle = f"{s['worst_settling_time_s']:.2f} s" if s["worst_settling_time_s"] is not None else "not settled"
        effort = f"{s['worst_effort']:.4g}" if s["worst_effort"] is not None else "-"
        return (
            f"TuneResult({self.law!r} on {self.path!r}: {gains}; worst settling {settle}, worst effort {effort} m²/s³, "
            f"{'meets' if self.verified else 'does NOT meet'} the constraints; {self.evaluations} candidates, {len(self.history)} batches)"
        )

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON form: ``gains``, ``scenarios`` (the tuned gains' check runs), ``history`` and the rest."""
        return jsonable(
            {
                "law": self.law,
                "path": self.path,
                "gains": self.gains,
                "paper_gains": self.paper_gains,
                "space": self.space.to_dict(),
                "scenarios": [c.to_dict() for c in self.tuned or []],
                "paper_scenarios": [c.to_dict() for c in self.paper or []],
                "tuned_summary": self.summary("tuned"),
                "paper_summary": self.summary("paper"),
                "feasible": self.meets_constraints,
                "violation": max(self.violation, default=None),
                "violation_by_scenario": self.violation,
                "verified": self.verified,
                "gains_at_bounds": self.at_bounds(),
                "cost_best_found": self.cost,
                "feasible_at_tuning_step": self.feasible,
                "label": "best found (a local optimum of the penalised cost, not a proven minimum)",
                "problem": self.problem,
                "history": self.history,
                "message": self.message,
                "evaluations": self.evaluations,
                "elapsed_s": self.elapsed_s,
                **self.extra,
            }
        )

    def plot(self, ax: Any = None) -> Any:
        """Two panels: the best cost per batch (log) and each scenario's (settling time, effort), tuned and the law's own gains.

        ``ax``: two axes to draw on (a new figure when None); returns the figure. The backend is left as it is.
        """
        import matplotlib.pyplot as plt

        from acvf_design.sim.plotting import law_color

        if ax is None:
            fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        else:
            axes = list(ax)
            fig = axes[0].figure
        gens = [h["generation"] for h in self.history]
        costs = [h["best_cost"] for h in self.history]
        feasible = [h["best_feasible"] for h in self.history]
        axes[0].plot(gens, costs, "-", color=law_color(self.law))
        axes[0].plot(
            [g for g, f in zip(gens, feasible, strict=True) if f],
            [c for c, f in zip(costs, feasible, strict=True) if f],
            ".",
            color=law_color(self.law),
            label="best is feasible",
        )
        axes[0].set(yscale="log", xlabel="generation", ylabel="best penalised cost (m²/s³)", title=f"{self.law}: differential evolution")
        axes[0].grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8, loc="upper right")
        for checks, marker, label in ((self.paper, "x", "law's own gains"), (self.tuned, "o", "tuned")):
            points = [
                (c.metrics.settling_time_s, c.metrics.control_effort) for c in checks or [] if c.metrics is not None and c.metrics.settled
            ]
            if points:
                xs, ys = zip(*points, strict=True)
                axes[1].plot(xs, ys, marker, ls="none", color=law_color(self.law), ms=7, mfc="none" if marker == "o" else None, label=label)
        settle_by = self.problem.get("settle_by_s")
        if settle_by:
            axes[1].axvline(settle_by, color="0.4", ls="--", lw=1, label=f"settle-by {settle_by:g} s")
        bank = self.problem.get("bank_limit_deg")
        axes[1].set(
            xlabel="settling time (s)",
            ylabel="control effort ∫a_u² dt (m²/s³)",
            title="per scenario" + (f", bank limit {bank:g}°" if bank is not None else ""),
        )
        axes[1].grid(True, alpha=0.3)
        axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        fig.tight_layout()
        return fig


__all__ = ["CaseCheck", "TuneResult"]

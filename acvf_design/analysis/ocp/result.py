"""The best minimum-effort solution found, how it was found, and every law beside it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.ocp.guesses import LawRun
from acvf_design.analysis.ocp.problem import OcpProblem
from acvf_design.analysis.ocp.solve import SolveOutcome
from acvf_design.fileio import jsonable
from acvf_design.sim.simulate import SimResult

#: What the reported best-found effort is (an upper bound on the true minimum).
BOUND_KIND = "best local optimum found from the warm starts (not a certified minimum)"


@dataclass
class LawGap:
    """One law beside the best-found effort.

    Attributes
    ----------
    law
        The law's registered name.
    settled
        Whether its run settled within the band before the horizon.
    settling_time_s
        Its settling time (s), ``None`` when it did not settle.
    control_effort
        Its ``∫ a_u² dt`` (m²/s³).
    ratio_to_best_found
        ``control_effort`` / the best-found effort (a lower bound on the law's excess over the optimum).
    settles_by_deadline
        It settled by the problem's settle-by time (its run is then a feasible point, up to the discretisation).
    """

    law: str
    settled: bool
    settling_time_s: float | None
    control_effort: float
    ratio_to_best_found: float
    settles_by_deadline: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return jsonable(
            {
                "law": self.law,
                "settled": self.settled,
                "settling_time_s": self.settling_time_s,
                "control_effort": self.control_effort,
                "ratio_to_best_found": self.ratio_to_best_found,
                "settles_by_deadline": self.settles_by_deadline,
            }
        )


def law_gaps(runs: Sequence[LawRun], bound: float, settle_by: float) -> tuple[list[LawGap], dict[str, str]]:
    """Every law that flew beside the best-found effort ``bound``, and ``{law: why}`` for those that failed."""
    gaps = []
    skipped = {}
    for run in runs:
        if run.sim is None:
            skipped[run.law] = run.error or "failed"
            continue
        m = run.sim.metrics
        in_time = bool(m.settled and m.settling_time_s is not None and m.settling_time_s <= settle_by)
        gaps.append(LawGap(run.law, m.settled, m.settling_time_s, m.control_effort, m.control_effort / bound, in_time))
    return gaps, skipped


@dataclass(repr=False)
class OcpResult:
    """The best minimum-effort solution found, how it was found, and every law beside it.

    Attributes
    ----------
    problem
        The request solved.
    effort_best_found
        The best objective ``J`` over the converged starts (m²/s³) — a local optimum, see :data:`BOUND_KIND`.
    solver_status, iterations
        IPOPT's status and iteration count for the start that gave it.
    build_time_s, solve_time_s
        Time to build the NLP, and IPOPT's time summed over every start (refinement excluded), in s.
    best_start
        Label of the winning start (a law name, ``"<law>+perturbed#i"``, or a caller's label).
    starts
        Every start tried, with its status and objective.
    trajectory
        The optimum replayed with RK4 at a step near 1 ms, as a :class:`SimResult`
        (law ``"ocp"``; ``chi_d = chi``, ``chi_tilde = 0``, ``chi_c = chi + chi_dot``, i.e. α = 1);
        its settling time is measured with the band widened by
        :data:`~acvf_design.analysis.ocp.trajectory.REPLAY_BAND_TOLERANCE`.
    laws
        Every law that flew, with its effort / best found.
    skipped_laws
        ``{law: why}`` for the laws that failed to fly.
    refinement
        The 2N check: ``intervals``, ``bound``, ``rel_diff``, ``status``, ``iterations``,
        ``build_time_s``, ``solve_time_s`` (``None`` when not run).
    max_band_excursion_m
        The largest ``|e|`` of the replay after ``t_s`` (m).
    states, controls
        The optimum at the nodes: states ``(3, N+1)`` (x, y in m, chi in rad) and course rates ``(N,)`` (rad/s).
    curve
        What the optimum does near a curve's singular sets (``None`` for ``y = f(x)``; see
        :func:`~acvf_design.analysis.ocp.checks.curve_checks`).
    stopping_rule, starts_planned
        When the multi-start stopped (:class:`~acvf_design.analysis.ocp.stopping.StoppingRule`, in words)
        and how many starts were planned; ``starts_run`` (the property) is ``len(starts)``.
    jobs, multistart_wall_time_s
        Processes that solved the starts, and the wall time of the multi-start (refinement excluded), in s.
    """

    problem: OcpProblem
    effort_best_found: float
    solver_status: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    best_start: str
    starts: list[SolveOutcome]
    trajectory: SimResult
    laws: list[LawGap]
    skipped_laws: dict[str, str]
    refinement: dict[str, Any] | None
    max_band_excursion_m: float
    states: np.ndarray = field(repr=False)
    controls: np.ndarray = field(repr=False)
    curve: dict[str, Any] | None = None
    stopping_rule: str = "every planned start (no early stop)"
    starts_planned: int = 0
    jobs: int = 1
    multistart_wall_time_s: float = 0.0

    @property
    def starts_run(self) -> int:
        """Starts whose outcome the result is made of (the planned ones the stopping rule left out are not)."""
        return len(self.starts)

    def __repr__(self) -> str:
        p = self.problem
        return (
            f"OcpResult(best_found={self.effort_best_found:.6g} m²/s³ on {p.spec.text!r}, settle_by={p.settle_by:.4g} s, "
            f"T={p.horizon:g} s, N={p.intervals}, {self.solver_status} in {self.iterations} iterations, "
            f"best start {self.best_start!r} of {len(self.starts)}, {len(self.laws)} laws)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no histories, no NaN): what ``acvf ocp --json`` prints, less its ``law`` row."""
        p = self.problem
        traj = self.trajectory.metrics
        return jsonable(
            {
                "effort_best_found": self.effort_best_found,
                "bound_kind": BOUND_KIND,
                "solver_status": self.solver_status,
                "iterations": self.iterations,
                "build_time_s": self.build_time_s,
                "solve_time_s": self.solve_time_s,
                "best_start": self.best_start,
                "settle_by_s": p.settle_by,
                "horizon_s": p.horizon,
                "intervals": p.intervals,
                "band_m": p.band,
                "forward": p.forward,
                "a_max": p.model.a_max,
                "path": p.spec.text,
                "start": {"x": p.start[0], "y": p.start[1], "chi_deg": round(math.degrees(p.start[2]), 9)},
                "airspeed": p.model.airspeed,
                "wind": {"speed": p.model.wind_speed, "direction_deg": round(math.degrees(p.model.wind_direction), 9)},
                "discretisation": self.refinement,
                "trajectory": {
                    "replay_effort": traj.control_effort,
                    "settling_time_s": traj.settling_time_s,
                    "peak_accel": traj.peak_accel,
                    "max_band_excursion_m": self.max_band_excursion_m,
                    "replay_dt": self.trajectory.dt,
                },
                "stopping_rule": self.stopping_rule,
                "starts_run": self.starts_run,
                "starts_planned": self.starts_planned,
                "jobs": self.jobs,
                "multistart_wall_time_s": self.multistart_wall_time_s,
                "starts": [s.to_dict() for s in self.starts],
                "laws": [g.to_dict() for g in self.laws],
                "skipped_laws": dict(self.skipped_laws),
                "curve": self.curve,
            }
        )

    def plot(self, ax: Any = None) -> Any:
        """The optimum's lateral acceleration ``a_u(t)`` with the settle-by time marked; returns the figure.

        Draws on ``ax`` when given (the current backend is left as it is).
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(8, 4))
        else:
            fig = ax.figure
        h = self.trajectory.history
        ax.plot(h["t"], h["a_u"], "k-", lw=1.2, label=f"minimum effort, J = {self.effort_best_found:.4g} m²/s³")
        ax.axvline(self.problem.settle_by, color="0.5", ls="--", lw=1.0, label=f"settle by {self.problem.settle_by:.4g} s")
        ax.set(xlabel="t (s)", ylabel="a_u (m/s²)", xlim=(0.0, float(h["t"][-1])))
        ax.set_title(f"best-found minimum effort on {self.problem.spec.text}", fontsize=9)
        ax.legend(fontsize=8)
        return fig

"""Solving the NLP from one warm start: IPOPT's verdict, checked against the bounds."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.fileio import jsonable

#: IPOPT statuses accepted as a solution (``Solved_To_Acceptable_Level`` only with a small violation).
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: Largest constraint violation accepted in a converged solution (m or rad: band, shooting defects, bounds).
MAX_VIOLATION = 1e-5


@dataclass
class SolveOutcome:
    """What IPOPT returned from one warm start.

    Attributes
    ----------
    label
        The start's name (a law, ``"<law>+perturbed#i"``, ``"2N"`` or a caller's label).
    status
        IPOPT's return status, or ``"error: ..."`` when an evaluation failed inside IPOPT.
    success
        An accepted status, finite numbers and a violation <= :data:`MAX_VIOLATION`.
    objective
        ``J`` at the returned point (m²/s³), ``None`` when not finite.
    iterations
        IPOPT's iteration count.
    solve_time_s
        Wall time of the solve (s).
    max_violation
        Largest violation of any constraint or variable bound (m or rad), ``None`` when not finite.
    w
        The returned decision vector (``None`` when not finite).
    """

    label: str
    status: str
    success: bool
    objective: float | None
    iterations: int
    solve_time_s: float
    max_violation: float | None
    w: np.ndarray | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (no arrays, no NaN)."""
        return jsonable(
            {
                "label": self.label,
                "status": self.status,
                "success": self.success,
                "objective": self.objective,
                "iterations": self.iterations,
                "solve_time_s": self.solve_time_s,
                "max_violation": self.max_violation,
            }
        )


def _finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _violation(sol_w: np.ndarray, sol_g: np.ndarray, bounds: Mapping[str, np.ndarray]) -> float:
    """Largest excess of the constraints over ``lbg..ubg`` and of the variables over ``lbx..ubx`` (0 when none)."""
    over = np.maximum(bounds["lbg"] - sol_g, sol_g - bounds["ubg"])
    fixed = np.maximum(bounds["lbx"] - sol_w, sol_w - bounds["ubx"])
    return float(max(0.0, np.max(over, initial=0.0), np.max(fixed, initial=0.0)))


def solve_start(solver: Any, w0: np.ndarray, bounds: Mapping[str, np.ndarray], label: str = "") -> SolveOutcome:
    """Run the CasADi IPOPT ``solver`` from ``w0`` within ``bounds`` (``lbx, ubx, lbg, ubg``).

    Success means an accepted status (:data:`SUCCESS_STATUSES`), finite numbers and a violation
    <= :data:`MAX_VIOLATION`; an evaluation error inside IPOPT is an unsuccessful outcome, not raised.
    """
    t0 = time.perf_counter()
    try:
        sol = solver(x0=np.asarray(w0, dtype=float), **bounds)
    except RuntimeError as exc:  # an evaluation error inside IPOPT's callbacks
        return SolveOutcome(label, f"error: {' '.join(str(exc).split())[:200]}", False, None, 0, time.perf_counter() - t0, None)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    iterations = int(stats.get("iter_count", 0))
    w = np.asarray(sol["x"], dtype=float).ravel()
    g = np.asarray(sol["g"], dtype=float).ravel()
    objective = _finite_or_none(float(sol["f"]))
    finite = bool(np.all(np.isfinite(w)) and np.all(np.isfinite(g)))
    violation = _violation(w, g, bounds) if finite else None
    success = status in SUCCESS_STATUSES and finite and objective is not None and violation is not None and violation <= MAX_VIOLATION
    return SolveOutcome(label, status, success, objective, iterations, elapsed, violation, w if finite else None)

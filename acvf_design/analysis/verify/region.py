"""The region estimate on an explicit path: the largest level c with {V <= c} inside the box and free of violations found.

:class:`RegionCheck` accumulates, chunk by chunk, the violations of smallest V and how close χ_d comes
to the edges of a partial course range; :meth:`RegionCheck.finish` shrinks each kept violation along
its ray toward the manifold, minimises V over the violations with IPOPT, and bounds c by the box and
by the lowest violation. It is an estimate, not a proof: no violation was found below c. The JSON form
therefore reports no certified region (``c`` is None, ``certified`` false) and the estimate beside it;
what is proven about convergence is :mod:`acvf_design.analysis.verify.cascade`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from acvf_design.analysis.boxes import Box
from acvf_design.analysis.verify.checks import TopK
from acvf_design.analysis.verify.counterexample import MAX_REFINED, Refiner
from acvf_design.analysis.verify.evaluate import PathEvaluator, point_dict
from acvf_design.analysis.verify.symbolic import interval_at
from acvf_design.analysis.verify.violations import STATUS_NOT_ATTEMPTED, violates, violation_mask


@dataclass
class RegionEstimate:
    """The largest level c with {V <= c} inside the box and below every violation found (an estimate, not a proof).

    Attributes
    ----------
    c
        The level (V = e²/2 + μχ̃²/2, m²), or None where the box does not contain e = 0.
    limited_by
        What bounds c: the box's e range, its chi range, or a violation at that level.
    mu
        The weight μ of V (to turn c into bounds on |e| and |χ̃|).
    violation
        The lowest violation found (JSON-ready point with its ``level``), or None.
    refinements
        One record per IPOPT minimisation of V over the violations.
    searched
        True when a violation was found (its V̇ was then enclosed in interval arithmetic: ``enclosure``).
    enclosure
        Rigorous ``(lo, hi)`` of V̇ at the lowest violation, or None where it could not be enclosed.

    Examples
    --------
    >>> from acvf_design.analysis.verify import RegionEstimate
    >>> estimate = RegionEstimate(c=800.0, limited_by="the box's e range", mu=1.0, violation=None)
    >>> estimate
    RegionEstimate(c = 800, limited by the box's e range)
    >>> d = estimate.to_dict()
    >>> d["certified"], d["c"], d["estimate"]["e_bound_m"]  # the JSON certifies no level
    (False, None, 40.0)
    """

    c: float | None
    limited_by: str
    mu: float
    violation: dict[str, float] | None
    refinements: list[dict[str, Any]] = field(default_factory=list)
    searched: bool = False
    enclosure: tuple[float, float] | None = None

    KIND = "estimate: no violation was found below c (sampled and refined; not a proof that none exists)"

    def __repr__(self) -> str:
        level = "none" if self.c is None else f"{self.c:.6g}"
        return f"RegionEstimate(c = {level}, limited by {self.limited_by})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: no certified level (``c`` is None, ``status`` not_attempted) and the sampled estimate beside it."""
        c = self.c
        estimate: dict[str, Any] = {"c": c, "limited_by": self.limited_by, "kind": self.KIND, "violation_point": self.violation}
        if c is not None:
            estimate.update(
                e_bound_m=math.sqrt(2 * c),
                chi_tilde_bound_rad=math.sqrt(2 * c / self.mu),
                degenerate=bool(self.violation is not None and c < 1e-12),
            )
        estimate["refinements"] = self.refinements
        estimate["violation_proven"] = False
        if self.searched:
            estimate["violation_vdot_interval"] = list(self.enclosure) if self.enclosure else None
            estimate["violation_proven"] = bool(self.enclosure and self.enclosure[0] > 0)
        return {
            "status": STATUS_NOT_ATTEMPTED,
            "c": None,
            "certified": False,
            "reason": "no sublevel set {V <= c} is certified (the tool does not attempt one; the cascade section is what is proven)",
            "estimate": estimate,
        }


class RegionCheck:
    """Accumulates the violations of smallest V = e²/2 + μχ̃²/2 and the course margin of the box.

    :meth:`update` takes one chunk of samples; :meth:`finish` shrinks and refines the kept violations
    to the :class:`RegionEstimate`.

    Parameters
    ----------
    box
        The sampled (x, e, chi) box.
    mu
        The weight μ of V.
    gain
        The law's switching gain η (rad/s).
    worst
        How many violations of smallest V to keep.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.analysis.verify.evaluate import PathEvaluator
    >>> from acvf_design.analysis.verify.region import RegionCheck
    >>> from acvf_design.analysis.verify.symbolic import composite_expression, param_symbols
    >>> from acvf_design.analysis.verify.violations import violation_mask
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation, model, box = derive("10*sin(0.05*x)"), Model(), Box()
    >>> params = derivation.analysis.resolve({})
    >>> evaluator = PathEvaluator(derivation, params, model)
    >>> points = np.array([[0.0, 5.0, 0.0], [10.0, -5.0, 1.0], [20.0, 3.0, 2.0]])
    >>> out = evaluator(*points.T)
    >>> check = RegionCheck(box, mu=1.0, gain=1.0, worst=2)
    >>> check.update(points, points[:, 1], out["chi_tilde"], out["chi_d"], violation_mask(out, 1.0, 1.0))
    >>> estimate = check.finish(evaluator, None, composite_expression(derivation, model), param_symbols(derivation, params))
    >>> estimate.limited_by, estimate.c < 1e-12  # the violations persist down to the origin
    ('a violation (Vdot > 0) at that level', True)
    """

    def __init__(self, box: Box, mu: float, gain: float, worst: int) -> None:
        self.box, self.mu, self.gain = box, mu, gain
        self.lowest = TopK(worst, 3)  # the violations of smallest V (largest -V)
        self.chi_margin = math.inf

    def update(self, points: np.ndarray, e: np.ndarray, chi_tilde: np.ndarray, chi_d: np.ndarray, bad: np.ndarray) -> None:
        """Take one chunk: the sampled points and errors, χ_d, and the composite check's violation mask ``bad``."""
        if np.any(bad):
            level = 0.5 * e[bad] ** 2 + 0.5 * self.mu * chi_tilde[bad] ** 2
            self.lowest.update(-level, points[bad])
        box = self.box
        if not box.full_circle:
            wrapped = chi_d + 2 * math.pi * np.round((0.5 * (box.chi[0] + box.chi[1]) - chi_d) / (2 * math.pi))
            margin = np.minimum(wrapped - box.chi[0], box.chi[1] - wrapped)
            self.chi_margin = min(self.chi_margin, float(np.min(margin)))

    def finish(
        self, evaluator: PathEvaluator, refiner: Refiner | None, composite_expr: sp.Expr, constants: Mapping[sp.Symbol, float]
    ) -> RegionEstimate:
        """The region estimate: c, what limits it, the violation at c and the refinements tried."""
        mu, gain, box, lowest = self.mu, self.gain, self.box, self.lowest
        level_c, point_c = (float(-lowest.values[0]), lowest.points[0].copy()) if lowest.values.size else (math.inf, None)
        refinements = []
        for start in lowest.points[:MAX_REFINED]:
            shrunk = shrink_along_ray(evaluator, start, mu, gain, box)
            if shrunk is not None and shrunk[0] < level_c:
                level_c, point_c = shrunk
        if refiner is not None:
            for start in lowest.points[:MAX_REFINED]:
                point, status, iters = refiner.minimise_level(start)
                ev = evaluator.point(*point)
                level = 0.5 * ev["e"] ** 2 + 0.5 * mu * ev["chi_tilde"] ** 2
                enclosure = interval_at(composite_expr, constants, *point)
                proven = bool(enclosure and enclosure[0] > 0)
                accepted = violates(ev, mu, gain) or proven
                refinements.append(
                    {
                        "start": [float(v) for v in start],
                        "point": [float(v) for v in point],
                        "level": level,
                        "vdot": ev["vdot"],
                        "vdot_interval": list(enclosure) if enclosure else None,
                        "proven_by_interval_arithmetic": proven,
                        "solver_status": status,
                        "iterations": iters,
                        "accepted": accepted,
                    }
                )
                if accepted and level < level_c:
                    level_c, point_c = level, point
        c, limited_by = _level_bound(box, mu, self.chi_margin)
        violation, enclosure = None, None
        if point_c is not None:
            violation = {**point_dict(evaluator.point(*point_c)), "level": level_c}
            if c is not None and level_c <= c:
                c, limited_by = level_c, "a violation (Vdot > 0) at that level"
            enclosure = interval_at(composite_expr, constants, *point_c)
        return RegionEstimate(c, limited_by, mu, violation, refinements, point_c is not None, enclosure)


def shrink_along_ray(
    evaluator: PathEvaluator, point: np.ndarray, mu: float, gain: float, box: Box, steps: int = 64
) -> tuple[float, np.ndarray] | None:
    """The violation of smallest V on the ray from the manifold point (x, e = 0, χ̃ = 0) through ``point``.

    Scales (e, χ̃) by 2^-j, j = 1..steps, at the same x. Near the origin V̇ and V are both quadratic,
    so a violation along a direction of the indefinite quadratic form persists all the way down.
    """
    x, e, chi = (float(v) for v in point)
    chi_tilde = evaluator.point(x, e, chi)["chi_tilde"]
    scale = 2.0 ** -np.arange(1, steps + 1)
    xs, es = np.full(steps, x), e * scale
    chi_d = evaluator(xs, es, np.zeros(steps))["chi_d"]
    chis = chi_d + chi_tilde * scale
    if not box.full_circle:
        chis = chis + 2 * math.pi * np.round((0.5 * (box.chi[0] + box.chi[1]) - chis) / (2 * math.pi))
    out = evaluator(xs, es, chis)
    inside = np.ones(steps, dtype=bool) if box.full_circle else (chis >= box.chi[0]) & (chis <= box.chi[1])
    bad = violation_mask(out, mu, gain) & inside
    if not np.any(bad):
        return None
    levels = np.where(bad, 0.5 * out["e"] ** 2 + 0.5 * mu * out["chi_tilde"] ** 2, np.inf)
    j = int(np.argmin(levels))
    return float(levels[j]), np.array([x, es[j], chis[j]])


def _level_bound(box: Box, mu: float, chi_margin: float) -> tuple[float | None, str]:
    """The largest c with {V <= c} inside the box, and what limits it (None where the box does not contain e = 0)."""
    if not (box.e[0] < 0 < box.e[1]):
        return None, "the box does not contain e = 0"
    c_box = 0.5 * min(box.e[0] ** 2, box.e[1] ** 2)
    limited = "the box's e range"
    if not box.full_circle:
        c_chi = 0.5 * mu * max(chi_margin, 0.0) ** 2
        if c_chi < c_box:
            c_box, limited = c_chi, "the box's chi range"
    return c_box, limited


__all__ = ["RegionCheck", "RegionEstimate"]

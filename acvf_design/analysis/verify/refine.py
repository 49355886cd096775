"""Counterexample search on an explicit path: the worst samples of V̇ refined with CasADi + IPOPT, then checked in interval arithmetic.

:class:`Refiner` holds the two local problems on the CasADi form of the analysis program (maximise
V̇; minimise V over the violations, used by the region estimate); :class:`CounterexampleSearch`
finishes the composite check's worst samples to the largest V̇ found and, where it is a violation,
a counterexample with a rigorous enclosure of V̇ there.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as S
from acvf_design.analysis.boxes import Box
from acvf_design.analysis.verify.checks import CompositeSamples
from acvf_design.analysis.verify.common import violates
from acvf_design.analysis.verify.evaluate import PathEvaluator, point_dict, rate_correction, turn_limited
from acvf_design.analysis.verify.symbolic import interval_at
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model, ground_speed

#: The IPOPT search for the smallest violated level asks for V̇ >= RATE * V (1/s).
LEVEL_RATE = 1e-3
#: At most this many of the kept worst samples are refined (IPOPT, ray shrink); the rest are only reported.
MAX_REFINED = 16


class Refiner:
    """Local maximisation of V̇ and minimisation of V over violations, on the CasADi form of the analysis program."""

    def __init__(self, derivation: Derivation, params: Mapping[str, float], model: Model, box: Box) -> None:
        import casadi as ca

        from acvf_design.codegen.casadi import casadi_terms, to_casadi

        z = ca.SX.sym("z", 3)
        x, e, chi = z[0], z[1], z[2]
        y = to_casadi(derivation.spec.expr, {S.x: x}) - e
        wind_x, wind_y = model.wind
        v_g = ground_speed(chi, model.airspeed, wind_x, wind_y, xp=ca)
        inputs = {"x": x, "y": y, "chi": chi, "v_g": v_g, **params}
        terms = dict(casadi_terms(derivation.analysis, inputs))
        if turn_limited(model):  # the realised course rate, as the evaluator and the simulators fly it
            chi_c = casadi_terms(derivation.program, inputs)["chi_c"]
            terms["vdot"] = terms["vdot"] + params["mu"] * terms["chi_tilde"] * rate_correction(model, chi, chi_c, params["alpha"], v_g, ca)
        level = 0.5 * e**2 + 0.5 * params["mu"] * terms["chi_tilde"] ** 2
        opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": 300, "ipopt.tol": 1e-10}
        self.lbx = [b[0] for b in box.bounds()]
        self.ubx = [b[1] for b in box.bounds()]
        self.max_vdot = ca.nlpsol("acvf_max_vdot", "ipopt", {"x": z, "f": -terms["vdot"]}, opts)
        self.min_level = ca.nlpsol("acvf_min_level", "ipopt", {"x": z, "f": level, "g": terms["vdot"] - LEVEL_RATE * level}, opts)

    def _solve(self, solver: Any, start: np.ndarray, **bounds: Any) -> tuple[np.ndarray, str, int]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = solver(x0=list(map(float, start)), lbx=self.lbx, ubx=self.ubx, **bounds)
        stats = solver.stats()
        point = np.clip(np.array(sol["x"]).ravel(), self.lbx, self.ubx)
        return point, str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1))

    def maximise(self, start: np.ndarray) -> tuple[np.ndarray, str, int]:
        """The local maximum of V̇ in the box from ``start``: (point, solver status, iterations)."""
        return self._solve(self.max_vdot, start)

    def minimise_level(self, start: np.ndarray) -> tuple[np.ndarray, str, int]:
        """The local minimum of V subject to V̇ >= LEVEL_RATE V from ``start``: (point, solver status, iterations)."""
        return self._solve(self.min_level, start, lbg=0.0, ubg=math.inf)


@dataclass
class Counterexample:
    """The largest V̇ found (sampled, then refined) and the counterexample there, if V̇ > 0 beyond rounding.

    Attributes
    ----------
    max_vdot, max_vdot_sampled
        Largest V̇ after refinement, and among the samples.
    argmax
        The evaluated point of ``max_vdot`` (JSON-ready, :func:`~acvf_design.analysis.verify.evaluate.point_dict`).
    counterexample
        JSON-ready counterexample (its V̇ split as e ė + μV̇₂, V̇₁ on the manifold at the same (x, e), the
        interval enclosure of V̇), or None.
    worst_samples
        The worst samples, largest V̇ first.
    refinements
        One record per IPOPT start.
    """

    max_vdot: float
    max_vdot_sampled: float
    argmax: dict[str, float]
    counterexample: dict[str, Any] | None
    worst_samples: list[dict[str, float]] = field(default_factory=list)
    refinements: list[dict[str, Any]] = field(default_factory=list)

    def __repr__(self) -> str:
        found = "counterexample" if self.counterexample else "no counterexample"
        return f"Counterexample({found}, max V̇ = {self.max_vdot:.6g})"


class CounterexampleSearch:
    """Refines the composite check's worst samples to the largest V̇ and checks it in interval arithmetic."""

    def __init__(
        self,
        evaluator: PathEvaluator,
        refiner: Refiner | None,
        composite_expr: sp.Expr,
        constants: Mapping[sp.Symbol, float],
        mu: float,
        gain: float,
    ) -> None:
        self.evaluator, self.refiner = evaluator, refiner
        self.composite_expr, self.constants = composite_expr, constants
        self.mu, self.gain = mu, gain

    def finish(self, composite: CompositeSamples) -> Counterexample:
        """The worst samples, their refinements and the counterexample (if any)."""
        evaluator, mu = self.evaluator, self.mu
        top_values, top_points = composite.top_values, composite.top_points
        at_worst = evaluator(top_points[:, 0], top_points[:, 1], top_points[:, 2])
        worst_cases = [
            {**point_dict({key: float(at_worst[key][i]) for key in ("x", "y", "chi", "e", "chi_tilde")}), "vdot": float(v)}
            for i, v in enumerate(top_values)
        ]
        best_value, best_point = float(top_values[0]), top_points[0].copy()
        refinements = []
        if self.refiner is not None:
            for start in top_points[:MAX_REFINED]:
                point, status, iters = self.refiner.maximise(start)
                value = evaluator.point(*point)["vdot"]
                refinements.append(
                    {
                        "start": [float(v) for v in start],
                        "point": [float(v) for v in point],
                        "vdot": value,
                        "solver_status": status,
                        "iterations": iters,
                    }
                )
                if value > best_value:
                    best_value, best_point = value, point
        max_ev = evaluator.point(*best_point)
        counterexample = None
        if violates(max_ev, mu, self.gain):
            enclosure = interval_at(self.composite_expr, self.constants, *best_point)
            counterexample = {
                **point_dict(max_ev),
                "vdot": best_value,
                "e_edot": max_ev["e"] * max_ev["e_dot"],
                "mu_v2dot": mu * max_ev["v2dot"],
                "e_dot": max_ev["e_dot"],
                "v1dot_manifold_same_x_e": max_ev["v1dot_manifold"],
                "chi_d": max_ev["chi_d"],
                "chi_d_deg": math.degrees(max_ev["chi_d"]),
                "refined": bool(refinements) and best_value > float(top_values[0]),
                "vdot_interval": list(enclosure) if enclosure else None,
                "proven_by_interval_arithmetic": bool(enclosure and enclosure[0] > 0),
            }
        return Counterexample(best_value, float(top_values[0]), point_dict(max_ev), counterexample, worst_cases, refinements)


__all__ = ["LEVEL_RATE", "MAX_REFINED", "Counterexample", "CounterexampleSearch", "Refiner"]

"""Theorem 1's counterexample on an explicit path: found, checked in interval arithmetic, flown, and shown to hold for every μ.

- :class:`Refiner` holds the two local problems on the CasADi form of the analysis program (maximise
  V̇; minimise V over the violations, used by the region estimate); :class:`CounterexampleSearch`
  finishes the composite check's worst samples to the largest V̇ found and, where it is a violation,
  a counterexample with a rigorous enclosure of V̇ there.
- :func:`any_mu_witness` — for every μ > 0 the composite V = e²/2 + μχ̃²/2 has V̇ > 0 somewhere: at
  χ = χ_t − π/2 (flying straight away from the path on its right) ė = |∇φ| v_g >= v_a − v_w, so
  e ė >= e (v_a − v_w), while μV̇₂ = −μηχ̃ switch(χ̃/ε) >= −μη|χ̃| >= −μηπ; hence
  V̇ >= e (v_a − v_w) − μηπ > 0 once e > μηπ/(v_a − v_w). The bound needs the unlimited course model; the
  witness point's V̇ is enclosed in interval arithmetic either way.
- :func:`run_from_counterexample` — the closed loop flown from a state (the counterexample), with V along the run: the
  proof's step fails there, but the run may still settle.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.analysis.boxes import Box
from acvf_design.analysis.verify.checks import CompositeSamples
from acvf_design.analysis.verify.evaluate import PathEvaluator, point_dict, rate_correction, turn_limited
from acvf_design.analysis.verify.symbolic import interval_at
from acvf_design.analysis.verify.violations import violates
from acvf_design.fileio import jsonable
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model, ground_speed

#: The IPOPT search for the smallest violated level asks for V̇ >= RATE * V (1/s).
LEVEL_RATE = 1e-3
#: At most this many of the kept worst samples are refined (IPOPT, ray shrink); the rest are only reported.
MAX_REFINED = 16
#: RK4 step (s) of the run from the counterexample state (its default horizon: :data:`~acvf_design.analysis.verify.options.RUN_DURATION_S`).
RUN_DT_S = 5e-3


class Refiner:
    """Local maximisation of V̇ and minimisation of V over violations, on the CasADi form of the analysis program.

    Both are IPOPT problems over (x, e, chi) bounded by the box; with a turn limit in the model the
    realised course rate is used, as the evaluator and the simulators fly it.

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).
    params
        The resolved law parameters, with ``mu``.
    model
        Airspeed, wind and turn limits.
    box
        The (x, e, chi) box bounding the search.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.counterexample import Refiner
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation, model, box = derive("10*sin(0.05*x)"), Model(), Box()
    >>> params = derivation.analysis.resolve({})
    >>> refiner = Refiner(derivation, params, model, box)
    >>> point, status, iterations = refiner.maximise(np.array([0.0, 5.0, 0.0]))
    >>> point.round(3).tolist(), status  # the largest V̇ is at the box's edge e = 40 m
    ([0.0, 40.0, -0.63], 'Solve_Succeeded')
    """

    def __init__(self, derivation: Derivation, params: Mapping[str, float], model: Model, box: Box) -> None:
        import casadi as ca

        from acvf_design.codegen.casadi import casadi_terms, to_casadi

        z = ca.SX.sym("z", 3)
        x, e, chi = z[0], z[1], z[2]
        y = to_casadi(derivation.spec.expr, {sym.x: x}) - e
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

    Examples
    --------
    >>> from acvf_design.analysis.verify.counterexample import Counterexample
    >>> Counterexample(max_vdot=2.5, max_vdot_sampled=2.0, argmax={"x": 0.0}, counterexample={"vdot": 2.5})
    Counterexample(counterexample, max V̇ = 2.5)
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
    """Refines the composite check's worst samples to the largest V̇ and checks it in interval arithmetic.

    Parameters
    ----------
    evaluator
        The closed loop on samples of (x, e, chi).
    refiner
        The IPOPT problems (:class:`Refiner`), or None to keep the sampled worst.
    composite_expr
        The composite V̇ as an expression (:func:`~acvf_design.analysis.verify.symbolic.composite_expression`),
        enclosed at the counterexample.
    constants
        Its parameter symbols with their values (:func:`~acvf_design.analysis.verify.symbolic.param_symbols`).
    mu
        The weight μ of V = e²/2 + μχ̃²/2.
    gain
        The law's switching gain η (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.checks import CompositeCheck
    >>> from acvf_design.analysis.verify.counterexample import CounterexampleSearch
    >>> from acvf_design.analysis.verify.evaluate import PathEvaluator
    >>> from acvf_design.analysis.verify.symbolic import composite_expression, param_symbols
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation, model, box = derive("10*sin(0.05*x)"), Model(), Box()
    >>> params = derivation.analysis.resolve({})
    >>> evaluator = PathEvaluator(derivation, params, model)
    >>> points = np.array([[0.0, 5.0, 0.0], [10.0, -5.0, 1.0]])
    >>> check = CompositeCheck(worst=2)
    >>> _ = check.update(evaluator(*points.T)["vdot"], 0.0, points=points)
    >>> search = CounterexampleSearch(evaluator, None, composite_expression(derivation, model),
    ...                               param_symbols(derivation, params), mu=1.0, gain=1.0)
    >>> found = search.finish(check.finish())
    >>> round(found.max_vdot, 4), found.counterexample["proven_by_interval_arithmetic"]
    (41.7871, True)
    """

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


@dataclass
class AnyMuBound:
    """The bound that makes V = e²/2 + μχ̃²/2 a Lyapunov function for no μ, evaluated at its witness point.

    Attributes
    ----------
    claim
        The bound, in words.
    bound_applies
        False where the model limits the turn (the bound needs the unlimited course rate).
    e_threshold_m
        μηπ/(v_a − v_w): V̇ > 0 at χ = χ_t − π/2 beyond this error (m).
    point
        The witness (x, e, chi, chi_deg) at twice the threshold (at least 1 m), in the middle of the box's x range.
    vdot
        V̇ at the witness point.
    vdot_interval
        Rigorous ``[lo, hi]`` of V̇ there, or None where it cannot be enclosed.
    proven_by_interval_arithmetic
        The enclosure's lower end is positive.
    inside_box
        The witness's e is inside the box.

    Examples
    --------
    >>> from acvf_design.analysis.verify import AnyMuBound
    >>> bound = AnyMuBound(claim="Vdot > 0 once e > mu eta pi/(v_a - v_w)", bound_applies=True, e_threshold_m=0.63,
    ...                    point={"x": 0.0, "e": 1.26, "chi": -1.1}, vdot=10.0, vdot_interval=[9.9, 10.1],
    ...                    proven_by_interval_arithmetic=True, inside_box=True)
    >>> bound.to_dict()["vdot_interval"]
    [9.9, 10.1]
    """

    claim: str
    bound_applies: bool
    e_threshold_m: float
    point: dict[str, float]
    vdot: float
    vdot_interval: list[float] | None
    proven_by_interval_arithmetic: bool
    inside_box: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the keys of the result's ``composite.any_mu``)."""
        return jsonable({f.name: getattr(self, f.name) for f in fields(self)})


def any_mu_witness(
    evaluator: PathEvaluator,
    law: SlidingModeLaw,
    params: Mapping[str, float],
    model: Model,
    box: Box,
    composite_expr: sp.Expr,
    constants: Mapping[sp.Symbol, float],
) -> AnyMuBound:
    """The point where V̇ > 0 for this μ, from the bound that holds for every μ.

    The witness is at the middle of the box's x range, at χ = χ_t − π/2 and e twice the threshold
    μηπ/(v_a − v_w) (at least 1 m); V̇ there is evaluated and enclosed in interval arithmetic.

    Parameters
    ----------
    evaluator
        The closed loop on samples of (x, e, chi).
    law
        The sliding-mode law (its gain's name).
    params
        The resolved law parameters, with ``mu``.
    model
        Airspeed, wind and turn limits (the bound needs an unlimited course rate).
    box
        The verified box.
    composite_expr
        The composite V̇ as an expression (:func:`~acvf_design.analysis.verify.symbolic.composite_expression`).
    constants
        Its parameter symbols with their values (:func:`~acvf_design.analysis.verify.symbolic.param_symbols`).

    Returns
    -------
    AnyMuBound
        The bound, the witness point and V̇ there with its enclosure.

    Examples
    --------
    >>> from acvf_design.analysis.verify.counterexample import any_mu_witness
    >>> from acvf_design.analysis.verify.evaluate import PathEvaluator
    >>> from acvf_design.analysis.verify.symbolic import composite_expression, param_symbols
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation, model, box = derive("10*sin(0.05*x)"), Model(), Box()
    >>> params = derivation.analysis.resolve({})
    >>> bound = any_mu_witness(PathEvaluator(derivation, params, model), derivation.law, params, model, box,
    ...                        composite_expression(derivation, model), param_symbols(derivation, params))
    >>> round(bound.e_threshold_m, 4), bound.proven_by_interval_arithmetic, bound.inside_box  # pi / (10 - 5)
    (0.6283, True, True)
    """
    mu, gain = params["mu"], params[law.gain_name]
    floor = model.airspeed - model.wind_speed
    e_threshold = mu * gain * math.pi / floor
    x = 0.5 * (box.x[0] + box.x[1])
    e = max(2.0 * e_threshold, 1.0)
    chi_t = evaluator.point(x, 0.0, 0.0)["chi_d"]  # on the path (e = 0) chi_d = chi_t
    chi = chi_t - 0.5 * math.pi
    enclosure = interval_at(composite_expr, constants, x, e, chi)
    return AnyMuBound(
        claim="for every mu > 0: Vdot >= e (v_a - v_w) - mu eta pi > 0 at chi = chi_t - pi/2 once e > mu eta pi/(v_a - v_w)",
        bound_applies=not turn_limited(model),
        e_threshold_m=e_threshold,
        point={"x": x, "e": e, "chi": chi, "chi_deg": math.degrees(chi)},
        vdot=evaluator.point(x, e, chi)["vdot"],
        vdot_interval=list(enclosure) if enclosure else None,
        proven_by_interval_arithmetic=bool(enclosure and enclosure[0] > 0),
        inside_box=bool(box.e[0] <= e <= box.e[1]),
    )


@dataclass
class CounterexampleRun:
    """The closed loop flown from the counterexample state, with V = e²/2 + μχ̃²/2 along the run.

    Attributes
    ----------
    start
        The start (x, y, chi).
    duration_s, dt_s
        Horizon and RK4 step (s).
    settled, settling_time_s, final_error_m
        The run's metrics (settled: |e| <= 0.2 m from then on).
    v_start, v_max, t_v_max_s, v_end
        V at the start, its peak and when (s), and at the end.
    v_rises_first
        V grows over the first step (the proof's step fails there).

    Examples
    --------
    >>> from acvf_design.analysis.verify import CounterexampleRun
    >>> run = CounterexampleRun(start={"x": 0.0, "y": -5.0, "chi": 0.0}, duration_s=30.0, dt_s=0.005, settled=True,
    ...                         settling_time_s=4.7, final_error_m=0.01, v_start=12.9, v_max=21.4, t_v_max_s=0.48,
    ...                         v_rises_first=True, v_end=0.0)
    >>> run.to_dict()["settling_time_s"]
    4.7
    """

    start: dict[str, float]
    duration_s: float
    dt_s: float
    settled: bool
    settling_time_s: float | None
    final_error_m: float
    v_start: float
    v_max: float
    t_v_max_s: float
    v_rises_first: bool
    v_end: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the keys of the result's ``composite.run_from_counterexample``)."""
        return jsonable({f.name: getattr(self, f.name) for f in fields(self)})


def run_from_counterexample(
    derivation: Derivation, params: Mapping[str, float], model: Model, state: Mapping[str, float], duration: float, dt: float
) -> CounterexampleRun:
    """Fly the closed loop from ``state`` (its ``x``, ``y``, ``chi``) and record V = e²/2 + μχ̃²/2 along the run.

    V is read at every step (its peak and first rise are taken over all of them), from the compiled kernel where it
    can fly the run (:func:`~acvf_design.sim.simulate.simulate`), else from the single-run simulator.

    Parameters
    ----------
    derivation
        The law derived on an explicit path.
    params
        The resolved law parameters, with ``mu`` (the weight of V; not passed to the law).
    model
        Airspeed, wind and turn limits.
    state
        The start: ``x``, ``y`` (m) and ``chi`` (rad); other keys are ignored.
    duration
        Horizon of the run (s).
    dt
        RK4 step (s).

    Returns
    -------
    CounterexampleRun
        The start, the run's metrics and V along it.

    Examples
    --------
    >>> from acvf_design.analysis.verify.counterexample import run_from_counterexample
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation, model, box = derive("10*sin(0.05*x)"), Model(), Box()
    >>> params = derivation.analysis.resolve({})
    >>> run = run_from_counterexample(derivation, params, model, {"x": 0.0, "y": -5.0, "chi": 0.0}, duration=5.0, dt=5e-3)
    >>> run.settled, run.v_rises_first, run.v_max > run.v_start
    (True, True, True)
    """
    from acvf_design.sim.simulate import simulate

    law_params = {k: v for k, v in params.items() if k != "mu"}
    start = (state["x"], state["y"], state["chi"])
    run = simulate(derivation, start=start, model=model, params=law_params, duration=duration, dt=dt)
    h = run.history
    level = 0.5 * h["e"] ** 2 + 0.5 * params["mu"] * h["chi_tilde"] ** 2
    i = int(np.argmax(level))
    m = run.metrics
    return CounterexampleRun(
        start={"x": state["x"], "y": state["y"], "chi": state["chi"]},
        duration_s=duration,
        dt_s=dt,
        settled=m.settled,
        settling_time_s=m.settling_time_s,
        final_error_m=m.final_error_m,
        v_start=float(level[0]),
        v_max=float(level[i]),
        t_v_max_s=float(h["t"][i]),
        v_rises_first=bool(level[min(1, level.size - 1)] > level[0]),
        v_end=float(level[-1]),
    )


__all__ = [
    "MAX_REFINED",
    "RUN_DT_S",
    "AnyMuBound",
    "Counterexample",
    "CounterexampleRun",
    "CounterexampleSearch",
    "Refiner",
    "any_mu_witness",
    "run_from_counterexample",
]

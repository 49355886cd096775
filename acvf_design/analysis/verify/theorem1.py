"""What a Theorem 1 counterexample does and does not show, computed: V is no Lyapunov function for any μ, yet the run converges.

- :func:`any_mu_witness` — for every μ > 0 the composite V = e²/2 + μχ̃²/2 has V̇ > 0 somewhere: at
  χ = χ_t − π/2 (flying straight away from the path on its right) ė = |∇φ| v_g >= v_a − v_w, so
  e ė >= e (v_a − v_w), while μV̇₂ = −μηχ̃ switch(χ̃/ε) >= −μη|χ̃| >= −μηπ; hence
  V̇ >= e (v_a − v_w) − μηπ > 0 once e > μηπ/(v_a − v_w). The bound needs the unlimited course model; the
  witness point's V̇ is enclosed in interval arithmetic either way.
- :func:`fly_from` — the closed loop flown from a state (the counterexample), with V along the run: the
  proof's step fails there, but the run may still settle.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy as sp

from acvf_design.analysis.boxes import Box
from acvf_design.analysis.verify.evaluate import PathEvaluator, turn_limited
from acvf_design.analysis.verify.symbolic import interval_at
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model

#: Default horizon (s) and RK4 step (s) of the run from the counterexample state.
RUN_DURATION_S = 30.0
RUN_DT_S = 5e-3


def any_mu_witness(
    evaluator: PathEvaluator,
    law: SlidingModeLaw,
    params: Mapping[str, float],
    model: Model,
    box: Box,
    composite_expr: sp.Expr,
    constants: Mapping[sp.Symbol, float],
) -> dict[str, Any]:
    """The point where V̇ > 0 for this μ, from the bound that holds for every μ (JSON-ready)."""
    mu, gain = params["mu"], params[law.gain_name]
    floor = model.airspeed - model.wind_speed
    e_threshold = mu * gain * math.pi / floor
    x = 0.5 * (box.x[0] + box.x[1])
    e = max(2.0 * e_threshold, 1.0)
    chi_t = evaluator.point(x, 0.0, 0.0)["chi_d"]  # on the path (e = 0) chi_d = chi_t
    chi = chi_t - 0.5 * math.pi
    enclosure = interval_at(composite_expr, constants, x, e, chi)
    return {
        "claim": "for every mu > 0: Vdot >= e (v_a - v_w) - mu eta pi > 0 at chi = chi_t - pi/2 once e > mu eta pi/(v_a - v_w)",
        "bound_applies": not turn_limited(model),
        "e_threshold_m": e_threshold,
        "point": {"x": x, "e": e, "chi": chi, "chi_deg": math.degrees(chi)},
        "vdot": evaluator.point(x, e, chi)["vdot"],
        "vdot_interval": list(enclosure) if enclosure else None,
        "proven_by_interval_arithmetic": bool(enclosure and enclosure[0] > 0),
        "inside_box": bool(box.e[0] <= e <= box.e[1]),
    }


def fly_from(
    derivation: Derivation, params: Mapping[str, float], model: Model, state: Mapping[str, float], duration: float, dt: float
) -> dict[str, Any]:
    """Fly the closed loop from ``state`` (its ``x``, ``y``, ``chi``) and record V = e²/2 + μχ̃²/2 along the run (JSON-ready).

    V is read at every step (its peak and first rise are taken over all of them), from the compiled kernel where it
    can fly the run (:func:`~acvf_design.analysis.recorded.fly_recorded`: the single-run simulator's to ~1e-12).
    """
    from acvf_design.analysis.recorded import fly_recorded

    law_params = {k: v for k, v in params.items() if k != "mu"}
    start = (state["x"], state["y"], state["chi"])
    run = fly_recorded(derivation, start=start, model=model, params=law_params, duration=duration, dt=dt, record_dt=dt)
    h = run.history
    level = 0.5 * h["e"] ** 2 + 0.5 * params["mu"] * h["chi_tilde"] ** 2
    i = int(np.argmax(level))
    m = run.metrics
    return {
        "start": {"x": state["x"], "y": state["y"], "chi": state["chi"]},
        "duration_s": duration,
        "dt_s": dt,
        "settled": m.settled,
        "settling_time_s": m.settling_time_s,
        "final_error_m": m.final_error_m,
        "v_start": float(level[0]),
        "v_max": float(level[i]),
        "t_v_max_s": float(h["t"][i]),
        "v_rises_first": bool(level[min(1, level.size - 1)] > level[0]),
        "v_end": float(level[-1]),
    }


__all__ = ["RUN_DT_S", "RUN_DURATION_S", "any_mu_witness", "fly_from"]

"""What holds when Theorem 1's composite claim fails: the linearisation at the origin and the cascade argument.

:func:`local_mu_threshold` finds the weight μ above which the quadratic part of V̇ at the origin is
negative definite (sat law); :func:`cascade_section` states the bounds of the cascade (χ̃ reaches the
boundary layer in finite time, e stays bounded meanwhile, then Proposition 1 takes over).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from acvf_design.analysis.boxes import Box
from acvf_design.codegen.load import load_program
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model, ground_speed


def local_mu_threshold(derivation: Derivation, params: Mapping[str, float], model: Model, box: Box, n: int = 4097) -> dict[str, Any]:
    """Where the quadratic part of V̇ at the origin is negative definite (sat law).

    Near e = 0, χ̃ = 0: ė ≈ −a(s e + χ̃) with a = |∇φ| v_g and s = dχ_d/de at e = 0 (k for the
    arccosine field), and μχ̃ dχ̃/dt = −(μη/ε)χ̃², so V̇ ≈ −a s e² − a e χ̃ − (μη/ε) χ̃², negative
    definite iff μ > a ε /(4 s η). The threshold is the largest a/s over ``n`` points of the path in
    the box (sampled, so indicative). The sign law's −μη|χ̃| is first order and dominates near the
    origin for every μ > 0, so its threshold is 0.
    """
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    x = np.linspace(box.x[0], box.x[1], n)
    local = load_program(derivation.program.subset(("grad_norm", "chi_t", "ddelta_de"), name="acvf_local"))
    y = derivation.spec.evaluate(x)["f"]
    law_params = {k: v for k, v in params.items() if k in derivation.program.param_names}
    terms = local(x, y, np.zeros_like(x), np.ones_like(x), **law_params)
    grad, chi_t, slope = (np.broadcast_to(np.asarray(terms[key], dtype=float), x.shape) for key in ("grad_norm", "chi_t", "ddelta_de"))
    wind_x, wind_y = model.wind
    a = grad * ground_speed(chi_t, model.airspeed, wind_x, wind_y)
    ratio = a / slope
    i = int(np.argmax(ratio))
    out: dict[str, Any] = {
        "max_grad_norm": float(np.max(grad)),
        "a_at_max": float(a[i]),
        "slope_at_e0": float(slope[i]),
        "at_x": float(x[i]),
        "path_points": n,
    }
    if law.switching == "sat":
        out["threshold"] = float(ratio[i] * params["eps"] / (4 * params[law.gain_name]))
    else:
        out["threshold"] = 0.0
    return out


def cascade_section(
    law: SlidingModeLaw,
    gain: float,
    eps: float | None,
    model: Model,
    box: Box,
    local: Mapping[str, Any],
    identity_text: str | None,
    manifold_status: str,
) -> dict[str, Any]:
    """JSON-ready statement of the cascade: reaching time, decay rate in the layer, and the bound on e meanwhile."""
    v_max = model.airspeed + model.wind_speed
    if law.switching == "sat":
        assert eps is not None
        t_reach = (math.pi - eps) / gain if eps < math.pi else 0.0
        decay = gain / eps
    else:
        t_reach, decay = math.pi / gain, None
    e_max = max(abs(box.e[0]), abs(box.e[1]))
    return {
        "chi_tilde_dot": identity_text,
        "time_to_boundary_layer_s": t_reach,
        "decay_rate_in_layer_per_s": decay,
        "max_grad_norm_sampled": local["max_grad_norm"],
        "e_rate_bound_m_per_s": local["max_grad_norm"] * v_max,
        "e_bound_at_layer_m": e_max + local["max_grad_norm"] * v_max * t_reach,
        "manifold_status": manifold_status,
        "argument": (
            "chi~ obeys its own equation, independent of e: it reaches the boundary layer |chi~| <= eps within (pi - eps)/eta s "
            "and then decays like exp(-eta t/eps); over that finite time |edot| <= |grad phi| (v_a + v_w) keeps e bounded; on the "
            "manifold Proposition 1 makes e -> 0. The cascade (e-dynamics driven by a decaying chi~) is the argument that replaces "
            "Theorem 1's; the Monte Carlo runs check it from many starts. The tool does not prove the cascade step."
        ),
    }


__all__ = ["cascade_section", "local_mu_threshold"]

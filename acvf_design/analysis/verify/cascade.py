"""What holds when Theorem 1's composite claim fails: the linearisation at the origin and the cascade argument.

:func:`local_mu_threshold` finds the weight μ above which the quadratic part of V̇ at the origin is
negative definite (sat law, sampled along the path: indicative); :func:`cascade_section` checks the
cascade — χ̃ reaches the boundary layer in a bounded time and decays, and the e-subsystem driven by χ̃
is input-to-state stable with a computed gain — and states what it proves.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy as sp
from flint import arb

from acvf_design import symbols as sym
from acvf_design.analysis.boxes import Box
from acvf_design.analysis.interval import Interval, IntervalDomainError, IntervalUnsupported, interval, interval_eval
from acvf_design.analysis.verify.claims import CascadeClaim
from acvf_design.analysis.verify.violations import STATUS_CERTIFIED, STATUS_NOT_ATTEMPTED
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

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).
    params
        The resolved law parameters (``eps`` and the gain η are read for the sat law).
    model
        Airspeed and wind (the ground speed along the path).
    box
        The verified box; its x range is sampled.
    n
        Points of the path sampled over the box's x range.

    Returns
    -------
    dict
        ``threshold`` (μ above which the quadratic part is negative definite; 0 under the sign law),
        ``max_grad_norm`` (largest |∇φ| sampled), ``a_at_max`` (a = |∇φ| v_g, m/s, where a/s is largest),
        ``slope_at_e0`` (s there, 1/m), ``at_x`` (its x, m) and ``path_points`` (``n``).

    Examples
    --------
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.analysis.verify.cascade import local_mu_threshold
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation = derive("10*sin(0.05*x)")
    >>> local = local_mu_threshold(derivation, derivation.analysis.resolve({}), Model(), Box(), n=257)
    >>> round(local["threshold"], 3), local["at_x"], local["slope_at_e0"]
    (34.907, 0.0, 0.12)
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


def _up(ball: arb) -> float:
    """A float at or above every point of ``ball`` (the interval module's outward rounding)."""
    return Interval.of_balls(ball).hi


def grad_norm_bound(derivation: Derivation, x_range: tuple[float, float], pieces: int = 64) -> float | None:
    """A rigorous upper bound of |∇φ| = sqrt(1 + f'(x)²) over ``x_range`` (interval enclosures on ``pieces`` sub-intervals), or None.

    Parameters
    ----------
    derivation
        A law derived on an explicit path y = f(x) (its path expression is differentiated).
    x_range
        ``(lo, hi)`` of x (m).
    pieces
        Sub-intervals of ``x_range``, each enclosed on its own (more: a tighter bound).

    Returns
    -------
    float or None
        The bound (at least 1), or None where f' cannot be enclosed on some piece (undefined there, or
        a function interval arithmetic does not support).

    Examples
    --------
    >>> from acvf_design.analysis.verify.cascade import grad_norm_bound
    >>> from acvf_design.laws.derive import derive
    >>> round(grad_norm_bound(derive("10*sin(0.05*x)"), (-150.0, 150.0)), 6)  # sqrt(1 + 0.5**2)
    1.118034
    """
    slope = sp.diff(derivation.spec.expr, sym.x)
    grad = sp.sqrt(1 + slope**2)
    edges = np.linspace(x_range[0], x_range[1], pieces + 1)
    best = 1.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        try:
            best = max(best, interval_eval(grad, {sym.x: interval(float(lo), float(hi))}).hi)
        except (IntervalDomainError, IntervalUnsupported):
            return None
    return best


def cascade_section(
    law: SlidingModeLaw,
    gain: float,
    eps: float | None,
    model: Model,
    box: Box,
    local: Mapping[str, Any],
    reaching_proof: Mapping[str, Any],
    manifold_proof: Mapping[str, Any],
    grad_bound: float | None,
) -> CascadeClaim:
    """The cascade argument, checked: what it proves about convergence, with its constants as rigorous upper bounds.

    The argument (sat law; the sign law reaches χ̃ = 0 in finite time instead of decaying):

    1. χ̃ obeys dχ̃/dt = −η sat(χ̃/ε) on its own (``reaching_proof``, symbolic along the vector field), so
       |χ̃| <= ε after at most T₁ = (π − ε)/η and |χ̃(t)| <= ε exp(−(η/ε)(t − T₁)) afterwards.
    2. V̇₁ = e ė with ė = |∇φ| v_g(χ) sin(χ_t − χ). On the manifold e ė = −|e| |∇φ| (1 − e^{−k|e|}) v_g(χ_d)
       (``manifold_proof``, symbolic) and off it the mean-value theorem in χ gives
       |ė − ė_manifold| <= |∇φ| L |χ̃| with L = v_a + v_w + v_w (1 + v_w/sqrt(v_a² − v_w²)) >= sup |d/dχ (v_g sin(χ_t − χ))|.
       So V̇₁ <= −|e| |∇φ| ((1 − e^{−k|e|})(v_a − v_w) − L|χ̃|): e² decreases whenever
       |e| > γ(|χ̃|) = −ln(1 − c|χ̃|)/k, c = L/(v_a − v_w) — an ISS gain, valid once |χ̃| < 1/c.
    3. |χ̃| < 1/c from T₂ on (computed), and decreases; before T₂ |ė| <= G (v_a + v_w), G >= |∇φ| on the
       box's x-range (interval enclosure). Hence e(t) → 0 and χ̃(t) → 0 from every start.

    Parameters
    ----------
    law
        The sliding-mode law (its ``switching``: ``sat`` or ``sign``).
    gain
        The switching gain η (rad/s).
    eps
        The boundary layer ε (rad) of the sat law; None under the sign law.
    model
        Airspeed and wind (v_a, v_w of the constants).
    box
        The verified box (its e range bounds |e| before T₂).
    local
        The result of :func:`local_mu_threshold` (its ``max_grad_norm`` is reported).
    reaching_proof
        The record of :func:`~acvf_design.analysis.verify.symbolic.reaching_field_proof`.
    manifold_proof
        The record of :func:`~acvf_design.analysis.verify.symbolic.manifold_sign_proof`.
    grad_bound
        G of :func:`grad_norm_bound` on the box's x range, or None (the e bounds are then None).

    Returns
    -------
    CascadeClaim
        ``certified`` with the constants, or ``not_attempted`` with the ``reason`` naming the proofs
        that did not hold.

    Examples
    --------
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.analysis.verify.cascade import cascade_section, grad_norm_bound, local_mu_threshold
    >>> from acvf_design.analysis.verify.symbolic import manifold_sign_proof, reaching_field_proof
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation, model, box = derive("10*sin(0.05*x)"), Model(), Box()
    >>> params = derivation.analysis.resolve({})
    >>> local = local_mu_threshold(derivation, params, model, box, n=257)
    >>> proofs = reaching_field_proof(derivation, model), manifold_sign_proof(derivation)
    >>> claim = cascade_section(derivation.law, 1.0, 1.0, model, box, local, *proofs, grad_norm_bound(derivation, box.x))
    >>> claim.status, round(claim.time_to_boundary_layer_s, 4)  # (pi - eps)/eta
    ('certified', 2.1416)
    >>> cascade_section(derivation.law, 1.0, 1.0, model, box, local, {"status": "undecided"}, proofs[1], None).reason
    'the reaching identity along the vector field (not proven)'
    """
    missing = [
        name
        for name, proof in (
            ("the reaching identity along the vector field (not proven)", reaching_proof),
            ("Proposition 1's factorisation (not proven)", manifold_proof),
        )
        if proof.get("status") != STATUS_CERTIFIED
    ]
    if not (
        manifold_proof.get("factor_squared_is_1_plus_fprime_squared")
        and manifold_proof.get("e_dot_is_v_g_times_fprime_cos_chi_minus_sin_chi")
    ):
        missing.append("the form edot = |grad phi| v_g sin(chi_t - chi) with |grad phi| = sqrt(1 + f'^2) (not shown)")
    if missing:
        return CascadeClaim(status=STATUS_NOT_ATTEMPTED, reason=" and ".join(missing))
    va, vw = arb(model.airspeed), arb(model.wind_speed)
    lipschitz = va + vw + vw * (1 + vw / (va * va - vw * vw).sqrt())
    # q (the program's |grad phi|) may differ from sqrt(1 + f'^2) by float rounding: q^2 >= (1 + f'^2)(1 - d), so c grows by 1/sqrt(1 - d)
    offset = arb(manifold_proof.get("factor_squared_offset") or 0.0)
    c = lipschitz / (va - vw) / (1 - offset).sqrt()
    c_up = _up(c)
    threshold = 1.0 / c_up  # a float at or below 1/c (c rounded up)
    eta = arb(gain)
    if law.switching == "sat":
        assert eps is not None
        layer = arb(eps)
        t_reach = max(arb(0), (arb.pi() - layer) / eta)
        if threshold >= eps:
            t_iss = max(arb(0), (arb.pi() - arb(threshold)) / eta)
        else:
            t_iss = t_reach + layer / eta * (layer / arb(threshold)).log()
        decay = _up(eta / layer)
    else:
        t_reach = arb.pi() / eta
        t_iss = max(arb(0), (arb.pi() - arb(threshold)) / eta)
        decay = None
    e_max = max(abs(box.e[0]), abs(box.e[1]))
    return CascadeClaim(
        status=STATUS_CERTIFIED,
        scope="every start (x0, e0, chi0) on y = f(x) while f is C^2 where flown; the e bound before T2 on the box's x-range",
        time_to_boundary_layer_s=_up(t_reach),
        decay_rate_in_layer_per_s=decay,
        course_lipschitz_m_per_s=_up(lipschitz),
        iss_constant_per_rad=c_up,
        iss_gain="|e| decreases whenever |e| > -ln(1 - c|chi~|)/k (c = iss_constant_per_rad)",
        chi_tilde_iss_threshold_rad=threshold,
        time_to_iss_region_s=_up(t_iss),
        grad_norm_bound=grad_bound,
        e_rate_bound_m_per_s=None if grad_bound is None else _up(arb(grad_bound) * (va + vw)),
        e_bound_until_iss_region_m=None if grad_bound is None else _up(arb(e_max) + arb(grad_bound) * (va + vw) * t_iss),
        max_grad_norm_sampled=local["max_grad_norm"],
    )


__all__ = ["cascade_section", "grad_norm_bound", "local_mu_threshold"]

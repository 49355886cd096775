"""Symbolic proofs on an explicit path y = f(x): the sign of V̇₁ on the manifold, and the reaching identity along the vector field.

Both proofs split the error's sign (e = σε with ε > 0 a positive symbol, σ = ±1, and y = f(x) − e), so
``Abs`` and ``sign`` disappear, and then reduce with SymPy's assumption-respecting rewrites only
(``expand``, ``expand_trig``, ``powdenest``, ``powsimp``, ``cancel`` — never ``force=True``):

- **Proposition 1** (:func:`manifold_sign_proof`): V̇₁ on χ = χ_d divided by −ε·v_g·(1 − e^{−kε}) reduces
  to a factor q(x) that SymPy proves positive, or a root sqrt(A) with A − (1 + f′²) expanding to a
  number d, |d| < 1/2 (0, or the rounding of float coefficients: recorded), so A >= 1 − |d| > 0. So
  V̇₁ = −|e|·√(1 + f′²)·(1 − e^{−k|e|})·v_g(χ_d) with v_g ≥ v_a − v_w > 0 (the wind triangle's minimum):
  V̇₁ < 0 for every x where f is defined, every e ≠ 0, every k > 0 and every wind below the airspeed.
- **Reaching condition** (:func:`reaching_field_proof`): dχ̃/dt is computed by differentiating
  χ̃ = wrap(χ − χ_d(x, y)) along the closed-loop vector field — ẋ = v_g cos χ, ẏ = v_g sin χ, and the
  course rate the model flies (:func:`~acvf_design.sim.model.course_rate` of the law's χ_c) — not from
  the program's own χ̇_d term; the residual dχ̃/dt + η·switch(χ̃/ε) is reduced to 0 (with
  e^{kε} = 1 + W, W > 0).

Where the reduction does not reach the form (an expression too large for :data:`SYMBOLIC_BUDGET_OPS`,
or a residual SymPy cannot cancel) the proof is ``undecided`` and the caller falls back to interval
certificates or samples, saying which.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from acvf_design import symbols as S
from acvf_design.analysis.verify.common import STATUS_CERTIFIED, STATUS_NOT_ATTEMPTED, STATUS_UNDECIDED
from acvf_design.analysis.verify.evaluate import turn_limited
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.base import sat
from acvf_design.laws.derive import Derivation
from acvf_design.sim.closed_loop import SymbolicNamespace
from acvf_design.sim.model import Model, course_rate, crab_cosine

#: The largest expression (``sympy.count_ops``) the symbolic proofs take on; larger ones are left to intervals.
SYMBOLIC_BUDGET_OPS = 3000
#: The positive magnitude of the error in the proofs (e = ±ε).
EPS_POS = sp.Symbol("epsilon_e", positive=True)
_W = sp.Symbol("W_pos", positive=True)
_VG = sp.Symbol("v_g_pos", positive=True)

MANIFOLD_SCOPE = "every x where f and f' are defined, every e != 0, every k > 0, every wind speed below the airspeed"
REACHING_SCOPE = "every state with e != 0 off the wrap chi~ = pi, every k, eta, eps, alpha > 0 and every wind below the airspeed"


def _no_expm1(expr: sp.Expr) -> sp.Expr:
    return expr.replace(lambda n: n.func.__name__ == "expm1", lambda n: sp.exp(n.args[0]) - 1)


def _on_side(expr: sp.Expr, derivation: Derivation, sign: int) -> sp.Expr:
    """``expr`` at e = sign·ε (y = f(x) − e), with expm1 written as exp − 1."""
    return _no_expm1(expr.xreplace({S.y: derivation.spec.expr - sign * EPS_POS}))


def _too_large(*exprs: sp.Expr) -> bool:
    return sum(sp.count_ops(e) for e in exprs) > SYMBOLIC_BUDGET_OPS


def manifold_sign_proof(derivation: Derivation) -> dict[str, Any]:
    """The symbolic proof that V̇₁ < 0 on χ = χ_d for every x and e ≠ 0 (JSON-ready; ``status`` certified or undecided)."""
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    expr = derivation.analysis.expression("v1dot_manifold")
    out: dict[str, Any] = {
        "method": "symbolic (SymPy): V1dot / (-|e| v_g (1 - exp(-k|e|))) = q(x) with q > 0 and q^2 = 1 + f'^2",
        "identity": "V1dot = -|e| sqrt(1 + f'^2) (1 - exp(-k|e|)) v_g(chi_d), v_g >= v_a - v_w > 0",
    }
    if _too_large(expr):
        return {**out, "status": STATUS_NOT_ATTEMPTED, "reason": f"the expression has more than {SYMBOLIC_BUDGET_OPS} operations"}
    k = law.param_symbol("k") if any(p.name == "k" for p in law.params) else None
    if k is None or not k.is_positive:
        return {**out, "status": STATUS_NOT_ATTEMPTED, "reason": "the law has no positive gain k"}
    slope = sp.diff(derivation.spec.expr, S.x)
    factors, offsets = [], []
    for sign in (1, -1):
        side = _on_side(expr, derivation, sign).xreplace({S.v_g: _VG})
        q = sp.cancel(sp.powsimp(side / (-EPS_POS * _VG * (1 - sp.exp(-k * EPS_POS)))))
        # q = sqrt(A) (a principal root) with A - (1 + f'^2) a number d, |d| < 1/2 (float rounding of the
        # coefficients): then A >= 1 - |d| > 0; or SymPy shows q > 0 directly
        offset = sp.expand(q**2 - 1 - slope**2) if q.is_Pow and q.exp == sp.Rational(1, 2) else None
        root = offset is not None and offset.is_number and abs(float(offset)) < 0.5
        if q.free_symbols - {S.x} or not (q.is_positive is True or root):
            return {
                **out,
                "status": STATUS_UNDECIDED,
                "reason": f"for e {'>' if sign > 0 else '<'} 0 the quotient {q} is not shown positive",
            }
        factors.append(q)
        offsets.append(abs(float(offset)) if root else None)
    square = all(o is not None for o in offsets)
    # off the manifold: edot = v_g (f' cos chi - sin chi) = |grad phi| v_g sin(chi_t - chi), the form the cascade bounds
    e_dot = derivation.analysis.expression("e_dot").xreplace({S.y: derivation.spec.expr - EPS_POS})
    off_form = sp.expand(sp.expand_trig(e_dot - S.v_g * (slope * sp.cos(S.chi) - sp.sin(S.chi)))) == 0
    return {
        **out,
        "status": STATUS_CERTIFIED,
        "factor": str(factors[0]),
        "factor_squared_is_1_plus_fprime_squared": bool(square),
        "factor_squared_offset": max(offsets) if square else None,
        "e_dot_is_v_g_times_fprime_cos_chi_minus_sin_chi": bool(off_form),
        "same_factor_both_sides": bool(sp.expand(factors[0] - factors[1]) == 0),
        "scope": MANIFOLD_SCOPE,
    }


def field_residual(derivation: Derivation, model: Model, command: sp.Expr | None = None) -> sp.Expr:
    """dχ̃/dt along the closed-loop vector field plus η·switch(χ̃/ε), in x, y, χ, v_g and the gains (0 when (18) holds exactly).

    ``command`` replaces the program's χ_c (to check that a wrong command is caught).
    """
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    program = derivation.program
    chi_d = program.expression("chi_d")
    chi_c = program.expression("chi_c") if command is None else command
    chi_tilde = derivation.analysis.expression("chi_tilde")
    alpha, gain = law.param_symbol("alpha"), law.param_symbol(law.gain_name)
    wind_x, wind_y = model.wind
    cos_crab = crab_cosine(S.chi, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), SymbolicNamespace)
    rate = course_rate(
        S.chi,
        chi_c,
        alpha,
        S.v_g,
        model.a_max,
        SymbolicNamespace,
        bank_limit=model.bank_limit,
        cos_crab=cos_crab if model.bank_limit is not None else None,
    )
    chi_d_rate = sp.diff(chi_d, S.x) * S.v_g * sp.cos(S.chi) + sp.diff(chi_d, S.y) * S.v_g * sp.sin(S.chi)
    switched = sat(chi_tilde / law.param_symbol("eps")) if law.switching == "sat" else sp.sign(chi_tilde)
    return rate - chi_d_rate + gain * switched


def reaching_field_proof(derivation: Derivation, model: Model, command: sp.Expr | None = None) -> dict[str, Any]:
    """The symbolic proof of dχ̃/dt = −η·switch(χ̃/ε) along the closed-loop vector field (JSON-ready; ``command``: see :func:`field_residual`)."""
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    out: dict[str, Any] = {
        "method": "symbolic (SymPy): d/dt wrap(chi - chi_d(x, y)) = chi_dot - grad(chi_d).(v_g cos chi, v_g sin chi), "
        "chi_dot the model's course rate for the law's chi_c; the residual + eta switch(chi~/eps) reduced to 0 on each side e = +-epsilon",
    }
    if turn_limited(model):
        return {
            **out,
            "status": STATUS_NOT_ATTEMPTED,
            "reason": "the model limits the turn (a_max or bank_limit): where it binds, (18) does not hold",
        }
    residual = field_residual(derivation, model, command)
    if _too_large(residual):
        return {**out, "status": STATUS_NOT_ATTEMPTED, "reason": f"the expression has more than {SYMBOLIC_BUDGET_OPS} operations"}
    k = law.param_symbol("k")
    for sign in (1, -1):
        side = sp.expand(sp.expand_trig(sp.expand(_on_side(residual, derivation, sign))))
        side = side.subs(sp.exp(-EPS_POS * k), 1 / (1 + _W)).subs(sp.exp(EPS_POS * k), 1 + _W)
        reduced = sp.cancel(sp.together(sp.powsimp(sp.powdenest(side))))
        if reduced != 0:
            return {**out, "status": STATUS_UNDECIDED, "reason": f"for e {'>' if sign > 0 else '<'} 0 the residual did not reduce to 0"}
    return {**out, "status": STATUS_CERTIFIED, "scope": REACHING_SCOPE}


__all__ = [
    "EPS_POS",
    "MANIFOLD_SCOPE",
    "REACHING_SCOPE",
    "SYMBOLIC_BUDGET_OPS",
    "field_residual",
    "manifold_sign_proof",
    "reaching_field_proof",
]

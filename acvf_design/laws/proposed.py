"""The paper's law: the arccosine vector field (7) with the sliding-mode course command (19) or (16)."""

from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import expm1

from acvf_design.laws.base import ALPHA, SlidingModeLaw
from acvf_design.program import Param

K = Param("k", 0.12, "vector-field gain k of eq. (7), 1/m", "paper §IV (k = 0.12)")
ETA = Param("eta", 1.0, "sliding-mode gain η of eq. (19), rad/s", "paper §IV (η = 1)")
EPS = Param("eps", 1.0, "boundary-layer width ε of eq. (19), rad", "paper §IV (ε = 1)")


def arccosine_profile(e: sp.Symbol, k: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
    """``delta(e) = sign(e) (pi/2 - acos(1 - exp(-k|e|)))`` and its slope, in stable form.

    ``pi/2 - acos(u) = asin(u)`` and ``1 - exp(-k|e|) = -expm1(-k|e|)``, so
    ``delta = sign(e) asin(-expm1(-k|e|))``; the slope ``k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2)``
    is written ``k sqrt(E/(2 - E))`` with ``E = exp(-k|e|)``, finite at e = 0 and at |e| = 1e4.
    """
    big_e = sp.exp(-k * sp.Abs(e))
    delta = sp.sign(e) * sp.asin(-expm1(-k * sp.Abs(e)))
    slope = k * sp.sqrt(big_e / (2 - big_e))
    return delta, slope


class ProposedLaw(SlidingModeLaw):
    """Arccosine vector field with the saturated sliding-mode command, eqs. (7) and (19)."""

    name = "proposed"
    title = "arccosine vector field, sliding-mode course command with sat (eqs. 7, 19)"
    citation = "Pal & Hota, 'Arccosine Vector Field Guidance for Curvilinear Path Following of UAVs'"
    params = (K, ETA, EPS, ALPHA)
    gain_name = "eta"
    switching = "sat"

    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        return arccosine_profile(e, self.param_symbol("k"))


class ProposedSignLaw(ProposedLaw):
    """Arccosine vector field with the discontinuous sign command, eqs. (7) and (16)."""

    name = "proposed-sign"
    title = "arccosine vector field, sliding-mode course command with sign (eqs. 7, 16)"
    params = (K, ETA, ALPHA)
    switching = "sign"

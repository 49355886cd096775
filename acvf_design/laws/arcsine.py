"""RECONSTRUCTION of the arcsine vector field of Shivam & Ratnoo (the paper's reference [19]).

The published formula, commanded-course law and parameter values of [19] are NOT available to this
project; what is here is our reconstruction, labelled as such everywhere it appears
(``Law.reconstruction = True``; the generated code, ``acvf laws``, the comparison rows and the report
say so). The paper's published Table I row (4.63 s, 1121.1 m²/s³) is kept beside our number, never
replaced by it.

Why this argument: the proposed law's offset is already an arcsine, because
π/2 − acos(1 − e^{−k|e|}) = asin(1 − e^{−k|e|}), so an "arcsine field" that is not the proposed law must
differ in the ARGUMENT of the arcsine. We take the simplest bounded, odd, smooth rational argument with
the same slope k at the path:

    χ_d = χ_t + asin(k e / (1 + k|e|)),
    dχ_d/de = k / ((1 + k|e|) sqrt(1 + 2k|e|))      (finite everywhere; k at e = 0).

The offset tends to ±π/2 algebraically (like 1/|e|, as an atan field does) instead of exponentially as
the proposed field does. A saturated linear argument asin(sat(k e)) was rejected: its slope
k/sqrt(1 − (ke)²) is unbounded at |e| = 1/k, which demands an unbounded turn rate as the vehicle enters
the band. The field is flown with the same sliding-mode command (19) as the proposed law and the same
η = 1, ε = 1 (paper §IV), so that the comparison isolates the shape of the field.
"""

from __future__ import annotations

import sympy as sp

from acvf_design.laws.base import ALPHA, SlidingModeLaw
from acvf_design.program import Param

K = Param("k", 0.12, "vector-field gain k (slope of the offset at e = 0), 1/m", "paper Table I (k = 0.12 for every law)")
ETA = Param("eta", 1.0, "sliding-mode gain η, rad/s", "RECONSTRUCTION: the paper's η = 1 (§IV); [19]'s value is not available")
EPS = Param("eps", 1.0, "boundary-layer width ε, rad", "RECONSTRUCTION: the paper's ε = 1 (§IV); [19]'s value is not available")


class ArcsineLaw(SlidingModeLaw):
    """Reconstructed arcsine field asin(k e/(1 + k|e|)) with the sliding-mode command (19) [RECONSTRUCTION]."""

    name = "arcsine"
    title = "arcsine vector field chi_t + asin(k e/(1 + k|e|)) -- RECONSTRUCTION of [19], sliding-mode command with sat"
    citation = "after Shivam & Ratnoo (paper ref. [19]); formula not available -- reconstruction by acvf_design"
    params = (K, ETA, EPS, ALPHA)
    reconstruction = True
    gain_name = "eta"
    switching = "sat"

    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        k = self.param_symbol("k")
        ke = k * sp.Abs(e)
        return sp.asin(k * e / (1 + ke)), k / ((1 + ke) * sp.sqrt(1 + 2 * ke))

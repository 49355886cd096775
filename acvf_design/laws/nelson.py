"""Nelson, Barber, McLain & Beard (2007) vector field, adapted to curved paths, with their sliding-mode command.

Source: D. R. Nelson, D. B. Barber, T. W. McLain, R. W. Beard, "Vector Field Path Following for Miniature
Air Vehicles", IEEE Trans. Robotics 23(3), 2007 (the paper's reference [11]).

For a straight line of course χ_q the field is χ_d = χ_q − χ∞(2/π)atan(k e_py) with the cross-track error
e_py positive to the LEFT of the line. In this toolkit's convention e = f(x) − y > 0 means the vehicle is
to the right of the path (the path is to the left of travel), so the same field reads

    χ_d = χ_t + χ∞ (2/π) atan(k e),        0 < χ∞ ≤ π/2,

with the line's course χ_q replaced by the path tangent χ_t (the natural curved-path adaptation; the paper
compares against it on the sinusoid). Nelson's sliding-mode course command for χ̇ = α(χ_c − χ) requires
dχ̃/dt = −κ sat(χ̃/ε), i.e.

    χ_c = χ + (χ̇_t + (dχ_d/de) ė − κ sat(χ̃/ε)) / α,    dχ_d/de = χ∞ (2/π) k / (1 + (k e)²),

which is :class:`~acvf_design.laws.base.SlidingModeLaw` with the gain called ``kappa``.

Parameters: k = 0.12 1/m (the paper's Table I sets the VF gain of every law to 0.12), χ∞ = π/2,
κ = π/2 rad/s and ε = 0.1 rad. The last three are the values used by third-party reimplementations
(``docs/baselines.md``); they could not be checked against the 2007 paper itself. The studies
(:mod:`acvf_design.studies.sensitivity`) sweep κ and ε because the published row depends on them.
"""

from __future__ import annotations

import math

import sympy as sp

from acvf_design.laws.base import ALPHA, SlidingModeLaw
from acvf_design.program import Param

K = Param("k", 0.12, "vector-field gain k, 1/m", "paper Table I (k = 0.12 for every law)")
CHI_INF = Param(
    "chi_inf",
    math.pi / 2,
    "approach course far from the path χ∞, rad (0 < χ∞ ≤ π/2)",
    "Nelson et al. 2007 (χ∞ ≤ π/2); π/2 as in third-party reimplementations",
)
KAPPA = Param(
    "kappa",
    math.pi / 2,
    "sliding-mode gain κ, rad/s",
    "third-party reimplementations of Nelson et al. 2007 (docs/baselines.md); not verified against the paper",
)
EPS = Param(
    "eps",
    0.1,
    "boundary-layer width ε of sat(χ̃/ε), rad",
    "third-party reimplementations of Nelson et al. 2007 (docs/baselines.md); not verified against the paper",
)


class NelsonLaw(SlidingModeLaw):
    """Nelson et al. (2007) atan vector field on the path tangent, sliding-mode command with sat (κ, ε)."""

    name = "nelson"
    title = "Nelson et al. vector field chi_t + chi_inf (2/pi) atan(k e), sliding-mode command with sat"
    citation = "Nelson, Barber, McLain, Beard, 'Vector Field Path Following for Miniature Air Vehicles', IEEE T-RO 23(3), 2007"
    params = (K, CHI_INF, KAPPA, EPS, ALPHA)
    gain_name = "kappa"
    switching = "sat"

    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        k, chi_inf = self.param_symbol("k"), self.param_symbol("chi_inf")
        scale = chi_inf * 2 / sp.pi
        return scale * sp.atan(k * e), scale * k / (1 + (k * e) ** 2)

"""Carrot chasing (virtual target point) as in the survey of Sujit, Saripalli & Sousa (2014).

Source: P. B. Sujit, S. Saripalli, J. B. Sousa, "Unmanned Aerial Vehicle Path Following: A Survey and
Analysis of Algorithms for Fixed-Wing Unmanned Aerial Vehicles", IEEE Control Systems Magazine 34(1),
2014 (the survey's carrot-chasing algorithm for lines and orbits; the paper's reference [1] family).

A virtual target ("carrot") is placed a distance δ AHEAD ALONG THE PATH of the closest point; the desired
course points at it and the course rate is proportional to the course error:

    χ_d = atan2(y_t − y, x_t − x),      χ̇ = κ wrap(χ_d − χ).

The closest point is found by 5 safeguarded Newton steps and the carrot by 3 Newton steps on the arc
length (5-point Gauss-Legendre quadrature of sqrt(1 + f'²)), all fixed program steps
(:mod:`acvf_design.laws.closest`). The survey's acceleration limit u_max is not applied by the law (use
the model's ``a_max``).

Parameters: κ = 0.75 1/s and δ = 25 m. The survey's own values could not be checked here; κ = 0.75 and
δ = 50 m at v_a = 20 m/s are those of a public reimplementation of the survey's algorithm
(github.com/komxun/Carrot-Chasing-Algorithm-CCA); δ is scaled to the same 2.5 s look-ahead at this
toolkit's 10 m/s.
"""

from __future__ import annotations

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.geometry.level_set import Geometry
from acvf_design.laws.base import ALPHA, CHI_C, CHI_D, CHI_TILDE, OMEGA, Law, wrap
from acvf_design.laws.closest import closest_point, point_ahead_along, require_explicit
from acvf_design.program import Param

KAPPA = Param(
    "kappa",
    0.75,
    "course-rate gain κ, 1/s",
    "public reimplementation of Sujit et al. 2014's carrot chasing (komxun/Carrot-Chasing-Algorithm-CCA)",
)
DELTA = Param(
    "delta",
    25.0,
    "carrot distance δ ahead of the closest point along the path, m",
    "50 m at 20 m/s in the same reimplementation, scaled to 2.5 s at 10 m/s",
)


class CarrotLaw(Law):
    """Carrot chasing: aim at the path point δ ahead (along the path) of the closest point, χ̇ = κ(χ_d − χ).

    Examples
    --------
    >>> [(p.name, p.default) for p in CarrotLaw.params][:2]
    [('kappa', 0.75), ('delta', 25.0)]
    """

    name = "carrot"
    title = "carrot chasing: virtual target delta ahead along the path, chi_dot = kappa (chi_d - chi)"
    citation = (
        "Sujit, Saripalli, Sousa, 'Unmanned Aerial Vehicle Path Following: A Survey and Analysis of Algorithms', IEEE CSM 34(1), 2014"
    )
    params = (KAPPA, DELTA, ALPHA)

    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        require_explicit(geometry, self.name)
        kappa, delta, alpha = (p.symbol for p in self.params)
        proj = closest_point(geometry)
        steps = list(proj.steps)
        carrot_steps, x_t, y_t = point_ahead_along(geometry, proj, delta)
        steps += carrot_steps
        steps += [
            (CHI_D, sp.atan2(y_t - sym.y, x_t - sym.x)),
            (CHI_TILDE, wrap(sym.chi - CHI_D)),
            (OMEGA, -kappa * CHI_TILDE),
            (CHI_C, sym.chi + OMEGA / alpha),
        ]
        return steps

    def extra_outputs(self) -> tuple[str, ...]:
        return ("omega", "cp_xc", "cp_distance", "cp_residual", "carrot_xt", "carrot_yt")


__all__ = ["CarrotLaw"]

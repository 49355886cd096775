"""LQR on the linearised cross-track / course-error dynamics, with the path-curvature feed-forward χ̇_t.

Design (python-control ``lqr``): about on-path flight at the nominal ground speed V, with the normal
distance d (> 0 with the path to the left of travel: d = e/|∇φ| = e cos χ_t for y = f(x)) and the course
error ψ = χ − χ_t,

    ḋ = V sin(χ_t − χ) ≈ −V ψ,     ψ̇ = ω − χ̇_t = v,

so A = [[0, −V], [0, 0]], B = [[0], [1]], and v = −K [d, ψ] minimises ∫ (x'Qx + v'Rv) dt. The law is

    ω = χ̇_t + k_d d − k_χ wrap(χ − χ_t),     k_d = −K₁ > 0,  k_χ = K₂,     χ_c = χ + ω/α;

its implied desired course (reported as ``chi_d``) is χ_t + (k_d/k_χ) d, where ω = χ̇_t.

Weights by Bryson's rule: largest acceptable d = 5 m, ψ = 0.5 rad and v = 0.5 rad/s, i.e.
Q = diag(1/25, 4), R = 4, at V = 10 m/s (the paper's airspeed, the ground speed in calm air). This gives
K = [−0.1, √3] (ω_n = 1 rad/s, ζ = 0.87); :func:`design_gains` recomputes them with ``control.lqr`` for
other weights or speeds, and a test checks that the defaults are its output.
"""

from __future__ import annotations

import math

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError
from acvf_design.geometry.level_set import CHI_T, CHI_T_DOT, GRAD, PATH_ERROR, Geometry
from acvf_design.laws.base import ALPHA, CHI_C, CHI_D, CHI_TILDE, OMEGA, Law, wrap
from acvf_design.program import Param

#: The design point and Bryson weights of the default gains.
V_NOMINAL = 10.0
Q_WEIGHTS = (1.0 / 25.0, 4.0)
R_WEIGHT = 4.0

KD = Param(
    "k_d",
    0.1,
    "cross-track gain k_d = −K₁, rad/(s m)",
    "python-control lqr, Q = diag(1/25, 4), R = 4 (Bryson: 5 m, 0.5 rad, 0.5 rad/s), V = 10 m/s",
)
KCHI = Param(
    "k_chi",
    math.sqrt(3.0),
    "course-error gain k_χ = K₂, 1/s",
    "python-control lqr, Q = diag(1/25, 4), R = 4 (Bryson: 5 m, 0.5 rad, 0.5 rad/s), V = 10 m/s",
)

NORMAL_DISTANCE = sym.real("lqr_distance")
COURSE_ERROR = sym.real("lqr_course_error")


def design_gains(v_nominal: float = V_NOMINAL, q: tuple[float, float] = Q_WEIGHTS, r: float = R_WEIGHT) -> dict[str, float]:
    """LQR gains ``{"k_d", "k_chi"}`` for the linearised error dynamics at ``v_nominal`` (python-control ``lqr``).

    Parameters
    ----------
    v_nominal
        The ground speed the dynamics are linearised at (m/s).
    q
        State weights of the normal distance d (1/m²) and the course error ψ (1/rad²).
    r
        Weight of the course-rate input (s²/rad²).

    Returns
    -------
    dict
        ``{"k_d": ..., "k_chi": ...}`` (the law's parameters).

    Raises
    ------
    ParameterError
        For a non-positive speed, weight or control weight.

    Examples
    --------
    >>> {name: round(value, 6) for name, value in design_gains().items()}
    {'k_d': 0.1, 'k_chi': 1.732051}
    """
    if not (v_nominal > 0 and r > 0 and all(w > 0 for w in q)):
        raise ParameterError("LQR design needs a positive speed, positive state weights and a positive control weight")
    import control
    import numpy as np

    a = np.array([[0.0, -v_nominal], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    gain, _, _ = control.lqr(a, b, np.diag(q), np.array([[r]]))
    return {"k_d": float(-gain[0, 0]), "k_chi": float(gain[0, 1])}


class LqrLaw(Law):
    """LQR on the linearised cross-track / course-error dynamics, plus the curvature feed-forward χ̇_t.

    Examples
    --------
    >>> [p.name for p in LqrLaw.params]
    ['k_d', 'k_chi', 'alpha']
    """

    name = "lqr"
    title = "LQR on linearised cross-track/course-error dynamics (python-control lqr) + curvature feed-forward"
    citation = "linear-quadratic regulator (python-control lqr); cf. the LQR path follower in Sujit et al., IEEE CSM 34(1), 2014"
    params = (KD, KCHI, ALPHA)

    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        if not geometry.spec.has_level_set:
            raise ParameterError(f"law {self.name!r} needs a level-set path (explicit y = f(x) or implicit phi = 0)")
        k_d, k_chi, alpha = (p.symbol for p in self.params)
        distance = PATH_ERROR / GRAD if geometry.spec.error_mode == "raw" else PATH_ERROR
        return [
            (NORMAL_DISTANCE, distance),
            (COURSE_ERROR, wrap(sym.chi - CHI_T)),
            (CHI_D, CHI_T + k_d * NORMAL_DISTANCE / k_chi),
            (CHI_TILDE, wrap(sym.chi - CHI_D)),
            (OMEGA, CHI_T_DOT + k_d * NORMAL_DISTANCE - k_chi * COURSE_ERROR),
            (CHI_C, sym.chi + OMEGA / alpha),
        ]

    def extra_outputs(self) -> tuple[str, ...]:
        return ("omega", "lqr_distance")


__all__ = ["LqrLaw", "design_gains"]

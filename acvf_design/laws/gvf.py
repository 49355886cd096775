"""Guiding vector field (GVF) of Kapitanyuk, Proskurnikov & Cao, as flown by Paparazzi's ``gvf`` module.

Sources: Y. A. Kapitanyuk, A. V. Proskurnikov, M. Cao, "A Guiding Vector-Field Algorithm for Path-Following
Control of Nonholonomic Mobile Robots", IEEE Trans. Control Systems Technology 26(4), 2018 (arXiv
1610.04391, 2017); Paparazzi ``sw/airborne/modules/guidance/gvf/gvf.c`` (``gvf_control_2D``).

The path is the level set φ_K(x, y) = 0 with Kapitanyuk's sign φ_K = y − f(x) for y = f(x), i.e. the
NEGATIVE of this toolkit's φ = f(x) − y. With n = ∇φ_K, E the rotation by −90° and direction s_K:

    ṗ_d = s_K E n − k_e φ_K n,     m̂_d = ṗ_d/|ṗ_d|,     ω = ω_d + k_n (m × m̂_d),

m = (cos χ, sin χ) the unit ground velocity and ω_d the rate of the field's direction along the motion
(Paparazzi evaluates it from the Hessian of φ; here it is the exact symbolic derivative of
χ_d = atan2(m̂_d) along ẋ = v_g cos χ, ẏ = v_g sin χ). Because φ_K = −φ, E n = E ∇φ_K is our tangent
(−φ_y, φ_x) = (1, f') for y = f(x), so s_K = s (+1: toward +x), and the error term −k_e φ_K ∇φ_K =
−k_e φ ∇φ is unchanged. The field reads in this toolkit's symbols

    ṗ_d = s (−φ_y, φ_x) − k_e φ ∇φ,

which works for any level set φ (explicit or implicit) with raw φ, as Paparazzi does: the effective gain
depends on how φ is written (``docs/curves.md`` §1).

**Implicit curves** ``implicit: PHI`` (direction s): the same field on the same derived terms as the
proposed law (φ, ∇φ, s from :class:`~acvf_design.geometry.level_set.Geometry`; the course-hold guard around the
critical points of φ from :class:`~acvf_design.geometry.level_set.ImplicitGeometry`). Since
ṗ_d = |∇φ| (τ + k_e s φ n_left), the desired course is χ_d = χ_t + atan(k_e s φ). **Scale: the raw φ as
typed, as Kapitanyuk and Paparazzi** (not the toolkit's normalised error): with the normalised error
e = s φ/|∇φ| this is atan(k_e |∇φ| e), an effective gain k_e |∇φ| per metre, so the same k_e is a
different law on ``x**2 + y**2 - 2500`` (|∇φ| = 100 on the curve: 100/m at k_e = 1) and on
``sqrt(x**2 + y**2) - 50`` (|∇φ| = 1). ``acvf derive`` reports |∇φ| along the curve; choose
k_e = k_eff / |∇φ|. The field's norm |∇φ| sqrt(1 + k_e² φ²) vanishes only at a critical point of φ; the
divisions by it are floored so that the law stays finite there (it holds course inside the guard).
A parametric curve has no φ and is refused.

Parameters: k_e = 1 1/m and k_n = 1 1/s, Paparazzi's defaults (``gvf_init``: ke = kn = 1). Note that
Paparazzi's own line and sinusoid trajectories call the controller with 1e-2·k_e (an effective 0.01 1/m)
while its ellipse uses k_e as is; how the Table I run depends on k_e is in ``docs/baselines.md``.
The command is a bank: Paparazzi commands roll = −atan(ω V_g / g) (its frame is clockwise). The law's
output ``a_cmd`` = ω V_g is flown by the vehicle model as the coordinated turn at bank atan(a_cmd/g),
whose course rate is ω cos(χ − ψ) with the true wind's crab angle (:func:`acvf_design.sim.model.course_rate`,
the same realisation as L1 and NPFG); ``chi_c`` = χ + ω/α is that command in still air.

The default k_e stays Paparazzi's ``gvf_init`` value (1) and the comparison with the paper's Table I is
made at it; gains that a guidance engineer would fly on this airframe come from ``acvf tune``.
"""

from __future__ import annotations

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError
from acvf_design.geometry.level_set import Geometry
from acvf_design.laws.base import A_CMD, ALPHA, CHI_C, CHI_D, CHI_TILDE, OMEGA, Law, wrap
from acvf_design.program import Param

KE = Param(
    "k_e", 1.0, "field gain k_e on the raw level set φ, 1/m", "Paparazzi gvf_init default ke = 1 (its sin/line trajectories use 1e-2 ke)"
)
KN = Param("k_n", 1.0, "heading gain k_n, 1/s", "Paparazzi gvf_init default kn = 1")

FIELD_X, FIELD_Y = sym.real("gvf_field_x"), sym.real("gvf_field_y")
OMEGA_D = sym.real("gvf_omega_d")


class GvfLaw(Law):
    """Kapitanyuk et al. guiding vector field τ − k_e φ ∇φ with ω = ω_d + k_n (m × m̂_d) (Paparazzi defaults).

    Examples
    --------
    >>> [(p.name, p.default) for p in GvfLaw.params][:2]
    [('k_e', 1.0), ('k_n', 1.0)]
    """

    name = "gvf"
    title = "guiding vector field tau - k_e phi grad(phi), omega = omega_d + k_n (m x m_d) (Kapitanyuk et al.; Paparazzi gvf)"
    citation = "Kapitanyuk, Proskurnikov, Cao, 'A Guiding Vector-Field Algorithm for Path-Following Control of Nonholonomic Mobile Robots', IEEE TCST 2018; Paparazzi gvf"
    params = (KE, KN, ALPHA)

    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        if not geometry.spec.has_level_set:
            raise ParameterError(
                f"law {self.name!r} needs a level-set path (explicit y = f(x) or 'implicit: PHI'); a parametric curve has no phi"
            )
        k_e, k_n, alpha = (p.symbol for p in self.params)
        phi, s = geometry.phi, geometry.s
        phi_x, phi_y = geometry.phi_x, geometry.phi_y
        field_x = s * (-phi_y) - k_e * phi * phi_x
        field_y = s * phi_x - k_e * phi * phi_y
        # Rate of atan2(field_y, field_x) along the ground velocity, exactly.
        v = (sym.v_g * sp.cos(sym.chi), sym.v_g * sp.sin(sym.chi))
        d_fx = sp.diff(field_x, sym.x) * v[0] + sp.diff(field_x, sym.y) * v[1]
        d_fy = sp.diff(field_y, sym.x) * v[0] + sp.diff(field_y, sym.y) * v[1]
        return [
            (FIELD_X, field_x),
            (FIELD_Y, field_y),
            (CHI_D, sp.atan2(FIELD_Y, FIELD_X)),
            (CHI_TILDE, wrap(sym.chi - CHI_D)),
            # |field|² = |grad phi|² (1 + k_e² phi²) >= 1 on an explicit path; the floor only acts at a critical point of phi
            (OMEGA_D, (FIELD_X * d_fy - FIELD_Y * d_fx) / sp.Max(FIELD_X**2 + FIELD_Y**2, sp.Float(1e-300))),
            (OMEGA, OMEGA_D - k_n * sp.sin(CHI_TILDE)),
            (A_CMD, OMEGA * sym.v_g),
            (CHI_C, sym.chi + OMEGA / alpha),
        ]

    def extra_outputs(self) -> tuple[str, ...]:
        return ("omega", "a_cmd", "gvf_omega_d")


__all__ = ["GvfLaw"]

"""The sliding-mode family: a vector field ``chi_d = chi_t + delta(e)`` flown with the sliding-mode course command.

The laws differ only in the offset ``delta(e)`` (:meth:`SlidingModeLaw.profile`): the paper's arccosine
field (7) with the command (19) or (16) (:class:`ProposedLaw`, :class:`ProposedSignLaw`), the atan field
of Nelson, Barber, McLain & Beard (2007) (:class:`NelsonLaw`), and our RECONSTRUCTION of the arcsine
field of Shivam & Ratnoo, the paper's reference [19] (:class:`ArcsineLaw`). Each one flies the same
command, so a comparison isolates the shape of the field.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from typing import ClassVar

import sympy as sp
from sympy.codegen.cfunctions import expm1

from acvf_design import symbols as sym
from acvf_design.geometry.level_set import CHI_T, CHI_T_DOT, E_DOT, PATH_ERROR, Geometry
from acvf_design.laws.base import ALPHA, CHI_C, CHI_D, CHI_D_DOT, CHI_TILDE, DELTA, DELTA_DE, OMEGA, Law, sat, wrap
from acvf_design.program import Param


class SlidingModeLaw(Law):
    """A vector field ``chi_d = chi_t + delta(e)`` flown with the sliding-mode course command of (16)/(19).

    ``chi_c = chi + (chi_t_dot + delta'(e) e_dot - gain * switch(chi_tilde/eps)) / alpha`` so that
    ``d/dt chi_tilde = -gain * switch(chi_tilde/eps)`` exactly, with ``switch`` = sat or sign.

    Examples
    --------
    >>> law = NelsonLaw()
    >>> law.gain_name, law.switching, law.param_symbol("kappa")
    ('kappa', 'sat', kappa)
    """

    gain_name: ClassVar[str] = "eta"
    switching: ClassVar[str] = "sat"

    @abstractmethod
    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        """The offset ``delta(e)`` from the tangent and its derivative ``d delta / d e``."""

    def param_symbol(self, name: str) -> sp.Symbol:
        """The symbol of this law's parameter ``name``."""
        return next(p.symbol for p in self.params if p.name == name)

    def law_steps(self, geometry: Geometry) -> list[tuple[sp.Symbol, sp.Expr]]:
        delta, slope = self.profile(PATH_ERROR)
        gain = self.param_symbol(self.gain_name)
        alpha = self.param_symbol("alpha")
        if self.switching == "sat":
            switch = sat(CHI_TILDE / self.param_symbol("eps"))
        else:
            switch = sp.sign(CHI_TILDE)
        chi_d = wrap(CHI_T + DELTA) if geometry.spec.wraps_course else CHI_T + DELTA
        return [
            (DELTA, delta),
            (DELTA_DE, slope),
            (CHI_D, chi_d),
            (CHI_TILDE, wrap(sym.chi - CHI_D)),
            (CHI_D_DOT, CHI_T_DOT + DELTA_DE * E_DOT),
            (OMEGA, CHI_D_DOT - gain * switch),
            (CHI_C, sym.chi + OMEGA / alpha),
        ]

    def extra_outputs(self) -> tuple[str, ...]:
        return ("e_dot", "chi_d_dot", "ddelta_de", "omega")


# The paper's law: the arccosine field (7).

PROPOSED_K = Param("k", 0.12, "vector-field gain k of eq. (7), 1/m", "paper §IV (k = 0.12)")
PROPOSED_ETA = Param("eta", 1.0, "sliding-mode gain η of eq. (19), rad/s", "paper §IV (η = 1)")
PROPOSED_EPS = Param("eps", 1.0, "boundary-layer width ε of eq. (19), rad", "paper §IV (ε = 1)")


def arccosine_profile(e: sp.Symbol, k: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
    """``delta(e) = sign(e) (pi/2 - acos(1 - exp(-k|e|)))`` and its slope, in stable form.

    ``pi/2 - acos(u) = asin(u)`` and ``1 - exp(-k|e|) = -expm1(-k|e|)``, so
    ``delta = sign(e) asin(-expm1(-k|e|))``; the slope ``k exp(-k|e|)/sqrt(1 - (1 - exp(-k|e|))^2)``
    is written ``k sqrt(E/(2 - E))`` with ``E = exp(-k|e|)``, finite at e = 0 and at |e| = 1e4.

    Parameters
    ----------
    e
        The error symbol.
    k
        The vector-field gain (symbol or number).

    Returns
    -------
    tuple
        ``(delta, d delta / d e)`` as SymPy expressions.

    Examples
    --------
    >>> import sympy as sp
    >>> e = sp.Symbol("e", real=True)
    >>> delta, slope = arccosine_profile(e, 0.12)
    >>> float(delta.subs(e, 0)), float(slope.subs(e, 0))
    (0.0, 0.12)
    """
    big_e = sp.exp(-k * sp.Abs(e))
    delta = sp.sign(e) * sp.asin(-expm1(-k * sp.Abs(e)))
    slope = k * sp.sqrt(big_e / (2 - big_e))
    return delta, slope


class ProposedLaw(SlidingModeLaw):
    """Arccosine vector field with the saturated sliding-mode command, eqs. (7) and (19).

    Examples
    --------
    >>> [(p.name, p.default) for p in ProposedLaw.params]
    [('k', 0.12), ('eta', 1.0), ('eps', 1.0), ('alpha', 1.0)]
    """

    name = "proposed"
    title = "arccosine vector field, sliding-mode course command with sat (eqs. 7, 19)"
    citation = "Pal & Hota, 'Arccosine Vector Field Guidance for Curvilinear Path Following of UAVs'"
    params = (PROPOSED_K, PROPOSED_ETA, PROPOSED_EPS, ALPHA)
    gain_name = "eta"
    switching = "sat"

    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        return arccosine_profile(e, self.param_symbol("k"))


class ProposedSignLaw(ProposedLaw):
    """Arccosine vector field with the discontinuous sign command, eqs. (7) and (16).

    Examples
    --------
    >>> ProposedSignLaw.switching, [p.name for p in ProposedSignLaw.params]
    ('sign', ['k', 'eta', 'alpha'])
    """

    name = "proposed-sign"
    title = "arccosine vector field, sliding-mode course command with sign (eqs. 7, 16)"
    params = (PROPOSED_K, PROPOSED_ETA, ALPHA)
    switching = "sign"


# Nelson, Barber, McLain & Beard (2007) vector field, adapted to curved paths, with their sliding-mode command.

NELSON_K = Param("k", 0.12, "vector-field gain k, 1/m", "paper Table I (k = 0.12 for every law)")
NELSON_CHI_INF = Param(
    "chi_inf",
    math.pi / 2,
    "approach course far from the path χ∞, rad (0 < χ∞ ≤ π/2)",
    "Nelson et al. 2007 (χ∞ ≤ π/2); π/2 as in third-party reimplementations",
)
NELSON_KAPPA = Param(
    "kappa",
    math.pi / 2,
    "sliding-mode gain κ, rad/s",
    "third-party reimplementations of Nelson et al. 2007 (docs/baselines.md); not verified against the paper",
)
NELSON_EPS = Param(
    "eps",
    0.1,
    "boundary-layer width ε of sat(χ̃/ε), rad",
    "third-party reimplementations of Nelson et al. 2007 (docs/baselines.md); not verified against the paper",
)


class NelsonLaw(SlidingModeLaw):
    """Nelson et al. (2007) atan vector field on the path tangent, sliding-mode command with sat (κ, ε).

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

    which is :class:`SlidingModeLaw` with the gain called ``kappa``.

    Parameters: k = 0.12 1/m (the paper's Table I sets the VF gain of every law to 0.12), χ∞ = π/2,
    κ = π/2 rad/s and ε = 0.1 rad. The last three are the values used by third-party reimplementations
    (``docs/baselines.md``); they could not be checked against the 2007 paper itself. The studies
    (:mod:`acvf_design.studies.sensitivity`) sweep κ and ε because the published row depends on them.

    Examples
    --------
    >>> [(p.name, round(p.default, 4)) for p in NelsonLaw.params]
    [('k', 0.12), ('chi_inf', 1.5708), ('kappa', 1.5708), ('eps', 0.1), ('alpha', 1.0)]
    """

    name = "nelson"
    title = "Nelson et al. vector field chi_t + chi_inf (2/pi) atan(k e), sliding-mode command with sat"
    citation = "Nelson, Barber, McLain, Beard, 'Vector Field Path Following for Miniature Air Vehicles', IEEE T-RO 23(3), 2007"
    params = (NELSON_K, NELSON_CHI_INF, NELSON_KAPPA, NELSON_EPS, ALPHA)
    gain_name = "kappa"
    switching = "sat"

    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        k, chi_inf = self.param_symbol("k"), self.param_symbol("chi_inf")
        scale = chi_inf * 2 / sp.pi
        return scale * sp.atan(k * e), scale * k / (1 + (k * e) ** 2)


# RECONSTRUCTION of the arcsine vector field of Shivam & Ratnoo (the paper's reference [19]).

ARCSINE_K = Param("k", 0.12, "vector-field gain k (slope of the offset at e = 0), 1/m", "paper Table I (k = 0.12 for every law)")
ARCSINE_ETA = Param("eta", 1.0, "sliding-mode gain η, rad/s", "RECONSTRUCTION: the paper's η = 1 (§IV); [19]'s value is not available")
ARCSINE_EPS = Param("eps", 1.0, "boundary-layer width ε, rad", "RECONSTRUCTION: the paper's ε = 1 (§IV); [19]'s value is not available")


class ArcsineLaw(SlidingModeLaw):
    """Reconstructed arcsine field asin(k e/(1 + k|e|)) with the sliding-mode command (19) [RECONSTRUCTION].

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

    Examples
    --------
    >>> ArcsineLaw.reconstruction
    True
    """

    name = "arcsine"
    title = "arcsine vector field chi_t + asin(k e/(1 + k|e|)) -- RECONSTRUCTION of [19], sliding-mode command with sat"
    citation = "after Shivam & Ratnoo (paper ref. [19]); formula not available -- reconstruction by acvf_design"
    params = (ARCSINE_K, ARCSINE_ETA, ARCSINE_EPS, ALPHA)
    reconstruction = True
    gain_name = "eta"
    switching = "sat"

    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        k = self.param_symbol("k")
        ke = k * sp.Abs(e)
        return sp.asin(k * e / (1 + ke)), k / ((1 + ke) * sp.sqrt(1 + 2 * ke))


__all__ = ["ArcsineLaw", "NelsonLaw", "ProposedLaw", "ProposedSignLaw", "SlidingModeLaw", "arccosine_profile"]

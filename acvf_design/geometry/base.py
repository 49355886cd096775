"""The error map of a path: signed error e, tangent course chi_t, and their rates, derived symbolically.

Everything is derived from the level set ``phi(x, y) = 0`` flown with direction ``s``
(``docs/curves.md`` §1). For an explicit path ``phi = f(x) - y``, ``s = +1`` and the raw
error ``e = phi``, so the formulas reduce exactly to the paper's (4), (5) and (6):
``chi_t = atan2(f', 1) = atan f'``, ``|grad phi| = 1/cos chi_t`` and
``e_dot = |grad phi| v_g sin(chi_t - chi) = v_g sin(chi_t - chi)/cos chi_t``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from acvf_design import symbols as S
from acvf_design.paths.language import real_derivative
from acvf_design.paths.specs import PathSpec

# Names of the steps every geometry assigns (used by every law).
E = S.real("e")
CHI_T = S.real("chi_t")
GRAD = sp.Symbol("grad_norm", positive=True)
CHI_T_DOT = S.real("chi_t_dot")
E_DOT = S.real("e_dot")
#: The guard flag a curve geometry assigns (1 inside a course-hold region).
GUARD = S.real("guard")


@dataclass(frozen=True)
class Geometry:
    """Symbolic error map of a path (expressions in x, y and, for the rates, chi and v_g).

    Attributes
    ----------
    spec
        The path.
    e
        Signed error, positive on the right of the direction of travel (eq. (4) for explicit paths).
    chi_t
        Course of the path tangent at the error's reference point (eq. (5)).
    grad_norm
        ``|grad phi|`` (for an explicit path ``sqrt(1 + f'^2) = 1/cos chi_t``).
    """

    spec: PathSpec

    @cached_property
    def phi(self) -> sp.Expr:
        return self.spec.phi

    @cached_property
    def s(self) -> int:
        return self.spec.direction

    @cached_property
    def phi_x(self) -> sp.Expr:
        return real_derivative(self.phi, S.x)

    @cached_property
    def phi_y(self) -> sp.Expr:
        return real_derivative(self.phi, S.y)

    @cached_property
    def hessian(self) -> sp.Matrix:
        return sp.Matrix(
            [
                [real_derivative(self.phi_x, S.x), real_derivative(self.phi_x, S.y)],
                [real_derivative(self.phi_y, S.x), real_derivative(self.phi_y, S.y)],
            ]
        )

    @cached_property
    def grad_norm(self) -> sp.Expr:
        return sp.sqrt(self.phi_x**2 + self.phi_y**2)

    @cached_property
    def e(self) -> sp.Expr:
        if self.spec.error_mode == "raw":
            return self.s * self.phi
        return self.s * self.phi / self.grad_norm

    @cached_property
    def chi_t(self) -> sp.Expr:
        return sp.atan2(self.s * self.phi_x, -self.s * self.phi_y)

    def e_dot_closed(self, chi_t: sp.Expr, grad_norm: sp.Expr) -> sp.Expr:
        """ė in closed form, written with the given chi_t and |grad phi| (symbols or expressions)."""
        if self.spec.error_mode == "raw":
            return grad_norm * S.v_g * sp.sin(chi_t - S.chi)
        c = sp.Matrix([sp.cos(S.chi), sp.sin(S.chi)])
        grad = sp.Matrix([self.phi_x, self.phi_y])
        curvature_term = (grad.T * self.hessian * c)[0]
        return S.v_g * sp.sin(chi_t - S.chi) - self.e * S.v_g * curvature_term / grad_norm**2

    @cached_property
    def chi_t_dot(self) -> sp.Expr:
        """χ̇_t = v_g (phi_x (Hc)_y - phi_y (Hc)_x) / |grad phi|², independent of s."""
        c = sp.Matrix([sp.cos(S.chi), sp.sin(S.chi)])
        hc = self.hessian * c
        return S.v_g * (self.phi_x * hc[1] - self.phi_y * hc[0]) / (self.phi_x**2 + self.phi_y**2)

    @cached_property
    def e_dot(self) -> sp.Expr:
        """ė in closed form, in x, y, chi and v_g."""
        return self.e_dot_closed(self.chi_t, self.grad_norm)

    @cached_property
    def e_dot_chain(self) -> sp.Expr:
        """ė by the chain rule along ẋ = v_g cos chi, ẏ = v_g sin chi (for checking the closed form)."""
        return real_derivative(self.e, S.x) * S.v_g * sp.cos(S.chi) + real_derivative(self.e, S.y) * S.v_g * sp.sin(S.chi)

    @cached_property
    def chi_t_dot_chain(self) -> sp.Expr:
        """χ̇_t by the chain rule (for checking the closed form)."""
        return real_derivative(self.chi_t, S.x) * S.v_g * sp.cos(S.chi) + real_derivative(self.chi_t, S.y) * S.v_g * sp.sin(S.chi)

    def steps(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        """Program steps assigning ``e``, ``chi_t``, ``grad_norm``, ``chi_t_dot`` and ``e_dot``."""
        return [
            (E, self.e),
            (CHI_T, self.chi_t),
            (GRAD, self.grad_norm),
            (CHI_T_DOT, self.chi_t_dot),
            (E_DOT, self.e_dot_closed(CHI_T, GRAD)),
        ]

    def describe(self) -> str:
        """One line on how the path is flown and what e means."""
        return self.spec.describe()

    @property
    def inputs(self) -> tuple[sp.Symbol, ...]:
        """Inputs of the generated function: the state (a parametric curve adds its ``w_prev``)."""
        return S.STATE_INPUTS

    def extra_outputs(self) -> tuple[str, ...]:
        """Outputs this geometry adds to every law's (``guard``, ``w_star``, ... for curves)."""
        return ()

    def apply_guard(self, steps: list[tuple[sp.Symbol, sp.Expr]]) -> list[tuple[sp.Symbol, sp.Expr]]:
        """The law's steps with any course-hold guard applied (none for an explicit path)."""
        return steps

    def lyapunov_v1(self) -> tuple[str, sp.Expr]:
        """Proposition 1's V1 on this path and its name: ``e^2/2`` (``phi^2/2`` for the normalised implicit error)."""
        return "e^2/2", E**2 / 2


def hold_course(steps: list[tuple[sp.Symbol, sp.Expr]], guard: sp.Symbol) -> list[tuple[sp.Symbol, sp.Expr]]:
    """``steps`` with ``omega = 0`` and ``chi_c = chi`` where ``guard > 0.5`` (every law holds course there)."""
    inside = guard > sp.Rational(1, 2)
    out = []
    for symbol, expr in steps:
        if symbol.name == "chi_c":
            expr = sp.Piecewise((S.chi, inside), (expr, True))
        elif symbol.name == "omega":
            expr = sp.Piecewise((sp.Integer(0), inside), (expr, True))
        out.append((symbol, expr))
    return out

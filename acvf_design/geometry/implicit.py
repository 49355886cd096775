"""The guarded error map of an implicit curve phi(x, y) = 0: the program steps every law builds on.

The formulas are the :class:`~acvf_design.geometry.base.Geometry` ones (``docs/curves.md`` §1):
``e = s phi/|grad phi|`` (or the raw ``s phi``), ``chi_t = atan2(s phi_x, -s phi_y)``, ``chi_t_dot`` from
the Hessian and ``e_dot`` in closed form. What this module adds is what makes them safe to generate
code from when ``grad phi`` can vanish (the critical points found by :mod:`acvf_design.paths.critical_points`):

**Guard design.** A program step ``guard`` is 1.0 inside the guard region and 0.0 outside. The region is

- the union of discs of radius ``guard_radius_m`` (default 2 m, capped at half the distance to the
  curve) around every isolated critical point found before code generation, and
- as a backstop, wherever ``|grad phi| < 1e-3 min_curve |grad phi|`` (non-isolated critical sets, and any
  critical point outside the searched box) or ``grad phi`` is not finite (phi not differentiable there,
  e.g. ``sqrt(x**2 + y**2) - R`` at the centre; such points are not found by the search).

Inside it the law holds course: ``omega = 0`` and ``chi_c = chi`` (applied to every law by
:meth:`ImplicitGeometry.apply_guard`), ``chi_t_dot = e_dot = 0``, ``chi_t`` (undefined there) is
reported as the current course, and the normalised error is reported
as ``s phi / G_ref`` (``G_ref`` the median ``|grad phi|`` along the curve) so that it stays finite at the
critical point itself (``G_ref`` comes from the traced contour, so inside the guard the invariances
law(c phi) = law(phi) and law(-phi, s) = law(phi, -s) hold only to the trace's precision, ~1e-3;
outside it they are exact). Every division by ``|grad phi|`` uses ``max(|grad phi|, 1e-12 G_ref)``, so no
backend divides by zero or returns NaN, even exactly at a critical point; outside the guard the floor
is never reached and the values are the exact formulas.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as S
from acvf_design.codegen.load import load_function
from acvf_design.geometry.base import CHI_T, CHI_T_DOT, E_DOT, GRAD, GUARD, E, Geometry, hold_course
from acvf_design.paths.critical_points import CriticalPointReport, analyse_critical_points
from acvf_design.paths.tracing import DEFAULT_BOX, trace_implicit

#: Backstop: |grad phi| below this fraction of its minimum along the curve is inside the guard.
GRADIENT_GUARD_FRACTION = 1e-3
#: Floor of |grad phi| in divisions, relative to its median along the curve.
GRADIENT_FLOOR_FRACTION = 1e-12


class ImplicitGeometry(Geometry):
    """Error map of an implicit curve with the course-hold guard around the critical points of phi."""

    @cached_property
    def critical(self) -> CriticalPointReport:
        """The critical-point analysis made when the path was parsed (or made now)."""
        report = self.spec.critical
        if report is None:
            report = analyse_critical_points(self.phi, DEFAULT_BOX, trace=trace_implicit(self.phi, DEFAULT_BOX), text=self.spec.text)
        return report

    def lyapunov_v1(self) -> tuple[str, sp.Expr]:
        """``phi^2/2`` for the normalised error ``e = s phi/|grad phi|`` (``e^2/2`` with the raw error).

        ``e^2/2`` is not a Lyapunov function in general for the normalised error: it grows on the
        manifold near a saddle of phi, where |grad phi| changes fast; ``phi^2/2`` is, since only the
        sign of the offset enters. With the raw error the two are the same function.
        """
        if self.spec.error_mode == "normalised":
            return "phi^2/2", self.phi**2 / 2
        return super().lyapunov_v1()

    @cached_property
    def grad_reference(self) -> float:
        """``G_ref``: the median ``|grad phi|`` along the traced curve."""
        g = self.critical.grad_median
        return g if g > 0 else 1.0

    def outside_condition(self) -> sp.Basic:
        """The complement of the guard region as a SymPy condition in x, y (see the module docstring).

        Written as the conjunction of "far enough" tests so that a NaN gradient (phi not
        differentiable there) fails it and lands inside the guard.
        """
        terms = []
        for point in self.critical.points:
            if point.guard_radius_m > 0:
                dx, dy = S.x - sp.Float(point.x), S.y - sp.Float(point.y)
                terms.append(dx**2 + dy**2 >= sp.Float(point.guard_radius_m) ** 2)
        g_min = self.critical.grad_min if self.critical.grad_min > 0 else self.grad_reference
        terms.append(GRAD >= sp.Float(GRADIENT_GUARD_FRACTION * g_min))
        return sp.And(*terms)

    def steps(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        """``grad_norm``, ``guard``, then ``e``, ``chi_t``, ``chi_t_dot``, ``e_dot`` with safe divisions."""
        g_safe = sp.Max(GRAD, sp.Float(GRADIENT_FLOOR_FRACTION * self.grad_reference))
        inside = GUARD > sp.Rational(1, 2)
        s = self.s
        if self.spec.error_mode == "raw":
            e = s * self.phi
        else:
            e = sp.Piecewise((s * self.phi / sp.Float(self.grad_reference), inside), (s * self.phi / g_safe, True))
        c = sp.Matrix([sp.cos(S.chi), sp.sin(S.chi)])
        hc = self.hessian * c
        chi_t_dot = S.v_g * (self.phi_x * hc[1] - self.phi_y * hc[0]) / g_safe**2
        if self.spec.error_mode == "raw":
            e_dot = GRAD * S.v_g * sp.sin(CHI_T - S.chi)
        else:
            grad = sp.Matrix([self.phi_x, self.phi_y])
            e_dot = S.v_g * sp.sin(CHI_T - S.chi) - E * S.v_g * (grad.T * hc)[0] / g_safe**2
        return [
            (GRAD, self.grad_norm),
            (GUARD, sp.Piecewise((sp.Float(0.0), self.outside_condition()), (sp.Float(1.0), True))),
            (E, e),
            (CHI_T, sp.Piecewise((S.chi, inside), (self.chi_t, True))),
            (CHI_T_DOT, sp.Piecewise((sp.Integer(0), inside), (chi_t_dot, True))),
            (E_DOT, sp.Piecewise((sp.Integer(0), inside), (e_dot, True))),
        ]

    def apply_guard(self, steps: list[tuple[sp.Symbol, sp.Expr]]) -> list[tuple[sp.Symbol, sp.Expr]]:
        return hold_course(steps, GUARD)

    def extra_outputs(self) -> tuple[str, ...]:
        return ("guard",)


def guard_summary(geom: ImplicitGeometry, x: Any, y: Any) -> dict[str, Any]:
    """Where points ``(x, y)`` meet the guard regions of an implicit curve (for trajectories and sample sets).

    Returns a JSON-ready dict: ``samples``, ``inside_guard`` (how many lie in the guard region of the
    generated law, by its own ``guard`` program step), and per critical point its location, type, guard
    radius, the smallest distance of any point to it and how many points lie within its guard disc.
    """
    inside = guard_mask(geom, x, y)
    xs, ys = (np.ravel(np.asarray(v, dtype=float)) for v in np.broadcast_arrays(x, y))
    points = []
    for point in geom.critical.points:
        distance = np.hypot(xs - point.x, ys - point.y)
        points.append(
            {
                "x": point.x,
                "y": point.y,
                "kind": point.kind,
                "guard_radius_m": point.guard_radius_m,
                "min_distance_m": float(np.min(distance)) if distance.size else None,
                "inside_disc": int(np.count_nonzero(distance < point.guard_radius_m)),
            }
        )
    return {"samples": int(xs.size), "inside_guard": int(np.count_nonzero(inside)), "critical_points": points}


def guard_mask(geom: ImplicitGeometry, x: Any, y: Any) -> np.ndarray:
    """True where ``(x, y)`` lies in the guard region (the program's ``guard`` step, evaluated with NumPy)."""
    steps = dict(geom.steps())
    fn = load_function({"guard": steps[GUARD].xreplace({GRAD: geom.grad_norm})}, (S.x, S.y))
    xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    with np.errstate(all="ignore"):
        value = np.broadcast_to(np.asarray(fn(xs, ys)["guard"], dtype=float), xs.shape)
    return np.ravel(value > 0.5)


__all__ = ["GUARD", "ImplicitGeometry", "guard_mask", "guard_summary", "hold_course"]

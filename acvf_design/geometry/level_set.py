"""The error map of a level set: signed error e, tangent course chi_t and their rates, derived symbolically.

Everything is derived from the level set ``phi(x, y) = 0`` flown with direction ``s``
(``docs/curves.md`` §1). For an explicit path ``phi = f(x) - y``, ``s = +1`` and the raw
error ``e = phi``, so the formulas reduce exactly to the paper's (4), (5) and (6):
``chi_t = atan2(f', 1) = atan f'``, ``|grad phi| = 1/cos chi_t`` and
``e_dot = |grad phi| v_g sin(chi_t - chi) = v_g sin(chi_t - chi)/cos chi_t``.

An implicit curve uses the same formulas (``e = s phi/|grad phi|`` or the raw ``s phi``,
``chi_t = atan2(s phi_x, -s phi_y)``, ``chi_t_dot`` from the Hessian, ``e_dot`` in closed form);
:class:`ImplicitGeometry` adds what makes them safe to generate code from when ``grad phi`` can vanish
(the critical points found by :mod:`acvf_design.paths.critical_points`).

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

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_function
from acvf_design.paths.critical_points import CriticalPointReport, analyse_critical_points
from acvf_design.paths.language import real_derivative
from acvf_design.paths.specs import PathSpec
from acvf_design.paths.tracing import DEFAULT_BOX, trace_implicit

# Names of the steps every geometry assigns (used by every law).
PATH_ERROR = sym.real("e")
CHI_T = sym.real("chi_t")
GRAD = sp.Symbol("grad_norm", positive=True)
CHI_T_DOT = sym.real("chi_t_dot")
E_DOT = sym.real("e_dot")
#: The guard flag a curve geometry assigns (1 inside a course-hold region).
GUARD = sym.real("guard")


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

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> geom = Geometry(parse_path("0.008*x**2"))
    >>> geom.e, geom.chi_t, geom.grad_norm
    (0.008*x**2 - y, atan(0.016*x), sqrt(0.000256*x**2 + 1))
    >>> [symbol.name for symbol, _ in geom.steps()]
    ['e', 'chi_t', 'grad_norm', 'chi_t_dot', 'e_dot']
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
        return real_derivative(self.phi, sym.x)

    @cached_property
    def phi_y(self) -> sp.Expr:
        return real_derivative(self.phi, sym.y)

    @cached_property
    def hessian(self) -> sp.Matrix:
        return sp.Matrix(
            [
                [real_derivative(self.phi_x, sym.x), real_derivative(self.phi_x, sym.y)],
                [real_derivative(self.phi_y, sym.x), real_derivative(self.phi_y, sym.y)],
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
            return grad_norm * sym.v_g * sp.sin(chi_t - sym.chi)
        c = sp.Matrix([sp.cos(sym.chi), sp.sin(sym.chi)])
        grad = sp.Matrix([self.phi_x, self.phi_y])
        curvature_term = (grad.T * self.hessian * c)[0]
        return sym.v_g * sp.sin(chi_t - sym.chi) - self.e * sym.v_g * curvature_term / grad_norm**2

    @cached_property
    def chi_t_dot(self) -> sp.Expr:
        """χ̇_t = v_g (phi_x (Hc)_y - phi_y (Hc)_x) / |grad phi|², independent of s."""
        c = sp.Matrix([sp.cos(sym.chi), sp.sin(sym.chi)])
        hc = self.hessian * c
        return sym.v_g * (self.phi_x * hc[1] - self.phi_y * hc[0]) / (self.phi_x**2 + self.phi_y**2)

    @cached_property
    def e_dot(self) -> sp.Expr:
        """ė in closed form, in x, y, chi and v_g."""
        return self.e_dot_closed(self.chi_t, self.grad_norm)

    @cached_property
    def e_dot_chain(self) -> sp.Expr:
        """ė by the chain rule along ẋ = v_g cos chi, ẏ = v_g sin chi (for checking the closed form)."""
        return real_derivative(self.e, sym.x) * sym.v_g * sp.cos(sym.chi) + real_derivative(self.e, sym.y) * sym.v_g * sp.sin(sym.chi)

    @cached_property
    def chi_t_dot_chain(self) -> sp.Expr:
        """χ̇_t by the chain rule (for checking the closed form)."""
        return real_derivative(self.chi_t, sym.x) * sym.v_g * sp.cos(sym.chi) + real_derivative(self.chi_t, sym.y) * sym.v_g * sp.sin(sym.chi)

    def steps(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        """Program steps assigning ``e``, ``chi_t``, ``grad_norm``, ``chi_t_dot`` and ``e_dot``."""
        return [
            (PATH_ERROR, self.e),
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
        return sym.STATE_INPUTS

    def extra_outputs(self) -> tuple[str, ...]:
        """Outputs this geometry adds to every law's (``guard``, ``w_star``, ... for curves)."""
        return ()

    def apply_guard(self, steps: list[tuple[sp.Symbol, sp.Expr]]) -> list[tuple[sp.Symbol, sp.Expr]]:
        """The law's steps with any course-hold guard applied (none for an explicit path)."""
        return steps

    def lyapunov_v1(self) -> tuple[str, sp.Expr]:
        """Proposition 1's V1 on this path and its name: ``e^2/2`` (``phi^2/2`` for the normalised implicit error)."""
        return "e^2/2", PATH_ERROR**2 / 2


def hold_course(steps: list[tuple[sp.Symbol, sp.Expr]], guard: sp.Symbol) -> list[tuple[sp.Symbol, sp.Expr]]:
    """``steps`` with ``omega = 0`` and ``chi_c = chi`` where ``guard > 0.5`` (every law holds course there).

    Parameters
    ----------
    steps
        A law's program steps (``(symbol, expression)`` in order).
    guard
        The symbol of the guard step (1 inside the course-hold region).

    Returns
    -------
    list of tuple
        The steps, ``chi_c`` and ``omega`` wrapped in a ``Piecewise`` on the guard.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> (_, chi_c), = hold_course([(sym.real("chi_c"), sym.chi + 1)], GUARD)
    >>> chi_c
    Piecewise((chi, guard > 1/2), (chi + 1, True))
    """
    inside = guard > sp.Rational(1, 2)
    out = []
    for symbol, expr in steps:
        if symbol.name == "chi_c":
            expr = sp.Piecewise((sym.chi, inside), (expr, True))
        elif symbol.name == "omega":
            expr = sp.Piecewise((sp.Integer(0), inside), (expr, True))
        out.append((symbol, expr))
    return out


#: Backstop: |grad phi| below this fraction of its minimum along the curve is inside the guard.
GRADIENT_GUARD_FRACTION = 1e-3
#: Floor of |grad phi| in divisions, relative to its median along the curve.
GRADIENT_FLOOR_FRACTION = 1e-12


class ImplicitGeometry(Geometry):
    """Error map of an implicit curve with the course-hold guard around the critical points of phi.

    Parameters
    ----------
    spec
        The implicit curve (its critical points are analysed when it is parsed).

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = geometry(parse_path("implicit: x**2 + y**2 - 2500"))
    >>> type(circle).__name__, [point.kind for point in circle.critical.points]
    ('ImplicitGeometry', ['minimum'])
    """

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
                dx, dy = sym.x - sp.Float(point.x), sym.y - sp.Float(point.y)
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
        c = sp.Matrix([sp.cos(sym.chi), sp.sin(sym.chi)])
        hc = self.hessian * c
        chi_t_dot = sym.v_g * (self.phi_x * hc[1] - self.phi_y * hc[0]) / g_safe**2
        if self.spec.error_mode == "raw":
            e_dot = GRAD * sym.v_g * sp.sin(CHI_T - sym.chi)
        else:
            grad = sp.Matrix([self.phi_x, self.phi_y])
            e_dot = sym.v_g * sp.sin(CHI_T - sym.chi) - PATH_ERROR * sym.v_g * (grad.T * hc)[0] / g_safe**2
        return [
            (GRAD, self.grad_norm),
            (GUARD, sp.Piecewise((sp.Float(0.0), self.outside_condition()), (sp.Float(1.0), True))),
            (PATH_ERROR, e),
            (CHI_T, sp.Piecewise((sym.chi, inside), (self.chi_t, True))),
            (CHI_T_DOT, sp.Piecewise((sp.Integer(0), inside), (chi_t_dot, True))),
            (E_DOT, sp.Piecewise((sp.Integer(0), inside), (e_dot, True))),
        ]

    def apply_guard(self, steps: list[tuple[sp.Symbol, sp.Expr]]) -> list[tuple[sp.Symbol, sp.Expr]]:
        return hold_course(steps, GUARD)

    def extra_outputs(self) -> tuple[str, ...]:
        return ("guard",)


def guard_summary(geom: ImplicitGeometry, x: Any, y: Any) -> dict[str, Any]:
    """Where points ``(x, y)`` meet the guard regions of an implicit curve (for trajectories and sample sets).

    Parameters
    ----------
    geom
        The implicit curve's geometry.
    x, y
        Coordinates of the points (m; arrays broadcast).

    Returns
    -------
    dict
        JSON-ready: ``samples``, ``inside_guard`` (how many lie in the guard region of the generated law,
        by its own ``guard`` program step), and per critical point its location, type, guard radius, the
        smallest distance of any point to it and how many points lie within its guard disc.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = geometry(parse_path("implicit: x**2 + y**2 - 2500"))
    >>> summary = guard_summary(circle, [0.0, 50.0], [0.0, 0.0])
    >>> summary["inside_guard"], summary["critical_points"][0]["guard_radius_m"]
    (1, 2.0)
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
    """True where ``(x, y)`` lies in the guard region (the program's ``guard`` step, evaluated with NumPy).

    Parameters
    ----------
    geom
        The implicit curve's geometry.
    x, y
        Coordinates of the points (m; arrays broadcast).

    Returns
    -------
    numpy.ndarray
        One bool per point, flattened.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = geometry(parse_path("implicit: x**2 + y**2 - 2500"))
    >>> guard_mask(circle, [0.0, 1.0, 50.0], [0.0, 0.5, 0.0])
    array([ True,  True, False])
    """
    steps = dict(geom.steps())
    fn = load_function({"guard": steps[GUARD].xreplace({GRAD: geom.grad_norm})}, (sym.x, sym.y))
    xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    with np.errstate(all="ignore"):
        value = np.broadcast_to(np.asarray(fn(xs, ys)["guard"], dtype=float), xs.shape)
    return np.ravel(value > 0.5)


__all__ = [
    "CHI_T",
    "CHI_T_DOT",
    "PATH_ERROR",
    "E_DOT",
    "GRAD",
    "GUARD",
    "Geometry",
    "ImplicitGeometry",
    "guard_mask",
    "guard_summary",
    "hold_course",
]

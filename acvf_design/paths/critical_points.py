"""Critical points of an implicit phi (grad phi = 0): found, classified and sized before code generation.

At a critical point the tangent course ``chi_t = atan2(s phi_x, -s phi_y)`` is undefined and nearby
``|grad chi_t|`` grows like 1/distance, so the demanded turn rate ``v_g |grad chi_t|`` exceeds any limit
close enough (``docs/curves.md`` §1, §4). This module

1. finds the critical points: by exact elimination when phi is a polynomial within the size budget of
   :mod:`acvf_design.paths.polynomial` (``method = "symbolic"``), otherwise ``scipy.optimize.root``
   seeded from the local minima of ``|grad phi|`` on a grid over the mission box (``method =
   "numeric"``, with a note saying why); deduplicated;
2. classifies each with the Hessian: ``minimum``, ``maximum``, ``saddle`` or ``degenerate`` (singular
   Hessian; its ``detail`` says how phi behaves around it);
3. reports the radius inside which ``v_g,max |grad chi_t| > omega_max`` (measured on circles around
   the point), beside the isotropic estimate ``v_g,max / omega_max``;
4. rejects a critical point ON the curve (``phi = 0``: a self-intersection or a cusp, e.g. the
   lemniscate's centre) with a one-line :class:`~acvf_design.errors.PathDomainError` pointing to the
   parametric form, since no sign s describes the curve through it.

Every "is it zero" test is relative to the size of the terms at the point (:func:`value_and_size`:
the sum of the magnitudes of the terms, which is what rounding scales with), never to a scale taken
from elsewhere on the curve: ``x**7*y**5 + x**6 + y**9 - 3*x*y - 1`` has gradients of 1e13 on its
trace, but phi(0, 0) = -1 is not zero.

The generated law holds course in a guard disc around each isolated critical point
(:mod:`acvf_design.geometry.implicit`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as S
from acvf_design.codegen.load import load_function
from acvf_design.errors import PathDomainError
from acvf_design.paths.language import real_derivative
from acvf_design.paths.magnitude import value_and_size, values_and_sizes
from acvf_design.paths.polynomial import polynomial_critical_set
from acvf_design.paths.tracing import check_derivative_size, trace_implicit

#: Grid points per axis for seeding the numeric search.
SEED_GRID = 121
#: Largest number of seeds tried by the numeric search.
MAX_SEEDS = 60
#: Relative Hessian size below which a critical point is degenerate.
DEGENERATE_TOLERANCE = 1e-6
#: |phi| at a critical point, relative to the size of its terms there, below which the point is on the curve.
ON_CURVE_TOLERANCE = 1e-9
#: |grad phi| relative to the size of its terms below which a numerically found point is critical.
ROOT_TOLERANCE = 1e-9
#: Largest total size (tree nodes) of phi's three second derivatives.
SECOND_DERIVATIVE_NODES = 60_000


@dataclass(frozen=True)
class CriticalPoint:
    """One critical point of phi.

    Attributes
    ----------
    x, y
        Location (m).
    kind
        ``"minimum"``, ``"maximum"``, ``"saddle"`` or ``"degenerate"``.
    phi
        phi at the point.
    hessian_eigenvalues
        Eigenvalues of the Hessian (ascending).
    distance_to_curve
        Distance to the traced curve (m), ``None`` when nothing was traced.
    turn_limit_radius_m
        Radius inside which ``v_g,max |grad chi_t|`` exceeds ``omega_max`` somewhere on the circle.
    guard_radius_m
        Radius of the course-hold guard the generated law uses around it.
    in_box
        Whether it lies in the mission box.
    detail
        For degenerate points, how phi behaves around them.
    """

    x: float
    y: float
    kind: str
    phi: float
    hessian_eigenvalues: tuple[float, float]
    distance_to_curve: float | None
    turn_limit_radius_m: float
    guard_radius_m: float
    in_box: bool = True
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        out = asdict(self)
        out["hessian_eigenvalues"] = list(self.hessian_eigenvalues)
        return out


@dataclass(frozen=True)
class CriticalPointReport:
    """The critical points of phi over a mission box and what they mean for the law.

    Attributes
    ----------
    points
        The isolated critical points.
    non_isolated
        Descriptions of critical sets that are curves or regions (guarded only by the gradient floor).
    method
        ``"symbolic"`` (sympy.solve on a polynomial) or ``"numeric"`` (seeded scipy root).
    v_g_max, omega_max
        Speed (m/s) and turn-rate limit (rad/s) the radii are computed for.
    radius_estimate_m
        ``v_g,max / omega_max``, the turn-limit radius of an isotropic extremum.
    grad_min, grad_max, grad_median
        ``|grad phi|`` along the traced curve (the scale of phi; ``k_eff = k |grad phi|`` with the raw error).
    """

    points: tuple[CriticalPoint, ...]
    non_isolated: tuple[str, ...]
    method: str
    box: tuple[float, float, float, float]
    v_g_max: float
    omega_max: float
    grad_min: float
    grad_max: float
    grad_median: float
    notes: tuple[str, ...] = field(default=())

    @property
    def radius_estimate_m(self) -> float:
        return self.v_g_max / self.omega_max

    def k_eff(self, k: float) -> tuple[float, float]:
        """``(k G_min, k G_max)``: the effective gain ``k_eff = k |grad phi|`` of the raw error along the curve."""
        return k * self.grad_min, k * self.grad_max

    def to_dict(self, k: float = 0.12) -> dict[str, Any]:
        """JSON-ready dict; ``k`` is the gain for the raw-error ``k_eff`` range."""
        lo, hi = self.k_eff(k)
        return {
            "method": self.method,
            "box": list(self.box),
            "points": [p.to_dict() for p in self.points],
            "non_isolated": list(self.non_isolated),
            "v_g_max": self.v_g_max,
            "omega_max": self.omega_max,
            "radius_estimate_m": self.radius_estimate_m,
            "grad_norm_on_curve": {"min": self.grad_min, "max": self.grad_max, "median": self.grad_median},
            "k_eff_raw_error": {"k": k, "min": lo, "max": hi},
            "notes": list(self.notes),
        }

    def summary(self) -> str:
        """A few lines for people."""
        lines = [
            f"critical points of phi ({self.method}; box {self.box}): {len(self.points)}"
            + (f", plus {len(self.non_isolated)} non-isolated set(s)" if self.non_isolated else "")
        ]
        for p in self.points:
            dist = f"{p.distance_to_curve:.3g} m from the curve" if p.distance_to_curve is not None else "no curve traced"
            detail = f" ({p.detail})" if p.detail else ""
            lines.append(
                f"  ({p.x:.6g}, {p.y:.6g}): {p.kind}{detail}, {dist}; turn rate > {self.omega_max:g} rad/s at "
                f"v_g = {self.v_g_max:g} m/s within {p.turn_limit_radius_m:.3g} m; course held within {p.guard_radius_m:.3g} m"
            )
        for item in self.non_isolated:
            lines.append(f"  non-isolated: {item}")
        lo, hi = self.k_eff(0.12)
        lines.append(
            f"  |grad phi| on the curve: {self.grad_min:.4g} .. {self.grad_max:.4g} (raw-error k_eff = k|grad phi| = {lo:.4g} .. {hi:.4g} /m at k = 0.12)"
        )
        return "\n".join(lines)


def _derivatives(phi: sp.Expr) -> dict[str, sp.Expr]:
    """phi and its first and second derivatives (the second ones within :data:`SECOND_DERIVATIVE_NODES`)."""
    px, py = real_derivative(phi, S.x), real_derivative(phi, S.y)
    check_derivative_size((px, py), "phi")
    second = (real_derivative(px, S.x), real_derivative(px, S.y), real_derivative(py, S.y))
    check_derivative_size(second, "phi", SECOND_DERIVATIVE_NODES)
    return {"phi": phi, "phi_x": px, "phi_y": py, "phi_xx": second[0], "phi_xy": second[1], "phi_yy": second[2]}


def _functions(phi: sp.Expr, exprs: dict[str, sp.Expr] | None = None) -> Any:
    return load_function(exprs if exprs is not None else _derivatives(phi), (S.x, S.y))


def _eval(fn: Any, x: Any, y: Any) -> dict[str, np.ndarray]:
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    shape = np.broadcast(x, y).shape
    with np.errstate(all="ignore"):
        out = fn(x, y)
    return {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in out.items()}


def classify(eigenvalues: tuple[float, float], scale: float) -> str:
    """``minimum``/``maximum``/``saddle`` from the Hessian eigenvalues, ``degenerate`` when one is ~0 vs ``scale``."""
    lo, hi = eigenvalues
    tol = DEGENERATE_TOLERANCE * scale
    if abs(lo) <= tol or abs(hi) <= tol:
        return "degenerate"
    if lo > 0:
        return "minimum"
    if hi < 0:
        return "maximum"
    return "saddle"


def _numeric_points(fn: Any, box: tuple[float, float, float, float], gradient: tuple[sp.Expr, sp.Expr]) -> list[tuple[float, float]]:
    """Critical points by scipy root from the local minima of |grad phi| on a grid over the box.

    A converged point is kept where each gradient component is zero relative to the size of its terms
    there (:func:`value_and_size`).
    """
    from scipy.optimize import root

    xs = np.linspace(box[0], box[1], SEED_GRID)
    ys = np.linspace(box[2], box[3], SEED_GRID)
    gx, gy = np.meshgrid(xs, ys)
    v = _eval(fn, gx, gy)
    g = np.hypot(v["phi_x"], v["phi_y"])
    g = np.where(np.isfinite(g), g, np.inf)
    pad = np.pad(g, 1, constant_values=np.inf)
    centre = pad[1:-1, 1:-1]
    is_min = np.ones_like(centre, dtype=bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di or dj:
                is_min &= centre <= pad[1 + di : pad.shape[0] - 1 + di, 1 + dj : pad.shape[1] - 1 + dj]
    is_min &= np.isfinite(centre)
    idx = np.argwhere(is_min)
    order = np.argsort(centre[is_min])[:MAX_SEEDS]
    found: list[tuple[float, float]] = []

    def grad(p: np.ndarray) -> np.ndarray:
        w = _eval(fn, p[0], p[1])
        return np.array([float(w["phi_x"]), float(w["phi_y"])])

    def jac(p: np.ndarray) -> np.ndarray:
        w = _eval(fn, p[0], p[1])
        return np.array([[float(w["phi_xx"]), float(w["phi_xy"])], [float(w["phi_xy"]), float(w["phi_yy"])]])

    for k in order:
        i, j = idx[k]
        sol = root(grad, np.array([xs[j], ys[i]]), jac=jac, method="hybr", options={"xtol": 1e-13})
        p = sol.x
        if not np.all(np.isfinite(p)):
            continue
        if not (box[0] <= p[0] <= box[1] and box[2] <= p[1] <= box[3]):
            continue  # the search covers the mission box only
        if any(_dedupe([(float(p[0]), float(p[1])), q], 1e-9 * max(1.0, float(np.hypot(*p)))) == [q] for q in found):
            continue
        sizes = values_and_sizes(gradient, float(p[0]), float(p[1]))
        if all(math.isfinite(v) and abs(v) <= ROOT_TOLERANCE * m for v, m in sizes):
            found.append((float(p[0]), float(p[1])))
    return found


def _dedupe(points: list[tuple[float, float]], tol: float) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for p in points:
        if all(math.hypot(p[0] - q[0], p[1] - q[1]) > tol for q in out):
            out.append(p)
    return sorted(out)


def _peak_turn_rate(fn: Any, p: tuple[float, float], radii: np.ndarray, v_g_max: float) -> np.ndarray:
    """``max over the circle of radius r`` of ``v_g,max |grad chi_t|``, for each radius."""
    theta = np.linspace(0.0, 2 * math.pi, 144, endpoint=False)
    rr, tt = np.meshgrid(radii, theta, indexing="ij")
    v = _eval(fn, p[0] + rr * np.cos(tt), p[1] + rr * np.sin(tt))
    g2 = v["phi_x"] ** 2 + v["phi_y"] ** 2
    # grad chi_t = (phi_x grad phi_y - phi_y grad phi_x) / |grad phi|^2
    ax = v["phi_x"] * v["phi_xy"] - v["phi_y"] * v["phi_xx"]
    ay = v["phi_x"] * v["phi_yy"] - v["phi_y"] * v["phi_xy"]
    with np.errstate(all="ignore"):
        rate = v_g_max * np.hypot(ax, ay) / g2
    return np.max(np.where(np.isfinite(rate), rate, np.inf), axis=1)


def _turn_limit_radius(fn: Any, p: tuple[float, float], r_max: float, v_g_max: float, omega_max: float) -> float:
    """Largest radius r <= r_max at which ``v_g,max |grad chi_t|`` exceeds ``omega_max`` on the circle of radius r.

    Scanned on 120 radii from 1e-4 r_max, then refined by bisection in the last bracket (to 1e-6 relative).
    """
    radii = np.geomspace(1e-4 * max(r_max, 1e-9), r_max, 120)
    exceeds = _peak_turn_rate(fn, p, radii, v_g_max) > omega_max
    if not np.any(exceeds):
        return 0.0
    j = int(np.flatnonzero(exceeds)[-1])
    if j == len(radii) - 1:
        return float(r_max)
    lo, hi = float(radii[j]), float(radii[j + 1])
    while hi - lo > 1e-6 * hi:
        mid = 0.5 * (lo + hi)
        if _peak_turn_rate(fn, p, np.array([mid]), v_g_max)[0] > omega_max:
            lo = mid
        else:
            hi = mid
    return lo


def _degenerate_detail(fn: Any, p: tuple[float, float], phi0: float, rho: float) -> str:
    theta = np.linspace(0.0, 2 * math.pi, 72, endpoint=False)
    v = _eval(fn, p[0] + rho * np.cos(theta), p[1] + rho * np.sin(theta))
    diff = v["phi"] - phi0
    if np.all(diff > 0):
        return "phi rises all around: behaves as a minimum"
    if np.all(diff < 0):
        return "phi falls all around: behaves as a maximum"
    return "phi rises and falls around it: saddle-like"


def _family_on_curve(phi: sp.Expr, family: sp.Expr, box: tuple[float, float, float, float]) -> tuple[float, float] | None:
    """A point of the critical curve ``family = 0`` inside the box where phi is zero too, or None."""
    from acvf_design.errors import PathDomainError as _NoZero

    try:
        pts = trace_implicit(family, box).points
    except _NoZero:
        return None  # no real point of the critical curve in the box
    for k in np.linspace(0, len(pts) - 1, min(len(pts), 25)).astype(int):
        value, size = value_and_size(phi, float(pts[k, 0]), float(pts[k, 1]))
        # the trace is refined to the family's zero to ~1e-12 m, where phi (critical there) changes to second order
        if abs(value) <= 1e-6 * size:
            return float(pts[k, 0]), float(pts[k, 1])
    return None


def _on_curve(phi: sp.Expr, p: tuple[float, float], hessian_norm: float) -> tuple[bool, float]:
    """``(on the curve, phi)`` at a critical point: phi zero relative to the size of its terms there.

    Beside rounding, the point itself is known to about ``delta = 1e-9 max(1, |p|)``, over which phi
    (critical there) changes by ``|H| delta² / 2``.
    """
    value, size = value_and_size(phi, p[0], p[1])
    delta2 = 1e-18 * max(1.0, p[0] ** 2 + p[1] ** 2)
    return abs(value) <= ON_CURVE_TOLERANCE * size + 0.5 * hessian_norm * delta2, value


def analyse_critical_points(
    phi: sp.Expr,
    box: tuple[float, float, float, float],
    *,
    trace: Any = None,
    v_g_max: float = 15.0,
    omega_max: float = 1.0,
    guard_radius: float = 2.0,
    text: str | None = None,
) -> CriticalPointReport:
    """Find, classify and size the critical points of ``phi`` over ``box``.

    Parameters
    ----------
    phi
        The implicit curve's function of x and y.
    box
        Mission box ``(x_min, x_max, y_min, y_max)``.
    trace
        The :class:`~acvf_design.paths.tracing.ImplicitTrace` of the curve (traced here when omitted).
    v_g_max, omega_max
        Ground speed (m/s) and turn-rate limit (rad/s) for the turn-limit radius.
    guard_radius
        Requested course-hold radius (m); each point's guard is capped at half its distance to the curve.

    Raises
    ------
    PathDomainError
        If a critical point lies on the curve (``phi = 0`` there): a self-intersection or cusp.
    """
    if trace is None:
        trace = trace_implicit(phi, box)
    label = text or f"implicit: {phi}"
    derivatives = _derivatives(phi)
    fn = _functions(phi, derivatives)
    curve_pts = trace.points
    exact, why = polynomial_critical_set(phi)
    notes: list[str] = []
    families: tuple[sp.Expr, ...] = ()
    if exact is not None:
        raw_points, families = list(exact.points), exact.families
        method = "symbolic"
    else:
        raw_points = _numeric_points(fn, box, (derivatives["phi_x"], derivatives["phi_y"]))
        method = "numeric"
        notes.append(f"{why}: critical points searched numerically from seeds over the box only")
    half_diag = 0.5 * math.hypot(box[1] - box[0], box[3] - box[2])
    points = _dedupe(raw_points, 1e-7 * half_diag)
    non_isolated = []
    for family in families:
        if family == 0:
            non_isolated.append("grad phi = 0 everywhere (phi is constant)")
            continue
        hit = _family_on_curve(phi, family, box)
        if hit is not None:
            raise PathDomainError(_singular_message(label, hit[0], hit[1], "a whole curve of singular points"))
        non_isolated.append(f"{family} = 0 (a curve of critical points)")
    result = []
    second = (derivatives["phi_xx"], derivatives["phi_xy"], derivatives["phi_yy"])
    for px, py in points:
        v = _eval(fn, px, py)
        hess = np.array([[float(v["phi_xx"]), float(v["phi_xy"])], [float(v["phi_xy"]), float(v["phi_yy"])]])
        on_curve, phi0 = _on_curve(phi, (px, py), float(np.max(np.abs(hess))) if np.all(np.isfinite(hess)) else math.inf)
        if on_curve:
            raise PathDomainError(_singular_message(label, px, py, "a self-intersection or cusp"))
        lo, hi = (float(e) for e in np.linalg.eigvalsh(hess))
        kind = classify((lo, hi), max(m for _, m in values_and_sizes(second, px, py)))
        dist = float(np.min(np.hypot(curve_pts[:, 0] - px, curve_pts[:, 1] - py))) if len(curve_pts) else None
        r_max = dist if dist is not None else half_diag
        detail = _degenerate_detail(fn, (px, py), phi0, 0.01 * r_max) if kind == "degenerate" else ""
        in_box = box[0] <= px <= box[1] and box[2] <= py <= box[3]
        guard = min(guard_radius, 0.5 * dist) if dist is not None else guard_radius
        result.append(
            CriticalPoint(
                x=px,
                y=py,
                kind=kind,
                phi=phi0,
                hessian_eigenvalues=(lo, hi),
                distance_to_curve=dist,
                turn_limit_radius_m=_turn_limit_radius(fn, (px, py), r_max, v_g_max, omega_max),
                guard_radius_m=guard,
                in_box=in_box,
                detail=detail,
            )
        )
    return CriticalPointReport(
        points=tuple(result),
        non_isolated=tuple(non_isolated),
        method=method,
        box=tuple(box),  # type: ignore[arg-type]
        v_g_max=v_g_max,
        omega_max=omega_max,
        grad_min=trace.grad_min,
        grad_max=trace.grad_max,
        grad_median=trace.grad_median,
        notes=tuple(notes),
    )


def _singular_message(label: str, x: float, y: float, what: str) -> str:
    return (
        f"implicit curve '{label}' has a singular point on the curve at ({x:.6g}, {y:.6g}) (phi = 0 and grad phi = 0: {what}), "
        "where no direction s is defined; write it in parametric form instead, 'parametric: X(t), Y(t); t in [A, B]'"
    )


__all__ = ["CriticalPoint", "CriticalPointReport", "analyse_critical_points", "classify"]

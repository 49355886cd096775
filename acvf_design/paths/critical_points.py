"""Critical points of an implicit phi (grad phi = 0): found, classified and sized before code generation.

At a critical point the tangent course ``chi_t = atan2(s phi_x, -s phi_y)`` is undefined and nearby
``|grad chi_t|`` grows like 1/distance, so the demanded turn rate ``v_g |grad chi_t|`` exceeds any limit
close enough (``docs/curves.md`` §1, §4). This module

1. finds the critical points: by exact elimination when phi is a polynomial within the size budget
   (:func:`polynomial_critical_set`, ``method = "symbolic"``), otherwise ``scipy.optimize.root``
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
(:mod:`acvf_design.geometry.level_set`).

**Exact elimination** (:func:`polynomial_critical_set`). The critical points are the common real zeros of
``phi_x`` and ``phi_y``. Instead of ``sympy.solve`` (radical formulas: seconds to hours even for a cubic,
and it cannot be interrupted) the elimination works with exact rationals in FLINT, where every step is a
bounded polynomial-time computation:

1. ``g = gcd(phi_x, phi_y)``: a non-constant ``g`` is a curve of critical points (non-isolated);
   dividing it out leaves ``a = phi_x / g``, ``b = phi_y / g`` with finitely many common zeros.
2. The resultants ``res_y(a, b)`` (in x) and ``res_x(a, b)`` (in y) vanish at the x and y coordinates
   of those zeros; their real roots come from FLINT's isolated complex roots (exact where rational).
3. Each pair (x_i, y_j) where ``a`` and ``b`` vanish is a critical point: checked exactly for rational
   pairs, and for the others to rounding relative to the size of the polynomials' terms after a Newton
   polish.

The number of common zeros is at most the Bezout number ``deg a * deg b``; above :data:`MAX_BEZOUT` (or
a phi of total degree above :data:`MAX_DEGREE`, checked before anything is expanded) the exact route is
skipped and the numeric search is used, saying so. A size budget rather than a clock: it holds in any
thread or process, cannot be cut off in the middle of a C call, and gives the same answer on every
machine.

**What "zero" is measured against** (:func:`value_and_size`). Evaluating a sum of large terms that
cancel leaves a rounding error of about ``eps * size``, where ``size`` is the sum of the terms'
magnitudes at that point. So a value is zero when ``|value| <= tol * size`` there, whatever the
function's scale elsewhere. Evaluated in floats, or in mpmath at 30 digits where floats overflow.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_function
from acvf_design.errors import PathDomainError
from acvf_design.paths.language import real_derivative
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

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> report = analyse_critical_points(sym.x**2 / 6400 + sym.y**2 / 1600 - 1, (-200.0, 200.0, -200.0, 200.0))
    >>> point = report.points[0]
    >>> point.kind, (point.x, point.y), point.distance_to_curve, point.guard_radius_m
    ('minimum', (0.0, 0.0), 40.0, 2.0)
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
        ``"symbolic"`` (exact elimination on a polynomial, :func:`polynomial_critical_set`) or ``"numeric"`` (seeded scipy root).
    box
        Mission box ``(x_min, x_max, y_min, y_max)`` (m) searched.
    v_g_max, omega_max
        Speed (m/s) and turn-rate limit (rad/s) the radii are computed for.
    radius_estimate_m
        ``v_g,max / omega_max``, the turn-limit radius of an isotropic extremum.
    grad_min, grad_max, grad_median
        ``|grad phi|`` along the traced curve (the scale of phi; ``k_eff = k |grad phi|`` with the raw error).
    notes
        Remarks on how the points were found (why the numeric search was used, for example).

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> report = analyse_critical_points(sym.x**2 / 6400 + sym.y**2 / 1600 - 1, (-200.0, 200.0, -200.0, 200.0))
    >>> report.method, len(report.points), report.radius_estimate_m
    ('symbolic', 1, 15.0)
    >>> print(report.summary().splitlines()[0])
    critical points of phi (symbolic; box (-200.0, 200.0, -200.0, 200.0)): 1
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
    px, py = real_derivative(phi, sym.x), real_derivative(phi, sym.y)
    check_derivative_size((px, py), "phi")
    second = (real_derivative(px, sym.x), real_derivative(px, sym.y), real_derivative(py, sym.y))
    check_derivative_size(second, "phi", SECOND_DERIVATIVE_NODES)
    return {"phi": phi, "phi_x": px, "phi_y": py, "phi_xx": second[0], "phi_xy": second[1], "phi_yy": second[2]}


def _functions(phi: sp.Expr, exprs: dict[str, sp.Expr] | None = None) -> Any:
    return load_function(exprs if exprs is not None else _derivatives(phi), (sym.x, sym.y))


def _eval(fn: Any, x: Any, y: Any) -> dict[str, np.ndarray]:
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    shape = np.broadcast(x, y).shape
    with np.errstate(all="ignore"):
        out = fn(x, y)
    return {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in out.items()}


def classify(eigenvalues: tuple[float, float], scale: float) -> str:
    """``minimum``/``maximum``/``saddle`` from the Hessian eigenvalues, ``degenerate`` when one is ~0 vs ``scale``.

    Parameters
    ----------
    eigenvalues
        The Hessian's eigenvalues ``(lo, hi)``, ascending.
    scale
        The size the eigenvalues are compared with: one whose magnitude is at most
        :data:`DEGENERATE_TOLERANCE` times it counts as zero.

    Returns
    -------
    str
        ``"minimum"``, ``"maximum"``, ``"saddle"`` or ``"degenerate"``.

    Examples
    --------
    >>> classify((1.0, 2.0), 1.0), classify((-1.0, 2.0), 1.0), classify((-2.0, -1.0), 1.0), classify((1e-9, 1.0), 1.0)
    ('minimum', 'saddle', 'maximum', 'degenerate')
    """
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
    text
        The path's text for error messages (default: ``"implicit: PHI"``).

    Returns
    -------
    CriticalPointReport
        The isolated points (classified, with their turn-limit and guard radii), the non-isolated
        sets, the method used and ``|grad phi|`` along the curve.

    Raises
    ------
    PathDomainError
        If a critical point lies on the curve (``phi = 0`` there): a self-intersection or cusp.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> box = (-200.0, 200.0, -200.0, 200.0)
    >>> report = analyse_critical_points(sym.x**2 / 6400 + sym.y**2 / 1600 - 1, box)
    >>> [(p.kind, p.x, p.y) for p in report.points], report.method
    ([('minimum', 0.0, 0.0)], 'symbolic')
    >>> analyse_critical_points((sym.x**2 + sym.y**2) ** 2 - 2 * 50**2 * (sym.x**2 - sym.y**2), box)
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathDomainError: ...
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


# Exact elimination for a polynomial phi.

#: Largest total degree of phi tried exactly (a bound computed from the tree, before any expansion).
MAX_DEGREE = 24
#: Largest Bezout number ``deg a * deg b`` of the reduced gradient system solved exactly.
MAX_BEZOUT = 144
#: Relative residual (vs the sum of the terms' magnitudes) accepted for a polished irrational pair.
PAIR_TOLERANCE = 1e-10


@dataclass(frozen=True)
class PolynomialCriticalSet:
    """The critical set of a polynomial phi.

    Attributes
    ----------
    points
        Isolated critical points ``(x, y)`` (real; exact where rational).
    families
        Non-isolated critical sets: the real curves ``g = 0`` of the square-free factors of
        ``gcd(phi_x, phi_y)``, as SymPy expressions in x and y.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> critical, _ = polynomial_critical_set((sym.x**2 + sym.y**2 - 1) ** 2)
    >>> critical.points, critical.families
    (((0.0, 0.0),), (x**2 + y**2 - 1,))
    """

    points: tuple[tuple[float, float], ...]
    families: tuple[sp.Expr, ...]


def degree_bound(expr: sp.Expr) -> float:
    """An upper bound on the total degree of a polynomial ``expr`` in x and y, read from its tree (no expansion).

    Parameters
    ----------
    expr
        An expression in x and y.

    Returns
    -------
    float
        The bound; ``inf`` where ``expr`` is not a polynomial (a function, a negative power).

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> degree_bound((sym.x**2 * sym.y + sym.y**3) ** 4), degree_bound(1 / sym.x)
    (12.0, inf)
    """
    if expr.is_Symbol:
        return 1.0
    if expr.is_Number or not expr.free_symbols:
        return 0.0
    if expr.is_Add:
        return max(degree_bound(a) for a in expr.args)
    if expr.is_Mul:
        return sum(degree_bound(a) for a in expr.args)
    if expr.is_Pow and expr.exp.is_Integer and expr.exp >= 0:
        return float(expr.exp) * degree_bound(expr.base)
    return math.inf


def _flint() -> object | None:
    try:
        import flint
    except ImportError:  # pragma: no cover - a core dependency
        return None
    return flint if hasattr(flint, "fmpq_mpoly_ctx") else None


def _to_flint(flint: object, ctx: object, poly: sp.Poly) -> object:
    terms = {monom: flint.fmpq(int(c.p), int(c.q)) for monom, c in poly.terms()}  # type: ignore[attr-defined]
    return ctx.from_dict(terms)  # type: ignore[attr-defined]


def _to_sympy(p: object) -> sp.Expr:
    return sp.Add(*[sp.Rational(int(c.p), int(c.q)) * sym.x**i * sym.y**j for (i, j), c in p.to_dict().items()])  # type: ignore[attr-defined]


class _Float:
    """A flint polynomial as float monomials (scaled to a largest coefficient of 1), with its partial derivatives."""

    def __init__(self, p: object) -> None:
        items = list(p.to_dict().items())  # type: ignore[attr-defined]
        big = max(abs(c) for _, c in items) if items else 1
        self.i = np.array([m[0] for m, _ in items], dtype=float)
        self.j = np.array([m[1] for m, _ in items], dtype=float)
        self.c = np.array([float(c / big) for _, c in items], dtype=float)

    def value_and_size(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with np.errstate(all="ignore"):
            terms = self.c * np.power.outer(x, self.i) * np.power.outer(y, self.j)
        return terms.sum(axis=-1), np.abs(terms).sum(axis=-1)

    def gradient(self, x: float, y: float) -> tuple[float, float]:
        with np.errstate(all="ignore"):
            gx = np.sum(self.c * self.i * np.power(x, np.maximum(self.i - 1, 0)) * np.power(y, self.j))
            gy = np.sum(self.c * self.j * np.power(x, self.i) * np.power(y, np.maximum(self.j - 1, 0)))
        return float(gx), float(gy)


def _real_roots(flint: object, r: object, var: int) -> list[object]:
    """Real roots of the univariate resultant ``r`` (a flint mpoly in one variable): fmpq where rational, else float."""
    items = r.to_dict()  # type: ignore[attr-defined]
    degree = max((m[var] for m in items), default=0)
    coeffs = [flint.fmpq(0)] * (degree + 1)  # type: ignore[attr-defined]
    for monom, c in items.items():
        coeffs[monom[var]] = c
    q = flint.fmpq_poly(coeffs)  # type: ignore[attr-defined]
    if q.degree() <= 0:
        return []
    roots: list[object] = []
    rest = q
    for value, _mult in q.roots():
        roots.append(value)
        while rest.degree() > 0 and rest(value) == 0:
            rest = rest // flint.fmpq_poly([-value, 1])  # type: ignore[attr-defined]
    if rest.degree() > 0:
        for z, _mult in rest.complex_roots():
            if z.imag.contains(0):
                roots.append(float(z.real.mid()))
    return roots


def polynomial_critical_set(phi: sp.Expr) -> tuple[PolynomialCriticalSet | None, str]:
    """The critical set of a polynomial ``phi`` by exact elimination (see the module docstring), within the size budget.

    Parameters
    ----------
    phi
        A polynomial in x and y.

    Returns
    -------
    tuple
        ``(PolynomialCriticalSet, "")``, or ``(None, why)`` when ``phi`` is not a polynomial or is above
        :data:`MAX_DEGREE` or :data:`MAX_BEZOUT` (the caller then searches numerically).

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> polynomial_critical_set(sym.x**2 - sym.y**2 + 1)
    (PolynomialCriticalSet(points=((0.0, 0.0),), families=()), '')
    >>> polynomial_critical_set(sym.x**30)[1]
    'phi has degree up to 30, above the exact-solution budget of 24'
    """
    if not phi.is_polynomial(sym.x, sym.y):
        return None, "phi is not a polynomial"
    flint = _flint()
    if flint is None:
        return None, "python-flint's multivariate polynomials are not available"
    bound = degree_bound(phi)
    if bound > MAX_DEGREE:
        return None, f"phi has degree up to {bound:g}, above the exact-solution budget of {MAX_DEGREE}"
    exact = sp.nsimplify(phi, rational=True)
    poly = sp.Poly(exact, sym.x, sym.y)
    if not all(c.is_Rational for c in poly.coeffs()):
        return None, "phi has irrational coefficients"
    ctx = flint.fmpq_mpoly_ctx.get(("x", "y"), "lex")
    p = _to_flint(flint, ctx, poly)
    gx, gy = p.derivative("x"), p.derivative("y")
    if gx.is_zero() and gy.is_zero():
        return PolynomialCriticalSet((), (sp.Integer(0),)), ""
    g = gx.gcd(gy)
    families: list[sp.Expr] = []
    if not g.is_constant():
        _, factors = g.factor_squarefree()
        families = [_to_sympy(f) for f, _ in factors]
    a, b = gx / g if not gx.is_zero() else gx, gy / g if not gy.is_zero() else gy
    if a.is_zero() or b.is_zero() or a.is_constant() or b.is_constant():
        return PolynomialCriticalSet((), tuple(families)), ""
    bezout = a.total_degree() * b.total_degree()
    if bezout > MAX_BEZOUT:
        return None, f"the gradient system has up to {bezout} solutions, above the exact-solution budget of {MAX_BEZOUT}"
    xs = _real_roots(flint, a.resultant(b, "y"), 0)
    ys = _real_roots(flint, a.resultant(b, "x"), 1)
    return PolynomialCriticalSet(tuple(_pairs(a, b, xs, ys)), tuple(families)), ""


def _pairs(a: object, b: object, xs: list[object], ys: list[object]) -> list[tuple[float, float]]:
    """The pairs ``(x_i, y_j)`` that are common zeros of ``a`` and ``b``."""
    fa, fb = _Float(a), _Float(b)
    found: list[tuple[float, float]] = []
    for x0 in xs:
        for y0 in ys:
            exact = not isinstance(x0, float) and not isinstance(y0, float)
            if exact:
                if a(x0, y0) == 0 and b(x0, y0) == 0:  # type: ignore[operator]
                    found.append((float(x0), float(y0)))  # type: ignore[arg-type]
                continue
            p = _polish(fa, fb, float(x0), float(y0))  # type: ignore[arg-type]
            if p is not None:
                found.append(p)
    out: list[tuple[float, float]] = []
    for p in found:
        if all(math.hypot(p[0] - q[0], p[1] - q[1]) > 1e-9 * max(1.0, math.hypot(*p)) for q in out):
            out.append(p)
    return sorted(out)


def _polish(fa: _Float, fb: _Float, x: float, y: float) -> tuple[float, float] | None:
    """A few Newton steps on ``a = b = 0`` from ``(x, y)``; the point if the residual is at rounding level, else None."""
    va, sa = fa.value_and_size(np.array(x), np.array(y))
    vb, sb = fb.value_and_size(np.array(x), np.array(y))
    if abs(va) > 1e-6 * sa or abs(vb) > 1e-6 * sb:
        return None  # not a pair of the same solution
    for _ in range(4):
        (ax, ay), (bx, by) = fa.gradient(x, y), fb.gradient(x, y)
        det = ax * by - ay * bx
        if not math.isfinite(det) or det == 0:
            break
        dx, dy = (float(va) * by - float(vb) * ay) / det, (ax * float(vb) - bx * float(va)) / det
        if math.hypot(dx, dy) > 1e-6 * max(1.0, math.hypot(x, y)):
            break  # the pair is not that close to a solution: keep it unpolished
        x, y = x - dx, y - dy
        va, sa = fa.value_and_size(np.array(x), np.array(y))
        vb, sb = fb.value_and_size(np.array(x), np.array(y))
    if abs(va) <= PAIR_TOLERANCE * sa and abs(vb) <= PAIR_TOLERANCE * sb:
        return float(x), float(y)
    return None


# The value of an expression beside the size of its terms.


def value_and_size(expr: sp.Expr, x: float, y: float) -> tuple[float, float]:
    """``(value, size)`` of ``expr`` at ``(x, y)``: size is the sum of the magnitudes of its terms.

    A sum's size is the sum of its terms' sizes, a product's the product of its factors', a positive
    integer power's the power of its base's; a function ``g(u)`` (``sin``, ``exp``, ``u**-1``, ...) has
    size ``|g(u)| + |g'(u)| size(u)``: its own magnitude plus what the rounding of its argument moves
    it by. Rounding in evaluating ``expr`` is about ``eps * size``, so "zero" means ``|value| <= tol *
    size`` (relative to the terms at that point, whatever the scale elsewhere).

    Parameters
    ----------
    expr
        An expression in x and y.
    x, y
        The point.

    Returns
    -------
    tuple of float
        The value and the size (evaluated in mpmath where floats would overflow).

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> value_and_size(sym.x - sym.y, 1e8, 1e8)
    (0.0, 200000000.0)
    """
    return values_and_sizes((expr,), x, y)[0]


def values_and_sizes(exprs: tuple[sp.Expr, ...], x: float, y: float) -> list[tuple[float, float]]:
    """:func:`value_and_size` of several expressions at one point, sharing their common sub-expressions.

    In floats first; where anything overflows or is not finite, again in mpmath at 30 digits.

    Parameters
    ----------
    exprs
        Expressions in x and y.
    x, y
        The point.

    Returns
    -------
    list of tuple
        ``(value, size)`` of each expression.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> values_and_sizes((sym.x**2, sym.x * sym.y - 6), 3.0, 2.0)
    [(9.0, 9.0), (0.0, 12.0)]
    """
    import mpmath

    try:
        memo: dict = {sym.x: (float(x), abs(float(x))), sym.y: (float(y), abs(float(y)))}
        out = [_walk(e, memo, _FLOATS) for e in exprs]
        if all(math.isfinite(v) and math.isfinite(m) for v, m in out):
            return [(float(v), float(m)) for v, m in out]
    except (OverflowError, ZeroDivisionError):
        pass
    memo = {sym.x: (mpmath.mpf(x), abs(mpmath.mpf(x))), sym.y: (mpmath.mpf(y), abs(mpmath.mpf(y)))}
    with mpmath.workdps(30):
        return [(float(v), float(m)) for v, m in (_walk(e, memo, mpmath) for e in exprs)]


class _Floats:
    """The few mpmath names :func:`_walk` uses, on Python floats (fast; overflow raises and falls back to mpmath)."""

    sin, cos, tan, asin, acos, atan = math.sin, math.cos, math.tan, math.asin, math.acos, math.atan
    sinh, cosh, tanh, exp, log, sqrt = math.sinh, math.cosh, math.tanh, math.exp, math.log, math.sqrt
    fsum, fprod = staticmethod(math.fsum), staticmethod(math.prod)
    mpf, mpc = float, complex
    pi, e, nan = math.pi, math.e, math.nan

    @staticmethod
    def nstr(value: float, digits: int) -> str:
        return repr(value)


_FLOATS = _Floats()


def _slopes(mp: Any) -> dict[str, tuple[Any, Any]]:
    """``name: (g, g')`` for the functions of the path language."""
    return {
        "sin": (mp.sin, mp.cos),
        "cos": (mp.cos, mp.sin),
        "tan": (mp.tan, lambda u: 1 + mp.tan(u) ** 2),
        "asin": (mp.asin, lambda u: 1 / mp.sqrt(1 - u * u)),
        "acos": (mp.acos, lambda u: 1 / mp.sqrt(1 - u * u)),
        "atan": (mp.atan, lambda u: 1 / (1 + u * u)),
        "sinh": (mp.sinh, mp.cosh),
        "cosh": (mp.cosh, mp.sinh),
        "tanh": (mp.tanh, lambda u: 1 - mp.tanh(u) ** 2),
        "exp": (mp.exp, mp.exp),
        "log": (mp.log, lambda u: 1 / u),
        "Abs": (abs, lambda u: 1),
    }


def _number(expr: sp.Expr, mp: Any) -> Any:
    if expr.is_Rational:
        return mp.mpf(int(expr.p)) / int(expr.q)
    if expr is sp.pi:
        return +mp.pi
    if expr is sp.E:
        return +mp.e
    return mp.mpf(str(sp.Float(expr, 30)))


def _walk(expr: sp.Expr, memo: dict, mp: Any) -> tuple[Any, Any]:
    """``(value, size)`` of ``expr``, memoised on sub-expressions (a derivative repeats its factors many times)."""
    hit = memo.get(expr)
    if hit is not None:
        return hit
    out = _node(expr, memo, mp)
    memo[expr] = out
    return out


def _node(expr: sp.Expr, memo: dict, mp: Any) -> tuple[Any, Any]:
    if expr.is_Number or expr.is_NumberSymbol:
        v = _number(expr, mp)
        return v, abs(v)
    if expr.is_Add or expr.is_Mul:
        parts = [_walk(a, memo, mp) for a in expr.args]
        if expr.is_Add:
            return mp.fsum(p[0] for p in parts), mp.fsum(p[1] for p in parts)
        return mp.fprod(p[0] for p in parts), mp.fprod(p[1] for p in parts)
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        v, m = _walk(expr.base, memo, mp)
        n = int(expr.exp)
        return v**n, m**n
    # a function g of one argument u: its own magnitude plus what the argument's rounding moves it by
    name = type(expr).__name__
    table = _slopes(mp)
    if expr.is_Pow and expr.exp.is_Number:
        e = _number(expr.exp, mp)
        fn, slope, arg = (lambda u: u**e), (lambda u: e * u ** (e - 1)), expr.base
    elif len(expr.args) == 1 and name in table:
        (fn, slope), arg = table[name], expr.args[0]
    else:
        subs = {k: sp.Float(mp.nstr(v[0], 30), 30) for k, v in memo.items() if isinstance(k, sp.Symbol)}
        z = complex(sp.N(expr.subs(subs), 30))
        real = mp.mpf(z.real) if abs(z.imag) <= 1e-12 * max(1.0, abs(z.real)) else mp.nan
        return real, abs(real)
    u, m = _walk(arg, memo, mp)
    try:
        value = fn(u)
        rate = slope(u) if m > 0 else 0
    except (ValueError, ZeroDivisionError, TypeError):
        return mp.nan, mp.nan
    if isinstance(value, mp.mpc) or isinstance(rate, mp.mpc):
        return mp.nan, mp.nan
    return value, abs(value) + abs(rate) * m


__all__ = [
    "MAX_BEZOUT",
    "MAX_DEGREE",
    "CriticalPoint",
    "CriticalPointReport",
    "PolynomialCriticalSet",
    "analyse_critical_points",
    "classify",
    "degree_bound",
    "polynomial_critical_set",
    "value_and_size",
    "values_and_sizes",
]

"""Tracing a curve: the zero contour of an implicit phi in a mission box, or samples of a parametric curve.

The trace gives what the direction, guards and plots need: the polylines, whether the curve is closed,
its rotation sense (the sign of the signed area: which ``s`` or ``d`` flies counter-clockwise), length,
curvature and self-intersections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_function
from acvf_design.errors import ParameterError, PathDomainError, PathSyntaxError
from acvf_design.paths.language import real_derivative

#: Default mission box ``(x_min, x_max, y_min, y_max)`` in metres: where implicit curves are traced and
#: critical points are searched. A closed curve that leaves it is treated as open.
DEFAULT_BOX = (-200.0, 200.0, -200.0, 200.0)
#: Grid points per axis of the implicit-contour trace.
TRACE_GRID = 401
#: Samples of a parametric curve for tracing, orientation and the start-up global projection.
PARAMETRIC_SAMPLES = 4000
#: Relative gap |r(a) - r(b)| / size below which a parametric curve is closed.
CLOSED_TOLERANCE = 1e-7
#: Relative |signed area| / bounding-box area below which a closed curve has no rotation sense.
ROTATION_TOLERANCE = 1e-3
#: Largest total size (expression-tree nodes) of phi's first derivatives that is traced and analysed.
#: Each derivative order multiplies a product's size by its number of factors, and the law needs phi's
#: second derivatives: a phi past this is refused in bounded time instead of differentiated for minutes.
MAX_DERIVATIVE_NODES = 6000


# ---------------------------------------------------------------------------------------------------------
# numeric helpers


def _evaluate(fn: Any, *args: np.ndarray) -> dict[str, np.ndarray]:
    shape = np.broadcast(*args).shape
    with np.errstate(all="ignore"):
        out = fn(*args)
    return {key: np.broadcast_to(np.asarray(value, dtype=float), shape) for key, value in out.items()}


def signed_area(points: np.ndarray) -> float:
    """Shoelace signed area of the polyline ``points`` (n, 2), closed by its first point (> 0: CCW)."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def check_box(box: tuple[float, float, float, float] | None) -> tuple[float, float, float, float]:
    """``box`` as a tuple of four floats, checked; ``None`` is :data:`DEFAULT_BOX`.

    Parameters
    ----------
    box
        Mission box ``(x_min, x_max, y_min, y_max)`` (m), or ``None``.

    Returns
    -------
    tuple of float
        The box.

    Raises
    ------
    ParameterError
        Unless the box has four finite values with ``x_min < x_max`` and ``y_min < y_max``.

    Examples
    --------
    >>> check_box(None), check_box([0, 10, -5, 5])
    ((-200.0, 200.0, -200.0, 200.0), (0.0, 10.0, -5.0, 5.0))
    >>> check_box((1, 0, 0, 1))
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: box must be finite (x_min, x_max, y_min, y_max) with min < max, got (1.0, 0.0, 0.0, 1.0)
    """
    box = DEFAULT_BOX if box is None else tuple(float(v) for v in box)
    if len(box) != 4 or not all(math.isfinite(v) for v in box) or not (box[1] > box[0] and box[3] > box[2]):
        raise ParameterError(f"box must be finite (x_min, x_max, y_min, y_max) with min < max, got {box!r}")
    return box  # type: ignore[return-value]


# ---------------------------------------------------------------------------------------------------------
# implicit trace


@dataclass(frozen=True, eq=False)
class ImplicitTrace:
    """The zero contour of ``phi`` inside a box, refined onto the curve (made by :func:`trace_implicit`).

    Attributes
    ----------
    box
        ``(x_min, x_max, y_min, y_max)`` traced.
    components
        Polylines (n, 2) on the curve, oriented along ``s = +1``.
    closed
        Whether each component closes inside the box.
    areas
        Signed area of each closed component traced along ``s = +1`` (0 for open ones).
    ccw_sign
        The ``s`` that flies the largest closed component counter-clockwise (``+1`` when none is closed).
    grad_min, grad_max, grad_median
        ``|grad phi|`` along the traced curve.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> trace = trace_implicit(sym.x**2 + sym.y**2 - 2500)
    >>> len(trace.components), trace.is_closed, trace.ccw_sign, round(trace.grad_min, 3)
    (1, True, 1, 100.0)
    """

    box: tuple[float, float, float, float]
    components: tuple[np.ndarray, ...]
    closed: tuple[bool, ...]
    areas: tuple[float, ...]
    ccw_sign: int
    grad_min: float
    grad_max: float
    grad_median: float

    @property
    def points(self) -> np.ndarray:
        """Every traced point, stacked (m, 2)."""
        return np.vstack(self.components)

    @property
    def is_closed(self) -> bool:
        """True when every traced component closes inside the box."""
        return all(self.closed)

    @property
    def has_rotation(self) -> bool:
        """True when some component is closed (so 'counter-clockwise' has a meaning)."""
        return any(self.closed)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no polylines)."""
        return {
            "box": list(self.box),
            "components": len(self.components),
            "closed": list(self.closed),
            "signed_areas_s_plus": [round(a, 6) for a in self.areas],
            "ccw_sign": self.ccw_sign,
            "grad_min": self.grad_min,
            "grad_max": self.grad_max,
            "grad_median": self.grad_median,
        }


def tree_size(expr: sp.Expr, limit: int | None = None) -> int:
    """Nodes of ``expr``'s tree (counting stops past ``limit``)."""
    n = 0
    for _ in sp.preorder_traversal(expr):
        n += 1
        if limit is not None and n > limit:
            break
    return n


def check_derivative_size(derivatives: tuple[sp.Expr, ...], what: str, limit: int = MAX_DERIVATIVE_NODES) -> None:
    """Refuse (:class:`~acvf_design.errors.PathSyntaxError`) derivatives whose trees add up to more than ``limit`` nodes.

    Parameters
    ----------
    derivatives
        The derivative expressions.
    what
        What they are derivatives of, for the error message (``"phi"``, ``"phi = ..."``).
    limit
        The most expression-tree nodes they may have together.

    Raises
    ------
    PathSyntaxError
        If their trees add up to more than ``limit`` nodes (counting stops there).

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> check_derivative_size((2 * sym.x, 2 * sym.y), "phi")
    >>> check_derivative_size((2 * sym.x, 2 * sym.y), "phi", limit=3)
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathSyntaxError: phi is too large to analyse: its derivatives exceed 3 expression nodes ...
    """
    total = 0
    for d in derivatives:
        total += tree_size(d, limit - total)
        if total > limit:
            raise PathSyntaxError(
                f"{what} is too large to analyse: its derivatives exceed {limit} expression nodes "
                "(a product of many factors grows with each derivative); simplify it or split it into fewer factors"
            )


def _grad_functions(phi: sp.Expr) -> Any:
    gradient = (real_derivative(phi, sym.x), real_derivative(phi, sym.y))
    check_derivative_size(gradient, f"phi = {phi}" if tree_size(phi, 60) <= 60 else "phi")
    return load_function({"phi": phi, "phi_x": gradient[0], "phi_y": gradient[1]}, (sym.x, sym.y))


def _refine_onto_curve(fn: Any, pts: np.ndarray, steps: int = 3) -> np.ndarray:
    """Newton steps ``p <- p - phi grad/|grad|²`` that move contour vertices onto phi = 0."""
    p = pts.copy()
    for _ in range(steps):
        v = _evaluate(fn, p[:, 0], p[:, 1])
        g2 = v["phi_x"] ** 2 + v["phi_y"] ** 2
        ok = np.isfinite(v["phi"]) & (g2 > 0)
        factor = np.where(ok, v["phi"] / np.where(ok, g2, 1.0), 0.0)
        step = np.stack([factor * v["phi_x"], factor * v["phi_y"]], axis=1)
        # never move a vertex by more than a grid cell: the trace is already that close.
        p = p - np.clip(step, -1.0, 1.0)
    return p


@lru_cache(maxsize=64)
def trace_implicit(phi: sp.Expr, box: tuple[float, float, float, float] = DEFAULT_BOX) -> ImplicitTrace:
    """Trace the zero contour of ``phi`` over ``box`` (grown up to 125 times when it holds no zero).

    The contour of phi on a :data:`TRACE_GRID` grid, its vertices moved onto ``phi = 0`` by Newton steps;
    the result is cached for the same ``phi`` and box.

    Parameters
    ----------
    phi
        The level-set function, a SymPy expression in ``x`` and ``y``.
    box
        Mission box ``(x_min, x_max, y_min, y_max)`` (m).

    Returns
    -------
    ImplicitTrace
        The traced components, whether each is closed, their signed areas and ``|grad phi|`` on them.

    Raises
    ------
    PathDomainError
        If ``phi`` has no zero crossing in the box or in the grown boxes.
    PathSyntaxError
        If phi's first derivatives are larger than :data:`MAX_DERIVATIVE_NODES`.
    ParameterError
        For a box :func:`check_box` refuses.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> trace = trace_implicit(sym.x**2 + sym.y**2 - 2500)
    >>> trace.closed, round(trace.areas[0] / 2500, 2)
    ((True,), 3.14)
    """
    import contourpy

    fn = _grad_functions(phi)
    box = check_box(box)
    for growth in (1.0, 5.0, 25.0, 125.0):
        cx, cy = 0.5 * (box[0] + box[1]), 0.5 * (box[2] + box[3])
        hx, hy = 0.5 * (box[1] - box[0]) * growth, 0.5 * (box[3] - box[2]) * growth
        trial = (cx - hx, cx + hx, cy - hy, cy + hy)
        xs = np.linspace(trial[0], trial[1], TRACE_GRID)
        ys = np.linspace(trial[2], trial[3], TRACE_GRID)
        gx, gy = np.meshgrid(xs, ys)
        z = _evaluate(fn, gx, gy)["phi"]
        if not np.any(np.isfinite(z)):
            continue
        lines = contourpy.contour_generator(xs, ys, np.ma.masked_invalid(z), line_type="Separate").lines(0.0)
        lines = [np.asarray(line, dtype=float) for line in lines if len(line) >= 3]
        lines = _drop_false_crossings(fn, lines, float(xs[1] - xs[0]), float(ys[1] - ys[0]))
        if lines:
            return _finish_trace(fn, trial, lines)
    raise PathDomainError(
        f"phi = {phi} has no zero crossing in the mission box {box} (nor in one 125 times larger): there is no curve to fly"
    )


def _drop_false_crossings(fn: Any, lines: list[np.ndarray], hx: float, hy: float) -> list[np.ndarray]:
    """Contour lines cut where they are not on the curve: a sign change of phi across a pole (``1/(x - 3.5) - y``).

    A vertex is kept where phi is finite and its first-order distance ``|phi| / |grad phi|`` to the zero
    set is within a grid cell; a line is cut at every other vertex (a cut closed line becomes open).
    """
    cell = math.hypot(hx, hy)
    out: list[np.ndarray] = []
    for line in lines:
        v = _evaluate(fn, line[:, 0], line[:, 1])
        with np.errstate(all="ignore"):
            distance = np.abs(v["phi"]) / np.hypot(v["phi_x"], v["phi_y"])
        good = (v["phi"] == 0) | (np.isfinite(distance) & (distance <= cell))
        if np.all(good):
            out.append(line)
            continue
        edges = np.flatnonzero(np.diff(np.concatenate([[0], good.astype(int), [0]])))
        out.extend(line[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= 3)
    return out


def _finish_trace(fn: Any, box: tuple[float, float, float, float], lines: list[np.ndarray]) -> ImplicitTrace:
    components, closed, areas = [], [], []
    for line in lines:
        is_closed = bool(np.allclose(line[0], line[-1]))
        pts = _refine_onto_curve(fn, line[:-1] if is_closed else line)
        v = _evaluate(fn, pts[:, 0], pts[:, 1])
        # orient along s = +1, whose tangent is (-phi_y, phi_x)
        seg = np.diff(pts, axis=0)
        along = np.sum(seg[:, 0] * -v["phi_y"][:-1] + seg[:, 1] * v["phi_x"][:-1])
        if along < 0:
            pts = pts[::-1]
        components.append(pts)
        closed.append(is_closed)
        areas.append(signed_area(pts) if is_closed else 0.0)
    allpts = np.vstack(components)
    v = _evaluate(fn, allpts[:, 0], allpts[:, 1])
    g = np.hypot(v["phi_x"], v["phi_y"])
    g = g[np.isfinite(g)]
    closed_areas = [a for a, c in zip(areas, closed, strict=True) if c]
    main = max(closed_areas, key=abs) if closed_areas else 0.0
    ccw_sign = -1 if main < 0 else 1
    return ImplicitTrace(
        box=box,
        components=tuple(components),
        closed=tuple(closed),
        areas=tuple(areas),
        ccw_sign=ccw_sign,
        grad_min=float(np.min(g)) if g.size else 0.0,
        grad_max=float(np.max(g)) if g.size else 0.0,
        grad_median=float(np.median(g)) if g.size else 0.0,
    )


# ---------------------------------------------------------------------------------------------------------
# parametric trace


@dataclass(frozen=True, eq=False)
class ParametricTrace:
    """The parametric curve sampled over its domain, with what the projection needs to know (made by :func:`trace_parametric`).

    Attributes
    ----------
    w
        Sample parameters (``PARAMETRIC_SAMPLES`` of them, the domain end excluded when closed).
    points
        ``(X, Y)`` at ``w`` (n, 2).
    closed
        Whether the ends meet (numerically).
    signed_area
        Signed area traced with increasing t (0 when open).
    ccw_sign
        The ``d`` that flies the curve counter-clockwise (``+1`` when it has no rotation sense).
    has_rotation
        False for open curves and for closed curves whose lobes cancel (figure-eight).
    self_intersections
        Approximate points where the curve crosses itself.
    min_radius_of_curvature
        ``1/kappa_max`` over the samples (m; ``inf`` for a straight line).
    length
        Arc length (m).

    Examples
    --------
    >>> import math
    >>> import sympy as sp
    >>> from acvf_design import symbols as sym
    >>> trace = trace_parametric(60 * sp.sin(sym.t), 30 * sp.sin(2 * sym.t), 0.0, 2 * math.pi)
    >>> trace.closed, trace.has_rotation, len(trace.self_intersections), trace.points.shape
    (True, False, 1, (4000, 2))
    """

    w: np.ndarray
    points: np.ndarray
    closed: bool
    signed_area: float
    ccw_sign: int
    has_rotation: bool
    self_intersections: tuple[tuple[float, float], ...]
    min_radius_of_curvature: float
    length: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no samples)."""
        return {
            "closed": self.closed,
            "signed_area": self.signed_area,
            "ccw_sign": self.ccw_sign,
            "has_rotation": self.has_rotation,
            "self_intersections": [list(p) for p in self.self_intersections],
            "min_radius_of_curvature_m": self.min_radius_of_curvature if math.isfinite(self.min_radius_of_curvature) else None,
            "length_m": self.length,
        }


def parametric_derivatives(X: sp.Expr, Y: sp.Expr) -> dict[str, sp.Expr]:
    """``X, Y, X', Y', X'', Y''`` as expressions in t.

    Parameters
    ----------
    X, Y
        The coordinates, SymPy expressions in ``t``.

    Returns
    -------
    dict of str to sympy.Expr
        ``{"X", "Y", "dX", "dY", "d2X", "d2Y"}`` (derivatives by :func:`~acvf_design.paths.language.real_derivative`).

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design import symbols as sym
    >>> parametric_derivatives(80 * sp.cos(sym.t), 40 * sp.sin(sym.t))["d2Y"]
    -40*sin(t)
    """
    dx, dy = real_derivative(X, sym.t), real_derivative(Y, sym.t)
    return {"X": X, "Y": Y, "dX": dx, "dY": dy, "d2X": real_derivative(dx, sym.t), "d2Y": real_derivative(dy, sym.t)}


def _segment_crossings(points: np.ndarray, closed: bool) -> list[tuple[float, float]]:
    """Proper crossings between non-adjacent segments of a polyline (vectorised, O(n²) on ~600 points)."""
    p = points
    if closed:
        p = np.vstack([p, p[:1]])
    a, b = p[:-1], p[1:]
    n = len(a)
    d = b - a
    # pairs i < j - 1 (and not the closing pair first/last)
    i, j = np.triu_indices(n, k=2)
    if closed:
        keep = ~((i == 0) & (j == n - 1))
        i, j = i[keep], j[keep]
    denom = d[i, 0] * d[j, 1] - d[i, 1] * d[j, 0]
    ok = np.abs(denom) > 1e-300
    r = a[j] - a[i]
    with np.errstate(all="ignore"):
        u = (r[:, 0] * d[j, 1] - r[:, 1] * d[j, 0]) / denom
        v = (r[:, 0] * d[i, 1] - r[:, 1] * d[i, 0]) / denom
    hit = ok & (u >= 0) & (u < 1) & (v >= 0) & (v < 1)
    found: list[tuple[float, float]] = []
    scale = max(1.0, float(np.max(np.ptp(points, axis=0))))
    for k in np.flatnonzero(hit):
        q = a[i[k]] + u[k] * d[i[k]]
        if all(math.hypot(q[0] - f[0], q[1] - f[1]) > 1e-3 * scale for f in found):
            found.append((float(q[0]), float(q[1])))
    return found


@lru_cache(maxsize=64)
def trace_parametric(X: sp.Expr, Y: sp.Expr, lo: float, hi: float) -> ParametricTrace:
    """Sample ``(X, Y)`` over ``[lo, hi]``: closedness, rotation sense, self-intersections, curvature.

    :data:`PARAMETRIC_SAMPLES` evenly spaced parameters; the result is cached for the same curve and domain.

    Parameters
    ----------
    X, Y
        The coordinates (m), SymPy expressions in ``t``.
    lo, hi
        The domain of ``t``.

    Returns
    -------
    ParametricTrace
        The samples, whether the curve is closed, its rotation sense, self-intersections, smallest radius
        of curvature and length.

    Raises
    ------
    PathDomainError
        If the curve is undefined somewhere on its domain, or stops (``|r'| = 0``: a cusp or a
        stationary point, where the tangent and the projection are undefined).

    Examples
    --------
    >>> import math
    >>> import sympy as sp
    >>> from acvf_design import symbols as sym
    >>> trace = trace_parametric(80 * sp.cos(sym.t), 40 * sp.sin(sym.t), 0.0, 2 * math.pi)
    >>> trace.closed, trace.ccw_sign, round(trace.min_radius_of_curvature, 3), round(trace.length, 1)
    (True, 1, 20.0, 387.5)
    """
    fn = load_function(parametric_derivatives(X, Y), (sym.t,))
    w = np.linspace(lo, hi, PARAMETRIC_SAMPLES + 1)
    v = _evaluate(fn, w)
    bad = ~np.all(np.isfinite(np.stack(list(v.values()))), axis=0)
    if np.any(bad):
        raise PathDomainError(f"the parametric curve is undefined or not finite at t = {w[np.argmax(bad)]:g}")
    pts = np.stack([v["X"], v["Y"]], axis=1)
    size = max(1.0, float(np.max(np.ptp(pts, axis=0))))
    speed = np.hypot(v["dX"], v["dY"])
    if np.min(speed) <= 1e-9 * size / (hi - lo):
        k = int(np.argmin(speed))
        raise PathDomainError(
            f"the parametric curve stops at t = {w[k]:g} (|r'| = 0: a cusp or a stationary point, where the tangent "
            "and the closest point are undefined); reparametrise it so that (X', Y') never vanishes"
        )
    closed = bool(math.hypot(*(pts[-1] - pts[0])) <= CLOSED_TOLERANCE * size)
    samples_w, samples = (w[:-1], pts[:-1]) if closed else (w, pts)
    area = signed_area(samples) if closed else 0.0
    box_area = float(np.prod(np.maximum(np.ptp(pts, axis=0), 1e-12)))
    has_rotation = closed and abs(area) > ROTATION_TOLERANCE * box_area
    ccw_sign = (-1 if area < 0 else 1) if has_rotation else 1
    curvature = np.abs(v["dX"] * v["d2Y"] - v["dY"] * v["d2X"]) / speed**3
    kappa_max = float(np.max(curvature))
    coarse = pts[:: max(1, PARAMETRIC_SAMPLES // 600)]
    crossings = _segment_crossings(coarse[:-1] if closed else coarse, closed)
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    return ParametricTrace(
        w=samples_w,
        points=samples,
        closed=closed,
        signed_area=area,
        ccw_sign=ccw_sign,
        has_rotation=has_rotation,
        self_intersections=tuple(crossings),
        min_radius_of_curvature=1.0 / kappa_max if kappa_max > 0 else math.inf,
        length=length,
    )


__all__ = [
    "DEFAULT_BOX",
    "ImplicitTrace",
    "ParametricTrace",
    "check_box",
    "check_derivative_size",
    "parametric_derivatives",
    "trace_implicit",
    "trace_parametric",
]

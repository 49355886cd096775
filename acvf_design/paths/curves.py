"""Implicit and parametric curves in the path language: parsing, tracing, direction and closedness.

Two forms join the explicit ``y = f(x)`` of the paper (``shared/GENERAL_CURVES.md``):

- ``implicit: x**2/6400 + y**2/1600 - 1`` -- the zero set of ``phi(x, y)``, flown with direction ``s``;
- ``parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]`` -- the curve ``(X(t), Y(t))`` over a domain,
  flown with direction ``d`` (``+1``: increasing t).

Every expression goes through the same allow-list parser (:func:`~acvf_design.paths.language.parse_expression`)
with variables ``("x", "y")`` or ``("t",)``; the domain bounds are constant expressions through the
same parser. Error columns count from the start of the whole text.

The direction is asked for as ``"ccw"`` or ``"cw"``: the curve is traced (the zero contour of ``phi`` on
a grid over the mission box, or ``(X, Y)`` at 4000 samples) and the sign of the traced contour's
signed area says which ``s`` (or ``d``) goes counter-clockwise. A curve with no rotation sense (open,
or a figure-eight whose lobes cancel) takes ``"ccw"`` as ``s = +1`` (``d = +1``) and says so.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as S
from acvf_design.errors import ParameterError, PathDomainError, PathSyntaxError
from acvf_design.paths.language import PathSpec, parse_expression, real_derivative

IMPLICIT_PREFIX = "implicit:"
PARAMETRIC_PREFIX = "parametric:"
EXPLICIT_PREFIX = "explicit:"

#: Default mission box ``(x_min, x_max, y_min, y_max)`` in metres: where implicit curves are traced and
#: critical points are searched. A closed curve that leaves it is treated as open.
DEFAULT_BOX = (-200.0, 200.0, -200.0, 200.0)
#: Grid points per axis of the implicit-contour trace.
TRACE_GRID = 401
#: Samples of a parametric curve for tracing, orientation and the start-up global projection.
PARAMETRIC_SAMPLES = 4000
#: Default radius (m) of the course-hold guard around each isolated critical point of an implicit phi.
DEFAULT_GUARD_RADIUS = 2.0
#: Relative gap |r(a) - r(b)| / size below which a parametric curve is closed.
CLOSED_TOLERANCE = 1e-7
#: Relative |signed area| / bounding-box area below which a closed curve has no rotation sense.
ROTATION_TOLERANCE = 1e-3

DIRECTIONS = {"ccw": 1, "cw": -1}


# ---------------------------------------------------------------------------------------------------------
# direction


def parse_direction(direction: str | int | None) -> str | int | None:
    """``"ccw"``/``"cw"`` (any case), ``+1``/``-1`` (the sign s or d itself) or ``None`` (the default).

    Raises
    ------
    ParameterError
        For anything else.
    """
    if direction is None:
        return None
    if isinstance(direction, str):
        word = direction.strip().lower()
        if word in DIRECTIONS:
            return word
        if word in ("+1", "1", "-1"):
            return int(word)
        raise ParameterError(f"direction must be 'ccw' or 'cw', got {direction!r}")
    if isinstance(direction, (int, np.integer)) and not isinstance(direction, bool) and int(direction) in (1, -1):
        return int(direction)
    raise ParameterError(f"direction must be 'ccw', 'cw', +1 or -1, got {direction!r}")


def resolve_sign(direction: str | int | None, ccw_sign: int) -> int:
    """The sign (s or d) for ``direction`` on a curve where ``ccw_sign`` flies counter-clockwise."""
    direction = parse_direction(direction)
    if direction is None or direction == "ccw":
        return ccw_sign
    if direction == "cw":
        return -ccw_sign
    return int(direction)


# ---------------------------------------------------------------------------------------------------------
# text


def split_kind(text: str) -> tuple[str, str]:
    """``(kind, body)`` of path text; ``body`` is the text with the ``kind:`` prefix blanked by spaces.

    Blanking (rather than cutting) keeps every column of an error message counted from the start
    of the text the user typed.
    """
    if not isinstance(text, str):
        raise PathSyntaxError(f"path must be text, not {type(text).__name__}")
    stripped = text.lstrip()
    lead = len(text) - len(stripped)
    for kind, prefix in (("implicit", IMPLICIT_PREFIX), ("parametric", PARAMETRIC_PREFIX), ("explicit", EXPLICIT_PREFIX)):
        if stripped[: len(prefix)].lower() == prefix:
            return kind, " " * (lead + len(prefix)) + stripped[len(prefix) :]
    return "explicit", text


def _blank_except(text: str, start: int, stop: int) -> str:
    """``text`` with every character outside ``[start, stop)`` replaced by a space."""
    return " " * start + text[start:stop] + " " * (len(text) - stop)


def _split_top(text: str, sep: str, start: int, stop: int) -> list[tuple[int, int]]:
    """Spans of ``text[start:stop]`` between top-level (bracket depth 0) separators ``sep``."""
    spans: list[tuple[int, int]] = []
    depth = 0
    begin = start
    for i in range(start, stop):
        char = text[i]
        if char in "([":
            depth += 1
        elif char in ")]":
            depth -= 1
        elif char == sep and depth == 0:
            spans.append((begin, i))
            begin = i + 1
    spans.append((begin, stop))
    return spans


_DOMAIN = re.compile(r"^\s*t\s+in\s*\[(?P<inner>.*)\]\s*$", re.DOTALL)

PARAMETRIC_FORM = "parametric: X(t), Y(t); t in [A, B]"


def parse_parametric_text(body: str) -> tuple[sp.Expr, sp.Expr, float, float]:
    """``(X, Y, a, b)`` from the body of ``parametric: X(t), Y(t); t in [a, b]``.

    Raises
    ------
    PathSyntaxError
        If the text does not have that form, an expression is outside the language, or the domain
        is not a finite interval with ``a < b``.
    """
    parts = _split_top(body, ";", 0, len(body))
    if len(parts) != 2:
        raise PathSyntaxError(f"a parametric path is written '{PARAMETRIC_FORM}' (one ';' before the domain)")
    (c0, c1), (d0, d1) = parts
    coords = _split_top(body, ",", c0, c1)
    if len(coords) != 2:
        raise PathSyntaxError(f"a parametric path needs two coordinates X(t), Y(t) separated by ',': '{PARAMETRIC_FORM}'")
    X, Y = (parse_expression(_blank_except(body, a, b), ("t",), what="parametric coordinate") for a, b in coords)
    if not (X.has(S.t) or Y.has(S.t)):
        raise PathSyntaxError("a parametric path must depend on t")
    match = _DOMAIN.match(body[d0:d1])
    if match is None:
        raise PathSyntaxError(f"the domain of a parametric path is written 't in [A, B]', got {body[d0:d1].strip()!r}")
    i0 = d0 + match.start("inner")
    bounds = _split_top(body, ",", i0, d0 + match.end("inner"))
    if len(bounds) != 2:
        raise PathSyntaxError("the domain 't in [A, B]' needs two bounds separated by ','")
    values = []
    for a, b in bounds:
        expr = parse_expression(_blank_except(body, a, b), (), what="domain bound")
        value = float(sp.N(expr))
        if not math.isfinite(value):
            raise PathSyntaxError(f"domain bound {body[a:b].strip()!r} is not finite")
        values.append(value)
    lo, hi = values
    if not hi > lo:
        raise PathSyntaxError(f"the domain [A, B] needs A < B, got [{lo:g}, {hi:g}]")
    return X, Y, lo, hi


# ---------------------------------------------------------------------------------------------------------
# numeric helpers


def _numeric(exprs: dict[str, sp.Expr], inputs: tuple[sp.Symbol, ...]) -> Any:
    from acvf_design.codegen.numpy_backend import load_function

    return load_function(exprs, inputs)


def _evaluate(fn: Any, *args: np.ndarray) -> dict[str, np.ndarray]:
    shape = np.broadcast(*args).shape
    with np.errstate(all="ignore"):
        out = fn(*args)
    return {key: np.broadcast_to(np.asarray(value, dtype=float), shape) for key, value in out.items()}


def signed_area(points: np.ndarray) -> float:
    """Shoelace signed area of the polyline ``points`` (n, 2), closed by its first point (> 0: CCW)."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _check_box(box: tuple[float, float, float, float] | None) -> tuple[float, float, float, float]:
    box = DEFAULT_BOX if box is None else tuple(float(v) for v in box)
    if len(box) != 4 or not all(math.isfinite(v) for v in box) or not (box[1] > box[0] and box[3] > box[2]):
        raise ParameterError(f"box must be finite (x_min, x_max, y_min, y_max) with min < max, got {box!r}")
    return box  # type: ignore[return-value]


# ---------------------------------------------------------------------------------------------------------
# implicit trace


@dataclass(frozen=True, eq=False)
class ImplicitTrace:
    """The zero contour of ``phi`` inside a box, refined onto the curve.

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


def _grad_functions(phi: sp.Expr) -> Any:
    return _numeric({"phi": phi, "phi_x": real_derivative(phi, S.x), "phi_y": real_derivative(phi, S.y)}, (S.x, S.y))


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

    Raises
    ------
    PathDomainError
        If ``phi`` has no zero crossing in the box or in the grown boxes.
    """
    import contourpy

    fn = _grad_functions(phi)
    box = _check_box(box)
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
        if lines:
            return _finish_trace(fn, trial, lines)
    raise PathDomainError(
        f"phi = {phi} has no zero crossing in the mission box {box} (nor in one 125 times larger): there is no curve to fly"
    )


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
    """The parametric curve sampled over its domain, with what the projection needs to know.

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
    """``X, Y, X', Y', X'', Y''`` as expressions in t."""
    dx, dy = real_derivative(X, S.t), real_derivative(Y, S.t)
    return {"X": X, "Y": Y, "dX": dx, "dY": dy, "d2X": real_derivative(dx, S.t), "d2Y": real_derivative(dy, S.t)}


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

    Raises
    ------
    PathDomainError
        If the curve is undefined somewhere on its domain, or stops (``|r'| = 0``: a cusp or a
        stationary point, where the tangent and the projection are undefined).
    """
    fn = _numeric(parametric_derivatives(X, Y), (S.t,))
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


# ---------------------------------------------------------------------------------------------------------
# specs


@dataclass(frozen=True)
class CurveOptions:
    """Options of an implicit or parametric path beyond its text.

    Attributes
    ----------
    box
        Mission box ``(x_min, x_max, y_min, y_max)`` (m) for tracing and the critical-point search.
    guard_radius
        Radius (m) of the course-hold guard around each isolated critical point of an implicit phi
        (capped at half the point's distance to the curve).
    v_g_max, omega_max
        Largest ground speed (m/s) and turn-rate limit (rad/s) for the radius around each critical
        point inside which the demanded turn rate exceeds the limit.
    """

    box: tuple[float, float, float, float] = DEFAULT_BOX
    guard_radius: float = DEFAULT_GUARD_RADIUS
    v_g_max: float = 15.0
    omega_max: float = 1.0
    extra: dict[str, Any] = field(default_factory=dict)


def implicit_path(
    phi: sp.Expr,
    direction: str | int | None = "ccw",
    *,
    text: str | None = None,
    error_mode: str = "normalised",
    box: tuple[float, float, float, float] | None = None,
    guard_radius: float = DEFAULT_GUARD_RADIUS,
    v_g_max: float = 15.0,
    omega_max: float = 1.0,
) -> PathSpec:
    """The implicit curve ``phi(x, y) = 0`` as a :class:`PathSpec`, traced and checked.

    Parameters
    ----------
    phi
        The level-set function, an expression in ``x`` and ``y``.
    direction
        ``"ccw"``/``"cw"`` (decided on the traced contour's signed area) or the sign ``s`` itself.
    error_mode
        ``"normalised"`` (``e = s phi/|grad phi|``, metres, the default) or ``"raw"`` (``e = s phi``).
    box
        Mission box (default :data:`DEFAULT_BOX`).
    guard_radius
        Course-hold radius (m) around each isolated critical point.

    Raises
    ------
    PathDomainError
        If ``phi`` has no zero in the box, or a singular point (``phi = 0`` and ``grad phi = 0``)
        lies on the curve -- a self-intersection or a cusp, which the parametric form can fly.
    """
    from acvf_design.paths.critical_points import analyse_critical_points

    if error_mode not in ("normalised", "raw"):
        raise ParameterError(f"error_mode must be 'normalised' or 'raw', got {error_mode!r}")
    extra = phi.free_symbols - {S.x, S.y}
    if extra:
        raise PathSyntaxError(f"phi may use only x and y, not {', '.join(sorted(s.name for s in extra))}")
    if not phi.free_symbols:
        raise PathSyntaxError("phi must depend on x or y")
    if not (math.isfinite(guard_radius) and guard_radius >= 0):
        raise ParameterError(f"guard_radius must be non-negative, got {guard_radius:g} m")
    box = _check_box(box)
    trace = trace_implicit(phi, box)
    text = text if text is not None else f"{IMPLICIT_PREFIX} {phi}"
    critical = analyse_critical_points(phi, box, trace=trace, v_g_max=v_g_max, omega_max=omega_max, guard_radius=guard_radius, text=text)
    s = resolve_sign(direction, trace.ccw_sign)
    meta = {
        "trace": trace,
        "critical": critical,
        "options": CurveOptions(box=box, guard_radius=float(guard_radius), v_g_max=v_g_max, omega_max=omega_max),
    }
    return PathSpec(text=text, kind="implicit", expr=phi, phi=phi, direction=s, error_mode=error_mode, meta=meta)


def parametric_path(
    X: sp.Expr,
    Y: sp.Expr,
    domain: tuple[float, float],
    direction: str | int | None = "ccw",
    *,
    text: str | None = None,
) -> PathSpec:
    """The parametric curve ``(X(t), Y(t))``, ``t`` in ``domain``, as a :class:`PathSpec` (closest-point error).

    Raises
    ------
    PathDomainError
        If the curve is undefined on its domain or stops (``|r'| = 0``).
    """
    lo, hi = (float(v) for v in domain)
    for expr in (X, Y):
        extra = expr.free_symbols - {S.t}
        if extra:
            raise PathSyntaxError(f"a parametric coordinate may use only t, not {', '.join(sorted(s.name for s in extra))}")
    trace = trace_parametric(X, Y, lo, hi)
    d = resolve_sign(direction, trace.ccw_sign)
    text = text if text is not None else f"{PARAMETRIC_PREFIX} {X}, {Y}; t in [{lo!r}, {hi!r}]"
    return PathSpec(
        text=text,
        kind="parametric",
        expr=sp.Tuple(X, Y),
        phi=None,  # type: ignore[arg-type]
        direction=d,
        error_mode="distance",
        meta={"trace": trace},
        curve=(X, Y),
        domain=(lo, hi),
        closed=trace.closed,
    )


def parse_curve(text: str, direction: str | int | None = None, **options: Any) -> PathSpec:
    """Parse ``implicit: ...`` or ``parametric: ...`` text (see the module docstring).

    ``options`` go to :func:`implicit_path` (``error_mode``, ``box``, ``guard_radius``, ...).
    """
    kind, body = split_kind(text)
    if kind == "implicit":
        phi = parse_expression(body, ("x", "y"), what="phi")
        return implicit_path(phi, direction if direction is not None else "ccw", text=text.strip(), **options)
    if kind == "parametric":
        if options:
            raise ParameterError(f"a parametric path takes no option(s) {', '.join(sorted(options))}")
        X, Y, lo, hi = parse_parametric_text(body)
        return parametric_path(X, Y, (lo, hi), direction if direction is not None else "ccw", text=text.strip())
    raise PathSyntaxError("not an implicit or parametric path")


# ---------------------------------------------------------------------------------------------------------
# description


def curve_polylines(spec: PathSpec) -> list[np.ndarray]:
    """The traced curve as closed or open polylines of (x, y) points, for drawing."""
    trace = spec.meta.get("trace")
    if spec.kind == "implicit":
        return [np.vstack([c, c[:1]]) if closed else c for c, closed in zip(trace.components, trace.closed, strict=True)]
    pts = trace.points
    return [np.vstack([pts, pts[:1]]) if trace.closed else pts]


def rotation_word(sign: int, ccw_sign: int, has_rotation: bool) -> str:
    """``counter-clockwise``/``clockwise`` for a sign on a curve, or a phrase for curves without rotation."""
    if not has_rotation:
        return ""
    return "counter-clockwise" if sign == ccw_sign else "clockwise"


def describe_curve(spec: PathSpec) -> str:
    """One line: the curve, how it is flown (rotation sense, sides) and what e means."""
    if spec.kind == "implicit":
        trace: ImplicitTrace = spec.meta.get("trace") or trace_implicit(spec.phi, DEFAULT_BOX)
        s = spec.direction
        left, right = ("phi<0", "phi>0") if s > 0 else ("phi>0", "phi<0")
        word = rotation_word(s, trace.ccw_sign, trace.has_rotation)
        sense = word if word else "open curve (no rotation sense), along " + ("(-phi_y, phi_x)" if s > 0 else "(phi_y, -phi_x)")
        shape = "closed" if trace.is_closed else ("partly closed" if trace.has_rotation else "open within the mission box")
        error = "e = s*phi/|grad phi| (normalised: the first-order distance, m)" if spec.error_mode == "normalised" else "e = s*phi (raw)"
        return f"implicit curve phi = {spec.phi} = 0 ({shape}); s={s:+d}: {sense}, {left} on the left, e>0 on the right ({right}); {error}"
    if spec.kind == "parametric":
        ptrace: ParametricTrace = spec.meta.get("trace") or trace_parametric(*spec.curve, *spec.domain)  # type: ignore[misc]
        d = spec.direction
        word = rotation_word(d, ptrace.ccw_sign, ptrace.has_rotation)
        t_sense = "increasing t" if d > 0 else "decreasing t"
        if word:
            sense = f"{word} ({t_sense})"
        elif ptrace.closed:
            sense = f"{t_sense} (closed with no net rotation: the lobes turn opposite ways)"
        else:
            sense = f"{t_sense} (open curve)"
        lo, hi = spec.domain  # type: ignore[misc]
        shape = "closed" if ptrace.closed else "open"
        return (
            f"parametric curve (X, Y) = ({spec.curve[0]}, {spec.curve[1]}), t in [{lo:g}, {hi:g}] ({shape}); "  # type: ignore[index]
            f"d={d:+d}: {sense}, e>0 on the right; e = signed distance to the closest point (m); "
            "caller-owned state w: pass w_prev = the last w_star"
        )
    raise ValueError(f"not a curve: {spec.kind}")


# ---------------------------------------------------------------------------------------------------------
# reports


def curve_report(spec: PathSpec, k: float = 0.12) -> dict[str, Any] | None:
    """JSON-ready facts about a curve (traced shape, critical points, projection state); ``None`` for explicit paths."""
    if spec.kind == "implicit":
        trace = spec.meta.get("trace")
        critical = spec.meta.get("critical")
        options = spec.meta.get("options")
        return {
            "kind": "implicit",
            "s": spec.direction,
            "error_mode": spec.error_mode,
            "trace": trace.to_dict() if trace is not None else None,
            "critical_points": critical.to_dict(k) if critical is not None else None,
            "guard": {
                "radius_m": options.guard_radius if options is not None else DEFAULT_GUARD_RADIUS,
                "rule": "course held (omega = 0, chi_c = chi) within guard radius of each isolated critical point, "
                "and wherever |grad phi| < 1e-3 of its minimum on the curve; output 'guard' = 1 there",
            },
        }
    if spec.kind == "parametric":
        trace = spec.meta.get("trace") or trace_parametric(*spec.curve, *spec.domain)  # type: ignore[misc]
        return {
            "kind": "parametric",
            "d": spec.direction,
            "domain": list(spec.domain),  # type: ignore[arg-type]
            "trace": trace.to_dict(),
            "state": "caller-owned: input w_prev (the last w_star), output w_star",
            "flags": ["guard", "evolute", "reseeded", "jump"],
        }
    return None


def curve_report_lines(spec: PathSpec) -> list[str]:
    """A few lines for people about a curve (empty for explicit paths)."""
    if spec.kind == "implicit" and spec.meta.get("critical") is not None:
        return spec.meta["critical"].summary().splitlines()
    if spec.kind == "parametric":
        t = spec.meta.get("trace") or trace_parametric(*spec.curve, *spec.domain)  # type: ignore[misc]
        crossings = f"{len(t.self_intersections)} self-intersection(s)" if t.self_intersections else "no self-intersection"
        rho = f"{t.min_radius_of_curvature:.4g} m" if math.isfinite(t.min_radius_of_curvature) else "inf"
        return [
            f"parametric curve: {'closed' if t.closed else 'open'}, length {t.length:.4g} m, {crossings}, min radius of curvature 1/kappa_max = {rho}",
            "  generated code keeps caller-owned state: pass w_prev = the last w_star (any value on the first call)",
        ]
    return []


def flag_summary(history: dict[str, np.ndarray]) -> dict[str, Any] | None:
    """What a run's curve flags say (``None`` when the law returned none): guard time, reseeds, jumps, evolute.

    ``history`` is a :class:`~acvf_design.sim.simulate.SimResult` history (one sample per accepted step).
    """
    if "guard" not in history:
        return None
    t = np.asarray(history["t"], dtype=float)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    guard = np.asarray(history["guard"]) > 0.5
    out: dict[str, Any] = {
        "guard_at_start": bool(guard[0]),
        "guard_samples": int(np.sum(guard)),
        "time_in_guard_s": float(np.sum(guard) * dt),
        "last_guard_time_s": float(t[np.flatnonzero(guard)[-1]]) if np.any(guard) else None,
    }
    for key in ("evolute", "reseeded", "jump"):
        if key in history:
            flags = np.asarray(history[key]) > 0.5
            out[f"{key}_samples"] = int(np.sum(flags[1:]))  # the first sample warm-starts from the seed
    return out

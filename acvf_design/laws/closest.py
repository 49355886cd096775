"""Reference points on an explicit path as fixed symbolic steps: the closest point, a point at distance L, a point
at arc length δ ahead.

The look-ahead baselines (L1/NLGL, NPFG, carrot chasing) need points on the path that have no closed form.
They are found here by a FIXED number of Newton or bisection steps, each one a program step, so the
generated NumPy, scalar, C and CasADi code is straight-line (no loops, no allocation, no state) and the
law is the same function of the state in every backend.

For explicit paths ``y = f(x)`` (flown toward +x) the unknown is the abscissa ``X`` of the point
``(X, f(X))``. For a parametric curve the closest point is the curve's own projection (the caller-owned
``w_prev -> w_star`` program of :mod:`acvf_design.geometry.parametric`, which every law on it already runs):
:func:`path_projection` reads it off, and :func:`path_point_at_distance` finds the point at distance L
ahead along the curve by a fixed scan, bisection and Newton steps in the parameter. An implicit curve has
no closest point in closed form: laws that need one refuse it and name the parametric form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError
from acvf_design.geometry.level_set import PATH_ERROR, Geometry

#: Newton steps of the closest-point projection (fixed; enough for < 1e-9 m residual on the paper's paths
#: once within a few metres, and a monotone decrease of the distance far away).
CLOSEST_NEWTON_STEPS = 5
#: Samples of the global scan that seeds the Newton steps (odd, so that X = x is one of them): the same
#: design as the parametric curve's global reseed (a running minimum of the distance over samples, then
#: Newton from the best), over the window [x − |e|, x + |e|] where the closest point must lie.
CLOSEST_SCAN = 25


def require_explicit(geometry: Geometry, law_name: str) -> None:
    """Raise a :class:`ParameterError` unless the path is explicit ``y = f(x)``.

    Parameters
    ----------
    geometry
        The path's error map.
    law_name
        The law asking, for the message.

    Raises
    ------
    ParameterError
        On an implicit or parametric curve.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> require_explicit(parabola, "carrot")
    """
    if geometry.spec.is_curve:
        raise ParameterError(f"law {law_name!r} needs an explicit path y = f(x) (it projects onto the path by its abscissa)")


def require_closest_point(geometry: Geometry, law_name: str) -> None:
    """Raise a :class:`ParameterError` unless the path has a closest-point map (explicit, or a parametric curve).

    Parameters
    ----------
    geometry
        The path's error map.
    law_name
        The law asking, for the message.

    Raises
    ------
    ParameterError
        On an implicit curve, naming the parametric form.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = geometry(parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"))
    >>> require_closest_point(circle, "l1")
    """
    if not geometry.spec.has_closest_point:
        raise ParameterError(
            f"law {law_name!r} needs the closest point of the path, which an implicit curve does not give: write the curve in "
            "parametric form 'parametric: X(t), Y(t); t in [A, B]' (or use an explicit path y = f(x))"
        )


def f_at(geometry: Geometry, at: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """``f``, ``f'`` and ``f''`` of the explicit path evaluated at ``at``.

    Parameters
    ----------
    geometry
        The path's error map.
    at
        The abscissa (an expression or a number).

    Returns
    -------
    tuple
        ``(f, f', f'')`` there.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> [float(v) for v in f_at(parabola, 10)]
    [0.8, 0.16, 0.016]
    """
    spec = geometry.spec
    sub = {sym.x: at}
    return spec.expr.xreplace(sub), spec.df.xreplace(sub), spec.d2f.xreplace(sub)


def lazy_min(*args: sp.Expr) -> sp.Expr:
    """``Min(*args)`` as written, without SymPy's pairwise comparison of the arguments.

    Evaluating ``Min`` compares every pair of arguments symbolically (``a >= b`` through the assumptions
    system): seconds for the large iterates of a fixed-step solver, where it decides nothing (every law's
    program on the paper's paths and curves is the same, node for node, built either way). The value is
    the same; only the attempt to simplify is skipped.

    Parameters
    ----------
    *args
        The arguments.

    Returns
    -------
    sympy.Expr
        ``Min(*args)``, unevaluated.

    Examples
    --------
    >>> import sympy as sp
    >>> lazy_min(sp.Integer(1), sp.Symbol("a"))
    Min(1, a)
    """
    return sp.Min(*args, evaluate=False)


def lazy_max(*args: sp.Expr) -> sp.Expr:
    """``Max(*args)`` as written (see :func:`lazy_min`).

    Parameters
    ----------
    *args
        The arguments.

    Returns
    -------
    sympy.Expr
        ``Max(*args)``, unevaluated.

    Examples
    --------
    >>> import sympy as sp
    >>> lazy_max(sp.Integer(1), sp.Symbol("a"))
    Max(1, a)
    """
    return sp.Max(*args, evaluate=False)


def clip(value: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """``value`` clipped to ``[lo, hi]``: ``Min(Max(value, lo), hi)``, built without SymPy's pairwise simplification.

    Parameters
    ----------
    value
        The expression.
    lo, hi
        The bounds.

    Returns
    -------
    sympy.Expr
        The clipped expression.

    Examples
    --------
    >>> import sympy as sp
    >>> clip(sp.Symbol("v"), -1, 1)
    Min(1, Max(-1, v))
    """
    return lazy_min(lazy_max(value, lo), hi)


@dataclass(frozen=True)
class Projection:
    """Symbols assigned by :func:`closest_point` (all real, in program order).

    Attributes
    ----------
    steps
        The program steps.
    xc, yc
        The closest point ``(X_c, f(X_c))``.
    slope
        ``f'(X_c)`` (``None`` on a parametric curve).
    tx, ty
        Unit tangent at the closest point, in the direction of travel (+x).
    curvature
        Signed curvature ``f''/(1 + f'^2)^{3/2}`` at the closest point (> 0 turning counter-clockwise).
    distance
        Signed distance to the closest point, ``t × (p_c − p)``: > 0 when the path is to the left of the
        direction of travel, i.e. with the sign of the paper's ``e``.
    chi_tc
        Course of the tangent at the closest point, ``atan f'(X_c)``.
    residual
        The stationarity residual ``(X_c − x) + (f(X_c) − y) f'(X_c)`` (zero at an exact projection).

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> projection = closest_point(parabola)
    >>> projection.xc, projection.distance
    (cp_xc, cp_distance)
    """

    steps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    xc: sp.Symbol
    yc: sp.Symbol
    slope: sp.Symbol
    tx: sp.Symbol
    ty: sp.Symbol
    curvature: sp.Symbol
    distance: sp.Symbol
    chi_tc: sp.Symbol
    residual: sp.Symbol


def closest_point(geometry: Geometry, n_steps: int = CLOSEST_NEWTON_STEPS, prefix: str = "cp", scan: int = CLOSEST_SCAN) -> Projection:
    """The closest point of the explicit path to ``(x, y)``: a global scan, then ``n_steps`` safeguarded Newton steps.

    The scan evaluates the squared distance at ``scan`` abscissae spread evenly over ``[x − |e|, x + |e|]``
    (``X = x`` among them) and keeps the nearest as a running minimum, as the parametric curve's global
    reseed does (:mod:`acvf_design.geometry.parametric`); ``scan = 1`` starts from ``X = x`` (Newton alone
    misses the global closest point for some states tens of metres off a sinusoid).

    The squared distance ``D(X) = (X − x)² + (f(X) − y)²`` is stationary where
    ``F(X) = (X − x) + (f(X) − y) f'(X) = 0``; Newton uses ``F' = 1 + f'² + (f − y) f''`` but never less than
    ``(1 + f'²)/2`` (beyond the local centre of curvature ``F'`` may vanish: the step then becomes a damped
    Gauss-Newton step). Every iterate is clipped to ``[x − |e|, x + |e|]``, where the closest point must lie
    because the vertical foot ``(x, f(x))`` is at distance ``|e|``.

    Parameters
    ----------
    geometry
        The path's error map.
    n_steps
        Newton steps after the scan.
    prefix
        Prefix of the names of the steps (several solves in one program need different ones).
    scan
        Abscissae of the global scan (1: start from ``X = x``).

    Returns
    -------
    Projection
        The steps and the symbols of the closest point.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> closest_point(parabola).chi_tc
    cp_chi_t
    """
    x, y = sym.x, sym.y
    bound = sp.Abs(PATH_ERROR)
    current: sp.Expr = x
    steps: list[tuple[sp.Symbol, sp.Expr]] = []
    if scan > 1:
        half = (scan - 1) // 2
        best_x, best_d = sym.real(f"{prefix}_sx_{half}"), sym.real(f"{prefix}_sd_{half}")
        steps += [(best_x, x), (best_d, PATH_ERROR**2)]
        for j in range(scan):
            if j == half:
                continue
            at = x + bound * sp.Rational(j - half, half)
            f_j = f_at(geometry, at)[0]
            d_j, new_x, new_d = sym.real(f"{prefix}_sq_{j}"), sym.real(f"{prefix}_sx_{j}"), sym.real(f"{prefix}_sd_{j}")
            steps += [
                (d_j, (at - x) ** 2 + (f_j - y) ** 2),
                (new_x, sp.Piecewise((at, d_j < best_d), (best_x, True))),
                (new_d, lazy_min(d_j, best_d)),
            ]
            best_x, best_d = new_x, new_d
        current = best_x
    for i in range(n_steps):
        f, f1, f2 = f_at(geometry, current)
        r = f - y
        big_f = (current - x) + r * f1
        slope_sq = 1 + f1**2
        denom = lazy_max(slope_sq + r * f2, slope_sq / 2)
        new = sym.real(f"{prefix}_x{i + 1}")
        steps.append((new, clip(current - big_f / denom, x - bound, x + bound)))
        current = new
    xc, yc, slope, norm = sym.real(f"{prefix}_xc"), sym.real(f"{prefix}_yc"), sym.real(f"{prefix}_slope"), sym.real(f"{prefix}_norm")
    tx, ty, curv = sym.real(f"{prefix}_tx"), sym.real(f"{prefix}_ty"), sym.real(f"{prefix}_curvature")
    dist, chi_tc, residual = sym.real(f"{prefix}_distance"), sym.real(f"{prefix}_chi_t"), sym.real(f"{prefix}_residual")
    f, f1, f2 = f_at(geometry, current)
    steps += [
        (xc, current),
        (yc, f),
        (slope, f1),
        (norm, sp.sqrt(1 + slope**2)),
        (tx, 1 / norm),
        (ty, slope / norm),
        (curv, f2 / norm**3),
        (dist, tx * (yc - y) - ty * (xc - x)),
        (chi_tc, sp.atan(slope)),
        (residual, (xc - x) + (yc - y) * slope),
    ]
    return Projection(tuple(steps), xc, yc, slope, tx, ty, curv, dist, chi_tc, residual)


def curve_closest_point(geometry: Geometry, prefix: str = "cp") -> Projection:
    """The :class:`Projection` of a parametric curve, read off its closest-point program (no further steps to solve).

    The tangent is taken in the direction of travel ``d r'/|r'|``; the signed curvature
    ``d (X'Y'' - Y'X'')/|r'|³`` (> 0 turning counter-clockwise along the travel); the distance has the
    sign of the curve's ``e``; the residual is the orthogonality condition ``F/|r'|`` in metres.

    Parameters
    ----------
    geometry
        The path's error map.
    prefix
        Prefix of the names of the steps (several solves in one program need different ones).

    Returns
    -------
    Projection
        The steps and symbols; ``slope`` is ``None``.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = geometry(parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"))
    >>> curve_closest_point(circle).slope is None
    True
    """
    from acvf_design.geometry.parametric import ParametricGeometry

    assert isinstance(geometry, ParametricGeometry)
    c = geometry.closest_symbols()
    d = geometry.s
    xc, yc, norm = sym.real(f"{prefix}_xc"), sym.real(f"{prefix}_yc"), sym.real(f"{prefix}_norm")
    tx, ty, curv = sym.real(f"{prefix}_tx"), sym.real(f"{prefix}_ty"), sym.real(f"{prefix}_curvature")
    dist, chi_tc, residual = sym.real(f"{prefix}_distance"), sym.real(f"{prefix}_chi_t"), sym.real(f"{prefix}_residual")
    steps = (
        (xc, c["X"]),
        (yc, c["Y"]),
        (norm, sp.sqrt(lazy_max(c["speed2"], sp.Float(geometry.speed_floor)))),
        (tx, d * c["dX"] / norm),
        (ty, d * c["dY"] / norm),
        (curv, d * (c["dX"] * c["d2Y"] - c["dY"] * c["d2X"]) / norm**3),
        (dist, tx * (yc - sym.y) - ty * (xc - sym.x)),
        (chi_tc, sp.atan2(ty, tx)),
        (residual, c["F"] / norm),
    )
    return Projection(steps, xc, yc, None, tx, ty, curv, dist, chi_tc, residual)  # type: ignore[arg-type]


def path_projection(geometry: Geometry, law_name: str) -> Projection:
    """The closest point: :func:`closest_point` on an explicit path, :func:`curve_closest_point` on a parametric curve.

    Raises
    ------
    ParameterError
        On an implicit curve (see :func:`require_closest_point`).

    Parameters
    ----------
    geometry
        The path's error map.
    law_name
        The law asking, for the message.

    Returns
    -------
    Projection
        The closest point's steps and symbols.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = geometry(parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"))
    >>> path_projection(circle, "npfg").xc
    cp_xc
    """
    require_closest_point(geometry, law_name)
    if geometry.spec.has_projection_state:
        return curve_closest_point(geometry)
    return closest_point(geometry)


#: Scan points of :func:`curve_point_at_distance` before its bisection.
CURVE_SCAN = 16


def curve_point_at_distance(
    geometry: Geometry, projection: Projection, radius: sp.Expr, n_bisect: int = 6, n_newton: int = 3, prefix: str = "ref"
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.Symbol, sp.Symbol]:
    """The first point of a parametric curve ahead of the closest point at distance ``radius`` from ``(x, y)``.

    ``g(w) = |r(w) - p|² - radius²`` is negative at ``w*`` when the curve is closer than ``radius``. It is
    scanned at :data:`CURVE_SCAN` parameters ``w* + d j Δ/M`` ahead (``Δ = 2 (radius + |e|)/min|r'|``,
    at most half the period of a closed curve; an open curve is clamped to its domain); the first sign
    change brackets the point, refined by ``n_bisect`` bisection and ``n_newton`` Newton steps kept
    inside the bracket. Where no sign change is found (the curve never gets that far from the vehicle
    within the scan) the result is the last scanned point; callers use it only where ``|e| < radius``.

    Parameters
    ----------
    geometry
        The path's error map.
    projection
        The closest point (:func:`curve_closest_point`).
    radius
        The distance (m; an expression).
    n_bisect, n_newton
        Bisection and Newton steps after the scan.
    prefix
        Prefix of the names of the steps (several solves in one program need different ones).

    Returns
    -------
    tuple
        ``(steps, x_ref, y_ref)``: the program steps and the symbols of the point's coordinates.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> circle = geometry(parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"))
    >>> curve_point_at_distance(circle, curve_closest_point(circle), 20.0)[1:]
    (ref_xr, ref_yr)
    """
    from acvf_design.geometry.parametric import W_STAR, ParametricGeometry

    assert isinstance(geometry, ParametricGeometry)
    d = geometry.s
    x, y = sym.x, sym.y

    def at(w: sp.Expr) -> dict[str, sp.Expr]:
        return geometry.at(geometry.wrap(w))

    def g(w: sp.Expr) -> sp.Expr:
        r = at(w)
        return (r["X"] - x) ** 2 + (r["Y"] - y) ** 2 - radius**2

    reach = sym.real(f"{prefix}_reach")
    limit = geometry.span / 2 if geometry.spec.closed else geometry.span
    steps: list[tuple[sp.Symbol, sp.Expr]] = [
        (reach, lazy_min(sp.Float(limit), 2 * (radius + sp.Abs(projection.distance)) / sp.Float(geometry.speed_range[0])))
    ]
    ws, gs = [W_STAR], [sym.real(f"{prefix}_g0")]
    steps.append((gs[0], g(W_STAR)))
    for j in range(1, CURVE_SCAN + 1):
        w_j, g_j = sym.real(f"{prefix}_w{j}"), sym.real(f"{prefix}_gs{j}")
        steps += [(w_j, W_STAR + d * reach * sp.Rational(j, CURVE_SCAN)), (g_j, g(w_j))]
        ws.append(w_j)
        gs.append(g_j)
    lo: sp.Expr = ws[-2]
    hi: sp.Expr = ws[-1]
    for j in range(CURVE_SCAN, 0, -1):  # descending: the last assignment is the first crossing
        crossed = sp.And(gs[j] >= 0, gs[j - 1] < 0)
        new_lo, new_hi = sym.real(f"{prefix}_blo{j}"), sym.real(f"{prefix}_bhi{j}")
        steps += [(new_lo, sp.Piecewise((ws[j - 1], crossed), (lo, True))), (new_hi, sp.Piecewise((ws[j], crossed), (hi, True)))]
        lo, hi = new_lo, new_hi
    for i in range(n_bisect):
        mid, g_mid = sym.real(f"{prefix}_m{i}"), sym.real(f"{prefix}_g{i + 1}")
        new_lo, new_hi = sym.real(f"{prefix}_lo{i + 1}"), sym.real(f"{prefix}_hi{i + 1}")
        steps += [
            (mid, (lo + hi) / 2),
            (g_mid, g(mid)),
            (new_lo, sp.Piecewise((mid, g_mid < 0), (lo, True))),
            (new_hi, sp.Piecewise((hi, g_mid < 0), (mid, True))),
        ]
        lo, hi = new_lo, new_hi
    current: sp.Expr = (lo + hi) / 2
    first, last = (lo, hi) if d > 0 else (hi, lo)
    for i in range(n_newton):
        r = at(current)
        value = (r["X"] - x) ** 2 + (r["Y"] - y) ** 2 - radius**2
        slope = 2 * ((r["X"] - x) * r["dX"] + (r["Y"] - y) * r["dY"])
        new = sym.real(f"{prefix}_x{i + 1}")
        step = sp.Piecewise((current - value / slope, sp.Abs(slope) > 0), (current, True))
        steps.append((new, clip(step, first, last)))
        current = new
    x_ref, y_ref = sym.real(f"{prefix}_xr"), sym.real(f"{prefix}_yr")
    r = at(current)
    steps += [(x_ref, r["X"]), (y_ref, r["Y"])]
    return steps, x_ref, y_ref


def path_point_at_distance(
    geometry: Geometry, projection: Projection, radius: sp.Expr, prefix: str = "ref"
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.Symbol, sp.Symbol]:
    """:func:`point_at_distance` on an explicit path, :func:`curve_point_at_distance` on a parametric curve.

    Parameters
    ----------
    geometry
        The path's error map.
    projection
        The closest point (:func:`path_projection`).
    radius
        The distance (m; an expression).
    prefix
        Prefix of the names of the steps (several solves in one program need different ones).

    Returns
    -------
    tuple
        ``(steps, x_ref, y_ref)``: the program steps and the symbols of the point's coordinates.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> path_point_at_distance(parabola, closest_point(parabola), 20.0)[1:]
    (ref_xr, ref_yr)
    """
    if geometry.spec.has_projection_state:
        return curve_point_at_distance(geometry, projection, radius, prefix=prefix)
    return point_at_distance(geometry, projection, radius, prefix=prefix)


def point_at_distance(
    geometry: Geometry, projection: Projection, radius: sp.Expr, n_bisect: int = 6, n_newton: int = 3, prefix: str = "ref"
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.Symbol, sp.Symbol]:
    """The point of the path ahead of the closest point at Euclidean distance ``radius`` from ``(x, y)``.

    Solves ``g(X) = (X − x)² + (f(X) − y)² − radius² = 0`` on ``[X_c, x + radius]`` (``g(X_c) < 0`` whenever
    the path is closer than ``radius``; ``g(x + radius) ≥ 0`` always) by ``n_bisect`` bisection steps and
    ``n_newton`` Newton steps kept inside the bracket. Where the path is farther than ``radius`` the bracket
    is invalid and the caller must not use the result (see :class:`~acvf_design.laws.l1.L1Law`).

    Parameters
    ----------
    geometry
        The path's error map.
    projection
        The closest point (:func:`closest_point`).
    radius
        The distance (m; an expression).
    n_bisect, n_newton
        Bisection and Newton steps.
    prefix
        Prefix of the names of the steps (several solves in one program need different ones).

    Returns
    -------
    tuple
        ``(steps, x_ref, y_ref)``: the program steps and the symbols of the point's coordinates.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> point_at_distance(parabola, closest_point(parabola), 20.0)[1:]
    (ref_xr, ref_yr)
    """
    x, y = sym.x, sym.y

    def g(at: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        f, f1, _ = f_at(geometry, at)
        return (at - x) ** 2 + (f - y) ** 2 - radius**2, 2 * (at - x) + 2 * (f - y) * f1

    lo: sp.Expr = projection.xc
    hi: sp.Expr = x + radius
    steps: list[tuple[sp.Symbol, sp.Expr]] = []
    for i in range(n_bisect):
        mid, g_mid = sym.real(f"{prefix}_m{i}"), sym.real(f"{prefix}_g{i}")
        new_lo, new_hi = sym.real(f"{prefix}_lo{i + 1}"), sym.real(f"{prefix}_hi{i + 1}")
        steps += [
            (mid, (lo + hi) / 2),
            (g_mid, g(mid)[0]),
            (new_lo, sp.Piecewise((mid, g_mid < 0), (lo, True))),
            (new_hi, sp.Piecewise((hi, g_mid < 0), (mid, True))),
        ]
        lo, hi = new_lo, new_hi
    current: sp.Expr = (lo + hi) / 2
    for i in range(n_newton):
        value, slope = g(current)
        new = sym.real(f"{prefix}_x{i + 1}")
        step = sp.Piecewise((current - value / slope, slope > 0), (current, True))
        steps.append((new, clip(step, lo, hi)))
        current = new
    x_ref, y_ref = sym.real(f"{prefix}_xr"), sym.real(f"{prefix}_yr")
    steps += [(x_ref, current), (y_ref, f_at(geometry, current)[0])]
    return steps, x_ref, y_ref


#: Gauss-Legendre nodes and weights on [-1, 1] (5 points: exact for polynomials of degree 9).
_GL5 = tuple((sp.Float(float(node)), sp.Float(float(weight))) for node, weight in zip(*np.polynomial.legendre.leggauss(5), strict=True))


def arc_length(geometry: Geometry, a: sp.Expr, b: sp.Expr) -> sp.Expr:
    """Arc length of the explicit path from abscissa ``a`` to ``b`` by 5-point Gauss-Legendre quadrature.

    Parameters
    ----------
    geometry
        The path's error map.
    a, b
        The abscissae (expressions or numbers).

    Returns
    -------
    sympy.Expr
        The quadrature.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> round(float(arc_length(parabola, 0, 10)), 9)
    10.042504306
    """
    half, mid = (b - a) / 2, (a + b) / 2
    total = sp.Integer(0)
    for node, weight in _GL5:
        _, f1, _ = f_at(geometry, mid + half * node)
        total += weight * sp.sqrt(1 + f1**2)
    return half * total


def point_ahead_along(
    geometry: Geometry, projection: Projection, length: sp.Expr, n_newton: int = 3, prefix: str = "carrot"
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.Symbol, sp.Symbol]:
    """The point at arc length ``length`` ahead of the closest point, by Newton on the quadrature arc length.

    Starts from the first-order guess ``X_c + length/sqrt(1 + f'(X_c)²)``; each step solves
    ``s(X) = length`` with ``s'(X) = sqrt(1 + f'(X)²)``.

    Parameters
    ----------
    geometry
        The path's error map.
    projection
        The closest point (:func:`closest_point`).
    length
        The arc length ahead (m; an expression).
    n_newton
        Newton steps.
    prefix
        Prefix of the names of the steps (several solves in one program need different ones).

    Returns
    -------
    tuple
        ``(steps, x_ref, y_ref)``: the program steps and the symbols of the point's coordinates.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> parabola = geometry(parse_path("0.008*x**2"))
    >>> point_ahead_along(parabola, closest_point(parabola), 25.0)[1:]
    (carrot_xt, carrot_yt)
    """
    current: sp.Expr = projection.xc + length / sp.sqrt(1 + projection.slope**2)
    steps: list[tuple[sp.Symbol, sp.Expr]] = []
    first = sym.real(f"{prefix}_x0")
    steps.append((first, current))
    current = first
    for i in range(n_newton):
        _, f1, _ = f_at(geometry, current)
        new = sym.real(f"{prefix}_x{i + 1}")
        steps.append((new, current - (arc_length(geometry, projection.xc, current) - length) / sp.sqrt(1 + f1**2)))
        current = new
    x_t, y_t = sym.real(f"{prefix}_xt"), sym.real(f"{prefix}_yt")
    steps += [(x_t, current), (y_t, f_at(geometry, current)[0])]
    return steps, x_t, y_t


__all__ = [
    "CLOSEST_NEWTON_STEPS",
    "CLOSEST_SCAN",
    "CURVE_SCAN",
    "Projection",
    "arc_length",
    "clip",
    "closest_point",
    "curve_closest_point",
    "curve_point_at_distance",
    "f_at",
    "lazy_max",
    "lazy_min",
    "path_point_at_distance",
    "path_projection",
    "point_ahead_along",
    "point_at_distance",
    "require_closest_point",
    "require_explicit",
]

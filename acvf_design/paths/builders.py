"""Specs built from expressions: ``y = f(x)``, an implicit curve traced and checked for critical points, a parametric curve traced.

``implicit: x**2/6400 + y**2/1600 - 1`` is the zero set of ``phi(x, y)``, flown with direction ``s``;
``parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]`` is ``(X(t), Y(t))`` over a domain, flown with
direction ``d`` (``+1``: increasing t). The direction is asked for as ``"ccw"`` or ``"cw"``: the
traced contour's signed area says which sign goes counter-clockwise. A curve with no rotation sense
(open, or a figure-eight whose lobes cancel) takes ``"ccw"`` as ``+1`` and says so.
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError, PathSyntaxError
from acvf_design.paths.critical_points import analyse_critical_points
from acvf_design.paths.language import (
    IMPLICIT_PREFIX,
    PARAMETRIC_PREFIX,
    parse_direction,
    parse_expression,
    parse_parametric_text,
    split_kind,
)
from acvf_design.paths.specs import DEFAULT_GUARD_RADIUS, CurveOptions, ExplicitPath, ImplicitCurve, ParametricCurve
from acvf_design.paths.tracing import check_box, trace_implicit, trace_parametric


def resolve_sign(direction: str | int | None, ccw_sign: int) -> int:
    """The sign (s or d) for ``direction`` on a curve where ``ccw_sign`` flies counter-clockwise.

    Parameters
    ----------
    direction
        ``"ccw"``, ``"cw"``, ``+1``/``-1`` (the sign itself) or ``None`` (counter-clockwise); see
        :func:`~acvf_design.paths.language.parse_direction`.
    ccw_sign
        The sign (``+1`` or ``-1``) that flies the curve counter-clockwise (its trace's ``ccw_sign``).

    Returns
    -------
    int
        ``+1`` or ``-1``.

    Raises
    ------
    ParameterError
        For a direction :func:`~acvf_design.paths.language.parse_direction` refuses.

    Examples
    --------
    >>> resolve_sign("ccw", -1), resolve_sign("cw", -1), resolve_sign(None, 1), resolve_sign(-1, 1)
    (-1, 1, 1, -1)
    """
    direction = parse_direction(direction)
    if direction is None or direction == "ccw":
        return ccw_sign
    if direction == "cw":
        return -ccw_sign
    return int(direction)


def explicit_path(expr: sp.Expr, text: str | None = None) -> ExplicitPath:
    """The explicit path ``y = expr(x)``, flown toward +x with the raw error ``e = f(x) - y``.

    Parameters
    ----------
    expr
        ``f``, a SymPy expression in ``x`` (:data:`acvf_design.symbols.x`).
    text
        The path's text (default: ``str(expr)``).

    Returns
    -------
    ExplicitPath
        The spec.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> explicit_path(sym.x**2 / 100).describe()
    'explicit path y = x**2/100, flown toward +x (s = +1), raw error e = f(x) - y'
    """
    return ExplicitPath(text=text if text is not None else str(expr), f=expr)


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
) -> ImplicitCurve:
    """The implicit curve ``phi(x, y) = 0`` as a :class:`~acvf_design.paths.specs.ImplicitCurve`, traced and checked.

    Parameters
    ----------
    phi
        The level-set function, an expression in ``x`` and ``y``.
    direction
        ``"ccw"``/``"cw"`` (decided on the traced contour's signed area) or the sign ``s`` itself.
    text
        The path's text (default: ``"implicit: PHI"``).
    error_mode
        ``"normalised"`` (``e = s phi/|grad phi|``, metres, the default) or ``"raw"`` (``e = s phi``).
    box
        Mission box ``(x_min, x_max, y_min, y_max)`` (m; default :data:`~acvf_design.paths.tracing.DEFAULT_BOX`).
    guard_radius
        Course-hold radius (m) around each isolated critical point.
    v_g_max, omega_max
        Largest ground speed (m/s) and turn-rate limit (rad/s) for the turn-limit radius reported
        around each critical point.

    Returns
    -------
    ImplicitCurve
        The spec, with its trace, its critical-point report and its options.

    Raises
    ------
    PathSyntaxError
        If ``phi`` uses a name other than ``x`` and ``y``, or neither.
    ParameterError
        For an unknown ``error_mode``, a negative ``guard_radius`` or a bad box.
    PathDomainError
        If ``phi`` has no zero in the box, or a singular point (``phi = 0`` and ``grad phi = 0``)
        lies on the curve -- a self-intersection or a cusp, which the parametric form can fly.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> ellipse = implicit_path(sym.x**2 / 6400 + sym.y**2 / 1600 - 1, "cw")
    >>> ellipse.kind, ellipse.direction, ellipse.error_mode
    ('implicit', -1, 'normalised')
    """
    if error_mode not in ("normalised", "raw"):
        raise ParameterError(f"error_mode must be 'normalised' or 'raw', got {error_mode!r}")
    extra = phi.free_symbols - {sym.x, sym.y}
    if extra:
        raise PathSyntaxError(f"phi may use only x and y, not {', '.join(sorted(s.name for s in extra))}")
    if not phi.free_symbols:
        raise PathSyntaxError("phi must depend on x or y")
    if not (math.isfinite(guard_radius) and guard_radius >= 0):
        raise ParameterError(f"guard_radius must be non-negative, got {guard_radius:g} m")
    box = check_box(box)
    trace = trace_implicit(phi, box)
    text = text if text is not None else f"{IMPLICIT_PREFIX} {phi}"
    critical = analyse_critical_points(phi, box, trace=trace, v_g_max=v_g_max, omega_max=omega_max, guard_radius=guard_radius, text=text)
    s = resolve_sign(direction, trace.ccw_sign)
    options = CurveOptions(box=box, guard_radius=float(guard_radius), v_g_max=v_g_max, omega_max=omega_max)
    return ImplicitCurve(text=text, phi=phi, direction=s, error_mode=error_mode, trace=trace, critical=critical, options=options)


def parametric_path(
    X: sp.Expr,
    Y: sp.Expr,
    domain: tuple[float, float],
    direction: str | int | None = "ccw",
    *,
    text: str | None = None,
) -> ParametricCurve:
    """The parametric curve ``(X(t), Y(t))``, ``t`` in ``domain``, as a :class:`~acvf_design.paths.specs.ParametricCurve` (closest-point error).

    Parameters
    ----------
    X, Y
        The coordinates (m), SymPy expressions in ``t`` (:data:`acvf_design.symbols.t`).
    domain
        ``(t_min, t_max)``.
    direction
        ``"ccw"``/``"cw"`` (decided on the traced curve's signed area) or the sign ``d`` itself
        (``+1``: increasing t).
    text
        The path's text (default: ``"parametric: X, Y; t in [A, B]"``).

    Returns
    -------
    ParametricCurve
        The spec, with its trace (and whether the curve is closed).

    Raises
    ------
    PathSyntaxError
        If a coordinate uses a name other than ``t``.
    PathDomainError
        If the curve is undefined on its domain or stops (``|r'| = 0``).

    Examples
    --------
    >>> import math
    >>> import sympy as sp
    >>> from acvf_design import symbols as sym
    >>> ellipse = parametric_path(80 * sp.cos(sym.t), 40 * sp.sin(sym.t), (0, 2 * math.pi))
    >>> ellipse.direction, ellipse.closed
    (1, True)
    """
    lo, hi = (float(v) for v in domain)
    for expr in (X, Y):
        extra = expr.free_symbols - {sym.t}
        if extra:
            raise PathSyntaxError(f"a parametric coordinate may use only t, not {', '.join(sorted(s.name for s in extra))}")
    trace = trace_parametric(X, Y, lo, hi)
    d = resolve_sign(direction, trace.ccw_sign)
    text = text if text is not None else f"{PARAMETRIC_PREFIX} {X}, {Y}; t in [{lo!r}, {hi!r}]"
    return ParametricCurve(text=text, curve=(X, Y), domain=(lo, hi), direction=d, closed=trace.closed, trace=trace)


def parse_curve(text: str, direction: str | int | None = None, **options: Any) -> ImplicitCurve | ParametricCurve:
    """Parse ``implicit: ...`` or ``parametric: ...`` text (see the module docstring).

    Parameters
    ----------
    text
        ``"implicit: PHI(x, y)"`` or ``"parametric: X(t), Y(t); t in [A, B]"``.
    direction
        ``"ccw"`` (the default), ``"cw"`` or the sign itself.
    **options
        For an implicit curve, the keywords of :func:`implicit_path` (``error_mode``, ``box``,
        ``guard_radius``, ``v_g_max``, ``omega_max``); a parametric curve takes none.

    Returns
    -------
    ImplicitCurve or ParametricCurve
        The spec.

    Raises
    ------
    PathSyntaxError
        If the text is not a curve or is outside the safe path language.
    ParameterError
        For options given to a parametric curve.

    Examples
    --------
    >>> parse_curve("implicit: x**2 + y**2 - 2500", error_mode="raw").error_mode
    'raw'
    >>> curve = parse_curve("parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]", "cw")
    >>> curve.kind, curve.direction
    ('parametric', -1)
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


__all__ = ["explicit_path", "implicit_path", "parametric_path", "parse_curve", "resolve_sign"]

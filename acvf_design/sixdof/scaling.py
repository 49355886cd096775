"""Fly a scenario designed for 10 m/s at an airframe's speed V: scale the path, the start and the gains.

Dynamic similarity with speeds scaled by V/10 and lengths by ``s = (V/10)²`` (so that the turn
accelerations v²/R scale like the bank, which stays the same): time scales by ``s / (V/10) = V/10``.
A parameter with dimension L^a T^b scales by ``s^a (V/10)^b``:

- k (1/m) by 1/s; η, κ, α, k_n, k_χ (1/s, rad/s) by 10/V; a period (s) by V/10; a distance (m) by s;
- ε, damping and other angles or ratios are kept.

The scaled path is a new path expression: ``y = s·f(x/s)`` (implicit curves ``φ(x/s, y/s) = 0``) built by
SymPy substitution and printed back as text that the allow-listed path language parses again.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

import sympy as sp
from sympy.printing.str import StrPrinter

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError
from acvf_design.paths import PathSpec, parse_path

#: The speed the paper's scenarios are designed for, m/s.
DESIGN_SPEED = 10.0

#: ``{parameter name: (length exponent, time exponent)}`` of the registered laws' parameters.
DIMENSIONS: dict[str, tuple[int, int]] = {
    "k": (-1, 0),
    "eta": (0, -1),
    "eps": (0, 0),
    "alpha": (0, -1),
    "mu": (0, 0),
    "chi_inf": (0, 0),
    "kappa": (0, -1),
    "period": (0, 1),
    "damping": (0, 0),
    "capture": (0, 0),
    "k_e": (-1, 0),
    "k_n": (0, -1),
    "k_d": (-1, -1),
    "k_chi": (0, -1),
    "delta": (1, 0),
    "w_x": (1, -1),
    "w_y": (1, -1),
}

#: Unit suffixes of a parameter's description, for parameters not in :data:`DIMENSIONS`.
_UNIT_DIMENSIONS = {"1/m": (-1, 0), "rad/s": (0, -1), "1/s": (0, -1), "s": (0, 1), "m": (1, 0), "rad": (0, 0), "m/s": (1, -1)}


def auto_scale(airspeed: float) -> float:
    """The length scale ``s = (V/10)²`` of an airframe flying at ``airspeed``.

    Parameters
    ----------
    airspeed
        The airframe's airspeed V, m/s.

    Returns
    -------
    float
        s.

    Examples
    --------
    >>> auto_scale(25.0)
    6.25
    """
    return (airspeed / DESIGN_SPEED) ** 2


def time_scale(scale: float) -> float:
    """The time scale ``sqrt(s)`` (= V/10) of a length scale ``s``.

    Parameters
    ----------
    scale
        The length scale s.

    Returns
    -------
    float
        The time scale.

    Examples
    --------
    >>> time_scale(6.25)
    2.5
    """
    return math.sqrt(scale)


def dimension(name: str, description: str = "") -> tuple[int, int] | None:
    """``(a, b)`` of a parameter of dimension L^a T^b, from the table or its description's unit; ``None`` if unknown."""
    if name in DIMENSIONS:
        return DIMENSIONS[name]
    match = re.search(r",\s*([0-9a-z/]+)\s*(\(|$)", description)
    if match and match.group(1) in _UNIT_DIMENSIONS:
        return _UNIT_DIMENSIONS[match.group(1)]
    return None


def scale_params(params: Mapping[str, float], descriptions: Mapping[str, str], scale: float) -> tuple[dict[str, float], list[str]]:
    """Law parameters scaled for dynamic similarity at length scale ``scale``.

    A parameter of dimension L^a T^b is multiplied by ``s^a (sqrt s)^b``; one of unknown dimension (neither
    in :data:`DIMENSIONS` nor given by a unit at the end of its description) is kept and named in the notes.

    Parameters
    ----------
    params
        Parameter name to value (for 10 m/s).
    descriptions
        Parameter name to its description (``"..., 1/m"``), for parameters not in :data:`DIMENSIONS`.
    scale
        The length scale s.

    Returns
    -------
    tuple of (dict, list of str)
        The scaled parameters, and one note per parameter changed or kept for want of a dimension.

    Examples
    --------
    >>> scale_params({"k": 0.12, "eta": 1.0, "eps": 1.0}, {}, 6.25)[0]
    {'k': 0.0192, 'eta': 0.4, 'eps': 1.0}
    """
    tau = time_scale(scale)
    scaled: dict[str, float] = {}
    notes: list[str] = []
    for name, value in params.items():
        dim = dimension(name, descriptions.get(name, ""))
        if dim is None:
            scaled[name] = float(value)
            notes.append(f"{name} kept (dimension unknown)")
            continue
        a, b = dim
        factor = scale**a * tau**b
        scaled[name] = float(value) * factor
        if factor != 1.0:
            notes.append(f"{name} {value:g} -> {scaled[name]:.6g} (x{factor:.4g})")
    return scaled, notes


class _PathPrinter(StrPrinter):
    """SymPy's string printer with the path language's function names (``abs``, not ``Abs``)."""

    def _print_Function(self, expr: sp.Expr) -> str:
        name = type(expr).__name__
        name = {"Abs": "abs", "_RealAbs": "abs"}.get(name, name)
        return f"{name}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Abs(self, expr: sp.Expr) -> str:
        return f"abs({self._print(expr.args[0])})"

    def _print_Exp1(self, expr: sp.Expr) -> str:
        return "E"

    def _print_Pi(self, expr: sp.Expr) -> str:
        return "pi"


def path_text(expr: sp.Expr) -> str:
    """``expr`` printed as path-language text (``**`` powers, lower-case function names)."""
    return _PathPrinter({"full_prec": False}).doprint(expr)


def scale_path(spec: PathSpec, scale: float) -> PathSpec:
    """The path scaled by ``scale`` in both axes: ``y = s f(x/s)``, or ``φ(x/s, y/s) = 0``; parsed back through the language.

    Parameters
    ----------
    spec
        An explicit path y = f(x) or an implicit curve.
    scale
        The length scale s.

    Returns
    -------
    PathSpec
        The scaled path, parsed from its printed expression.

    Raises
    ------
    ParameterError
        For a parametric curve (scale its X(t), Y(t) by hand) or a non-positive scale.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> scale_path(parse_path("10*sin(0.05*x)"), 6.25).text
    '62.5*sin(0.008*x)'
    """
    if not (math.isfinite(scale) and scale > 0):
        raise ParameterError(f"scale must be positive, got {scale:g}")
    s = sp.Float(scale)
    x, y = sym.x, sym.y
    if not spec.is_curve:
        text = path_text(sp.expand_mul(s * spec.expr.subs(x, x / s)))
        return parse_path(text)
    if spec.has_level_set and not spec.has_projection_state:
        text = "implicit: " + path_text(spec.expr.subs({x: x / s, y: y / s}, simultaneous=True))
        return parse_path(text, direction=getattr(spec, "direction", None))
    raise ParameterError("--scale works on y = f(x) paths and implicit curves; scale a parametric curve's X(t), Y(t) by hand")


def scale_start(start: tuple[float, float, float], scale: float) -> tuple[float, float, float]:
    """``start = (x, y, chi)`` with the position scaled by ``scale`` (the course is kept).

    Parameters
    ----------
    start
        ``(x, y, chi)``: m, m, rad.
    scale
        The length scale s.

    Returns
    -------
    tuple of float
        The scaled start.

    Examples
    --------
    >>> scale_start((-100.0, -20.0, 1.5708), 6.25)
    (-625.0, -125.0, 1.5708)
    """
    return start[0] * scale, start[1] * scale, start[2]


__all__ = ["DESIGN_SPEED", "auto_scale", "scale_params", "scale_path", "scale_start", "time_scale"]

"""Path text to a typed spec: the one entry point, at the edge of the toolkit.

``"0.008*x**2"`` (or ``"explicit: 0.008*x**2"``) is the explicit path ``y = 0.008 x²`` flown toward
+x; ``"implicit: PHI"`` and ``"parametric: X, Y; t in [A, B]"`` are curves flown in ``direction``.
Everything downstream takes the spec, never the text.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import sympy as sp

from acvf_design.errors import ParameterError, PathSyntaxError
from acvf_design.paths.builders import explicit_path, parse_curve
from acvf_design.paths.language import check_path_parameters, parse_direction, parse_expression, split_kind
from acvf_design.paths.specs import ExplicitPath, PathSpec


def parse_path(
    text: str, direction: str | int | None = None, path_params: Mapping[str, float] | None = None, **options: Any
) -> PathSpec:
    """Parse path text into an :class:`ExplicitPath`, :class:`ImplicitCurve` or :class:`ParametricCurve`.

    The text is read with Python's ``ast`` against an allow-list (never ``eval`` or ``sympify``): numbers,
    ``x`` (and ``y``, ``t`` in curves), ``+ - * / **``, ``pi``, ``E`` and the usual functions.

    Parameters
    ----------
    text
        ``"F(x)"`` or ``"explicit: F(x)"`` (the path y = F(x), flown toward +x), ``"implicit: PHI(x, y)"``
        (the level set PHI = 0) or ``"parametric: X(t), Y(t); t in [A, B]"``. A spec is returned as it is.
    direction
        For a curve: ``"ccw"`` (the default) or ``"cw"`` (or ``+1``/``-1``), the sense it is flown in.
    path_params
        ``{"A": 10, "w": 0.05}`` declares the names of a path family ``A*sin(w*x)``: the only names admitted
        besides ``x``, with their defaults (run-time parameters of the generated code; the spec's domain
        checks run at the defaults). Families are explicit paths.
    **options
        For a curve: ``error_mode``, ``box``, ``guard_radius``, ... (see :mod:`acvf_design.paths.builders`).

    Returns
    -------
    PathSpec
        An :class:`ExplicitPath`, :class:`ImplicitCurve` or :class:`ParametricCurve`.

    Raises
    ------
    PathSyntaxError
        If the text is outside the safe path language, or its slope is not real (``(-1)**x``).
    ParameterError
        For a direction other than the default on an explicit path, or an unknown direction.
    PathDomainError
        For an implicit curve with a singular point on it, or a parametric curve that stops.

    Examples
    --------
    >>> parse_path("10*sin(0.05*x)").describe()
    'explicit path y = 10*sin(0.05*x), flown toward +x (s = +1), raw error e = f(x) - y'
    >>> parse_path("implicit: x**2/6400 + y**2/1600 - 1", direction="cw").kind
    'implicit'
    >>> parse_path("__import__('os')")
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathSyntaxError: unknown function '__import__' at column 1: ...
    """
    if isinstance(text, PathSpec):
        return text
    kind, body = split_kind(text)
    params = check_path_parameters(path_params)
    if params and kind != "explicit":
        raise ParameterError("path parameters (a path family) apply to explicit paths y = f(x), not to implicit or parametric curves")
    if kind != "explicit":
        return parse_curve(text, direction, **options)
    if parse_direction(direction) not in (None, "ccw", 1) or options:
        raise ParameterError(
            "an explicit path y = f(x) is flown toward +x (s = +1) with the raw error; direction and curve options "
            "apply to 'implicit: PHI' and 'parametric: X, Y; t in [A, B]' paths"
        )
    expr = parse_expression(body, ("x",), parameters=params)
    unused = sorted(set(params) - {s.name for s in expr.free_symbols})
    if unused:
        raise ParameterError(f"path parameter(s) {', '.join(unused)} do not appear in the path {text.strip()!r}")
    spec = ExplicitPath(text=text.strip(), f=expr, parameters=tuple(params.items())) if params else explicit_path(expr, text.strip())
    if spec.df.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I):
        raise PathSyntaxError(f"path is not a real differentiable expression: its slope is {spec.df}")
    return spec


__all__ = ["parse_path"]

"""Paths: the safe path language, typed specs, tracing and critical points.

Text becomes a typed spec once, with :func:`parse_path`; everything downstream takes the spec.

- :mod:`~acvf_design.paths.language` -- the allow-list parser and the text forms (prefixes, directions);
- :mod:`~acvf_design.paths.tracing` -- the zero contour of phi, samples of a parametric curve;
- :mod:`~acvf_design.paths.critical_points` -- where grad phi vanishes (exactly for a polynomial), classified, with guard radii;
- :mod:`~acvf_design.paths.specs` -- :class:`ExplicitPath`, :class:`ImplicitCurve`, :class:`ParametricCurve`, and what a run's curve flags say;
- :mod:`~acvf_design.paths.builders` -- specs from expressions (trace, critical points, direction) and from curve text;
- :mod:`~acvf_design.paths.parse` -- :func:`parse_path`, the dispatch on the text;
- :mod:`~acvf_design.paths.domain` -- where ``y = f(x)`` can be flown over an x-range.
"""

from acvf_design.paths.builders import explicit_path, implicit_path, parametric_path, parse_curve, resolve_sign
from acvf_design.paths.language import parse_direction, parse_expression, real_derivative, split_kind
from acvf_design.paths.parse import parse_path
from acvf_design.paths.specs import CurveOptions, ExplicitPath, ImplicitCurve, ParametricCurve, PathSpec, flag_summary
from acvf_design.paths.tracing import DEFAULT_BOX, ImplicitTrace, ParametricTrace, trace_implicit, trace_parametric

__all__ = [
    "DEFAULT_BOX",
    "CurveOptions",
    "ExplicitPath",
    "ImplicitCurve",
    "ImplicitTrace",
    "ParametricCurve",
    "ParametricTrace",
    "PathSpec",
    "explicit_path",
    "flag_summary",
    "implicit_path",
    "parametric_path",
    "parse_curve",
    "parse_direction",
    "parse_expression",
    "parse_path",
    "real_derivative",
    "resolve_sign",
    "split_kind",
    "trace_implicit",
    "trace_parametric",
]

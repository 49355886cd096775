"""Geometry: the error map of a path -- signed error e, tangent course chi_t and their rates, derived symbolically.

- :mod:`~acvf_design.geometry.level_set` -- the level-set map of explicit paths and of implicit curves (guarded around the
  critical points of phi), and the course-hold guard;
- :mod:`~acvf_design.geometry.parametric` -- parametric curves, by closest-point projection with a caller-owned state.
"""

from functools import singledispatch

from acvf_design.geometry.level_set import CHI_T, CHI_T_DOT, E_DOT, GRAD, GUARD, PATH_ERROR, Geometry, ImplicitGeometry, hold_course
from acvf_design.geometry.parametric import ParametricGeometry
from acvf_design.paths.specs import ExplicitPath, ImplicitCurve, ParametricCurve, PathSpec


@singledispatch
def geometry(spec: PathSpec) -> Geometry:
    """The error map of ``spec``: the level-set map of an explicit path, the guarded map of an implicit curve, the closest-point map of a parametric curve.

    Parameters
    ----------
    spec
        A parsed path.

    Returns
    -------
    Geometry
        :class:`Geometry`, :class:`ImplicitGeometry` or :class:`ParametricGeometry`.

    Raises
    ------
    TypeError
        For a spec of another class.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> g = geometry(parse_path("0.008*x**2"))
    >>> type(g).__name__, g.chi_t
    ('Geometry', atan(0.016*x))
    """
    raise TypeError(f"no geometry for {type(spec).__name__}")


@geometry.register
def _(spec: ExplicitPath) -> Geometry:
    return Geometry(spec)


@geometry.register
def _(spec: ImplicitCurve) -> Geometry:
    return ImplicitGeometry(spec)


@geometry.register
def _(spec: ParametricCurve) -> Geometry:
    return ParametricGeometry(spec)


__all__ = ["CHI_T", "CHI_T_DOT", "E_DOT", "GRAD", "GUARD", "PATH_ERROR", "Geometry", "ImplicitGeometry", "ParametricGeometry", "geometry", "hold_course"]

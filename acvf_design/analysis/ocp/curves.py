"""What a path adds to the NLP: its error map in CasADi form and, for a parametric curve, the closest-point rows.

An implicit curve's error is the smooth, unguarded ``e = s phi/|grad phi|`` of its geometry (the guard
is a law's, not the path's; see :func:`acvf_design.analysis.ocp.checks.curve_checks`). A parametric
curve's error depends on the closest-point parameter ``w*``, a decision variable per node tied to the
node's position by the orthogonality condition ``(r(w*) - p)·r'/|r'| = 0`` and the local-minimum
condition ``F'/|r'|² = 1 - kappa e >= delta``, and held within :data:`CURVE_WINDOW` of the domain around
the warm start's value.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.errors import ParameterError

if TYPE_CHECKING:
    from acvf_design.paths import PathSpec

#: Half-width, as a fraction of the parameter domain, of the window each closest-point parameter of a
#: parametric curve may move in around the start's value (an eighth: far from the far side of a loop,
#: at T/2, and from the other branch at a figure-eight's crossing).
CURVE_WINDOW = 1.0 / 8.0


def _symbolic_terms(geom: Any, parametric: bool) -> dict[str, Any]:
    """The path's SymPy node terms: ``e`` and ``chi_t``, plus ``residual`` and ``fp_ratio`` on a parametric curve."""
    if parametric:
        from acvf_design.geometry.parametric import node_expressions

        return node_expressions(geom)
    return {"e": geom.e, "chi_t": geom.chi_t}


def casadi_path_terms(spec: PathSpec, geom: Any, s: Any, wk: Any, parametric: bool) -> tuple[Any, Any, list[Any]]:
    """``e``, ``chi_t`` and the closest-point rows (empty unless parametric) as CasADi expressions of ``s`` (and ``wk``).

    Raises
    ------
    ParameterError
        When the error depends on more than ``x``, ``y`` (and ``w*``), or has no CasADi form.
    """
    from acvf_design import symbols as S
    from acvf_design.codegen.casadi import to_casadi

    env = {S.x: s[0], S.y: s[1]}
    if parametric:
        from acvf_design.geometry.parametric import W_STAR

        env[W_STAR] = wk
    exprs = _symbolic_terms(geom, parametric)
    extra = sorted(str(v) for v in (exprs["e"].free_symbols | exprs["chi_t"].free_symbols) - set(env))
    if extra:
        raise ParameterError(
            f"the optimal-control bound needs the error as a function of x and y; on path '{spec.text}' it also depends on "
            f"{', '.join(extra)}: use an explicit path, an implicit or a parametric curve"
        )
    try:
        e_expr = to_casadi(exprs["e"], env)
        chi_t_expr = to_casadi(exprs["chi_t"], env)
        curve_rows = [to_casadi(exprs["residual"], env), to_casadi(exprs["fp_ratio"], env)] if parametric else []
    except NotImplementedError as exc:
        raise ParameterError(f"path '{spec.text}' has no CasADi form for the optimal-control bound: {exc}") from None
    return e_expr, chi_t_expr, curve_rows


def curve_parameters(spec: PathSpec, states: np.ndarray) -> np.ndarray:
    """The closest parameter ``w*`` at each state (columns of ``states``), continuous on a closed curve."""
    from acvf_design.geometry.parametric import project_points, unwrap_parameter

    states = np.asarray(states, dtype=float)
    return unwrap_parameter(spec, project_points(spec, states[0], states[1]))


def curve_row_bounds(active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the closest-point rows ``(residual, fp_ratio)`` per node, flattened: ``= 0`` and ``>= delta`` where ``active``."""
    from acvf_design.geometry.parametric import EVOLUTE_DELTA

    lower = np.full((active.size, 2), -np.inf)
    upper = np.full((active.size, 2), np.inf)
    lower[active] = (0.0, EVOLUTE_DELTA)
    upper[active, 0] = 0.0
    return lower.ravel(), upper.ravel()


def parameter_window(spec: PathSpec, w_start: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the closest-point parameters: :data:`CURVE_WINDOW` around ``w_start`` where ``active``, fixed elsewhere.

    The window keeps the orthogonality condition on the closest point of the same branch, not a
    farther stationary point (the far side of a loop, or the other branch at a figure-eight's
    crossing); an open curve is also held to its domain.
    """
    lo, hi = (float(v) for v in spec.domain)  # type: ignore[union-attr]
    half = CURVE_WINDOW * (hi - lo)
    lower = np.where(active, w_start - half, w_start)
    upper = np.where(active, w_start + half, w_start)
    if not spec.closed:  # type: ignore[union-attr]
        lower, upper = np.clip(lower, lo, hi), np.clip(upper, lo, hi)
    return lower, upper

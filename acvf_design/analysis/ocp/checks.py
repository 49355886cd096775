"""What the optimum does near a curve's singular sets: the guard regions of an implicit curve, the branch of a parametric one."""

from __future__ import annotations

from typing import Any

import numpy as np

from acvf_design.analysis.ocp.curves import CURVE_WINDOW
from acvf_design.analysis.ocp.problem import OcpProblem
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.paths import ImplicitCurve, ParametricCurve
from acvf_design.sim.simulate import SimResult


def curve_checks(tr: Transcription, problem: OcpProblem, w: np.ndarray, trajectory: SimResult) -> dict[str, Any] | None:
    """What the optimum does near a curve's singular sets (``None`` for an explicit path).

    Implicit curves: the NLP uses the smooth error ``s phi/|grad phi|``, which is not a distance near a
    critical point of phi; the replayed optimum is checked against the guard regions of the generated law
    (:func:`acvf_design.geometry.implicit.guard_summary`) and a warning is given where it enters one. Parametric
    curves: at every node from ``t_s`` on, the NLP's error (at its own ``w*_k``) is compared with the error
    at the true closest point (a dense global search); a difference means the window held the parameter
    on another branch, and is a warning. The smallest ``F'/|r'|² = 1 - kappa e`` there is reported too.
    """
    spec = problem.spec
    if isinstance(spec, ImplicitCurve):
        return _implicit_checks(tr, trajectory)
    if isinstance(spec, ParametricCurve):
        return _parametric_checks(tr, problem, w)
    return None


def _implicit_checks(tr: Transcription, trajectory: SimResult) -> dict[str, Any]:
    """The guard summary of the replayed optimum, with a warning when it enters a guard region."""
    from acvf_design.geometry.level_set import guard_summary

    warnings_: list[str] = []
    h = trajectory.history
    summary = guard_summary(tr.geometry, h["x"], h["y"])  # type: ignore[arg-type]
    if summary["inside_guard"]:
        near = ", ".join(f"({p['x']:g}, {p['y']:g}) {p['kind']}" for p in summary["critical_points"] if p["inside_disc"])
        warnings_.append(
            f"the optimum passes through the guard region of the law ({summary['inside_guard']} of {summary['samples']} replay samples"
            + (f"; near {near}" if near else "")
            + "): there the smooth error s*phi/|grad phi| the bound uses is not a distance"
        )
    return {"kind": "implicit", "error": "s*phi/|grad phi| (smooth, unguarded)", "guard": summary, "warnings": warnings_}


def _parametric_checks(tr: Transcription, problem: OcpProblem, w: np.ndarray) -> dict[str, Any]:
    """The NLP's error at its own ``w*_k`` against the true closest point's, after ``t_s``, and the smallest ``F'/|r'|²``."""
    from acvf_design.geometry.parametric import EVOLUTE_DELTA

    warnings_: list[str] = []
    states, _ = tr.unpack(w)
    curve_w = tr.unpack_curve(w)
    assert curve_w is not None
    active = tr.active_nodes(problem.settle_by)
    e_nlp = np.asarray(tr.path_terms.map(tr.intervals + 1)(states, curve_w.reshape(1, -1))[0], dtype=float).ravel()
    e_true, _ = tr.path_values(states)
    gap = float(np.max(np.abs(e_nlp[active] - e_true[active]))) if np.any(active) else 0.0
    if gap > 1e-6:
        warnings_.append(
            f"at some node after t_s the NLP's closest-point parameter is not the true closest point (|e| differs by {gap:.3g} m): "
            "the parameter window held it on another branch"
        )
    fp = np.asarray(tr.curve_rows.map(tr.intervals + 1)(states, curve_w.reshape(1, -1)), dtype=float)[1]
    return {
        "kind": "parametric",
        "error": "signed distance to the closest point, w*_k a decision variable per node with (r(w*) - p).r' = 0",
        "window_fraction": CURVE_WINDOW,
        "max_error_gap_after_settle_by_m": gap,
        "min_fp_ratio_after_settle_by": float(np.min(fp[active])) if np.any(active) else None,
        "evolute_delta": EVOLUTE_DELTA,
        "warnings": warnings_,
    }

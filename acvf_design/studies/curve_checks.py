"""The checks on curves beyond simulation: the best-found minimum effort beside the proposed law, the verification
verdicts and the baselines flown on the curve scenarios, with their figure.

See :mod:`acvf_design.studies.general_curves` for the study; the curves are those of
:func:`acvf_design.studies.curve_table.curve_cases`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.studies.curve_table import DT_S, DURATION_S, GeneralCurvesResult, curve_cases, fmt_or_dash

#: The curves whose best-found minimum effort is computed (circle and ellipse of :func:`~acvf_design.studies.curve_table.curve_cases`).
OCP_CURVES = ("circle R = 50 m", "ellipse 80 x 40 m")
#: The curves verified: the three implicit ones (V1 = phi^2/2) and the figure-eight (parametric, e^2/2).
VERIFY_CURVES = ("circle R = 50 m", "ellipse 80 x 40 m", "Cassini oval c = 40, a = 50", "figure-eight 60 x 30 m")
#: The curve scenarios the baselines are compared on (``acvf compare --scenario ...``).
BASELINE_SCENARIOS = ("curve_circle", "curve_ellipse_parametric")


@dataclass
class CurveChecks:
    """The best-found minimum effort, the verification verdicts and the baselines on the curves, JSON-ready.

    Attributes
    ----------
    ocp
        One row per curve of :data:`OCP_CURVES` and direction: the law's settling time (s) and effort
        (m²/s³), the best-found minimum effort, their ratio, the solver status, or ``error``.
    verification
        One row per curve of :data:`VERIFY_CURVES`: the Lyapunov function, the status and violations of the
        manifold check, the box, the composite and reaching statuses and the verdict.
    baselines
        One row per law of each scenario of :data:`BASELINE_SCENARIOS` (``acvf compare``'s rows).
    timing
        Wall seconds of each part (``ocp``, ``verification``, ``baselines``); ``timing_s`` in :meth:`to_dict`.
    figure
        :func:`plot_curve_checks`'s figure, or ``None``.

    Examples
    --------
    >>> from acvf_design.studies.curve_checks import CurveChecks
    >>> checks = CurveChecks(ocp=[], verification=[], baselines=[], timing={"ocp": 0.0})
    >>> checks, sorted(checks.to_dict())
    (CurveChecks(0 bounds, 0 verifications, 0 baseline rows), ['baselines', 'ocp', 'timing_s', 'verification'])
    """

    ocp: list[dict[str, Any]]
    verification: list[dict[str, Any]]
    baselines: list[dict[str, Any]]
    timing: dict[str, float]
    figure: Any = field(default=None, repr=False)

    def __repr__(self) -> str:
        return f"CurveChecks({len(self.ocp)} bounds, {len(self.verification)} verifications, {len(self.baselines)} baseline rows)"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (no NaN, no arrays)."""
        return {"ocp": self.ocp, "verification": self.verification, "baselines": self.baselines, "timing_s": self.timing}

    def markdown(self) -> str:
        """Three Markdown tables: best found vs law, verification verdicts, baselines."""
        lines = [
            "| curve | dir | law settle (s) | law effort | best-found effort | law / best found | 2N change | IPOPT |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in self.ocp:
            if r["effort_best_found"] is None:
                lines.append(
                    f"| {r['curve']} | {r['direction']} | {fmt_or_dash(r['law_settling_time_s'], 3)} | {fmt_or_dash(r['law_effort'], 2)} | — | — | — | {r['error']} |"
                )
                continue
            rel = r["refinement_rel_diff"]
            lines.append(
                f"| {r['curve']} | {r['direction']} | {r['law_settling_time_s']:.3f} | {r['law_effort']:.2f} | {r['effort_best_found']:.3f} | "
                f"{r['ratio']:.2f} | {'—' if rel is None else f'{100 * rel:.2g} %'} | {r['solver_status']} |"
            )
        lines += ["", "| curve | V1 | Proposition 1 | e²/2 (normalised e) | excluded (named) | composite |", "|---|---|---|---|---|---|"]
        for r in self.verification:
            e2 = r["e2_normalised"]
            e2_text = (
                "—"
                if e2 is None
                else (
                    f"grows at {e2['violations']} samples in x {_range(e2['x_range'])}, y {_range(e2['y_range'])}"
                    if e2["violations"]
                    else "no growth sampled"
                )
            )
            excluded = "; ".join(f"{g['name']}: {g['samples']}" for g in r["excluded"] if g["samples"]) or "none"
            lines.append(f"| {r['curve']} | {r['lyapunov_function']} | {r['status']} | {e2_text} | {excluded} | {r['composite_status']} |")
        lines += ["", "| scenario | law | settle (s) | effort (m²/s³) | peak (m/s²) | final e (m) |", "|---|---|---|---|---|---|"]
        for r in self.baselines:
            if r["error"]:
                lines.append(f"| {r['scenario']} | {r['law']} | refused: {r['error']} | | | |")
                continue
            settle = fmt_or_dash(r["settling_time_s"], 3) if r["settled"] else f"> {r['duration_s']:g}"
            lines.append(
                f"| {r['scenario']} | {r['law']} | {settle} | {r['control_effort']:.2f} | {r['peak_accel']:.2f} | {r['final_error_m']:.3g} |"
            )
        return "\n".join(lines)


def _range(values: Sequence[float] | None) -> str:
    return "—" if values is None else f"[{values[0]:.3g}, {values[1]:.3g}]"


def curve_checks(
    table: GeneralCurvesResult | None = None,
    *,
    directions: Sequence[str] = ("ccw", "cw"),
    intervals: int = 750,
    samples: int = 2**14,
    baselines: bool = True,
    duration: float = DURATION_S,
    dt: float = DT_S,
    figure: bool = True,
    progress: bool | None = None,
) -> CurveChecks:
    """The best-found minimum effort beside the proposed law, the verification verdicts and the baselines on curves.

    Parameters
    ----------
    table
        A :func:`general_curves_table` result whose proposed-law runs are reused as the warm starts of the minimum-effort problem and
        settle-by times (else the law is flown here). The law's settling time and effort are the table's metrics at its step
        (:meth:`~acvf_design.studies.curve_table.GeneralCurvesResult.metrics_of`); the warm start is the recorded run.
    directions
        Directions of the best-found rows (circle and ellipse of :data:`OCP_CURVES`).
    intervals
        Shooting intervals over ``duration`` (750 over 30 s: h = 0.04 s; the 2N check is reported).
    samples
        Sobol samples of each verification check (:func:`acvf_design.analysis.verify.verify` on the curve).
    baselines
        Fly the laws of the curve scenarios :data:`BASELINE_SCENARIOS` (``acvf compare``).
    duration
        Horizon (s) of the law's runs, of the minimum-effort problem and of the baselines.
    dt
        Integration step (s) of the law's runs and of the baselines.
    figure
        Draw :func:`plot_curve_checks` (and keep the manifold samples it shows).
    progress
        Show progress bars on stderr; None: when stderr is a terminal.

    Returns
    -------
    CurveChecks
        The rows of the three tables, the timing and the figure (or None).

    Notes
    -----
    The minimum-effort problem's settle-by time is the law's own settling time on the same error (so the law is a feasible
    point, up to the discretisation) and the effort is over the same 30 s, so ``law / best found >= 1`` is the
    gap. The band is enforced at the shooting nodes from the first node at or after ``t_s``, so the
    replayed optimum may still be outside it until that node (``replay_settling_time_s`` is at most one
    interval after ``t_s``; ``max_band_excursion_after_settle_by_m`` says by how much): the best found is that of a
    problem relaxed by up to one interval. A local optimum is an upper bound on that problem's minimum, so
    law / best found is a lower bound on the law's excess over the optimum.

    Examples
    --------
    Even the smallest run verifies four curves, too long for an example, so it is shown, not run:
    ``curve_checks(directions=(), samples=256, baselines=False, figure=False)`` gives
    ``CurveChecks(0 bounds, 4 verifications, 0 baseline rows)``. The curves it verifies are:

    >>> VERIFY_CURVES[-1], len(VERIFY_CURVES)
    ('figure-eight 60 x 30 m', 4)
    """
    import time

    from tqdm import tqdm

    from acvf_design.analysis.ocp import LawRun, OcpProblem, law_runs, solve_ocp
    from acvf_design.analysis.verify import VerifyOptions, verify
    from acvf_design.paths import parse_path
    from acvf_design.sim.model import Model

    model = Model()
    show = sys.stderr.isatty() if progress is None else progress
    by_label = {case.label: case for case in curve_cases()}
    timing: dict[str, float] = {}

    # --- best-found minimum effort ---------------------------------------------------------------------
    t0 = time.perf_counter()
    ocp_rows: list[dict[str, Any]] = []
    jobs = [(by_label[label], direction) for label in OCP_CURVES for direction in directions]
    ocp_results = []
    for case, direction in tqdm(jobs, desc="curve bounds", disable=not show, file=sys.stderr):
        spec = parse_path(case.path, direction=direction)
        start = (case.start[0], case.start[1], math.radians(case.start[2]))
        sim = None
        if table is not None:
            sim = next((r for r in table.runs if r.label == f"{case.label}, {direction}" and r.law == "proposed"), None)
        if sim is None:
            (run,) = law_runs(spec, start, model, duration, ["proposed"], dt=dt)
            sim = run.sim
        row: dict[str, Any] = {"curve": case.label, "path": case.path, "direction": direction, "law": "proposed", "error": None}
        m = sim.metrics if sim is not None else None
        if table is not None and sim is not None:
            m = table.metrics_of(sim.label) or m  # at the study's step (a run recorded every few steps keeps every step's metrics)
        row.update(law_settling_time_s=m.settling_time_s if m else None, law_effort=m.control_effort if m else None)
        row.update(effort_best_found=None, ratio=None, refinement_rel_diff=None, solver_status=None)
        if m is None or not m.settled or m.settling_time_s is None:
            row["error"] = "the law does not settle within the horizon"
            ocp_rows.append(row)
            ocp_results.append(None)
            continue
        problem = OcpProblem(spec, float(m.settling_time_s), start, model, duration, intervals)
        result = solve_ocp(problem, runs=[LawRun("proposed", sim)], perturbations=1, refine=True, hold=None)
        ref = result.refinement or {}
        row.update(
            effort_best_found=result.effort_best_found,
            ratio=m.control_effort / result.effort_best_found,
            refinement_rel_diff=ref.get("rel_diff"),
            solver_status=result.solver_status,
            settle_by_s=problem.settle_by,
            horizon_s=duration,
            intervals=intervals,
            solve_time_s=result.solve_time_s,
            replay_settling_time_s=result.trajectory.metrics.settling_time_s,
            max_band_excursion_after_settle_by_m=result.max_band_excursion_m,
            warnings=(result.curve or {}).get("warnings", []),
        )
        ocp_rows.append(row)
        ocp_results.append((result, sim, f"{case.label}, {direction}", m.control_effort))
    timing["ocp"] = time.perf_counter() - t0

    # --- verification ------------------------------------------------------------------------------
    t0 = time.perf_counter()
    verify_rows: list[dict[str, Any]] = []
    verifications = {}
    for label in tqdm(VERIFY_CURVES, desc="curve verification", disable=not show, file=sys.stderr):
        case = by_label[label]
        options = VerifyOptions(samples=samples, keep_points=4000 if figure else 0)
        v = verify(parse_path(case.path, direction="ccw"), "proposed", None, model, options=options)
        verifications[label] = v
        e2, m = v.manifold_e2, v.manifold
        verify_rows.append(
            {
                "curve": label,
                "path": case.path,
                "kind": v.problem.kind,
                "direction": "ccw",
                "lyapunov_function": m.lyapunov_function,
                "status": m.status,
                "violations": m.violations,
                "samples": m.samples,
                "samples_checked": m.samples_checked,
                "max_vdot": m.max_vdot,
                "box": v.problem.box.to_dict(),
                "excluded": [{"name": g["name"], "samples": g["manifold_samples"]} for g in v.guards.regions] if v.guards else [],
                "e2_normalised": None
                if e2 is None
                else {
                    "violations": e2.violations,
                    "x_range": (e2.violation_region or {}).get("x_range"),
                    "y_range": (e2.violation_region or {}).get("y_range"),
                },
                "composite_status": v.composite.status,
                "reaching_status": v.reaching.status,
                "verdict": v.verdict,
            }
        )
    timing["verification"] = time.perf_counter() - t0

    # --- baselines -----------------------------------------------------------------------------------
    t0 = time.perf_counter()
    baseline_rows: list[dict[str, Any]] = []
    if baselines:
        from acvf_design.analysis.compare import compare

        for name in tqdm(BASELINE_SCENARIOS, desc="curve baselines", disable=not show, file=sys.stderr):
            comparison = compare(name, duration=duration, dt=dt)
            for row in comparison.rows:
                baseline_rows.append(
                    {"scenario": name, "path": comparison.scenario.path, "direction": comparison.scenario.direction, **row.to_dict()}
                )
    timing["baselines"] = time.perf_counter() - t0
    fig = plot_curve_checks(ocp_results, verifications) if figure else None
    return CurveChecks(ocp_rows, verify_rows, baseline_rows, timing, fig)


def plot_curve_checks(ocp_results: Sequence[Any], verifications: dict[str, Any]) -> Any:
    """Left: where e²/2 with the normalised error grows near the Cassini saddle (φ²/2 does not), with the guard
    discs; right: the minimum-effort optimum beside the proposed law on the circle and the ellipse (first direction).

    Parameters
    ----------
    ocp_results
        Per best-found row, ``(result, law run, label[, the law's effort])`` or None where it was not solved.
    verifications
        The :class:`~acvf_design.analysis.verify.VerificationResult` of each curve of :data:`VERIFY_CURVES`, by label
        (the Cassini oval's, with kept points, fills the left panel).

    Returns
    -------
    matplotlib.figure.Figure
        Three panels; those without data stay empty.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from acvf_design.studies.curve_checks import plot_curve_checks
    >>> fig = plot_curve_checks([], {})
    >>> len(fig.axes)
    3
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    from acvf_design.paths import parse_path

    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.4), squeeze=False)
    ax = axes[0][0]
    cassini = verifications.get("Cassini oval c = 40, a = 50")
    if cassini is not None:
        spec = parse_path(curve_cases()[2].path)
        for k, line in enumerate(spec.polylines()):
            ax.plot(line[:, 0], line[:, 1], "k--", lw=1.0, label="curve" if k == 0 else None)
        pts = cassini.points.get("e2_violations", np.empty((0, 2)))
        ax.plot(pts[:, 0], pts[:, 1], ".", color="tab:red", ms=2, label=f"e²/2 grows on S ({cassini.manifold_e2.violations} samples)")
        for region in cassini.guards.regions:
            if "radius_m" in region:
                ax.add_patch(plt.Circle((region["x"], region["y"]), region["radius_m"], color="tab:blue", alpha=0.4))
        ax.set_title(f"Cassini oval: φ²/2 {cassini.manifold.violations} violations, e²/2 grows near the saddle", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7, loc="upper right")
    ax.set(xlabel="x (m)", ylabel="y (m)")
    done = [r for r in ocp_results if r is not None]
    seen: set[str] = set()
    panels = []
    for result, sim, label, *effort in done:  # (result, run, label[, the law's effort at the study's step])
        if sim.path in seen:
            continue
        seen.add(sim.path)
        panels.append((result, sim, label, effort[0] if effort else sim.metrics.control_effort))
    for ax, (result, sim, label, law_effort) in zip(axes[0][1:], panels[:2], strict=False):
        spec = parse_path(sim.path)
        for line in spec.polylines():
            ax.plot(line[:, 0], line[:, 1], "k--", lw=1.0)
        h, o = sim.history, result.trajectory.history
        ax.plot(h["x"], h["y"], lw=1.2, label=f"proposed (effort {law_effort:.1f} m²/s³)")
        ax.plot(o["x"], o["y"], lw=1.2, label=f"minimum effort ({result.effort_best_found:.1f})")
        ax.plot(h["x"][0], h["y"][0], "ko", ms=4)
        ax.set_title(f"{label}: settle by {result.problem.settle_by:.2f} s (the law's)", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel="x (m)", ylabel="y (m)")
        ax.legend(fontsize=7)
    for ax in axes[0]:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


__all__ = [
    "BASELINE_SCENARIOS",
    "OCP_CURVES",
    "VERIFY_CURVES",
    "CurveChecks",
    "curve_checks",
    "plot_curve_checks",
]

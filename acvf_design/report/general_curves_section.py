"""The General-curves section: the proposed law on a circle, an ellipse, a Cassini oval and a figure-eight.

From :func:`acvf_design.studies.general_curves.general_curves_table`: one row per curve and direction, the
prototype's values (``docs/curves.md`` Table A) beside ours where it has them, and the figure. The laws on the
curve scenarios are not flown here when the Baselines section flies the same scenarios at the same horizon and
step (:func:`baselines_elsewhere`): the page says where those rows are.
"""

from __future__ import annotations

from acvf_design.report.config import Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.studies.general_curves import BASELINE_SCENARIOS, DT_S, curve_checks, general_curves_table
from acvf_design.studies.ocp_gap import default_intervals


def build(ctx: Context, sec: Section) -> None:
    """Fill ``sec``; a ``--path`` report points to the default report instead.

    Parameters
    ----------
    ctx
        The report build (its options, study sizes and the runs other sections flew).
    sec
        The section to fill.

    Examples
    --------
    >>> from acvf_design.report.build import SECTIONS
    >>> [key for key, _title, builder in SECTIONS if builder is build]
    ['general_curves']
    """
    if ctx.options.user is not None:
        sec.put(["applies_to"], "the default report (acvf report without --path)")
        sec.p(
            "The general-curves study (circle, ellipse, Cassini oval, figure-eight) runs in the default report; your path's "
            "runs are in Baselines.",
            kind="note",
        )
        return
    s = ctx.settings
    ctx.step("general curves")
    result = general_curves_table(
        duration=s.curves_duration_s, directions=s.curves_directions, progress=False, history_dt=s.curves_history_dt
    )
    sec.put(["duration_s"], s.curves_duration_s)
    sec.put(["rows"], result.rows)
    coarse = [row for row in result.rows if row["flags_dt_s"] > row["metrics_dt_s"]]
    sec.put(["recorded_dt_s"], max((row["flags_dt_s"] for row in coarse), default=DT_S))
    sec.put(["recorded_coarse"], ", ".join(sorted({row["curve"] for row in coarse})) or "none")
    sec.put(["recorded_every_step"], ", ".join(sorted({row["curve"] for row in result.rows if row not in coarse})) or "none")
    sec.p(
        "Implicit curves use the normalised error e = s·φ/|∇φ| (first-order distance), the figure-eight the signed distance "
        "to the closest point; settling = |e| ≤ 0.2 m from then on, over {} s, v_a = 10 m/s, wind 5 m/s toward 30°, "
        "k = 0.12, η = 1, ε = 1, RK4 at 1 ms. The prototype's values (docs/curves.md, Table A) measured settling on the true "
        "distance: a sanity range, not a target. Each run is flown once, on the compiled kernel where it can be (the "
        "single-run simulator's metrics and states to ~1e-12; the figure-eight's closest-point parameter, carried from step "
        "to step, is a state of the kernel). For {}, the trajectories, flags and warm starts below are read from the "
        "run's states every {} s.",
        sec.cell(["duration_s"], "g4"),
        sec.cell(["recorded_coarse"], "text"),
        sec.cell(["recorded_dt_s"], "g3"),
    )
    if sec.value(["recorded_every_step"]) != "none":
        sec.p("Recorded at every step (the single-run simulator): {}.", sec.cell(["recorded_every_step"], "text"))
    table = Table(
        [
            "curve",
            "dir.",
            "start (x, y, χ0°)",
            "settled",
            "settling (s)",
            "effort (m²/s³)",
            "peak |a_u| (m/s²)",
            "settling (s)",
            "effort",
            "peak",
            "flags",
        ],
        column_css=["nowrap", "", "nowrap", "", "num", "num", "num", "num", "num", "num", ""],
        groups=[("", 3), ("toolkit", 4), ("prototype (Table A)", 3), ("", 1)],
    )
    for i, row in enumerate(sec.value(["rows"])):
        base = ["rows", i]
        st = row["start"]
        proto = row["prototype"]
        flags = row["flags"] or {}
        flag_text = [f"{key.removesuffix('_samples')} ×{value}" for key, value in flags.items() if key.endswith("_samples") and value]
        table.add(
            [
                row["curve"],
                row["direction"],
                f"({st['x']:g}, {st['y']:g}, {st['chi_deg']:g})",
                sec.cell([*base, "settled"], "yesno"),
                sec.cell([*base, "settling_time_s"], "f3"),
                sec.cell([*base, "control_effort"], "f1"),
                sec.cell([*base, "peak_accel"], "f2"),
                sec.cell([*base, "prototype", "settling_time_s"], "g4") if proto else "—",
                sec.cell([*base, "prototype", "control_effort"], "g4") if proto else "—",
                sec.cell([*base, "prototype", "peak_accel"], "g4") if proto else "—",
                ", ".join(flag_text) or "none",
            ]
        )
    table.caption = "The proposed law on closed curves, counter-clockwise (ccw) and clockwise (cw), from a start outside each."
    sec.table(table)
    if result.figure is not None:
        sec.figure(result.figure, "trajectories", "Trajectories over the curves (dashed), each start marked.")
    with sec.part("checks on curves (best-found effort, verification, baselines)"):
        ctx.step("general curves: best-found effort, verification, baselines")
        elsewhere = baselines_elsewhere(ctx)
        checks = curve_checks(
            result,
            directions=s.curves_directions,
            intervals=default_intervals(s.curves_duration_s),
            samples=s.curves_verify_samples,
            baselines=s.curves_baselines and not elsewhere,
            duration=s.curves_duration_s,
            progress=False,
        )
        sec.put(["checks"], checks.to_dict())
        if elsewhere:
            sec.put(["checks", "baselines_in_section"], "baselines")
            sec.put(["checks", "baseline_scenarios"], ", ".join(BASELINE_SCENARIOS))
            sec.p(
                "Every law on the curve scenarios ({}): those runs are the Baselines section's rows for these scenarios (the same "
                "scenario files, {} s horizon, 1 ms step); they are flown once, there, and not again here.",
                sec.cell(["checks", "baseline_scenarios"], "text"),
                sec.cell(["duration_s"], "g4"),
                kind="note",
            )
        elif not s.curves_baselines:
            sec.p("Quick mode: the baselines on the curve scenarios are not flown (the default report flies them).", kind="note")
        _show_checks(sec, checks)


def baselines_elsewhere(ctx: Context) -> bool:
    """True when the Baselines section flies the curve scenarios exactly as this section would (same horizon and step).

    The Baselines section flies every scenario of ``baseline_scenarios`` (None: every shipped scenario) at its own
    horizon unless ``horizon_s`` overrides it; the curve scenarios' horizon is the study's 30 s and their step 1 ms.

    Parameters
    ----------
    ctx
        The report build.

    Returns
    -------
    bool
        Whether the curve scenarios' runs are the Baselines section's.

    Examples
    --------
    >>> from pathlib import Path
    >>> from acvf_design.report.config import ReportOptions
    >>> baselines_elsewhere(Context(ReportOptions(Path("r"), quick=True), Path("r")))
    False
    """
    from acvf_design.sim.scenarios import load_scenario

    s = ctx.settings
    if ctx.options.user is not None or s.horizon_s is not None:
        return False
    chosen = s.baseline_scenarios
    if chosen is not None and not set(BASELINE_SCENARIOS) <= set(chosen):
        return False
    return all(load_scenario(name).duration == s.curves_duration_s and load_scenario(name).dt == DT_S for name in BASELINE_SCENARIOS)


def _show_checks(sec: Section, checks: object) -> None:
    """The best-found effort beside the law, the verification verdicts and the baselines on the curve scenarios."""
    ocp = sec.value(["checks", "ocp"])
    if ocp:
        sec.h3("Minimum effort on curves (best found: a local optimum, not a certified minimum — an upper bound on the minimum)")
        table = Table(
            [
                "curve",
                "dir.",
                "settling (s)",
                "effort (m²/s³)",
                "best found (m²/s³)",
                "law / best found",
                "2N change",
                "IPOPT status / reason",
            ],
            column_css=["nowrap", "", "num", "num", "num", "num", "num", ""],
            groups=[("", 2), ("proposed law", 2), ("best found at the law's settling time", 4)],
        )
        for i, row in enumerate(ocp):
            base = ["checks", "ocp", i]
            table.add(
                [
                    row["curve"],
                    row["direction"],
                    sec.cell_if([*base, "law_settling_time_s"], "f3"),
                    sec.cell_if([*base, "law_effort"], "f2"),
                    sec.cell_if([*base, "effort_best_found"], "f2"),
                    sec.cell_if([*base, "ratio"], "x3"),
                    sec.cell_if([*base, "refinement_rel_diff"], "e3"),
                    row.get("error") or row.get("solver_status") or "",
                ]
            )
        table.caption = "acvf_design.studies.general_curves.curve_checks: the best-found effort at the proposed law's own settling time, the law's run as the warm start; 2N = discretisation check."
        sec.table(table)
    verification = sec.value(["checks", "verification"])
    if verification:
        sec.h3("Verification on curves (sampled over the plane, guard regions excluded and named)")
        table = Table(
            [
                "curve",
                "V₁",
                "Proposition 1 (generalised)",
                "violations",
                "e²/2 with normalised e: growth samples",
                "composite (Theorem 1)",
                "reaching",
                "excluded (samples)",
            ],
            column_css=["nowrap", "nowrap", "", "num", "num", "", "", ""],
        )
        for i, row in enumerate(verification):
            base = ["checks", "verification", i]
            excluded = "; ".join(f"{g['name']}: {g['samples']}" for g in row.get("excluded", []) if g.get("samples")) or "none"
            table.add(
                [
                    row["curve"],
                    sec.cell_if([*base, "lyapunov_function"], "text"),
                    sec.cell_if([*base, "status"], "text"),
                    sec.cell_if([*base, "violations"], "int"),
                    sec.cell_if([*base, "e2_normalised", "violations"], "int") if row.get("e2_normalised") else "—",
                    sec.cell_if([*base, "composite_status"], "text"),
                    sec.cell_if([*base, "reaching_status"], "text"),
                    excluded,
                ]
            )
        table.caption = (
            "acvf_design.analysis.verify.planar: V₁ = φ²/2 (implicit) or e²/2 (parametric) on the manifold; e²/2 with the normalised "
            "implicit error is sampled beside it and is not a Lyapunov function near a saddle of φ. Statuses are sampled "
            "(no_violation_sampled: no violation among the samples outside the guard regions; empirical, not a proof)."
        )
        sec.table(table)
    baselines = sec.value(["checks", "baselines"])
    if baselines:
        sec.h3("Every law on the curve scenarios")
        table = Table(
            ["scenario", "law", "settled", "settling (s)", "effort (m²/s³)", "peak |a_u| (m/s²)", "final e (m)", "note"],
            column_css=["nowrap", "nowrap", "", "num", "num", "num", "num", ""],
        )
        for i, row in enumerate(baselines):
            base = ["checks", "baselines", i]
            law = f"{row['law']}*" if row.get("reconstruction") else row["law"]
            if row.get("error"):
                table.add([row["scenario"], law, "refused", "", "", "", "", row["error"]])
                continue
            table.add(
                [
                    row["scenario"],
                    law,
                    sec.cell_if([*base, "settled"], "yesno"),
                    sec.cell_if([*base, "settling_time_s"], "f3"),
                    sec.cell_if([*base, "control_effort"], "f2"),
                    sec.cell_if([*base, "peak_accel"], "f2"),
                    sec.cell_if([*base, "final_error_m"], "g3"),
                    "",
                ]
            )
        table.caption = "acvf compare on the shipped curve scenarios (* = RECONSTRUCTION); a law that cannot fly a curve kind says why."
        sec.table(table)
    fig = getattr(checks, "figure", None)
    if fig is not None:
        sec.figure(
            fig,
            "checks",
            "Left: where e²/2 with the normalised error grows near the Cassini saddle (φ²/2 does not); right: the minimum-effort optimum beside the proposed law.",
        )


__all__ = ["baselines_elsewhere", "build"]

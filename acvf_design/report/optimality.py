"""The Optimality-gap section: the best-found minimum effort (a local optimum), law / best-found ratios, the front.

- Table I: :func:`acvf_design.studies.ocp_gap.gap_study` on a reduced settle-by grid (a few fractions of the
  horizon plus every law's own settling time), N = 25 intervals per second, with the 2N check at the
  proposed law's settling time.
- The other paper scenarios (default report) and a user's path: :func:`acvf_design.studies.ocp_gap.bound_at_settling`
  at the proposed law's settling time, warm-started from the runs of the Baselines section, with the 2N check.

Every best-found effort is the best local optimum found from the warm starts, not a certified minimum: an upper bound on
the true minimum, so law / best found is a lower bound on the law's true excess over the optimum.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from acvf_design.analysis.compare import compare
from acvf_design.analysis.ocp import BOUND_KIND, LawRun
from acvf_design.report.baselines import scenarios_of
from acvf_design.report.config import Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sim.simulate import RECORD_DT
from acvf_design.studies.ocp_gap import bound_at_settling, gap_study

#: Where the best-found trajectory and the law join the path further apart than this (m), the page says so.
JOIN_NOTE_M = 10.0


def build(ctx: Context, sec: Section) -> None:
    """Fill the section (see the module docstring).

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
    ['optimality']
    """
    s = ctx.settings
    sec.put(["bound_kind"], BOUND_KIND)
    sec.p(
        "The best-found effort is the smallest control effort ∫a_u² dt found for any course-rate history that brings |e| within 0.2 m by "
        "the settle-by time and keeps it there (direct multiple shooting, CasADi + IPOPT, warm-started from every law's run): "
        "a local optimum, not a certified minimum: an upper bound on the true minimum, so law / best found is a lower bound on "
        "the law's excess over the optimum (1.14 means at least 1.14× the optimum); 1 would mean the law is as cheap as the best "
        "history found that settles as fast.",
        kind="note",
    )
    if ctx.options.user is None:
        with sec.part("Table I front"):
            ctx.step("optimality: Table I front")
            _table1_front(ctx, sec)
        others = [sc for sc in scenarios_of(ctx) if sc.name != "table1"] if s.ocp_other_scenarios else []
        if not s.ocp_other_scenarios:
            sec.p("Quick mode: the best-found effort on the other scenarios is not computed.", kind="note")
    else:
        others = scenarios_of(ctx)
    if others:
        sec.h3("Best-found effort at the proposed law's settling time" + (" on the other scenarios" if ctx.options.user is None else ""))
    for sc in others:
        with sec.part(f"best found on {sc.name}"):
            ctx.step(f"optimality: best found on {sc.name}")
            _bound_at_proposed(ctx, sec, sc)
    _bound_table(sec)


def _table1_front(ctx: Context, sec: Section) -> None:
    s = ctx.settings
    sc = load_scenario("table1")
    if s.ocp_horizon_s is not None:
        sc = dataclasses.replace(sc, duration=s.ocp_horizon_s)
    study = gap_study(sc, fractions=s.front_fractions, perturbations=s.front_perturbations, law_starts="settled", show_progress=False)
    sec.put(["table1"], study.to_dict())
    sec.put(["table1", "fractions"], ", ".join(f"{f:g}" for f in s.front_fractions))
    sec.put(["table1", "front_points"], len(study.front))
    recon = sec.put(["table1", "reconstructions"], [r.law for r in study.rows if _is_reconstruction(r.law)])
    sec.put(["table1", "perturbations"], s.front_perturbations)
    sec.h3("Table I: each law beside the best-found effort at its own settling time")
    sec.p(
        "Horizon {} s, N = {} shooting intervals (25 per second), settle-by grid: {} fractions of the horizon and every law's own "
        "settling time ({} points); perturbed starts per point: {}.",
        sec.cell(["table1", "horizon_s"], "g4"),
        sec.cell(["table1", "intervals"], "int"),
        sec.cell(["table1", "fractions"], "text"),
        sec.cell(["table1", "front_points"], "int"),
        sec.cell(["table1", "perturbations"], "int"),
    )
    table = Table(
        ["law", "settled", "settling (s)", "effort (m²/s³)", "best found at its settling time (m²/s³)", "law / best found", "note"],
        column_css=["", "", "num", "num", "num", "num", ""],
    )
    for i, row in enumerate(sec.value(["table1", "laws"])):
        base = ["table1", "laws", i]
        table.add(
            [
                f"{row['law']}*" if row["law"] in recon else row["law"],
                sec.cell([*base, "settled"], "yesno"),
                sec.cell([*base, "settling_time_s"], "f4"),
                sec.cell([*base, "control_effort"], "f2"),
                sec.cell([*base, "bound_at_settling"], "f2"),
                sec.cell([*base, "effort_over_best_found"], "x3"),
                row["note"],
            ]
        )
    table.caption = "A law that does not settle within the horizon has no settling time and so no best-found effort to compare with. * = RECONSTRUCTION."
    sec.table(table)
    disc = sec.value(["table1", "discretisation"])
    if disc:
        sec.p(
            "Discretisation check at the {} law's settling time ({} s): solving again with {} intervals gives {} m²/s³, "
            "a relative change of {}.",
            sec.cell(["table1", "discretisation", "law"], "text"),
            sec.cell(["table1", "discretisation", "settle_by_s"], "f4"),
            sec.cell(["table1", "discretisation", "intervals"], "int"),
            sec.cell(["table1", "discretisation", "bound"], "f3"),
            sec.cell(["table1", "discretisation", "rel_diff"], "e3"),
        )
    front = Table(["settle-by (s)", "best found (m²/s³)", "IPOPT status", "best start", "starts"], column_css=["num", "num", "", "", "num"])
    for i, _ in enumerate(sec.value(["table1", "front"])):
        base = ["table1", "front", i]
        front.add(
            [
                sec.cell([*base, "settle_by_s"], "f4"),
                sec.cell([*base, "bound"], "f2"),
                sec.cell([*base, "status"], "text"),
                sec.cell([*base, "best_start"], "text"),
                sec.cell([*base, "starts"], "int"),
            ]
        )
    front.caption = "The front: the best-found effort at each settle-by time (non-increasing in the settle-by time)."
    sec.details("Pareto front points (table)")
    sec.table(front)
    sec.end()
    sec.figure(study.plot(), "table1_front", "Table I: best-found minimum effort against the settle-by time, every settled law as a point.")


def _is_reconstruction(name: str) -> bool:
    from acvf_design.errors import AcvfError
    from acvf_design.laws import get_law

    try:
        return get_law(name).reconstruction
    except AcvfError:
        return False


def _law_runs(ctx: Context, sc: Any) -> list[LawRun]:
    comparison = ctx.comparisons.get(sc.name)
    if comparison is None:  # the Baselines section did not fly it
        comparison = compare(sc, duration=ctx.settings.horizon_s if ctx.options.user is None else None, record_dt=RECORD_DT)
    return [LawRun(row.law, row.result, row.error) for row in comparison.rows]


def _bound_at_proposed(ctx: Context, sec: Section, sc: Any) -> None:
    sec.put(["bounds", sc.name], bound_at_settling(sc, _law_runs(ctx, sc), "proposed", ctx.settings.ocp_perturbations))


def _bound_table(sec: Section) -> None:
    bounds = sec.data.get("bounds") or {}
    if not bounds:
        return
    table = Table(
        [
            "scenario",
            "settling (s)",
            "effort (m²/s³)",
            "best found (m²/s³)",
            "law / best found",
            "2N change",
            "IPOPT status",
            "best start",
            "best found",
            "law",
        ],
        column_css=["", "num", "num", "num", "num", "num", "", "", "num", "num"],
        groups=[("", 1), ("proposed law", 2), ("best found at its settling time", 5), ("x at settle-by (m)", 2)],
    )
    for name, data in bounds.items():
        base = ["bounds", name]
        disc = data.get("discretisation") or {}
        table.add(
            [
                name,
                sec.cell([*base, "proposed", "settling_time_s"], "f4"),
                sec.cell([*base, "proposed", "control_effort"], "f2"),
                sec.cell([*base, "effort_best_found"], "f2"),
                sec.cell([*base, "proposed", "effort_over_best_found"], "x3"),
                sec.cell([*base, "discretisation", "rel_diff"], "e3") if disc else "",
                sec.cell([*base, "solver_status"], "text"),
                sec.cell([*base, "best_start"], "text"),
                sec.cell([*base, "join_x_bound_m"], "f1"),
                sec.cell([*base, "join_x_proposed_m"], "f1"),
            ]
        )
    table.caption = (
        "The best-found effort at the proposed law's own settling time, from every law's run as a warm start (N = 25 intervals per second; "
        "2N = the discretisation check)."
    )
    sec.table(table)
    for name, data in bounds.items():
        if abs(data["join_x_bound_m"] - data["join_x_proposed_m"]) > JOIN_NOTE_M:
            sec.p(
                f"{name}: at the settle-by time the best-found trajectory is at x = {{}} m and the proposed law's at x = {{}} m — the "
                "best-found trajectory joins the path elsewhere. 'Settled' means |e| ≤ 0.2 m from then on, nothing about where the path is "
                "joined, so a large law / best-found ratio here measures the settling definition as much as the law.",
                sec.cell(["bounds", name, "join_x_bound_m"], "f1"),
                sec.cell(["bounds", name, "join_x_proposed_m"], "f1"),
                kind="note",
            )


__all__ = ["build"]

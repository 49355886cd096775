"""The Tuned-comparison section: every law tuned by ``acvf tune`` to the same settle-by time and bank limit, beside its own gains.

On the Table I scenario (settle by 6 s) and on the polynomial case 2 (settle by 20 s of its 30 s), with a
45° bank limit in the vehicle model: one row per law with the tuned gains and the law's own (published or
flight-stack) gains flown under the same limit, and the law's effort over the OCP's best-found effort at
the settle-by time under the same limit. On Table I each law's Pareto front over its own gains (tuned at
a few settle-by times) is drawn against the OCP's best-found front.

The cases, the budget (:data:`~acvf_design.studies.tuned.BUDGET`) and every computation are
:func:`acvf_design.studies.tuned.tuned_scenario`'s; every reported metric is a re-flight of the tuned gains at 1 ms
(the simulator's step).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from acvf_design.report.config import QUICK_LAWS, Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.sim.scenarios import load_scenario
from acvf_design.studies.tuned import (
    BANK_LIMIT_DEG,
    BUDGET,
    CASES,
    QUICK_BUDGET,
    TUNED_LAWS,
    WARM_START_DT,
    Budget,
    fronts_figure,
    limited,
    tuned_scenario,
)


def _cases(ctx: Context) -> list[tuple[Any, float, tuple[float, ...]]]:
    if ctx.options.user is not None:
        sc = ctx.options.user.scenario(TUNED_LAWS)
        return [(limited(sc, BANK_LIMIT_DEG), round(0.5 * sc.duration, 6), ())]
    if ctx.settings.quick:  # the first case only, without fronts
        name, t_s, _extra = CASES[0]
        return [(limited(load_scenario(name), BANK_LIMIT_DEG), t_s, ())]
    return [(limited(load_scenario(name), BANK_LIMIT_DEG), t_s, extra) for name, t_s, extra in CASES]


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
    ['tuned']
    """
    quick = ctx.settings.quick
    budget = QUICK_BUDGET if quick else BUDGET
    laws = QUICK_LAWS if quick else TUNED_LAWS
    sec.put(["budget"], budget.to_dict())
    sec.put(["bank_limit_deg"], BANK_LIMIT_DEG)
    sec.put(["ocp_warm_start_dt_s"], WARM_START_DT)
    sec.p(
        "Each law's gains designed the same way: least control effort ∫a_u² dt subject to settling (|e| ≤ 0.2 m to the end of "
        "the horizon) by the settle-by time, flown by a vehicle whose bank is limited to {}° (coordinated turn; every law's "
        "command realised the same way). Optimiser: scipy's differential evolution over log10 of each gain, population {} per "
        "gain, {} generations at a {} s step, seed {} (acvf tune with a reduced budget); each result is flown again at 1 ms. "
        "Best found: a larger budget can only lower a tuned effort. The OCP's warm starts are the tuned laws flown at {} s "
        "(the OCP re-solves every point from them on its own grid).",
        sec.cell(["bank_limit_deg"], "g3"),
        sec.cell(["budget", "popsize"], "int"),
        sec.cell(["budget", "maxiter"], "int"),
        sec.cell(["budget", "dt"], "g3"),
        sec.cell(["budget", "seed"], "int"),
        sec.cell(["ocp_warm_start_dt_s"], "g3"),
        kind="note",
    )
    if quick:
        sec.p("Quick mode: Table I only, two laws, a minimal budget, no fronts and no OCP bound.", kind="warning")
    for sc, settle_by, extra in _cases(ctx):
        with sec.part(f"tuned comparison on {sc.name}"):
            ctx.step(f"tuned: {sc.name}")
            _scenario(ctx, sec, sc, settle_by, extra, laws, budget, ocp=not quick)
    _summary(sec)


def _scenario(
    ctx: Context, sec: Section, sc: Any, settle_by: float, extra: tuple[float, ...], laws: Any, budget: Budget, ocp: bool
) -> None:
    if ctx.settings.quick and ctx.settings.horizon_s is not None and ctx.options.user is None:
        sc = dataclasses.replace(sc, duration=max(ctx.settings.horizon_s, settle_by + 2.0))
    ctx.step(f"tuned: {sc.name} (tunes, OCP front, fronts)")
    data, _tuned = tuned_scenario(sc, settle_by, extra, laws, budget, ocp)
    rows = data["rows"]
    bound = data["best_found_at_settle_by"]
    times = sorted({settle_by, *extra})
    base = ["scenarios", sc.name]
    sec.put(base, data)
    for i, row in enumerate(rows):
        sec.put([*base, "rows", i, "gains_text"], _gains_text(row["gains"]))
        sec.put([*base, "rows", i, "paper_gains_text"], _gains_text(row["paper_gains"]))
    sec.h3(f"{sc.name}: every law tuned to settle by {settle_by:g} s under a {BANK_LIMIT_DEG:g}° bank limit")
    if bound is not None:
        sec.p(
            "OCP under the same bank limit, best found at {} s: {} m²/s³ (a local optimum: an upper bound on the least effort).",
            sec.cell([*base, "settle_by_s"], "g4"),
            sec.cell([*base, "best_found_at_settle_by"], "f1"),
        )
    table = Table(
        [
            "law",
            "gains",
            "settling (s)",
            "effort (m²/s³)",
            "effort / best found",
            "meets",
            "gains",
            "settling (s)",
            "effort (m²/s³)",
            "meets",
        ],
        column_css=["", "", "num", "num", "num", "", "", "num", "num", ""],
        groups=[("", 1), ("tuned", 5), ("law's own gains, same limit", 4)],
    )
    for i, _ in enumerate(rows):
        r = [*base, "rows", i]
        table.add(
            [
                sec.cell([*r, "law"], "text"),
                sec.cell([*r, "gains_text"], "text"),
                sec.cell([*r, "settling_time_s"], "f2"),
                sec.cell([*r, "control_effort"], "f1"),
                sec.cell([*r, "effort_over_best_found"], "x2"),
                sec.cell([*r, "meets_constraints"], "yesno"),
                sec.cell([*r, "paper_gains_text"], "text"),
                sec.cell([*r, "paper_settling_time_s"], "f2"),
                sec.cell([*r, "paper_control_effort"], "f1"),
                sec.cell([*r, "paper_meets_constraints"], "yesno"),
            ]
        )
    table.caption = (
        "meets = settled by the settle-by time and bank within the limit, flown again at 1 ms. A law's own gains that do not "
        "settle in time are cheaper or dearer for a different task; the tuned row is the like-for-like comparison."
    )
    sec.table(table)
    if "fronts" in data:
        sec.figure(
            fronts_figure(sc.name, data),
            f"front_{sc.name}",
            f"{sc.name}: each law's front over its own gains (tuned at settle-by {', '.join(f'{t:g}' for t in times)} s) against "
            "the OCP's best-found front under the same bank limit.",
        )


def _gains_text(gains: dict[str, float]) -> str:
    return ", ".join(f"{k} = {v:.3g}" for k, v in gains.items())


def _summary(sec: Section) -> None:
    """The computed verdict of each scenario: the cheapest tuned law, its margin over the next and over the best found."""
    scenarios = sec.data.get("scenarios") or {}
    for name, data in scenarios.items():
        ok = [r for r in data["rows"] if r["meets_constraints"] and r["control_effort"] is not None]
        if not ok:
            continue
        ranked = sorted(ok, key=lambda r: r["control_effort"])
        best, runner = ranked[0], (ranked[1] if len(ranked) > 1 else None)
        cheaper_than_own = [
            r["law"]
            for r in data["rows"]
            if r["paper_control_effort"] and r["control_effort"] and r["control_effort"] < r["paper_control_effort"]
        ]
        summary = sec.put(
            ["summary", name],
            {
                "settle_by_s": data["settle_by_s"],
                "cheapest_law": best["law"],
                "cheapest_effort": best["control_effort"],
                "cheapest_over_best_found": best["effort_over_best_found"],
                "runner_up_law": runner["law"] if runner else None,
                "runner_up_effort": runner["control_effort"] if runner else None,
                "margin_over_runner_up": (runner["control_effort"] / best["control_effort"] - 1.0) if runner else None,
                "spread_over_cheapest": ranked[-1]["control_effort"] / best["control_effort"] - 1.0,
                "laws_meeting": len(ok),
                "laws": len(data["rows"]),
                "tuned_cheaper_than_own": ", ".join(cheaper_than_own) or "none",
            },
        )
        base = ["summary", name]
        text = name + ": with every law tuned to settle by {} s under the same bank limit, the cheapest is {} at {} m²/s³"
        cells = [
            sec.cell([*base, "settle_by_s"], "g4"),
            sec.cell([*base, "cheapest_law"], "text"),
            sec.cell([*base, "cheapest_effort"], "f1"),
        ]
        if summary["cheapest_over_best_found"] is not None:
            text += " ({} the OCP's best found)"
            cells.append(sec.cell([*base, "cheapest_over_best_found"], "x2"))
        if runner:
            text += "; the next, {}, costs {} more; the {} laws that meet the constraints lie within {} of each other."
            cells += [
                sec.cell([*base, "runner_up_law"], "text"),
                sec.cell([*base, "margin_over_runner_up"], "pct1"),
                sec.cell([*base, "laws_meeting"], "int"),
                sec.cell([*base, "spread_over_cheapest"], "pct1"),
            ]
        text += " Tuned gains are cheaper than the law's own (under the same limit) for: {}."
        cells.append(sec.cell([*base, "tuned_cheaper_than_own"], "text"))
        sec.p(text, *cells, kind="finding")


__all__ = ["build"]

"""The Baselines section: every registered law on every scenario (the paper's five, or the user's path).

Runs come from :func:`acvf_design.analysis.compare.compare`, recorded on the compiled kernel every
:data:`~acvf_design.sim.simulate.RECORD_DT` (the metrics at every step); the comparisons are kept in the build context so
that the Optimality section warm-starts the OCP from these very runs.
"""

from __future__ import annotations

from typing import Any

from acvf_design.analysis.compare import compare
from acvf_design.laws import get_law, law_names
from acvf_design.report.config import Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sim.simulate import RECORD_DT
from acvf_design.studies.paper import paper_scenarios


def scenarios_of(ctx: Context) -> list[Any]:
    """The scenarios this report flies: the paper's (or those of the quick report), or the user's path with every law.

    Parameters
    ----------
    ctx
        The report build.

    Returns
    -------
    list of Scenario
        In page order.

    Examples
    --------
    >>> from pathlib import Path
    >>> from acvf_design.report.config import ReportOptions
    >>> [sc.name for sc in scenarios_of(Context(ReportOptions(Path("r"), quick=True), Path("r")))]
    ['table1', 'parabola1']
    """
    if ctx.options.user is not None:
        return [ctx.options.user.scenario(tuple(law_names()))]
    chosen = ctx.settings.baseline_scenarios
    return [load_scenario(name) for name in paper_scenarios() if chosen is None or name in chosen]


def build(ctx: Context, sec: Section) -> None:
    """Fly every law on every scenario; matrices of settling time and effort, a table and an overlay figure per scenario.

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
    ['baselines']
    """
    s = ctx.settings
    scenarios = scenarios_of(ctx)
    sec.put(["horizon_override_s"], s.horizon_s if ctx.options.user is None else None)
    if s.quick and ctx.options.user is None:
        sec.put(["scenario_names"], ", ".join(sc.name for sc in scenarios))
        sec.p(
            "Quick mode: {} s horizons and only these scenarios: {}. The default report flies every law on every scenario.",
            sec.cell(["horizon_override_s"], "g4"),
            sec.cell(["scenario_names"], "text"),
            kind="warning",
        )
    done = []
    for scen in scenarios:
        with sec.part(f"scenario {scen.name}"):
            ctx.step(f"baselines: {scen.name}")
            comparison = compare(scen, duration=s.horizon_s if ctx.options.user is None else None, record_dt=RECORD_DT)
            ctx.comparisons[scen.name] = comparison
            sec.put(["scenarios", scen.name], comparison.to_dict())
            done.append(scen.name)
    if not done:
        return
    laws = list(dict.fromkeys(row["law"] for name in done for row in sec.value(["scenarios", name, "rows"])))
    recon = {law for law in laws if get_law(law).reconstruction}
    sec.put(["laws"], laws)
    sec.p(
        "Every registered law flown through the same RK4 simulator (dt = 1 ms) with the same vehicle model and wind. "
        "Laws and their defaults: `acvf laws` and acvf_design/laws/README.md. * = RECONSTRUCTION (the formula of the "
        "arcsine law [19] is not available; ours is a labelled reconstruction)."
    )
    index = {name: {row["law"]: i for i, row in enumerate(sec.value(["scenarios", name, "rows"]))} for name in done}
    for key, title, spec in (
        ("settling_time_s", "Settling time (s): first time after which |e| stays within 0.2 m; — = not settled within the horizon", "f3"),
        ("control_effort", "Control effort ∫a_u² dt (m²/s³) over each scenario's horizon", "f1"),
        ("peak_accel", "Peak |a_u| (m/s²)", "f2"),
    ):
        table = Table(
            ["law", *[f"{n} ({sec.value(['scenarios', n, 'duration']):g} s)" for n in done]], column_css=["", *["num"] * len(done)]
        )
        for law in laws:
            cells: list[Any] = [f"{law}*" if law in recon else law]
            for name in done:
                i = index[name].get(law)
                if i is None:
                    cells.append("not flown")
                elif sec.value(["scenarios", name, "rows", i, "error"]) is not None:
                    cells.append("error")
                else:
                    cells.append(sec.cell(["scenarios", name, "rows", i, key], spec))
            table.add(cells)
        table.caption = title + (
            "; error = the law cannot be flown here (reason in the scenario's table)"
            if any(
                sec.value(["scenarios", n, "rows", j, "error"]) is not None
                for n in done
                for j in range(len(sec.value(["scenarios", n, "rows"])))
            )
            else ""
        )
        sec.table(table)
    for name in done:
        comparison = ctx.comparisons[name]
        sec.h3(f"{name}: {comparison.scenario.title}")
        table = Table(
            [
                "law",
                "settled",
                "settling (s)",
                "effort (m²/s³)",
                "peak |a_u| (m/s²)",
                "final e (m)",
                "overshoot (m)",
                "paper settling (s)",
                "paper effort",
                "note",
            ],
            column_css=["", "", "num", "num", "num", "num", "num", "num", "num", ""],
        )
        for i, row in enumerate(sec.value(["scenarios", name, "rows"])):
            base = ["scenarios", name, "rows", i]
            published = row["published"] or {}
            table.add(
                [
                    f"{row['law']}*" if row["reconstruction"] else row["law"],
                    sec.cell([*base, "settled"], "yesno") if row["error"] is None else "error",
                    sec.cell([*base, "settling_time_s"], "f4"),
                    sec.cell([*base, "control_effort"], "f2"),
                    sec.cell([*base, "peak_accel"], "f2"),
                    sec.cell([*base, "final_error_m"], "g3"),
                    sec.cell([*base, "overshoot_m"], "g3"),
                    sec.cell([*base, "published", "settling_time_s"], "g6") if "settling_time_s" in published else "",
                    sec.cell([*base, "published", "control_effort"], "g6") if "control_effort" in published else "",
                    row["error"] or "",
                ]
            )
        sec.details(f"{name}: table of every law")
        sec.table(table)
        sec.end()
        sec.figure(
            comparison.plot(), name, f"{name}: every law overlaid — (a) trajectory, (b) course, (c) error with zoom, (d) a_u."
        )


__all__ = ["build", "scenarios_of"]
